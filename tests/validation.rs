//! `sheardem validate`: a run collected into the results, thinned, and put beside the seed's
//! numbers; and the committed docs/validation.md is the one the committed runs give.
use crate::common::*;
use std::fmt::Write as _;
use std::path::Path;

/// A monotonic run's outputs with known curves: 2,001 rows to 10 %, tau peaking at 1 %,
/// softening to the phase transformation at 4 % (sigma'_v least) and hardening after it, MS1
/// carrying 1.5 times the boundary's tau.
fn fake_run(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    let mut shear = String::from("time_s,cycle,gamma_pct,tau_kpa,sigma_v_kpa,ru\n");
    let mut ms = String::from("time_s,gamma_pct,ms,sxz_kpa,szz_kpa,kx,ky,coordination,ru_zz\n");
    let mut rings = String::from("time_s,gamma_pct,ring,z_mm,ux_mm\n");
    for i in 0..=2000 {
        let g = i as f64 * 0.005;
        let tau = if g <= 1.0 {
            20.0 * g
        } else if g <= 4.0 {
            20.0 - 2.0 * (g - 1.0)
        } else {
            14.0 + 6.0 * (g - 4.0)
        };
        let sv = 100.0 - 70.0 * (g / 4.0).min(1.0) + 5.0 * (g - 4.0).max(0.0);
        let ru = 1.0 - sv / 100.0;
        let t = i as f64 * 1e-3;
        let _ = writeln!(shear, "{t},0,{g},{tau},{sv},{ru}");
        for k in 1..=3 {
            let _ = writeln!(
                ms,
                "{t},{g},{k},{},{sv},1.2,1.0,4.4,{}",
                1.5 * tau,
                0.8 * ru
            );
        }
        for (k, z) in [(1, 20.0), (2, 50.0), (3, 80.0)] {
            // half of ideal simple shear (h = 100 mm)
            let ux = 0.5 * g / 100.0 * 100.0 * (1.0 - z / 100.0);
            let _ = writeln!(rings, "{t},{g},{k:02},{z},{ux}");
        }
    }
    std::fs::write(dir.join("shear.csv"), shear).unwrap();
    std::fs::write(dir.join("ms.csv"), ms).unwrap();
    std::fs::write(dir.join("rings.csv"), rings).unwrap();
    let summary = r#"{"seed": 4, "height_m": 0.1, "gamma_final_pct": 10.0, "wall_s": 120.0, "cycles_to_liquefaction": null}"#;
    std::fs::write(dir.join("summary.json"), summary).unwrap();
}

/// The lines of `run` in the document `md`: reproduced / not reproduced / cannot be read.
fn verdicts(md: &str, run: &str) -> String {
    let judged = |v: &str| {
        md.lines()
            .filter(|l| l.contains(&format!("| `{run}` |")) && l.ends_with(v))
            .count()
    };
    format!(
        "{} / {} / {}",
        judged("| reproduced |"),
        judged("| **not reproduced** |"),
        judged("| cannot be read from this run |")
    )
}

#[test]
fn seed_a_collected_run_is_thinned_and_judged() {
    let t = tmp();
    let run = t.path().join("run");
    fake_run(&run);
    let results = t.path().join("runs");
    let doc = t.path().join("validation.md");
    let (r, d) = (results.to_str().unwrap(), doc.to_str().unwrap());
    sheardem_ok(&[
        "validate",
        "--collect",
        run.to_str().unwrap(),
        "--name",
        "mono-s4",
        "--scenario",
        "quick/gravel/mono-100kPa-Dr49",
        "--results",
        r,
        "--out",
        d,
        "--machine",
        "test",
    ]);
    let kept = read_csv(&results.join("mono-s4/shear.csv"));
    assert!(kept.len() > 250 && kept.len() < 320, "{} rows", kept.len());
    let g = |row: &std::collections::HashMap<String, String>| f(row, "gamma_pct");
    // the rows validation numbers are read from survive the thinning
    assert!(
        kept.iter().any(|row| (g(row) - 1.0).abs() < 1e-9),
        "peak row"
    );
    assert!(
        kept.iter().any(|row| (g(row) - 10.0).abs() < 1e-9),
        "last row"
    );
    let ms1 = read_csv(&results.join("mono-s4/ms1.csv"));
    assert!(ms1.iter().all(|row| row["ms"] == "1") && !ms1.is_empty());
    let rings = read_csv(&results.join("mono-s4/rings.csv"));
    let levels: std::collections::BTreeSet<String> =
        rings.iter().map(|row| row["gamma_pct"].clone()).collect();
    assert_eq!(levels.len(), 4, "{levels:?}");
    let prov: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(results.join("mono-s4/run.json")).unwrap())
            .unwrap();
    assert_eq!(prov["seed"], 4);
    assert_eq!(prov["wall_s"], 120.0);
    assert!(prov["command"]
        .as_str()
        .unwrap()
        .contains("quick/gravel/mono-100kPa-Dr49.toml"));

    let md = std::fs::read_to_string(&doc).unwrap();
    let line = |what: &str| {
        md.lines()
            .find(|l| l.contains(what) && l.contains("mono-s4"))
            .unwrap_or_else(|| panic!("no line for {what}:\n{md}"))
            .to_string()
    };
    // peak at 1 %: atan(20 / 82.5) = 13.627 deg against the seed's 10 +- 3
    let peak = line("friction angle at peak, Dr 49");
    assert!(
        peak.contains("13.627") && peak.contains("**not reproduced**"),
        "{peak}"
    );
    // phase transformation at 4 %: atan(14 / 30) = 25.02 deg
    assert!(line("phase transformation, Dr 49").contains("25.017"));
    // the boundary's peak tau is 1 - 1 / 1.5 = 0.333 below MS1's: the seed's 33 %
    let deficit = line("peak tau at the boundary below");
    assert!(
        deficit.contains("0.333") && deficit.contains("| reproduced |"),
        "{deficit}"
    );
    assert!(line("r_u at 10 %: positive").contains("| reproduced |"));
    // rows of other scenarios have no run
    assert!(md.contains("| no committed run | | | not run |"));
    // the scenario has no full-size run: its lines are the quick twin's, counted by verdict
    let quick = verdicts(&md, "mono-s4");
    assert!(!quick.starts_with("0 / 0"), "{quick}");
    let by_scenario = format!("| gravel/mono-100kPa-Dr49 | **none** | - | {quick} |");
    assert!(md.contains(&by_scenario), "no {by_scenario}:\n{md}");

    // the same curves as a C-4 run: its stress ratio almost doubles from 3.75 % (14.5 / 34.4)
    // to 10 % (50 / 60), the strain hardening the seed's C-4 does not show
    sheardem_ok(&[
        "validate",
        "--collect",
        run.to_str().unwrap(),
        "--name",
        "c4-s4",
        "--scenario",
        "steel/C-4",
        "--results",
        r,
        "--out",
        d,
        "--machine",
        "test",
    ]);
    let md = std::fs::read_to_string(&doc).unwrap();
    let hardening = md
        .lines()
        .find(|l| l.contains("no strain hardening") && l.contains("c4-s4"))
        .unwrap_or_else(|| panic!("no hardening line:\n{md}"));
    let value: f64 = hardening.split('|').nth(6).unwrap().trim().parse().unwrap();
    assert!((value - 0.97).abs() < 0.03, "{hardening}");
    assert!(hardening.contains("**not reproduced**"), "{hardening}");
    // a full-size run is named beside its scenario, its lines apart from a quick twin's
    let full = verdicts(&md, "c4-s4");
    let by_scenario = format!("| steel/C-4 | `c4-s4` | {full} | - |");
    assert!(md.contains(&by_scenario), "no {by_scenario}:\n{md}");
}

#[test]
fn collecting_something_that_is_not_a_run_fails_and_writes_nothing() {
    let t = tmp();
    let results = t.path().join("runs");
    let o = sheardem(&[
        "validate",
        "--collect",
        t.path().to_str().unwrap(),
        "--name",
        "x",
        "--scenario",
        "steel/A-1",
        "--results",
        results.to_str().unwrap(),
        "--out",
        t.path().join("v.md").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("summary.json"), "{err}");
    assert!(!results.join("x").exists() && !t.path().join("v.md").exists());
}

/// docs/validation.md is generated: regenerating it from the committed runs gives the same
/// text, so no hand edit and no stale table survives.
#[test]
fn seed_the_committed_validation_document_is_regenerated() {
    let t = tmp();
    let out = t.path().join("validation.md");
    let root = root();
    sheardem_ok(&[
        "validate",
        "--results",
        root.join("validation/runs").to_str().unwrap(),
        "--notes",
        root.join("validation/notes.md").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let committed = std::fs::read_to_string(root.join("docs/validation.md"))
        .expect("docs/validation.md is committed");
    let fresh = std::fs::read_to_string(&out).unwrap();
    // the results folder is named as given; the committed one names it relative to the root
    let fresh = fresh.replace(
        root.join("validation/runs").to_str().unwrap(),
        "validation/runs",
    );
    assert_eq!(
        committed, fresh,
        "run `sheardem validate` and commit docs/validation.md"
    );
}
