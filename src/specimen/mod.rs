//! Specimens: which grains (radius, rolling resistance) and where they start.
//!
//! - [`SpecimenSpec`]: monodisperse or bidisperse spheres, or gravel from a TST table;
//! - [`tst`]: TST tables (d1, d2, aspect ratio, sphericity) to equivalent spheres (seed 4.2);
//! - [`placement`]: random non-overlapping placement at a fraction of the final radius.
pub mod placement;
pub mod tst;

use crate::error::{bail, Context, Result};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// One grain: radius and rolling-resistance coefficient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grain {
    /// Radius (m).
    pub radius: f64,
    /// Rolling-resistance coefficient from its shape (0 for spheres).
    pub mu_r: f64,
}

/// The most spheres a specimen may have (a 5-million-sphere run needs about 1 GB and days).
pub const MAX_SPHERES: usize = 5_000_000;

/// `[specimen]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecimenSpec {
    /// `monodisperse`, `bidisperse` or `tst`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Particle material name.
    pub material: String,
    /// Monodisperse: number of spheres.
    pub count: Option<usize>,
    /// Monodisperse: diameter (m).
    pub diameter_m: Option<f64>,
    /// Bidisperse: number of large spheres.
    pub large_count: Option<usize>,
    /// Bidisperse: number of small spheres.
    pub small_count: Option<usize>,
    /// Bidisperse: large diameter (m).
    pub large_diameter_m: Option<f64>,
    /// Bidisperse: small diameter (m).
    pub small_diameter_m: Option<f64>,
    /// TST: table path, relative to the scenario file.
    pub tst_table: Option<PathBuf>,
    /// TST: dry mass of the specimen the table describes (kg).
    pub tst_mass_kg: Option<f64>,
    /// TST: specific gravity of the solids.
    #[serde(default = "default_gs")]
    pub specific_gravity: f64,
    /// TST: spheres below this diameter are dropped (m); seed 3.7 mm.
    #[serde(default = "default_dmin")]
    pub min_diameter_m: f64,
    /// TST: mu_r = multiplier (1 - sphericity); seed 0.3.
    #[serde(default = "default_mult")]
    pub mu_r_multiplier: f64,
    /// Uniform rolling-resistance coefficient for every grain during shear (overrides the
    /// shape values of a TST specimen).
    pub mu_r: Option<f64>,
    /// TST: use only this many spheres, drawn at random from the table.
    pub sample: Option<usize>,
    /// TST: use spheres drawn at random from the table until their dry mass reaches this
    /// (kg), as a laboratory weighs its specimen: every packing seed then has the same solid
    /// volume to within one grain, and fits the same device (quick twins). A count
    /// (`sample`) draws volumes that differ by tens of per cent between seeds.
    pub sample_mass_kg: Option<f64>,
}

fn default_gs() -> f64 {
    2.65
}
fn default_dmin() -> f64 {
    0.0037
}
fn default_mult() -> f64 {
    0.3
}

impl SpecimenSpec {
    /// The grains, in a reproducible random order for `seed`.
    pub fn grains(&self, scenario_dir: &Path, seed: u64) -> Result<Vec<Grain>> {
        let pos = |k: &str, v: Option<f64>| -> Result<f64> {
            let v = v.with_context(|| {
                format!(
                    "specimen.{k} is required for specimen.type = \"{}\"",
                    self.kind
                )
            })?;
            if !(v > 0.0) || !v.is_finite() {
                bail!("specimen.{k} = {v} must be positive");
            }
            Ok(v)
        };
        let count = |k: &str, v: Option<usize>| -> Result<usize> {
            let n = v.with_context(|| {
                format!(
                    "specimen.{k} is required for specimen.type = \"{}\"",
                    self.kind
                )
            })?;
            if n > MAX_SPHERES {
                bail!("specimen.{k} = {n} exceeds the largest specimen sheardem builds ({MAX_SPHERES} spheres)");
            }
            Ok(n)
        };
        let mut grains = match self.kind.as_str() {
            "monodisperse" => {
                let d = pos("diameter_m", self.diameter_m)?;
                vec![
                    Grain {
                        radius: 0.5 * d,
                        mu_r: 0.0
                    };
                    count("count", self.count)?
                ]
            }
            "bidisperse" => {
                let (dl, ds) = (
                    pos("large_diameter_m", self.large_diameter_m)?,
                    pos("small_diameter_m", self.small_diameter_m)?,
                );
                let mut g = vec![
                    Grain {
                        radius: 0.5 * dl,
                        mu_r: 0.0
                    };
                    count("large_count", self.large_count)?
                ];
                g.extend(vec![
                    Grain {
                        radius: 0.5 * ds,
                        mu_r: 0.0
                    };
                    count("small_count", self.small_count)?
                ]);
                g
            }
            "tst" => {
                let rel = self
                    .tst_table
                    .as_ref()
                    .context("specimen.tst_table is required for specimen.type = \"tst\"")?;
                let path = scenario_dir.join(rel);
                let table = tst::read(&path)?;
                let mass = pos("tst_mass_kg", self.tst_mass_kg)?;
                let spheres = tst::equivalent_spheres(
                    &table,
                    mass,
                    self.specific_gravity,
                    self.min_diameter_m,
                    self.mu_r_multiplier,
                )
                .with_context(|| format!("{}", path.display()))?;
                spheres.grains
            }
            other => bail!(
                "specimen.type = \"{other}\" is unknown (expected monodisperse, bidisperse or tst)"
            ),
        };
        if grains.is_empty() {
            bail!("the specimen has no grains");
        }
        if let Some(m) = self.mu_r {
            if !(m >= 0.0) {
                bail!("specimen.mu_r = {m} must be >= 0");
            }
            grains.iter_mut().for_each(|g| g.mu_r = m);
        }
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        grains.shuffle(&mut rng);
        self.take_sample(&mut grains)?;
        Ok(grains)
    }

    /// Keep the first grains of the shuffled table: `sample_mass_kg` of them or `sample`
    /// spheres (a TST table's grains are more than one specimen).
    fn take_sample(&self, grains: &mut Vec<Grain>) -> Result<()> {
        if let Some(m) = self.sample_mass_kg {
            if self.sample.is_some() {
                bail!("specimen.sample and specimen.sample_mass_kg draw a specimen two ways; give one");
            }
            if self.kind != "tst" {
                bail!("specimen.sample_mass_kg needs specimen.type = \"tst\"");
            }
            let grain_kg = |g: &Grain| {
                4.0 / 3.0 * std::f64::consts::PI * g.radius.powi(3) * self.specific_gravity * 1e3
            };
            let total: f64 = grains.iter().map(grain_kg).sum();
            if !(m > 0.0) || m > total {
                bail!(
                    "specimen.sample_mass_kg = {m} must be positive and at most the table's {total:.4} kg of spheres"
                );
            }
            let mut sum = 0.0;
            let n = grains
                .iter()
                .position(|g| {
                    sum += grain_kg(g);
                    sum >= m
                })
                .map_or(grains.len(), |i| i + 1);
            grains.truncate(n);
        }
        if let Some(n) = self.sample {
            if n == 0 || n > grains.len() {
                bail!(
                    "specimen.sample = {n} must be between 1 and the {} spheres of the table",
                    grains.len()
                );
            }
            grains.truncate(n);
        }
        Ok(())
    }
}

/// Total solid volume of grains (m^3).
pub fn solid_volume(grains: &[Grain]) -> f64 {
    grains
        .iter()
        .map(|g| 4.0 / 3.0 * std::f64::consts::PI * g.radius.powi(3))
        .sum()
}
