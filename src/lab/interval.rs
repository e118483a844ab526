//! A calibrated parameter's interval for another packing.
//!
//! Two readings of how far the laboratory's specimen, another packing, may put the truth from
//! the estimate; the interval is the hull of both.
//! - The packings' own estimates: each packing of the ensemble fitted alone, and the spread
//!   of those fits gives a 90 % prediction interval for one more packing (Student's t). Three
//!   packings that happen to agree give a narrow one, however far the laboratory's packing is.
//! - The scatter between packings: the parameter values whose ensemble error exceeds the
//!   best point's by no more than the mean distance between the ensemble's packings (at the
//!   best, or as the scenario is where that is larger; not at the value itself, where a
//!   parameter that wrecks the response, a cap on a spring too soft to carry it, scatters
//!   the packings and would let itself in). Changing the parameter inside it changes the fit
//!   less than changing the packing does, so the data cannot tell those values apart on a
//!   specimen the model was not prepared from. Its edges are the nearest points tried beyond
//!   that on each side; a side with no such point is open (the search tries further out
//!   first, and halves a far edge, [`next_points`]).
//!
//! All on the search's scale `u` (the logarithm for a parameter searched on a log scale).

/// The points tried, `(u, excess)`: how far each point's error exceeds the chosen estimate's
/// by more than the scatter between packings (positive: beyond the interval).
pub(super) struct Profile<'a> {
    pub pts: &'a [(f64, f64)],
    pub centre: f64,
}

impl Profile<'_> {
    /// The nearest point on one side of the centre (`below` or above) with a positive excess,
    /// walking out from the centre; `None` when every point there is within the scatter.
    fn edge(&self, below: bool) -> Option<f64> {
        let mut side: Vec<(f64, f64)> = self
            .pts
            .iter()
            .copied()
            .filter(|q| {
                if below {
                    q.0 < self.centre
                } else {
                    q.0 > self.centre
                }
            })
            .collect();
        side.sort_by(|a, b| {
            (a.0 - self.centre)
                .abs()
                .total_cmp(&(b.0 - self.centre).abs())
        });
        side.iter().find(|q| !(q.1 <= 0.0)).map(|q| q.0)
    }

    /// The interval's edges: `None` on a side no point bounds.
    pub fn edges(&self) -> (Option<f64>, Option<f64>) {
        (self.edge(true), self.edge(false))
    }
}

/// Where to try next on each side of the centre, within `(floor, ceiling)`. A side the
/// profile leaves open: twice as far from the centre as the farthest point tried there (a
/// quarter of `width` beyond the centre where none is), unless that point is at the range's
/// end. A side whose edge lies more than twice as far out as its last point inside: halfway
/// between the two, so that a coarse step does not set the edge (an edge with no point
/// inside it is the centre's neighbour, and stands).
pub(super) fn next_points(profile: &Profile, (floor, ceiling): (f64, f64), width: f64) -> Vec<f64> {
    let c = profile.centre;
    let (low, high) = profile.edges();
    let mut next = Vec::new();
    for (edge, sign, end) in [(low, -1.0, floor), (high, 1.0, ceiling)] {
        // distances from the centre on this side: the edge's and the points' inside it
        let out = |u: f64| sign * (u - c);
        let inside = profile
            .pts
            .iter()
            .filter(|q| out(q.0) > 0.0 && edge.is_none_or(|e| out(q.0) < out(e)))
            .map(|q| out(q.0))
            .fold(0.0, f64::max);
        let u = match edge {
            None if inside > 0.0 => c + sign * 2.0 * inside,
            None => c + sign * 0.25 * width,
            Some(e) if inside > 0.0 && out(e) > 2.0 * inside => c + sign * 0.5 * (inside + out(e)),
            Some(_) => continue,
        };
        let u = if sign < 0.0 { u.max(end) } else { u.min(end) };
        let farthest = c + sign * inside;
        if u.is_finite() && out(u) > out(farthest) && edge.is_none_or(|e| out(u) < out(e)) {
            next.push(u);
        }
    }
    next
}

/// The points of `next` not tried before (`tried` on the search's scale, failed points
/// included), to within a billionth of `width`.
pub(super) fn untried(next: Vec<f64>, tried: &[(f64, f64)], width: f64) -> Vec<f64> {
    next.into_iter()
        .filter(|u| !tried.iter().any(|t| (t.0 - u).abs() <= 1e-9 * width))
        .collect()
}

/// The 90 % prediction interval's half-width for one more packing from the packings' own
/// estimates `own` (infinite for one packing).
pub(super) fn prediction_half_width(own: &[f64]) -> f64 {
    if own.len() < 2 {
        return f64::INFINITY;
    }
    let n = own.len() as f64;
    let mean = own.iter().sum::<f64>() / n;
    let sd = (own.iter().map(|u| (u - mean) * (u - mean)).sum::<f64>() / (n - 1.0)).sqrt();
    // two-sided 90 %
    let t = super::student::upper_quantile(own.len() - 1, 0.05);
    t * sd * (1.0 + 1.0 / n).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_edges_are_the_nearest_points_beyond_the_scatter() {
        // a valley at 0 with a bump inside the scatter at -1
        let pts = [
            (-3.0, 0.3),
            (-2.0, 0.1),
            (-1.0, -0.02),
            (0.0, -0.1),
            (1.0, 0.05),
            (2.0, 0.2),
        ];
        let p = Profile {
            pts: &pts,
            centre: 0.0,
        };
        assert_eq!(p.edges(), (Some(-2.0), Some(1.0)));
        // both edges within twice the last point inside: nothing more to try
        assert!(next_points(&p, (-10.0, 10.0), 4.0).is_empty());
    }

    #[test]
    fn an_open_side_is_tried_twice_as_far_out_within_the_range() {
        let pts = [(-1.0, 0.3), (0.0, -0.1), (0.5, -0.08), (1.0, -0.05)];
        let p = Profile {
            pts: &pts,
            centre: 0.0,
        };
        assert_eq!(p.edges(), (Some(-1.0), None));
        assert_eq!(next_points(&p, (-10.0, 10.0), 2.0), vec![2.0]);
        // the range ends first: tried at its end, and nothing once that is tried
        assert_eq!(next_points(&p, (-10.0, 1.5), 2.0), vec![1.5]);
        let at_end = [(-0.5, 0.2), (0.0, -0.1), (2.0, -0.05)];
        let p = Profile {
            pts: &at_end,
            centre: 0.0,
        };
        assert!(next_points(&p, (-10.0, 2.0), 2.0).is_empty());
        // no point on a side: a quarter of the width out
        let alone = [(0.0, -0.1), (0.5, 0.3)];
        let p = Profile {
            pts: &alone,
            centre: 0.0,
        };
        assert_eq!(next_points(&p, (-10.0, 10.0), 2.0), vec![-0.5]);
    }

    #[test]
    fn a_far_edge_is_halved_toward_the_last_point_inside() {
        // the edge at 8 beyond the last point inside at 1: tried at 4.5
        let pts = [(-1.0, 0.3), (0.0, -0.1), (1.0, -0.05), (8.0, 0.2)];
        let p = Profile {
            pts: &pts,
            centre: 0.0,
        };
        assert_eq!(next_points(&p, (-10.0, 10.0), 2.0), vec![4.5]);
    }

    #[test]
    fn a_point_tried_before_is_not_proposed_again() {
        // the side beyond 0.29 stays open while its one point there failed: the same point
        // comes up again, and is dropped
        let tried = [(0.1483, 0.09), (0.2905, 0.15), (0.4327, f64::INFINITY)];
        let next = untried(vec![0.4327, 0.0], &tried, 1.0);
        assert_eq!(next, vec![0.0]);
        assert_eq!(untried(vec![0.43], &tried, 1.0), vec![0.43]);
    }

    #[test]
    fn the_prediction_interval_follows_students_t() {
        // three estimates 1, 2, 3: sd 1, t(2, 0.95) = 2.920, times sqrt(4/3)
        let h = prediction_half_width(&[1.0, 2.0, 3.0]);
        assert!((h - 2.919986 * (4.0f64 / 3.0).sqrt()).abs() < 1e-4, "{h}");
        assert!(prediction_half_width(&[1.0]).is_infinite());
    }
}
