//! The measurements against an ensemble's spread.
//!
//! An ensemble's mean error says how far each packing is from the data on average; it does
//! not say whether the data could be one more packing of the candidate. For that the
//! measurements are set against the ensemble's mean response, sample by sample, in units of
//! the spread a new packing would have about that mean plus the measurement noise:
//!
//! z_jc = (m_jc - mean_jc) / sqrt(s_jc^2 (1 + 1/K) + sigma_c^2)
//!
//! with s_jc the sample standard deviation of the K packings' channel c at measured sample j
//! (the factor 1 + 1/K is the prediction variance of one more packing about a mean of K),
//! and sigma_c the noise of the measured channel, estimated from its second differences
//! (white noise of variance sigma^2 gives second differences of variance 6 sigma^2; the
//! curvature of a curve sampled at a few hundred points adds little). The misfit is the RMS
//! of z over the samples, averaged over tau, sigma'_v and r_u: about 1 where the data lie
//! inside the candidate's spread, several where no packing of the candidate would give them.
use super::compare::Comparison;

/// The misfit in spreads beyond which the data are not one more packing of a candidate.
pub const OUTSIDE: f64 = 3.0;

/// The noise of a measured series (its standard deviation), from its second differences.
pub fn noise(series: &[f64]) -> f64 {
    if series.len() < 3 {
        return 0.0;
    }
    let s: f64 = series
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).powi(2))
        .sum();
    (s / (6.0 * (series.len() - 2) as f64)).sqrt()
}

/// The measurements' misfit to the ensemble of `members` (one comparison a packing, against
/// the same measurements), in units of its spread and the noise (see the module
/// documentation); `None` for fewer than two members or no common sample.
pub fn misfit(members: &[&Comparison]) -> Option<f64> {
    let k = members.len();
    if k < 2 {
        return None;
    }
    // the samples every member compared: the first ones, in the measurements' order
    let first = &members[0].residuals;
    let n = members
        .iter()
        .map(|m| {
            m.residuals
                .iter()
                .zip(first)
                .take_while(|(a, b)| a.0.to_bits() == b.0.to_bits())
                .count()
        })
        .min()
        .unwrap_or(0);
    if n == 0 {
        return None;
    }
    let mut total = 0.0;
    for c in 0..3 {
        let meas: Vec<f64> = first[..n].iter().map(|r| r.2[c]).collect();
        let sigma = noise(&meas);
        let range = meas.iter().fold(f64::MIN, |a, b| a.max(*b))
            - meas.iter().fold(f64::MAX, |a, b| a.min(*b));
        // a floor for a channel that neither the packings nor the noise move
        let floor = 1e-3 * if range > 0.0 { range } else { 1.0 };
        let mut z2 = 0.0;
        for (j, m) in meas.iter().enumerate() {
            let sims: Vec<f64> = members.iter().map(|x| x.residuals[j].1[c]).collect();
            let mean = sims.iter().sum::<f64>() / k as f64;
            let s2 = sims.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (k - 1) as f64;
            let var = s2 * (1.0 + 1.0 / k as f64) + sigma * sigma + floor * floor;
            z2 += (m - mean).powi(2) / var;
        }
        total += (z2 / n as f64).sqrt();
    }
    Some(total / 3.0)
}

#[cfg(test)]
mod tests {
    use super::{misfit, noise};
    use crate::lab::compare::{ChannelErrors, Comparison};

    fn comparison(rows: Vec<(f64, [f64; 3], [f64; 3])>) -> Comparison {
        Comparison {
            error: 0.0,
            channels: ChannelErrors {
                tau: 0.0,
                sigma_v: 0.0,
                ru: 0.0,
            },
            features: Vec::new(),
            fails_at: Vec::new(),
            samples_compared: rows.len(),
            residuals: rows,
        }
    }

    /// Three packings at mu - d, mu, mu + d along a straight line (the measurements' noise
    /// estimate is 0 there), the data `lead` prediction spreads above their mean.
    fn ensemble(lead: f64) -> Vec<Comparison> {
        let d = [2.0, 5.0, 0.01];
        (0..3)
            .map(|m| {
                let rows = (0..50)
                    .map(|j| {
                        let g = 0.1 * j as f64;
                        let mu = [10.0 + g, 100.0 - g, 0.01 * g];
                        let sim = [0, 1, 2].map(|c| mu[c] + (m as f64 - 1.0) * d[c]);
                        // s = d, the prediction spread d sqrt(1 + 1/3)
                        let meas = [0, 1, 2].map(|c| mu[c] + lead * d[c] * (4.0f64 / 3.0).sqrt());
                        (g, sim, meas)
                    })
                    .collect();
                comparison(rows)
            })
            .collect()
    }

    #[test]
    fn the_misfit_counts_prediction_spreads_of_one_more_packing() {
        for lead in [0.5, 2.0, 4.0] {
            let e = ensemble(lead);
            let z = misfit(&e.iter().collect::<Vec<_>>()).unwrap();
            // the floor (1e-3 of each channel's range) moves it by under 1e-4
            assert!((z - lead).abs() < 1e-3 * lead, "lead {lead}: misfit {z}");
        }
        // one packing has no spread
        let e = ensemble(1.0);
        assert!(misfit(&[&e[0]]).is_none());
    }

    #[test]
    fn the_noise_is_read_from_second_differences() {
        // a smooth curve with uniform noise of half-width 1 (sd 1/sqrt(3)), from a fixed LCG
        let mut x: u64 = 12345;
        let series: Vec<f64> = (0..20000)
            .map(|j| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (x >> 11) as f64 / (1u64 << 53) as f64;
                50.0 * (j as f64 / 20000.0).sin() + (2.0 * u - 1.0)
            })
            .collect();
        let sd = noise(&series);
        let truth = 1.0 / 3f64.sqrt();
        assert!((sd / truth - 1.0).abs() < 0.03, "noise {sd} for {truth}");
        // a straight line has none
        let line: Vec<f64> = (0..10).map(|j| 3.0 * j as f64).collect();
        assert!(noise(&line) < 1e-12);
    }
}
