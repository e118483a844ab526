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

/// The minimum inside [lo, hi] of a quadratic fitted by least squares through the points
/// nearest the best of `pts` (x, error): the best and up to two on each side of it. When the
/// best is the outermost point tried and the fit falls on beyond it, the best point stands
/// (nothing was tried further out); with fewer than three such points, a fit that is not
/// convex, or a vertex beyond them otherwise, the three-point [`parabola_through`] of all the
/// points stands in. Points whose error is not finite (failed runs) are left out.
pub fn surrogate_minimum(pts: &[(f64, f64)], lo: f64, hi: f64) -> f64 {
    let mut p: Vec<(f64, f64)> = pts.iter().copied().filter(|q| q.1.is_finite()).collect();
    if p.is_empty() {
        return lo;
    }
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    p.dedup_by(|a, b| a.0 == b.0);
    let b = (0..p.len())
        .min_by(|&i, &j| p[i].1.total_cmp(&p[j].1))
        .expect("points");
    let near = &p[b.saturating_sub(2)..(b + 3).min(p.len())];
    if near.len() >= 3 {
        if let Some((a2, a1, _)) = least_squares_quadratic(near) {
            let vertex = -a1 / (2.0 * a2);
            let (first, last) = (near[0].0, near[near.len() - 1].0);
            if a2 > 0.0 && vertex >= first && vertex <= last {
                return vertex.clamp(lo, hi);
            }
            let outermost = (b == 0 && vertex < first) || (b + 1 == p.len() && vertex > last);
            if a2 > 0.0 && outermost {
                return p[b].0.clamp(lo, hi);
            }
        }
    }
    parabola_through(&p, lo, hi)
}

/// y = a2 x^2 + a1 x + a0 by least squares (normal equations on x centred and scaled); `None`
/// when the points do not fix a quadratic.
fn least_squares_quadratic(pts: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let n = pts.len() as f64;
    let mx = pts.iter().map(|q| q.0).sum::<f64>() / n;
    let sx = pts.iter().map(|q| (q.0 - mx).abs()).fold(0.0, f64::max);
    if !(sx > 0.0) {
        return None;
    }
    // in t = (x - mx) / sx: sums of t^k and t^k y
    let mut s = [0.0; 5];
    let mut r = [0.0; 3];
    for &(x, y) in pts {
        let t = (x - mx) / sx;
        let mut tk = 1.0;
        for k in 0..5 {
            s[k] += tk;
            if k < 3 {
                r[k] += tk * y;
            }
            tk *= t;
        }
    }
    let m = nalgebra::Matrix3::new(s[0], s[1], s[2], s[1], s[2], s[3], s[2], s[3], s[4]);
    let c = m.lu().solve(&nalgebra::Vector3::new(r[0], r[1], r[2]))?;
    // back to x: y = c2 t^2 + c1 t + c0
    let (c0, c1, c2) = (c[0], c[1], c[2]);
    let a2 = c2 / (sx * sx);
    let a1 = c1 / sx - 2.0 * c2 * mx / (sx * sx);
    let a0 = c0 - c1 * mx / sx + c2 * mx * mx / (sx * sx);
    Some((a2, a1, a0))
}

#[cfg(test)]
mod tests {
    use super::{parabola_through, surrogate_minimum};

    #[test]
    fn the_surrogate_finds_a_noisy_minimum_from_the_points_near_it() {
        let f = |x: f64| 3.0 * (x - 0.42) * (x - 0.42) + 0.2;
        let xs = [0.0, 0.2, 0.35, 0.5, 0.6, 0.9, 1.2];
        // exact on a parabola
        let pts: Vec<(f64, f64)> = xs.iter().map(|&x| (x, f(x))).collect();
        assert!((surrogate_minimum(&pts, 0.0, 2.0) - 0.42).abs() < 1e-9);
        // noise of +-0.002 moves it little; a failed run is left out
        let noise = [0.002, -0.002, 0.002, -0.002, 0.002, -0.002, 0.002];
        let mut pts: Vec<(f64, f64)> = xs.iter().zip(noise).map(|(&x, e)| (x, f(x) + e)).collect();
        pts.push((0.45, f64::INFINITY));
        assert!((surrogate_minimum(&pts, 0.0, 2.0) - 0.42).abs() < 0.03);
        // at the bracket's end it stays inside
        let g = |x: f64| (x - 3.0) * (x - 3.0);
        let pts: Vec<(f64, f64)> = xs.iter().map(|&x| (x, g(x))).collect();
        assert_eq!(surrogate_minimum(&pts, 0.0, 1.2), 1.2);
    }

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
