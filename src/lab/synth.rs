//! Synthetic measurements: what a laboratory logger would have recorded of a run.
//!
//! Only laboratory channels are kept (time, cycle, strain, shear stress, vertical stress,
//! r_u, and the lateral stress ratio K when the logger is asked for it, as a device with
//! lateral load cells or instrumented rings records it), resampled at a fixed time interval
//! like a logger, with optional relative Gaussian noise on the stresses and on K (r_u follows
//! the noisy sigma'_v). Asked for, the thin rings' displacements are logged at the same
//! times, as LVDTs on each ring record them, with Gaussian noise of the same relative size
//! of the rings' largest displacement.
use super::measured::{Metadata, Sample};
use super::rings::RingSample;
use crate::effects::Catalogue;
use crate::error::{bail, Context, Result};
use crate::protocol::progress::Progress;
use crate::protocol::shear_test;
use crate::scenario::shear::ShearScenario;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::path::Path;

/// What a run logged: its `shear.csv` and its thin rings' displacements (`rings.csv`).
#[derive(Debug, Clone, Default)]
pub struct RunLog {
    /// The shear stage's samples.
    pub samples: Vec<Sample>,
    /// The thin rings' displacements (none for a shear box).
    pub rings: Vec<RingSample>,
}

/// Read what run folder `dir` logged.
pub fn read_log(dir: &Path) -> Result<RunLog> {
    Ok(RunLog {
        samples: read_run(dir)?,
        rings: super::rings::read_run(dir)?,
    })
}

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

/// How far time `ti` lies from `ta` towards `tb` (0 to 1; 0 where they coincide): the
/// weight of a linear interpolation between two logged rows.
fn weight(ta: f64, tb: f64, ti: f64) -> f64 {
    if tb > ta {
        ((ti - ta) / (tb - ta)).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// Resample `run` at the logger's `points` equal time steps and add noise of relative size
/// `noise` (seeded by its `seed`); K is kept where the logger logs it and the run has it.
pub fn logger(run: &[Sample], logger: &Logger) -> Result<Vec<Sample>> {
    let (points, noise, seed) = (logger.points, logger.noise, logger.seed);
    if logger.k && !run.iter().all(|s| s.k.is_some()) {
        bail!("the run has no K to log (its shear.csv has no `k` column)");
    }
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
    // K's noise has a generator of its own, so that asking for K leaves the stresses' noise
    // as it was
    let mut rng_k = rand_pcg::Pcg64::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut out = Vec::with_capacity(points);
    let mut k = 0;
    for i in 0..points {
        let ti = t0 + (t1 - t0) * i as f64 / (points - 1) as f64;
        while k + 2 < run.len() && t(&run[k + 1]) < ti {
            k += 1;
        }
        let (a, b) = (&run[k], &run[(k + 1).min(run.len() - 1)]);
        let w = weight(t(a), t(b), ti);
        let lerp = |x: f64, y: f64| x + (y - x) * w;
        let mut tau = lerp(a.tau_kpa, b.tau_kpa);
        let mut sv = lerp(a.sigma_v_kpa, b.sigma_v_kpa);
        if noise > 0.0 {
            tau *= 1.0 + noise * normal.sample(&mut rng);
            sv *= 1.0 + noise * normal.sample(&mut rng);
        }
        // every row of the run has K where it is logged (checked above)
        let k_ratio = match (logger.k, a.k, b.k) {
            (true, Some(ka), Some(kb)) => {
                let k = lerp(ka, kb);
                Some(if noise > 0.0 {
                    k * (1.0 + noise * normal.sample(&mut rng_k))
                } else {
                    k
                })
            }
            _ => None,
        };
        out.push(Sample {
            time_s: Some(ti - t0),
            cycle: if w < 0.5 { a.cycle } else { b.cycle },
            gamma_pct: lerp(a.gamma_pct, b.gamma_pct),
            tau_kpa: tau,
            sigma_v_kpa: sv,
            ru: Some((sigma0 - sv) / sigma0),
            k: k_ratio,
        });
    }
    Ok(out)
}

/// The thin rings' displacements of a run (`rings`, on the clock of its `shear.csv`, whose
/// first sample is at `t0`) at each logged sample of `logged`, with Gaussian noise of the
/// logger's relative size of the rings' largest displacement (seeded by its `seed`).
pub fn log_rings(
    rings: &[RingSample],
    t0: f64,
    logged: &[Sample],
    logger: &Logger,
) -> Result<Vec<RingSample>> {
    let by_ring = super::rings::by_ring(rings);
    if by_ring.is_empty() {
        bail!("the run has no thin rings to log (a shear box's walls follow the imposed strain)");
    }
    let largest = rings.iter().fold(0.0f64, |a, r| a.max(r.ux_mm.abs()));
    let sigma = logger.noise * largest;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(logger.seed ^ 0x5851_f42d_4c95_7f2d);
    let normal = Normal::new(0.0, 1.0).unwrap();
    let t = |r: &RingSample| r.time_s.unwrap_or(0.0);
    let mut out = Vec::with_capacity(logged.len() * by_ring.len());
    for s in logged {
        let ti = t0 + s.time_s.unwrap_or(0.0);
        for (&ring, rows) in &by_ring {
            let k = rows
                .windows(2)
                .position(|w| t(w[1]) >= ti)
                .unwrap_or(rows.len().saturating_sub(2));
            let (a, b) = (rows[k], rows[(k + 1).min(rows.len() - 1)]);
            let w = weight(t(a), t(b), ti);
            let lerp = |x: f64, y: f64| x + (y - x) * w;
            let mut ux = lerp(a.ux_mm, b.ux_mm);
            if sigma > 0.0 {
                ux += sigma * normal.sample(&mut rng);
            }
            out.push(RingSample {
                time_s: s.time_s,
                gamma_pct: s.gamma_pct,
                ring,
                z_mm: a.z_mm.zip(b.z_mm).map(|(x, y)| lerp(x, y)),
                ux_mm: ux,
            });
        }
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

/// How a synthetic laboratory logs a run.
#[derive(Debug, Clone, Copy)]
pub struct Logger {
    /// Packing seed of the synthetic specimen (also seeds the noise).
    pub seed: u64,
    /// Relative noise on the stresses.
    pub noise: f64,
    /// Logged points.
    pub points: usize,
    /// Whether the lateral stress ratio K is logged too.
    pub k: bool,
    /// Whether the thin rings' displacements are logged too (`FILE.rings.csv`).
    pub rings: bool,
}

/// Run `sc` (its effects built from `catalogue`) with the logger's packing seed and write
/// what the laboratory would have measured to `out` (CSV and JSON sidecar). The run itself
/// goes to a scratch folder beside `out`, removed afterwards.
pub fn synthesize(
    mut sc: ShearScenario,
    scenario_dir: &Path,
    catalogue: &Catalogue,
    logger: Logger,
    out: &Path,
    progress: Progress,
) -> Result<(Vec<Sample>, Vec<RingSample>, Metadata)> {
    if logger.points < 2 {
        bail!("--points {}: at least 2 are needed", logger.points);
    }
    if !(0.0..1.0).contains(&logger.noise) {
        bail!("--noise {} must be in [0, 1)", logger.noise);
    }
    if logger.rings && sc.device.kind != "stacked_ring" {
        bail!(
            "--log-rings: device.type = \"{}\" has no thin rings to log (a shear box's walls follow the imposed strain)",
            sc.device.kind
        );
    }
    if logger.rings && sc.shear.mode == "cyclic" {
        bail!("--log-rings: ring displacements are compared on monotonic tests only");
    }
    let effects = shear_test::prepare_scenario_with(&mut sc, catalogue)?;
    let cyclic = sc.shear.mode == "cyclic";
    let csr = sc.shear.csr;
    let run_dir = out.with_extension("run");
    crate::output::prepare_dir(&run_dir, true)?;
    let run = shear_test::ShearRun {
        scenario: sc,
        scenario_dir,
        out: &run_dir,
        seed: Some(logger.seed),
        progress,
        checkpoint: None,
        resume: false,
    };
    shear_test::run(run, effects)?;
    let run_log = read_log(&run_dir)?;
    let logged = self::logger(&run_log.samples, &logger)?;
    let rings = if logger.rings {
        let t0 = run_log.samples[0].time_s.unwrap_or(0.0);
        log_rings(&run_log.rings, t0, &logged, &logger)?
    } else {
        Vec::new()
    };
    let meta = metadata(&run_dir, cyclic, csr)?;
    if let Some(parent) = out.parent() {
        if !parent.as_os_str().is_empty() {
            std::fs::create_dir_all(parent)?;
        }
    }
    super::measured::write(out, &logged, &rings, &meta)?;
    std::fs::remove_dir_all(&run_dir).ok();
    Ok((logged, rings, meta))
}
