//! One run of a study, made by a cluster task: the plan a round writes for its job array, and
//! what a task does with its index in it (`sheardem task PLAN --index I`).
//!
//! A task makes its run into the folder the plan names, as the driver would have made it on
//! its own pool, and checkpoints as it goes: a task submitted again after a cancellation or a
//! time limit goes on from its checkpoint. A run that fails writes its error to
//! [`TASK_ERROR`] in its folder, where the driver reads it.
use super::plan::StudyRun;
pub use super::plan::{Plan, StudySource, SweepRun, TASK_ERROR};
use super::probe::Study;
use crate::effects::Catalogue;
use crate::error::{bail, Context, Result};
use crate::protocol::progress::Progress;
use crate::scenario::{self, Scenario};
use std::path::Path;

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
