//! The lab workflow: measured-data files, synth and compare.
use crate::common::*;
use sheardem::lab::compare::compare;
use sheardem::lab::measured::{parse, Measured, Metadata};

/// A monotonic test: tau rising to a peak at 2 % then softening; sigma'_v falling.
fn curve(scale_tau: impl Fn(f64) -> f64, stress: f64) -> String {
    let mut s = String::from("# synthetic test curve\ngamma_pct,tau_kpa,sigma_v_kpa\n");
    for k in 0..=200 {
        let g = k as f64 * 0.05;
        let tau = 60.0 * (g / 2.0) * (1.0 - g / 2.0).exp() * scale_tau(g);
        let sv = 400.0 - 15.0 * g;
        s += &format!("{g},{},{}\n", tau * stress, sv * stress);
    }
    s
}

fn measured(text: &str) -> Measured {
    Measured {
        samples: parse(text).unwrap(),
        meta: Metadata::default(),
    }
}

#[test]
fn identical_curves_have_zero_error() {
    let m = measured(&curve(|_| 1.0, 1.0));
    let c = compare(&m, &m);
    assert_eq!(c.error, 0.0);
    assert!(c.fails_at.is_empty());
    let peak = c
        .features
        .iter()
        .find(|f| f.name == "tau_peak_kpa")
        .unwrap();
    assert!((peak.measured.unwrap() - 60.0).abs() < 1e-9);
    assert_eq!(peak.rel_error, Some(0.0));
}

#[test]
fn misfit_is_located_and_described() {
    let m = measured(&curve(|_| 1.0, 1.0));
    let s = measured(&curve(
        |g| if (2.0..4.0).contains(&g) { 1.3 } else { 1.0 },
        1.0,
    ));
    let c = compare(&m, &s);
    assert!(c.error > 0.0 && c.channels.sigma_v == 0.0);
    let f = c
        .fails_at
        .iter()
        .find(|f| f.channel == "tau")
        .expect("tau fails somewhere");
    assert!(f.gamma_from_pct >= 1.5 && f.gamma_to_pct <= 4.6, "{f:?}");
    assert!(f.note.contains("tau too high by 30 %"), "{}", f.note);
    let peak = c
        .features
        .iter()
        .find(|f| f.name == "tau_peak_kpa")
        .unwrap();
    assert!((peak.rel_error.unwrap() - 0.3).abs() < 0.01);
}

#[test]
fn error_is_scale_free() {
    let m = measured(&curve(|_| 1.0, 1.0));
    let s = measured(&curve(|g| 1.0 + 0.02 * g, 1.0));
    let m10 = measured(&curve(|_| 1.0, 10.0));
    let s10 = measured(&curve(|g| 1.0 + 0.02 * g, 10.0));
    let (a, b) = (compare(&m, &s).error, compare(&m10, &s10).error);
    assert!(a > 0.0 && ((a - b) / a).abs() < 1e-9, "{a} vs {b}");
}

#[test]
fn bad_measured_files_are_refused_by_line() {
    let t = tmp();
    let sim = write(t.path(), "sim.csv", &curve(|_| 1.0, 1.0));
    let cases = [
        (
            "missing.csv",
            "gamma_pct,tau_kpa\n0,1\n1,2\n".to_string(),
            "sigma_v_kpa",
        ),
        (
            "nan.csv",
            "gamma_pct,tau_kpa,sigma_v_kpa\n0,1,400\n0.1,NaN,399\n".to_string(),
            "line 3",
        ),
        (
            "text.csv",
            "gamma_pct,tau_kpa,sigma_v_kpa\n0,1,400\n0.1,abc,399\n".to_string(),
            "line 3",
        ),
        (
            "order.csv",
            "gamma_pct,tau_kpa,sigma_v_kpa\n0,1,400\n0.5,2,399\n0.2,3,398\n".to_string(),
            "decreases",
        ),
        ("empty.csv", String::new(), "empty"),
        (
            "short.csv",
            "gamma_pct,tau_kpa,sigma_v_kpa\n0,1,400\n0.1,2\n".to_string(),
            "line 3",
        ),
    ];
    for (name, text, needle) in cases {
        let p = write(t.path(), name, &text);
        let o = sheardem(&[
            "compare",
            "--measured",
            p.to_str().unwrap(),
            "--simulated",
            sim.to_str().unwrap(),
        ]);
        assert!(!o.status.success(), "{name} should fail");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle) && err.contains(name), "{name}: {err}");
    }
    // a cyclic file may go back and forth when its sidecar says so
    let p = write(
        t.path(),
        "cyc.csv",
        "cycle,gamma_pct,tau_kpa,sigma_v_kpa\n0,0,1,400\n0,0.5,2,399\n1,0.2,3,398\n",
    );
    write(
        t.path(),
        "cyc.json",
        r#"{"test": "cyclic", "sigma_v0_kpa": 400}"#,
    );
    sheardem_ok(&[
        "compare",
        "--measured",
        p.to_str().unwrap(),
        "--simulated",
        sim.to_str().unwrap(),
        "--json",
    ]);
}

#[test]
fn synth_writes_lab_channels_that_compare_reads() {
    let t = tmp();
    let lab = t.path().join("lab.csv");
    sheardem_ok(&[
        "synth",
        "scenarios/quick/shear_box/steel-box.toml",
        "--out",
        lab.to_str().unwrap(),
        "--noise",
        "0.02",
        "--points",
        "120",
        "--quiet",
    ]);
    let rows = read_csv(&lab);
    assert_eq!(rows.len(), 120);
    for c in [
        "time_s",
        "cycle",
        "gamma_pct",
        "tau_kpa",
        "sigma_v_kpa",
        "ru",
    ] {
        assert!(rows[0].contains_key(c), "missing {c}");
    }
    assert!(!rows[0].contains_key("k"), "only laboratory channels");
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(t.path().join("lab.json")).unwrap()).unwrap();
    assert_eq!(meta["test"].as_str(), Some("monotonic"));
    assert!(meta["sigma_v0_kpa"].as_f64().unwrap() > 100.0);
    // the model run (the scenario's own seed) against the "laboratory" (another packing)
    let run = t.path().join("model");
    sheardem_ok(&[
        "run",
        "scenarios/quick/shear_box/steel-box.toml",
        "--out",
        run.to_str().unwrap(),
        "--quiet",
    ]);
    let out = sheardem_ok(&[
        "compare",
        "--measured",
        lab.to_str().unwrap(),
        "--simulated",
        run.to_str().unwrap(),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let e = v["error"].as_f64().unwrap();
    assert!(e > 0.0 && e < 1.0, "error {e}");
    for k in ["tau", "sigma_v", "ru"] {
        assert!(v["channels"][k].as_f64().is_some());
    }
    assert!(v["features"]
        .as_array()
        .unwrap()
        .iter()
        .all(|f| f.get("rel_error").is_some()));
    assert!(v["fails_at"].is_array());
}

/// The "laboratory" had rough box walls that the model lacks: diagnose must rank that effect
/// first and estimate its friction; calibrate must bring the error down and log every run.
#[test]
fn diagnose_finds_the_missing_effect_and_calibrate_fits_it() {
    let t = tmp();
    let lab = t.path().join("lab.csv");
    let sc = "scenarios/quick/shear_box/steel-box.toml";
    synth_hidden(sc, &lab, "effects.ring_friction.mu=0.2", 0.0);
    let out = t.path().join("diag");
    let json = sheardem_ok(&[
        "diagnose",
        sc,
        "--measured",
        lab.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let d: serde_json::Value = serde_json::from_str(&json).unwrap();
    let ranking = d["ranking"].as_array().unwrap();
    assert_eq!(
        ranking[0]["effect"].as_str(),
        Some("ring_friction"),
        "{json}"
    );
    let explained = ranking[0]["explained"].as_f64().unwrap();
    assert!(explained > 0.3, "explained {explained}");
    let mu = ranking[0]["estimate"]["mu"].as_f64().unwrap();
    assert!(mu > 0.05 && mu < 0.4, "estimate {mu}");
    assert!(d["baseline_error"].as_f64().unwrap() > 0.0);
    // effects that explain little say so
    assert!(ranking
        .iter()
        .skip(1)
        .any(|r| r["why"].as_str().unwrap().contains("explains little")));
    assert!(out.join("diagnose.json").exists());

    let cal = t.path().join("cal");
    let json = sheardem_ok(&[
        "calibrate",
        sc,
        "--measured",
        lab.to_str().unwrap(),
        "--with",
        "ring_friction",
        "--start",
        &format!("{mu}"),
        "--iterations",
        "4",
        "--out",
        cal.to_str().unwrap(),
        "--json",
    ]);
    let c: serde_json::Value = serde_json::from_str(&json).unwrap();
    let (before, after) = (
        c["error_before"].as_f64().unwrap(),
        c["error_after"].as_f64().unwrap(),
    );
    assert!(after < 0.6 * before, "error {before} -> {after}");
    assert_eq!(
        c["history"].as_array().unwrap().len(),
        5,
        "baseline + 4 runs"
    );
    let fitted = c["params"]["mu"].as_f64().unwrap();
    assert!((fitted - 0.2).abs() < 0.1, "fitted mu {fitted}");
    // the calibrated scenario is written beside the runs and loads with the fitted effect
    let next = cal.join("calibrated.toml");
    match sheardem::scenario::load(&next, &[]).unwrap() {
        sheardem::scenario::Scenario::Shear(s) => {
            let mu = s.effects["ring_friction"]["mu"].as_float().unwrap();
            assert!((mu - fitted).abs() <= 1e-12 * fitted, "{mu} vs {fitted}");
        }
        _ => panic!("{} is not a simple-shear scenario", next.display()),
    }

    // the report of the calibration: its best run against the data, the falling error
    sheardem_ok(&[
        "report",
        cal.to_str().unwrap(),
        "--measured",
        lab.to_str().unwrap(),
    ]);
    let html = std::fs::read_to_string(cal.join("report.html")).unwrap();
    let figs = crate::report::figures(&html);
    let hist = &figs["error-history"];
    assert_eq!(hist["data-points"], "10", "{hist:?}");
    let lowest: f64 = hist["data-y-min"].parse().unwrap();
    assert!(
        (lowest - after).abs() <= 1e-9 * after,
        "{lowest} vs {after}"
    );
    assert!(
        html.contains("before calibration"),
        "the baseline run is overlaid"
    );
    crate::report::check_in_browser(&cal.join("report.html"), figs.len());
    // and of the diagnosis: the ranking as bars, ring_friction first
    sheardem_ok(&[
        "report",
        out.to_str().unwrap(),
        "--measured",
        lab.to_str().unwrap(),
    ]);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let figs = crate::report::figures(&html);
    let bars = &figs["effect-ranking"];
    assert_eq!(bars["data-points"], ranking.len().to_string());
    assert!((bars["data-y-max"].parse::<f64>().unwrap() - explained).abs() < 1e-9);
}

/// The issue's bar for one hidden effect, on the small dense box: measurements from another
/// packing with 1.5 % noise and a compliant top cap (2.5e7 N/m) the model lacks. diagnose ranks
/// it first; calibrate, from diagnose's estimate, recovers the stiffness within 25 %, cuts the
/// error at least 3 x and ends within 1.5 x of the floor (the true model on the model's own
/// packing against the same data).
#[test]
fn hidden_compliant_cap_is_ranked_first_and_recovered() {
    let t = tmp();
    let sc = "scenarios/quick/shear_box/lab-box.toml";
    let truth = 2.5e7;
    let lab = t.path().join("lab.csv");
    synth_hidden(
        sc,
        &lab,
        &format!("effects.vertical_compliance.stiffness_n_m={truth}"),
        0.015,
    );
    let d: serde_json::Value = serde_json::from_str(&sheardem_ok(&[
        "diagnose",
        sc,
        "--measured",
        lab.to_str().unwrap(),
        "--out",
        t.path().join("diag").to_str().unwrap(),
        "--json",
    ]))
    .unwrap();
    let first = &d["ranking"][0];
    assert_eq!(first["effect"], "vertical_compliance", "{d}");
    let estimate = first["estimate"]["stiffness_n_m"].as_f64().unwrap();
    let c: serde_json::Value = serde_json::from_str(&sheardem_ok(&[
        "calibrate",
        sc,
        "--measured",
        lab.to_str().unwrap(),
        "--with",
        "vertical_compliance",
        "--start",
        &format!("{estimate}"),
        "--iterations",
        "6",
        "--out",
        t.path().join("cal").to_str().unwrap(),
        "--json",
    ]))
    .unwrap();
    let fitted = c["params"]["stiffness_n_m"].as_f64().unwrap();
    assert!(
        (fitted / truth - 1.0).abs() < 0.25,
        "fitted {fitted:.3e} N/m for {truth:.3e}"
    );
    let (before, after) = (
        c["error_before"].as_f64().unwrap(),
        c["error_after"].as_f64().unwrap(),
    );
    assert!(before > 3.0 * after, "error {before} -> {after}");
    let floor_run = t.path().join("floor");
    sheardem_ok(&[
        "run",
        sc,
        "--out",
        floor_run.to_str().unwrap(),
        "--quiet",
        "--set",
        &format!("effects.vertical_compliance.stiffness_n_m={truth}"),
    ]);
    let floor: serde_json::Value = serde_json::from_str(&sheardem_ok(&[
        "compare",
        "--measured",
        lab.to_str().unwrap(),
        "--simulated",
        floor_run.to_str().unwrap(),
        "--json",
    ]))
    .unwrap();
    let floor = floor["error"].as_f64().unwrap();
    assert!(after < 1.5 * floor, "error after {after} vs floor {floor}");
}

/// Measurements of the model itself (another packing, 1.5 % noise, no hidden effect): the
/// model as it is matches them within the scatter between packings, so diagnose must not
/// claim any effect.
#[test]
fn an_absent_effect_is_not_claimed() {
    let t = tmp();
    let sc = "scenarios/quick/shear_box/lab-box.toml";
    let lab = t.path().join("lab.csv");
    sheardem_ok(&[
        "synth",
        sc,
        "--out",
        lab.to_str().unwrap(),
        "--noise",
        "0.015",
        "--quiet",
    ]);
    let json = sheardem_ok(&[
        "diagnose",
        sc,
        "--measured",
        lab.to_str().unwrap(),
        "--out",
        t.path().join("diag").to_str().unwrap(),
        "--json",
    ]);
    let d: serde_json::Value = serde_json::from_str(&json).unwrap();
    let scatter = d["scatter"].as_f64().unwrap();
    assert!(scatter > 0.0, "{json}");
    for r in d["ranking"].as_array().unwrap() {
        let explained = r["explained"].as_f64().unwrap();
        assert!(
            explained < 0.2,
            "{} claims {explained}: {json}",
            r["effect"]
        );
    }
    assert!(
        d["verdict"].as_str().unwrap().contains("scatter")
            || d["verdict"]
                .as_str()
                .unwrap()
                .contains("no effect in the catalogue"),
        "{json}"
    );
}

#[path = "../examples/load_cell_crosstalk.rs"]
#[allow(dead_code)]
mod load_cell_crosstalk;

/// A user's own effect, not in the catalogue: measurements of the lab box whose vertical load
/// cell picks up the shear force (coefficient 1, another packing, 1.5 % noise). With the
/// built-in catalogue diagnose must say that no catalogued effect explains them well; with
/// the effect registered through the same door it must find it, and calibrate must bring
/// the error down.
#[test]
fn a_users_effect_is_found_once_registered() {
    let t = tmp();
    let w = load_cell_crosstalk::walk(
        &root().join("scenarios/quick/shear_box/lab-box.toml"),
        t.path(),
        1.0,
        0.015,
    )
    .unwrap();
    let top = &w.builtin.ranking[0];
    assert!(
        top.explained < 0.3,
        "{} claims {:.2}: {}",
        top.effect,
        top.explained,
        w.builtin.verdict
    );
    assert!(
        w.builtin
            .verdict
            .contains("no effect in the catalogue explains"),
        "{}",
        w.builtin.verdict
    );
    let names: Vec<&str> = w
        .extended
        .ranking
        .iter()
        .map(|r| r.effect.as_str())
        .collect();
    let at = names
        .iter()
        .position(|n| *n == load_cell_crosstalk::NAME)
        .expect("the registered effect is probed");
    let found = &w.extended.ranking[at];
    let best = w.extended.ranking[0].explained;
    assert!(
        at <= 1 && found.explained >= 0.9 * best && found.explained > 0.1,
        "{names:?}: {} explains {:.2}, the first {best:.2}",
        found.effect,
        found.explained
    );
    let c = &w.calibration;
    assert!(
        c.error_after < 0.75 * c.error_before,
        "error {} -> {}",
        c.error_before,
        c.error_after
    );
}
