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

/// What synth logs of a packing, without noise, is what a study's run of that packing gives:
/// the study shears the packing's kept consolidated specimen, synth makes the whole test from
/// nothing, and the two differ only by the logger's resampling. A difference beyond it would
/// stand between every laboratory packing of a draw and the scenario's packings, and a
/// diagnosis would read it as an effect. (The stacked-ring lab host, by hand: 1.0e-16 against
/// 7.8e-2 for the model's packing, 44 s.)
#[test]
fn a_study_run_of_a_packing_is_what_synth_logs_of_it() {
    use sheardem::lab::probe::{Study, StudyRun};
    use sheardem::protocol::progress::Progress;
    let t = tmp();
    let path = root().join("scenarios/quick/shear_box/steel-box.toml");
    let dir = path.parent().unwrap();
    let sc = || load_shear(&path, &["shear.target_strain_pct=0.5".to_string()]);
    let silent = || Progress::silent();
    let none = measured(&curve(|_| 1.0, 1.0));
    let study = Study::new(
        sc(),
        dir,
        none,
        &t.path().join("study"),
        None,
        &mut silent(),
    )
    .unwrap();
    let other = study.ensemble_seeds(2)[1];
    let lab = t.path().join("lab.csv");
    let logger = sheardem::lab::synth::Logger {
        seed: other,
        noise: 0.0,
        points: 400,
        k: false,
        rings: false,
    };
    let catalogue = sheardem::effects::builtin();
    sheardem::lab::synth::synthesize(sc(), dir, &catalogue, logger, &lab, silent()).unwrap();
    let m = sheardem::lab::measured::read(&lab).unwrap();
    let s = study.with_measured(m, &t.path().join("lab")).unwrap();
    let same = s
        .score_run(&StudyRun::Packing { seed: other })
        .unwrap()
        .error;
    let model = s
        .score_run(&StudyRun::AsIs {
            tag: "as-is".into(),
        })
        .unwrap()
        .error;
    eprintln!("packing {other}: its own study run {same:.2e}, the model's packing {model:.2e}");
    assert!(model > 0.02, "the model's packing is another: {model}");
    assert!(same < 0.01 * model, "{same} against {model}");
}
