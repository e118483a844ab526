//! Synthetic measurements: what a laboratory logger would have recorded of a run.
//!
//! Only laboratory channels are kept (time, cycle, strain, shear stress, vertical stress,
//! r_u), resampled at a fixed time interval like a logger, with optional relative Gaussian
//! noise on the stresses (r_u follows the noisy sigma'_v).
use super::measured::{Metadata, Sample};
use anyhow::{bail, Context, Result};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::path::Path;

/// Read a run's `shear.csv` as samples.
pub fn read_run(dir_or_csv: &Path) -> Result<Vec<Sample>> {
    let path = if dir_or_csv.is_dir() {
        dir_or_csv.join("shear.csv")
    } else {
        dir_or_csv.to_path_buf()
    };
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read simulated data {}", path.display()))?;
    super::measured::parse(&text).with_context(|| format!("simulated data {}", path.display()))
}

/// Resample `run` at `points` equal time steps and add noise of relative size `noise`.
pub fn logger(run: &[Sample], points: usize, noise: f64, seed: u64) -> Result<Vec<Sample>> {
    if !(0.0..1.0).contains(&noise) {
        bail!("--noise {noise} must be in [0, 1)");
    }
    let t = |s: &Sample| s.time_s.unwrap_or(0.0);
    let (t0, t1) = (t(&run[0]), t(run.last().unwrap()));
    if !(t1 > t0) {
        bail!("the run has no time span to resample");
    }
    let sigma0 = run[0].sigma_v_kpa;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let normal = Normal::new(0.0, 1.0).unwrap();
    let mut out = Vec::with_capacity(points);
    let mut k = 0;
    for i in 0..points {
        let ti = t0 + (t1 - t0) * i as f64 / (points - 1) as f64;
        while k + 2 < run.len() && t(&run[k + 1]) < ti {
            k += 1;
        }
        let (a, b) = (&run[k], &run[(k + 1).min(run.len() - 1)]);
        let w = if t(b) > t(a) {
            ((ti - t(a)) / (t(b) - t(a))).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let lerp = |x: f64, y: f64| x + (y - x) * w;
        let mut tau = lerp(a.tau_kpa, b.tau_kpa);
        let mut sv = lerp(a.sigma_v_kpa, b.sigma_v_kpa);
        if noise > 0.0 {
            tau *= 1.0 + noise * normal.sample(&mut rng);
            sv *= 1.0 + noise * normal.sample(&mut rng);
        }
        out.push(Sample {
            time_s: Some(ti - t0),
            cycle: if w < 0.5 { a.cycle } else { b.cycle },
            gamma_pct: lerp(a.gamma_pct, b.gamma_pct),
            tau_kpa: tau,
            sigma_v_kpa: sv,
            ru: Some((sigma0 - sv) / sigma0),
        });
    }
    Ok(out)
}

/// Metadata of a run from its summary.json.
pub fn metadata(dir: &Path, cyclic: bool, csr: Option<f64>) -> Result<Metadata> {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json"))?)?;
    Ok(Metadata {
        test: Some(if cyclic { "cyclic" } else { "monotonic" }.into()),
        sigma_v0_kpa: s["sigma_v0_kpa"].as_f64(),
        void_ratio: s["void_ratio_consolidated"].as_f64(),
        csr,
        height_m: s["height_m"].as_f64(),
    })
}
