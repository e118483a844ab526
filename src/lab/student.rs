//! Student's t distribution: the quantile behind calibrate's prediction interval and the
//! ensemble's paired test, for any number of degrees of freedom (the closed forms of
//! Abramowitz and Stegun 26.7.3-4 for integer degrees of freedom, inverted by bisection),
//! and its log density, the predictive of one more packing about an ensemble's mean.

/// P(|T| <= t) for Student's t with `df` >= 1 degrees of freedom.
fn central(t: f64, df: usize) -> f64 {
    let theta = (t / (df as f64).sqrt()).atan();
    let (s, c) = theta.sin_cos();
    let c2 = c * c;
    let mut term = 1.0;
    let mut sum = 1.0;
    if df.is_multiple_of(2) {
        // sin(theta) (1 + 1/2 cos^2 + 1.3/(2.4) cos^4 + ...), df/2 terms
        for j in 1..df / 2 {
            term *= (2 * j - 1) as f64 / (2 * j) as f64 * c2;
            sum += term;
        }
        s * sum
    } else if df == 1 {
        2.0 * theta / std::f64::consts::PI
    } else {
        // (2/pi) (theta + sin cos (1 + 2/3 cos^2 + 2.4/(3.5) cos^4 + ...)), (df-1)/2 terms
        for j in 1..(df - 1) / 2 {
            term *= (2 * j) as f64 / (2 * j + 1) as f64 * c2;
            sum += term;
        }
        2.0 / std::f64::consts::PI * (theta + s * c * sum)
    }
}

/// The t with P(T > t) = `tail` (0 < tail < 1/2) for `df` >= 1 degrees of freedom: the
/// one-sided bound at level 1 - tail, or the two-sided one at level 1 - 2 tail.
pub fn upper_quantile(df: usize, tail: f64) -> f64 {
    let df = df.max(1);
    let target = 1.0 - 2.0 * tail.clamp(1e-12, 0.5);
    let mut hi = 1.0;
    while central(hi, df) < target && hi < 1e12 {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if central(mid, df) < target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// ln Gamma(n / 2) for an integer n >= 1, from Gamma(1/2) = sqrt(pi), Gamma(1) = 1 and
/// Gamma(x + 1) = x Gamma(x).
fn ln_gamma_half(n: usize) -> f64 {
    let mut x = if n % 2 == 1 { 0.5 } else { 1.0 };
    let mut v = if n % 2 == 1 {
        0.5 * std::f64::consts::PI.ln()
    } else {
        0.0
    };
    while 2.0 * x < n as f64 - 0.5 {
        v += x.ln();
        x += 1.0;
    }
    v
}

/// The log density at `t` of Student's t with `df` >= 1 degrees of freedom (unit scale).
pub fn ln_pdf(t: f64, df: usize) -> f64 {
    let nu = df.max(1) as f64;
    ln_gamma_half(df.max(1) + 1)
        - ln_gamma_half(df.max(1))
        - 0.5 * (nu * std::f64::consts::PI).ln()
        - 0.5 * (nu + 1.0) * (1.0 + t * t / nu).ln()
}

#[cfg(test)]
mod tests {
    use super::{ln_pdf, upper_quantile};

    /// Against closed forms: the Cauchy (df 1), df 2 (2 + t^2)^(-3/2), df 3
    /// 6 sqrt(3) / (pi (3 + t^2)^2), and the normal for many degrees of freedom.
    #[test]
    fn the_t_density_matches_its_closed_forms() {
        use std::f64::consts::PI;
        for t in [0.0, 0.7, 2.5, 10.0] {
            let cauchy = (1.0 / (PI * (1.0 + t * t))).ln();
            let two = (2.0 + t * t).powf(-1.5_f64).ln();
            let three = (6.0 * 3f64.sqrt() / (PI * (3.0 + t * t).powi(2))).ln();
            let normal = -0.5 * (2.0 * PI).ln() - 0.5 * t * t;
            assert!((ln_pdf(t, 1) - cauchy).abs() < 1e-12, "t {t}");
            assert!((ln_pdf(t, 2) - two).abs() < 1e-12, "t {t}");
            assert!((ln_pdf(t, 3) - three).abs() < 1e-12, "t {t}");
            if t < 3.0 {
                assert!((ln_pdf(t, 100_000) - normal).abs() < 1e-3, "t {t}");
            }
        }
    }

    /// Against the printed tables (one-sided 90 % and 95 %, df 1-10, 30) and the normal's
    /// quantiles for many degrees of freedom; 2e-3 would catch any wrong factor.
    #[test]
    fn analytic_t_quantiles_match_the_tables() {
        let one_90 = [
            3.078, 1.886, 1.638, 1.533, 1.476, 1.440, 1.415, 1.397, 1.383, 1.372,
        ];
        let one_95 = [
            6.314, 2.920, 2.353, 2.132, 2.015, 1.943, 1.895, 1.860, 1.833, 1.812,
        ];
        for (k, (a, b)) in one_90.iter().zip(&one_95).enumerate() {
            let df = k + 1;
            assert!((upper_quantile(df, 0.10) - a).abs() < 2e-3, "df {df}");
            assert!((upper_quantile(df, 0.05) - b).abs() < 2e-3, "df {df}");
        }
        assert!((upper_quantile(30, 0.05) - 1.697).abs() < 2e-3);
        assert!((upper_quantile(100_000, 0.05) - 1.645).abs() < 2e-3);
        assert!((upper_quantile(100_000, 0.10) - 1.282).abs() < 2e-3);
        assert!((upper_quantile(1, 0.005) - 63.657).abs() < 1e-2);
    }
}
