//! The lab workflow's commands: synth, compare, diagnose, calibrate.
use super::calibrated::write_calibration;
use super::run::default_out;
use crate::*;
use anyhow::{bail, Context, Result};
use sheardem::scenario::{self, Scenario};
use std::path::{Path, PathBuf};

pub(crate) fn synth(args: SynthArgs) -> Result<()> {
    let SynthArgs {
        model: Model {
            scenario: path,
            set,
        },
        out,
        seed,
        noise,
        points,
        log_k,
        log_rings,
        force,
        voice: Voice { json, quiet },
    } = args;
    if out.exists() && !force {
        bail!("{} exists; pass --force to overwrite it", out.display());
    }
    let Scenario::Shear(s) = scenario::load(&path, &set)? else {
        bail!("{}: synth needs a simple_shear scenario", path.display());
    };
    let seed = seed.unwrap_or(s.seed + 1000);
    let scenario_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let (logged, rings, meta) = sheardem::lab::synth::synthesize(
        *s,
        &scenario_dir,
        &sheardem::effects::builtin(),
        sheardem::lab::synth::Logger {
            seed,
            noise,
            points,
            k: log_k,
            rings: log_rings,
        },
        &out,
        sheardem::protocol::progress::Progress::new(quiet || json),
    )?;
    if json {
        let v = serde_json::json!({
            "measured": out,
            "sidecar": sheardem::lab::measured::sidecar(&out),
            "points": logged.len(),
            "rings": (!rings.is_empty()).then(|| sheardem::lab::rings::beside(&out)),
            "seed": seed,
            "noise": noise,
            "metadata": meta,
        });
        println!("{v}");
        return Ok(());
    }
    println!(
        "{}: {} logged points (seed {seed}, noise {noise}) in {} and {}",
        path.display(),
        logged.len(),
        out.display(),
        sheardem::lab::measured::sidecar(&out).display()
    );
    if !rings.is_empty() {
        println!(
            "  {} ring displacements in {}",
            rings.len(),
            sheardem::lab::rings::beside(&out).display()
        );
    }
    Ok(())
}

pub(crate) fn compare(args: CompareArgs) -> Result<()> {
    let CompareArgs {
        measured,
        simulated,
        json,
    } = args;
    let m = sheardem::lab::measured::read(&measured)?;
    let samples = sheardem::lab::synth::read_run(&simulated)?;
    let rings = if simulated.is_dir() {
        sheardem::lab::rings::read_run(&simulated)?
    } else {
        Vec::new()
    };
    if !m.rings.is_empty() && rings.is_empty() {
        bail!(
            "{} has ring displacements, but {} logged no thin rings to compare them with (give the run's folder)",
            sheardem::lab::rings::beside(&measured).display(),
            simulated.display()
        );
    }
    let s = sheardem::lab::measured::Measured {
        samples,
        rings,
        meta: m.meta.clone(),
    };
    let c = sheardem::lab::compare::compare(&m, &s);
    if c.samples_compared == 0 {
        bail!(
            "no measured sample lies inside the simulated strain range; is {} the right run?",
            simulated.display()
        );
    }
    if json {
        println!("{}", serde_json::to_string(&c)?);
    } else {
        println!(
            "error {:.4} ({}) over {} samples",
            c.error,
            c.channels.listed(),
            c.samples_compared
        );
        for f in &c.features {
            let v = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.4}"));
            println!(
                "  {:<34} measured {:>10}  simulated {:>10}  {}",
                f.name,
                v(f.measured),
                v(f.simulated),
                f.rel_error
                    .map_or(String::new(), |r| format!("{:+.0} %", 100.0 * r))
            );
        }
        for f in &c.fails_at {
            println!("  fails: {}", f.note);
        }
    }
    Ok(())
}

pub(crate) fn diagnose(args: DiagnoseArgs) -> Result<()> {
    let DiagnoseArgs { lab, effects } = args;
    if effects == 0 {
        bail!("--effects 0: a diagnosis names at least one effect");
    }
    let json = lab.voice.json;
    let study = study(&lab, "diagnose")?;
    let d = sheardem::lab::diagnose::diagnose(&study)?;
    let steps = if effects > 1 {
        let on_top = |set: &[String], folder: &str| {
            study_on_top(&lab, &study, set, &study.work.join(folder))
                .map_err(|e| sheardem::error::Error::input(format!("{e:#}")))
        };
        Some(sheardem::lab::stepwise::go_on(&study, &d, effects, on_top)?)
    } else {
        None
    };
    let mut value = serde_json::to_value(&d)?;
    if let Some(s) = &steps {
        value["stepwise"] = serde_json::to_value(s)?;
    }
    sheardem::output::write_atomic(
        &study.work.join("diagnose.json"),
        serde_json::to_string_pretty(&value)?.as_bytes(),
    )?;
    if json {
        println!("{value}");
    } else {
        println!(
            "baseline error {:.4} (scatter between packings {:.4}); {}",
            d.baseline_error, d.scatter, d.verdict
        );
        for r in &d.ranking {
            let est: Vec<String> = r
                .estimate
                .iter()
                .map(|(k, v)| format!("{k} = {v:.4}"))
                .collect();
            println!(
                "  {:<26} explains {:>3.0} %  {}",
                r.effect,
                100.0 * r.explained,
                est.join(", ")
            );
            println!("      {}", r.why);
        }
        let e = &d.ensemble;
        if let Some(m) = e.baseline_spread_misfit {
            let own: Vec<String> = e
                .packing_misfits
                .iter()
                .map(|x| format!("{x:.2}"))
                .collect();
            println!(
                "  the measurements lie {m:.2} spreads from the scenario as it is on {} packings; each of them from the others: {}",
                e.packings.len(),
                own.join(", ")
            );
        }
        for f in &d.failed_runs {
            let instead = f
                .replaced_by
                .as_ref()
                .map_or(String::new(), |r| format!(" (replaced by {r})"));
            println!("  run {} failed{instead}: {}", f.run, f.error);
        }
        if d.reused_runs > 0 {
            println!(
                "  {} runs reused from an earlier diagnosis in this directory",
                d.reused_runs
            );
        }
        if let Some(c) = &d.cluster {
            println!(
                "  on Slurm: jobs {:?}, {} tasks submitted again",
                c.jobs, c.resubmitted_tasks
            );
        }
        if let Some(s) = &steps {
            println!("  {} effects at most: {}", s.asked, s.verdict);
        }
        println!("  runs and diagnose.json in {}", study.work.display());
    }
    Ok(())
}

pub(crate) fn calibrate(args: CalibrateArgs) -> Result<()> {
    let CalibrateArgs {
        lab,
        with,
        start,
        from,
        iterations,
        batch,
        packings,
        passes: _,
        interval_rounds,
    } = args;
    let with = with
        .into_iter()
        .next()
        .context("--with names the effect to calibrate")?;
    let json = lab.voice.json;
    let study = study(&lab, "calibrate")?;
    let diagnosis = read_diagnosis(from.as_deref(), &study.work)?;
    let start = start_value(&with, start, diagnosis.as_ref(), json)?;
    let packings = calibration_packings(packings, diagnosis.as_ref(), json);
    let options = sheardem::lab::calibrate::Options {
        start,
        iterations,
        batch,
        packings,
        interval_rounds,
    };
    let c = sheardem::lab::calibrate::calibrate_with(&study, &with, options, |it| {
        if !json {
            print_point(it, "", "(as it is)");
        }
    })?;
    let calibrated = write_calibration(
        &lab,
        &study.work,
        &c,
        &[(c.effect.clone(), c.params.clone())],
        (c.error_before, c.error_after),
    )?;
    if json {
        println!("{}", serde_json::to_string(&c)?);
    } else {
        println!("  calibrated scenario: {}", calibrated.display());
        let p: Vec<String> = c
            .params
            .iter()
            .map(|(k, v)| format!("{k} = {v:.4}"))
            .collect();
        println!(
            "{}: {} -> error {:.4} -> {:.4} (mean over {} packings)",
            c.effect,
            p.join(", "),
            c.error_before,
            c.error_after,
            c.packings.len()
        );
        let as_is = c.history.first().and_then(|it| it.scatter).unwrap_or(0.0);
        let scatter = c
            .history
            .iter()
            .find(|it| it.params == c.params)
            .and_then(|it| it.scatter)
            .map_or(String::new(), |d| {
                let d = d.max(as_is);
                format!(", and every value within the scatter between packings {d:.4} of the best")
            });
        for (k, [lo, hi]) in &c.interval {
            println!(
                "  {k}: interval for another packing {lo:.4} to {hi:.4} (the packings' own estimates {:?}{scatter})",
                c.by_packing[k].iter().map(|v| (v * 1e4).round() / 1e4).collect::<Vec<_>>()
            );
        }
        for l in &c.left_out {
            println!("  left out of the ensemble (the scenario as it is failed on it): {l}");
        }
    }
    Ok(())
}

/// One line of a calibration's progress: the point's parameters (each name after `prefix`;
/// `none` when it has none) and its error, or why it failed.
pub(crate) fn print_point(it: &sheardem::lab::calibrate::Iteration, prefix: &str, none: &str) {
    let p: Vec<String> = it
        .params
        .iter()
        .map(|(k, v)| format!("{prefix}{k} = {v:.4}"))
        .collect();
    let label = if p.is_empty() {
        none.to_string()
    } else {
        p.join(", ")
    };
    match &it.failed {
        Some(why) => println!("  {label:<30} failed: {why}"),
        None => println!("  {label:<30} error {:.4}", it.error),
    }
}

/// The diagnosis a calibration follows, read once: the file, its JSON and whether `--from`
/// named it.
pub(crate) struct Followed {
    file: std::path::PathBuf,
    d: serde_json::Value,
    explicit: bool,
}

/// The diagnosis a calibration follows: `--from` FILE, else the `diagnose.json` of a
/// diagnosis made into the same output directory (None when there is none).
pub(crate) fn read_diagnosis(from: Option<&Path>, work: &Path) -> Result<Option<Followed>> {
    let (file, explicit) = match from {
        Some(f) => (f.to_path_buf(), true),
        None => (work.join("diagnose.json"), false),
    };
    if !explicit && !file.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&file)
        .with_context(|| format!("--from {}: cannot read it", file.display()))?;
    let d: serde_json::Value = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a diagnose.json", file.display()))?;
    if !d["ranking"].is_array() {
        bail!("{}: not a diagnose.json (no ranking)", file.display());
    }
    Ok(Some(Followed { file, d, explicit }))
}

/// Where the search starts: `--start`, or the estimate of `effect` in the diagnosis it
/// follows ([`read_diagnosis`], [`diagnosed`]).
pub(crate) fn start_value(
    effect: &str,
    start: Option<f64>,
    diagnosis: Option<&Followed>,
    quiet: bool,
) -> Result<Option<f64>> {
    if start.is_some() {
        return Ok(start);
    }
    let Some(Followed { file, d, explicit }) = diagnosis else {
        return Ok(None);
    };
    let ranking = d["ranking"].as_array().map(Vec::as_slice).unwrap_or(&[]);
    let Some(entry) = diagnosed(d, ranking, effect) else {
        if *explicit {
            bail!(
                "--from {}: the diagnosis did not probe {effect}",
                file.display()
            );
        }
        return Ok(None);
    };
    let value = entry["estimate"]
        .as_object()
        .and_then(|m| m.values().next())
        .and_then(|v| v.as_f64());
    if let (Some(v), false) = (value, quiet) {
        println!(
            "  starting from the diagnosis' estimate {v:.4} ({})",
            file.display()
        );
    }
    Ok(value)
}

/// Packings every point of a calibration runs on: `--packings`, else as many as the
/// ensemble of the diagnosis it follows ended with (diagnose grows its ensemble when the
/// first packings cannot decide, and an interval from fewer packings than that would be
/// narrower than the scatter the diagnosis measured), else
/// [`sheardem::lab::calibrate::DEFAULT_PACKINGS`].
pub(crate) fn calibration_packings(
    packings: Option<usize>,
    diagnosis: Option<&Followed>,
    quiet: bool,
) -> usize {
    if let Some(k) = packings {
        return k;
    }
    let k = diagnosis.and_then(|f| ensemble_size(&f.d));
    if let (Some(k), Some(f), false) = (k, diagnosis, quiet) {
        println!(
            "  {k} packings a point, as the diagnosis' ensemble ({})",
            f.file.display()
        );
    }
    k.unwrap_or(sheardem::lab::calibrate::DEFAULT_PACKINGS)
}

/// How many packings a diagnosis' ensemble ended with.
fn ensemble_size(d: &serde_json::Value) -> Option<usize> {
    let k = d["ensemble"]["packings"].as_array()?.len();
    (k > 0).then_some(k)
}

/// The entry of `effect` in a diagnosis `d` (its `ranking`): where a step of `--effects N`
/// named it, that step's (estimated there on top of the effects named before it, as a joint
/// calibration fits it), else the first diagnosis' ranking's.
fn diagnosed<'a>(
    d: &'a serde_json::Value,
    ranking: &'a [serde_json::Value],
    effect: &str,
) -> Option<&'a serde_json::Value> {
    let named = d["stepwise"]["named"].as_array().into_iter().flatten();
    named.chain(ranking).find(|r| r["effect"] == effect)
}

/// Load a scenario and measurements and consolidate the model once.
pub(crate) fn study(lab: &Lab, what: &str) -> Result<sheardem::lab::probe::Study> {
    let dir = lab.out.clone().unwrap_or_else(|| {
        let mut d = default_out(&lab.model.scenario);
        d.set_file_name(format!(
            "{}-{what}",
            d.file_name().unwrap_or_default().to_string_lossy()
        ));
        d
    });
    if lab.resume && !dir.join("checkpoints").join("consolidated.ckpt").is_file() {
        bail!(
            "--resume: {} holds no {what} to go on with (no checkpoints/consolidated.ckpt); run without --resume",
            dir.display()
        );
    }
    study_in(lab, what, None, dir)
}

/// The study of the scenario with effects named by a diagnosis added (`added`, as `--set`
/// overrides after the user's), in `dir`: on `base`'s consolidated specimens where the
/// effects act only during shear.
pub(crate) fn study_on_top(
    lab: &Lab,
    base: &sheardem::lab::probe::Study,
    added: &[String],
    dir: &Path,
) -> Result<sheardem::lab::probe::Study> {
    study_in(lab, "diagnose", Some((base, added)), dir.to_path_buf())
}

/// [`study`] in `dir`, or given `on_top`, the study of the scenario with overrides added on
/// top of a base study.
fn study_in(
    lab: &Lab,
    what: &str,
    on_top: Option<(&sheardem::lab::probe::Study, &[String])>,
    dir: PathBuf,
) -> Result<sheardem::lab::probe::Study> {
    let path = &lab.model.scenario;
    let mut set = lab.model.set.clone();
    if let Some((_, added)) = on_top {
        set.extend(added.iter().cloned());
    }
    let Scenario::Shear(s) = scenario::load(path, &set)? else {
        bail!("{}: {what} needs a simple_shear scenario", path.display());
    };
    let m = sheardem::lab::measured::read(&lab.measured)?;
    let scenario_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let quiet = lab.voice.quiet || lab.voice.json;
    let executor = super::study::executor(&lab.cluster, quiet)?;
    let source = sheardem::lab::task::StudySource {
        scenario: path.clone(),
        set,
        measured: lab.measured.clone(),
        work: dir.clone(),
        seed: lab.seed,
    }
    .absolute()?;
    let mut progress = sheardem::protocol::progress::Progress::new(quiet);
    let study = match on_top {
        Some((base, _)) => base.on_top(*s, &dir, &mut progress)?,
        None => {
            sheardem::lab::probe::Study::new(*s, &scenario_dir, m, &dir, lab.seed, &mut progress)?
        }
    };
    Ok(study.with_executor(executor, Some(source)))
}

#[cfg(test)]
mod tests {
    use super::{diagnosed, ensemble_size};

    #[test]
    fn a_calibration_takes_as_many_packings_as_the_diagnosis_grew_to() {
        let grown = serde_json::json!({"ranking": [], "ensemble": {"packings": [1, 1001, 1002, 1003, 1004]}});
        assert_eq!(ensemble_size(&grown), Some(5));
        let none = serde_json::json!({"ranking": [], "ensemble": {"packings": []}});
        assert_eq!(ensemble_size(&none), None);
        assert_eq!(ensemble_size(&serde_json::json!({"ranking": []})), None);
    }

    #[test]
    fn a_start_is_the_estimate_of_the_step_that_named_the_effect() {
        let d = serde_json::json!({
            "ranking": [
                {"effect": "a", "estimate": {"k": 1.0}},
                {"effect": "b", "estimate": {"x": 657.0}},
            ],
            "stepwise": {"named": [
                {"effect": "a", "estimate": {"k": 1.5}},
                {"effect": "b", "estimate": {"x": 1028.0}},
            ]},
        });
        let ranking = d["ranking"].as_array().unwrap();
        let est = |e: &str| diagnosed(&d, ranking, e).map(|r| r["estimate"].clone());
        assert_eq!(est("b"), Some(serde_json::json!({"x": 1028.0})));
        assert_eq!(est("a"), Some(serde_json::json!({"k": 1.5})));
        // a diagnosis of one effect: its ranking
        let one = serde_json::json!({"ranking": [{"effect": "b", "estimate": {"x": 657.0}}]});
        let r1 = one["ranking"].as_array().unwrap();
        assert_eq!(
            diagnosed(&one, r1, "b").map(|r| r["estimate"]["x"].as_f64()),
            Some(Some(657.0))
        );
        assert!(diagnosed(&one, r1, "c").is_none());
    }
}
