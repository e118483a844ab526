//! Which physical effect the model most likely lacks.
//!
//! The scenario runs as it is (the baseline); then every catalogue effect it lacks is probed:
//! parametric effects at their probe value and at half of it, switches on. The share of the
//! baseline error a probe removes is what the effect explains; for a parametric effect the
//! three errors (0, p/2, p) give a parabola whose minimum is the parameter estimate, and the
//! best candidates run once more there. Two more packings of the scenario as it is measure the
//! scatter between packings, below which no error is explained. Runs go in parallel and share
//! the consolidated specimen when the effect acts only during shear.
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
    /// Mean error between three packings of the scenario as it is: the floor no effect can
    /// go below on a specimen it was not prepared from.
    pub scatter: f64,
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

/// A run of the diagnosis.
enum Job {
    /// The scenario as it is, on the model's packing.
    AsIs,
    /// The scenario as it is, on another packing (for the scatter).
    Packing(u64),
    /// One more effect at these parameters, in this sub-folder.
    Probe(String, BTreeMap<String, f64>, String),
}

/// Seed offsets of the two extra packings that measure the scatter between packings.
const SCATTER_SEEDS: [u64; 2] = [7919, 15838];

/// How many of the best parametric candidates get one more run at their estimate.
const REFINED: usize = 3;

fn run_jobs(study: &Study, jobs: &[Job]) -> Vec<Result<Scored>> {
    jobs.par_iter()
        .map(|j| match j {
            Job::AsIs => study.score(None, &BTreeMap::new(), "baseline"),
            Job::Packing(seed) => study.score_packing(*seed, &format!("packing-{seed}")),
            Job::Probe(e, p, tag) => study.score(Some(e), p, tag),
        })
        .collect()
}

/// Run the diagnosis.
///
/// Besides the baseline and the probes, the scenario as it is runs on two more packings: the
/// mean error between the three packings is the *scatter*, what any model scores against a
/// specimen it was not prepared from. Error an effect removes below the scatter is packing
/// noise, not physics, so `explained` counts only what it removes above it. The three best
/// parametric candidates run once more at their estimate, so that they are ranked at their
/// own best value rather than at the catalogue's probe values.
pub fn diagnose(study: &Study) -> Result<Diagnosis> {
    let present = study.present();
    let candidates: Vec<_> = study
        .catalogue
        .infos()
        .filter(|i| !present.iter().any(|p| p == i.name))
        .cloned()
        .collect();
    // every run is independent: run them all in parallel
    let seed = study.model_seed();
    let mut jobs = vec![Job::AsIs];
    jobs.extend(
        SCATTER_SEEDS
            .iter()
            .map(|o| Job::Packing(seed.wrapping_add(*o))),
    );
    for info in &candidates {
        if info.params.is_empty() {
            jobs.push(Job::Probe(
                info.name.into(),
                BTreeMap::new(),
                format!("{}-on", info.name),
            ));
        }
        for p in info.params.iter().take(1) {
            for (k, x) in [("half", 0.5 * p.probe), ("probe", p.probe)] {
                let mut m = BTreeMap::new();
                m.insert(p.name.to_string(), x);
                jobs.push(Job::Probe(
                    info.name.into(),
                    m,
                    format!("{}-{k}", info.name),
                ));
            }
        }
    }
    let mut results = run_jobs(study, &jobs).into_iter();
    let base = results.next().unwrap()?;
    let packings = [
        base.clone(),
        results.next().unwrap()?,
        results.next().unwrap()?,
    ];
    let mut pairs = Vec::new();
    for i in 0..packings.len() {
        for j in i + 1..packings.len() {
            pairs.push(study.distance(&packings[i], &packings[j]));
        }
    }
    let scatter = pairs.iter().sum::<f64>() / pairs.len() as f64;
    let mut by_effect: BTreeMap<String, Vec<ProbeRun>> = BTreeMap::new();
    let mut not_applicable: BTreeMap<String, String> = BTreeMap::new();
    for (job, r) in jobs.into_iter().skip(3).zip(results) {
        let Job::Probe(effect, params, _) = job else {
            unreachable!("probes follow the baseline and the packings")
        };
        match r {
            Ok(s) => by_effect.entry(effect).or_default().push((params, s)),
            // an effect that does not fit this device or specimen is reported, not fatal
            Err(e) => {
                not_applicable.insert(effect, format!("{e:#}"));
            }
        }
    }
    let e0 = base.error;
    // the parabola through (0, e0), (p/2, e1), (p, e2) estimates each parameter
    let mut parabola = BTreeMap::new();
    for info in &candidates {
        let (Some(p), Some(runs)) = (info.params.first(), by_effect.get(info.name)) else {
            continue;
        };
        let at = |x: f64| {
            runs.iter()
                .find(|r| r.0[p.name] == x)
                .map_or(e0, |r| r.1.error)
        };
        let lo = p.default.unwrap_or(p.min).max(p.min);
        let x = parabola_minimum(
            0.5 * p.probe,
            [e0, at(0.5 * p.probe), at(p.probe)],
            lo,
            p.max.min(4.0 * p.probe),
        );
        parabola.insert(info.name, (p.name, x));
    }
    // the best few parametric candidates run once more at their estimate
    let best_error =
        |runs: &[ProbeRun]| runs.iter().map(|r| r.1.error).fold(f64::INFINITY, f64::min);
    let mut order: Vec<&str> = parabola
        .iter()
        .filter(|(name, (k, x))| {
            by_effect[**name]
                .iter()
                .all(|r| (r.0[*k] - x).abs() > 1e-9 * x.abs().max(1e-300))
        })
        .map(|(name, _)| *name)
        .collect();
    order.sort_by(|a, b| best_error(&by_effect[*a]).total_cmp(&best_error(&by_effect[*b])));
    let refine: Vec<Job> = order
        .iter()
        .take(REFINED)
        .map(|name| {
            let (k, x) = parabola[name];
            let mut m = BTreeMap::new();
            m.insert(k.to_string(), x);
            Job::Probe(name.to_string(), m, format!("{name}-estimate"))
        })
        .collect();
    for (job, r) in refine.iter().zip(run_jobs(study, &refine)) {
        if let (Job::Probe(effect, params, _), Ok(s)) = (job, r) {
            by_effect.get_mut(effect).unwrap().push((params.clone(), s));
        }
    }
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
        let estimate = if info.params.is_empty() {
            BTreeMap::new()
        } else if best.1.error < e0 {
            best.0.clone()
        } else {
            // no probe improved: the parabola's estimate (usually the lower bound) stands
            let (k, x) = parabola[info.name];
            BTreeMap::from([(k.to_string(), x)])
        };
        let explained = if e0 > 0.0 {
            ((e0 - best.1.error.max(scatter)) / e0).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let ch = |s: &Scored| s.comparison.channels;
        let (b, a) = (ch(&base), ch(&best.1));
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
        });
    }
    // equal shares (both at the scatter) go to the lower error
    ranking.sort_by(|a, b| {
        b.explained
            .total_cmp(&a.explained)
            .then(a.error.total_cmp(&b.error))
    });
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
        _ if e0 <= scatter => format!(
            "the model as it is matches the measurements within the scatter between packings (error {e0:.3}, scatter {scatter:.3}): no effect is needed"
        ),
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
        scatter,
        ranking,
        unexplained,
        verdict,
    })
}
