//! Fit an effect's parameter to the measurements.
//!
//! One-parameter effects are fitted by golden-section search on a bounded interval (the
//! catalogue's range, narrowed to four times the probe value, or around a start value such
//! as diagnose's estimate); switches are compared on against off. Every evaluation is a run
//! and appears in the history with its error.
use super::probe::Study;
use anyhow::{bail, Result};
use serde::Serialize;
use std::collections::BTreeMap;

/// One evaluated parameter set.
#[derive(Debug, Clone, Serialize)]
pub struct Iteration {
    /// Parameters.
    pub params: BTreeMap<String, f64>,
    /// Error.
    pub error: f64,
}

/// The calibration.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    /// Effect.
    pub effect: String,
    /// Best parameters.
    pub params: BTreeMap<String, f64>,
    /// Error without the effect.
    pub error_before: f64,
    /// Error with the best parameters.
    pub error_after: f64,
    /// Every evaluation in order.
    pub history: Vec<Iteration>,
}

/// Calibrate `effect`; `report` is called after every evaluation.
pub fn calibrate(
    study: &Study,
    effect: &str,
    start: Option<f64>,
    iterations: usize,
    mut report: impl FnMut(&Iteration),
) -> Result<Calibration> {
    let Some(info) = study.catalogue.info(effect).cloned() else {
        let names: Vec<&str> = study.catalogue.infos().map(|i| i.name).collect();
        bail!(
            "--with {effect}: unknown effect (known: {})",
            names.join(", ")
        );
    };
    if study.present().iter().any(|p| p == effect) {
        bail!("--with {effect}: the scenario already has this effect; remove it from [effects] to calibrate it");
    }
    if info.params.len() > 1 {
        bail!(
            "--with {effect}: calibration of {} parameters is not supported",
            info.params.len()
        );
    }
    let base = study.score(None, &BTreeMap::new(), "calibrate-before")?;
    let mut history = vec![Iteration {
        params: BTreeMap::new(),
        error: base.error,
    }];
    report(&history[0]);
    let mut n = 0;
    let mut eval = |x: Option<f64>, history: &mut Vec<Iteration>| -> Result<f64> {
        n += 1;
        let mut params = BTreeMap::new();
        if let (Some(x), Some(p)) = (x, info.params.first()) {
            params.insert(p.name.to_string(), x);
        }
        let s = study.score(Some(effect), &params, &format!("calibrate-{n:02}"))?;
        let it = Iteration {
            params,
            error: s.error,
        };
        report(&it);
        history.push(it);
        Ok(s.error)
    };
    let Some(p) = info.params.first() else {
        eval(None, &mut history)?;
        return Ok(finish(effect, history));
    };
    let lo0 = p.default.unwrap_or(p.min).max(p.min);
    // a parameter whose range spans many decades of its probe (a stiffness, a force) is
    // searched on a log scale over a wider bracket: diagnose's estimate of such a parameter
    // can be off by a factor of a few
    let scale = p.max / p.probe.max(f64::MIN_POSITIVE) > 1e3;
    let (lo, hi) = match start {
        Some(s) if scale && s > 0.0 => ((s * 0.25).max(lo0), (s * 4.0).min(p.max)),
        Some(s) => ((s * 0.25).max(lo0), (s * 2.0).min(p.max).max(lo0 + 1e-12)),
        None if scale => ((p.probe * 0.1).max(lo0), p.max.min(10.0 * p.probe)),
        None => (lo0, p.max.min(4.0 * p.probe)),
    };
    let log = scale && lo > 0.0;
    let to = |x: f64| if log { x.ln() } else { x };
    let from = move |u: f64| if log { u.exp() } else { u };
    let (mut lo, mut hi) = (to(lo), to(hi));
    let mut eval = |u: f64, history: &mut Vec<Iteration>| eval(Some(from(u)), history);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = hi - g * (hi - lo);
    let mut x2 = lo + g * (hi - lo);
    let mut f1 = eval(x1, &mut history)?;
    let mut f2 = eval(x2, &mut history)?;
    for _ in 2..iterations.max(2) {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = eval(x1, &mut history)?;
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = eval(x2, &mut history)?;
        }
    }
    Ok(finish(effect, history))
}

/// The best run with the effect (the history's first entry is the run without it): its
/// parameters and error, beside the error without the effect.
fn finish(effect: &str, history: Vec<Iteration>) -> Calibration {
    let best = history[1..]
        .iter()
        .min_by(|a, b| a.error.total_cmp(&b.error))
        .expect("at least one run with the effect")
        .clone();
    Calibration {
        effect: effect.into(),
        params: best.params,
        error_before: history[0].error,
        error_after: best.error,
        history,
    }
}
