//! Every scenario prepares on any packing seed: the quick steel A-1, a loose quick gravel
//! twin and the lab box, each on 8 seeds, through `sheardem prepare` (preparation and
//! consolidation only, one preparation each: the targeting's tries are another matter).
//! Neither a refusal nor a runaway is allowed, and the radius expansion stays calm.
use crate::common::*;
use rayon::prelude::*;

/// Seeds drawn far apart; seed 18 of the quick A-1 and most seeds of the quick gravel twins
/// were refused or ran away before the expansion was gated and the gravel twins weighed.
const SEEDS: [u64; 8] = [2, 5, 11, 18, 24, 33, 40, 977];

fn prepare_all(scenario: &str) -> Vec<(u64, serde_json::Value)> {
    let t = tmp();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.install(|| {
        SEEDS
            .par_iter()
            .map(|&seed| {
                let out = t.path().join(format!("s{seed}"));
                let s = seed.to_string();
                let json = sheardem_ok(&[
                    "prepare",
                    scenario,
                    "--seed",
                    &s,
                    "--out",
                    out.to_str().unwrap(),
                    "--threads",
                    "1",
                    "--json",
                    "--set",
                    "consolidation.max_tries=1",
                ]);
                let v: serde_json::Value = serde_json::from_str(&json).unwrap();
                let written: serde_json::Value = serde_json::from_str(
                    &std::fs::read_to_string(out.join("prepare.json")).unwrap(),
                )
                .unwrap();
                assert_eq!(v, written, "prepare.json is what --json printed");
                assert!(out.join("checkpoints/consolidated.ckpt").exists());
                (seed, v)
            })
            .collect()
    })
}

/// Each seed prepared, consolidated near its stress, with a bounded expansion.
fn check(scenario: &str, sigma_kpa: f64, peak_speed_limit: f64) {
    let runs = prepare_all(scenario);
    let mut table = Vec::new();
    for (seed, v) in &runs {
        let x = &v["expansion"];
        let speed = x["peak_speed_m_s"].as_f64().unwrap();
        let e = v["void_ratio_consolidated"].as_f64().unwrap();
        let sigma = v["sigma_v_kpa"].as_f64().unwrap();
        table.push(format!(
            "seed {seed}: e {e:.4}, sigma_v {sigma:.1} kPa, peak speed {speed:.2} m/s"
        ));
        assert_eq!(v["seed"].as_u64(), Some(*seed));
        assert!(e > 0.3 && e < 1.2, "{scenario} seed {seed}: e = {e}");
        assert!(
            (sigma / sigma_kpa - 1.0).abs() < 0.1,
            "{scenario} seed {seed}: consolidated to {sigma} kPa"
        );
        assert!(
            speed < peak_speed_limit,
            "{scenario} seed {seed}: the radius expansion reached {speed} m/s"
        );
    }
    println!("{scenario}\n  {}", table.join("\n  "));
    // the packings differ: a seed is not ignored
    let mut es: Vec<f64> = runs
        .iter()
        .map(|r| r.1["void_ratio_consolidated"].as_f64().unwrap())
        .collect();
    es.dedup();
    assert!(es.len() > 1, "{scenario}: every seed gave e = {es:?}");
}

#[test]
fn quick_steel_a1_prepares_on_any_seed() {
    // gated at 5 m/s: a step's overshoot takes a grain a little past it
    check("scenarios/quick/steel/A-1.toml", 400.0, 15.0);
}

#[test]
fn loose_quick_gravel_prepares_on_any_seed() {
    check("scenarios/quick/gravel/mono-100kPa-Dr49.toml", 100.0, 15.0);
}

#[test]
fn the_lab_box_prepares_on_any_seed() {
    // the box's expansion is gated only by the runaway guard (50 m/s)
    check("scenarios/quick/shear_box/lab-box.toml", 200.0, 50.0);
}

#[test]
fn a_device_too_short_for_its_grains_names_the_keys() {
    let t = tmp();
    let text = std::fs::read_to_string(root().join("scenarios/quick/steel/A-1.toml"))
        .unwrap()
        .replace("initial_void_ratio = 0.78", "initial_void_ratio = 1.2");
    let p = t.path().join("short.toml");
    std::fs::write(&p, text).unwrap();
    let out = t.path().join("out");
    let o = sheardem(&[
        "prepare",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    for needle in [
        "preparation.initial_void_ratio = 1.2",
        "% short",
        "add rings (device.stacked_ring.rings = ",
        "set preparation.initial_void_ratio to at most",
    ] {
        assert!(err.contains(needle), "{needle:?} not in: {err}");
    }
    assert!(
        !out.join("prepare.json").exists(),
        "nothing written on a refusal"
    );
}
