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
        rings: Vec::new(),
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

/// A diagnosis names at least one effect: `--effects 0` is refused, naming the flag, before
/// any run is made or any file written.
#[test]
fn diagnose_refuses_zero_effects() {
    let t = tmp();
    let out = t.path().join("diag");
    expect_error(
        &[
            "diagnose",
            "scenarios/quick/shear_box/lab-box.toml",
            "--measured",
            t.path().join("none.csv").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--effects",
            "0",
        ],
        "--effects 0",
    );
    assert!(!out.exists(), "{} was made", out.display());
}

#[test]
fn calibrate_refuses_a_start_and_a_diagnosis_to_start_from() {
    let t = tmp();
    let out = t.path().join("cal");
    expect_error(
        &[
            "calibrate",
            "scenarios/quick/shear_box/lab-box.toml",
            "--measured",
            t.path().join("none.csv").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--with",
            "ring_friction",
            "--start",
            "0.2",
            "--from",
            t.path().join("diagnose.json").to_str().unwrap(),
        ],
        "--from",
    );
    assert!(!out.exists(), "{} was made", out.display());
}

/// The model with an effect that acts only in shear added (the next step of a diagnosis of
/// several effects) shears the base study's consolidated specimens, none prepared again,
/// keeps copies in its own folder, and scores what a study of it prepared from nothing
/// scores; with a knob over a key that acts before shear it is prepared anew.
#[test]
fn a_study_on_top_of_an_effect_in_shear_shares_the_consolidated_specimens() {
    use sheardem::lab::probe::{Study, StudyRun};
    use sheardem::protocol::progress::Progress;
    use std::sync::Arc;
    let t = tmp();
    let path = root().join("scenarios/quick/shear_box/steel-box.toml");
    let dir = path.parent().unwrap();
    let load = |extra: &[&str]| {
        let mut set = vec!["shear.target_strain_pct=0.2".to_string()];
        set.extend(extra.iter().map(|s| s.to_string()));
        load_shear(&path, &set)
    };
    let m = measured(&curve(|_| 1.0, 1.0));
    let study = |extra: &[&str], folder: &str| {
        Study::new(
            load(extra),
            dir,
            m.clone(),
            &t.path().join(folder),
            None,
            &mut Progress::silent(),
        )
        .unwrap()
    };
    let base = study(&[], "base");
    let with = ["effects.vertical_compliance.stiffness_n_m=1e7"];
    let top = base
        .on_top(load(&with), &t.path().join("top"), &mut Progress::silent())
        .unwrap();
    assert!(Arc::ptr_eq(&base.specimen, &top.specimen));
    let other = base.ensemble_seeds(2)[1];
    let runs = [
        StudyRun::AsIs {
            tag: "as-is".into(),
        },
        StudyRun::Packing { seed: other },
    ];
    let on_top: Vec<f64> = runs
        .iter()
        .map(|r| top.score_run(r).unwrap().error)
        .collect();
    for f in [
        "consolidated.ckpt".to_string(),
        format!("consolidated-{other}.ckpt"),
    ] {
        assert!(t.path().join("top/checkpoints").join(&f).is_file(), "{f}");
    }
    let fresh = study(&with, "fresh");
    let anew: Vec<f64> = runs
        .iter()
        .map(|r| fresh.score_run(r).unwrap().error)
        .collect();
    assert_eq!(
        on_top.iter().map(|e| e.to_bits()).collect::<Vec<_>>(),
        anew.iter().map(|e| e.to_bits()).collect::<Vec<_>>(),
        "on top {on_top:?}, prepared anew {anew:?}"
    );
    assert!(on_top[0] > 0.0 && on_top[0].is_finite());
    let knob = base
        .on_top(
            load(&["device.cap_friction=0.2"]),
            &t.path().join("knob"),
            &mut Progress::silent(),
        )
        .unwrap();
    assert!(!Arc::ptr_eq(&base.specimen, &knob.specimen));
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
    let v = run_and_compare(
        &root().join("scenarios/quick/shear_box/steel-box.toml"),
        &t.path().join("model"),
        &lab,
    );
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
    assert!(v["channels"].get("k").is_none(), "no K in the measurements");
    // asked for K, the logger adds its column and leaves the stresses as they were; compare
    // then averages over four channels, the three as before and K
    let lab_k = t.path().join("lab-k.csv");
    sheardem_ok(&[
        "synth",
        "scenarios/quick/shear_box/steel-box.toml",
        "--out",
        lab_k.to_str().unwrap(),
        "--noise",
        "0.02",
        "--points",
        "120",
        "--log-k",
        "--quiet",
    ]);
    let with_k = read_csv(&lab_k);
    for (a, b) in rows.iter().zip(&with_k) {
        assert_eq!(a["tau_kpa"], b["tau_kpa"]);
        assert_eq!(a["sigma_v_kpa"], b["sigma_v_kpa"]);
        let k: f64 = b["k"].parse().unwrap();
        // sigma'_r over a sigma'_v that this box's liquefaction brings near zero
        assert!(k > 0.0 && k.is_finite(), "K {k}");
    }
    let json = sheardem_ok(&[
        "compare",
        "--measured",
        lab_k.to_str().unwrap(),
        "--simulated",
        t.path().join("model").to_str().unwrap(),
        "--json",
    ]);
    let w: serde_json::Value = serde_json::from_str(&json).unwrap();
    let ch = |v: &serde_json::Value, c: &str| v["channels"][c].as_f64().unwrap();
    for c in ["tau", "sigma_v", "ru"] {
        assert_eq!(ch(&v, c), ch(&w, c), "{c} compared as before");
    }
    let ek = ch(&w, "k");
    assert!(ek > 0.0 && ek.is_finite(), "K's error {ek}");
    let four = (ch(&v, "tau") + ch(&v, "sigma_v") + ch(&v, "ru") + ek) / 4.0;
    let e4 = w["error"].as_f64().unwrap();
    assert!(
        (e4 - four).abs() < 1e-12 * four,
        "error {e4}, mean of four {four}"
    );
}

/// The "laboratory" had rough box walls that the model lacks: calibrate, started where the
/// user says, fits their friction from the command line, logs every run, writes the
/// calibrated scenario beside them, and the report shows the falling error.
#[test]
fn calibrate_fits_a_friction_from_the_command_line() {
    let t = tmp();
    let lab = t.path().join("lab.csv");
    let sc = "scenarios/quick/shear_box/steel-box.toml";
    synth_hidden(sc, &lab, "device.ring_friction=0.2", 0.0, 300);
    let cal = t.path().join("cal");
    let json = sheardem_ok(&[
        "calibrate",
        sc,
        "--measured",
        lab.to_str().unwrap(),
        "--with",
        "ring_friction",
        "--start",
        "0.15",
        "--iterations",
        "4",
        "--interval-rounds",
        "1",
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
    // the baseline, 4 points, the surrogate's minimum unless it was one of them, and at most
    // the one round of two the interval was allowed at its edges, each on three packings,
    // each that ran with the scatter between its packings
    let history = c["history"].as_array().unwrap();
    assert!(
        (5..=8).contains(&history.len()),
        "baseline + 4 points (+ 1) (+ up to 2 for the interval): {}",
        history.len()
    );
    assert!(history
        .iter()
        .all(|h| h["errors"].as_array().unwrap().len() == 3));
    assert!(
        history
            .iter()
            .all(|h| h.get("failed").is_some() || h["scatter"].as_f64().is_some()),
        "{history:?}"
    );
    let [lo, hi] = [0, 1].map(|i| c["interval"]["mu"][i].as_f64().unwrap());
    assert!(lo < hi, "interval {lo} .. {hi}");
    let fitted = c["params"]["mu"].as_f64().unwrap();
    eprintln!(
        "ring friction 0.2 hidden: fitted {fitted:.4} (interval {lo:.4} .. {hi:.4}), error {before:.4} -> {after:.4}"
    );
    assert!(lo <= fitted && fitted <= hi);
    // this loose box liquefies by 0.6 % and its error jumps with the friction (the tutorial
    // shows 0.087, 0.212, 0.171 at 0.099, 0.085, 0.124), so the fit is only asked to stay in
    // the range of a rough wall; the lab box's suites ask the truth inside the interval
    assert!(fitted > 0.05 && fitted < 0.4, "fitted mu {fitted}");
    // the calibrated scenario is written beside the runs and loads with the fitted friction,
    // under its one name, the scenario key
    let next = cal.join("calibrated.toml");
    match sheardem::scenario::load(&next, &[]).unwrap() {
        sheardem::scenario::Scenario::Shear(s) => {
            let mu = s.device.ring_friction;
            assert!((mu - fitted).abs() <= 1e-12 * fitted, "{mu} vs {fitted}");
            assert!(!s.effects.contains_key("ring_friction"));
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
    assert_eq!(
        hist["data-points"],
        (2 * history.len()).to_string(),
        "{hist:?}"
    );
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
}

/// The loop end to end from the command line, and the sixth effect of the hidden-effect bar,
/// on the host where its signature stands out: the seed's friction schedule hidden in
/// measurements of the wide, smooth lab box (another packing, 1.5 % noise). `diagnose` must
/// rank it first and say of others that they explain little; `calibrate`, switching it on,
/// must cut the error at least 3 x; the calibrated scenario it writes, run and compared
/// against the same data, is the floor (the true model on the model's own packing), and
/// calibrate's error must be within 1.5 x of it. On the 400-sphere box the same data come
/// second behind rolling resistance and the true model cuts the error 2.2 x: that box's
/// packing scatter is as large as the signature.
#[test]
#[ignore = "by hand, 14 min alone on 2 cores: cargo test --workspace --release -- --ignored"]
fn the_loop_from_the_command_line_finds_the_friction_schedule_in_the_wide_box() {
    let t = tmp();
    let sc = "scenarios/quick/shear_box/lab-box-wide.toml";
    let lab_csv = t.path().join("lab.csv");
    synth_hidden(
        sc,
        &lab_csv,
        "effects.friction_schedule.enabled=true",
        0.015,
        200,
    );
    let lab = lab_csv.to_str().unwrap();
    let out = t.path().join("diag");
    let json = sheardem_ok(&[
        "diagnose",
        sc,
        "--measured",
        lab,
        "--out",
        out.to_str().unwrap(),
        "--json",
        "--quiet",
    ]);
    let d: serde_json::Value = serde_json::from_str(&json).unwrap();
    let ranking = d["ranking"].as_array().unwrap();
    let shares: Vec<String> = ranking
        .iter()
        .map(|r| format!("{} {:.3}", r["effect"], r["explained"].as_f64().unwrap()))
        .collect();
    let (baseline, scatter) = (
        d["baseline_error"].as_f64().unwrap(),
        d["scatter"].as_f64().unwrap(),
    );
    eprintln!("baseline {baseline:.4}, scatter {scatter:.4}: {shares:?}");
    assert_eq!(
        ranking[0]["effect"].as_str(),
        Some("friction_schedule"),
        "{shares:?}"
    );
    let explained = ranking[0]["explained"].as_f64().unwrap();
    assert!(explained > 0.5, "{shares:?}");
    assert!(scatter > 0.0 && scatter < baseline, "{json}");
    // effects that explain little say so
    assert!(ranking
        .iter()
        .skip(1)
        .any(|r| r["why"].as_str().unwrap().contains("explains little")));
    assert!(out.join("diagnose.json").exists());

    // calibrate into the diagnosis' directory, as the README's loop does: it makes only the
    // runs the diagnosis did not (the scenario as it is on the model's packing is the
    // diagnosis' baseline, so no `calibrate-before` of its own)
    let cal = out.clone();
    let json = sheardem_ok(&[
        "calibrate",
        sc,
        "--measured",
        lab,
        "--with",
        "friction_schedule",
        "--out",
        cal.to_str().unwrap(),
        "--json",
        "--quiet",
    ]);
    let c: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(
        !cal.join("calibrate-before").exists(),
        "the diagnosis' baseline was run again"
    );
    // the model's packing is the first of calibrate's ensemble and diagnose's baseline
    let (before, after) = (
        c["model_error_before"].as_f64().unwrap(),
        c["model_error_after"].as_f64().unwrap(),
    );
    assert!(
        (before - baseline).abs() <= 1e-12 * baseline,
        "{before} vs {baseline}"
    );
    let (mean_before, mean_after) = (
        c["error_before"].as_f64().unwrap(),
        c["error_after"].as_f64().unwrap(),
    );
    assert!(
        mean_before >= 3.0 * mean_after,
        "ensemble error {mean_before} -> {mean_after}"
    );
    assert!(before >= 3.0 * after, "error {before} -> {after}");
    // the next run starts from the calibrated scenario: run as it is written, it is the true
    // model on the model's own packing, and its error against the data is the floor
    let next = cal.join("calibrated.toml");
    match sheardem::scenario::load(&next, &[]).unwrap() {
        sheardem::scenario::Scenario::Shear(s) => {
            let on = &s.effects["friction_schedule"]["enabled"];
            assert_eq!(on.as_bool(), Some(true), "{}", next.display());
        }
        _ => panic!("{} is not a simple-shear scenario", next.display()),
    }
    let floor = run_and_compare(&next, &t.path().join("next"), &lab_csv)["error"]
        .as_f64()
        .unwrap();
    eprintln!("error {before:.4} -> {after:.4}, floor {floor:.4}");
    assert!(after <= 1.5 * floor, "error {after}, floor {floor}");
    // a switch has nothing to fit: the written scenario is the run calibrate scored (its
    // consolidated specimen is the study's), so the two errors are one
    assert!(
        (after - floor).abs() <= 1e-12 * floor,
        "calibrate {after}, its scenario run {floor}"
    );

    // the report of the diagnosis: the ranking as bars, the friction schedule first
    sheardem_ok(&["report", out.to_str().unwrap(), "--measured", lab]);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let figs = crate::report::figures(&html);
    let bars = &figs["effect-ranking"];
    assert_eq!(bars["data-points"], ranking.len().to_string());
    assert!((bars["data-y-max"].parse::<f64>().unwrap() - explained).abs() < 1e-9);
    crate::report::check_in_browser(&out.join("report.html"), figs.len());
}

/// Two effects hidden at once, fitted at once: `calibrate --with device_friction --with
/// vertical_compliance` calibrates the first alone, then the second on top of the first's
/// fit (sharing the model's consolidated specimens, both acting only in shear), writes
/// both into the calibrated scenario, and brings the ensemble's error down by more than
/// either turn alone; the same effect twice, or `--start` for two, is refused before any
/// run.
#[test]
fn two_effects_are_calibrated_together_each_on_top_of_the_other() {
    let t = tmp();
    let sc = "scenarios/quick/shear_box/lab-box.toml";
    let lab = t.path().join("lab.csv");
    sheardem_ok(&[
        "synth",
        sc,
        "--out",
        lab.to_str().unwrap(),
        "--set",
        "effects.device_friction.force_n=1000",
        "--set",
        "effects.vertical_compliance.stiffness_n_m=2.5e7",
        "--noise",
        "0.015",
        "--points",
        "120",
        "--quiet",
    ]);
    let out = t.path().join("cal");
    let o = out.to_str().unwrap();
    let lab = lab.to_str().unwrap();
    let base = ["calibrate", sc, "--measured", lab, "--out", o];
    let twice = [&base[..], &["--with", "cap_glue", "--with", "cap_glue"]].concat();
    expect_error(&twice, "--with cap_glue is given twice");
    let start = [
        &base[..],
        &[
            "--with",
            "cap_glue",
            "--with",
            "device_friction",
            "--start",
            "1",
        ],
    ]
    .concat();
    expect_error(&start, "--start with 2 effects");
    assert!(!out.exists(), "a refused calibration made {o}");
    let args = [
        &base[..],
        &[
            "--with",
            "device_friction",
            "--with",
            "vertical_compliance",
            "--passes",
            "1",
            "--iterations",
            "3",
            "--batch",
            "3",
            "--packings",
            "2",
            "--json",
            "--quiet",
        ],
    ]
    .concat();
    let j: serde_json::Value = serde_json::from_str(&sheardem_ok(&args)).unwrap();
    let turns = j["turns"].as_array().unwrap();
    assert_eq!(turns.len(), 2, "{j}");
    let fitted = |k: &str| j["params"][k].as_f64().unwrap();
    let (force, stiffness) = (
        fitted("device_friction.force_n"),
        fitted("vertical_compliance.stiffness_n_m"),
    );
    assert!(force > 0.0 && stiffness > 0.0, "{j}");
    // the first turn alone, the second on top of the first's fit
    assert!(turns[0]["on_top_of"].as_array().unwrap().is_empty());
    let on_top: Vec<&str> = turns[1]["on_top_of"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(
        on_top,
        [format!("effects.device_friction.force_n={force:e}")]
    );
    let (before, after) = (
        j["error_before"].as_f64().unwrap(),
        j["error_after"].as_f64().unwrap(),
    );
    let first = turns[0]["calibration"]["error_after"].as_f64().unwrap();
    assert!(
        after < first && first < before,
        "{before} -> {first} -> {after}"
    );
    assert!(after < 0.5 * before, "{before} -> {after}");
    assert_eq!(
        turns[1]["calibration"]["error_before"].as_f64(),
        Some(first),
        "the second turn starts where the first ended"
    );
    // the second turn sheared the model's specimens, saved into its own folder
    assert!(out
        .join("joint-1-vertical_compliance/checkpoints/consolidated.ckpt")
        .is_file());
    let toml = std::fs::read_to_string(out.join("calibrated.toml")).unwrap();
    assert!(
        toml.contains("[effects.device_friction]")
            && toml.contains("[effects.vertical_compliance]"),
        "{toml}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("calibrate.json")).unwrap())
            .unwrap();
    assert_eq!(json["params"], j["params"]);
}
