//! Fit an effect's parameter to the measurements.
//!
//! One-parameter effects are fitted on a bounded interval (the catalogue's range, narrowed to
//! four times the probe value, or around a start value such as diagnose's estimate) by
//! refinement around the best point, two runs a round in parallel (more with
//! [`calibrate_batched`], for a cluster): the start value and the middle of its wider side
//! (the thirds of the interval without a start) first, then the midpoints between the best
//! point and its neighbours, halving the spacing every round. Switches are compared on
//! against off. Every evaluation is a run and appears in the history with its error.
use super::probe::{ClusterLog, Study, StudyRun};
use crate::effects::{EffectInfo, Param};
use crate::error::{bail, Result};
use serde::Serialize;
use std::collections::BTreeMap;

/// One evaluated parameter set.
#[derive(Debug, Clone, Serialize)]
pub struct Iteration {
    /// Parameters.
    pub params: BTreeMap<String, f64>,
    /// Error (infinite, null in JSON, for a run that failed).
    pub error: f64,
    /// Why the run failed, if it did: the search goes on without it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failed: Option<String>,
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
    /// What the runs on a cluster went through (absent for local runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cluster: Option<ClusterLog>,
}

/// Calibrate `effect`, two runs a round; `report` is called after every evaluation.
pub fn calibrate(
    study: &Study,
    effect: &str,
    start: Option<f64>,
    iterations: usize,
    report: impl FnMut(&Iteration),
) -> Result<Calibration> {
    calibrate_batched(study, effect, start, iterations, 2, report)
}

/// [`calibrate`] with `batch` runs a round (at least 2): a cluster with N slots evaluates N
/// points of the bracket at once, the first round spread over it, every later round on both
/// sides of the best point so far.
pub fn calibrate_batched(
    study: &Study,
    effect: &str,
    start: Option<f64>,
    iterations: usize,
    batch: usize,
    mut report: impl FnMut(&Iteration),
) -> Result<Calibration> {
    let batch = batch.max(2);
    let info = calibrated_effect(study, effect)?;
    let before = StudyRun::AsIs {
        tag: "calibrate-before".into(),
    };
    let base = study
        .run_batch(std::slice::from_ref(&before))
        .pop()
        .expect("one run, one result")?;
    let mut history = vec![Iteration {
        params: BTreeMap::new(),
        error: base.error,
        failed: None,
    }];
    report(&history[0]);
    // runs of one round go in parallel; they enter the history in order
    let mut eval = |xs: &[Option<f64>], history: &mut Vec<Iteration>| -> Result<Vec<f64>> {
        let n0 = history.len();
        let params: Vec<BTreeMap<String, f64>> = xs
            .iter()
            .map(|x| {
                let mut m = BTreeMap::new();
                if let (Some(x), Some(p)) = (x, info.params.first()) {
                    m.insert(p.name.to_string(), *x);
                }
                m
            })
            .collect();
        let runs: Vec<StudyRun> = params
            .iter()
            .enumerate()
            .map(|(i, m)| StudyRun::Probe {
                effect: effect.into(),
                params: m.clone(),
                tag: format!("calibrate-{:02}", n0 + i),
            })
            .collect();
        let scored: Vec<Result<f64>> = study
            .run_batch(&runs)
            .into_iter()
            .map(|r| r.map(|s| s.error))
            .collect();
        let mut out = Vec::new();
        for (m, e) in params.into_iter().zip(scored) {
            let (error, failed) = match e {
                Ok(e) => (e, None),
                Err(e) => (f64::INFINITY, Some(format!("{e:#}"))),
            };
            let it = Iteration {
                params: m,
                error,
                failed,
            };
            report(&it);
            out.push(it.error);
            history.push(it);
        }
        Ok(out)
    };
    let Some(p) = info.params.first() else {
        eval(&[None], &mut history)?;
        return finish(effect, history, study.cluster_log());
    };
    let (lo, hi, log) = bracket(p, start);
    let to = |x: f64| if log { x.ln() } else { x };
    let from = |u: f64| if log { u.exp() } else { u };
    let (lo, hi) = (to(lo), to(hi));
    // refinement around the best point: the first round tries the thirds of the bracket,
    // every later round the midpoints between the best point and its neighbours (the
    // bracket's ends when it has none), two runs at a time
    let mut tried: Vec<(f64, f64)> = Vec::new();
    let mut left = iterations.max(1);
    while left > 0 {
        let round: Vec<f64> = if tried.is_empty() {
            first_round(start.map(to).filter(|u| *u > lo && *u < hi), lo, hi, batch)
        } else {
            refine_round(&tried, (lo, hi), batch, left)
        };
        let round: Vec<f64> = round.into_iter().take(left).collect();
        let xs: Vec<Option<f64>> = round.iter().map(|u| Some(from(*u))).collect();
        let errors = eval(&xs, &mut history)?;
        left -= round.len();
        tried.extend(round.into_iter().zip(errors));
    }
    finish(effect, history, study.cluster_log())
}

/// The effect `--with` names, checked: known, not already in the scenario, at most one
/// parameter.
fn calibrated_effect(study: &Study, effect: &str) -> Result<EffectInfo> {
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
    Ok(info)
}

/// The bracket searched for parameter `p` and whether on a log scale: a parameter whose
/// range spans many decades of its probe (a stiffness, a force) is searched on a log scale
/// over a wider bracket, since diagnose's estimate of such a parameter can be off by a
/// factor of a few.
fn bracket(p: &Param, start: Option<f64>) -> (f64, f64, bool) {
    let lo0 = p.default.unwrap_or(p.min).max(p.min);
    let scale = p.max / p.probe.max(f64::MIN_POSITIVE) > 1e3;
    let (lo, hi) = match start {
        Some(s) if scale && s > 0.0 => ((s * 0.25).max(lo0), (s * 4.0).min(p.max)),
        Some(s) => ((s * 0.25).max(lo0), (s * 2.0).min(p.max).max(lo0 + 1e-12)),
        None if scale => ((p.probe * 0.1).max(lo0), p.max.min(10.0 * p.probe)),
        None => (lo0, p.max.min(4.0 * p.probe)),
    };
    (lo, hi, scale && lo > 0.0)
}

/// A later round: the midpoints between the best point tried and its neighbours (the
/// bracket's ends when it has none); with fewer runs left than a round, the side whose
/// neighbour scored better first.
fn refine_round(tried: &[(f64, f64)], (lo, hi): (f64, f64), batch: usize, left: usize) -> Vec<f64> {
    let b = tried
        .iter()
        .copied()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("a round was tried");
    let below = tried.iter().filter(|t| t.0 < b.0).map(|t| t.0);
    let above = tried.iter().filter(|t| t.0 > b.0).map(|t| t.0);
    let l = below.fold(lo, f64::max);
    let r = above.fold(hi, f64::min);
    let err = |u: f64| {
        tried
            .iter()
            .find(|t| t.0 == u)
            .map_or(f64::INFINITY, |t| t.1)
    };
    let (below, above) = around(l, b.0, r, batch);
    if left < batch && err(r) < err(l) {
        above.into_iter().chain(below).collect()
    } else {
        below.into_iter().chain(above).collect()
    }
}

/// The first round's points in the bracket `(lo, hi)`: the start itself (diagnose's
/// estimate) and, for two runs, the middle of its wider side, for more the bracket's
/// `batch`-ths; without a start, `batch` points evenly inside the bracket (its thirds for two).
fn first_round(start: Option<f64>, lo: f64, hi: f64, batch: usize) -> Vec<f64> {
    let even = |n: usize| (1..=n).map(move |k| lo + (hi - lo) * k as f64 / (n + 1) as f64);
    match start {
        Some(u) if batch == 2 && u - lo > hi - u => vec![u, 0.5 * (lo + u)],
        Some(u) if batch == 2 => vec![u, 0.5 * (u + hi)],
        Some(u) => std::iter::once(u)
            .chain((1..batch).map(|k| lo + (hi - lo) * k as f64 / batch as f64))
            .collect(),
        None => even(batch).collect(),
    }
}

/// A later round's points: evenly between the best point `b` and its neighbours `l` and
/// `r`, half of `batch` on each side (the midpoints for two).
fn around(l: f64, b: f64, r: f64, batch: usize) -> (Vec<f64>, Vec<f64>) {
    let nl = batch.div_ceil(2);
    let nr = batch - nl;
    let below = (1..=nl)
        .map(|k| l + (b - l) * k as f64 / (nl + 1) as f64)
        .collect();
    let above = (1..=nr)
        .map(|k| b + (r - b) * k as f64 / (nr + 1) as f64)
        .collect();
    (below, above)
}

/// The best run with the effect (the history's first entry is the run without it): its
/// parameters and error, beside the error without the effect. Fails when every run with the
/// effect failed.
fn finish(
    effect: &str,
    history: Vec<Iteration>,
    cluster: Option<ClusterLog>,
) -> Result<Calibration> {
    let Some(best) = history[1..]
        .iter()
        .filter(|it| it.failed.is_none())
        .min_by(|a, b| a.error.total_cmp(&b.error))
        .cloned()
    else {
        let why: Vec<String> = history[1..]
            .iter()
            .filter_map(|it| it.failed.as_ref().map(|f| format!("{:?}: {f}", it.params)))
            .collect();
        bail!("every run with {effect} failed: {}", why.join("; "));
    };
    Ok(Calibration {
        effect: effect.into(),
        params: best.params,
        error_before: history[0].error,
        error_after: best.error,
        history,
        cluster,
    })
}

#[cfg(test)]
mod tests {
    use super::{around, first_round};

    #[test]
    fn two_runs_a_round_keep_the_thirds_and_midpoints_and_more_spread_evenly() {
        assert_eq!(first_round(None, 0.0, 3.0, 2), vec![1.0, 2.0]);
        assert_eq!(first_round(Some(2.0), 0.0, 3.0, 2), vec![2.0, 1.0]);
        assert_eq!(first_round(None, 0.0, 5.0, 4), vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(
            first_round(Some(0.5), 0.0, 4.0, 4),
            vec![0.5, 1.0, 2.0, 3.0]
        );
        assert_eq!(around(0.0, 1.0, 3.0, 2), (vec![0.5], vec![2.0]));
        let (below, above) = around(0.0, 3.0, 6.0, 5);
        assert_eq!(below, vec![0.75, 1.5, 2.25]);
        assert_eq!(above, vec![4.0, 5.0]);
    }
}
