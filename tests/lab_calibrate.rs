//! The lab loop from the command line: calibrate from a start or a diagnosis, the whole loop
//! on the wide box, and two effects calibrated together.
use crate::common::*;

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
