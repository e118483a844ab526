//! `sheardem calibrate --with A --with B`: effects fitted together.
use super::calibrated::write_calibration;
use super::lab::{
    calibration_packings, print_point, read_diagnosis, start_value, study, study_on_top,
};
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
        interval_rounds,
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
    let diagnosis = read_diagnosis(from.as_deref(), &study.work)?;
    let starts = with
        .iter()
        .map(|e| start_value(e, None, diagnosis.as_ref(), json))
        .collect::<Result<Vec<_>>>()?;
    let packings = calibration_packings(packings, diagnosis.as_ref(), json);
    let options = sheardem::lab::calibrate::Options {
        start: None,
        iterations,
        batch,
        packings,
        interval_rounds,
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
                // the point without the effect: the model with the others at their values
                let none = format!("{effect} off, the others on");
                print_point(it, &format!("{effect}."), &none);
            }
        },
    )?;
    let fitted = j.fitted();
    let calibrated = write_calibration(
        &lab,
        &study.work,
        &j,
        &fitted,
        (j.error_before, j.error_after),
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
        println!(
            "  {k}: interval for another packing {lo:.4} to {hi:.4} (the others at their fits)"
        );
    }
    Ok(())
}
