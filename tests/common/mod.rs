//! Helpers shared by the integration tests.
#![allow(dead_code)]
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Path of the built `sheardem` binary.
pub fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_sheardem"))
}

/// Repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Run the binary with `args`.
pub fn sheardem(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .current_dir(root())
        .output()
        .expect("run sheardem")
}

/// Run and require success; returns stdout.
pub fn sheardem_ok(args: &[&str]) -> String {
    let o = sheardem(args);
    assert!(
        o.status.success(),
        "sheardem {:?} failed:\n{}",
        args,
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// Rows of a CSV file as maps from column name to field.
pub fn read_csv(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let headers = r.headers().unwrap().clone();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            headers
                .iter()
                .map(String::from)
                .zip(rec.iter().map(String::from))
                .collect()
        })
        .collect()
}

/// Field as f64.
pub fn f(row: &std::collections::HashMap<String, String>, k: &str) -> f64 {
    row[k]
        .parse()
        .unwrap_or_else(|_| panic!("column {k}: {}", row[k]))
}

/// A fresh temporary directory.
pub fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

/// Write a scenario file into `dir` and return its path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Run the binary, require failure with a message naming `needle`, and no panic.
pub fn expect_error(args: &[&str], needle: &str) {
    let o = sheardem(args);
    assert!(!o.status.success(), "{args:?} should fail");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(needle),
        "{args:?}: the message should name `{needle}`:\n{err}"
    );
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{err}"
    );
}

/// Synthesise laboratory measurements of `scenario` into `out` with one hidden effect
/// (`effects.NAME.PARAM=VALUE`), relative `noise` and `points` logged points.
pub fn synth_hidden(scenario: &str, out: &Path, hidden: &str, noise: f64, points: usize) {
    sheardem_ok(&[
        "synth",
        scenario,
        "--out",
        out.to_str().unwrap(),
        "--set",
        hidden,
        "--noise",
        &noise.to_string(),
        "--points",
        &points.to_string(),
        "--quiet",
    ]);
}

/// `sheardem run SCENARIO --out OUT`, then `compare --json` of that run against the
/// measurements `lab`: the comparison's JSON.
pub fn run_and_compare(scenario: &Path, out: &Path, lab: &Path) -> serde_json::Value {
    sheardem_ok(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    compare_json(lab, out)
}

/// `sheardem compare --json` of measurements `lab` against run `out`.
pub fn compare_json(lab: &Path, out: &Path) -> serde_json::Value {
    let json = sheardem_ok(&[
        "compare",
        "--measured",
        lab.to_str().unwrap(),
        "--simulated",
        out.to_str().unwrap(),
        "--json",
    ]);
    serde_json::from_str(&json).unwrap()
}

/// Assert `measured` within relative `tol` of `expected`, printing both and the tolerance:
/// the evidence an analytic, peer or seed test gives (`cargo test -- --nocapture` shows it).
pub fn close(what: &str, measured: f64, expected: f64, tol: f64) {
    let r = (measured - expected).abs() / expected.abs();
    println!(
        "{what}: measured {measured:.6e}, expected {expected:.6e}, relative error {r:.2e} (tolerance {tol:.0e})"
    );
    assert!(
        r < tol,
        "{what}: measured {measured:e}, expected {expected:e}, relative error {r:.3e} above the tolerance {tol:e}"
    );
}

/// Assert that `measured` lies in `[low, high]`, the range a finding of the seed is read as,
/// printing both (a bound may be infinite).
pub fn finding(what: &str, measured: f64, low: f64, high: f64) {
    println!("{what}: measured {measured:.4}, the seed's finding read as [{low}, {high}]");
    assert!(
        measured >= low && measured <= high,
        "{what}: measured {measured}, outside [{low}, {high}]"
    );
}

/// A simple-shear scenario file with `--set` overrides, loaded.
pub fn load_shear(path: &Path, set: &[String]) -> sheardem::scenario::shear::ShearScenario {
    match sheardem::scenario::load(path, set).unwrap() {
        sheardem::scenario::Scenario::Shear(s) => *s,
        _ => panic!("{} is not a simple-shear scenario", path.display()),
    }
}

/// What a diagnosis' ensemble must hold whatever the data: one baseline error a packing, the
/// judged candidates' errors on every packing, growth past the first packings only for a
/// pair they could not tell apart, a pair left undecided only where the ensemble reached
/// its largest size (or a run failed on the way), and the judged candidates first: those
/// that lower the error packing by packing before the rest, each ranked by their log
/// predictive density where the ensemble has three packings or more.
pub fn check_ensemble(d: &sheardem::lab::diagnose::Diagnosis) {
    use sheardem::lab::ensemble::MAX_PACKINGS;
    let e = &d.ensemble;
    let k = e.packings.len();
    assert_eq!(e.baseline_errors.len(), k, "{e:?}");
    for r in d.ranking.iter().filter(|r| !r.ensemble_errors.is_empty()) {
        assert_eq!(r.ensemble_errors.len(), k, "{}: {e:?}", r.effect);
    }
    assert!(k <= MAX_PACKINGS, "{e:?}");
    let judged: Vec<_> = d
        .ranking
        .iter()
        .take_while(|r| !r.ensemble_errors.is_empty())
        .collect();
    assert_eq!(
        judged.len(),
        d.ranking
            .iter()
            .filter(|r| !r.ensemble_errors.is_empty())
            .count(),
        "the judged candidates come first: {:?}",
        d.ranking
    );
    if k >= 3 && !judged.is_empty() {
        let l: Vec<f64> = judged
            .iter()
            .map(|r| {
                r.log_density.unwrap_or_else(|| {
                    panic!(
                        "{} judged on {k} packings with no log density: {e:?}",
                        r.effect
                    )
                })
            })
            .collect();
        // those that lower the error packing by packing first, each group by log density
        let improve: Vec<bool> = judged
            .iter()
            .map(|r| sheardem::lab::ensemble::improves(&r.ensemble_errors, &e.baseline_errors))
            .collect();
        let order: Vec<(bool, f64)> = improve.iter().copied().zip(l.iter().copied()).collect();
        assert!(
            order
                .windows(2)
                .all(|w| (w[0].0 && !w[1].0) || (w[0].0 == w[1].0 && w[0].1 >= w[1].1)),
            "judged not by (improves, log density): {order:?}"
        );
        assert!(e.baseline_log_density.is_some(), "{e:?}");
    }
    if k > 3 {
        assert!(!e.grew_for.is_empty(), "grew for nothing: {e:?}");
    }
    if !e.grew_for.is_empty() && d.failed_runs.is_empty() {
        assert!(
            k > 3,
            "a pair undecided on the first packings, no growth: {e:?}"
        );
    }
    // the scenario's own packings are tried against the best alone
    if let Some(best) = &e.like_nothing_missing {
        assert_eq!(best, &d.ranking[0].effect, "{e:?}");
    }
    // a pair is named against the best, among the judged: undecided at the largest
    // ensemble, or at any size where the measurements' own packing could order it either
    // way (`mistakable`), so a pair before the largest ensemble is no error
    for [first, other] in &e.undecided {
        assert_eq!(
            first, &d.ranking[0].effect,
            "a pair not against the best: {e:?}"
        );
        assert!(
            judged.iter().any(|r| &r.effect == other),
            "{other} named undecided but not judged: {e:?}"
        );
    }
}

/// The study of the lab box (`scenarios/quick/shear_box/lab-box.toml` as it is), made once
/// for the test process: its runs do not depend on the measurements, so the hidden-effect
/// suite and the random draws score one set of probes and packings, each data set through
/// [`sheardem::lab::probe::Study::with_measured`] in a folder of its own. Its folder is in
/// the target's test scratch directory, emptied when the study is made, so no run of an
/// earlier test process is ever taken for one of this one's.
pub fn lab_box_study() -> &'static sheardem::lab::probe::Study {
    static STUDY: std::sync::OnceLock<sheardem::lab::probe::Study> = std::sync::OnceLock::new();
    STUDY.get_or_init(|| host_study("scenarios/quick/shear_box/lab-box.toml", "lab-box-study"))
}

/// The same for the stacked-ring lab host (`scenarios/quick/stacked_ring/lab-rings.toml`).
pub fn lab_rings_study() -> &'static sheardem::lab::probe::Study {
    static STUDY: std::sync::OnceLock<sheardem::lab::probe::Study> = std::sync::OnceLock::new();
    STUDY.get_or_init(|| {
        host_study(
            "scenarios/quick/stacked_ring/lab-rings.toml",
            "lab-rings-study",
        )
    })
}

/// A study of the lab host `scenario` (relative to the root) as it is, in a fresh folder
/// `folder` of the test scratch directory.
fn host_study(scenario: &str, folder: &str) -> sheardem::lab::probe::Study {
    let path = root().join(scenario);
    let work = Path::new(env!("CARGO_TARGET_TMPDIR")).join(folder);
    let _ = std::fs::remove_dir_all(&work);
    // measurements nobody made: each data set comes in through `with_measured`
    let none = sheardem::lab::measured::Measured {
        rings: Vec::new(),
        samples: sheardem::lab::measured::parse(
            "gamma_pct,tau_kpa,sigma_v_kpa\n0,0,100\n1,10,100\n2,20,100\n",
        )
        .unwrap(),
        meta: Default::default(),
    };
    sheardem::lab::probe::Study::new(
        load_shear(&path, &[]),
        path.parent().unwrap(),
        none,
        &work,
        None,
        &mut sheardem::protocol::progress::Progress::silent(),
    )
    .unwrap()
}
