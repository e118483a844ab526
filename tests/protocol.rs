//! Quick scenarios through the command line against the seed's qualitative findings
//! (SPEC section 8). Each run takes one to two minutes; runs are shared between tests.
use crate::common::*;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

type Rows = Vec<HashMap<String, String>>;

pub(crate) struct Run {
    pub(crate) summary: serde_json::Value,
    shear: Rows,
    rings: Rows,
    dir: PathBuf,
}

fn runs() -> &'static Mutex<HashMap<String, &'static OnceLock<Run>>> {
    static RUNS: OnceLock<Mutex<HashMap<String, &'static OnceLock<Run>>>> = OnceLock::new();
    RUNS.get_or_init(|| Mutex::new(HashMap::new()))
}

/// Run a quick scenario once per test binary (keyed by name and arguments); tests that ask
/// for the same run at the same time wait for the first one.
pub(crate) fn quick(name: &str, extra: &[&str]) -> &'static Run {
    let key = format!("{name} {}", extra.join(" "));
    let cell: &'static OnceLock<Run> = runs()
        .lock()
        .unwrap()
        .entry(key.clone())
        .or_insert_with(|| Box::leak(Box::new(OnceLock::new())));
    cell.get_or_init(|| {
        // the arguments name the folder, cut to what a file name may hold (255 bytes) with
        // a hash of the whole key, so that two long argument lists never share one
        let mut folder = key.replace(['/', ' ', '='], "_");
        if folder.len() > 160 {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            key.hash(&mut h);
            let head: String = folder.chars().take(120).collect();
            folder = format!("{head}-{:016x}", h.finish());
        }
        let dir =
            std::env::temp_dir().join(format!("sheardem-test-{}-{folder}", std::process::id()));
        let scenario = format!("scenarios/quick/{name}.toml");
        let mut args = vec![
            "run",
            scenario.as_str(),
            "--out",
            dir.to_str().unwrap(),
            "--force",
            "--quiet",
        ];
        args.extend_from_slice(extra);
        sheardem_ok(&args);
        let summary =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        Run {
            summary,
            shear: read_csv(&dir.join("shear.csv")),
            rings: read_csv(&dir.join("rings.csv")),
            dir,
        }
    })
}

/// (z_mm, ux_mm) of every ring at the last output row, and the bottom cap's displacement.
fn final_profile(r: &Run) -> (Vec<(f64, f64)>, f64) {
    let t = r.rings.last().unwrap()["time_s"].clone();
    let prof: Vec<(f64, f64)> = r
        .rings
        .iter()
        .filter(|row| row["time_s"] == t)
        .map(|row| (f(row, "z_mm"), f(row, "ux_mm")))
        .collect();
    let last = r.shear.last().unwrap();
    let cap = f(last, "gamma_pct") / 100.0 * r.summary["height_m"].as_f64().unwrap() * 1e3;
    (prof, cap)
}

#[test]
fn seed_a5_follows_simple_shear_while_a1_has_gaps_at_the_caps() {
    // spheres glued to the caps; the rings follow a straight line
    let a5 = quick("steel/A-5", &[]);
    let (prof, cap) = final_profile(a5);
    let h = a5.summary["height_m"].as_f64().unwrap() * 1e3;
    // ideal simple shear: ux = cap (1 - z / H); misfit as RMS over the cap displacement
    let misfit = (prof
        .iter()
        .map(|(z, u)| (u - cap * (1.0 - z / h)).powi(2))
        .sum::<f64>()
        / prof.len() as f64)
        .sqrt()
        / cap;
    finding(
        "A-5 ring profile misfit, of the cap's displacement",
        misfit,
        0.0,
        0.12,
    );
    // free rings and low cap friction; spheres slide at the caps, the lowest ring lags
    let a1 = quick("steel/A-1", &[]);
    let (prof, cap) = final_profile(a1);
    let lowest = prof.iter().min_by(|a, b| a.0.total_cmp(&b.0)).unwrap().1;
    let gap = (cap - lowest) / cap;
    finding(
        "A-1 gap at the bottom cap, of its displacement",
        gap,
        0.3,
        f64::INFINITY,
    );
    // the "actual" strain through the free rings: nearly the imposed one in A-5, a fraction
    // of it in A-1
    let ratio = |r: &Run| {
        let last = r.shear.last().unwrap();
        f(last, "gamma_actual_pct") / f(last, "gamma_pct")
    };
    assert!(ratio(a5) > 0.75, "A-5 strain ratio {}", ratio(a5));
    // the caps hold their glued spheres: what that takes belongs to the caps' shear forces, so
    // top and bottom agree once shear is under way and the held spheres are not out of balance
    // (counted as loose spheres they read 1.06 and 0.25)
    let tb = a5.summary["top_bottom_difference"].as_f64().unwrap();
    let ub = a5.summary["unbalanced_ratio_mean"].as_f64().unwrap();
    assert!(tb < 0.2, "A-5 top/bottom difference {tb}");
    assert!(ub < 3e-3, "A-5 unbalanced ratio {ub}");
    assert!(
        ratio(a1) < 0.6 * ratio(a5),
        "A-1 strain ratio {} vs A-5 {}",
        ratio(a1),
        ratio(a5)
    );
}

fn ru_max(r: &Run) -> f64 {
    r.shear
        .iter()
        .map(|row| f(row, "ru"))
        .fold(f64::MIN, f64::max)
}

#[test]
fn seed_dense_gravel_dilates_without_softening() {
    let r = quick("gravel/mono-100kPa-Dr87", &[]);
    let last = r.shear.last().unwrap();
    finding(
        "dense gravel: r_u at the end",
        f(last, "ru"),
        f64::NEG_INFINITY,
        -0.2,
    );
    let peak = r.summary["tau_peak_kpa"].as_f64().unwrap();
    assert!(
        f(last, "tau_kpa") > 0.95 * peak,
        "softened: {} of peak {peak}",
        f(last, "tau_kpa")
    );
    // the consolidated void ratio hits its target
    let e = r.summary["void_ratio_consolidated"].as_f64().unwrap();
    let t = r.summary["void_ratio_target"].as_f64().unwrap();
    assert!(
        (e - t).abs() <= 0.002 + 1e-12,
        "void ratio {e} vs target {t}"
    );
}

/// The quick loose twin contracts first (positive r_u) and softens after an early peak while
/// it contracts, then passes a phase transformation into dilation, as the seed's loose
/// specimens do.
#[test]
fn seed_loose_gravel_builds_pore_pressure_then_transforms() {
    let r = quick("gravel/mono-100kPa-Dr49", &[]);
    let dense = quick("gravel/mono-100kPa-Dr87", &[]);
    assert!(ru_max(r) > 0.1, "largest r_u {}", ru_max(r));
    // while it contracts (up to the largest r_u) the shear stress passes a peak and falls
    // back: the largest drop below the running maximum, once that maximum is above 5 % of
    // sigma'_v0 (the dense twin dilates from the start and has no such phase)
    let sigma0 = r.summary["sigma_v0_kpa"].as_f64().unwrap();
    let contracting = r
        .shear
        .iter()
        .position(|row| f(row, "ru") == ru_max(r))
        .unwrap();
    let (mut top, mut drop) = (f64::MIN, 0.0f64);
    for row in &r.shear[..=contracting] {
        let tau = f(row, "tau_kpa");
        top = top.max(tau);
        if top > 0.05 * sigma0 {
            drop = drop.max(1.0 - tau / top);
        }
    }
    assert!(
        drop > 0.05,
        "no softening after a peak while contracting: largest drop {:.1} %",
        100.0 * drop
    );
    let last = f(r.shear.last().unwrap(), "ru");
    assert!(
        last < ru_max(r) - 0.1,
        "no phase transformation: r_u {last} at the end"
    );
    // the dense twin never contracts as much
    assert!(
        ru_max(dense) < ru_max(r),
        "dense {} vs loose {}",
        ru_max(dense),
        ru_max(r)
    );
}

/// Stress-controlled cycles at CSR 0.095 on the loose twin: pore pressure accumulates cycle
/// after cycle until the specimen liquefies (3.75 % single-amplitude strain) within the
/// seed's range of cycles, with r_u above 0.7.
#[test]
fn seed_cyclic_loose_gravel_liquefies() {
    let r = quick("gravel/cyclic-100kPa-Dr49", &[]);
    let ru_at = |c: u64| {
        r.shear
            .iter()
            .filter(|row| row["cycle"].parse::<u64>().unwrap() == c)
            .map(|row| f(row, "ru"))
            .fold(f64::MIN, f64::max)
    };
    assert_eq!(
        r.summary["stopped_because"].as_str(),
        Some("liquefaction"),
        "r_u {} after the last cycle",
        ru_max(r)
    );
    let n = r.summary["cycles_to_liquefaction"].as_u64().unwrap();
    // the seed: 4 to 7 cycles; the quick twin at e = 0.7410 takes 7 (seed 1)
    finding(
        "loose cyclic gravel: cycles to liquefaction",
        n as f64,
        3.0,
        8.0,
    );
    let last = r.shear.last().unwrap();
    assert!(f(last, "gamma_pct").abs() >= 3.75 - 1e-9);
    finding(
        "loose cyclic gravel: largest r_u",
        ru_max(r),
        0.7,
        f64::INFINITY,
    );
    let cycles = last["cycle"].parse::<u64>().unwrap();
    // the report of a cyclic run has its loops and r_u per cycle, one point per cycle begun
    sheardem_ok(&["report", r.dir.to_str().unwrap()]);
    let html = std::fs::read_to_string(r.dir.join("report.html")).unwrap();
    let figs = crate::report::figures(&html);
    assert_eq!(figs["ru-cycles"]["data-points"], (cycles + 1).to_string());
    assert!(html.contains("cyclic loops"));
    // r_u grows cycle after cycle (the largest r_u of each cycle never falls back by more
    // than 0.01)
    for c in 1..cycles {
        assert!(
            ru_at(c + 1) > ru_at(c) - 0.01,
            "r_u fell from {} in cycle {c} to {}",
            ru_at(c),
            ru_at(c + 1)
        );
    }
}

/// A CSR at which the quick loose twin liquefies within its first cycles, so that the test
/// of going on past liquefaction shears a few cycles, not the seed's seven.
const FAST_CSR: &str = "shear.csr=0.2";

#[test]
fn a_cyclic_test_goes_on_past_liquefaction_when_asked() {
    // the liquefying twin's consolidated specimen sheared again at a higher CSR: once to
    // liquefaction, and once with shear.stop_at_liquefaction = false, which must be the same
    // test up to liquefaction, then go on
    let r = quick("gravel/cyclic-100kPa-Dr49", &[]);
    let t = tmp();
    let shear = |name: &str, set: &[String]| -> (serde_json::Value, Rows) {
        let dir = t.path().join(name);
        std::fs::create_dir_all(dir.join("checkpoints")).unwrap();
        std::fs::copy(
            r.dir.join("checkpoints/consolidated.ckpt"),
            dir.join("checkpoints/consolidated.ckpt"),
        )
        .unwrap();
        let mut args = vec![
            "run",
            "scenarios/quick/gravel/cyclic-100kPa-Dr49.toml",
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
            "--resume",
            "--set",
            FAST_CSR,
        ];
        for kv in set {
            args.extend(["--set", kv.as_str()]);
        }
        sheardem_ok(&args);
        let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        (
            serde_json::from_str(&summary).unwrap(),
            read_csv(&dir.join("shear.csv")),
        )
    };
    let (stop, stopped) = shear("stop", &[]);
    assert_eq!(stop["stopped_because"].as_str(), Some("liquefaction"));
    let n = stop["cycles_to_liquefaction"].as_u64().unwrap();
    // a cycle past the stopping run's liquefaction
    let (s, on) = shear(
        "on",
        &[
            "shear.stop_at_liquefaction=false".to_string(),
            format!("shear.max_cycles={}", n + 1),
        ],
    );
    assert_eq!(s["cycles_to_liquefaction"].as_u64(), Some(n));
    let why = s["stopped_because"].as_str().unwrap();
    assert!(why == "cycle_limit" || why == "target_strain", "{why}");
    let last = on.last().unwrap();
    assert!(last["cycle"].parse::<u64>().unwrap() + 1 > n || why == "target_strain");
    assert!(
        on.len() > stopped.len(),
        "{} rows, {}",
        on.len(),
        stopped.len()
    );
    // every row before the stop row of the stopping run is the same
    let k = stopped.len() - 1;
    assert!(on[..k] == stopped[..k], "the runs part before liquefaction");
}

#[test]
fn shear_box_scenario_runs_with_rigid_walls() {
    let r = quick("shear_box/steel-box", &[]);
    assert_eq!(r.summary["particles"].as_u64(), Some(600));
    assert_eq!(r.summary["stopped_because"].as_str(), Some("target_strain"));
    // the loose box liquefies by 0.4 % (its logged peak is about 4.4 kPa); caps that did not
    // grip would leave it near zero
    let peak = r.summary["tau_peak_kpa"].as_f64().unwrap();
    assert!(peak > 2.0, "the box transmits shear: peak {peak} kPa");
    let logged = r
        .shear
        .iter()
        .map(|row| f(row, "tau_kpa").abs())
        .fold(0.0, f64::max);
    assert_eq!(peak, logged, "the summary's peak is the logged curve's");
    // the walls normal to x ride along: their displacement is half the cap's
    let (prof, cap) = final_profile(r);
    let xwall = prof.iter().map(|p| p.1).fold(f64::MIN, f64::max);
    assert!(
        (xwall / cap - 0.5).abs() < 0.02,
        "x-walls moved {xwall} mm for a cap {cap} mm"
    );
    // ParaView snapshots: a series file and binary legacy VTK frames of the right size
    let pvd = std::fs::read_to_string(r.dir.join("vtk/particles.pvd")).unwrap();
    let frames = pvd.matches("<DataSet").count();
    assert!(
        frames >= 3,
        "{frames} frames for 2 % strain at 1 % intervals"
    );
    let vtk = std::fs::read(r.dir.join("vtk/particles_0000.vtk")).unwrap();
    let head = String::from_utf8_lossy(&vtk[..200]);
    assert!(
        head.contains("BINARY") && head.contains("POINTS 600 double"),
        "{head}"
    );
    // points, vertices, 2 scalars and 3 vectors of 600 particles, plus headers
    let payload = 600 * (3 * 8 + 8 + 8 + 8 + 3 * 3 * 8);
    assert!(
        vtk.len() > payload && vtk.len() < payload + 600,
        "{} bytes",
        vtk.len()
    );
    assert!(r.dir.join("vtk/walls_0000.vtk").exists());
}

#[test]
fn a_rerun_with_the_same_seed_repeats_the_run_to_the_bit() {
    // a run stopped at 0.3 % on one thread against the whole quick run (its own process, all
    // cores): the same preparation, and the same rows up to the shorter run's stop row. A
    // 1,000-sphere specimen steps on one thread whatever --threads says; the parallel stage
    // is held to the serial bits in ringpack.rs
    let a = quick(
        "steel/A-1",
        &["--set", "shear.target_strain_pct=0.3", "--threads", "1"],
    );
    let b = quick("steel/A-1", &[]);
    let lines = |r: &Run, file: &str| -> Vec<String> {
        std::fs::read_to_string(r.dir.join(file))
            .unwrap()
            .lines()
            .map(String::from)
            .collect()
    };
    assert!(
        lines(a, "consolidation.csv") == lines(b, "consolidation.csv"),
        "consolidation.csv differs between reruns"
    );
    let stop = a.shear.last().map(|row| f(row, "gamma_pct")).unwrap();
    assert!(stop >= 0.3 && b.shear.len() > a.shear.len());
    for file in ["shear.csv", "rings.csv"] {
        // every row logged before the shorter run's stop
        let (x, y) = (lines(a, file), lines(b, file));
        let before: Vec<&String> = x
            .iter()
            .filter(|l| {
                let g = l.split(',').nth(if file == "shear.csv" { 2 } else { 1 });
                g.and_then(|g| g.parse::<f64>().ok())
                    .is_none_or(|g| g < stop)
            })
            .collect();
        assert!(before.len() > 3, "{file}: {} rows", before.len());
        assert!(
            before.iter().zip(&y).all(|(p, q)| *p == q),
            "{file} differs between reruns"
        );
    }
    // and the contract's first columns are there
    let header: Vec<&String> = a.shear[0].keys().collect();
    for c in [
        "time_s",
        "cycle",
        "gamma_pct",
        "tau_kpa",
        "sigma_v_kpa",
        "ru",
    ] {
        assert!(header.iter().any(|h| *h == c), "shear.csv lacks {c}");
    }
    for k in [
        "particles",
        "void_ratio_consolidated",
        "height_m",
        "sigma_v0_kpa",
        "steps",
        "wall_s",
        "cycles_to_liquefaction",
        "stopped_because",
    ] {
        assert!(a.summary.get(k).is_some(), "summary.json lacks {k}");
    }
}

/// The specimen's mean stress from its contacts equals what the caps feel: sigma_zz from
/// the Love-Weber sum over all contacts against the mean of the top and bottom cap stresses
/// (they differ by the specimen's weight) on the consolidated specimen at rest.
#[test]
fn contact_stress_of_the_specimen_matches_the_caps() {
    let r = quick("steel/A-1", &[]);
    let row = &r.shear[0];
    let caps = 0.5 * (f(row, "sigma_v_kpa") + f(row, "sigma_v_bottom_kpa"));
    let contacts = f(row, "szz_contacts_kpa");
    assert!(
        ((contacts - caps) / caps).abs() < 0.02,
        "contacts {contacts} kPa, caps {caps} kPa"
    );
    // and the weight makes the bottom cap carry more than the top
    assert!(f(row, "sigma_v_bottom_kpa") > f(row, "sigma_v_kpa"));
}

/// A quick gravel run writes every output of the contract, and its measurement spheres see
/// the stress the caps see.
#[test]
fn quick_gravel_run_writes_every_output_and_measurement_spheres() {
    let r = quick("gravel/mono-100kPa-Dr87", &[]);
    for file in [
        "shear.csv",
        "consolidation.csv",
        "rings.csv",
        "ms.csv",
        "ms_uniformity.csv",
        "ms_layout.csv",
        "summary.json",
        "vtk/particles.pvd",
        "vtk/walls.pvd",
        "vtk/particles_0000.vtk",
        "checkpoints/consolidated.ckpt",
    ] {
        assert!(r.dir.join(file).exists(), "{file} missing");
    }
    let ms = read_csv(&r.dir.join("ms.csv"));
    let text = std::fs::read_to_string(r.dir.join("ms.csv")).unwrap();
    assert!(text.starts_with(
        "time_s,gamma_pct,ms,void_ratio,sxx_kpa,syy_kpa,szz_kpa,sxy_kpa,sxz_kpa,syz_kpa,coordination"
    ));
    // thirteen spheres on every shear row
    assert_eq!(ms.len(), 13 * r.shear.len());
    let first: Vec<_> = ms.iter().take(13).collect();
    for (k, row) in first.iter().enumerate() {
        assert_eq!(row["ms"], (k + 1).to_string());
        let n = f(row, "porosity");
        assert!(n > 0.2 && n < 0.6, "MS{} porosity {n}", k + 1);
        assert!(f(row, "particles") >= 3.0, "MS{} is empty", k + 1);
    }
    // the core carries the vertical stress the top cap measures (within the scatter of a
    // sphere holding a few dozen grains)
    let sv0 = f(&r.shear[0], "sigma_v_kpa");
    let szz: f64 = first.iter().map(|row| f(row, "szz_kpa")).sum::<f64>() / 13.0;
    assert!(
        (szz - sv0).abs() < 0.35 * sv0,
        "mean sigma_zz of MS1-MS13 {szz} kPa vs the cap's {sv0} kPa"
    );
    // pore pressure ratios start at zero and the non-uniformity table has one row per shear row
    assert!(f(first[0], "ru_zz").abs() < 1e-12);
    let uni = read_csv(&r.dir.join("ms_uniformity.csv"));
    assert_eq!(uni.len(), r.shear.len());
    assert!(f(&uni[0], "szz_kpa") > 0.0);
}

/// The void-ratio targeting grows the radii once and starts every try from that packing
/// (nothing in the expansion depends on the preparation friction it searches): the try it
/// keeps must be the very preparation one try at that friction makes, row for row.
#[test]
fn a_targeting_try_is_the_preparation_one_try_at_its_friction_makes() {
    let t = tmp();
    let sc = "scenarios/quick/steel/A-1.toml";
    let small = [
        "--set",
        "specimen.count=300",
        "--set",
        "consolidation.sigma_v_kpa=100",
    ];
    let prepare = |dir: &str, set: &[&str]| -> serde_json::Value {
        let out = t.path().join(dir);
        let mut args = vec![
            "prepare",
            sc,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--threads",
            "1",
        ];
        args.extend(small);
        args.extend(set);
        sheardem_ok(&args);
        serde_json::from_str(&std::fs::read_to_string(out.join("prepare.json")).unwrap()).unwrap()
    };
    // a target no try reaches, so that the second try (half the friction, denser) is kept
    let two = prepare(
        "two",
        &[
            "--set",
            "consolidation.target_void_ratio=0.3",
            "--set",
            "consolidation.max_tries=2",
        ],
    );
    assert_eq!(two["preparation_tries"].as_u64(), Some(2), "{two}");
    let mu = two["preparation_friction"].as_f64().unwrap();
    let first = format!("preparation.friction={mu}");
    let one = prepare(
        "one",
        &["--set", &first, "--set", "consolidation.max_tries=1"],
    );
    assert_ne!(
        mu,
        load_shear(&root().join(sc), &[]).preparation.friction,
        "the first try was kept: {two}"
    );
    for key in [
        "void_ratio_consolidated",
        "steps",
        "expansion",
        "coordination",
    ] {
        assert_eq!(two[key], one[key], "{key}: {two} vs {one}");
    }
    let rows = |d: &str| std::fs::read(t.path().join(d).join("consolidation.csv")).unwrap();
    assert!(rows("two") == rows("one"), "the consolidations differ");
}
