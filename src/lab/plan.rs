//! What a study or a sweep asks its executor to run: the plan of one job array (written as
//! JSON beside the runs, read back by each task) and the runs in it.
use crate::error::{Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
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

/// One run a study makes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "run", rename_all = "snake_case")]
pub enum StudyRun {
    /// The scenario as it is, on the model's packing, in sub-folder `tag`.
    AsIs {
        /// Sub-folder.
        tag: String,
    },
    /// The scenario as it is, prepared from another packing seed, in `packing-SEED`.
    Packing {
        /// Packing seed.
        seed: u64,
    },
    /// One more effect at these parameters, in sub-folder `tag`.
    Probe {
        /// Effect name.
        effect: String,
        /// Its parameters.
        params: BTreeMap<String, f64>,
        /// Sub-folder.
        tag: String,
        /// The packing seed (absent: the model's packing): one member of an ensemble.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        seed: Option<u64>,
    },
}

impl StudyRun {
    /// The run's sub-folder in the study's output directory.
    pub fn tag(&self) -> String {
        match self {
            StudyRun::AsIs { tag } | StudyRun::Probe { tag, .. } => tag.clone(),
            StudyRun::Packing { seed } => format!("packing-{seed}"),
        }
    }

    /// The packing seed the run is made on (`None`: the model's).
    pub fn packing(&self) -> Option<u64> {
        match self {
            StudyRun::AsIs { .. } => None,
            StudyRun::Packing { seed } => Some(*seed),
            StudyRun::Probe { seed, .. } => *seed,
        }
    }

    /// What the run is, whatever its folder: runs with the same key give the same channels.
    pub(crate) fn key(&self) -> String {
        match self {
            StudyRun::AsIs { .. } => {
                format!("{:?} {:?}", None::<&str>, BTreeMap::<String, f64>::new())
            }
            StudyRun::Packing { seed } => format!("packing {seed}"),
            StudyRun::Probe {
                effect,
                params,
                seed: None,
                ..
            } => format!("{:?} {params:?}", Some(effect.as_str())),
            StudyRun::Probe {
                effect,
                params,
                seed: Some(seed),
                ..
            } => format!("{:?} {params:?} packing {seed}", Some(effect.as_str())),
        }
    }
}
