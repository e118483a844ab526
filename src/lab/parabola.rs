//! The parameter estimate of a probed effect: the vertex of the parabola through its three
//! best points.
/// Minimum inside [lo, hi] of the parabola through the three points of lowest error among
/// `pts` (x, error); the best point when there are fewer than three distinct x or the
/// parabola is not convex. A vertex beyond the best point's neighbours (a V-shaped error, as
/// a friction gives) is not trusted: the midpoint between the best point and its better
/// neighbour is returned instead.
pub fn parabola_through(pts: &[(f64, f64)], lo: f64, hi: f64) -> f64 {
    let mut p: Vec<(f64, f64)> = pts.to_vec();
    p.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut seen = Vec::new();
    p.retain(|q| {
        let new = !seen.contains(&q.0);
        seen.push(q.0);
        new
    });
    let best = p[0].0.clamp(lo, hi);
    if p.len() < 3 {
        return best;
    }
    let [(x1, y1), (x2, y2), (x3, y3)] = [p[0], p[1], p[2]];
    // y = a x^2 + b x + c through the three points (divided differences)
    let d12 = (y2 - y1) / (x2 - x1);
    let d23 = (y3 - y2) / (x3 - x2);
    let a = (d23 - d12) / (x3 - x1);
    if !(a > 0.0) || !a.is_finite() {
        return best;
    }
    let b = d12 - a * (x1 + x2);
    let vertex = -b / (2.0 * a);
    let left = p
        .iter()
        .filter(|q| q.0 < x1)
        .max_by(|u, v| u.0.total_cmp(&v.0));
    let right = p
        .iter()
        .filter(|q| q.0 > x1)
        .min_by(|u, v| u.0.total_cmp(&v.0));
    let (l, r) = (left.map_or(lo, |q| q.0), right.map_or(hi, |q| q.0));
    if vertex > l && vertex < r {
        return vertex.clamp(lo, hi);
    }
    let toward = match (left, right) {
        (Some(a), Some(b)) => {
            if a.1 <= b.1 {
                a.0
            } else {
                b.0
            }
        }
        (Some(a), None) => a.0,
        (None, Some(b)) => b.0,
        (None, None) => x1,
    };
    (0.5 * (x1 + toward)).clamp(lo, hi)
}

#[cfg(test)]
mod tests {
    use super::parabola_through;

    #[test]
    fn parabola_finds_the_vertex_from_any_three_points() {
        let f = |x: f64| 2.0 * (x - 0.3) * (x - 0.3) + 0.1;
        let pts = [(0.5, f(0.5)), (0.25, f(0.25)), (0.125, f(0.125))];
        assert!((parabola_through(&pts, 0.0, 2.0) - 0.3).abs() < 1e-12);
        // clamped to the bracket
        assert!((parabola_through(&pts, 0.0, 0.2) - 0.2).abs() < 1e-12);
        // not convex: the best point
        let g = |x: f64| -(x - 0.3) * (x - 0.3);
        let pts = [(0.0, g(0.0)), (0.25, g(0.25)), (1.0, g(1.0))];
        assert_eq!(parabola_through(&pts, 0.0, 2.0), 1.0);
        // a V: the vertex of the three points lies beyond the best point's neighbours
        // (a cap friction's errors at 0.5, 0.25 and 0.125 for a true 0.2)
        let pts = [(0.5, 1.286), (0.25, 0.56), (0.125, 0.346)];
        assert!((parabola_through(&pts, 0.0, 2.0) - 0.1875).abs() < 1e-12);
        // inside the neighbours the vertex stands
        let v = |x: f64| (x - 0.2).abs();
        let pts = [(0.5, v(0.5)), (0.25, v(0.25)), (0.125, v(0.125))];
        assert!((parabola_through(&pts, 0.0, 2.0) - 0.21875).abs() < 1e-12);
        // two distinct x only: the best point
        assert_eq!(
            parabola_through(&[(0.1, 1.0), (0.1, 0.5), (0.2, 0.7)], 0.0, 1.0),
            0.1
        );
    }
}
