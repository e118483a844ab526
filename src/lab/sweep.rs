//! A sweep: one scenario run over the cartesian product of values of some of its keys and of
//! packing seeds, each run in its own folder, on this machine or on a cluster, and
//! `sweep.csv` with one row a run (the varied keys, the seed, then the summary's numbers).
//! The seed's own study of the variants A-1..D-4 is such a sweep.
//!
//! A run's folder holds `sweep.key`, what the run is; a sweep run again into the same
//! directory reuses every run whose key matches and that finished.
use super::compare::at;
use super::executor::Executor;
use super::plan::{Plan, SweepRun};
use crate::effects::Catalogue;
use crate::error::{bail, Context, Result};
use crate::protocol::progress::Progress;
use crate::protocol::shear_test;
use crate::scenario::{self, Scenario};
use std::path::{Path, PathBuf};

/// The file in a sweep run's folder that says what the run is.
pub const SWEEP_KEY: &str = "sweep.key";

/// What a sweep reads of a run's `summary.json`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct RunSummary {
    /// Void ratio at the end of consolidation.
    pub void_ratio_consolidated: f64,
    /// sigma'_v at the start of shear (kPa).
    pub sigma_v0_kpa: f64,
    /// Peak |tau| (kPa).
    pub tau_peak_kpa: f64,
    /// Cycles to liquefaction.
    pub cycles_to_liquefaction: Option<u32>,
    /// Steps in all stages.
    pub steps: u64,
    /// Wall-clock seconds.
    pub wall_s: f64,
}

/// What to sweep.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    /// The scenario file.
    pub scenario: PathBuf,
    /// `--set` overrides every run has.
    pub set: Vec<String>,
    /// The varied keys, each with its values, outermost first.
    pub vary: Vec<(String, Vec<String>)>,
    /// Packing seeds, innermost.
    pub seeds: Vec<u64>,
    /// The sweep's directory.
    pub out: PathBuf,
}

/// Parse `KEY=V1,V2,...` of `--vary`.
pub fn parse_vary(text: &str) -> Result<(String, Vec<String>)> {
    let Some((key, values)) = text.split_once('=') else {
        bail!("--vary {text}: expected KEY=V1,V2,...");
    };
    let key = key.trim();
    let values: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
    if key.is_empty() || values.iter().any(|v| v.is_empty()) {
        bail!("--vary {text}: expected KEY=V1,V2,... with no empty key or value");
    }
    Ok((key.to_string(), values))
}

/// One run of the sweep: its values of the varied keys, its seed, and the run itself.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// The varied keys' values, in the order of [`SweepSpec::vary`].
    pub values: Vec<String>,
    /// Its packing seed.
    pub seed: u64,
    /// The run.
    pub run: SweepRun,
}

impl SweepSpec {
    /// The runs, the last varied key and then the seed changing fastest, each in
    /// `out/run-NNN`. Every combination is loaded here, so that a bad value is refused
    /// before any run starts.
    pub fn points(&self) -> Result<Vec<SweepPoint>> {
        if self.seeds.is_empty() {
            bail!("a sweep needs at least one packing seed");
        }
        let mut combos: Vec<Vec<String>> = vec![Vec::new()];
        for (_, values) in &self.vary {
            combos = combos
                .into_iter()
                .flat_map(|c| {
                    values.iter().map(move |v| {
                        let mut c = c.clone();
                        c.push(v.clone());
                        c
                    })
                })
                .collect();
        }
        let scenario = std::path::absolute(&self.scenario)
            .with_context(|| format!("cannot make {} absolute", self.scenario.display()))?;
        let out = std::path::absolute(&self.out)
            .with_context(|| format!("cannot make {} absolute", self.out.display()))?;
        let mut points = Vec::new();
        for values in combos {
            let mut set = self.set.clone();
            for ((key, _), v) in self.vary.iter().zip(&values) {
                set.push(format!("{key}={v}"));
            }
            match scenario::load(&scenario, &set)
                .with_context(|| format!("the sweep's run with {}", set.join(" ")))?
            {
                Scenario::Shear(mut s) => shear_test::prepare_scenario(&mut s)
                    .with_context(|| format!("the sweep's run with {}", set.join(" ")))
                    .map(|_| ())?,
                Scenario::Free(_) => bail!(
                    "{}: a sweep needs a simple_shear scenario",
                    scenario.display()
                ),
            }
            for &seed in &self.seeds {
                let run = SweepRun {
                    scenario: scenario.clone(),
                    set: set.clone(),
                    seed,
                    out: out.join(format!("run-{:03}", points.len())),
                };
                points.push(SweepPoint {
                    values: values.clone(),
                    seed,
                    run,
                });
            }
        }
        Ok(points)
    }
}

/// What a run is, as its `sweep.key` holds it: the run, then the build that makes it.
fn key_of(run: &SweepRun) -> String {
    let run = serde_json::to_string_pretty(run).expect("a sweep run serialises");
    format!("{run}\n{}\n", crate::build_id::build_id())
}

/// The summary of a run that finished with the same key, if there is one.
pub fn finished(run: &SweepRun) -> Option<RunSummary> {
    let key = std::fs::read_to_string(run.out.join(SWEEP_KEY)).ok()?;
    if key != key_of(run) {
        return None;
    }
    let text = std::fs::read_to_string(run.out.join("summary.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Make one run into its folder, checkpointing as it goes and going on from the checkpoint
/// an earlier attempt of the same run left there; a run that finished is not made again.
pub fn make_run(
    run: &SweepRun,
    catalogue: &Catalogue,
    progress: &mut Progress,
) -> Result<RunSummary> {
    if let Some(s) = finished(run) {
        return Ok(s);
    }
    let key = key_of(run);
    // a folder left by another run (other values, another sweep) starts empty
    if run.out.exists()
        && std::fs::read_to_string(run.out.join(SWEEP_KEY)).ok() != Some(key.clone())
    {
        std::fs::remove_dir_all(&run.out)
            .with_context(|| format!("cannot empty {}", run.out.display()))?;
    }
    crate::output::prepare_dir(&run.out, true)?;
    crate::output::write_atomic(&run.out.join(SWEEP_KEY), key.as_bytes())?;
    let Scenario::Shear(mut s) = scenario::load(&run.scenario, &run.set)? else {
        bail!(
            "{}: a sweep needs a simple_shear scenario",
            run.scenario.display()
        );
    };
    let effects = shear_test::prepare_scenario_with(&mut s, catalogue)?;
    let fingerprint = s.consolidation_fingerprint(run.seed);
    let scenario_dir = run.scenario.parent().unwrap_or(Path::new("."));
    let shear_run = shear_test::ShearRun {
        scenario: *s,
        scenario_dir,
        out: &run.out,
        seed: Some(run.seed),
        progress: std::mem::replace(progress, Progress::silent()),
        checkpoint: Some((
            run.out.join("checkpoints").join("consolidated.ckpt"),
            fingerprint,
        )),
        resume: true,
    };
    shear_test::run(shear_run, effects)?;
    finished(run).with_context(|| format!("{} has no readable summary.json", run.out.display()))
}

/// What became of a sweep's runs.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// Per point: the summary, or why the run failed.
    pub results: Vec<std::result::Result<RunSummary, String>>,
    /// Runs taken from an earlier sweep in the same directory.
    pub reused: usize,
    /// Tasks submitted again on the cluster.
    pub resubmitted: usize,
}

/// Make every point's run where `executor` puts them.
pub fn run(
    points: &[SweepPoint],
    executor: &Executor,
    catalogue: &Catalogue,
) -> Result<SweepOutcome> {
    let reused = points.iter().filter(|p| finished(&p.run).is_some()).count();
    let mut resubmitted = 0;
    let results = match executor {
        Executor::Local => super::pool::run_all(
            points,
            |_| 0,
            |_, p| {
                make_run(&p.run, catalogue, &mut Progress::silent()).map_err(|e| format!("{e:#}"))
            },
        ),
        Executor::Slurm(opts) => {
            let Some(first) = points.first() else {
                return Ok(SweepOutcome {
                    results: Vec::new(),
                    reused,
                    resubmitted,
                });
            };
            let dir = first
                .run
                .out
                .parent()
                .map(|d| d.join("slurm"))
                .context("a sweep run's folder has a parent")?;
            let plan = Plan::Sweep {
                runs: points.iter().map(|p| p.run.clone()).collect(),
            };
            let done = |i: usize| finished(&points[i].run).is_some();
            let outcome = super::slurm::run_round(opts, &plan, &dir, &done)?;
            resubmitted = outcome.resubmitted;
            points
                .iter()
                .zip(outcome.errors)
                .map(|(p, e)| match (finished(&p.run), e) {
                    (Some(s), _) => Ok(s),
                    (None, Some(e)) => Err(e),
                    (None, None) => Err("the Slurm task left no result and no error".into()),
                })
                .collect()
        }
    };
    Ok(SweepOutcome {
        results,
        reused,
        resubmitted,
    })
}

/// The numbers of one run that sweep.csv holds, from its folder.
#[derive(Debug, Clone, PartialEq)]
pub struct RunNumbers {
    /// Void ratio at the end of consolidation.
    pub void_ratio: f64,
    /// Peak |tau| (kPa).
    pub tau_peak_kpa: f64,
    /// tau / sigma'_v where the strain first reaches 5 % and 10 % (None where it does not).
    pub stress_ratio: [Option<f64>; 2],
    /// Largest pore-pressure ratio over the shear.
    pub ru_max: f64,
    /// Cycles to liquefaction.
    pub cycles_to_liquefaction: Option<u32>,
    /// Steps in all stages.
    pub steps: u64,
    /// Wall-clock seconds of the run.
    pub wall_s: f64,
}

/// Read a finished run's numbers.
pub fn numbers(dir: &Path, s: &RunSummary) -> Result<RunNumbers> {
    // the run's channels read as compare reads measurements: the same interpolation and
    // the same r_u
    let m = super::measured::Measured {
        rings: Vec::new(),
        samples: super::synth::read_run(dir)?,
        meta: super::measured::Metadata {
            sigma_v0_kpa: Some(s.sigma_v0_kpa),
            ..Default::default()
        },
    };
    let ratio = |g: f64| Some(at(&m, g, 0)? / at(&m, g, 1)?);
    let ru_max = m.samples.iter().map(|x| m.ru(x)).fold(0.0, f64::max);
    Ok(RunNumbers {
        void_ratio: s.void_ratio_consolidated,
        tau_peak_kpa: s.tau_peak_kpa,
        stress_ratio: [ratio(5.0), ratio(10.0)],
        ru_max,
        cycles_to_liquefaction: s.cycles_to_liquefaction,
        steps: s.steps,
        wall_s: s.wall_s,
    })
}

/// Write `sweep.csv` into `dir`: the varied keys, the seed, the run's folder and status, then
/// its numbers (empty where the run failed or the strain was not reached).
pub fn write_csv(
    dir: &Path,
    spec: &SweepSpec,
    points: &[SweepPoint],
    outcome: &SweepOutcome,
) -> Result<PathBuf> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = spec.vary.iter().map(|(k, _)| k.clone()).collect();
    header.extend(
        [
            "seed",
            "run",
            "status",
            "void_ratio",
            "tau_peak_kpa",
            "stress_ratio_5pct",
            "stress_ratio_10pct",
            "ru_max",
            "cycles_to_liquefaction",
            "steps",
            "wall_s",
        ]
        .map(String::from),
    );
    w.write_record(&header)?;
    let f = |x: Option<f64>| x.map_or(String::new(), |x| format!("{x:.6e}"));
    for (p, r) in points.iter().zip(&outcome.results) {
        let mut row = p.values.clone();
        row.push(p.seed.to_string());
        row.push(
            p.run
                .out
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned(),
        );
        let n = match r {
            Ok(s) => numbers(&p.run.out, s).map_err(|e| format!("{e:#}")),
            Err(e) => Err(e.clone()),
        };
        match n {
            Ok(n) => {
                row.push("ok".into());
                row.extend([
                    f(Some(n.void_ratio)),
                    f(Some(n.tau_peak_kpa)),
                    f(n.stress_ratio[0]),
                    f(n.stress_ratio[1]),
                    f(Some(n.ru_max)),
                    n.cycles_to_liquefaction
                        .map_or(String::new(), |c| c.to_string()),
                    n.steps.to_string(),
                    format!("{:.2}", n.wall_s),
                ]);
            }
            Err(e) => {
                row.push(format!("failed: {}", e.lines().next().unwrap_or("")));
                row.extend(std::iter::repeat_n(String::new(), 8));
            }
        }
        w.write_record(&row)?;
    }
    let path = dir.join("sweep.csv");
    crate::output::write_atomic(
        &path,
        &w.into_inner()
            .map_err(|e| e.into_error())
            .context("cannot write sweep.csv")?,
    )?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_runs_numbers_are_read_at_the_strains_they_name() {
        let t = tempfile::tempdir().unwrap();
        let mut csv = String::from("gamma_pct,tau_kpa,sigma_v_kpa\n");
        for k in 0..=24 {
            let g = 0.5 * k as f64;
            csv += &format!("{g},{},{}\n", 10.0 * g, 100.0 - g);
        }
        std::fs::write(t.path().join("shear.csv"), csv).unwrap();
        let s = RunSummary {
            void_ratio_consolidated: 0.7,
            sigma_v0_kpa: 100.0,
            tau_peak_kpa: 120.0,
            cycles_to_liquefaction: None,
            steps: 10,
            wall_s: 1.0,
        };
        let n = numbers(t.path(), &s).unwrap();
        let r5 = n.stress_ratio[0].unwrap();
        let r10 = n.stress_ratio[1].unwrap();
        assert!((r5 - 50.0 / 95.0).abs() < 1e-12, "{r5}");
        assert!((r10 - 100.0 / 90.0).abs() < 1e-12, "{r10}");
        // r_u = 1 - sigma'_v / sigma'_v0, largest at the end
        assert!((n.ru_max - 0.12).abs() < 1e-12, "{}", n.ru_max);
    }
}
