//! Which physical effect the model most likely lacks.
//!
//! The scenario runs as it is (the baseline); then every catalogue effect it lacks is probed:
//! parametric effects at their probe value and at half of it, switches on. The share of the
//! baseline error a probe removes is what the effect explains; for a parametric effect the
//! three errors (0, p/2, p) give a parabola whose minimum is the parameter estimate. Probes run
//! in parallel and share the consolidated specimen when the effect acts only during shear.
use super::probe::{Scored, Study};
use anyhow::Result;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;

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
}

/// The diagnosis.
#[derive(Debug, Clone, Serialize)]
pub struct Diagnosis {
    /// Error of the scenario as it is.
    pub baseline_error: f64,
    /// Effects, best first.
    pub ranking: Vec<Ranked>,
    /// Where the baseline fails, when nothing explains it well.
    pub unexplained: Vec<String>,
    /// Verdict in words.
    pub verdict: String,
}

/// Minimum of the parabola through (0, e0), (h, e1), (2h, e2), inside [lo, hi]; falls back
/// to the best of the three points when the parabola is not convex.
pub fn parabola_minimum(h: f64, e: [f64; 3], lo: f64, hi: f64) -> f64 {
    let curvature = e[0] - 2.0 * e[1] + e[2];
    let best = (0..3).min_by(|a, b| e[*a].total_cmp(&e[*b])).unwrap() as f64 * h;
    if curvature <= 0.0 {
        return best.clamp(lo, hi);
    }
    // x* = h (3 e0 - 4 e1 + e2) / (2 (e0 - 2 e1 + e2))
    let x = h * (3.0 * e[0] - 4.0 * e[1] + e[2]) / (2.0 * curvature);
    x.clamp(lo, hi)
}

/// Parameters of one probe and its score.
type ProbeRun = (BTreeMap<String, f64>, Scored);

/// Run the diagnosis.
pub fn diagnose(study: &Study) -> Result<Diagnosis> {
    let base = study.score(None, &BTreeMap::new(), "baseline")?;
    let present = study.present();
    let candidates: Vec<_> = study
        .catalogue
        .infos()
        .filter(|i| !present.iter().any(|p| p == i.name))
        .cloned()
        .collect();
    // every probe run is independent: run them all in parallel
    let mut jobs: Vec<(String, BTreeMap<String, f64>, String)> = Vec::new();
    for info in &candidates {
        if info.params.is_empty() {
            jobs.push((
                info.name.into(),
                BTreeMap::new(),
                format!("{}-on", info.name),
            ));
        }
        for p in info.params.iter().take(1) {
            for (k, x) in [("half", 0.5 * p.probe), ("probe", p.probe)] {
                let mut m = BTreeMap::new();
                m.insert(p.name.to_string(), x);
                jobs.push((info.name.into(), m, format!("{}-{k}", info.name)));
            }
        }
    }
    let results: Vec<Result<Scored>> = jobs
        .par_iter()
        .map(|(e, p, tag)| study.score(Some(e), p, tag))
        .collect();
    let mut by_effect: BTreeMap<String, Vec<ProbeRun>> = BTreeMap::new();
    let mut not_applicable: BTreeMap<String, String> = BTreeMap::new();
    for (job, r) in jobs.into_iter().zip(results) {
        match r {
            Ok(s) => by_effect.entry(job.0).or_default().push((job.1, s)),
            // an effect that does not fit this device or specimen is reported, not fatal
            Err(e) => {
                not_applicable.insert(job.0, format!("{e:#}"));
            }
        }
    }
    let e0 = base.error;
    let mut ranking = Vec::new();
    for info in &candidates {
        if let Some(why) = not_applicable.get(info.name) {
            ranking.push(Ranked {
                effect: info.name.to_string(),
                explained: 0.0,
                estimate: BTreeMap::new(),
                why: format!("not applicable here: {why}"),
                error: e0,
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
        let mut estimate = BTreeMap::new();
        if let Some(p) = info.params.first() {
            let e1 = runs
                .iter()
                .find(|r| r.0[p.name] == 0.5 * p.probe)
                .map(|r| r.1.error)
                .unwrap_or(e0);
            let e2 = runs
                .iter()
                .find(|r| r.0[p.name] == p.probe)
                .map(|r| r.1.error)
                .unwrap_or(e0);
            let lo = p.default.unwrap_or(p.min).max(p.min);
            estimate.insert(
                p.name.to_string(),
                parabola_minimum(0.5 * p.probe, [e0, e1, e2], lo, p.max.min(4.0 * p.probe)),
            );
        }
        let explained = if e0 > 0.0 {
            ((e0 - best.1.error) / e0).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let ch = |s: &Scored| s.comparison.channels;
        let (b, a) = (ch(&base), ch(&best.1));
        let why = if explained < 0.1 {
            format!(
                "explains little ({:.0} % of the error): error {:.3} -> {:.3}. Its signature would be: {}",
                100.0 * explained,
                e0,
                best.1.error,
                info.signature
            )
        } else {
            format!(
                "removes {:.0} % of the error ({:.3} -> {:.3}; tau {:.3} -> {:.3}, sigma_v {:.3} -> {:.3}, r_u {:.3} -> {:.3}). {} Signature: {}",
                100.0 * explained,
                e0,
                best.1.error,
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
        });
    }
    ranking.sort_by(|a, b| b.explained.total_cmp(&a.explained));
    let top = ranking.first().map_or(0.0, |r| r.explained);
    let unexplained: Vec<String> = if top < 0.3 {
        base.comparison
            .fails_at
            .iter()
            .map(|f| f.note.clone())
            .collect()
    } else {
        Vec::new()
    };
    let verdict = match ranking.first() {
        Some(r) if r.explained >= 0.3 => format!(
            "most likely missing: {} (removes {:.0} % of the error)",
            r.effect,
            100.0 * r.explained
        ),
        Some(r) => format!(
            "no effect in the catalogue explains the error well (best: {}, {:.0} %); the unexplained misfit: {}",
            r.effect,
            100.0 * r.explained,
            if unexplained.is_empty() { "spread over the whole test".to_string() } else { unexplained.join("; ") }
        ),
        None => "every catalogue effect is already in the scenario".into(),
    };
    Ok(Diagnosis {
        baseline_error: e0,
        ranking,
        unexplained,
        verdict,
    })
}
