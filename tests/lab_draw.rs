//! The lab loop on packings it has never seen, drawn at random: for each draw an effect of the
//! catalogue hidden at a value drawn inside its range (or nothing hidden, or a distortion no
//! effect describes), measured on a laboratory packing drawn at random with noise of 1-2 %,
//! then diagnosed and calibrated from the diagnosis as a user would. What is drawn comes from
//! a generator seeded by the clock unless `SHEARDEM_DRAW_SEED` fixes it (the seed is printed,
//! so any draw can be made again); `SHEARDEM_DRAWS` sets how many (CI makes two; the table
//! in docs/tutorial.md comes from a full draw by hand), `SHEARDEM_DRAW_TABLE=FILE`
//! writes the table there, `SHEARDEM_DRAW_KINDS=nothing,strain_scale,...` keeps the
//! draws to those kinds (an effect's name, `nothing`, `strain_scale`, `load_cell_offset`),
//! and `SHEARDEM_DRAW_HOST=rings` draws on the stacked-ring lab host in place of the lab box,
//! its rings logged beside the curves.
use crate::common::*;
use rand::{Rng, SeedableRng};
use sheardem::lab::{calibrate, diagnose, probe::Study, stepwise};
use sheardem::protocol::progress::Progress;
use std::collections::BTreeMap;

/// What a draw hides.
#[derive(Clone, Copy, Debug)]
enum Hidden {
    /// A catalogue effect: its name, parameter (empty for a switch) and range.
    Effect(&'static str, &'static str, f64, f64),
    /// Nothing: the model is right, only the packing and the noise differ.
    Nothing,
    /// The specimen's height mis-measured: the logged strain scaled by this factor.
    StrainScale(f64, f64),
    /// The vertical load cell reads this much too high (kPa): no effect acts so.
    LoadCellOffset(f64, f64),
}

/// The catalogue's effects the lab box's suite hides, inside their ranges, and the two
/// distortions outside it, in the order the draws take them (from a random start, one after
/// another round the list). Two draws in a row check a claim on two draws, or on one where
/// the pair holds one effect: only the first and the last effect ever stand alone in a pair,
/// so they are the two the box reads best (the glued caps and the compliance), and each
/// parametric effect between them has a parametric neighbour for its interval. The rolling
/// resistance, which this box sometimes reads as a drive friction (docs/tutorial.md), is
/// always judged beside another effect: a bar of "most of its draws" cannot be met by one
/// draw of an effect the box sees only most of the time.
const DRAWN: [Hidden; 8] = [
    Hidden::Effect("cap_glue", "", 1.0, 1.0),
    Hidden::Effect("cap_friction", "mu", 0.15, 0.3),
    Hidden::Effect("rolling_resistance", "mu_r", 0.04, 0.08),
    Hidden::Effect("device_friction", "force_n", 600.0, 1200.0),
    Hidden::Effect("vertical_compliance", "stiffness_n_m", 1.5e7, 4e7),
    Hidden::Nothing,
    Hidden::StrainScale(1.15, 1.3),
    Hidden::LoadCellOffset(15.0, 30.0),
];

/// The stacked-ring lab host's kinds, in the same order of reasoning: the end rings held by
/// the caps and the glued caps, which move its rings most, stand at the ends. Its ring
/// friction is not drawn: its signature lies inside the host's packing scatter (README, "The
/// lab loop"), so no target speaks of it. The drive friction's range is the lab box's scaled
/// to this host's shear force (1.1-1.7 kN at the peak): 10-25 % of it.
const RINGS_DRAWN: [Hidden; 9] = [
    Hidden::Effect("end_rings_fixed", "count", 1.0, 1.0),
    Hidden::Effect("cap_friction", "mu", 0.15, 0.35),
    Hidden::Effect("rolling_resistance", "mu_r", 0.04, 0.08),
    Hidden::Effect("device_friction", "force_n", 150.0, 300.0),
    Hidden::Effect("vertical_compliance", "stiffness_n_m", 1.5e7, 4e7),
    Hidden::Nothing,
    Hidden::StrainScale(1.15, 1.3),
    Hidden::LoadCellOffset(15.0, 30.0),
    Hidden::Effect("cap_glue", "", 1.0, 1.0),
];

/// Where the draws are measured.
struct Host {
    /// Its name in the table.
    name: &'static str,
    /// Its scenario, from the repository's root.
    scenario: &'static str,
    /// What it hides.
    kinds: &'static [Hidden],
    /// Whether its data log the rings' displacements.
    rings: bool,
    /// Whether the host fails its own quasi-static checks on every packing (the lab box
    /// does, and its diagnosis must say so); `None` where it depends on the packing.
    fails_checks: Option<bool>,
    /// Its study, shared within the test process.
    study: fn() -> &'static Study,
}

/// The lab box, or the host `SHEARDEM_DRAW_HOST` names (`box`, `rings`).
fn host() -> Host {
    let name = std::env::var("SHEARDEM_DRAW_HOST").unwrap_or_else(|_| "box".into());
    match name.as_str() {
        "box" => Host {
            name: "the lab box",
            scenario: "scenarios/quick/shear_box/lab-box.toml",
            kinds: &DRAWN,
            rings: false,
            fails_checks: Some(true),
            study: lab_box_study,
        },
        "rings" => Host {
            name: "the stacked-ring lab host",
            scenario: "scenarios/quick/stacked_ring/lab-rings.toml",
            kinds: &RINGS_DRAWN,
            rings: true,
            fails_checks: None,
            study: lab_rings_study,
        },
        other => panic!("SHEARDEM_DRAW_HOST={other}: the hosts are box and rings"),
    }
}

/// The kinds a draw takes: the host's, or those of them `SHEARDEM_DRAW_KINDS` names.
fn drawn_kinds(all: &[Hidden]) -> Vec<Hidden> {
    let Ok(names) = std::env::var("SHEARDEM_DRAW_KINDS") else {
        return all.to_vec();
    };
    let names: Vec<&str> = names.split(',').map(str::trim).collect();
    let kinds: Vec<Hidden> = all
        .iter()
        .copied()
        .filter(|h| names.contains(&kind_name(*h)))
        .collect();
    assert!(
        !kinds.is_empty(),
        "SHEARDEM_DRAW_KINDS={names:?} names none of {:?}",
        all.iter().map(|h| kind_name(*h)).collect::<Vec<_>>()
    );
    kinds
}

/// The name `SHEARDEM_DRAW_KINDS` knows a kind by.
fn kind_name(h: Hidden) -> &'static str {
    match h {
        Hidden::Effect(name, ..) => name,
        Hidden::Nothing => "nothing",
        Hidden::StrainScale(..) => "strain_scale",
        Hidden::LoadCellOffset(..) => "load_cell_offset",
    }
}

/// A hidden effect's name, parameter and value.
type Truth = (&'static str, &'static str, f64);

/// One draw's outcome.
struct Outcome {
    row: String,
    /// Ranked first or named beside the first (`None` where nothing should be claimed).
    found: Option<bool>,
    /// The interval contains the truth (`None` for a switch or nothing hidden).
    inside: Option<bool>,
    /// The calibrated ensemble error within 1.5 x of the true model's.
    fitted: Option<bool>,
    /// Nothing claimed where nothing in the catalogue is hidden.
    unclaimed: Option<bool>,
    /// The ensemble named another candidate beside the first.
    paired: bool,
}

fn env_u64(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

#[test]
fn a_random_draw_of_hidden_effects_on_unseen_packings() {
    let draw_seed = env_u64("SHEARDEM_DRAW_SEED").unwrap_or_else(|| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos() as u64
    });
    let draws = env_u64("SHEARDEM_DRAWS").unwrap_or(2) as usize;
    eprintln!(
        "draw seed {draw_seed} (SHEARDEM_DRAW_SEED={draw_seed} draws it again), {draws} draws"
    );
    let mut rng = rand_pcg::Pcg64::seed_from_u64(draw_seed);
    let t = tmp();
    let host = host();
    let path = root().join(host.scenario);
    let dir = path.parent().unwrap().to_path_buf();
    let load = |set: &[String]| load_shear(&path, set);
    // the host's probes and packings (the lab box's are shared with the hidden-effect suite)
    let study = (host.study)();
    let mut outcomes = Vec::new();
    // every kind in turn, from a random start, so that a few draws see several kinds
    let kinds = drawn_kinds(host.kinds);
    let start = rng.gen_range(0..kinds.len());
    for i in 0..draws {
        let h = kinds[(start + i) % kinds.len()];
        let lab_seed = rng.gen_range(10_000..1_000_000_000u64);
        let noise = rng.gen_range(0.01..=0.02);
        let o = one_draw(
            study,
            &host,
            &load,
            &dir,
            &t.path().join(format!("draw-{i}")),
            h,
            lab_seed,
            noise,
            &mut rng,
        );
        eprintln!("{}", o.row);
        outcomes.push(o);
    }
    let share = |f: fn(&Outcome) -> Option<bool>| {
        let v: Vec<bool> = outcomes.iter().filter_map(f).collect();
        (v.iter().filter(|b| **b).count(), v.len())
    };
    let rows = [
        (
            "ranked first (or named in a pair it cannot tell apart)",
            share(|o| o.found),
        ),
        ("interval contains the truth", share(|o| o.inside)),
        (
            "error within 1.5 x of the true model's",
            share(|o| o.fitted),
        ),
        (
            "nothing claimed (nothing hidden, or outside the catalogue)",
            share(|o| o.unclaimed),
        ),
    ];
    let mut table = vec![
        format!("draw seed {draw_seed}, {draws} draws on {}", host.name),
        "hidden | lab packing | noise | first | evidence | estimate | fitted [interval] | ensemble error before -> after | true model".into(),
    ];
    table.extend(outcomes.iter().map(|o| o.row.clone()));
    for (what, (k, n)) in rows {
        table.push(format!("{what}: {k} of {n}"));
    }
    let paired = outcomes.iter().filter(|o| o.paired).count();
    table.push(format!(
        "a pair named beside the first: {paired} of {}",
        outcomes.len()
    ));
    let table = table.join("\n");
    eprintln!("{table}");
    if let Ok(f) = std::env::var("SHEARDEM_DRAW_TABLE") {
        std::fs::write(f, &table).unwrap();
    }
    // a few draws cannot show a rate, and the targets are rates (80-90 %): a claim checked
    // on one draw is not held to it alone, or a loop that meets every target would fail one
    // run in three where a pair holds one effect and one distortion. A claim checked on two
    // draws or more must hold in at least half of them, and the checks of all the draws
    // together in at least half (over the ring's eight starts, a loop at the targets, 90 %
    // first, 80 % interval, 95 % fitted, 90 % unclaimed, fails that 2.7 % of runs, one that
    // holds every check a third of the time 69 %)
    let (mut good, mut all) = (0, 0);
    for (what, (k, n)) in rows {
        assert!(n < 2 || 2 * k >= n, "{what}: {k} of {n}\n{table}");
        good += k;
        all += n;
    }
    assert!(all > 0, "the draws checked nothing\n{table}");
    assert!(2 * good >= all, "{good} of {all} checks held\n{table}");
}

/// The laboratory's measurements of one draw in `work/lab.csv`: `h` hidden in the host
/// scenario (`load`) on packing `lab_seed`, logged at `noise` and distorted as `h` says; with
/// the hidden value drawn by `rng` and the draw's label.
fn synthesize_lab(
    host: &Host,
    load: &dyn Fn(&[String]) -> sheardem::scenario::shear::ShearScenario,
    dir: &std::path::Path,
    work: &std::path::Path,
    h: Hidden,
    (lab_seed, noise): (u64, f64),
    rng: &mut rand_pcg::Pcg64,
) -> (sheardem::lab::measured::Measured, String, Option<Truth>) {
    let catalogue = sheardem::effects::builtin();
    let (set, label, truth): (Vec<String>, String, Option<Truth>) = match h {
        Hidden::Effect(name, param, lo, hi) => {
            let v = if param.is_empty() {
                1.0
            } else {
                rng.gen_range(lo..=hi)
            };
            let info = catalogue.info(name).unwrap();
            let set = if info.is_knob() {
                info.overrides(&BTreeMap::from([(param.to_string(), v)]))
            } else if param.is_empty() {
                vec![format!("effects.{name}.enabled=true")]
            } else {
                vec![format!("effects.{name}.{param}={v}")]
            };
            (set, format!("{name} {v:.4e}"), Some((name, param, v)))
        }
        _ => (Vec::new(), format!("{h:?}"), None),
    };
    std::fs::create_dir_all(work).unwrap();
    let csv = work.join("lab.csv");
    let logger = sheardem::lab::synth::Logger {
        seed: lab_seed,
        noise,
        points: 200,
        k: false,
        rings: host.rings,
    };
    sheardem::lab::synth::synthesize(
        load(&set),
        dir,
        &catalogue,
        logger,
        &csv,
        Progress::silent(),
    )
    .unwrap();
    let label = distort(&csv, h, rng).unwrap_or(label);
    let measured = sheardem::lab::measured::read(&csv).unwrap();
    (measured, label, truth)
}

#[allow(clippy::too_many_arguments)]
fn one_draw(
    study: &Study,
    host: &Host,
    load: &dyn Fn(&[String]) -> sheardem::scenario::shear::ShearScenario,
    dir: &std::path::Path,
    work: &std::path::Path,
    h: Hidden,
    lab_seed: u64,
    noise: f64,
    rng: &mut rand_pcg::Pcg64,
) -> Outcome {
    let (measured, label, truth) = synthesize_lab(host, load, dir, work, h, (lab_seed, noise), rng);
    // the draw's runs beside the shared study's, which outlive this test's folder
    let name = work.file_name().unwrap().to_string_lossy();
    let s = study
        .with_measured(measured, &study.work.join(name.as_ref()))
        .unwrap();
    let d = diagnose::diagnose(&s).unwrap();
    check_ensemble(&d);
    // the lab box fails its own quasi-static checks, and a diagnosis on it says so
    if let Some(fails) = host.fails_checks {
        assert_eq!(
            !d.host_fails.is_empty() && d.verdict.contains("quasi-static checks"),
            fails,
            "{}",
            d.verdict
        );
    }
    let checks = if d.host_fails.is_empty() {
        String::new()
    } else {
        format!(" (host fails {})", d.host_fails.join(", "))
    };
    let top = &d.ranking[0];
    let claim = stepwise::claimed(&d).map_or("nothing", |r| r.effect.as_str());
    // the pairs the ensemble names beside the first, which count as naming the truth
    let partners: Vec<&str> = d
        .ensemble
        .undecided
        .iter()
        .filter(|p| p[0] == top.effect)
        .map(|p| p[1].as_str())
        .collect();
    let paired = !partners.is_empty();
    let beside = if paired {
        format!(" (cannot tell from {})", partners.join(", "))
    } else {
        String::new()
    };
    let head = format!(
        "{label} | {lab_seed}{checks} | {:.1} % | {} {:.2}{beside} | {}; claims {claim}",
        100.0 * noise,
        top.effect,
        top.explained,
        evidence(&d)
    );
    let Some((name, param, v)) = truth else {
        let unclaimed = stepwise::claimed(&d).is_none();
        return Outcome {
            row: format!("{head} | - | - | - | - ({})", d.verdict),
            found: None,
            inside: None,
            fitted: None,
            unclaimed: Some(unclaimed),
            paired,
        };
    };
    let named = top.effect == name || partners.contains(&name);
    let estimate = d
        .ranking
        .iter()
        .find(|r| r.effect == name)
        .and_then(|r| r.estimate.get(param).copied());
    let c = calibrate::calibrate(&s, name, estimate, 6, |_| {}).unwrap();
    let params = if param.is_empty() {
        BTreeMap::new()
    } else {
        BTreeMap::from([(param.to_string(), v)])
    };
    let floors: Vec<f64> = s
        .score_ensemble(Some(name), &params, c.packings.len(), "truth")
        .into_iter()
        .map(|r| r.unwrap().error)
        .collect();
    let floor = floors.iter().sum::<f64>() / floors.len() as f64;
    let interval = c.interval.get(param).copied();
    let fitted = c.params.get(param).copied();
    Outcome {
        row: format!(
            "{head} | {} | {} | {:.4} -> {:.4} | {floor:.4}",
            estimate.map_or("-".into(), |e| format!("{e:.4e}")),
            match (fitted, interval) {
                (Some(f), Some([lo, hi])) => format!("{f:.4e} [{lo:.4e}, {hi:.4e}]"),
                _ => "on".into(),
            },
            c.error_before,
            c.error_after
        ),
        found: Some(named),
        inside: interval.map(|[lo, hi]| lo <= v && v <= hi),
        fitted: Some(c.error_after <= 1.5 * floor),
        unclaimed: None,
        paired,
    }
}

/// What the ensemble says of the first candidate, against the scenario as it is: its mean
/// error on the packings, the measurements' distance from the mean response in spreads, and
/// their log density ("-" where the ensemble gave none).
fn evidence(d: &diagnose::Diagnosis) -> String {
    let e = &d.ensemble;
    let r = &d.ranking[0];
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let num = |x: Option<f64>| x.map_or("-".into(), |x| format!("{x:.2}"));
    let distortions: Vec<String> = d
        .distortions
        .iter()
        .map(|x| format!("{} {:.3}: {:.2}", x.name, x.value, x.explained))
        .collect();
    let distortions = distortions.join(", ");
    if r.ensemble_errors.is_empty() {
        return format!("{} packings, not judged; {distortions}", e.packings.len());
    }
    let own: Vec<String> = e
        .packing_misfits
        .iter()
        .map(|x| format!("{x:.2}"))
        .collect();
    format!(
        "{} packings: error {:.3} -> {:.3}, spreads {} (its packings {}) -> {}, log density {} -> {}; {distortions}",
        e.packings.len(),
        mean(&e.baseline_errors),
        mean(&r.ensemble_errors),
        num(e.baseline_spread_misfit),
        own.join(" "),
        num(r.spread_misfit),
        num(e.baseline_log_density),
        num(r.log_density)
    )
}

/// A distortion outside the catalogue, written into the measurements; with its label, the
/// value drawn. A mis-measured height scales every logged strain, the strain at which the
/// rings' displacements are logged too (the displacements themselves are measured).
fn distort(csv: &std::path::Path, h: Hidden, rng: &mut rand_pcg::Pcg64) -> Option<String> {
    let (column, scale, offset) = match h {
        Hidden::StrainScale(lo, hi) => ("gamma_pct", rng.gen_range(lo..=hi), 0.0),
        Hidden::LoadCellOffset(lo, hi) => ("sigma_v_kpa", 1.0, rng.gen_range(lo..=hi)),
        _ => return None,
    };
    rewrite_column(csv, column, scale, offset);
    let rings = sheardem::lab::rings::beside(csv);
    if scale != 1.0 && rings.is_file() {
        rewrite_column(&rings, column, scale, 0.0);
    }
    // the offset reads in the sidecar's sigma'_v0 too, as the laboratory logged it
    let side = sheardem::lab::measured::sidecar(csv);
    if offset != 0.0 && side.is_file() {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&side).unwrap()).unwrap();
        if let Some(s0) = v["sigma_v0_kpa"].as_f64() {
            v["sigma_v0_kpa"] = (s0 + offset).into();
        }
        std::fs::write(&side, v.to_string()).unwrap();
    }
    Some(if offset != 0.0 {
        format!("load cell +{offset:.1} kPa")
    } else {
        format!("strain x{scale:.3}")
    })
}

/// `column` of the CSV file `path` read as `x * scale + offset`.
fn rewrite_column(path: &std::path::Path, column: &str, scale: f64, offset: f64) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let k = header.split(',').position(|c| c == column).unwrap();
    let mut out = vec![header.to_string()];
    for l in lines {
        let mut f: Vec<String> = l.split(',').map(String::from).collect();
        let x: f64 = f[k].parse().unwrap();
        f[k] = format!("{}", x * scale + offset);
        out.push(f.join(","));
    }
    std::fs::write(path, out.join("\n") + "\n").unwrap();
}
