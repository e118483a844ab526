//! How far a simulation is from the measurements, and where.
//!
//! **The error.** Simulated channels are aligned with the measured samples (on strain for a
//! monotonic test; on cycle and position within the cycle for a cyclic one). For each channel
//! c in (tau, sigma'_v, r_u, and the lateral stress ratio K where the measurements log it):
//! e_c = RMS(sim - meas) / scale_c, with scale_c the measured range of the channel, at least
//! 1 % of sigma'_v0 for the stresses and 0.01 for r_u and K. The error is the mean over the
//! channels compared: dimensionless, independent of units and stress level, 0 for a perfect
//! match. `compare`, `diagnose` and `calibrate` all use it; measurements without K are
//! compared on the three channels as before. Measured ring displacements add one more
//! channel, `rings` ([`super::rings`]), where the run logged its thin rings.
use super::measured::{Measured, Sample};
use super::rings::{self, RingResidual};
use serde::Serialize;

/// A channel's name: the three every measured file has, then K, compared where the
/// measurements and the run both log it.
pub const CHANNELS: [&str; 4] = ["tau", "sigma_v", "ru", "k"];

/// A sample's channels, in the order of [`CHANNELS`] (K is NaN where it is not logged).
pub type Values = [f64; 4];

/// A feature of the curves.
#[derive(Debug, Clone, Serialize)]
pub struct Feature {
    /// Name.
    pub name: String,
    /// Measured value.
    pub measured: Option<f64>,
    /// Simulated value.
    pub simulated: Option<f64>,
    /// (sim - meas) / |meas|, when both exist and meas is not ~0.
    pub rel_error: Option<f64>,
}

/// A strain range where a channel's misfit is largest.
#[derive(Debug, Clone, Serialize)]
pub struct Failure {
    /// Channel.
    pub channel: String,
    /// Start of the range (%).
    pub gamma_from_pct: f64,
    /// End of the range (%).
    pub gamma_to_pct: f64,
    /// In words.
    pub note: String,
}

/// Per-channel errors.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ChannelErrors {
    /// Shear stress.
    pub tau: f64,
    /// Vertical effective stress.
    pub sigma_v: f64,
    /// Pore pressure ratio.
    pub ru: f64,
    /// Lateral stress ratio K, where it was compared.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k: Option<f64>,
    /// The thin rings' horizontal displacements, where they were compared.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rings: Option<f64>,
}

impl ChannelErrors {
    /// Each channel's error by name (`tau 0.1234, sigma_v 0.0567, ru 0.0890`, then K's).
    pub fn listed(&self) -> String {
        let mut s = format!(
            "tau {:.4}, sigma_v {:.4}, ru {:.4}",
            self.tau, self.sigma_v, self.ru
        );
        if let Some(k) = self.k {
            s += &format!(", k {k:.4}");
        }
        if let Some(r) = self.rings {
            s += &format!(", rings {r:.4}");
        }
        s
    }
}

/// The comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// The scale-free error (see the module documentation).
    pub error: f64,
    /// Per channel.
    pub channels: ChannelErrors,
    /// Features.
    pub features: Vec<Feature>,
    /// Where each channel fails most.
    pub fails_at: Vec<Failure>,
    /// Measured samples compared (those inside the simulated range).
    pub samples_compared: usize,
    /// How many of [`CHANNELS`] were compared: 4 with K, else 3.
    #[serde(skip)]
    pub compared: usize,
    /// The simulated and measured channels at each compared sample, with its strain.
    #[serde(skip)]
    pub residuals: Vec<(f64, Values, Values)>,
    /// The simulated and measured ring displacements at each compared ring sample (empty
    /// where the rings were not compared).
    #[serde(skip)]
    pub ring_residuals: Vec<RingResidual>,
    /// How many ring samples were compared.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ring_samples_compared: Option<usize>,
}

fn channel(m: &Measured, s: &Sample, c: usize) -> f64 {
    match c {
        0 => s.tau_kpa,
        1 => s.sigma_v_kpa,
        2 => m.ru(s),
        _ => s.k.unwrap_or(f64::NAN),
    }
}

fn values(m: &Measured, s: &Sample) -> Values {
    std::array::from_fn(|c| channel(m, s, c))
}

/// How many channels two series share: K too where both log it on every sample.
pub fn compared(meas: &Measured, sim: &Measured) -> usize {
    if meas.has_k() && sim.has_k() {
        4
    } else {
        3
    }
}

/// Simulated values at each measured sample: (gamma, sim, meas).
fn align(meas: &Measured, sim: &Measured) -> Vec<(f64, Values, Values)> {
    let mut out = Vec::new();
    if meas.is_cyclic() {
        // position within each cycle by sample index
        let groups = |m: &Measured| {
            let mut g: std::collections::BTreeMap<u32, Vec<Sample>> = Default::default();
            for s in &m.samples {
                g.entry(s.cycle).or_default().push(*s);
            }
            g
        };
        let (gm, gs) = (groups(meas), groups(sim));
        let last_sim = *sim.samples.last().unwrap();
        for (c, rows) in &gm {
            for (k, s) in rows.iter().enumerate() {
                let f = if rows.len() > 1 {
                    k as f64 / (rows.len() - 1) as f64
                } else {
                    0.0
                };
                let v = match gs.get(c) {
                    Some(srows) => {
                        let x = f * (srows.len() - 1) as f64;
                        let i = (x.floor() as usize).min(srows.len() - 1);
                        let j = (i + 1).min(srows.len() - 1);
                        let w = x - i as f64;
                        let pick = |ch: usize| {
                            channel(sim, &srows[i], ch) * (1.0 - w)
                                + channel(sim, &srows[j], ch) * w
                        };
                        std::array::from_fn(pick)
                    }
                    None => values(sim, &last_sim),
                };
                out.push((s.gamma_pct, v, values(meas, s)));
            }
        }
        return out;
    }
    let ss = &sim.samples;
    let gmax = ss.iter().map(|s| s.gamma_pct).fold(f64::MIN, f64::max);
    let mut k = 0;
    for s in &meas.samples {
        let g = s.gamma_pct;
        if g > gmax || g < ss[0].gamma_pct {
            continue;
        }
        while k + 2 < ss.len() && ss[k + 1].gamma_pct < g {
            k += 1;
        }
        let (a, b) = (&ss[k], &ss[(k + 1).min(ss.len() - 1)]);
        let w = if b.gamma_pct > a.gamma_pct {
            ((g - a.gamma_pct) / (b.gamma_pct - a.gamma_pct)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let v = |c: usize| channel(sim, a, c) * (1.0 - w) + channel(sim, b, c) * w;
        out.push((g, std::array::from_fn(v), values(meas, s)));
    }
    out
}

fn scales(meas: &Measured, n: usize) -> Values {
    let s0 = meas.sigma_v0().abs().max(1e-9);
    let mut out = [1.0; 4];
    for (c, o) in out.iter_mut().enumerate().take(n) {
        let vals: Vec<f64> = meas.samples.iter().map(|s| channel(meas, s, c)).collect();
        let range = vals.iter().copied().fold(f64::MIN, f64::max)
            - vals.iter().copied().fold(f64::MAX, f64::min);
        let floor = if c >= 2 { 0.01 } else { 0.01 * s0 };
        *o = range.max(floor);
    }
    out
}

/// Compare a simulation with measurements.
pub fn compare(meas: &Measured, sim: &Measured) -> Comparison {
    let aligned = align(meas, sim);
    let n = compared(meas, sim);
    let sc = scales(meas, n);
    let mut e = [0.0; 4];
    for (_, s, m) in &aligned {
        for c in 0..n {
            e[c] += (s[c] - m[c]).powi(2);
        }
    }
    let rows = aligned.len().max(1) as f64;
    for c in 0..n {
        e[c] = (e[c] / rows).sqrt() / sc[c];
    }
    if aligned.is_empty() {
        e = [f64::INFINITY; 4];
    }
    let ring_residuals = if meas.is_cyclic() {
        Vec::new()
    } else {
        rings::align(&meas.rings, &sim.rings)
    };
    let ring_scale = rings::scale(&meas.rings);
    let e_rings = rings::error(&ring_residuals, ring_scale);
    let total = e[..n].iter().sum::<f64>() + e_rings.unwrap_or(0.0);
    let channels = n + usize::from(e_rings.is_some());
    let features = if meas.is_cyclic() {
        cyclic_features(meas, sim)
    } else {
        monotonic_features(meas, sim)
    };
    Comparison {
        error: total / channels as f64,
        channels: ChannelErrors {
            tau: e[0],
            sigma_v: e[1],
            ru: e[2],
            k: (n > 3).then_some(e[3]),
            rings: e_rings,
        },
        features,
        fails_at: {
            let mut f = fails_at(&aligned, &sc, n);
            if let Some((from, to, note)) = rings::fails_at(&ring_residuals, ring_scale) {
                f.push(Failure {
                    channel: "rings".into(),
                    gamma_from_pct: from,
                    gamma_to_pct: to,
                    note,
                });
                f.sort_by(|a, b| a.channel.cmp(&b.channel));
            }
            f
        },
        samples_compared: aligned.len(),
        compared: n,
        residuals: aligned,
        ring_samples_compared: e_rings.map(|_| ring_residuals.len()),
        ring_residuals,
    }
}

fn feature(name: &str, m: Option<f64>, s: Option<f64>) -> Feature {
    let rel = match (m, s) {
        (Some(m), Some(s)) if m.abs() > 1e-9 => Some((s - m) / m.abs()),
        _ => None,
    };
    Feature {
        name: name.into(),
        measured: m,
        simulated: s,
        rel_error: rel,
    }
}

/// Value of channel c (0 tau, 1 sigma'_v, 2 r_u, 3 K) at strain g (linear interpolation), if
/// inside the data.
pub fn at(m: &Measured, g: f64, c: usize) -> Option<f64> {
    let s = &m.samples;
    for w in s.windows(2) {
        if w[0].gamma_pct <= g && g <= w[1].gamma_pct && w[1].gamma_pct > w[0].gamma_pct {
            let t = (g - w[0].gamma_pct) / (w[1].gamma_pct - w[0].gamma_pct);
            return Some(channel(m, &w[0], c) * (1.0 - t) + channel(m, &w[1], c) * t);
        }
    }
    None
}

fn monotonic_features(meas: &Measured, sim: &Measured) -> Vec<Feature> {
    let mut f = Vec::new();
    let both = |g: &dyn Fn(&Measured) -> Option<f64>| (g(meas), g(sim));
    let (a, b) = both(&|m| at(m, 0.1, 0).map(|t| t / 0.001));
    f.push(feature("secant_modulus_0.1pct_kpa", a, b));
    let peak = |m: &Measured| {
        m.samples
            .iter()
            .max_by(|x, y| x.tau_kpa.total_cmp(&y.tau_kpa))
            .map(|s| (s.tau_kpa, s.gamma_pct))
    };
    let (pm, ps) = (peak(meas), peak(sim));
    f.push(feature("tau_peak_kpa", pm.map(|p| p.0), ps.map(|p| p.0)));
    f.push(feature(
        "gamma_at_peak_pct",
        pm.map(|p| p.1),
        ps.map(|p| p.1),
    ));
    let post_min = |m: &Measured, p: Option<(f64, f64)>| {
        let p = p?;
        m.samples
            .iter()
            .filter(|s| s.gamma_pct > p.1)
            .map(|s| s.tau_kpa)
            .reduce(f64::min)
    };
    f.push(feature(
        "tau_post_peak_min_kpa",
        post_min(meas, pm),
        post_min(sim, ps),
    ));
    let pt = |m: &Measured| {
        let s = m
            .samples
            .iter()
            .max_by(|x, y| m.ru(x).total_cmp(&m.ru(y)))?;
        (m.ru(s) > 0.0 && s.gamma_pct < m.samples.last()?.gamma_pct).then_some(s.gamma_pct)
    };
    f.push(feature("phase_transformation_gamma_pct", pt(meas), pt(sim)));
    for g in [5.0, 10.0] {
        let ratio = |m: &Measured| Some(at(m, g, 0)? / at(m, g, 1)?);
        f.push(feature(
            &format!("stress_ratio_{g:.0}pct"),
            ratio(meas),
            ratio(sim),
        ));
        f.push(feature(
            &format!("ru_{g:.0}pct"),
            at(meas, g, 2),
            at(sim, g, 2),
        ));
    }
    f
}

fn cyclic_features(meas: &Measured, sim: &Measured) -> Vec<Feature> {
    let mut f = Vec::new();
    let liq = |m: &Measured| {
        m.samples
            .iter()
            .find(|s| s.gamma_pct.abs() >= 3.75)
            .map(|s| (s.cycle + 1) as f64)
    };
    f.push(feature("cycles_to_liquefaction", liq(meas), liq(sim)));
    let cycles = meas.samples.iter().map(|s| s.cycle).max().unwrap_or(0);
    for c in 0..=cycles {
        let ru_end = |m: &Measured| {
            m.samples
                .iter()
                .filter(|s| s.cycle == c)
                .map(|s| m.ru(s))
                .reduce(f64::max)
        };
        f.push(feature(
            &format!("ru_cycle_{}", c + 1),
            ru_end(meas),
            ru_end(sim),
        ));
        let modulus = |m: &Measured| {
            let rows: Vec<&Sample> = m.samples.iter().filter(|s| s.cycle == c).collect();
            let (tmax, tmin) = rows.iter().fold((f64::MIN, f64::MAX), |a, s| {
                (a.0.max(s.tau_kpa), a.1.min(s.tau_kpa))
            });
            let (gmax, gmin) = rows.iter().fold((f64::MIN, f64::MAX), |a, s| {
                (a.0.max(s.gamma_pct), a.1.min(s.gamma_pct))
            });
            (rows.len() > 1 && gmax > gmin).then(|| (tmax - tmin) / ((gmax - gmin) / 100.0))
        };
        f.push(feature(
            &format!("modulus_cycle_{}_kpa", c + 1),
            modulus(meas),
            modulus(sim),
        ));
    }
    f
}

/// For each of the first `n` channels, the strain range where the misfit is largest, in
/// words.
fn fails_at(aligned: &[(f64, Values, Values)], sc: &Values, n: usize) -> Vec<Failure> {
    if aligned.len() < 4 {
        return Vec::new();
    }
    let gmin = aligned.iter().map(|a| a.0).fold(f64::MAX, f64::min);
    let gmax = aligned.iter().map(|a| a.0).fold(f64::MIN, f64::max);
    let bins = 10usize;
    let width = ((gmax - gmin) / bins as f64).max(1e-12);
    let mut out = Vec::new();
    for c in 0..n {
        // mean signed residual and mean |meas| per bin
        let mut res = vec![(0.0, 0.0, 0usize); bins];
        for (g, s, m) in aligned {
            let b = (((g - gmin) / width) as usize).min(bins - 1);
            res[b].0 += s[c] - m[c];
            res[b].1 += m[c].abs();
            res[b].2 += 1;
        }
        let score: Vec<f64> = res
            .iter()
            .map(|r| {
                if r.2 > 0 {
                    (r.0 / r.2 as f64).abs() / sc[c]
                } else {
                    0.0
                }
            })
            .collect();
        let best = score.iter().copied().fold(0.0, f64::max);
        if best < 0.05 {
            continue;
        }
        let worst = score.iter().position(|&x| x == best).unwrap();
        let sign = res[worst].0.signum();
        // grow the range over neighbouring bins with the same sign and at least half the misfit
        let keep = |b: usize| score[b] >= 0.5 * best && res[b].0.signum() == sign && res[b].2 > 0;
        let (mut lo, mut hi) = (worst, worst);
        while lo > 0 && keep(lo - 1) {
            lo -= 1;
        }
        while hi + 1 < bins && keep(hi + 1) {
            hi += 1;
        }
        let (sum, mag, n) = res[lo..=hi]
            .iter()
            .fold((0.0, 0.0, 0), |a, r| (a.0 + r.0, a.1 + r.1, a.2 + r.2));
        let rel = if mag > 1e-12 {
            100.0 * (sum / n as f64).abs() / (mag / n as f64)
        } else {
            0.0
        };
        let (from, to) = (gmin + lo as f64 * width, gmin + (hi + 1) as f64 * width);
        let high = sign > 0.0;
        let early = to <= gmin + 0.3 * (gmax - gmin);
        let why = match (c, high, early) {
            (0, true, true) => "too stiff at small strain",
            (0, true, false) => "peak or residual strength too high",
            (0, false, true) => "too soft at small strain",
            (0, false, false) => "too weak at large strain",
            (1, true, _) => "too dilative (sigma'_v stays too high)",
            (1, false, _) => "too contractive (sigma'_v drops too far)",
            (2, true, _) => "pore pressure builds too fast",
            (2, false, _) => "pore pressure builds too slowly",
            (_, true, _) => "the lateral stress stays too high against sigma'_v (K)",
            (_, false, _) => "the lateral stress stays too low against sigma'_v (K)",
        };
        let name = CHANNELS[c];
        let amount = if c >= 2 {
            format!("by {:.2}", (sum / n as f64).abs())
        } else {
            format!("by {rel:.0} %")
        };
        out.push(Failure {
            channel: name.into(),
            gamma_from_pct: from,
            gamma_to_pct: to,
            note: format!(
                "{name} too {} {amount} from {from:.2} % to {to:.2} %: {why}",
                if high { "high" } else { "low" }
            ),
        });
    }
    out.sort_by(|a, b| a.channel.cmp(&b.channel));
    out
}

#[cfg(test)]
mod tests {
    use super::compare;
    use crate::lab::measured::{Measured, Metadata, Sample};

    fn series(k: Option<f64>) -> Measured {
        let samples = (0..50)
            .map(|i| {
                let g = 0.1 * i as f64;
                Sample {
                    time_s: Some(g),
                    cycle: 0,
                    gamma_pct: g,
                    tau_kpa: 20.0 * g,
                    sigma_v_kpa: 100.0 - 5.0 * g,
                    ru: None,
                    k: k.map(|k| k + 0.02 * g),
                }
            })
            .collect();
        Measured {
            rings: Vec::new(),
            samples,
            meta: Metadata::default(),
        }
    }

    /// K off by a constant 0.1 over a measured range of 0.098: its channel error is
    /// 0.1 / 0.098 and the error a quarter of it, the other three being exact; without K in
    /// the measurements it is not compared.
    #[test]
    fn k_is_a_fourth_channel_where_the_measurements_log_it() {
        let c = compare(&series(Some(0.5)), &series(Some(0.6)));
        assert_eq!(c.compared, 4);
        let ek = 0.1 / (0.02 * 4.9);
        assert!(
            (c.channels.k.unwrap() - ek).abs() < 1e-9,
            "{:?}",
            c.channels
        );
        assert!((c.error - ek / 4.0).abs() < 1e-9, "{}", c.error);
        assert!(c.fails_at.iter().any(|f| f.channel == "k"));
        let without = compare(&series(None), &series(Some(0.6)));
        assert_eq!((without.compared, without.channels.k), (3, None));
        assert!(without.error.abs() < 1e-12);
    }

    /// Rings led by 0.05 mm over a measured range of 0.5 mm: the ring channel's error is 0.1
    /// and the error a quarter of it; a cyclic test, or a run without rings, leaves them out.
    #[test]
    fn measured_rings_are_one_more_channel() {
        use crate::lab::rings::RingSample;
        let rings = |lead: f64| -> Vec<RingSample> {
            (0..50)
                .flat_map(|i| (0..2).map(move |r| (i, r)))
                .map(|(i, r)| RingSample {
                    time_s: None,
                    gamma_pct: 0.1 * i as f64,
                    ring: r,
                    z_mm: None,
                    ux_mm: lead + 0.1 * i as f64 * (1.0 + r as f64) / 1.96,
                })
                .collect()
        };
        let (mut meas, mut sim) = (series(None), series(None));
        meas.rings = rings(0.05);
        sim.rings = rings(0.0);
        let c = compare(&meas, &sim);
        // the range: ring 1 at 4.9 % less ring 0 at 0, 2 x 4.9 / 1.96 = 5.0 mm; 0.05 / 5 = 0.01
        let er = 0.05 / 5.0;
        assert!(
            (c.channels.rings.unwrap() - er).abs() < 1e-12,
            "{:?}",
            c.channels
        );
        assert!((c.error - er / 4.0).abs() < 1e-12, "{}", c.error);
        assert_eq!(c.ring_samples_compared, Some(100));
        sim.rings.clear();
        let without = compare(&meas, &sim);
        assert_eq!((without.channels.rings, without.error), (None, 0.0));
    }
}
