//! Validation against the seed: sheardem's numbers beside the seed's, from runs committed to
//! the repository.
//!
//! - [`seed`]: the seed's numbers (`seed.toml`, compiled in), each with the scenarios it
//!   applies to and a tolerance or a range;
//! - [`quantities`]: what sheardem computes from a run's outputs for each row;
//! - [`collect`]: a run's outputs thinned to a few hundred rows and its provenance
//!   (`run.json`), small enough to commit under `validation/runs/NAME/`;
//! - [`doc`]: `docs/validation.md`, every row with its value, sheardem's, the difference and a
//!   verdict, full-size runs and quick twins side by side.

pub mod collect;
pub mod doc;
pub mod quantities;
pub mod seed;

use crate::error::{Context, Result};
use crate::report::Table;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Where a committed run came from (`run.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Provenance {
    /// The scenario, as its path under `scenarios/` without `.toml` (e.g. `steel/A-1`).
    pub scenario: String,
    /// Packing seed.
    pub seed: u64,
    /// The command that made the run.
    pub command: String,
    /// When it ended (UTC, as the user gives it).
    pub date: String,
    /// The machine, in words.
    pub machine: String,
    /// Wall time of the run (s), from its summary.
    pub wall_s: f64,
}

/// A committed run, read back.
pub struct RunData {
    /// Its folder name under the results folder.
    pub name: String,
    /// Its provenance.
    pub provenance: Provenance,
    /// Its summary.json.
    pub summary: serde_json::Value,
    /// shear.csv, thinned.
    pub shear: Table,
    /// rings.csv at the seed's strain levels.
    pub rings: Table,
    /// The rows of MS1 (the central measurement sphere) from ms.csv, thinned; empty without
    /// measurement spheres.
    pub ms1: Table,
}

impl RunData {
    /// Read the committed run in `dir`.
    pub fn read(dir: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(dir.join("run.json"))
            .with_context(|| format!("{}: run.json", dir.display()))?;
        let provenance: Provenance =
            serde_json::from_str(&text).with_context(|| format!("{}/run.json", dir.display()))?;
        let summary_text = std::fs::read_to_string(dir.join("summary.json"))
            .with_context(|| format!("{}: summary.json", dir.display()))?;
        let optional = |file: &str| -> Result<Table> {
            let p = dir.join(file);
            if p.exists() {
                Table::read(&p)
            } else {
                Ok(Table::default())
            }
        };
        Ok(Self {
            name: dir
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            provenance,
            summary: serde_json::from_str(&summary_text)
                .with_context(|| format!("{}/summary.json", dir.display()))?,
            shear: Table::read(&dir.join("shear.csv"))?,
            rings: optional("rings.csv")?,
            ms1: optional("ms1.csv")?,
        })
    }

    /// Whether the run is a quick twin (its scenario under `quick/`).
    pub fn is_quick(&self) -> bool {
        self.provenance.scenario.starts_with("quick/")
    }

    /// The full-size scenario it stands for: its own, or the one its quick twin twins.
    pub fn full_size_scenario(&self) -> &str {
        let s = &self.provenance.scenario;
        s.strip_prefix("quick/").unwrap_or(s)
    }
}

/// Every committed run under `results`, in name order.
pub fn read_runs(results: &Path) -> Result<Vec<RunData>> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(results)
        .with_context(|| format!("cannot read the results folder {}", results.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("run.json").exists())
        .collect();
    dirs.sort();
    dirs.iter().map(|d| RunData::read(d)).collect()
}
