//! A study's record of its runs: each run made once (a second study asking for it at the
//! same time waits for the first), kept by what it ran, and taken from wherever an earlier
//! study left it in the same output directory.
use super::probe::{Scored, Study, StudyRun, RUN_KEY};
use super::synth::{read_log, RunLog};
use crate::error::Result;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::Arc;

impl Study {
    /// A run's channels from the record, or from a finished run of the same study in its
    /// sub-folder (a study run again into the same output directory), or made now by `make`
    /// and recorded; scored against the measurements. A run whose cluster task failed
    /// reports the task's error.
    pub(super) fn once(
        &self,
        run: &StudyRun,
        make: impl FnOnce() -> Result<PathBuf>,
    ) -> Result<Scored> {
        let key = run.key();
        if let Some(e) = self.failed.lock().unwrap().get(&key) {
            crate::bail!("{e}");
        }
        let gate = Arc::clone(self.making.lock().unwrap().entry(key.clone()).or_default());
        // a run that panicked leaves its gate poisoned, not its key: the next one makes it
        let making = gate.lock().unwrap_or_else(|e| e.into_inner());
        let samples = self.recorded_or_made(run, &key, make);
        drop(making);
        // the gate goes once the run is recorded: a study asking later finds it in the
        // record, one waiting now holds the gate it waits on. A run that failed keeps its
        // gate, so that a waiter and a later study do not make it again at once.
        let mut gates = self.making.lock().unwrap();
        if samples.is_ok() && gates.get(&key).is_some_and(|g| Arc::ptr_eq(g, &gate)) {
            gates.remove(&key);
        }
        drop(gates);
        Ok(self.scored(samples?))
    }

    /// The channels of `run` from the record, from a finished run in the output directory,
    /// or made now by `make` and recorded.
    fn recorded_or_made(
        &self,
        run: &StudyRun,
        key: &str,
        make: impl FnOnce() -> Result<PathBuf>,
    ) -> Result<RunLog> {
        let known = self.done.lock().unwrap().get(key).cloned();
        let samples = match known {
            Some(s) => s,
            None => {
                let (dir, s) = match self.finished(key, &run.tag()) {
                    Some(found) => {
                        self.reused.fetch_add(1, Ordering::Relaxed);
                        found
                    }
                    None => {
                        let dir = make()?;
                        let s = read_log(&dir)?;
                        crate::output::write_atomic(
                            &dir.join(RUN_KEY),
                            self.run_key(key).as_bytes(),
                        )?;
                        (dir, s)
                    }
                };
                self.record(run, dir, s.clone());
                s
            }
        };
        Ok(samples)
    }

    /// Keep the channels of `run`, made or found in folder `dir`.
    pub(super) fn record(&self, run: &StudyRun, dir: PathBuf, log: RunLog) {
        let key = run.key();
        self.made_in.lock().unwrap().insert(key.clone(), dir);
        self.done.lock().unwrap().insert(key, log);
    }

    /// The folder `run` was made in, once it was (it may be another study's that shares
    /// its runs with this one).
    pub fn made_in(&self, run: &StudyRun) -> Option<PathBuf> {
        self.made_in.lock().unwrap().get(&run.key()).cloned()
    }

    /// What identifies a run of this study: what it ran, the scenario as written, the
    /// model's packing seed, the build that makes it.
    pub(super) fn run_key(&self, key: &str) -> String {
        format!(
            "{key}\nseed {}\n{:?}\n{}\n",
            self.model_seed(),
            self.scenario,
            crate::build_id::build_id()
        )
    }

    /// The folder and channels of a run that finished with the same key: in sub-folder
    /// `tag`, or in any other sub-folder of the study's output directory (a calibration made
    /// into a diagnosis' directory takes the diagnosis' runs of what it would run again).
    pub(super) fn finished(&self, key: &str, tag: &str) -> Option<(PathBuf, RunLog)> {
        let want = self.run_key(key);
        let at = |dir: &Path| {
            let written = std::fs::read_to_string(dir.join(RUN_KEY)).ok()?;
            if written != want {
                return None;
            }
            read_log(dir).ok()
        };
        let own = self.work.join(tag);
        if let Some(s) = at(&own) {
            return Some((own, s));
        }
        let other = self.earlier_runs().get(&want)?.clone();
        at(&other).map(|s| (other, s))
    }

    /// The sub-folders of `work` that hold a finished run, by their `run.key`.
    fn earlier_runs(&self) -> &BTreeMap<String, PathBuf> {
        self.earlier.get_or_init(|| {
            let mut found = BTreeMap::new();
            for entry in std::fs::read_dir(&self.work)
                .into_iter()
                .flatten()
                .flatten()
            {
                let dir = entry.path();
                if let Ok(key) = std::fs::read_to_string(dir.join(RUN_KEY)) {
                    found.entry(key).or_insert(dir);
                }
            }
            found
        })
    }

    /// How many runs of this study were taken from an earlier one in its output directory.
    pub fn reused(&self) -> usize {
        self.reused.load(Ordering::Relaxed)
    }

    /// How many runs hold a gate: those being made now, and those that failed (a run
    /// recorded gives its gate back).
    pub fn gates_held(&self) -> usize {
        self.making.lock().unwrap().len()
    }
}
