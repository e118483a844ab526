//! TST tables: from particle images to equivalent spheres (seed section 4.2).
//!
//! A table has one row per particle with columns `d1_mm,d2_mm,aspect_ratio,sphericity`
//! (fitted-ellipse largest and intermediate dimensions, AR = d1/d2, area sphericity S_A) and
//! optionally `convexity`. With the smallest dimension d3 = beta d2 for all particles, the
//! volume is V_TST = (pi/6) beta sum(AR d2^3) (4.1); equating it with the solid volume
//! V = W_s / (G_s rho_w) (4.2) gives beta, and each sphere has D = d2 cbrt(beta AR) (4.3) and
//! mu_r = multiplier (1 - S_A) (4.4).
use super::Grain;
use crate::error::{bail, Context, Result};
use crate::table::Table;
use std::path::Path;

/// One row of a TST table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TstParticle {
    /// Largest dimension d1 (mm).
    pub d1_mm: f64,
    /// Intermediate dimension d2 (mm).
    pub d2_mm: f64,
    /// Aspect ratio d1/d2.
    pub aspect_ratio: f64,
    /// Area sphericity S_A (0..1].
    pub sphericity: f64,
}

/// Read a TST CSV strictly: every bad row is reported with its line number.
pub fn read(path: &Path) -> Result<Vec<TstParticle>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read TST table {}", path.display()))?;
    parse(&text).with_context(|| format!("TST table {}", path.display()))
}

/// Parse TST CSV text (see [`read`]).
pub fn parse(text: &str) -> Result<Vec<TstParticle>> {
    let Some(t) = Table::parse(text)? else {
        bail!("empty table (no header)");
    };
    const NAMES: [&str; 4] = ["d1_mm", "d2_mm", "aspect_ratio", "sphericity"];
    let mut idx = [0usize; 4];
    for (k, name) in NAMES.iter().enumerate() {
        idx[k] = t.require(name)?;
    }
    let mut rows = Vec::new();
    for row in &t.rows {
        let line_no = row.line_no;
        let get = |k: usize| row.number(idx[k], NAMES[k]);
        let p = TstParticle {
            d1_mm: get(0)?,
            d2_mm: get(1)?,
            aspect_ratio: get(2)?,
            sphericity: get(3)?,
        };
        if p.d1_mm <= 0.0 || p.d2_mm <= 0.0 {
            bail!("line {line_no}: d1_mm and d2_mm must be positive");
        }
        if p.aspect_ratio < 1.0 {
            bail!(
                "line {line_no}: aspect_ratio = {} must be >= 1 (d1/d2)",
                p.aspect_ratio
            );
        }
        if !(p.sphericity > 0.0 && p.sphericity <= 1.0) {
            bail!(
                "line {line_no}: sphericity = {} must be in (0, 1]",
                p.sphericity
            );
        }
        rows.push(p);
    }
    if rows.is_empty() {
        bail!("the table has a header but no particles");
    }
    Ok(rows)
}

/// Equivalent spheres of a TST table.
#[derive(Debug, Clone)]
pub struct EquivalentSpheres {
    /// Flatness beta = d3 / d2 that matches the solid volume.
    pub beta: f64,
    /// Spheres at or above the minimum diameter.
    pub grains: Vec<Grain>,
    /// Share of the solid volume dropped with the small spheres.
    pub dropped_volume_share: f64,
    /// Number of spheres dropped.
    pub dropped: usize,
}

/// Equivalent spheres for a specimen of dry `mass_kg` with specific gravity `gs`.
pub fn equivalent_spheres(
    table: &[TstParticle],
    mass_kg: f64,
    gs: f64,
    min_diameter_m: f64,
    multiplier: f64,
) -> Result<EquivalentSpheres> {
    if !(gs > 0.0) {
        bail!("specific_gravity = {gs} must be positive");
    }
    let volume = mass_kg / (gs * 1000.0);
    let sum: f64 = table
        .iter()
        .map(|p| p.aspect_ratio * (p.d2_mm * 1e-3).powi(3))
        .sum();
    let beta = volume / (std::f64::consts::PI / 6.0 * sum);
    let mut grains = Vec::new();
    let mut dropped_v = 0.0;
    let mut dropped = 0;
    for p in table {
        let d = p.d2_mm * 1e-3 * (beta * p.aspect_ratio).cbrt();
        if d < min_diameter_m {
            dropped += 1;
            dropped_v += std::f64::consts::PI / 6.0 * d.powi(3);
            continue;
        }
        grains.push(Grain {
            radius: 0.5 * d,
            mu_r: multiplier * (1.0 - p.sphericity),
        });
    }
    Ok(EquivalentSpheres {
        beta,
        grains,
        dropped_volume_share: dropped_v / volume,
        dropped,
    })
}

/// Inverse of the standard normal CDF (Acklam's rational approximation, |error| < 1.2e-9).
pub fn inverse_normal(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let pl = 0.02425;
    if p < pl {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - pl {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -inverse_normal(1.0 - p)
    }
}

/// The synthetic pea-gravel table shipped in `scenarios/gravel/`: 25,500 particles (10 images
/// of 2,550). 21,978 of them have equivalent diameters from a log-normal law truncated at
/// 3.7 mm (number median `SYNTHETIC_MEDIAN_MM`, log-sigma `SYNTHETIC_SIGMA`); the other 3,522
/// are fines between 1.5 and 3.7 mm (log-uniform) that the loader drops. With flatness
/// beta = 0.6 the table's volume is that of 14 kg at G_s = 2.65, so the loader recovers
/// beta = 0.6 and the published counts. Aspect ratios 1.1-1.9; sphericity normal about 0.65
/// (s = 0.052), rising slightly with size, so that the most common mu_r = 0.3 (1 - S_A) is
/// about 0.105 and 17 % by number and about 20 % by volume have mu_r < 0.09. Deterministic.
pub fn synthetic_table() -> Vec<TstParticle> {
    synthetic_table_with(SYNTHETIC_MEDIAN_MM, SYNTHETIC_SIGMA, SYNTHETIC_SIZE_TREND)
}

/// Number median of the synthetic coarse diameters before truncation (mm).
pub const SYNTHETIC_MEDIAN_MM: f64 = 5.8;
/// Log-standard deviation of the synthetic coarse diameters.
pub const SYNTHETIC_SIGMA: f64 = 0.45;
/// Rise of the synthetic sphericity per standard deviation of log-diameter.
pub const SYNTHETIC_SIZE_TREND: f64 = 0.006;

/// The synthetic table with other distribution parameters (for tuning and tests). The coarse
/// diameters are rescaled so that the table's volume is exactly 14 kg / 2650 kg/m^3.
pub fn synthetic_table_with(median_mm: f64, sigma: f64, size_trend: f64) -> Vec<TstParticle> {
    use rand::{Rng, SeedableRng};
    let (coarse, fines) = (21_978usize, 3_522usize);
    let beta = 0.6_f64;
    let volume_mm3 = 14.0 / 2650.0 * 1e9;
    let dmin = 3.7_f64;
    let z0 = (dmin.ln() - median_mm.ln()) / sigma;
    let p0 = normal_cdf(z0);
    let mut d: Vec<f64> = (0..coarse)
        .map(|k| {
            let u = p0 + (1.0 - p0) * (k as f64 + 0.5) / coarse as f64;
            (median_mm.ln() + sigma * inverse_normal(u)).exp()
        })
        .collect();
    let fine: Vec<f64> = (0..fines)
        .map(|k| (1.5f64.ln() + (dmin / 1.5).ln() * (k as f64 + 0.5) / fines as f64).exp())
        .collect();
    let vol = |x: &[f64]| {
        x.iter()
            .map(|d| std::f64::consts::PI / 6.0 * d.powi(3))
            .sum::<f64>()
    };
    // rescale the coarse part about 3.7 mm so the volume is exact and none crosses 3.7 mm
    let want = volume_mm3 - vol(&fine);
    let (mut lo, mut hi) = (0.5, 2.0);
    for _ in 0..100 {
        let s = 0.5 * (lo + hi);
        let v: Vec<f64> = d.iter().map(|x| dmin * (x / dmin).powf(s)).collect();
        if vol(&v) > want {
            hi = s;
        } else {
            lo = s;
        }
    }
    d.iter_mut()
        .for_each(|x| *x = dmin * (*x / dmin).powf(0.5 * (lo + hi)) * 1.000_001);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(2017);
    let mut out = Vec::with_capacity(coarse + fines);
    for &dd in fine.iter().chain(d.iter()) {
        let ar: f64 = 1.1 + 0.8 * rng.gen::<f64>();
        let d2 = dd / (beta * ar).cbrt();
        let z = inverse_normal(rng.gen_range(0.0005..0.9995));
        let s =
            (0.65 + size_trend * (dd.ln() - median_mm.ln()) / sigma + 0.052 * z).clamp(0.35, 0.98);
        out.push(TstParticle {
            d1_mm: ar * d2,
            d2_mm: d2,
            aspect_ratio: ar,
            sphericity: s,
        });
    }
    out
}

/// Standard normal CDF (Abramowitz-Stegun 26.2.17, |error| < 7.5e-8).
pub fn normal_cdf(z: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.231_641_9 * z.abs());
    let poly = t
        * (0.319_381_530
            + t * (-0.356_563_782
                + t * (1.781_477_937 + t * (-1.821_255_978 + t * 1.330_274_429))));
    let p = 1.0 - (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt() * poly;
    if z >= 0.0 {
        p
    } else {
        1.0 - p
    }
}

/// CSV text of a table, with a comment header saying where it comes from.
pub fn to_csv(rows: &[TstParticle], comment: &str) -> String {
    let mut s = String::new();
    for line in comment.lines() {
        s += &format!("# {line}\n");
    }
    s += "d1_mm,d2_mm,aspect_ratio,sphericity\n";
    for p in rows {
        s += &format!(
            "{:.4},{:.4},{:.4},{:.4}\n",
            p.d1_mm, p.d2_mm, p.aspect_ratio, p.sphericity
        );
    }
    s
}
