//! Measured data: CSV with `gamma_pct,tau_kpa,sigma_v_kpa` (required) and `time_s`, `cycle`,
//! `ru`, `k` (optional), rows in test order, blank lines and `#` comments allowed; an optional
//! sidecar `FILE.json` with the test's metadata, and optional ring displacements
//! `FILE.rings.csv` ([`super::rings`]). Bad rows are reported by line number.
use super::rings::{self, RingSample};
use crate::error::{bail, Context, Result};
use crate::table::Table;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One logged sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Time (s), if logged.
    pub time_s: Option<f64>,
    /// Cycle number (0 for monotonic).
    pub cycle: u32,
    /// Shear strain (%).
    pub gamma_pct: f64,
    /// Shear stress (kPa).
    pub tau_kpa: f64,
    /// Vertical effective stress (kPa).
    pub sigma_v_kpa: f64,
    /// Pore pressure ratio, if logged.
    pub ru: Option<f64>,
    /// Lateral stress ratio K = sigma'_r / sigma'_v (the rings' or walls' normal stress over
    /// the vertical), if logged.
    pub k: Option<f64>,
}

/// The sidecar's metadata.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metadata {
    /// `monotonic` or `cyclic`.
    pub test: Option<String>,
    /// sigma'_v0 (kPa).
    pub sigma_v0_kpa: Option<f64>,
    /// Void ratio after consolidation.
    pub void_ratio: Option<f64>,
    /// Cyclic stress ratio.
    pub csr: Option<f64>,
    /// Height after consolidation (m).
    pub height_m: Option<f64>,
}

/// A measured test.
#[derive(Debug, Clone)]
pub struct Measured {
    /// The samples in test order.
    pub samples: Vec<Sample>,
    /// Ring displacements at logged strains (empty when none were measured).
    pub rings: Vec<RingSample>,
    /// Metadata from the sidecar (empty when there is none).
    pub meta: Metadata,
}

impl Measured {
    /// Whether the test is cyclic (sidecar, else any cycle > 0 or strain reversal).
    pub fn is_cyclic(&self) -> bool {
        match self.meta.test.as_deref() {
            Some("cyclic") => true,
            Some(_) => false,
            None => self.samples.iter().any(|s| s.cycle > 0),
        }
    }
    /// sigma'_v0: the sidecar's, else the first sample's.
    pub fn sigma_v0(&self) -> f64 {
        self.meta
            .sigma_v0_kpa
            .unwrap_or(self.samples[0].sigma_v_kpa)
    }
    /// Whether every sample logs the lateral stress ratio K.
    pub fn has_k(&self) -> bool {
        self.samples.iter().all(|s| s.k.is_some())
    }
    /// r_u of a sample: logged, else from sigma'_v.
    pub fn ru(&self, s: &Sample) -> f64 {
        s.ru.unwrap_or((self.sigma_v0() - s.sigma_v_kpa) / self.sigma_v0())
    }
}

/// The sidecar path of a CSV: same stem, `.json`.
pub fn sidecar(csv: &Path) -> PathBuf {
    csv.with_extension("json")
}

/// Read a measured CSV (and its sidecar, if present).
pub fn read(path: &Path) -> Result<Measured> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read measured data {}", path.display()))?;
    let samples = parse(&text).with_context(|| format!("measured data {}", path.display()))?;
    let side = sidecar(path);
    let meta = if side.exists() {
        let t = std::fs::read_to_string(&side)
            .with_context(|| format!("cannot read {}", side.display()))?;
        serde_json::from_str(&t)
            .with_context(|| format!("{}: invalid sidecar JSON", side.display()))?
    } else {
        Metadata::default()
    };
    if let Some(t) = &meta.test {
        if t != "monotonic" && t != "cyclic" {
            bail!(
                "{}: test = \"{t}\" must be \"monotonic\" or \"cyclic\"",
                side.display()
            );
        }
    }
    let rings = rings::read_beside(path)?;
    let m = Measured {
        samples,
        rings,
        meta,
    };
    if m.is_cyclic() && !m.rings.is_empty() {
        bail!(
            "{}: ring displacements are compared on monotonic tests only (this one is cyclic)",
            rings::beside(path).display()
        );
    }
    if !m.is_cyclic() {
        for w in m.samples.windows(2) {
            if w[1].gamma_pct < w[0].gamma_pct - 1e-12 {
                bail!(
                    "{}: strain decreases from {} % to {} % in a monotonic test (rows must be in test order; \
                     mark a cyclic test with a `cycle` column or a sidecar `\"test\": \"cyclic\"`)",
                    path.display(),
                    w[0].gamma_pct,
                    w[1].gamma_pct
                );
            }
        }
    }
    Ok(m)
}

/// Parse measured CSV text.
pub fn parse(text: &str) -> Result<Vec<Sample>> {
    let Some(t) = Table::parse(text)? else {
        bail!("the file is empty (no header)");
    };
    let (gamma, tau, sigma) = (
        t.require("gamma_pct")?,
        t.require("tau_kpa")?,
        t.require("sigma_v_kpa")?,
    );
    let (time, cycle, ru, k) = (
        t.column("time_s"),
        t.column("cycle"),
        t.column("ru"),
        t.column("k"),
    );
    let mut out = Vec::new();
    for row in &t.rows {
        let cycle = match row.optional(cycle, "cycle")? {
            None => 0,
            Some(c) if c >= 0.0 && c.fract() == 0.0 => c as u32,
            Some(c) => bail!(
                "line {}: cycle = {c} must be a whole number >= 0",
                row.line_no
            ),
        };
        out.push(Sample {
            time_s: row.optional(time, "time_s")?,
            cycle,
            gamma_pct: row.number(gamma, "gamma_pct")?,
            tau_kpa: row.number(tau, "tau_kpa")?,
            sigma_v_kpa: row.number(sigma, "sigma_v_kpa")?,
            ru: row.optional(ru, "ru")?,
            k: row.optional(k, "k")?,
        });
    }
    if out.len() < 2 {
        bail!("at least two data rows are needed, found {}", out.len());
    }
    Ok(out)
}

/// Write samples and their sidecar, a `k` column where every sample has K, and the ring
/// displacements beside them where there are any.
pub fn write(path: &Path, samples: &[Sample], rings: &[RingSample], meta: &Metadata) -> Result<()> {
    let with_k = samples.iter().all(|x| x.k.is_some());
    let mut s = String::from("time_s,cycle,gamma_pct,tau_kpa,sigma_v_kpa,ru");
    s += if with_k { ",k\n" } else { "\n" };
    for x in samples {
        s += &format!(
            "{},{},{},{},{},{}",
            x.time_s.map_or(String::new(), |t| format!("{t:e}")),
            x.cycle,
            x.gamma_pct,
            x.tau_kpa,
            x.sigma_v_kpa,
            x.ru.map_or(String::new(), |r| format!("{r}"))
        );
        match x.k {
            Some(k) if with_k => s += &format!(",{k}\n"),
            _ => s += "\n",
        }
    }
    crate::output::write_atomic(path, s.as_bytes())?;
    crate::output::write_atomic(
        &sidecar(path),
        serde_json::to_string_pretty(meta)?.as_bytes(),
    )?;
    rings::write(&rings::beside(path), rings)
}
