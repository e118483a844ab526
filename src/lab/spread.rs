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
//! of z over the samples, averaged over tau, sigma'_v and r_u (and K and the rings' ux where
//! they are logged, each ring's samples in order giving the rings' noise):
//! about 1 where the data lie
//! inside the candidate's spread, several where no packing of the candidate would give them.
use super::compare::Comparison;
use std::collections::BTreeMap;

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

/// How many samples every member compared: the first ones, in the measurements' order.
fn common(members: &[&Comparison]) -> usize {
    let first = &members[0].residuals;
    members
        .iter()
        .map(|m| {
            m.residuals
                .iter()
                .zip(first)
                .take_while(|(a, b)| a.0.to_bits() == b.0.to_bits())
                .count()
        })
        .min()
        .unwrap_or(0)
}

/// One measured sample against the ensemble's prediction of one more packing.
struct Sample {
    /// The measured value less the ensemble's mean.
    lead: f64,
    /// The prediction variance: s^2 (1 + 1/K) plus the noise's and the floor's.
    var: f64,
    /// The noise's share of it (sigma^2).
    noise_var: f64,
    /// The channel's scale (its measured range), which makes the densities of the three
    /// channels comparable.
    scale: f64,
}

impl Sample {
    /// The squared lead; for a `noiseless` response (a run, which carries no measurement
    /// noise) the noise's variance is added, its expectation for measured data, which keeps
    /// a run's score comparable with the measurements'.
    fn squared_lead(&self, noiseless: bool) -> f64 {
        self.lead * self.lead + if noiseless { self.noise_var } else { 0.0 }
    }
}

/// `response` (one value a sample: the measurements, or another member's response) against
/// the ensemble of `members` at channel `c`, with the noise and scale of the measured values
/// `meas`.
fn samples(members: &[&Comparison], response: &[f64], meas: &[f64], c: usize) -> Vec<Sample> {
    let (sigma, scale) = (noise(meas), scale(meas));
    response
        .iter()
        .enumerate()
        .map(|(j, m)| {
            let sims: Vec<f64> = members.iter().map(|x| x.residuals[j].1[c]).collect();
            sample(*m, &sims, sigma, scale)
        })
        .collect()
}

/// A channel's scale: the range of its measured values (1 where they are flat).
fn scale(meas: &[f64]) -> f64 {
    let range =
        meas.iter().fold(f64::MIN, |a, b| a.max(*b)) - meas.iter().fold(f64::MAX, |a, b| a.min(*b));
    if range > 0.0 {
        range
    } else {
        1.0
    }
}

/// `value` at one sample against the members' values `sims` there, with the channel's noise
/// `sigma` and `scale`.
fn sample(value: f64, sims: &[f64], sigma: f64, scale: f64) -> Sample {
    let k = sims.len();
    let mean = sims.iter().sum::<f64>() / k as f64;
    let s2 = sims.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (k - 1) as f64;
    // a floor for a channel that neither the packings nor the noise move
    let floor = 1e-3 * scale;
    Sample {
        lead: value - mean,
        var: s2 * (1.0 + 1.0 / k as f64) + sigma * sigma + floor * floor,
        noise_var: sigma * sigma,
        scale,
    }
}

/// The measured ring samples every member compared, against the ensemble of `members`
/// (`None` where they share none), or, where `response` is another member, its rings in
/// place of the measurements. A run that stopped a hair short of the last logged strain
/// compares that strain's rings on none of its rings, so the others' samples there are left
/// out, not the whole channel.
fn ring_samples(members: &[&Comparison], response: Option<&Comparison>) -> Option<Vec<Sample>> {
    use super::rings::RingResidual;
    let key = |r: &RingResidual| (r.ring, r.gamma_pct.to_bits());
    let sims_of = |m: &Comparison| -> BTreeMap<(u32, u64), f64> {
        m.ring_residuals.iter().map(|r| (key(r), r.sim)).collect()
    };
    let sims: Vec<BTreeMap<(u32, u64), f64>> = members.iter().map(|m| sims_of(m)).collect();
    let own = response.map(sims_of);
    let shared: Vec<RingResidual> = members[0]
        .ring_residuals
        .iter()
        .filter(|r| sims.iter().chain(&own).all(|m| m.contains_key(&key(r))))
        .copied()
        .collect();
    if shared.is_empty() {
        return None;
    }
    let sigma = ring_noise(&shared);
    let scale = scale(&shared.iter().map(|r| r.meas).collect::<Vec<_>>());
    Some(
        shared
            .iter()
            .map(|r| {
                let at: Vec<f64> = sims.iter().map(|m| m[&key(r)]).collect();
                let value = own.as_ref().map_or(r.meas, |o| o[&key(r)]);
                sample(value, &at, sigma, scale)
            })
            .collect(),
    )
}

/// The noise of the measured ring displacements compared, from each ring's second
/// differences along its samples.
fn ring_noise(compared: &[super::rings::RingResidual]) -> f64 {
    let mut by_ring: std::collections::BTreeMap<u32, Vec<f64>> = Default::default();
    for r in compared {
        by_ring.entry(r.ring).or_default().push(r.meas);
    }
    let (mut ss, mut n) = (0.0, 0usize);
    for series in by_ring.values().filter(|s| s.len() >= 3) {
        ss += noise(series).powi(2) * (series.len() - 2) as f64;
        n += series.len() - 2;
    }
    if n == 0 {
        0.0
    } else {
        (ss / n as f64).sqrt()
    }
}

/// `per_channel` of each channel's samples (tau, sigma'_v, r_u, then K and the rings where
/// every member compared them) of `response` (the measurements where `None`, else another
/// member's response) against the ensemble of `members`, averaged over the channels; `None`
/// for fewer than two members or no common sample.
fn over_channels(
    members: &[&Comparison],
    response: Option<&Comparison>,
    per_channel: impl Fn(&[Sample]) -> f64,
) -> Option<f64> {
    if members.len() < 2 {
        return None;
    }
    let all: Vec<&Comparison> = members.iter().copied().chain(response).collect();
    let n = common(&all);
    if n == 0 {
        return None;
    }
    let channels = all.iter().map(|m| m.compared).min().unwrap_or(3);
    let column = |m: &Comparison, c: usize, measured: bool| -> Vec<f64> {
        m.residuals[..n]
            .iter()
            .map(|r| if measured { r.2[c] } else { r.1[c] })
            .collect()
    };
    let mut each: Vec<f64> = (0..channels)
        .map(|c| {
            let meas = column(members[0], c, true);
            let own = response.map_or_else(|| meas.clone(), |m| column(m, c, false));
            per_channel(&samples(members, &own, &meas, c))
        })
        .collect();
    if let Some(rings) = ring_samples(members, response) {
        each.push(per_channel(&rings));
    }
    Some(each.iter().sum::<f64>() / each.len() as f64)
}

/// The measurements' misfit to the ensemble of `members` (one comparison a packing, against
/// the same measurements), in units of its spread and the noise (see the module
/// documentation); `None` for fewer than two members or no common sample.
pub fn misfit(members: &[&Comparison]) -> Option<f64> {
    over_channels(members, None, |s| rms(s, false))
}

/// The RMS of a channel's samples in prediction spreads; `noiseless` as in
/// [`Sample::squared_lead`].
fn rms(s: &[Sample], noiseless: bool) -> f64 {
    (s.iter()
        .map(|x| x.squared_lead(noiseless) / x.var)
        .sum::<f64>()
        / s.len() as f64)
        .sqrt()
}

/// Each member's own response against the ensemble of the others, in the units of
/// [`misfit`] (the measurements' noise, scale and floor): how far one more packing of the
/// same model lies from the rest when nothing is missing, the yardstick for how far the
/// measurements lie. `None` for fewer than three members or no common sample.
pub fn packing_misfits(members: &[&Comparison]) -> Option<Vec<f64>> {
    if members.len() < 3 {
        return None;
    }
    (0..members.len())
        .map(|i| {
            let rest = left_out(members, i);
            over_channels(&rest, Some(members[i]), |s| rms(s, true))
        })
        .collect()
}

/// `members` but the `i`-th.
pub(crate) fn left_out<'a>(members: &[&'a Comparison], i: usize) -> Vec<&'a Comparison> {
    members
        .iter()
        .enumerate()
        .filter(|(j, _)| *j != i)
        .map(|(_, m)| *m)
        .collect()
}

/// The log predictive density of the measurements under the ensemble of `members`, per
/// sample and averaged over the channels, each channel in units of its measured range.
///
/// The misfit alone rewards a wide ensemble: data one spread from a mean are as likely,
/// in spreads, under a candidate whose packings disagree by a lot as under one whose
/// packings agree. The density charges for the width. With K packings whose mean and spread
/// are both estimated, one more packing's response at a sample is Student's t with K - 1
/// degrees of freedom about the mean, of scale sqrt(s^2 (1 + 1/K) + sigma^2) (the noise
/// added to the scale, an approximation where it dominates); its heavy tails keep a few
/// samples where three packings happened to agree from deciding the whole score. Higher is
/// better; differences between candidates on the same data are what count.
pub fn log_density(members: &[&Comparison]) -> Option<f64> {
    density(members, None)
}

/// The log density of [`log_density`] of another member's `response` (one packing of some
/// candidate taken as the measurements) under the ensemble of `members`, in the
/// measurements' units; as in [`packing_misfits`], its squared leads carry the noise's
/// variance ([`Sample::squared_lead`]), since a run carries none.
pub fn log_density_of(members: &[&Comparison], response: &Comparison) -> Option<f64> {
    density(members, Some(response))
}

fn density(members: &[&Comparison], response: Option<&Comparison>) -> Option<f64> {
    let df = members.len().saturating_sub(1).max(1);
    let noiseless = response.is_some();
    over_channels(members, response, |s| {
        s.iter()
            .map(|x| {
                // the t density is even: a run's lead enters by its size
                let lead = if noiseless {
                    x.squared_lead(true).sqrt()
                } else {
                    x.lead
                };
                super::student::ln_pdf(lead / x.var.sqrt(), df)
                    - 0.5 * (x.var / (x.scale * x.scale)).ln()
            })
            .sum::<f64>()
            / s.len() as f64
    })
}

/// The log density of [`log_density`] with each member left out in turn (the jackknife's
/// replicates, from which the uncertainty of a difference between two candidates on the
/// same packings follows); `None` for fewer than three members.
pub fn log_density_left_out(members: &[&Comparison]) -> Option<Vec<f64>> {
    if members.len() < 3 {
        return None;
    }
    (0..members.len())
        .map(|i| log_density(&left_out(members, i)))
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::{log_density, log_density_left_out, misfit, noise, packing_misfits};
    use crate::lab::compare::{ChannelErrors, Comparison};

    pub(crate) fn comparison(rows: Vec<(f64, [f64; 3], [f64; 3])>) -> Comparison {
        let four = |v: [f64; 3]| [v[0], v[1], v[2], f64::NAN];
        Comparison {
            error: 0.0,
            channels: ChannelErrors {
                tau: 0.0,
                sigma_v: 0.0,
                ru: 0.0,
                k: None,
                rings: None,
            },
            features: Vec::new(),
            fails_at: Vec::new(),
            samples_compared: rows.len(),
            compared: 3,
            residuals: rows
                .into_iter()
                .map(|(g, a, b)| (g, four(a), four(b)))
                .collect(),
            ring_residuals: Vec::new(),
            ring_samples_compared: None,
        }
    }

    /// Three packings at mu - d, mu, mu + d along a straight line (the measurements' noise
    /// estimate is 0 there), the data `lead` prediction spreads above their mean.
    fn ensemble(lead: f64) -> Vec<Comparison> {
        wide(lead, 1.0)
    }

    /// [`ensemble`] with the packings `width` times as far apart.
    fn wide(lead: f64, width: f64) -> Vec<Comparison> {
        let d = [2.0 * width, 5.0 * width, 0.01 * width];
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

    /// A run's response at the ensemble's mean is read as data one noise away from it: its
    /// density is the t density at the noise over the prediction spread, channel by channel
    /// (the noise from the measurements' alternating wiggle w: sigma^2 = 16 w^2 / 6).
    #[test]
    fn a_run_taken_as_the_measurements_carries_their_noise() {
        use super::log_density_of;
        let (d, w) = ([2.0, 5.0, 0.01], [0.3, 0.8, 0.002]);
        let n = 40;
        let mu = |j: usize, c: usize| {
            [
                10.0 + 0.1 * j as f64,
                100.0 - 0.1 * j as f64,
                0.001 * j as f64,
            ][c]
        };
        let meas =
            |j: usize| [0, 1, 2].map(|c| mu(j, c) + if j.is_multiple_of(2) { w[c] } else { -w[c] });
        let member = |off: f64| {
            comparison(
                (0..n)
                    .map(|j| {
                        (
                            0.1 * j as f64,
                            [0, 1, 2].map(|c| mu(j, c) + off * d[c]),
                            meas(j),
                        )
                    })
                    .collect(),
            )
        };
        let members = [member(-1.0), member(0.0), member(1.0)];
        let refs: Vec<&Comparison> = members.iter().collect();
        let got = log_density_of(&refs, &member(0.0)).unwrap();
        let expected = (0..3)
            .map(|c| {
                let m: Vec<f64> = (0..n).map(|j| meas(j)[c]).collect();
                let scale = m.iter().cloned().fold(f64::MIN, f64::max)
                    - m.iter().cloned().fold(f64::MAX, f64::min);
                let sigma2 = 16.0 * w[c] * w[c] / 6.0;
                let var = d[c] * d[c] * (4.0 / 3.0) + sigma2 + (1e-3 * scale).powi(2);
                crate::lab::student::ln_pdf(sigma2.sqrt() / var.sqrt(), 2)
                    - 0.5 * (var / (scale * scale)).ln()
            })
            .sum::<f64>()
            / 3.0;
        // a noise forgotten or counted twice moves it by more than 1e-3
        assert!((got - expected).abs() < 1e-9, "{got} against {expected}");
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

    /// Measured rings compared on every packing: a fourth channel of the misfit, its noise
    /// read along each ring (0 for straight profiles).
    #[test]
    fn the_rings_are_one_more_channel_of_the_misfit() {
        use crate::lab::rings::RingResidual;
        let d = 0.05;
        for lead in [1.0, 3.0] {
            // the three stress channels at the data (their misfit 0)
            let mut e = ensemble(0.0);
            for (m, c) in e.iter_mut().enumerate() {
                c.ring_residuals = (0..20)
                    .flat_map(|j| (0..5).map(move |r| (j, r)))
                    .map(|(j, r)| {
                        let g = 0.1 * j as f64;
                        let mu = 0.1 * g * (r as f64 + 0.5);
                        RingResidual {
                            gamma_pct: g,
                            ring: r,
                            sim: mu + (m as f64 - 1.0) * d,
                            meas: mu + lead * d * (4.0f64 / 3.0).sqrt(),
                        }
                    })
                    .collect();
            }
            let z = misfit(&e.iter().collect::<Vec<_>>()).unwrap();
            // (0 + 0 + 0 + lead) / 4, the floor (1e-3 of the 0.95 mm range) moving it a little
            assert!(
                (z - lead / 4.0).abs() < 2e-3 * lead,
                "lead {lead}: misfit {z}"
            );
            // each packing against the others: its rings lie as its stresses do
            let own = packing_misfits(&e.iter().collect::<Vec<_>>()).unwrap();
            let want = [3f64.sqrt(), 0.0, 3f64.sqrt()];
            for (got, want) in own.iter().zip(want) {
                assert!((got - want).abs() < 3e-3, "lead {lead}: {own:?}");
            }
            // one packing that stopped short of the last logged strain: the rings there are
            // left out, the channel stays (the same lead on the samples every packing has)
            e[1].ring_residuals.retain(|r| r.gamma_pct < 1.85);
            let z = misfit(&e.iter().collect::<Vec<_>>()).unwrap();
            assert!(
                (z - lead / 4.0).abs() < 2e-3 * lead,
                "lead {lead}, one packing short: misfit {z}"
            );
            // one packing that did not compare the rings: the three channels alone
            e[2].ring_residuals.clear();
            assert!(misfit(&e.iter().collect::<Vec<_>>()).unwrap() < 1e-9);
        }
    }

    #[test]
    fn the_log_density_is_the_t_of_one_more_packing_and_charges_for_width() {
        use crate::lab::student::ln_pdf;
        // the measured ranges over the 50 samples: 4.9, 4.9 and 0.049
        let range = [4.9, 4.9, 0.049];
        let spread = [2.0, 5.0, 0.01].map(|d: f64| d * (4.0f64 / 3.0).sqrt());
        for lead in [0.0, 1.0, 3.0] {
            let e = ensemble(lead);
            let l = log_density(&e.iter().collect::<Vec<_>>()).unwrap();
            let want = (0..3)
                .map(|c| ln_pdf(lead, 2) - (spread[c] / range[c]).ln())
                .sum::<f64>()
                / 3.0;
            assert!((l - want).abs() < 1e-4, "lead {lead}: {l} for {want}");
        }
        // the same data, 1 spread from a narrow ensemble or half a spread from one twice as
        // wide: the misfit prefers the wide one, the density the narrow one (by ln 2 less
        // the t's 1.5 ln(3 / 2.25))
        let narrow = ensemble(1.0);
        let broad = wide(0.5, 2.0);
        let (n, b) = (
            narrow.iter().collect::<Vec<_>>(),
            broad.iter().collect::<Vec<_>>(),
        );
        assert!(misfit(&b).unwrap() < misfit(&n).unwrap());
        let gain = log_density(&n).unwrap() - log_density(&b).unwrap();
        let want = 2f64.ln() - 1.5 * (3.0f64 / 2.25).ln();
        assert!((gain - want).abs() < 1e-3, "gain {gain} for {want}");
        // one packing left out at a time: one replicate a packing, none for two packings
        assert_eq!(log_density_left_out(&n).unwrap().len(), 3);
        assert!(log_density_left_out(&n[..2]).is_none());
    }

    #[test]
    fn each_packing_is_set_against_the_others_as_the_measurements_are() {
        // packings at mu - d, mu, mu + d: the outer ones lie 1.5 d from the mean of the other
        // two, whose spread s^2 = d^2 / 2 predicts one more at d^2 / 2 x 3 / 2, so sqrt(3)
        // spreads; the middle one lies on the others' mean
        let e = ensemble(0.0);
        let m = packing_misfits(&e.iter().collect::<Vec<_>>()).unwrap();
        let want = [3f64.sqrt(), 0.0, 3f64.sqrt()];
        for (got, want) in m.iter().zip(want) {
            assert!((got - want).abs() < 2e-3, "{m:?}");
        }
        // the measurements play no part but for their noise, scale and floor
        let far = ensemble(5.0);
        let m5 = packing_misfits(&far.iter().collect::<Vec<_>>()).unwrap();
        for (a, b) in m.iter().zip(&m5) {
            assert!((a - b).abs() < 1e-9, "{m:?} {m5:?}");
        }
        // two packings leave one to set against one: no spread
        assert!(packing_misfits(&[&e[0], &e[1]]).is_none());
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
