//! Which physical effect the model most likely lacks.
//!
//! The scenario runs as it is (the baseline); then every catalogue effect it lacks is probed:
//! parametric effects at their probe value and at half of it (and further out while the error
//! still falls at the largest), switches on. The share of the baseline error a probe removes
//! is what the effect explains; for a parametric effect the errors at the scenario's own value
//! and the probes give a parabola whose minimum is the parameter estimate, and the best
//! candidates run once more there (a probe that falls on the scenario's own value is replaced
//! by one at a quarter of it). Two more packings of the scenario as it is measure the scatter
//! between packings, below which no error is explained. Runs go in parallel and share the
//! consolidated specimen when the effect acts only during shear.
use super::distortion::{self, Distortion};
use super::ensemble::{judge, Judged};
pub use super::parabola::parabola_through;
use super::probe::{ClusterLog, Scored, Study, StudyRun, PACKING_STRIDE};
use super::ranking::{rank, ProbeRun};
pub use super::ranking::{FailedRun, Ranked};
use super::verdict::verdict;
pub use super::verdict::CLAIM_SHARE;
use crate::effects::EffectInfo;
use crate::error::{Context, Result};
use serde::Serialize;
use std::collections::BTreeMap;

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
    /// The best candidates judged on the ensemble of packings, and the pairs it cannot tell
    /// apart.
    pub ensemble: Judged,
    /// Errors of the measurement no effect describes (a strain scale, a load-cell offset),
    /// each fitted to the scenario as it is on the ensemble's first packings: one that
    /// matches the data as well as the best effect keeps that effect from being claimed.
    pub distortions: Vec<Distortion>,
    /// Verdict in words.
    pub verdict: String,
    /// The quasi-static checks the host (the scenario as it is, on the model's packing)
    /// fails, as its run reported them: a host that fails them measures its own inertia and
    /// boundaries beside the effects.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub host_fails: Vec<String>,
    /// Runs that failed, with their errors (a failed scatter packing names its replacement).
    pub failed_runs: Vec<FailedRun>,
    /// Runs taken from an earlier diagnosis in the same output directory.
    pub reused_runs: usize,
    /// What the runs on a cluster went through (absent for local runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cluster: Option<ClusterLog>,
}

/// Seed offsets of the two extra packings that measure the scatter between packings (the
/// second and third packings of an ensemble).
const SCATTER_SEEDS: [u64; 2] = [PACKING_STRIDE, 2 * PACKING_STRIDE];

/// Further packing seeds tried in place of a scatter packing that fails (its seed plus
/// multiples of this), at most [`REPLACEMENTS`] of them.
const REPLACEMENT_STRIDE: u64 = 104_729;
const REPLACEMENTS: u64 = 3;

/// How many of the best parametric candidates get one more run at their estimate.
const REFINED: usize = 3;

/// A probe of `effect` at `params` in sub-folder `tag`.
fn probe(effect: &str, params: BTreeMap<String, f64>, tag: String) -> StudyRun {
    StudyRun::Probe {
        effect: effect.into(),
        params,
        tag,
        seed: None,
    }
}

/// Run more probes of effects already probed, adding them to their runs; a probe that fails
/// is reported in `failed`.
fn probe_more(
    study: &Study,
    jobs: &[StudyRun],
    by_effect: &mut BTreeMap<String, Vec<ProbeRun>>,
    failed: &mut Vec<FailedRun>,
) {
    for (job, r) in jobs.iter().zip(study.run_batch(jobs)) {
        let StudyRun::Probe {
            effect,
            params,
            tag,
            ..
        } = job
        else {
            continue;
        };
        match r {
            Ok(s) => by_effect.get_mut(effect).unwrap().push((params.clone(), s)),
            Err(e) => failed.push(FailedRun {
                run: tag.clone(),
                error: format!("{e:#}"),
                replaced_by: None,
            }),
        }
    }
}

/// The scatter packings: `first` holds the runs of the packings `seeds`; one that failed is
/// replaced by another packing seed (up to [`REPLACEMENTS`] tries), and the failure is
/// reported in `failed`. Fails only when no packing besides the model's could be run.
fn scatter_packings(
    study: &Study,
    seeds: &[u64],
    first: Vec<Result<Scored>>,
    failed: &mut Vec<FailedRun>,
) -> Result<Vec<(u64, Scored)>> {
    let mut done = Vec::new();
    // (the packing's own seed, the seed last tried, its error)
    let mut pending: Vec<(u64, u64, crate::Error)> = Vec::new();
    for (seed, r) in seeds.iter().zip(first) {
        match r {
            Ok(s) => done.push((*seed, s)),
            Err(e) => pending.push((*seed, *seed, e)),
        }
    }
    for k in 1..=REPLACEMENTS {
        if pending.is_empty() {
            break;
        }
        let jobs: Vec<StudyRun> = pending
            .iter()
            .map(|p| StudyRun::Packing {
                seed: p.0.wrapping_add(k * REPLACEMENT_STRIDE),
            })
            .collect();
        let runs = study.run_batch(&jobs);
        let mut still = Vec::new();
        for ((own, last, e), (job, r)) in pending.into_iter().zip(jobs.iter().zip(runs)) {
            let StudyRun::Packing { seed: next } = *job else {
                unreachable!("only packings are replaced")
            };
            failed.push(FailedRun {
                run: format!("packing-{last}"),
                error: format!("{e:#}"),
                replaced_by: Some(format!("packing-{next}")),
            });
            match r {
                Ok(s) => done.push((next, s)),
                Err(e) => still.push((own, next, e)),
            }
        }
        pending = still;
    }
    for (_, last, e) in pending {
        failed.push(FailedRun {
            run: format!("packing-{last}"),
            error: format!("{e:#}"),
            replaced_by: None,
        });
    }
    if done.is_empty() {
        crate::bail!(
            "no packing besides the model's could be run to measure the scatter between packings: {}",
            failed
                .iter()
                .map(|f| format!("{}: {}", f.run, f.error))
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
    Ok(done)
}

/// Rounds of [`reach_out`] at most, each four times further than the last (a probe of 20 N
/// reaches 5 kN).
const REACH_ROUNDS: usize = 4;

/// A parameter whose error still falls at its largest probe (the best of its runs and below
/// the baseline) is probed further out, four times as far each round and within its range,
/// until it stops falling: a catalogue's probe value is a guess at a typical device (a drive
/// friction of 20 N), and a specimen or a laboratory can lie far beyond it. An effect that
/// acts only during shear shears the baseline's own specimen, so any fall is the effect's
/// (a drive friction of 20 N where the laboratory's is 900 N moves the error by a few
/// tenths of a percent, and in the right direction); one that prepares its own specimen
/// must fall by 2 % or more to stand out of its packing's noise.
fn reach_out(
    study: &Study,
    candidates: &[EffectInfo],
    e0: f64,
    by_effect: &mut BTreeMap<String, Vec<ProbeRun>>,
    failed: &mut Vec<FailedRun>,
) {
    for round in 1..=REACH_ROUNDS {
        let mut jobs = Vec::new();
        for info in candidates {
            let (Some(p), Some(runs)) = (info.params.first(), by_effect.get(info.name)) else {
                continue;
            };
            let far = runs
                .iter()
                .max_by(|a, b| a.0[p.name].total_cmp(&b.0[p.name]))
                .expect("an effect in by_effect has runs");
            let x = far.0[p.name];
            let margin = if info.shear_only { 1.0 } else { 0.98 };
            let falling =
                runs.iter().all(|r| r.1.error >= far.1.error) && far.1.error < margin * e0;
            if falling && x > 0.0 && x < p.max {
                let m = BTreeMap::from([(p.name.to_string(), (4.0 * x).min(p.max))]);
                jobs.push(probe(info.name, m, format!("{}-far{round}", info.name)));
            }
        }
        if jobs.is_empty() {
            return;
        }
        probe_more(study, &jobs, by_effect, failed);
    }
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
    let jobs = first_round(seed, &candidates);
    let mut results = study.run_batch(&jobs).into_iter();
    let base = results
        .next()
        .unwrap()
        .context("the baseline run (the scenario as it is, on the model's packing) failed")?;
    let seeds: Vec<u64> = SCATTER_SEEDS
        .iter()
        .map(|o| seed.wrapping_add(*o))
        .collect();
    let first: Vec<Result<Scored>> = seeds.iter().map(|_| results.next().unwrap()).collect();
    let mut failed = Vec::new();
    let members = scatter_packings(study, &seeds, first, &mut failed)?;
    let mut packings = vec![base.clone()];
    packings.extend(members.iter().map(|m| m.1.clone()));
    let scatter = study.scatter(&packings);
    let probes = jobs.into_iter().skip(1 + seeds.len()).zip(results);
    let (mut by_effect, not_applicable) = by_effect(probes);
    let e0 = base.error;
    reach_out(study, &candidates, e0, &mut by_effect, &mut failed);
    let parabola = estimates(study, &candidates, e0, &mut by_effect, &mut failed);
    let mut ranking = rank(
        &candidates,
        &not_applicable,
        &by_effect,
        &parabola,
        &base,
        scatter,
    );
    // the best candidates on the ensemble of packings
    let seeds: Vec<u64> = members.iter().map(|m| m.0).collect();
    let ensemble = judge(
        study,
        &mut ranking,
        (&seeds, &by_effect),
        &packings,
        scatter,
        &mut failed,
    );
    // errors of the measurement no effect describes, fitted without a run
    let distortions = distortion::fitted(study, &packings, scatter);
    let (unexplained, mut verdict) = verdict(&ranking, &base, scatter, &ensemble, &distortions);
    let baseline_run = StudyRun::AsIs {
        tag: "baseline".into(),
    };
    let host_fails = study
        .made_in(&baseline_run)
        .map_or_else(Vec::new, |dir| host_fails(&dir));
    if !host_fails.is_empty() {
        verdict.push_str(&format!(
            " (the host fails its own quasi-static checks: {}; its runs measure inertia and boundaries beside the effects)",
            host_fails.join("; ")
        ));
    }
    Ok(Diagnosis {
        baseline_error: e0,
        scatter,
        ranking,
        unexplained,
        ensemble,
        distortions,
        verdict,
        host_fails,
        failed_runs: failed,
        reused_runs: study.reused(),
        cluster: study.cluster_log(),
    })
}

/// Each parametric candidate's estimate, from the parabola through the baseline and its
/// probes: the best few, and those that needed one more probe, run once more at it (their
/// runs join `by_effect`), so that they are ranked at their own best value rather than at
/// the catalogue's probe values.
fn estimates<'a>(
    study: &Study,
    candidates: &'a [EffectInfo],
    e0: f64,
    by_effect: &mut BTreeMap<String, Vec<ProbeRun>>,
    failed: &mut Vec<FailedRun>,
) -> BTreeMap<&'a str, (&'a str, f64)> {
    let (own, extra) = own_values(candidates, by_effect, e0);
    // the parabola through the baseline and the probes estimates each parameter
    let estimate_of = |info: &EffectInfo, runs: &[ProbeRun]| {
        let p = &info.params[0];
        let x0 = own[info.name];
        let mut pts: Vec<(f64, f64)> = vec![(x0, e0)];
        pts.extend(
            runs.iter()
                .map(|r| (r.0[p.name], r.1.error))
                .filter(|r| r.0 != x0),
        );
        let lo = p.default.unwrap_or(p.min).max(p.min);
        let far = pts.iter().map(|q| q.0).fold(p.probe, f64::max);
        parabola_through(&pts, lo, p.max.min(4.0 * far))
    };
    let mut parabola = BTreeMap::new();
    for info in candidates {
        if let (Some(p), Some(runs)) = (info.params.first(), by_effect.get(info.name)) {
            if !extra
                .iter()
                .any(|j| matches!(j, StudyRun::Probe { effect, .. } if effect == info.name))
            {
                parabola.insert(info.name, (p.name, estimate_of(info, runs)));
            }
        }
    }
    // the best few parametric candidates run once more at their estimate, beside the extra
    // probes
    let best_error =
        |runs: &[ProbeRun]| runs.iter().map(|r| r.1.error).fold(f64::INFINITY, f64::min);
    let mut order: Vec<&str> = parabola
        .iter()
        .filter(|(name, (k, x))| {
            by_effect[**name]
                .iter()
                .all(|r| super::ranking::apart(r.0[*k], *x))
        })
        .map(|(name, _)| *name)
        .collect();
    order.sort_by(|a, b| best_error(&by_effect[*a]).total_cmp(&best_error(&by_effect[*b])));
    let mut second: Vec<StudyRun> = order
        .iter()
        .take(REFINED)
        .map(|name| {
            let (k, x) = parabola[name];
            let mut m = BTreeMap::new();
            m.insert(k.to_string(), x);
            probe(name, m, format!("{name}-estimate"))
        })
        .collect();
    second.extend(extra);
    probe_more(study, &second, by_effect, failed);
    // the effects probed once more run at their estimate too
    let mut third = Vec::new();
    for info in candidates {
        if let (Some(p), Some(runs)) = (info.params.first(), by_effect.get(info.name)) {
            if !parabola.contains_key(info.name) {
                let x = estimate_of(info, runs);
                parabola.insert(info.name, (p.name, x));
                if runs.iter().all(|r| r.0[p.name] != x) && x != own[info.name] {
                    let m = BTreeMap::from([(p.name.to_string(), x)]);
                    third.push(probe(info.name, m, format!("{}-estimate", info.name)));
                }
            }
        }
    }
    probe_more(study, &third, by_effect, failed);
    parabola
}

/// The quasi-static warnings of the run in `dir` (its summary.json): the unbalanced-force
/// ratio, the inertial number, the top/bottom shear stress difference.
fn host_fails(dir: &std::path::Path) -> Vec<String> {
    let Ok(text) = std::fs::read_to_string(dir.join("summary.json")) else {
        return Vec::new();
    };
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    v["warnings"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|w| w.as_str())
        .filter(|w| crate::measure::quasi_static::is_check(w))
        .map(String::from)
        .collect()
}

/// The first round: the baseline, the scatter packings, and each candidate switched on or
/// at half and all of its probe value.
fn first_round(seed: u64, candidates: &[EffectInfo]) -> Vec<StudyRun> {
    let mut jobs = vec![StudyRun::AsIs {
        tag: "baseline".into(),
    }];
    jobs.extend(SCATTER_SEEDS.iter().map(|o| StudyRun::Packing {
        seed: seed.wrapping_add(*o),
    }));
    // (the baseline and these packings come first in the results)
    for info in candidates {
        if info.params.is_empty() {
            jobs.push(probe(
                info.name,
                BTreeMap::new(),
                format!("{}-on", info.name),
            ));
        }
        for p in info.params.iter().take(1) {
            for (k, x) in [("half", 0.5 * p.probe), ("probe", p.probe)] {
                let mut m = BTreeMap::new();
                m.insert(p.name.to_string(), x);
                jobs.push(probe(info.name, m, format!("{}-{k}", info.name)));
            }
        }
    }
    jobs
}

/// The probes' results by effect, and the effects that do not fit this device or specimen
/// with their error (reported, not fatal).
fn by_effect(
    probes: impl Iterator<Item = (StudyRun, Result<Scored>)>,
) -> (BTreeMap<String, Vec<ProbeRun>>, BTreeMap<String, String>) {
    let mut by_effect: BTreeMap<String, Vec<ProbeRun>> = BTreeMap::new();
    let mut not_applicable: BTreeMap<String, String> = BTreeMap::new();
    for (job, r) in probes {
        let StudyRun::Probe { effect, params, .. } = job else {
            unreachable!("probes follow the baseline and the packings")
        };
        match r {
            Ok(s) => by_effect.entry(effect).or_default().push((params, s)),
            Err(e) => {
                not_applicable.insert(effect, format!("{e:#}"));
            }
        }
    }
    (by_effect, not_applicable)
}

/// The scenario's own value of each parameter is where the baseline stands: the
/// parameter's default, or a probe whose run is the baseline's own (a cap friction probed
/// at the scenario's value); such an effect gets one more probe, at a quarter of it.
fn own_values<'a>(
    candidates: &'a [EffectInfo],
    by_effect: &BTreeMap<String, Vec<ProbeRun>>,
    e0: f64,
) -> (BTreeMap<&'a str, f64>, Vec<StudyRun>) {
    let mut own = BTreeMap::new();
    let mut extra = Vec::new();
    for info in candidates {
        let (Some(p), Some(runs)) = (info.params.first(), by_effect.get(info.name)) else {
            continue;
        };
        let lo = p.default.unwrap_or(p.min).max(p.min);
        // every probe equal to the baseline: the effect does nothing here, probe no more
        let same: Vec<_> = runs.iter().filter(|r| r.1.error == e0).collect();
        match same.first() {
            Some(r) if same.len() < runs.len() => {
                let x = r.0[p.name];
                own.insert(info.name, x);
                let m = BTreeMap::from([(p.name.to_string(), 0.25 * x)]);
                extra.push(probe(info.name, m, format!("{}-quarter", info.name)));
            }
            _ => {
                own.insert(info.name, lo);
            }
        }
    }
    (own, extra)
}
