//! Where a study's runs go: this machine's worker pool, or a Slurm cluster as job arrays.
//!
//! The runs of a study (diagnose, calibrate, sweep) are independent, so a round of them is
//! either spread over the local threads ([`super::pool::run_all`]) or submitted as one
//! `sbatch --array` job ([`super::slurm`]) whose tasks each make one run into the study's
//! directory. Both write the same files; the study scores what the runs wrote, so a study
//! gives the same numbers on either.
pub use crate::error::ExecutorError;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Where the runs of a study go.
#[derive(Debug, Clone, Default)]
pub enum Executor {
    /// This machine's worker pool (one run per thread).
    #[default]
    Local,
    /// A Slurm cluster: each round of runs is one job array.
    Slurm(SlurmOptions),
}

/// What a site needs in its `sbatch` lines, and how the driver waits.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmOptions {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--account`.
    pub account: Option<String>,
    /// `--time` of each task (Slurm's formats, e.g. `02:00:00`).
    pub time_limit: Option<String>,
    /// `--cpus-per-task`; each task's run uses this many threads.
    pub cpus_per_task: usize,
    /// At most this many tasks of an array run at once (`--array=...%N`).
    pub max_running: Option<usize>,
    /// Further lines for the batch script, each written as it is given (e.g.
    /// `#SBATCH --qos=short` or `module load gcc`).
    pub extra_lines: Vec<String>,
    /// How often a task that ended without a result (cancelled, timed out, its node lost) is
    /// submitted again; a run that failed with an error of its own is not.
    pub retries: usize,
    /// The program each task runs (default: this executable). A program built on the
    /// library with effects of its own calls [`super::task::run_task`] with its catalogue.
    pub program: PathBuf,
    /// How often the driver asks Slurm whether a round is done.
    pub poll: Duration,
    /// No progress line while the driver waits.
    pub quiet: bool,
}

impl Default for SlurmOptions {
    fn default() -> Self {
        Self {
            partition: None,
            account: None,
            time_limit: None,
            cpus_per_task: 1,
            max_running: None,
            extra_lines: Vec::new(),
            retries: 2,
            program: std::env::current_exe().unwrap_or_else(|_| PathBuf::from("sheardem")),
            poll: Duration::from_secs(2),
            quiet: false,
        }
    }
}

/// The `[cluster]` table of a cluster configuration file: every key optional, a flag on the
/// command line wins over the file.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClusterTable {
    /// `local` or `slurm`.
    pub executor: Option<String>,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--account`.
    pub account: Option<String>,
    /// `--time` of each task.
    pub time_limit: Option<String>,
    /// `--cpus-per-task`.
    pub cpus_per_task: Option<usize>,
    /// The array's `%N`.
    pub max_running: Option<usize>,
    /// Lines added to the batch script.
    pub sbatch_lines: Option<Vec<String>>,
    /// Resubmissions of a task that ended without a result.
    pub retries: Option<usize>,
    /// The program each task runs.
    pub program: Option<PathBuf>,
    /// Seconds between the driver's questions to Slurm.
    pub poll_s: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ClusterFile {
    cluster: ClusterTable,
}

impl ClusterTable {
    /// Read the `[cluster]` table of `path`.
    pub fn load(path: &Path) -> Result<Self, ExecutorError> {
        let text = std::fs::read_to_string(path).map_err(|source| ExecutorError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let f: ClusterFile = toml::from_str(&text).map_err(|e| ExecutorError::Invalid {
            path: path.to_path_buf(),
            message: e.message().to_string(),
        })?;
        Ok(f.cluster)
    }

    /// `over`'s keys where it has them, this table's elsewhere.
    pub fn overridden_by(self, over: ClusterTable) -> ClusterTable {
        ClusterTable {
            executor: over.executor.or(self.executor),
            partition: over.partition.or(self.partition),
            account: over.account.or(self.account),
            time_limit: over.time_limit.or(self.time_limit),
            cpus_per_task: over.cpus_per_task.or(self.cpus_per_task),
            max_running: over.max_running.or(self.max_running),
            sbatch_lines: match over.sbatch_lines {
                Some(l) if !l.is_empty() => Some(l),
                _ => self.sbatch_lines,
            },
            retries: over.retries.or(self.retries),
            program: over.program.or(self.program),
            poll_s: over.poll_s.or(self.poll_s),
        }
    }

    /// The executor these settings name (local when none is named), checked.
    pub fn executor(self) -> Result<Executor, ExecutorError> {
        let name = self.executor.as_deref().unwrap_or("local");
        match name {
            "local" => return Ok(Executor::Local),
            "slurm" => {}
            other => {
                return Err(ExecutorError::Setting(format!(
                    "executor `{other}`: expected `local` or `slurm`"
                )))
            }
        }
        let mut o = SlurmOptions::default();
        if let Some(c) = self.cpus_per_task {
            if c == 0 {
                return Err(ExecutorError::Setting(
                    "cpus_per_task must be at least 1".into(),
                ));
            }
            o.cpus_per_task = c;
        }
        if let Some(m) = self.max_running {
            if m == 0 {
                return Err(ExecutorError::Setting(
                    "max_running must be at least 1".into(),
                ));
            }
            o.max_running = Some(m);
        }
        if let Some(p) = self.poll_s {
            if !(p.is_finite() && p > 0.0 && p <= 600.0) {
                return Err(ExecutorError::Setting(format!(
                    "poll_s = {p}: expected a number of seconds in (0, 600]"
                )));
            }
            o.poll = Duration::from_secs_f64(p);
        }
        for (key, value) in [("partition", &self.partition), ("account", &self.account)] {
            if let Some(v) = value {
                if v.is_empty() || v.chars().any(|c| c.is_whitespace()) {
                    return Err(ExecutorError::Setting(format!(
                        "{key} `{v}`: expected one word"
                    )));
                }
            }
        }
        if let Some(t) = &self.time_limit {
            if t.is_empty()
                || !t
                    .chars()
                    .all(|c| c.is_ascii_digit() || c == ':' || c == '-')
            {
                return Err(ExecutorError::Setting(format!(
                    "time_limit `{t}`: expected Slurm's time format, e.g. 90, 02:00:00 or 1-12:00:00"
                )));
            }
        }
        for l in self.sbatch_lines.iter().flatten() {
            if l.contains('\n') {
                return Err(ExecutorError::Setting(format!(
                    "sbatch line `{l}`: one line each"
                )));
            }
        }
        o.partition = self.partition;
        o.account = self.account;
        o.time_limit = self.time_limit;
        o.extra_lines = self.sbatch_lines.unwrap_or_default();
        if let Some(r) = self.retries {
            o.retries = r;
        }
        if let Some(p) = self.program {
            o.program = p;
        }
        Ok(Executor::Slurm(o))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_win_over_the_file_and_bad_settings_are_named() {
        let file = ClusterTable {
            executor: Some("slurm".into()),
            partition: Some("long".into()),
            max_running: Some(40),
            ..Default::default()
        };
        let flags = ClusterTable {
            partition: Some("short".into()),
            cpus_per_task: Some(2),
            ..Default::default()
        };
        let Executor::Slurm(o) = file.clone().overridden_by(flags).executor().unwrap() else {
            panic!("slurm was named");
        };
        assert_eq!(o.partition.as_deref(), Some("short"));
        assert_eq!((o.cpus_per_task, o.max_running), (2, Some(40)));
        let bad = ClusterTable {
            time_limit: Some("two hours".into()),
            ..file
        };
        let e = bad.executor().unwrap_err().to_string();
        assert!(e.contains("time_limit `two hours`"), "{e}");
        let none = ClusterTable::default().executor().unwrap();
        assert!(matches!(none, Executor::Local));
    }
}
