//! `sheardem calibrate --with A --with B`: effects fitted together.
use super::lab::{start_value, study, study_on_top, write_calibrated};
use crate::*;
use anyhow::{bail, Result};

pub(crate) fn calibrate(args: CalibrateArgs) -> Result<()> {
    let CalibrateArgs {
        lab,
        with,
        start,
        from,
        iterations,
        batch,
        packings,
        passes,
    } = args;
    if start.is_some() {
        bail!(
            "--start with {} effects: each starts from a diagnosis' estimate (--from, or a \
             diagnose.json in --out), or from nothing",
            with.len()
        );
    }
    sheardem::lab::joint::check_request(&with, passes)?;
    let json = lab.voice.json;
    let study = study(&lab, "calibrate")?;
    let starts = with
        .iter()
        .map(|e| start_value(e, None, from.as_deref(), &study.work, json))
        .collect::<Result<Vec<_>>>()?;
    let options = sheardem::lab::calibrate::Options {
        start: None,
        iterations,
        batch,
        packings,
    };
    let on_top = |set: &[String], folder: &str| {
        study_on_top(&lab, &study, set, &study.work.join(folder))
            .map_err(|e| sheardem::error::Error::input(format!("{e:#}")))
    };
    let j = sheardem::lab::joint::calibrate_joint(
        &study,
        &with,
        &starts,
        options,
        passes,
        on_top,
        |effect, it| {
            if !json {
                let p: Vec<String> = it
                    .params
                    .iter()
                    .map(|(k, v)| format!("{effect}.{k} = {v:.4}"))
                    .collect();
                let label = if p.is_empty() {
                    format!("{effect} (as it is, or on)")
                } else {
                    p.join(", ")
                };
                match &it.failed {
                    Some(why) => println!("  {label:<34} failed: {why}"),
                    None => println!("  {label:<34} error {:.4}", it.error),
                }
            }
        },
    )?;
    sheardem::output::write_atomic(
        &study.work.join("calibrate.json"),
        serde_json::to_string_pretty(&j)?.as_bytes(),
    )?;
    let calibrated = study.work.join("calibrated.toml");
    let header = format!(
        "# {} calibrated by `sheardem calibrate --with {}` (error {:.4} -> {:.4}).\n",
        lab.model.scenario.display(),
        with.join(" --with "),
        j.error_before,
        j.error_after
    );
    let fitted: Vec<(String, std::collections::BTreeMap<String, f64>)> = with
        .iter()
        .map(|e| {
            let last = j
                .turns
                .iter()
                .rev()
                .find(|t| &t.calibration.effect == e)
                .expect("every effect had its turn");
            (e.clone(), last.calibration.params.clone())
        })
        .collect();
    write_calibrated(
        &lab.model.scenario,
        &lab.model.set,
        &fitted,
        &header,
        &calibrated,
    )?;
    if json {
        println!("{}", serde_json::to_string(&j)?);
        return Ok(());
    }
    println!("  calibrated scenario: {}", calibrated.display());
    let p: Vec<String> = j
        .params
        .iter()
        .map(|(k, v)| format!("{k} = {v:.4}"))
        .collect();
    println!(
        "{}: {} -> error {:.4} -> {:.4} (mean over {} packings, {} turns)",
        with.join(" and "),
        if p.is_empty() {
            "on".into()
        } else {
            p.join(", ")
        },
        j.error_before,
        j.error_after,
        j.packings.len(),
        j.turns.len()
    );
    for (k, [lo, hi]) in &j.interval {
        println!("  {k}: 90 % interval for another packing {lo:.4} to {hi:.4} (the others at their fits)");
    }
    Ok(())
}
