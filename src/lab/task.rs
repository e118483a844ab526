//! One run of a study, made by a cluster task: the plan a round writes for its job array, and
//! what a task does with its index in it (`sheardem task PLAN --index I`).
//!
//! A task makes its run into the folder the plan names, as the driver would have made it on
//! its own pool, and checkpoints as it goes: a task submitted again after a cancellation or a
//! time limit goes on from its checkpoint. A run that fails writes its error to
//! [`TASK_ERROR`] in its folder, where the driver reads it.
use super::probe::{Study, StudyRun};
use crate::effects::Catalogue;
use crate::protocol::progress::Progress;
use crate::scenario::{self, Scenario};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The file in a run's folder that holds the error of a task whose run failed.
pub const TASK_ERROR: &str = "task-error.txt";

/// Where a study's model comes from: what a task needs to rebuild it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudySource {
    /// The scenario file.
    pub scenario: PathBuf,
    /// Its `--set` overrides.
    pub set: Vec<String>,
    /// The measured-data CSV.
    pub measured: PathBuf,
    /// The study's output directory (its consolidated specimen is in it).
    pub work: PathBuf,
    /// The model's packing seed override.
    pub seed: Option<u64>,
}

impl StudySource {
    /// The source with every path absolute, so that tasks started elsewhere find the files.
    pub fn absolute(mut self) -> Result<Self> {
        for p in [&mut self.scenario, &mut self.measured, &mut self.work] {
            *p = std::path::absolute(&*p)
                .with_context(|| format!("cannot make {} absolute", p.display()))?;
        }
        Ok(self)
    }
}

/// One run of a sweep: the scenario with its overrides, on one packing seed, into `out`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRun {
    /// The scenario file.
    pub scenario: PathBuf,
    /// The sweep's base overrides and this run's values.
    pub set: Vec<String>,
    /// Packing seed.
    pub seed: u64,
    /// The run's folder.
    pub out: PathBuf,
}

/// What one job array's tasks run, by index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Plan {
    /// Runs of a diagnose or calibrate study.
    Study {
        /// The model.
        source: StudySource,
        /// The runs.
        runs: Vec<StudyRun>,
    },
    /// Runs of a sweep.
    Sweep {
        /// The runs.
        runs: Vec<SweepRun>,
    },
}

impl Plan {
    /// How many tasks.
    pub fn len(&self) -> usize {
        match self {
            Plan::Study { runs, .. } => runs.len(),
            Plan::Sweep { runs } => runs.len(),
        }
    }

    /// Whether there is nothing to run.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The folder run `i` writes into.
    pub fn run_dir(&self, i: usize) -> PathBuf {
        match self {
            Plan::Study { source, runs } => source.work.join(runs[i].tag()),
            Plan::Sweep { runs } => runs[i].out.clone(),
        }
    }

    /// Read a plan file.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the task plan {}", path.display()))?;
        serde_json::from_str(&text)
            .with_context(|| format!("{} is not a sheardem task plan", path.display()))
    }
}

/// Make run `index` of the plan in `plan_path` with `catalogue`; on failure the error is
/// also written to the run's [`TASK_ERROR`], for the driver.
pub fn run_task(plan_path: &Path, index: usize, catalogue: Catalogue) -> Result<()> {
    let plan = Plan::read(plan_path)?;
    if index >= plan.len() {
        bail!(
            "--index {index}: the plan {} has {} runs",
            plan_path.display(),
            plan.len()
        );
    }
    let dir = plan.run_dir(index);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let _ = std::fs::remove_file(dir.join(TASK_ERROR));
    let made = match &plan {
        Plan::Study { source, runs } => study_run(source, &runs[index], catalogue),
        Plan::Sweep { runs } => sweep_run(&runs[index], &catalogue),
    };
    if let Err(e) = &made {
        crate::output::write_atomic(&dir.join(TASK_ERROR), format!("{e:#}\n").as_bytes())?;
    }
    made
}

fn study_run(source: &StudySource, run: &StudyRun, catalogue: Catalogue) -> Result<()> {
    let Scenario::Shear(s) = scenario::load(&source.scenario, &source.set)? else {
        bail!("{}: not a simple_shear scenario", source.scenario.display());
    };
    let measured = super::measured::read(&source.measured)?;
    let dir = source.scenario.parent().unwrap_or(Path::new("."));
    let study = Study::from_saved(*s, dir, measured, &source.work, source.seed, catalogue)?;
    study.make_resumable(run)
}

fn sweep_run(run: &SweepRun, catalogue: &Catalogue) -> Result<()> {
    super::sweep::make_run(run, catalogue, &mut Progress::silent()).map(|_| ())
}
