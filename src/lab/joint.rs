//! Two or more effects calibrated together (`calibrate --with A --with B`), by coordinate
//! descent: each in turn is calibrated ([`calibrate_with`]) on top of the others at their
//! latest values: a diagnosis' estimates to begin with (an effect with none is left out until
//! its own turn), the fits of the turns before after that. Each turn's study is the model with
//! the others added ([`Study::on_top`], on the model's consolidated specimens where they act
//! only in shear); every turn runs on the same packings, so the last turn's error is the
//! ensemble's with every effect at its fitted value.
use super::calibrate::{self, calibrate_with, Calibration, Iteration, Options};
use super::probe::Study;
use crate::error::{bail, Result};
use serde::Serialize;
use std::collections::BTreeMap;

/// One turn: an effect calibrated on top of the others.
#[derive(Debug, Clone, Serialize)]
pub struct Turn {
    /// The pass it belongs to, from 1.
    pub pass: usize,
    /// The scenario keys the others were added with (`--set` overrides).
    pub on_top_of: Vec<String>,
    /// The calibration of the turn's effect.
    pub calibration: Calibration,
}

/// The joint calibration.
#[derive(Debug, Clone, Serialize)]
pub struct Joint {
    /// The effects, in the order they were given.
    pub effects: Vec<String>,
    /// Every effect's fitted parameters, as `EFFECT.PARAM`.
    pub params: BTreeMap<String, f64>,
    /// Each parameter's 90 % interval for another packing, from its last turn (the others
    /// held at their values then), as `EFFECT.PARAM`.
    pub interval: BTreeMap<String, [f64; 2]>,
    /// Mean error over the ensemble of the scenario as it is (none of the effects).
    pub error_before: f64,
    /// Mean error over the ensemble with every effect at its fitted value.
    pub error_after: f64,
    /// Error of the scenario as it is on the model's packing alone.
    pub model_error_before: f64,
    /// Error with every effect at its fitted value on the model's packing alone.
    pub model_error_after: f64,
    /// The ensemble's packing seeds (the model's first).
    pub packings: Vec<u64>,
    /// The turns, in order.
    pub turns: Vec<Turn>,
}

impl Joint {
    /// Each effect with its parameters as its last turn fitted them, in the order given.
    pub fn fitted(&self) -> Vec<(String, BTreeMap<String, f64>)> {
        self.effects
            .iter()
            .map(|e| (e.clone(), last_turn(&self.turns, e).params.clone()))
            .collect()
    }
}

/// The calibration of `effect`'s last turn.
fn last_turn<'a>(turns: &'a [Turn], effect: &str) -> &'a Calibration {
    &turns
        .iter()
        .rev()
        .find(|t| t.calibration.effect == effect)
        .expect("every effect has its turn")
        .calibration
}

/// Calibrate `effects` together in `passes` passes of one turn each; `starts[i]` is effect
/// i's starting value (a diagnosis' estimate), `on_top(keys, folder)` makes the study of the
/// model with `keys` added in the sub-folder `folder`, and `report(effect, it)` is called
/// after every evaluation.
pub fn calibrate_joint(
    study: &Study,
    effects: &[String],
    starts: &[Option<f64>],
    options: Options,
    passes: usize,
    mut on_top: impl FnMut(&[String], &str) -> Result<Study>,
    mut report: impl FnMut(&str, &Iteration),
) -> Result<Joint> {
    let infos = check(study, effects, starts, passes)?;
    // where each effect stands: its starting value, then its fit
    let mut value: Vec<Option<BTreeMap<String, f64>>> = infos
        .iter()
        .zip(starts)
        .map(|(info, s)| {
            let p = info.params.first()?;
            s.map(|x| BTreeMap::from([(p.name.to_string(), x)]))
        })
        .collect();
    let mut turns: Vec<Turn> = Vec::new();
    for pass in 1..=passes {
        for (i, effect) in effects.iter().enumerate() {
            let keys: Vec<String> = infos
                .iter()
                .zip(&value)
                .enumerate()
                .filter(|(j, _)| *j != i)
                .filter_map(|(_, (info, v))| v.as_ref().map(|v| info.scenario_overrides(v)))
                .flatten()
                .collect();
            let start = value[i].as_ref().and_then(|v| v.values().next().copied());
            let turn_options = Options { start, ..options };
            let mut tell = |it: &Iteration| report(effect, it);
            let calibration = if keys.is_empty() {
                calibrate_with(study, effect, turn_options, &mut tell)?
            } else {
                let s = on_top(&keys, &format!("joint-{pass}-{effect}"))?;
                calibrate_with(&s, effect, turn_options, &mut tell)?
            };
            value[i] = Some(calibration.params.clone());
            turns.push(Turn {
                pass,
                on_top_of: keys,
                calibration,
            });
        }
    }
    let before = as_it_is(study, &turns)?;
    let last = &turns.last().expect("one turn at least").calibration;
    // each effect at its last turn's fit, with that turn's interval (the others held)
    let mut params = BTreeMap::new();
    let mut interval = BTreeMap::new();
    for effect in effects {
        let own = last_turn(&turns, effect);
        for (k, v) in &own.params {
            params.insert(format!("{effect}.{k}"), *v);
        }
        for (k, iv) in &own.interval {
            interval.insert(format!("{effect}.{k}"), *iv);
        }
    }
    Ok(Joint {
        effects: effects.to_vec(),
        params,
        interval,
        error_before: before.0,
        error_after: last.error_after,
        model_error_before: before.1,
        model_error_after: last.model_error_after,
        packings: last.packings.clone(),
        turns,
    })
}

/// What a joint calibration is asked for, checked before a study is made: at least two
/// effects, each once, and at least one pass.
pub fn check_request(effects: &[String], passes: usize) -> Result<()> {
    if effects.len() < 2 {
        bail!("a joint calibration needs two effects at least (--with A --with B)");
    }
    if passes == 0 {
        bail!("--passes 0: a joint calibration makes one pass at least");
    }
    for (i, e) in effects.iter().enumerate() {
        if effects[..i].contains(e) {
            bail!("--with {e} is given twice");
        }
    }
    Ok(())
}

/// The request checked, and each effect one a calibration of `study` takes, with a start
/// for each or none.
fn check(
    study: &Study,
    effects: &[String],
    starts: &[Option<f64>],
    passes: usize,
) -> Result<Vec<crate::effects::EffectInfo>> {
    check_request(effects, passes)?;
    if starts.len() != effects.len() {
        bail!(
            "{} starting values for {} effects",
            starts.len(),
            effects.len()
        );
    }
    effects
        .iter()
        .map(|e| calibrate::calibrated_effect(study, e))
        .collect()
}

/// The ensemble error of the scenario as it is, and its error on the model's packing: the
/// first turn's, when that turn had nothing on top, else the runs of the scenario as it is
/// on the last turn's packings.
fn as_it_is(study: &Study, turns: &[Turn]) -> Result<(f64, f64)> {
    let first = &turns[0];
    if first.on_top_of.is_empty() {
        let c = &first.calibration;
        return Ok((c.error_before, c.model_error_before));
    }
    let seeds = &turns.last().expect("a turn").calibration.packings;
    let runs: Vec<_> = seeds
        .iter()
        .map(|s| study.run_on(None, &BTreeMap::new(), "calibrate-before", *s))
        .collect();
    let mut errors = Vec::new();
    for r in study.run_batch(&runs) {
        errors.push(r?.error);
    }
    Ok((errors.iter().sum::<f64>() / errors.len() as f64, errors[0]))
}
