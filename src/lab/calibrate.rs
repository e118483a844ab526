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
//! that packing's estimate, and their spread gives a 90 % prediction interval for the
//! parameter of one more packing, which the laboratory's specimen is. Switches are compared
//! on against off on the ensemble. Every evaluation is in the history with its errors.
use super::parabola::surrogate_minimum;
use super::probe::{ClusterLog, Study, StudyRun};
use crate::effects::{EffectInfo, Param};
use crate::error::{bail, Result};
use serde::Serialize;
use std::collections::BTreeMap;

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
}

/// The calibration.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    /// Effect.
    pub effect: String,
    /// Best parameters.
    pub params: BTreeMap<String, f64>,
    /// A 90 % prediction interval of each parameter for another packing (the laboratory's
    /// specimen), from the spread of the packings' own estimates.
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
}

impl Default for Options {
    fn default() -> Self {
        Self {
            start: None,
            iterations: 8,
            batch: 2,
            packings: DEFAULT_PACKINGS,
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

    /// The runs of the points `xs` (`None`: a switch on; with `as_is`, the scenario as it
    /// is), every point on every packing, in one batch; the points' iterations in order.
    fn eval(&self, xs: &[Option<f64>], n0: usize, as_is: bool) -> Vec<Iteration> {
        let model = self.study.model_seed();
        let mut runs = Vec::new();
        for (i, x) in xs.iter().enumerate() {
            for &seed in &self.seeds {
                let other = (seed != model).then_some(seed);
                runs.push(match (x, self.info.params.first()) {
                    _ if as_is => match other {
                        None => StudyRun::AsIs {
                            tag: "calibrate-before".into(),
                        },
                        Some(seed) => StudyRun::Packing { seed },
                    },
                    (x, p) => StudyRun::Probe {
                        effect: self.effect.into(),
                        params: match (x, p) {
                            (Some(x), Some(p)) => BTreeMap::from([(p.name.to_string(), *x)]),
                            _ => BTreeMap::new(),
                        },
                        tag: match other {
                            None => format!("calibrate-{:02}", n0 + i),
                            Some(s) => format!("calibrate-{:02}-packing-{s}", n0 + i),
                        },
                        seed: other,
                    },
                });
            }
        }
        let mut scored = self.study.run_batch(&runs).into_iter();
        xs.iter()
            .map(|x| {
                let mut errors = Vec::new();
                let mut failed = None;
                for _ in &self.seeds {
                    match scored.next().expect("one result a run") {
                        Ok(s) => errors.push(s.error),
                        Err(e) => {
                            errors.push(f64::INFINITY);
                            failed.get_or_insert(format!("{e:#}"));
                        }
                    }
                }
                let params = match (x, self.info.params.first()) {
                    (Some(x), Some(p)) => BTreeMap::from([(p.name.to_string(), *x)]),
                    _ => BTreeMap::new(),
                };
                let error = errors.iter().sum::<f64>() / errors.len() as f64;
                Iteration {
                    params,
                    error,
                    errors,
                    failed,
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
    let keep: Vec<bool> = before.errors.iter().map(|e| e.is_finite()).collect();
    let left_out: Vec<String> = ens
        .seeds
        .iter()
        .zip(&keep)
        .filter(|(_, k)| !**k)
        .map(|(s, _)| format!("packing-{s}"))
        .collect();
    ens.seeds = ens
        .seeds
        .iter()
        .zip(&keep)
        .filter(|k| *k.1)
        .map(|k| *k.0)
        .collect();
    let errors: Vec<f64> = before
        .errors
        .iter()
        .copied()
        .filter(|e| e.is_finite())
        .collect();
    let first = Iteration {
        error: errors.iter().sum::<f64>() / errors.len() as f64,
        errors,
        failed: None,
        params: BTreeMap::new(),
    };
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
        let xs: Vec<Option<f64>> = round.iter().map(|u| Some(from(*u))).collect();
        for (u, it) in round.iter().zip(ens.eval(&xs, history.len(), false)) {
            report(&it);
            tried.push((*u, it.error));
            history.push(it);
        }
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
        let it = ens
            .eval(&[Some(from(u_star))], history.len(), false)
            .pop()
            .expect("one point");
        report(&it);
        tried.push((u_star, it.error));
        history.push(it);
    }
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

/// The bracket `(lo, hi)` grown four times its width beyond the best point of `tried` when
/// that point is the outermost tried on its side, within `(floor, ceiling)`.
fn grown(tried: &[(f64, f64)], (lo, hi): (f64, f64), (floor, ceiling): (f64, f64)) -> (f64, f64) {
    let Some(best) = tried.iter().min_by(|a, b| a.1.total_cmp(&b.1)) else {
        return (lo, hi);
    };
    let width = hi - lo;
    let top = tried.iter().all(|t| t.0 <= best.0);
    let bottom = tried.iter().all(|t| t.0 >= best.0);
    let hi = if top {
        (lo + 4.0 * width).min(ceiling).max(hi)
    } else {
        hi
    };
    let lo = if bottom && !top {
        (hi - 4.0 * width).max(floor).min(lo)
    } else {
        lo
    };
    (lo, hi)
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

/// Two-sided 90 % Student t quantiles for 1 to 8 degrees of freedom (the normal's beyond).
const T90: [f64; 8] = [6.314, 2.920, 2.353, 2.132, 2.015, 1.943, 1.895, 1.860];

/// The best point (the surrogate's minimum when it is within the ensemble's standard error of
/// the best point tried, else the best point tried), the packings' own estimates and the
/// interval they give. Fails when every point with the effect failed.
fn finish(
    effect: &str,
    ens: &Ensemble,
    history: Vec<Iteration>,
    left_out: Vec<String>,
    spread: Option<Spread>,
) -> Result<Calibration> {
    let ok: Vec<&Iteration> = history[1..]
        .iter()
        .filter(|it| it.failed.is_none())
        .collect();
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
        let pts: Vec<(f64, f64)> = ok.iter().map(|it| (u_of(it), it.error)).collect();
        let u_star = surrogate_minimum(&pts, lo, hi);
        // the standard error of the best point's mean
        let k = best.errors.len() as f64;
        let m = best.error;
        let se =
            (best.errors.iter().map(|e| (e - m) * (e - m)).sum::<f64>() / (k - 1.0).max(1.0) / k)
                .sqrt();
        if let Some(s) = ok
            .iter()
            .find(|it| (u_of(it) - u_star).abs() <= 1e-9 * (hi - lo))
            .filter(|s| s.error <= m + se)
        {
            chosen = s;
        }
        let own: Vec<f64> = (0..ens.seeds.len())
            .map(|j| {
                let pts: Vec<(f64, f64)> = ok.iter().map(|it| (u_of(it), it.errors[j])).collect();
                surrogate_minimum(&pts, lo, hi)
            })
            .collect();
        let centre = u_of(chosen);
        let n = own.len() as f64;
        let mean = own.iter().sum::<f64>() / n;
        let sd =
            (own.iter().map(|u| (u - mean) * (u - mean)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
        let t = T90
            .get(own.len().saturating_sub(2))
            .copied()
            .unwrap_or(1.645);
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
        let half = if own.len() > 1 {
            (t * sd * (1.0 + 1.0 / n).sqrt()).max(grid)
        } else {
            f64::INFINITY
        };
        let range = |u: f64| from(u).clamp(p.min, p.max);
        let low = if open.0 {
            p.default.unwrap_or(p.min).max(p.min)
        } else {
            range((centre - half).max(to_lower(p, log)))
        };
        let high = if open.1 { p.max } else { range(centre + half) };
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

#[cfg(test)]
mod tests {
    use super::{around, first_round, grown};

    #[test]
    fn the_bracket_grows_past_a_best_point_at_its_edge_and_only_then() {
        // best at the top: four widths up, within the ceiling
        let t = [(10.0, 0.5), (20.0, 0.4), (30.0, 0.3)];
        assert_eq!(grown(&t, (5.0, 40.0), (0.0, 1e4)), (5.0, 145.0));
        assert_eq!(grown(&t, (5.0, 40.0), (0.0, 100.0)), (5.0, 100.0));
        // best at the bottom: four widths down, within the floor
        let t = [(10.0, 0.2), (20.0, 0.4), (30.0, 0.5)];
        assert_eq!(grown(&t, (5.0, 40.0), (0.0, 1e4)), (0.0, 40.0));
        // best inside: the error turned, nothing grows
        let t = [(10.0, 0.5), (20.0, 0.1), (30.0, 0.3)];
        assert_eq!(grown(&t, (5.0, 40.0), (0.0, 1e4)), (5.0, 40.0));
    }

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
