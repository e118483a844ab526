//! A round of a study's runs as one Slurm job array: write the plan, `sbatch --array` a
//! batch script whose tasks run `PROGRAM task PLAN --index $SLURM_ARRAY_TASK_ID`, wait until
//! `squeue` no longer lists the job, and see which runs left their result. A task that ended
//! without a result and without an error of its own (cancelled, past its time limit, its node
//! lost) is submitted again, up to [`SlurmOptions::retries`] times, and goes on from its
//! checkpoint; a run that failed keeps its error.
//!
//! Everything a round needs is in files under the study's `slurm/` folder, named after the
//! plan's contents: a driver killed and started again finds the job it had submitted (still
//! queued or running, it waits for it instead of submitting again) and the runs it finished.
use super::executor::SlurmOptions;
use super::plan::{Plan, TASK_ERROR};
use crate::error::{bail, Context, Result};
use crate::protocol::progress::Progress;
use std::path::{Path, PathBuf};
use std::process::Command;

/// What a round came to: per run, `None` when it left its result, else why not.
#[derive(Debug, Clone, Default)]
pub struct RoundOutcome {
    /// Per run of the plan, in its order.
    pub errors: Vec<Option<String>>,
    /// Tasks submitted again after ending without a result.
    pub resubmitted: usize,
    /// Job ids submitted (or found still running from an earlier driver).
    pub jobs: Vec<u64>,
}

/// Run the runs of `plan` that `done` does not already find finished, as job arrays under
/// `dir` (the study's `slurm/` folder).
pub fn run_round(
    opts: &SlurmOptions,
    plan: &Plan,
    dir: &Path,
    done: &dyn Fn(usize) -> bool,
) -> Result<RoundOutcome> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let text = serde_json::to_string_pretty(plan)?;
    let name = format!("round-{:016x}", fnv1a(text.as_bytes()));
    let plan_path = dir.join(format!("{name}.plan.json"));
    if std::fs::read_to_string(&plan_path).ok().as_deref() != Some(text.as_str()) {
        crate::output::write_atomic(&plan_path, text.as_bytes())?;
    }
    let job_file = dir.join(format!("{name}.job"));
    let mut outcome = RoundOutcome {
        errors: vec![None; plan.len()],
        ..Default::default()
    };
    let mut progress = Progress::new(opts.quiet);
    // a job an earlier driver submitted for this plan and Slurm still runs: wait for it
    if let Some(job) = std::fs::read_to_string(&job_file)
        .ok()
        .and_then(|t| t.trim().parse::<u64>().ok())
        .filter(|j| matches!(queued(*j), Ok(true)))
    {
        outcome.jobs.push(job);
        wait(opts, job, plan, done, &mut progress)?;
    }
    let mut todo: Vec<usize> = (0..plan.len()).filter(|&i| !done(i)).collect();
    let mut attempt = 0;
    while !todo.is_empty() {
        let job = submit(opts, &plan_path, &name, dir, &todo)?;
        crate::output::write_atomic(&job_file, format!("{job}\n").as_bytes())?;
        outcome.jobs.push(job);
        wait(opts, job, plan, done, &mut progress)?;
        let mut again = Vec::new();
        for &i in &todo {
            if done(i) {
                continue;
            }
            let run_dir = plan.run_dir(i);
            match std::fs::read_to_string(run_dir.join(TASK_ERROR)) {
                Ok(e) => outcome.errors[i] = Some(e.trim().to_string()),
                Err(_) => {
                    let log = dir.join(format!("{name}-{i}.out"));
                    outcome.errors[i] = Some(format!(
                        "the Slurm task ended without a result {} time(s) (cancelled, past its time limit or its node lost); its log {} ends: {}",
                        attempt + 1,
                        log.display(),
                        tail(&log)
                    ));
                    again.push(i);
                }
            }
        }
        if attempt >= opts.retries || again.is_empty() {
            break;
        }
        outcome.resubmitted += again.len();
        attempt += 1;
        todo = again;
    }
    progress.finish_line();
    Ok(outcome)
}

/// The batch script of a round: the site's lines, then the task.
fn script(opts: &SlurmOptions, plan: &Path, name: &str, dir: &Path, array: &str) -> String {
    let mut s = String::from("#!/bin/sh\n");
    s += &format!("#SBATCH --job-name=sheardem-{name}\n");
    s += &format!("#SBATCH --array={array}\n");
    s += &format!("#SBATCH --cpus-per-task={}\n", opts.cpus_per_task);
    s += "#SBATCH --ntasks=1\n#SBATCH --open-mode=append\n";
    s += &format!(
        "#SBATCH --output={}\n",
        dir.join(format!("{name}-%a.out")).display()
    );
    if let Some(p) = &opts.partition {
        s += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(a) = &opts.account {
        s += &format!("#SBATCH --account={a}\n");
    }
    if let Some(t) = &opts.time_limit {
        s += &format!("#SBATCH --time={t}\n");
    }
    for l in &opts.extra_lines {
        s += l;
        s += "\n";
    }
    s += &format!(
        "exec {} task {} --index \"$SLURM_ARRAY_TASK_ID\" --threads {}\n",
        quote(&opts.program.display().to_string()),
        quote(&plan.display().to_string()),
        opts.cpus_per_task
    );
    s
}

/// `sbatch` the tasks `indices` of the plan; returns the job id.
fn submit(
    opts: &SlurmOptions,
    plan: &Path,
    name: &str,
    dir: &Path,
    indices: &[usize],
) -> Result<u64> {
    let mut array = ranges(indices);
    if let Some(m) = opts.max_running {
        array += &format!("%{m}");
    }
    let path: PathBuf = dir.join(format!("{name}.sbatch"));
    crate::output::write_atomic(&path, script(opts, plan, name, dir, &array).as_bytes())?;
    let out = Command::new("sbatch")
        .arg("--parsable")
        .arg(&path)
        .output()
        .context("cannot run sbatch (is Slurm installed and on PATH?)")?;
    if !out.status.success() {
        bail!(
            "sbatch {} failed: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text.trim().split(';').next().unwrap_or("");
    id.parse()
        .with_context(|| format!("sbatch answered `{}`, not a job id", text.trim()))
}

/// Whether Slurm still lists job `job` (any of its tasks pending or running).
fn queued(job: u64) -> Result<bool> {
    let out = Command::new("squeue")
        .args(["-h", "-o", "%i", "-j", &job.to_string()])
        .output()
        .context("cannot run squeue (is Slurm installed and on PATH?)")?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        // a job Slurm has forgotten
        if err.contains("Invalid job id") {
            return Ok(false);
        }
        bail!("squeue -j {job} failed: {}", err.trim());
    }
    Ok(!String::from_utf8_lossy(&out.stdout).trim().is_empty())
}

/// Wait until Slurm no longer lists `job`, showing on a terminal how many runs are done.
fn wait(
    opts: &SlurmOptions,
    job: u64,
    plan: &Plan,
    done: &dyn Fn(usize) -> bool,
    progress: &mut Progress,
) -> Result<()> {
    loop {
        let finished = (0..plan.len()).filter(|&i| done(i)).count();
        progress.status(&format!(
            "slurm job {job}: {finished} of {} runs done",
            plan.len()
        ));
        if !queued(job)? {
            return Ok(());
        }
        std::thread::sleep(opts.poll);
    }
}

/// `0-3,7,9-10`: Slurm's array syntax for sorted indices.
fn ranges(indices: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut k = 0;
    while k < indices.len() {
        let start = indices[k];
        let mut end = start;
        while k + 1 < indices.len() && indices[k + 1] == end + 1 {
            k += 1;
            end = indices[k];
        }
        parts.push(if end > start {
            format!("{start}-{end}")
        } else {
            start.to_string()
        });
        k += 1;
    }
    parts.join(",")
}

/// The last lines of a task's log, on one line.
fn tail(log: &Path) -> String {
    let text = std::fs::read_to_string(log).unwrap_or_default();
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let start = lines.len().saturating_sub(3);
    let t = lines[start..].join(" | ");
    if t.is_empty() {
        "(empty)".into()
    } else {
        t
    }
}

/// A path for the shell.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// FNV-1a, 64 bits: a stable name for a plan's contents.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_indices_are_written_as_ranges() {
        assert_eq!(ranges(&[0, 1, 2, 3, 7, 9, 10]), "0-3,7,9-10");
        assert_eq!(ranges(&[5]), "5");
    }

    #[test]
    fn the_batch_script_carries_the_site_options() {
        let opts = SlurmOptions {
            partition: Some("short".into()),
            account: Some("geo".into()),
            time_limit: Some("01:00:00".into()),
            cpus_per_task: 2,
            extra_lines: vec!["#SBATCH --qos=low".into()],
            program: PathBuf::from("/opt/sheardem"),
            ..Default::default()
        };
        let s = script(
            &opts,
            Path::new("/w/p.json"),
            "round-1",
            Path::new("/w"),
            "0-3%2",
        );
        for want in [
            "#SBATCH --array=0-3%2",
            "#SBATCH --cpus-per-task=2",
            "#SBATCH --partition=short",
            "#SBATCH --account=geo",
            "#SBATCH --time=01:00:00",
            "#SBATCH --qos=low",
            "exec '/opt/sheardem' task '/w/p.json' --index \"$SLURM_ARRAY_TASK_ID\" --threads 2",
        ] {
            assert!(s.contains(want), "{want} missing from\n{s}");
        }
    }
}
