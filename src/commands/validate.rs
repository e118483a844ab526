//! `sheardem validate`.
use crate::*;
use anyhow::{Context, Result};
use sheardem::validation::{collect::collect, doc, Provenance};

pub(crate) fn validate(args: ValidateArgs) -> Result<()> {
    if let Some(run) = &args.collect {
        let name = args.name.as_deref().context("--collect needs --name")?;
        let scenario = args
            .scenario
            .clone()
            .context("--collect needs --scenario")?;
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(run.join("summary.json"))
                .with_context(|| format!("{}: no summary.json", run.display()))?,
        )?;
        let seed = summary["seed"].as_u64().unwrap_or(0);
        let command = args
            .command
            .clone()
            .unwrap_or_else(|| format!("sheardem run scenarios/{scenario}.toml --seed {seed}"));
        let provenance = Provenance {
            scenario,
            seed,
            command,
            date: modified_date(&run.join("summary.json")),
            machine: args.machine.clone().unwrap_or_else(machine),
            wall_s: 0.0,
        };
        let dest = args.results.join(name);
        collect(run, &dest, provenance)?;
        println!("{}: collected from {}", dest.display(), run.display());
    }
    let tally = doc::write(&args.results, &args.out, Some(&args.notes))?;
    println!(
        "{}: {} reproduced, {} not reproduced, {} not computable, {} with no run",
        args.out.display(),
        tally.reproduced,
        tally.not_reproduced,
        tally.not_computable,
        tally.not_run
    );
    Ok(())
}

/// This machine in words: its CPU model and logical core count.
fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{cpu}, {cores} cores")
}

/// The UTC date a file was last written, YYYY-MM-DD.
fn modified_date(path: &std::path::Path) -> String {
    let secs = std::fs::metadata(path)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_secs() as i64);
    // days since 1970-01-01 to the civil date (H. Hinnant's algorithm)
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}")
}
