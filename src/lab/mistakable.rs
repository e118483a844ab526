//! Whether the measurements could be one more packing of a candidate other than the best.
//!
//! The jackknife of `ensemble::apart` asks how far two candidates' standings move with the
//! ensemble's packings; it does not see that the measurements are one packing too. Where two
//! effects act alike on a specimen (glued cap spheres, a cap that cannot rotate, an end ring
//! held by its cap), their responses differ by less than one packing differs from another,
//! and which of them the data favour is the laboratory packing's luck: the ensemble may be
//! sure of the order on its own packings while the order says nothing of the effect. So each
//! packing of the other candidate is taken in turn as the measurements, against both
//! candidates' ensembles without that packing: the gain of the best over the other that data
//! made by the other would show. Where one of them gains as much as the measurements do
//! (their gain on the same ensembles, each packing left out in turn, averaged), data made by
//! the other would favour the best as strongly, and the two cannot be told apart on this
//! specimen. With K packings that is a one-sided test at the level 1 / (K + 1).
use super::compare::Comparison;
use super::spread::{left_out, log_density_left_out, log_density_of};

/// Whether data made by `other` would favour `best` as much as the measurements do (see the
/// module documentation); both candidates' comparisons on the same packings in the same
/// order. False where the test cannot be made (fewer than three packings, or not the same).
pub fn mistakable(best: &[Comparison], other: &[Comparison]) -> bool {
    let k = best.len();
    if k < 3 || other.len() != k {
        return false;
    }
    let b: Vec<&Comparison> = best.iter().collect();
    let o: Vec<&Comparison> = other.iter().collect();
    let (Some(lb), Some(lo)) = (log_density_left_out(&b), log_density_left_out(&o)) else {
        return false;
    };
    let measured = lb.iter().zip(&lo).map(|(x, y)| x - y).sum::<f64>() / k as f64;
    (0..k).any(|i| {
        let (bi, oi) = (left_out(&b, i), left_out(&o, i));
        match (log_density_of(&bi, o[i]), log_density_of(&oi, o[i])) {
            (Some(x), Some(y)) => x - y >= measured,
            _ => false,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::mistakable;
    use crate::lab::compare::Comparison;
    use crate::lab::spread::tests::comparison;

    /// Where each packing lies from the model's mean, in units of the packings' spread `d`:
    /// common to every candidate, as the ensemble's packing seeds are.
    const OFFSETS: [f64; 5] = [-1.2, -0.5, 0.0, 0.6, 1.1];

    /// A candidate's ensemble: every packing's response `shift` spreads above the model's,
    /// compared with measurements `data` spreads above it (a little noise on tau; the same
    /// measurements for every candidate compared).
    fn candidate(shift: f64, data: f64) -> Vec<Comparison> {
        let d = [2.0, 5.0, 0.01];
        OFFSETS
            .iter()
            .map(|off| {
                let rows = (0..60)
                    .map(|j| {
                        let g = 0.1 * j as f64;
                        let mu = [10.0 + g, 100.0 - g, 0.01 * g];
                        let sim = [0, 1, 2].map(|c| mu[c] + (off + shift) * d[c]);
                        let wiggle = if j % 2 == 0 { 0.02 } else { -0.02 };
                        let meas = [0, 1, 2].map(|c| mu[c] + data * d[c] + [wiggle, 0.0, 0.0][c]);
                        (g, sim, meas)
                    })
                    .collect();
                comparison(rows)
            })
            .collect()
    }

    #[test]
    fn two_candidates_closer_than_the_packings_cannot_be_told_apart() {
        // the packings lie 0.9 spreads about their mean (OFFSETS); the measurements one more
        // packing of the best, at its mean
        let best = candidate(0.0, 0.0);
        // another candidate 0.2 or 1 spread away: one of its own packings favours the best
        // more than the measurements do (1.35 against 0.59 for 1 spread)
        assert!(mistakable(&best, &candidate(0.2, 0.0)));
        assert!(mistakable(&best, &candidate(1.0, 0.0)));
        // 2 or 4 spreads away: none of its packings comes near the measurements' preference
        // (1.35 against 1.72 for 2 spreads)
        assert!(!mistakable(&best, &candidate(2.0, 0.0)));
        assert!(!mistakable(&best, &candidate(4.0, 0.0)));
        // measurements past halfway to a candidate 3 spreads away: its packings favour the
        // best as much as they do (the best standing first by the ensemble alone)
        assert!(mistakable(&candidate(0.0, 1.7), &candidate(3.0, 1.7)));
    }

    /// The scenario as it is taken as the other candidate (`Judged::like_nothing_missing`):
    /// measurements that are one more packing of it can favour a small effect as much as
    /// one of its own packings would; measurements made by a large effect cannot.
    #[test]
    fn data_with_nothing_missing_can_look_like_a_small_effect() {
        // one more packing of the scenario, a third of a spread towards an effect half a
        // spread away: some packing of the scenario lies as far that way
        assert!(mistakable(&candidate(0.5, 0.3), &candidate(0.0, 0.3)));
        // made by an effect three spreads away: no packing of the scenario comes near
        assert!(!mistakable(&candidate(3.0, 3.0), &candidate(0.0, 3.0)));
    }

    #[test]
    fn the_test_needs_three_packings_of_both() {
        let (best, other) = (candidate(0.0, 0.0), candidate(0.2, 0.0));
        assert!(mistakable(&best, &other));
        assert!(!mistakable(&best[..2], &other[..2]));
        assert!(!mistakable(&best, &other[..4]));
    }
}
