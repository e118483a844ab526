//! The hidden-effect suite on the lab box: catalogued effects hidden in measurements of
//! another packing, a user's own effect, and nothing hidden; diagnose and calibrate must find
//! each as the lab loop's claims say.
use crate::common::*;
use sheardem::lab::measured::Measured;

#[path = "../examples/load_cell_crosstalk.rs"]
#[allow(dead_code)]
mod load_cell_crosstalk;

/// The hidden-effect tests' laboratory: `scenario` run on packing `seed`, logged at 200 points
/// with 1.5 % noise into `out`, and read back.
fn lab_data(
    scenario: sheardem::scenario::shear::ShearScenario,
    dir: &std::path::Path,
    seed: u64,
    out: &std::path::Path,
) -> Measured {
    use sheardem::lab::synth;
    let logger = synth::Logger {
        seed,
        noise: 0.015,
        points: 200,
        k: false,
        rings: false,
    };
    synth::synthesize(
        scenario,
        dir,
        &sheardem::effects::builtin(),
        logger,
        out,
        sheardem::protocol::progress::Progress::silent(),
    )
    .unwrap();
    sheardem::lab::measured::read(out).unwrap()
}

/// One hidden effect of the suite: catalogue name, parameter (empty for a switch) and the
/// range its value is drawn from (inside the catalogue's).
struct Hidden {
    effect: &'static str,
    param: &'static str,
    range: (f64, f64),
}

/// The bar for several catalogued effects at once, on the small dense lab box: for
/// each, measurements from another packing (seed + 1000) with 1.5 % noise and the effect
/// hidden at a value drawn by a seeded generator; diagnose must rank it first (or name it
/// beside the first in a pair its ensemble cannot tell apart). For the effects that act in
/// shear only, calibrate (from diagnose's estimate, on three packings) must put the truth
/// inside its 90 % interval, at least halve the ensemble's error and end within 1.5 x of
/// the floor (the true model on the same packings against the same data); the knobs, whose
/// every calibration point prepares three packings anew, are calibrated by the random draws
/// of `lab_draw.rs`, which ask the same of them. Measurements with nothing hidden must not be claimed by
/// any effect. Measurements with two effects hidden at once (the vertical compliance and the
/// cap friction at their drawn values) must have one named by the first diagnosis, and the
/// diagnosis of the model with it added (`stepwise`) must name the other or nothing.
/// `lab_draw.rs` asks the same of packings and values drawn at random. Measurements
/// of a user's effect (`examples/load_cell_crosstalk.rs`: the vertical load cell picks up
/// the shear force, coefficient 1) must not be claimed by the built-in catalogue, and once
/// the effect is registered diagnose must rank it first and calibrate bring the error down.
/// The probe runs do not depend on the data, so one study serves every data set (the user's
/// effect only adds its own probes and calibration).
#[test]
fn hidden_effects_are_ranked_first_and_recovered() {
    use rand::{Rng, SeedableRng};
    use rayon::prelude::*;
    let t = tmp();
    let path = root().join("scenarios/quick/shear_box/lab-box.toml");
    let dir = path.parent().unwrap().to_path_buf();
    let load = |set: &[String]| load_shear(&path, set);
    let suite = suite();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(2026);
    let drawn: Vec<(&Hidden, f64)> = suite
        .iter()
        .map(|h| (h, rng.gen_range(h.range.0..=h.range.1)))
        .collect();
    // a knob (cap friction, rolling resistance) is hidden through its scenario keys, a
    // runtime effect through [effects], as a scenario file holds each
    let catalogue = sheardem::effects::builtin();
    let set = |h: &Hidden, v: f64| -> Vec<String> {
        let params = if h.param.is_empty() {
            Default::default()
        } else {
            std::collections::BTreeMap::from([(h.param.to_string(), v)])
        };
        catalogue
            .info(h.effect)
            .unwrap()
            .scenario_overrides(&params)
    };
    // the data sets, then one with nothing hidden, then two effects at once (the vertical
    // compliance and the cap friction at their drawn values)
    let mut sets: Vec<Vec<String>> = drawn.iter().map(|(h, v)| set(h, *v)).collect();
    sets.push(Vec::new());
    let two = [drawn[1], drawn[2]];
    sets.push(two.iter().flat_map(|(h, v)| set(h, *v)).collect());
    let seed = load(&[]).seed + 1000;
    // and the measurements of a user's effect, the load cell's crosstalk (coefficient 1)
    let (data, crosstalk): (Vec<_>, _) = rayon::join(
        || {
            sets.par_iter()
                .enumerate()
                .map(|(i, s)| lab_data(load(s), &dir, seed, &t.path().join(format!("lab-{i}.csv"))))
                .collect()
        },
        || load_cell_crosstalk::synthesize(&path, &t.path().join("lab-crosstalk.csv"), 1.0, 0.015),
    );
    // the lab box's probes and packings, shared with the random draws
    let base = lab_box_study();
    let mut table = vec![
        "effect | truth | rank | explained | estimate | fitted [interval] | ensemble error before -> after | floor"
            .to_string(),
    ];
    let mut failed = Vec::new();
    for (i, (h, truth)) in drawn.iter().enumerate() {
        let s = base
            .with_measured(
                data[i].clone(),
                &base.work.join(format!("hidden-{}", h.effect)),
            )
            .unwrap();
        let (row, ok) = judge_hidden(&s, h, *truth);
        table.push(row);
        if !ok {
            failed.push(h.effect);
        }
    }
    // nothing hidden: nothing claimed
    let s = base
        .with_measured(data[drawn.len()].clone(), &base.work.join("hidden-nothing"))
        .unwrap();
    let (row, ok) = judge_nothing(&s);
    table.push(row);
    if !ok {
        failed.push("nothing hidden");
    }
    // two effects at once: the first diagnosis names one, the diagnosis of the model with it
    // (at its estimate) the other
    let work = base.work.join("hidden-two");
    let s = base
        .with_measured(data[drawn.len() + 1].clone(), &work)
        .unwrap();
    let (row, ok) = judge_two(&s, &work, [two[0].0.effect, two[1].0.effect], load);
    table.push(format!(
        "two at once ({} {:.4e} and {} {:.4e}): {row}",
        two[0].0.effect, two[0].1, two[1].0.effect, two[1].1
    ));
    if !ok {
        failed.push("two at once");
    }
    // a user's own effect: with the built-in catalogue nothing may claim the data; once it
    // is registered through the same door it must come first, with a real share of the error
    // (on this box it reaches the packing scatter beside friction_schedule, and its lower
    // error ranks it first), and calibrate must bring the error down
    let s = base
        .with_measured(crosstalk.unwrap(), &base.work.join("hidden-crosstalk"))
        .unwrap();
    let (row, ok) = judge_user_effect(s);
    table.push(row);
    if !ok {
        failed.push("a user's effect");
    }
    let table = table.join("\n");
    eprintln!("{table}");
    assert!(failed.is_empty(), "failed: {failed:?}\n{table}");
}

/// Measurements with nothing hidden: the row of the table, and whether no candidate took
/// a fifth of the error or more.
fn judge_nothing(s: &sheardem::lab::probe::Study) -> (String, bool) {
    let d = sheardem::lab::diagnose::diagnose(s).unwrap();
    check_ensemble(&d);
    let row = format!(
        "nothing hidden: error {:.4}, scatter {:.4}, largest share {:.2} ({}); {}",
        d.baseline_error, d.scatter, d.ranking[0].explained, d.ranking[0].effect, d.verdict
    );
    (row, d.ranking.iter().all(|r| r.explained < 0.2))
}

/// The effects the suite hides and the ranges their values are drawn from.
fn suite() -> [Hidden; 5] {
    [
        Hidden {
            effect: "rolling_resistance",
            param: "mu_r",
            range: (0.04, 0.08),
        },
        Hidden {
            effect: "vertical_compliance",
            param: "stiffness_n_m",
            range: (1.5e7, 4e7),
        },
        Hidden {
            effect: "cap_friction",
            param: "mu",
            range: (0.15, 0.3),
        },
        Hidden {
            effect: "cap_glue",
            param: "",
            range: (1.0, 1.0),
        },
        // a drive friction of 20 N (the catalogue's probe) is lost in this box's packing
        // scatter; from about 600 N (80 kPa on its 85 mm square, half its peak tau) it stands
        // out, and diagnose has to reach beyond the probe to find it
        Hidden {
            effect: "device_friction",
            param: "force_n",
            range: (600.0, 1200.0),
        },
    ]
}

/// One catalogued effect hidden at `truth` in the study's measurements: its row of the
/// table, and whether it meets the bar (named first or in an undecided pair; for an effect
/// in shear only, the truth inside calibrate's interval, the ensemble's error at least
/// halved and within 1.5 x of the true model's on the same packings).
fn judge_hidden(s: &sheardem::lab::probe::Study, h: &Hidden, truth: f64) -> (String, bool) {
    use sheardem::lab::{calibrate, diagnose};
    let d = diagnose::diagnose(s).unwrap();
    check_ensemble(&d);
    let rank = 1 + d.ranking.iter().position(|r| r.effect == h.effect).unwrap();
    let me = &d.ranking[rank - 1];
    let estimate = me.estimate.get(h.param).copied();
    // first, or named beside the first in a pair the ensemble cannot tell apart
    let named = rank == 1
        || d.ensemble
            .undecided
            .iter()
            .any(|p| p[0] == d.ranking[0].effect && p[1] == h.effect);
    let head = format!(
        "{} | {truth:.4e} | {rank} (first {}) | {:.2} | {:.4e}",
        h.effect,
        d.ranking[0].effect,
        me.explained,
        estimate.unwrap_or(f64::NAN),
    );
    if sheardem::effects::builtin()
        .info(h.effect)
        .unwrap()
        .is_knob()
    {
        // every point of a knob's calibration prepares its packings anew: the random
        // draws (lab_draw.rs) calibrate the knobs; here they are ranked
        return (format!("{head} | (calibrated in the draws)"), named);
    }
    let c = calibrate::calibrate(s, h.effect, estimate, 6, |_| {}).unwrap();
    let fitted = c.params.get(h.param).copied().unwrap_or(f64::NAN);
    let params = if h.param.is_empty() {
        Default::default()
    } else {
        std::collections::BTreeMap::from([(h.param.to_string(), truth)])
    };
    // the floor: the true model on calibrate's ensemble of packings
    let floors: Vec<f64> = s
        .score_ensemble(Some(h.effect), &params, c.packings.len(), "floor")
        .into_iter()
        .map(|r| r.unwrap().error)
        .collect();
    let floor = floors.iter().sum::<f64>() / floors.len() as f64;
    let inside = c
        .interval
        .get(h.param)
        .map(|[lo, hi]| *lo <= truth && truth <= *hi);
    let row = format!(
        "{head} | {fitted:.4e} {} | {:.4} -> {:.4} | {floor:.4}",
        match c.interval.get(h.param) {
            Some([lo, hi]) => format!("[{lo:.4e}, {hi:.4e}]"),
            None => String::new(),
        },
        c.error_before,
        c.error_after
    );
    // the bar: named, the truth inside the interval, the ensemble's error within
    // 1.5 x of the true model's on the same packings (and at least halved)
    let ok = named
        && inside != Some(false)
        && c.error_before >= 2.0 * c.error_after
        && c.error_after <= 1.5 * floor;
    (row, ok)
}

/// Two effects hidden at once (`hidden`) in the study's measurements: the first diagnosis
/// must name one, the diagnosis of the model with it (at its estimate) the other or
/// nothing; the verdict, and whether it meets that bar.
fn judge_two(
    s: &sheardem::lab::probe::Study,
    work: &std::path::Path,
    hidden: [&str; 2],
    load: impl Fn(&[String]) -> sheardem::scenario::shear::ShearScenario,
) -> (String, bool) {
    use sheardem::lab::{diagnose, stepwise};
    use sheardem::protocol::progress::Progress;
    let d = diagnose::diagnose(s).unwrap();
    // the compliance acts only in shear: the model with it shears the same consolidated
    // specimens, as the command's steps do
    let on_top = |set: &[String], folder: &str| {
        s.on_top(load(set), &work.join(folder), &mut Progress::silent())
    };
    let w = stepwise::go_on(s, &d, 2, on_top).unwrap();
    for d in &w.on_top {
        check_ensemble(d);
    }
    let named: Vec<&str> = w.named.iter().map(|n| n.effect.as_str()).collect();
    // a step probes nothing a step before it named, a knob (a scenario key) included
    for (k, d) in w.on_top.iter().enumerate() {
        let again: Vec<&str> = d
            .ranking
            .iter()
            .map(|r| r.effect.as_str())
            .filter(|e| named[..=k].contains(e))
            .collect();
        assert!(again.is_empty(), "step {} probed {again:?} again", k + 2);
    }
    // on this box the second may sink into the scatter once the first is in (a cap friction
    // of 0.25 under a compliance of 2.5e7 N/m does): each step names a hidden effect or
    // stops, and never names one that is not there
    let ok = !named.is_empty() && named.iter().all(|n| hidden.contains(n)) && named.len() <= 2;
    (w.verdict.clone(), ok)
}

/// A user's own effect (the load cell's crosstalk) in the study's measurements: the
/// built-in catalogue must not claim them; registered, it must come first with a real share
/// and calibrate must bring the error down.
fn judge_user_effect(s: sheardem::lab::probe::Study) -> (String, bool) {
    let w = load_cell_crosstalk::walk_study(s).unwrap();
    let (top, found, c) = (
        &w.builtin.ranking[0],
        &w.extended.ranking[0],
        &w.calibration,
    );
    let row = format!(
        "a user's effect: built-in catalogue, largest share {:.2} ({}); registered, {} first \
         with {:.2}; calibrated coefficient {:.3} (truth 1), error {:.4} -> {:.4}",
        top.explained,
        top.effect,
        found.effect,
        found.explained,
        c.params.get("coefficient").copied().unwrap_or(f64::NAN),
        c.error_before,
        c.error_after
    );
    let ok = top.explained < 0.3
        && w.builtin
            .verdict
            .contains("no effect in the catalogue explains")
        && found.effect == load_cell_crosstalk::NAME
        && found.explained > 0.1
        && c.error_after < 0.6 * c.error_before;
    (row, ok)
}
