//! The ensemble's runs: each judged candidate on the packings of the ensemble, at the value
//! the other packings choose.
//!
//! A candidate's estimate comes from the probes on the model's packing. Where an effect's
//! response is rough in its parameter (a cap friction: whether the top layer sticks to the cap
//! or slides on it turns on a few contacts at the threshold, so one packing's error jumps by
//! several times between values 1 % apart), that estimate lands on the wrong side of some
//! other packings' jumps, and the ensemble judges the model packing's luck rather than the
//! effect. So each judged candidate runs on the ensemble's first packings at its estimate and
//! halfway to its nearest probes either side of it ([`values`]), and on each packing it
//! stands at the value with the lowest mean error on the *other* packings: left out, so that
//! the choice does not flatter the packing it is judged on, and each packing's comparison is
//! a prediction, as the laboratory's packing is. The estimate it reports, and runs at on
//! packings added later, is the value with the lowest mean error on all the first packings.
use super::compare::Comparison;
use super::probe::{Study, StudyRun};
use super::ranking::{apart, FailedRun, ProbeRun, Ranked};
use std::collections::BTreeMap;

/// A parameter's values, the first of them the estimate.
type Values = Vec<BTreeMap<String, f64>>;

/// A judged candidate on the ensemble's first packings.
pub(super) struct OnPackings {
    /// Its comparison on each packing, at the value the other packings chose.
    pub comparisons: Vec<Comparison>,
    /// The value chosen on all the packings: its estimate from now on.
    pub estimate: BTreeMap<String, f64>,
    /// Which values it ran at and which each packing took, in words (empty for a candidate
    /// with one value).
    pub note: String,
}

/// Run `runs` in one batch and cut the results into rows of `width`: a row whose every run
/// succeeded, in order, or `None` (each failure reported in `failed`).
pub(super) fn rows(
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
pub(super) fn candidate_run(study: &Study, r: &Ranked, seed: u64) -> StudyRun {
    value_run(study, r, &r.estimate, 0, seed)
}

/// The run of judged candidate `r` at its `k`-th value `params` on packing `seed` (the
/// estimate is value 0).
fn value_run(
    study: &Study,
    r: &Ranked,
    params: &BTreeMap<String, f64>,
    k: usize,
    seed: u64,
) -> StudyRun {
    let tag = match k {
        0 => format!("{}-ensemble", r.effect),
        _ => format!("{}-ensemble-v{k}", r.effect),
    };
    study.run_on(Some(&r.effect), params, &tag, seed)
}

/// The values a candidate whose estimate is `estimate` runs at on the ensemble: the
/// estimate, then halfway to the nearest of its probes below and above it (`runs`), leaving
/// out a probe whose run is the scenario's own (its error on the model's packing `e0`, the
/// baseline's). Halfway, since the probes are coarse (a half, the probe value, four times it)
/// and the estimate stands between them where their parabola puts it, which a rough response
/// can miss by half a step. The estimate alone for an effect without a parameter.
pub(super) fn values(estimate: &BTreeMap<String, f64>, runs: &[ProbeRun], e0: f64) -> Values {
    let mut out = vec![estimate.clone()];
    let Some((k, &x)) = estimate.iter().next() else {
        return out;
    };
    let probed: Vec<(f64, f64)> = runs
        .iter()
        .filter_map(|p| p.0.get(k).map(|&v| (v, p.1.error)))
        .collect();
    out.extend(
        halfway(x, &probed, e0)
            .into_iter()
            .map(|v| BTreeMap::from([(k.clone(), v)])),
    );
    out
}

/// Halfway from `x` to the nearest of the probes `probed` (value, error) below and above it,
/// those whose error is the baseline's `e0` left out.
fn halfway(x: f64, probed: &[(f64, f64)], e0: f64) -> Vec<f64> {
    let near: Vec<f64> = probed
        .iter()
        .filter(|p| p.1 != e0 && apart(p.0, x))
        .map(|p| p.0)
        .collect();
    let below = near.iter().copied().filter(|&v| v < x).reduce(f64::max);
    let above = near.iter().copied().filter(|&v| v > x).reduce(f64::min);
    [below, above]
        .into_iter()
        .flatten()
        .map(|v| 0.5 * (x + v))
        .collect()
}

/// For errors `e[v][p]` of values `v` on packings `p`: the value each packing takes, the one
/// with the lowest mean error on the other packings (the first value, the estimate, where
/// there is no other packing or at a tie), and the value with the lowest mean error on all.
pub(super) fn chosen(e: &[Vec<f64>]) -> (Vec<usize>, usize) {
    let n = e.first().map_or(0, Vec::len);
    let best = |leave: Option<usize>| {
        let mean = |row: &Vec<f64>| {
            let kept: Vec<f64> = (0..n)
                .filter(|&q| Some(q) != leave)
                .map(|q| row[q])
                .collect();
            kept.iter().sum::<f64>() / kept.len().max(1) as f64
        };
        let mut at = 0;
        for v in 1..e.len() {
            if mean(&e[v]) < mean(&e[at]) {
                at = v;
            }
        }
        at
    };
    let each = (0..n)
        .map(|p| if n < 2 { 0 } else { best(Some(p)) })
        .collect();
    (each, best(None))
}

/// The candidates `judged` (by their index in `ranking`) on the ensemble's first packings
/// (`by_effect` their probes, `e0` the baseline's error on the model's packing): each at its
/// values ([`values`]) on every packing, one batch for all; a value with a failed run is left
/// out, and so is a candidate with no value left (each failure reported).
pub(super) fn on_packings(
    study: &Study,
    ranking: &[Ranked],
    judged: &[usize],
    packings: &[u64],
    (by_effect, e0): (&BTreeMap<String, Vec<ProbeRun>>, f64),
    failed: &mut Vec<FailedRun>,
) -> BTreeMap<usize, OnPackings> {
    let none = Vec::new();
    let vals: Vec<(usize, Values)> = judged
        .iter()
        .map(|&i| {
            let r = &ranking[i];
            (
                i,
                values(&r.estimate, by_effect.get(&r.effect).unwrap_or(&none), e0),
            )
        })
        .collect();
    let mut runs = Vec::new();
    for (i, vs) in &vals {
        for (k, v) in vs.iter().enumerate() {
            runs.extend(
                packings
                    .iter()
                    .map(|&s| value_run(study, &ranking[*i], v, k, s)),
            );
        }
    }
    let mut rows = rows(study, &runs, packings.len(), failed).into_iter();
    let mut out = BTreeMap::new();
    for (i, vs) in vals {
        let ran: Vec<(BTreeMap<String, f64>, Vec<Comparison>)> = vs
            .into_iter()
            .zip(rows.by_ref())
            .filter_map(|(v, row)| row.map(|c| (v, c)))
            .collect();
        if ran.is_empty() {
            continue;
        }
        let errors: Vec<Vec<f64>> = ran
            .iter()
            .map(|(_, c)| c.iter().map(|x| x.error).collect())
            .collect();
        let (each, all) = chosen(&errors);
        let note = note(&ran, &each, all);
        out.insert(
            i,
            OnPackings {
                comparisons: each
                    .iter()
                    .enumerate()
                    .map(|(p, &v)| ran[v].1[p].clone())
                    .collect(),
                estimate: ran[all].0.clone(),
                note,
            },
        );
    }
    out
}

/// The values a candidate ran at with their mean errors, and the one each packing took.
fn note(ran: &[(BTreeMap<String, f64>, Vec<Comparison>)], each: &[usize], all: usize) -> String {
    if ran.len() < 2 {
        return String::new();
    }
    let value = |v: &BTreeMap<String, f64>| {
        v.iter()
            .map(|(k, x)| format!("{k} {x:.4e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let means: Vec<String> = ran
        .iter()
        .map(|(v, c)| {
            let m = c.iter().map(|x| x.error).sum::<f64>() / c.len().max(1) as f64;
            format!("{} (mean error {m:.3})", value(v))
        })
        .collect();
    format!(
        "run at {}; each packing at the value the others chose ({}); estimate {}",
        means.join(", "),
        each.iter()
            .map(|&v| value(&ran[v].0))
            .collect::<Vec<_>>()
            .join("; "),
        value(&ran[all].0)
    )
}

#[cfg(test)]
mod tests {
    use super::{chosen, halfway};

    #[test]
    fn the_values_lie_halfway_to_the_nearest_probes_either_side() {
        // a drive friction estimated at 1280 N among probes of 5 to 5120 N: 800 and 3200
        let probes = [
            (5.0, 0.30),
            (10.0, 0.29),
            (320.0, 0.2),
            (1280.0, 0.15),
            (5120.0, 0.9),
        ];
        assert_eq!(halfway(1280.0, &probes, 0.31), vec![800.0, 3200.0]);
        // an estimate between probes: halfway to each neighbour, not to the farther ones
        assert_eq!(halfway(1000.0, &probes, 0.31), vec![660.0, 1140.0]);
        // the scenario's own value (its run the baseline's: error e0) is no neighbour
        let own = [(0.125, 0.46), (0.5, 0.657), (0.2874, 0.42)];
        let close = |a: Vec<f64>, b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
        };
        assert!(close(halfway(0.25, &own, 0.657), &[0.1875, 0.2687]));
        assert!(close(halfway(0.3, &own, 0.657), &[0.2937]));
        // at the lowest probe: one side only; no probes: none
        assert_eq!(halfway(5.0, &probes, 0.31), vec![7.5]);
        assert!(halfway(1.0, &[], 0.3).is_empty());
    }

    #[test]
    fn each_packing_takes_the_value_its_others_choose() {
        // value 0 best on packing 0, value 1 on packings 1 and 2: packing 0 takes value 1
        // (on packings 1 and 2: 0.5 against 0.15), packing 1 value 1 (on 0 and 2: 0.35
        // against 0.3), packing 2 value 0 (on 0 and 1: 0.25 against 0.35)
        let e = vec![vec![0.1, 0.4, 0.6], vec![0.5, 0.2, 0.1]];
        let (each, all) = chosen(&e);
        assert_eq!(each, vec![1, 1, 0]);
        // on all three: 0.367 against 0.267
        assert_eq!(all, 1);
        let e = vec![vec![0.1, 0.4, 0.3], vec![0.5, 0.2, 0.2]];
        // packing 0 on 1, 2: 0.35 vs 0.2 -> 1; packing 1 on 0, 2: 0.2 vs 0.35 -> 0;
        // packing 2 on 0, 1: 0.25 vs 0.35 -> 0; all: 0.267 vs 0.3 -> 0
        assert_eq!(chosen(&e), (vec![1, 0, 0], 0));
        // one packing: the estimate (value 0) stands there, the best on all is chosen
        assert_eq!(chosen(&[vec![0.5], vec![0.2]]), (vec![0], 1));
        // a tie keeps the estimate
        assert_eq!(chosen(&[vec![0.2, 0.2], vec![0.2, 0.2]]), (vec![0, 0], 0));
        // one value: it everywhere
        assert_eq!(chosen(&[vec![0.3, 0.1, 0.2]]), (vec![0, 0, 0], 0));
    }
}
