//! Diagnose's ranking of the candidates by the share of the baseline error they remove.
use super::probe::Scored;
use crate::effects::EffectInfo;
use serde::Serialize;
use std::collections::BTreeMap;

/// Parameters of one probe and its score.
pub(crate) type ProbeRun = (BTreeMap<String, f64>, Scored);

/// Whether parameter value `v` is another value than `x` (apart by more than 1e-9 of `x`),
/// not `x` again after a round trip through a log scale or a parabola.
pub(crate) fn apart(v: f64, x: f64) -> bool {
    (v - x).abs() > 1e-9 * x.abs().max(1e-300)
}

/// One ranked effect.
#[derive(Debug, Clone, Serialize)]
pub struct Ranked {
    /// Effect name.
    pub effect: String,
    /// Share of the baseline error removed (0..1).
    pub explained: f64,
    /// Parameter estimate.
    pub estimate: BTreeMap<String, f64>,
    /// Why, in words.
    pub why: String,
    /// Best error reached by the probes.
    pub error: f64,
    /// For the best candidates, the error at the estimate on each packing of the ensemble
    /// (the model's first); empty for the others.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub ensemble_errors: Vec<f64>,
    /// For the best candidates, how far the measurements lie from the ensemble's mean
    /// response in units of its spread and the noise (`spread::misfit`: about 1 inside it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spread_misfit: Option<f64>,
    /// For the best candidates, the log predictive density of the measurements under the
    /// ensemble (`spread::log_density`, higher is more likely), by which they are ranked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log_density: Option<f64>,
}

/// A run of the diagnosis that failed.
#[derive(Debug, Clone, Serialize)]
pub struct FailedRun {
    /// Its sub-folder.
    pub run: String,
    /// The error.
    pub error: String,
    /// The run that took its place (another packing seed), if any.
    pub replaced_by: Option<String>,
}

/// The candidates ranked by the share of the baseline error `base` they remove above the
/// scatter between packings, each with its estimate and the reason in words.
pub(crate) fn rank(
    candidates: &[EffectInfo],
    not_applicable: &BTreeMap<String, String>,
    by_effect: &BTreeMap<String, Vec<ProbeRun>>,
    parabola: &BTreeMap<&str, (&str, f64)>,
    base: &Scored,
    scatter: f64,
) -> Vec<Ranked> {
    let e0 = base.error;
    let mut ranking = Vec::new();
    for info in candidates {
        if let Some(why) = not_applicable.get(info.name) {
            ranking.push(Ranked {
                effect: info.name.to_string(),
                explained: 0.0,
                estimate: BTreeMap::new(),
                why: format!("not applicable here: {why}"),
                error: e0,
                ensemble_errors: Vec::new(),
                spread_misfit: None,
                log_density: None,
            });
            continue;
        }
        let Some(runs) = by_effect.get(info.name) else {
            continue;
        };
        let best = runs
            .iter()
            .min_by(|a, b| a.1.error.total_cmp(&b.1.error))
            .unwrap();
        let estimate = if info.params.is_empty() {
            BTreeMap::new()
        } else if best.1.error < e0 {
            best.0.clone()
        } else {
            // no probe improved: the parabola's estimate (usually the lower bound) stands
            let (k, x) = parabola[info.name];
            BTreeMap::from([(k.to_string(), x)])
        };
        let explained = share_removed(e0, best.1.error, scatter);
        let ch = |s: &Scored| s.comparison.channels;
        let (b, a) = (ch(base), ch(&best.1));
        let why = if explained < 0.1 {
            format!(
                "explains little ({:.0} % of the error): error {:.3} -> {:.3} (scatter between packings {:.3}). Its signature would be: {}",
                100.0 * explained,
                e0,
                best.1.error,
                scatter,
                info.signature
            )
        } else {
            format!(
                "removes {:.0} % of the error ({:.3} -> {:.3}{}; tau {:.3} -> {:.3}, sigma_v {:.3} -> {:.3}, r_u {:.3} -> {:.3}). {} Signature: {}",
                100.0 * explained,
                e0,
                best.1.error,
                if best.1.error <= scatter {
                    format!(", within the scatter between packings {scatter:.3}")
                } else {
                    String::new()
                },
                b.tau,
                a.tau,
                b.sigma_v,
                a.sigma_v,
                b.ru,
                a.ru,
                info.physics,
                info.signature
            )
        };
        ranking.push(Ranked {
            effect: info.name.to_string(),
            explained,
            estimate,
            why,
            error: best.1.error,
            ensemble_errors: Vec::new(),
            spread_misfit: None,
            log_density: None,
        });
    }
    // equal shares (both at the scatter) go to the lower error
    ranking.sort_by(|a, b| {
        b.explained
            .total_cmp(&a.explained)
            .then(a.error.total_cmp(&b.error))
    });
    ranking
}

/// The share of error `e0` that error `e` removes above the scatter between packings (error
/// below the scatter explains nothing): what every candidate's and distortion's `explained`
/// is.
pub(crate) fn share_removed(e0: f64, e: f64, scatter: f64) -> f64 {
    if e0 > 0.0 {
        ((e0 - e.max(scatter)) / e0).clamp(0.0, 1.0)
    } else {
        0.0
    }
}
