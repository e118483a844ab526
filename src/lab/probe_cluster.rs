//! A study's runs on a cluster: one round as a job array, and what one task makes.
use super::plan::Plan;
use super::probe::{Study, StudyRun, RUN_KEY, TASK_KEY};
use crate::error::{Context, Result};
use std::sync::atomic::Ordering;

impl Study {
    /// Make on the cluster the runs of `runs` not made before; a run whose task failed is
    /// recorded with its error, so that scoring it reports the error instead of running it.
    pub(super) fn on_cluster(
        &self,
        opts: &super::executor::SlurmOptions,
        runs: &[StudyRun],
    ) -> Result<()> {
        // the plan holds every run of the round, made or not, so that a driver started again
        // writes the same plan and finds the job it had submitted for it
        let mut planned: Vec<StudyRun> = Vec::new();
        for r in runs {
            if !planned.iter().any(|p| p.tag() == r.tag()) {
                planned.push(r.clone());
            }
        }
        let known = |r: &StudyRun| self.done.lock().unwrap().contains_key(&r.key());
        let mut any = false;
        for r in &planned {
            if known(r) {
                continue;
            }
            match self.finished(&r.key(), &r.tag()) {
                Some((dir, s)) => {
                    self.reused.fetch_add(1, Ordering::Relaxed);
                    self.record(r, dir, s);
                }
                None => any = true,
            }
        }
        if !any {
            return Ok(());
        }
        let source = self.source.clone().context(
            "the Slurm executor needs the study's scenario and measurement files (a study made by the command line has them)",
        )?;
        let plan = Plan::Study {
            source,
            runs: planned.clone(),
        };
        let finished = |i: usize| {
            let r = &planned[i];
            known(r)
                || std::fs::read_to_string(self.work.join(r.tag()).join(RUN_KEY)).ok()
                    == Some(self.run_key(&r.key()))
        };
        let outcome = super::slurm::run_round(opts, &plan, &self.work.join("slurm"), &finished)?;
        {
            let mut log = self.cluster.lock().unwrap();
            log.jobs.extend(&outcome.jobs);
            log.resubmitted_tasks += outcome.resubmitted;
        }
        for (r, error) in planned.iter().zip(outcome.errors) {
            if known(r) {
                continue;
            }
            let made = match (self.finished(&r.key(), &r.tag()), error) {
                (Some(s), _) => Ok(s),
                (None, Some(e)) => Err(e),
                (None, None) => Err(format!(
                    "the Slurm task of {} left no result and no error",
                    r.tag()
                )),
            };
            match made {
                Ok((dir, s)) => {
                    self.record(r, dir, s);
                }
                Err(e) => {
                    self.failed.lock().unwrap().insert(r.key(), e);
                }
            }
        }
        Ok(())
    }

    /// Make `run` as a cluster task does: checkpointing as it goes, and going on from the
    /// checkpoint an earlier attempt of the same task left.
    pub fn make_resumable(&self, run: &StudyRun) -> Result<()> {
        if self.finished(&run.key(), &run.tag()).is_some() {
            return Ok(());
        }
        // checkpoints another run left in this folder (an earlier study with other
        // parameters) are not this run's
        let dir = self.work.join(run.tag());
        let key = self.run_key(&run.key());
        let attempt = dir.join(TASK_KEY);
        if std::fs::read_to_string(&attempt).ok().as_deref() != Some(key.as_str()) {
            let _ = std::fs::remove_dir_all(dir.join("checkpoints"));
            std::fs::create_dir_all(&dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
            crate::output::write_atomic(&attempt, key.as_bytes())?;
        }
        let dir = self.make(run, true)?;
        crate::output::write_atomic(&dir.join(RUN_KEY), self.run_key(&run.key()).as_bytes())
    }
}
