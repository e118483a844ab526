//! Diagnose's last round: the best candidates judged on an ensemble of packings.
//!
//! The probes run on the model's packing only, and a small specimen's response differs
//! between packings as much as an effect does: a candidate can come first there by the luck
//! of one packing. So the best few candidates run once more at their estimate on the packings
//! that measured the scatter (the same packings for every candidate, so that two candidates
//! differ by the effect only), and are ranked by their mean error over the ensemble. Two
//! candidates whose errors, packing by packing, differ by less than the packings' spread
//! allows (a paired t-test at 90 %) cannot be told apart, and the diagnosis says so.
use super::probe::Study;
use super::ranking::{FailedRun, Ranked};
use std::collections::BTreeMap;

/// How many of the best candidates the ensemble judges.
pub const JUDGED: usize = 3;

/// The ensemble's verdict on the best candidates.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Judged {
    /// The scenario as it is on each packing of the ensemble (the model's first).
    pub baseline_errors: Vec<f64>,
    /// The ensemble's packing seeds (the model's first).
    pub packings: Vec<u64>,
    /// Pairs of candidates the ensemble cannot tell apart, the better first.
    pub undecided: Vec<[String; 2]>,
}

/// Run the best [`JUDGED`] candidates of `ranking` that explain anything at their estimate
/// on every packing of the ensemble (`seeds`, beside the model's; `baseline` is the scenario
/// as it is on the model's packing and then on each of them), and rank them first by their
/// mean error, their share recomputed on the ensemble's means. A candidate whose run fails on
/// a packing keeps its place from the model's packing and the failure is reported.
pub fn judge(
    study: &Study,
    ranking: &mut Vec<Ranked>,
    seeds: &[u64],
    baseline: &[f64],
    scatter: f64,
    failed: &mut Vec<FailedRun>,
) -> Judged {
    let model = study.model_seed();
    let mut packings = vec![model];
    packings.extend(seeds);
    let k = packings.len();
    let mut judged = Judged {
        baseline_errors: baseline.to_vec(),
        packings: packings.clone(),
        undecided: Vec::new(),
    };
    let chosen: Vec<usize> = (0..ranking.len())
        .filter(|&i| ranking[i].explained > 0.0)
        .take(JUDGED)
        .collect();
    if k < 2 || chosen.is_empty() {
        return judged;
    }
    let mut runs = Vec::new();
    for &i in &chosen {
        let r = &ranking[i];
        let tag = format!("{}-ensemble", r.effect);
        for &s in &packings {
            runs.push(study.run_on(Some(&r.effect), &r.estimate, &tag, s));
        }
    }
    let mut results = study.run_batch(&runs).into_iter().zip(&runs);
    let e0 = baseline.iter().sum::<f64>() / k as f64;
    let mut errors: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    for &i in &chosen {
        let mut e = Vec::new();
        for _ in 0..k {
            let (r, run) = results.next().expect("one result a run");
            match r {
                Ok(s) => e.push(s.error),
                Err(err) => failed.push(FailedRun {
                    run: run.tag(),
                    error: format!("{err:#}"),
                    replaced_by: None,
                }),
            }
        }
        if e.len() == k {
            errors.insert(i, e);
        }
    }
    let mean = |e: &[f64]| e.iter().sum::<f64>() / e.len() as f64;
    for (&i, e) in &errors {
        let r = &mut ranking[i];
        let m = mean(e);
        r.explained = if e0 > 0.0 {
            ((e0 - m.max(scatter)) / e0).clamp(0.0, 1.0)
        } else {
            0.0
        };
        r.why = format!(
            "on {k} packings, at its estimate: error {e0:.3} -> {m:.3} (each {}). {}",
            e.iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>()
                .join(", "),
            r.why
        );
        r.ensemble_errors = e.clone();
    }
    // the judged candidates first, by their mean error; the rest as they were
    let mut order: Vec<usize> = errors.keys().copied().collect();
    order.sort_by(|a, b| mean(&errors[a]).total_cmp(&mean(&errors[b])));
    // pairs the ensemble cannot tell apart: each against the best
    if let Some(&best) = order.first() {
        for &other in order.iter().skip(1) {
            let d: Vec<f64> = errors[&other]
                .iter()
                .zip(&errors[&best])
                .map(|(a, b)| a - b)
                .collect();
            if !apart(&d) {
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
    use super::apart;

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
}
