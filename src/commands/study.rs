//! Studies of many runs: where their runs go (`--executor`), `sheardem sweep`, and the
//! hidden `sheardem task` that a Slurm array task runs.
use crate::*;
use anyhow::{bail, Result};
use sheardem::lab::executor::{ClusterTable, Executor};
use sheardem::lab::sweep::{self, SweepSpec};

/// The executor the flags and the `--cluster-config` file name.
pub(crate) fn executor(c: &Cluster, quiet: bool) -> Result<Executor> {
    let file = match &c.cluster_config {
        Some(p) => ClusterTable::load(p)?,
        None => ClusterTable::default(),
    };
    let flags = ClusterTable {
        executor: c.executor.clone(),
        partition: c.partition.clone(),
        account: c.account.clone(),
        time_limit: c.time_limit.clone(),
        cpus_per_task: c.cpus_per_task,
        max_running: c.max_running,
        sbatch_lines: Some(c.sbatch_lines.clone()),
        retries: c.retries,
        program: None,
        poll_s: None,
    };
    let mut e = file.overridden_by(flags).executor()?;
    if let Executor::Slurm(o) = &mut e {
        o.quiet = quiet;
    }
    Ok(e)
}

pub(crate) fn sweep(args: SweepArgs) -> Result<()> {
    let SweepArgs {
        model: Model {
            scenario: path,
            set,
        },
        vary,
        seeds,
        out,
        threads: _,
        resume,
        cluster,
        voice: Voice { json, quiet },
    } = args;
    let vary = vary
        .iter()
        .map(|v| sweep::parse_vary(v))
        .collect::<sheardem::Result<Vec<_>>>()?;
    if vary.is_empty() && seeds.is_none() {
        bail!("a sweep needs --vary KEY=V1,V2,... or --seeds N");
    }
    let seeds = match seeds {
        Some(0) => bail!("--seeds must be at least 1"),
        Some(n) => (1..=n).collect(),
        None => match sheardem::scenario::load(&path, &set)? {
            sheardem::scenario::Scenario::Shear(s) => vec![s.seed],
            _ => bail!("{}: a sweep needs a simple_shear scenario", path.display()),
        },
    };
    let dir = out.unwrap_or_else(|| {
        let mut d = super::run::default_out(&path);
        d.set_file_name(format!(
            "{}-sweep",
            d.file_name().unwrap_or_default().to_string_lossy()
        ));
        d
    });
    if resume && !dir.is_dir() {
        bail!(
            "--resume: {} does not exist; run the sweep without --resume first",
            dir.display()
        );
    }
    let spec = SweepSpec {
        scenario: path.clone(),
        set,
        vary,
        seeds,
        out: dir.clone(),
    };
    let points = spec.points()?;
    let executor = executor(&cluster, quiet || json)?;
    std::fs::create_dir_all(&dir)?;
    let outcome = sweep::run(&points, &executor, &sheardem::effects::builtin())?;
    let csv = sweep::write_csv(&dir, &spec, &points, &outcome)?;
    sheardem::report::write(&dir, None)?;
    let failed: Vec<String> = points
        .iter()
        .zip(&outcome.results)
        .filter_map(|(p, r)| {
            r.as_ref()
                .err()
                .map(|e| format!("{}: {e}", p.run.out.display()))
        })
        .collect();
    if json {
        let v = serde_json::json!({
            "sweep": csv,
            "report": dir.join("report.html"),
            "runs": points.len(),
            "failed": failed,
            "reused": outcome.reused,
            "resubmitted_tasks": outcome.resubmitted,
        });
        println!("{v}");
    } else {
        println!(
            "{}: {} runs ({} reused, {} failed{}); {} and {}",
            path.display(),
            points.len(),
            outcome.reused,
            failed.len(),
            if outcome.resubmitted > 0 {
                format!(", {} tasks submitted again", outcome.resubmitted)
            } else {
                String::new()
            },
            csv.display(),
            dir.join("report.html").display()
        );
        for f in &failed {
            println!("  failed: {f}");
        }
    }
    if !failed.is_empty() && failed.len() == points.len() {
        bail!("every run of the sweep failed");
    }
    Ok(())
}

pub(crate) fn task(args: TaskArgs) -> Result<()> {
    Ok(sheardem::lab::task::run_task(
        &args.plan,
        args.index,
        sheardem::effects::builtin(),
    )?)
}
