//! `docs/validation.md`: every number of the seed beside sheardem's, from the committed runs.
use super::quantities::compute;
use super::seed::{rows, SeedRow, Verdict};
use super::{read_runs, RunData};
use crate::output::write_atomic;
use crate::Result;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// How the table came out.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Tally {
    /// Lines with a value within the tolerance or the range.
    pub reproduced: usize,
    /// Lines with a value outside it.
    pub not_reproduced: usize,
    /// The seed's rows no committed run applies to.
    pub not_run: usize,
    /// Lines whose run cannot give the number (the test ended early, no MS1, ...).
    pub not_computable: usize,
}

/// How one line of the table came out.
#[derive(Debug, Clone, Copy)]
enum Outcome {
    Reproduced = 0,
    NotReproduced = 1,
    NotComputable = 2,
}

/// One scenario's lines by [`Outcome`], from its full-size runs and from its quick twins
/// apart: the document's tally is their sum.
#[derive(Debug, Default, Clone, Copy)]
struct ScenarioLines {
    full: [usize; 3],
    quick: [usize; 3],
}

impl ScenarioLines {
    fn count(&mut self, run: &RunData, outcome: Outcome) {
        let counts = if run.is_quick() {
            &mut self.quick
        } else {
            &mut self.full
        };
        counts[outcome as usize] += 1;
    }

    fn all(&self, outcome: Outcome) -> usize {
        self.full[outcome as usize] + self.quick[outcome as usize]
    }
}

fn value(x: f64) -> String {
    if x.is_infinite() {
        "none in the test".into()
    } else if x.abs() >= 100.0 {
        format!("{x:.0}")
    } else {
        format!("{x:.3}")
    }
}

fn accepted(r: &SeedRow) -> String {
    let [lo, hi] = r.interval();
    match (r.seed, r.tolerance) {
        (Some(_), Some(t)) if r.range.is_none() => format!("+- {}", value(t)),
        _ => format!("{} to {}", value(lo), value(hi)),
    }
}

fn seed_cell(r: &SeedRow) -> String {
    let mut s = r.seed.map_or("-".to_string(), value);
    if let Some(l) = r.lab {
        let _ = write!(s, " (lab {})", value(l));
    }
    s
}

fn difference(r: &SeedRow, x: f64) -> String {
    match r.seed {
        Some(v) if x.is_finite() => format!("{:+.3}", x - v),
        _ => {
            let [lo, hi] = r.interval();
            if x < lo {
                format!("{} below", value(lo - x))
            } else if x > hi {
                format!("{} above", value(x - hi))
            } else {
                "inside".into()
            }
        }
    }
}

/// The table's lines for one of the seed's rows: one per applicable run, full size first.
/// A row no committed run applies to is counted in `not_run`; the others by scenario.
fn lines(
    r: &SeedRow,
    runs: &[RunData],
    not_run: &mut usize,
    by_scenario: &mut BTreeMap<String, ScenarioLines>,
    out: &mut String,
) {
    let mut applicable: Vec<&RunData> = runs
        .iter()
        .filter(|run| r.applies_to(run.full_size_scenario()))
        .collect();
    applicable.sort_by_key(|run| run.is_quick());
    let head = format!(
        "| {} | {} | {} | {} ",
        r.source,
        r.what,
        seed_cell(r),
        accepted(r)
    );
    if applicable.is_empty() {
        *not_run += 1;
        let _ = writeln!(out, "{head}| no committed run | | | not run |");
        return;
    }
    for run in applicable {
        let name = format!("`{}`", run.name);
        let counts = by_scenario
            .entry(run.full_size_scenario().to_string())
            .or_default();
        match compute(&r.quantity, run) {
            None => {
                counts.count(run, Outcome::NotComputable);
                let _ = writeln!(out, "{head}| {name} | - | | cannot be read from this run |");
            }
            Some(x) => {
                let verdict = match r.judge(x) {
                    Verdict::Reproduced => {
                        counts.count(run, Outcome::Reproduced);
                        "reproduced"
                    }
                    Verdict::NotReproduced => {
                        counts.count(run, Outcome::NotReproduced);
                        "**not reproduced**"
                    }
                };
                let _ = writeln!(
                    out,
                    "{head}| {name} | {} | {} | {verdict} |",
                    value(x),
                    difference(r, x)
                );
            }
        }
    }
}

/// The lines of each scenario the committed runs stand for, its full-size runs' apart from
/// its quick twins': where a scenario has no full-size run, its quick twin is all there is.
fn scenario_table(
    runs: &[RunData],
    by_scenario: &BTreeMap<String, ScenarioLines>,
    md: &mut String,
) {
    md.push_str(
        "## By scenario\n\nEach scenario the committed runs stand for, with its full-size runs \
         and its lines: reproduced / not reproduced / cannot be read from the run. A scenario \
         with no full-size run is judged on its quick twin alone.\n\n\
         | scenario | full-size runs | full size | quick twin |\n|---|---|---|---|\n",
    );
    let cell = |c: [usize; 3]| match c {
        [0, 0, 0] => "-".to_string(),
        [a, b, n] => format!("{a} / {b} / {n}"),
    };
    for (scenario, c) in by_scenario {
        let full: Vec<String> = runs
            .iter()
            .filter(|run| !run.is_quick() && run.full_size_scenario() == scenario)
            .map(|run| format!("`{}`", run.name))
            .collect();
        let full = if full.is_empty() {
            "**none**".to_string()
        } else {
            full.join(", ")
        };
        let _ = writeln!(
            md,
            "| {scenario} | {full} | {} | {} |",
            cell(c.full),
            cell(c.quick)
        );
    }
    md.push('\n');
}

/// Write the validation document for the runs under `results` to `out`; `notes` (markdown,
/// optional) explains the rows that are not reproduced and is appended.
pub fn write(results: &Path, out: &Path, notes: Option<&Path>) -> Result<Tally> {
    let runs = read_runs(results)?;
    let seed_rows = rows()?;
    let mut md = String::new();
    md.push_str("# Validation against the seed\n\n");
    let _ = writeln!(
        md,
        "Generated by `sheardem validate` from the runs committed under `{}`; do not edit by \
         hand. Each of the seed's numbers is put beside sheardem's from every committed run it \
         applies to, full-size runs first, then the quick twins (the same physics on a smaller \
         specimen, put beside the full-size row they twin). A number is judged against the \
         tolerance around the seed's value, or against the range a finding in words is read \
         as; the laboratory's value is shown where the seed gives one.\n",
        results.display()
    );
    md.push_str("## Runs\n\n| run | scenario | seed | date | machine | wall | command |\n");
    md.push_str("|---|---|---|---|---|---|---|\n");
    for run in &runs {
        let p = &run.provenance;
        let _ = writeln!(
            md,
            "| `{}` | {} | {} | {} | {} | {:.1} min | `{}` |",
            run.name,
            p.scenario,
            p.seed,
            p.date,
            p.machine,
            p.wall_s / 60.0,
            p.command
        );
    }
    if runs.is_empty() {
        md.push_str("| (none committed) | | | | | | |\n");
    }
    let mut table = String::new();
    let mut not_run = 0;
    let mut by_scenario = BTreeMap::new();
    for r in &seed_rows {
        lines(r, &runs, &mut not_run, &mut by_scenario, &mut table);
    }
    let sum = |o: Outcome| by_scenario.values().map(|c: &ScenarioLines| c.all(o)).sum();
    let tally = Tally {
        reproduced: sum(Outcome::Reproduced),
        not_reproduced: sum(Outcome::NotReproduced),
        not_computable: sum(Outcome::NotComputable),
        not_run,
    };
    let _ = writeln!(
        md,
        "\n## Summary\n\n{} of the seed's numbers: {} lines reproduced, {} not reproduced, {} \
         that the run cannot give, and {} numbers with no committed run.\n",
        seed_rows.len(),
        tally.reproduced,
        tally.not_reproduced,
        tally.not_computable,
        tally.not_run
    );
    scenario_table(&runs, &by_scenario, &mut md);
    md.push_str("## The seed's numbers\n\n");
    md.push_str(
        "| seed section | what | seed (lab) | accepted | run | sheardem | difference | verdict |\n",
    );
    md.push_str("|---|---|---|---|---|---|---|---|\n");
    md.push_str(&table);
    if let Some(n) = notes.filter(|n| n.exists()) {
        md.push_str("\n## Why\n\n");
        md.push_str(&std::fs::read_to_string(n)?);
    }
    write_atomic(out, md.as_bytes())?;
    Ok(tally)
}
