//! A study survives a run that fails: diagnose replaces a scatter packing that cannot be
//! prepared by another seed and says so, calibrate leaves a failed run out of its search, and
//! a study run again into the same output directory reuses the runs that finished, under
//! whatever name it asks for them.
use crate::common::*;
use sheardem::effects::{Catalogue, Effect, EffectInfo, Param};
use sheardem::lab::measured::{parse, Measured, Metadata};
use sheardem::lab::probe::Study;
use sheardem::lab::{calibrate, diagnose};
use sheardem::protocol::progress::Progress;
use std::collections::BTreeMap;
use std::path::Path;

/// A monotonic curve a shear run is compared with (its values do not matter here).
fn measured() -> Measured {
    let mut s = String::from("gamma_pct,tau_kpa,sigma_v_kpa\n");
    for k in 0..=100 {
        let g = k as f64 * 0.02;
        s += &format!("{g},{},{}\n", 40.0 * g / (0.2 + g), 100.0 - 5.0 * g);
    }
    Measured {
        rings: Vec::new(),
        samples: parse(&s).unwrap(),
        meta: Metadata::default(),
    }
}

fn load(path: &Path, set: &[&str]) -> sheardem::scenario::shear::ShearScenario {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    load_shear(path, &set)
}

#[test]
fn diagnose_replaces_a_packing_that_fails_and_reuses_finished_runs() {
    // the loose quick gravel twin drawn by count, as it was before it was weighed: its
    // grains' volume differs between seeds, and the device cannot hold seed 7920's (the
    // first scatter packing of model seed 1) nor 112649's (its first replacement) at the
    // scenario's generation void ratio; 15839 and 217378 fit
    let t = tmp();
    let text = std::fs::read_to_string(root().join("scenarios/quick/gravel/mono-100kPa-Dr49.toml"))
        .unwrap()
        .replace("sample_mass_kg = 0.88353", "sample = 1500")
        .replace("[effects.friction_schedule]\nenabled = true\n", "")
        .replace(
            "../../gravel/tst-synthetic.csv",
            root()
                .join("scenarios/gravel/tst-synthetic.csv")
                .to_str()
                .unwrap(),
        );
    let path = t.path().join("count.toml");
    std::fs::write(&path, text).unwrap();
    let sc = || {
        load(
            &path,
            &["shear.target_strain_pct=0.4", "consolidation.max_tries=1"],
        )
    };
    let work = t.path().join("diag");
    let study = || {
        Study::with_catalogue(
            sc(),
            t.path(),
            measured(),
            &work,
            None,
            Catalogue::empty(),
            &mut Progress::silent(),
        )
        .unwrap()
    };
    let first = study();
    let d = diagnose::diagnose(&first).unwrap();
    // the runs recorded gave their gates back; the two that failed keep theirs
    assert_eq!(first.gates_held(), 2);
    let failed: Vec<(&str, Option<&str>)> = d
        .failed_runs
        .iter()
        .map(|f| (f.run.as_str(), f.replaced_by.as_deref()))
        .collect();
    assert_eq!(
        failed,
        [
            ("packing-7920", Some("packing-112649")),
            ("packing-112649", Some("packing-217378"))
        ],
        "{:?}",
        d.failed_runs
    );
    for f in &d.failed_runs {
        assert!(
            f.error
                .contains("preparation.initial_void_ratio = 0.76 needs a height"),
            "{}",
            f.error
        );
    }
    assert!(d.scatter > 0.0, "scatter {}", d.scatter);
    assert_eq!(d.reused_runs, 0);
    assert!(work.join("packing-217378/run.key").exists());
    // again into the same directory: the specimen and the three runs that finished are
    // reused, the same numbers come out
    let again = diagnose::diagnose(&study()).unwrap();
    assert_eq!(again.reused_runs, 3);
    assert_eq!(again.baseline_error.to_bits(), d.baseline_error.to_bits());
    assert_eq!(again.scatter.to_bits(), d.scatter.to_bits());
    assert_eq!(again.failed_runs.len(), 2);
    // a run asked for under another name in the same directory (calibrate's
    // `calibrate-before` is diagnose's `baseline`) is taken from the folder that holds it
    let calibrate_before = |s: &Study| {
        s.score_run(&sheardem::lab::probe::StudyRun::AsIs {
            tag: "calibrate-before".into(),
        })
        .unwrap()
    };
    let third = study();
    let before = calibrate_before(&third);
    assert_eq!(third.reused(), 1);
    assert!(!work.join("calibrate-before").exists());
    assert_eq!(before.error.to_bits(), d.baseline_error.to_bits());
    // a run another build made is not taken: the key names the build
    let key = work.join("baseline/run.key");
    let written = std::fs::read_to_string(&key).unwrap();
    let build = sheardem::build_id::build_id();
    assert!(written.ends_with(&format!("{build}\n")), "{written}");
    std::fs::write(
        &key,
        written.replace(build, "sheardem 0.0.1 build 0123456789abcdef"),
    )
    .unwrap();
    let fourth = study();
    let rerun = calibrate_before(&fourth);
    assert_eq!(fourth.reused(), 0);
    assert!(work.join("calibrate-before/run.key").exists());
    assert_eq!(rerun.error.to_bits(), d.baseline_error.to_bits());
}

/// A user's effect that refuses parameters above 0.5, as an effect may refuse a value its
/// device cannot have.
struct Picky;
impl Effect for Picky {
    fn name(&self) -> &str {
        "picky"
    }
}

fn picky(p: &BTreeMap<String, f64>) -> sheardem::Result<Box<dyn Effect>> {
    let x = p.get("x").copied().unwrap_or(0.0);
    if x > 0.5 {
        sheardem::bail!("picky: x = {x} is more than this device allows");
    }
    Ok(Box::new(Picky))
}

#[test]
fn calibrate_goes_on_past_a_run_that_fails() {
    let path = root().join("scenarios/quick/shear_box/lab-box.toml");
    let t = tmp();
    let mut cat = Catalogue::empty();
    cat.register(
        EffectInfo {
            name: "picky",
            params: vec![Param {
                name: "x",
                unit: "-",
                default: Some(0.0),
                min: 0.0,
                max: 1.0,
                probe: 0.25,
            }],
            physics: "nothing",
            signature: "none",
            shear_only: true,
            keys: Vec::new(),
        },
        picky,
    );
    let study = Study::with_catalogue(
        load(&path, &["shear.target_strain_pct=0.3"]),
        path.parent().unwrap(),
        measured(),
        &t.path().join("cal"),
        None,
        cat,
        &mut Progress::silent(),
    )
    .unwrap();
    // the first round tries the thirds of [0, 1]: 2/3 is refused
    let c = calibrate::calibrate(&study, "picky", None, 3, |_| {}).unwrap();
    let failed: Vec<_> = c.history.iter().filter(|i| i.failed.is_some()).collect();
    // the interval's rounds may try the refused side again: every point that failed is one
    // the effect refuses, and every point it accepts ran
    assert!(!failed.is_empty(), "{:?}", c.history);
    for f in &failed {
        assert!(f.params["x"] > 0.5, "{:?}", c.history);
        assert!(f
            .failed
            .as_ref()
            .unwrap()
            .contains("more than this device allows"));
    }
    assert!(c
        .history
        .iter()
        .skip(1)
        .all(|i| i.params["x"] > 0.5 || i.failed.is_none()));
    assert!(c.params["x"] <= 0.5, "{:?}", c.params);
    assert!(c.error_after.is_finite());
    // the JSON says which run failed
    let json = serde_json::to_value(&c).unwrap();
    assert!(json["history"]
        .as_array()
        .unwrap()
        .iter()
        .any(|i| i["failed"].is_string() && i["error"].is_null()));
}
