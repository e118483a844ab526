//! Diagnose's last round: the best candidates judged on an ensemble of packings.
//!
//! The probes run on the model's packing only, and a small specimen's response differs
//! between packings as much as an effect does: a candidate can come first there by the luck
//! of one packing. So the best few candidates run once more at their estimate on the packings
//! that measured the scatter (the same packings for every candidate, so that two candidates
//! differ by the effect only), and are ranked by their mean error over the ensemble. Two
//! candidates whose errors, packing by packing, differ by less than the packings' spread
//! allows (a paired t-test at 90 %) cannot be told apart on those packings; the ensemble then
//! grows, two packings a round (every judged candidate and the scenario as it is on each) up
//! to [`MAX_PACKINGS`], so that its size follows the scatter: three packings where the best
//! leads clearly, more where the packings' spread hides the difference. A pair still
//! undecided at the largest ensemble is named in the diagnosis.
use super::compare::Comparison;
use super::probe::{Scored, Study, StudyRun};
use super::ranking::{FailedRun, Ranked};
use super::spread;
use std::collections::BTreeMap;

/// How many of the best candidates the ensemble judges.
pub const JUDGED: usize = 3;

/// The most packings the ensemble grows to, the model's among them, while it cannot tell
/// the best candidate from another.
pub const MAX_PACKINGS: usize = 7;

/// Packings added a round while a pair is undecided.
const ADDED: usize = 2;

/// The ensemble's verdict on the best candidates.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Judged {
    /// The scenario as it is on each packing of the ensemble (the model's first).
    pub baseline_errors: Vec<f64>,
    /// The ensemble's packing seeds (the model's first).
    pub packings: Vec<u64>,
    /// How far the measurements lie from the scenario as it is, in units of its ensemble's
    /// spread and the noise (`spread::misfit`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub baseline_spread_misfit: Option<f64>,
    /// The pairs the first packings could not tell apart, for which the ensemble grew (empty
    /// when the first packings decided).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub grew_for: Vec<[String; 2]>,
    /// Pairs of candidates the ensemble cannot tell apart, the better first.
    pub undecided: Vec<[String; 2]>,
}

/// Each judged candidate's errors (by its index in the ranking), packing by packing in the
/// order of [`Judged::packings`].
type Errors = BTreeMap<usize, Vec<f64>>;

/// What the ensemble's runs gave so far, compared with the measurements packing by packing
/// in the order of [`Judged::packings`]: each judged candidate's (by its index in the
/// ranking) and the scenario as it is.
struct Members {
    candidates: BTreeMap<usize, Vec<Comparison>>,
    base: Vec<Comparison>,
}

impl Members {
    /// The judged candidates' errors, read from their comparisons.
    fn errors(&self) -> Errors {
        self.candidates
            .iter()
            .map(|(&i, c)| (i, c.iter().map(|x| x.error).collect()))
            .collect()
    }
}

fn mean(e: &[f64]) -> f64 {
    e.iter().sum::<f64>() / e.len().max(1) as f64
}

/// Run the best [`JUDGED`] candidates of `ranking` that explain anything at their estimate
/// on every packing of the ensemble (`seeds`, beside the model's; `baseline` is the scenario
/// as it is on the model's packing and then on each of them), grow the ensemble while the
/// best cannot be told from another (every judged candidate on each packing added), and
/// rank them first by their mean error, their share recomputed on the ensemble's means. A
/// candidate whose run fails on a first packing keeps its place from the model's packing; a
/// packing added later on which a run fails is left out; each failure is reported.
pub fn judge(
    study: &Study,
    ranking: &mut Vec<Ranked>,
    seeds: &[u64],
    baseline: &[Scored],
    scatter: f64,
    failed: &mut Vec<FailedRun>,
) -> Judged {
    let mut packings = vec![study.model_seed()];
    packings.extend(seeds);
    let mut judged = Judged {
        packings: packings.clone(),
        ..Judged::default()
    };
    let chosen: Vec<usize> = (0..ranking.len())
        .filter(|&i| ranking[i].explained > 0.0)
        .take(JUDGED)
        .collect();
    let mut m = Members {
        candidates: BTreeMap::new(),
        base: baseline.iter().map(|b| b.comparison.clone()).collect(),
    };
    if packings.len() >= 2 && !chosen.is_empty() {
        m.candidates = on_packings(study, ranking, &chosen, &packings, failed);
    }
    // fresh packing seeds for the ensemble to grow by: past the first three of the study's
    // sequence (the model's and the scatter packings, whichever of them ran)
    let mut fresh = study
        .ensemble_seeds(3 + 4 * MAX_PACKINGS)
        .into_iter()
        .skip(3)
        .filter(|s| !packings.contains(s));
    let all: Vec<usize> = m.candidates.keys().copied().collect();
    let mut group = contenders(&m.errors(), &all);
    for &other in group.iter().skip(1) {
        judged.grew_for.push([
            ranking[group[0]].effect.clone(),
            ranking[other].effect.clone(),
        ]);
    }
    // every judged candidate runs on the packings added, so that all are judged on the same
    // ensemble; it stops growing when the best stands apart from every other
    while group.len() > 1 && judged.packings.len() < MAX_PACKINGS {
        if !grow(study, ranking, &mut fresh, &mut judged, &mut m, failed) {
            break;
        }
        group = contenders(&m.errors(), &all);
    }
    let errors = m.errors();
    judged.baseline_errors = m.base.iter().map(|c| c.error).collect();
    judged.baseline_spread_misfit = spread::misfit(&m.base.iter().collect::<Vec<_>>());
    score(ranking, &m, &errors, &judged.baseline_errors, scatter);
    // the judged candidates first, by their mean error; the rest as they were
    let mut order = all;
    order.sort_by(|a, b| mean(&errors[a]).total_cmp(&mean(&errors[b])));
    // pairs the ensemble cannot tell apart: each against the best
    if let Some(&best) = order.first() {
        for &other in order.iter().skip(1) {
            if !apart(&paired(&errors[&other], &errors[&best])) {
                judged
                    .undecided
                    .push([ranking[best].effect.clone(), ranking[other].effect.clone()]);
            }
        }
    }
    let first = order.iter().map(|&i| ranking[i].clone());
    let rest = (0..ranking.len())
        .filter(|i| !errors.contains_key(i))
        .map(|i| ranking[i].clone());
    *ranking = first.chain(rest).collect();
    judged
}

/// Each judged candidate's share, reason, errors and spread misfit on the ensemble
/// (`errors` its errors, `baseline` the scenario's as it is, packing by packing).
fn score(ranking: &mut [Ranked], m: &Members, errors: &Errors, baseline: &[f64], scatter: f64) {
    for (&i, e) in errors {
        let r = &mut ranking[i];
        let e0 = mean(baseline);
        let mean_e = mean(e);
        r.explained = if e0 > 0.0 {
            ((e0 - mean_e.max(scatter)) / e0).clamp(0.0, 1.0)
        } else {
            0.0
        };
        r.spread_misfit = spread::misfit(&m.candidates[&i].iter().collect::<Vec<_>>());
        r.why = format!(
            "on {} packings, at its estimate: error {e0:.3} -> {mean_e:.3} (each {}){}. {}",
            e.len(),
            e.iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>()
                .join(", "),
            r.spread_misfit.map_or(String::new(), |z| format!(
                "; the data lie {z:.1} spreads from its ensemble's mean"
            )),
            r.why
        );
        r.ensemble_errors = e.clone();
    }
}

/// The worse candidate's errors less the better's, packing by packing.
fn paired(worse: &[f64], better: &[f64]) -> Vec<f64> {
    worse.iter().zip(better).map(|(a, b)| a - b).collect()
}

/// Among candidates `among`, the best by its mean
/// error and those the packings cannot tell from it; the best alone when every other is
/// apart.
fn contenders(errors: &Errors, among: &[usize]) -> Vec<usize> {
    let mut order: Vec<usize> = among.to_vec();
    order.sort_by(|a, b| mean(&errors[a]).total_cmp(&mean(&errors[b])));
    let Some(&best) = order.first() else {
        return Vec::new();
    };
    let mut group = vec![best];
    group.extend(
        order
            .iter()
            .skip(1)
            .filter(|o| !apart(&paired(&errors[o], &errors[&best]))),
    );
    group
}

/// Run `runs` in one batch and cut the results into rows of `width`: a row whose every run
/// succeeded, in order, or `None` (each failure reported in `failed`).
fn rows(
    study: &Study,
    runs: &[StudyRun],
    width: usize,
    failed: &mut Vec<FailedRun>,
) -> Vec<Option<Vec<Comparison>>> {
    let mut results = study.run_batch(runs).into_iter().zip(runs);
    let mut out = Vec::new();
    for _ in 0..runs.len() / width.max(1) {
        let mut row = Vec::new();
        for _ in 0..width {
            let (r, run) = results.next().expect("one result a run");
            match r {
                Ok(s) => row.push(s.comparison),
                Err(err) => failed.push(FailedRun {
                    run: run.tag(),
                    error: format!("{err:#}"),
                    replaced_by: None,
                }),
            }
        }
        out.push((row.len() == width).then_some(row));
    }
    out
}

/// The run of judged candidate `r` at its estimate on packing `seed`.
fn candidate_run(study: &Study, r: &Ranked, seed: u64) -> StudyRun {
    let tag = format!("{}-ensemble", r.effect);
    study.run_on(Some(&r.effect), &r.estimate, &tag, seed)
}

/// The candidates `chosen` at their estimate on the ensemble's first packings, packing by
/// packing; a candidate with a failed run is left out (and the failure reported).
fn on_packings(
    study: &Study,
    ranking: &[Ranked],
    chosen: &[usize],
    packings: &[u64],
    failed: &mut Vec<FailedRun>,
) -> BTreeMap<usize, Vec<Comparison>> {
    let runs: Vec<StudyRun> = chosen
        .iter()
        .flat_map(|&i| packings.iter().map(move |&s| (i, s)))
        .map(|(i, s)| candidate_run(study, &ranking[i], s))
        .collect();
    let rows = rows(study, &runs, packings.len(), failed);
    chosen
        .iter()
        .zip(rows)
        .filter_map(|(&i, row)| row.map(|c| (i, c)))
        .collect()
}

/// One round of growth: the scenario as it is and every judged candidate on up to [`ADDED`]
/// fresh packings; a packing on which every run succeeded joins the ensemble (its
/// comparisons appended), one with a failed run is left out and the failure reported.
/// Whether any packing joined.
fn grow(
    study: &Study,
    ranking: &[Ranked],
    fresh: &mut impl Iterator<Item = u64>,
    judged: &mut Judged,
    m: &mut Members,
    failed: &mut Vec<FailedRun>,
) -> bool {
    let room = MAX_PACKINGS - judged.packings.len();
    let seeds: Vec<u64> = fresh.take(ADDED.min(room)).collect();
    let group: Vec<usize> = m.candidates.keys().copied().collect();
    let mut runs = Vec::new();
    for &s in &seeds {
        runs.push(StudyRun::Packing { seed: s });
        runs.extend(group.iter().map(|&i| candidate_run(study, &ranking[i], s)));
    }
    let mut joined = false;
    for (&s, row) in seeds
        .iter()
        .zip(rows(study, &runs, group.len() + 1, failed))
    {
        let Some(row) = row else { continue };
        let mut row = row.into_iter();
        judged.packings.push(s);
        m.base.push(row.next().expect("the scenario as it is"));
        for (i, c) in group.iter().zip(row) {
            m.candidates.get_mut(i).expect("a judged candidate").push(c);
        }
        joined = true;
    }
    joined
}

/// Whether paired differences `d` (the worse candidate's errors less the better's, packing
/// by packing) put the two apart: their mean above its one-sided 90 % bound of zero.
pub fn apart(d: &[f64]) -> bool {
    let n = d.len() as f64;
    if d.len() < 2 {
        return false;
    }
    let m = d.iter().sum::<f64>() / n;
    let sd = (d.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)).sqrt();
    let t = super::student::upper_quantile(d.len() - 1, 0.10);
    m > t * sd / n.sqrt() && m > 0.0
}

#[cfg(test)]
mod tests {
    use super::{apart, contenders, Errors};

    #[test]
    fn paired_differences_are_apart_only_beyond_their_spread() {
        // the same lead on every packing: apart
        assert!(apart(&[0.1, 0.12, 0.11]));
        // a lead on one packing, a loss on another: not apart
        assert!(!apart(&[0.3, -0.1, 0.05]));
        // one packing cannot tell
        assert!(!apart(&[0.5]));
        // a mean lead of 0.1 with a spread of 0.05 on 3 packings: t = 3.46 > 1.886
        assert!(apart(&[0.05, 0.1, 0.15]));
        // the same spread around a lead of 0.04: t = 1.39, not apart
        assert!(!apart(&[-0.01, 0.04, 0.09]));
    }

    #[test]
    fn the_ensemble_grows_only_for_those_it_cannot_tell_from_the_best() {
        let errors: Errors = [
            (0, vec![0.20, 0.22, 0.21]),
            // behind the best by 0.1 on every packing: apart
            (1, vec![0.30, 0.32, 0.31]),
            // ahead on one packing, behind on two: not apart
            (2, vec![0.15, 0.30, 0.25]),
        ]
        .into_iter()
        .collect();
        assert_eq!(contenders(&errors, &[0, 1, 2]), vec![0, 2]);
        // the best is the lowest mean, whatever the order asked in
        assert_eq!(contenders(&errors, &[2, 1, 0]), vec![0, 2]);
        // every other apart: the best alone, and the ensemble stops growing
        assert_eq!(contenders(&errors, &[0, 1]), vec![0]);
        assert!(contenders(&errors, &[]).is_empty());
    }
}
