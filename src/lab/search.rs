//! The one-parameter search of a calibration: its bracket, how the bracket grows past a best
//! point at its edge, and the points of each round.
use crate::effects::Param;

/// The bracket `(lo, hi)` grown four times its width beyond the best point of `tried` when
/// that point is the outermost tried on its side, within `(floor, ceiling)`.
pub(super) fn grown(
    tried: &[(f64, f64)],
    (lo, hi): (f64, f64),
    (floor, ceiling): (f64, f64),
) -> (f64, f64) {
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

/// The bracket searched for parameter `p` and whether on a log scale: a parameter whose
/// range spans many decades of its probe (a stiffness, a force) is searched on a log scale
/// over a wider bracket, since diagnose's estimate of such a parameter can be off by a
/// factor of a few.
pub(super) fn bracket(p: &Param, start: Option<f64>) -> (f64, f64, bool) {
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
pub(super) fn refine_round(
    tried: &[(f64, f64)],
    (lo, hi): (f64, f64),
    batch: usize,
    left: usize,
) -> Vec<f64> {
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
pub(super) fn first_round(start: Option<f64>, lo: f64, hi: f64, batch: usize) -> Vec<f64> {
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
