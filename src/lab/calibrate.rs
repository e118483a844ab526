//! Fit an effect's parameter to the measurements, on an ensemble of packings.
//!
//! The laboratory's specimen is another packing than any the model runs, and a small
//! specimen's response differs between packings as much as an effect does. So every point
//! the search tries runs on `packings` packings (the model's and the ones diagnose measures
//! the scatter with, the same for every point, so that two points differ by the parameter
//! only), and its error is the ensemble's mean. The search refines around the best point on
//! a bounded interval (the catalogue's range, narrowed to a few times the probe value, or
//! around a start value such as diagnose's estimate), `batch` points a round. Then a
//! quadratic surrogate through the evaluated points near the best gives the estimate, which
//! runs once more on the ensemble; the same surrogate through each packing's own errors gives
//! that packing's estimate. The interval for one more packing, which the laboratory's
//! specimen is, holds both the 90 % prediction interval of those estimates and every value
//! whose ensemble error stays within the scatter between packings of the best
//! ([`super::interval`]); a side no point bounds yet is tried further out. Switches are
//! compared on against off on the ensemble. Every evaluation is in the history with its
//! errors and the scatter between its packings.
use super::interval::{next_points, prediction_half_width, untried, Profile};
use super::parabola::surrogate_minimum;
use super::probe::{ClusterLog, Study};
use super::search::{bracket, first_round, grown, refine_round};
use crate::effects::{EffectInfo, Param};
use crate::error::{bail, Result};
use serde::Serialize;
use std::collections::BTreeMap;

/// Rounds the interval may add at its edges, unless told otherwise.
pub const DEFAULT_INTERVAL_ROUNDS: usize = 3;

/// Packings a calibration runs every point on, unless told otherwise.
pub const DEFAULT_PACKINGS: usize = 3;

/// One evaluated parameter set.
#[derive(Debug, Clone, Serialize)]
pub struct Iteration {
    /// Parameters.
    pub params: BTreeMap<String, f64>,
    /// Mean error over the ensemble's packings (infinite, null in JSON, when a run failed).
    pub error: f64,
    /// Error on each packing of the ensemble, in the order of [`Calibration::packings`].
    pub errors: Vec<f64>,
    /// Why a run failed, if one did: the search goes on without the point.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failed: Option<String>,
    /// The mean distance between every two of the ensemble's packings at this point: the
    /// scatter between packings the interval is read against (absent with one packing, or
    /// when a run failed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scatter: Option<f64>,
}

/// The calibration.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    /// Effect.
    pub effect: String,
    /// Best parameters.
    pub params: BTreeMap<String, f64>,
    /// Each parameter's interval for another packing (the laboratory's specimen): the 90 %
    /// prediction interval of the packings' own estimates, widened to every value whose
    /// ensemble error is within the scatter between packings of the best.
    pub interval: BTreeMap<String, [f64; 2]>,
    /// Each packing's own estimate of each parameter.
    pub by_packing: BTreeMap<String, Vec<f64>>,
    /// Mean error over the ensemble without the effect.
    pub error_before: f64,
    /// Mean error over the ensemble with the best parameters.
    pub error_after: f64,
    /// Error on the model's packing alone without the effect (diagnose's baseline).
    pub model_error_before: f64,
    /// Error on the model's packing alone with the best parameters (the calibrated
    /// scenario's run).
    pub model_error_after: f64,
    /// The ensemble's packing seeds (the model's first).
    pub packings: Vec<u64>,
    /// Packings left out of the ensemble because the scenario as it is failed on them.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub left_out: Vec<String>,
    /// Every evaluation in order.
    pub history: Vec<Iteration>,
    /// What the runs on a cluster went through (absent for local runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cluster: Option<ClusterLog>,
}

/// How a calibration searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Start value of the parameter (diagnose's estimate).
    pub start: Option<f64>,
    /// Points the search tries (each on every packing), besides the surrogate's minimum.
    pub iterations: usize,
    /// Points a round (at least 2): on a cluster, as many as it has slots over the packings.
    pub batch: usize,
    /// Packings of the ensemble (at least 1).
    pub packings: usize,
    /// Rounds the interval may add after the search: a side no point bounds tried further
    /// out, an edge a coarse step set halved toward the last point inside (0: the interval
    /// from the search's points alone).
    pub interval_rounds: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            start: None,
            iterations: 8,
            batch: 2,
            packings: DEFAULT_PACKINGS,
            interval_rounds: DEFAULT_INTERVAL_ROUNDS,
        }
    }
}

/// Calibrate `effect` with the default search from `start`; `report` is called after every
/// evaluation.
pub fn calibrate(
    study: &Study,
    effect: &str,
    start: Option<f64>,
    iterations: usize,
    report: impl FnMut(&Iteration),
) -> Result<Calibration> {
    let options = Options {
        start,
        iterations,
        ..Options::default()
    };
    calibrate_with(study, effect, options, report)
}

/// The ensemble's runs of one point: the model's packing first.
struct Ensemble<'a> {
    study: &'a Study,
    effect: &'a str,
    info: &'a EffectInfo,
    seeds: Vec<u64>,
}

impl Ensemble<'_> {
    /// The scenario as it is on every packing.
    fn before(&self) -> Iteration {
        self.eval(&[None], 0, true).pop().expect("one point")
    }

    /// Leave out of the ensemble the packings the scenario as it is failed on: the run
    /// without the effect on those that remain, and the names of those left out.
    fn leave_out_failed(&mut self, before: Iteration) -> (Iteration, Vec<String>) {
        let mut left_out = Vec::new();
        let mut seeds = Vec::new();
        let mut errors = Vec::new();
        for (&seed, &e) in self.seeds.iter().zip(&before.errors) {
            if e.is_finite() {
                seeds.push(seed);
                errors.push(e);
            } else {
                left_out.push(format!("packing-{seed}"));
            }
        }
        self.seeds = seeds;
        let first = Iteration {
            error: errors.iter().sum::<f64>() / errors.len() as f64,
            errors,
            failed: None,
            params: BTreeMap::new(),
            scatter: before.scatter,
        };
        (first, left_out)
    }

    /// The runs of the points `xs` (`None`: a switch on; with `as_is`, the scenario as it
    /// is), every point on every packing, in one batch; the points' iterations in order.
    fn eval(&self, xs: &[Option<f64>], n0: usize, as_is: bool) -> Vec<Iteration> {
        let params_at = |x: &Option<f64>| match (x, self.info.params.first()) {
            (Some(x), Some(p)) => BTreeMap::from([(p.name.to_string(), *x)]),
            _ => BTreeMap::new(),
        };
        let mut runs = Vec::new();
        for (i, x) in xs.iter().enumerate() {
            let (effect, tag) = if as_is {
                (None, "calibrate-before".to_string())
            } else {
                (Some(self.effect), format!("calibrate-{:02}", n0 + i))
            };
            for &seed in &self.seeds {
                runs.push(self.study.run_on(effect, &params_at(x), &tag, seed));
            }
        }
        let mut scored = self.study.run_batch(&runs).into_iter();
        xs.iter()
            .map(|x| {
                let mut errors = Vec::new();
                let mut failed = None;
                let mut members = Vec::new();
                for _ in &self.seeds {
                    match scored.next().expect("one result a run") {
                        Ok(s) => {
                            errors.push(s.error);
                            members.push(s);
                        }
                        Err(e) => {
                            errors.push(f64::INFINITY);
                            failed.get_or_insert(format!("{e:#}"));
                        }
                    }
                }
                let params = params_at(x);
                let error = errors.iter().sum::<f64>() / errors.len() as f64;
                let scatter =
                    (failed.is_none() && members.len() > 1).then(|| self.study.scatter(&members));
                Iteration {
                    params,
                    error,
                    errors,
                    failed,
                    scatter,
                }
            })
            .collect()
    }
}

/// Calibrate `effect` as `options` say; `report` is called after every evaluation.
pub fn calibrate_with(
    study: &Study,
    effect: &str,
    options: Options,
    mut report: impl FnMut(&Iteration),
) -> Result<Calibration> {
    let batch = options.batch.max(2);
    let info = calibrated_effect(study, effect)?;
    if options.packings == 0 {
        bail!("--packings 0: a calibration runs every point on one packing at least");
    }
    let mut ens = Ensemble {
        study,
        effect,
        info: &info,
        seeds: study.ensemble_seeds(options.packings),
    };
    // the scenario as it is on every packing: a packing it fails on leaves the ensemble
    let before = ens.before();
    if !before.errors[0].is_finite() {
        bail!(
            "the run without {effect} on the model's packing failed: {}",
            before.failed.unwrap_or_default()
        );
    }
    let (first, left_out) = ens.leave_out_failed(before);
    report(&first);
    let mut history = vec![first];
    let Some(p) = info.params.first() else {
        let on = ens.eval(&[None], 1, false).pop().expect("one point");
        report(&on);
        history.push(on);
        return finish(effect, &ens, history, left_out, None);
    };
    let (lo, hi, log) = bracket(p, options.start);
    let to = |x: f64| if log { x.ln() } else { x };
    let from = |u: f64| if log { u.exp() } else { u };
    let (mut lo, mut hi) = (to(lo), to(hi));
    // how far the bracket may grow: the parameter's range (on a log scale, down to no end
    // when the range starts at zero)
    let lo0 = p.default.unwrap_or(p.min).max(p.min);
    let floor = if log && lo0 <= 0.0 {
        f64::NEG_INFINITY
    } else {
        to(lo0)
    };
    let ceiling = to(p.max);
    // refinement around the best point: the first round spreads over the bracket, every
    // later round takes the midpoints between the best point and its neighbours
    let mut tried: Vec<(f64, f64)> = Vec::new();
    let mut left = options.iterations.max(1);
    while left > 0 {
        let round: Vec<f64> = if tried.is_empty() {
            first_round(
                options.start.map(to).filter(|u| *u > lo && *u < hi),
                lo,
                hi,
                batch,
            )
        } else {
            refine_round(&tried, (lo, hi), batch, left)
        };
        let round: Vec<f64> = round.into_iter().take(left).collect();
        evaluate(&ens, &round, from, (&mut tried, &mut history), &mut report);
        left -= round.len();
        // the best at the bracket's edge: the error has not turned, so the bracket grows
        // four times its width on that side, within the parameter's range
        let (lo2, hi2) = grown(&tried, (lo, hi), (floor, ceiling));
        (lo, hi) = (lo2, hi2);
    }
    // the surrogate's minimum runs on the ensemble too, unless it was tried
    let u_star = surrogate_minimum(&tried, lo, hi);
    if !tried
        .iter()
        .any(|t| (t.0 - u_star).abs() <= 1e-9 * (hi - lo))
    {
        evaluate(
            &ens,
            &[u_star],
            from,
            (&mut tried, &mut history),
            &mut report,
        );
    }
    // a side of the interval no point bounds is tried further out, and an edge a coarse
    // step set is halved toward the last point inside, a few rounds at most
    let u_of = |it: &Iteration| to(it.params[p.name]);
    bound_interval(
        &ens,
        options.interval_rounds,
        (&u_of, &from),
        ((lo, hi), (floor, ceiling)),
        (&mut tried, &mut history),
        &mut report,
    );
    // an estimate at an edge the range goes beyond: the interval stays open on that side
    let open = grown(&tried, (lo, hi), (floor, ceiling));
    let spread = Spread {
        p,
        lo,
        hi,
        log,
        open: (open.0 < lo, open.1 > hi),
    };
    finish(effect, &ens, history, left_out, Some(spread))
}

/// The search's scale: a point's parameter read on it, and a value on it taken back to the
/// parameter.
type Scale<'a> = (&'a dyn Fn(&Iteration) -> f64, &'a dyn Fn(f64) -> f64);

/// Up to `rounds` rounds after the search (`bracket` its last, `limits` the parameter's
/// range, both on the search's scale, which `u_of` reads a point on and `from` leaves): a
/// side of the interval no point bounds is tried further out, and an edge a coarse step set
/// is halved toward the last point inside.
fn bound_interval(
    ens: &Ensemble,
    rounds: usize,
    (u_of, from): Scale,
    (bracket, limits): ((f64, f64), (f64, f64)),
    (tried, history): (&mut Vec<(f64, f64)>, &mut Vec<Iteration>),
    report: &mut impl FnMut(&Iteration),
) {
    let width = bracket.1 - bracket.0;
    for _ in 0..rounds {
        let ok = succeeded(history);
        let Some(chosen) = choose(&ok, u_of, bracket) else {
            break;
        };
        let Some(pts) = excesses(history, &ok, chosen, u_of) else {
            break;
        };
        let profile = Profile {
            pts: &pts,
            centre: u_of(chosen),
        };
        // a point tried before (one whose runs failed, which the profile does not hold)
        // is not tried again
        let next = untried(next_points(&profile, limits, width), tried, width);
        if next.is_empty() {
            break;
        }
        evaluate(ens, &next, from, (tried, history), report);
    }
}

/// Run the points `us` (on the search's scale; `from` takes them to the parameter's) on the
/// ensemble as one batch, reporting each and adding it to what was `tried` (point and error)
/// and to the `history`.
fn evaluate(
    ens: &Ensemble,
    us: &[f64],
    from: impl Fn(f64) -> f64,
    (tried, history): (&mut Vec<(f64, f64)>, &mut Vec<Iteration>),
    report: &mut impl FnMut(&Iteration),
) {
    let xs: Vec<Option<f64>> = us.iter().map(|u| Some(from(*u))).collect();
    for (u, it) in us.iter().zip(ens.eval(&xs, history.len(), false)) {
        report(&it);
        tried.push((*u, it.error));
        history.push(it);
    }
}

/// What [`finish`] needs to give a parameter's interval.
struct Spread<'a> {
    p: &'a Param,
    lo: f64,
    hi: f64,
    log: bool,
    /// The estimate sits at the bracket's lower or upper edge and the range goes on: the
    /// interval reaches the range's end there.
    open: (bool, bool),
}

/// The points with the effect whose runs all succeeded.
fn succeeded(history: &[Iteration]) -> Vec<&Iteration> {
    history[1..]
        .iter()
        .filter(|it| it.failed.is_none())
        .collect()
}

/// The best point: the surrogate's minimum through `ok` (on the search's scale `u_of`,
/// within `lo..hi`) when it was run and scored within the ensemble's standard error of the
/// best point tried, else the best point tried.
fn choose<'a>(
    ok: &[&'a Iteration],
    u_of: &dyn Fn(&Iteration) -> f64,
    (lo, hi): (f64, f64),
) -> Option<&'a Iteration> {
    let best = ok
        .iter()
        .min_by(|a, b| a.error.total_cmp(&b.error))
        .copied()?;
    let pts: Vec<(f64, f64)> = ok.iter().map(|it| (u_of(it), it.error)).collect();
    let u_star = surrogate_minimum(&pts, lo, hi);
    // the standard error of the best point's mean
    let k = best.errors.len() as f64;
    let m = best.error;
    let se = (best.errors.iter().map(|e| (e - m) * (e - m)).sum::<f64>() / (k - 1.0).max(1.0) / k)
        .sqrt();
    let at_minimum = ok
        .iter()
        .find(|it| (u_of(it) - u_star).abs() <= 1e-9 * (hi - lo))
        .filter(|s| s.error <= m + se);
    Some(at_minimum.copied().unwrap_or(best))
}

/// The points tried on the search's scale with their excess over the chosen point's error
/// plus the scatter between packings (the chosen point's, or the scenario's as it is where
/// that is larger); `None` where the chosen point has no scatter.
fn excesses(
    history: &[Iteration],
    ok: &[&Iteration],
    chosen: &Iteration,
    u_of: &dyn Fn(&Iteration) -> f64,
) -> Option<Vec<(f64, f64)>> {
    let d = chosen.scatter?.max(history[0].scatter.unwrap_or(0.0));
    let threshold = chosen.error + d;
    Some(
        ok.iter()
            .map(|it| (u_of(it), it.error - threshold))
            .collect(),
    )
}

/// The chosen point, the packings' own estimates and the interval for another packing (the
/// hull of their prediction interval and the points within the scatter between packings,
/// see [`super::interval`]). Fails when every point with the effect failed.
fn finish(
    effect: &str,
    ens: &Ensemble,
    history: Vec<Iteration>,
    left_out: Vec<String>,
    spread: Option<Spread>,
) -> Result<Calibration> {
    let ok = succeeded(&history);
    let Some(best) = ok
        .iter()
        .min_by(|a, b| a.error.total_cmp(&b.error))
        .copied()
    else {
        let why: Vec<String> = history[1..]
            .iter()
            .filter_map(|it| it.failed.as_ref().map(|f| format!("{:?}: {f}", it.params)))
            .collect();
        bail!("every run with {effect} failed: {}", why.join("; "));
    };
    let mut chosen = best;
    let mut interval = BTreeMap::new();
    let mut by_packing = BTreeMap::new();
    if let Some(Spread {
        p,
        lo,
        hi,
        log,
        open,
    }) = spread
    {
        let to = |x: f64| if log { x.ln() } else { x };
        let from = |u: f64| if log { u.exp() } else { u };
        let u_of = |it: &Iteration| to(it.params[p.name]);
        chosen = choose(&ok, &u_of, (lo, hi)).unwrap_or(best);
        let pts: Vec<(f64, f64)> = ok.iter().map(|it| (u_of(it), it.error)).collect();
        let own: Vec<f64> = (0..ens.seeds.len())
            .map(|j| {
                let pts: Vec<(f64, f64)> = ok.iter().map(|it| (u_of(it), it.errors[j])).collect();
                surrogate_minimum(&pts, lo, hi)
            })
            .collect();
        let centre = u_of(chosen);
        // never narrower than the points tried around the estimate
        let mut us: Vec<f64> = pts.iter().map(|q| q.0).collect();
        us.sort_by(f64::total_cmp);
        let below = us
            .iter()
            .rev()
            .find(|u| **u < centre - 1e-12)
            .copied()
            .unwrap_or(lo);
        let above = us
            .iter()
            .find(|u| **u > centre + 1e-12)
            .copied()
            .unwrap_or(hi);
        let grid = 0.5 * (above - centre).min(centre - below).max(0.0);
        let half = prediction_half_width(&own).max(grid);
        // the values within the scatter between packings of the chosen point's error
        let (reach_low, reach_high) = match excesses(&history, &ok, chosen, &u_of) {
            Some(pts) => {
                let (l, h) = Profile { pts: &pts, centre }.edges();
                (l.unwrap_or(f64::NEG_INFINITY), h.unwrap_or(f64::INFINITY))
            }
            None => (centre, centre),
        };
        let range = |u: f64| from(u).clamp(p.min, p.max);
        let lowest = p.default.unwrap_or(p.min).max(p.min);
        let low = if open.0 || reach_low == f64::NEG_INFINITY {
            lowest
        } else {
            range((centre - half).min(reach_low).max(to_lower(p, log)))
        };
        let high = if open.1 || reach_high == f64::INFINITY {
            p.max
        } else {
            range((centre + half).max(reach_high))
        };
        interval.insert(p.name.to_string(), [low, high]);
        by_packing.insert(p.name.to_string(), own.into_iter().map(from).collect());
    }
    Ok(Calibration {
        effect: effect.into(),
        params: chosen.params.clone(),
        interval,
        by_packing,
        error_before: history[0].error,
        error_after: chosen.error,
        model_error_before: history[0].errors[0],
        model_error_after: chosen.errors[0],
        packings: ens.seeds.clone(),
        left_out,
        history: history.clone(),
        cluster: ens.study.cluster_log(),
    })
}

/// The lowest value of a parameter on the search's scale (its log scale has no zero).
fn to_lower(p: &Param, log: bool) -> f64 {
    if log {
        f64::NEG_INFINITY
    } else {
        p.min
    }
}

/// The effect `--with` names, checked: known, not already in the scenario, at most one
/// parameter.
pub(super) fn calibrated_effect(study: &Study, effect: &str) -> Result<EffectInfo> {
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
