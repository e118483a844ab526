//! The `sheardem` command line. No physics here: commands parse their arguments, call the
//! library and print a summary (or one JSON object with `--json`).
use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use sheardem::engine::BroadPhaseKind;
use sheardem::scenario::{self, Scenario};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "sheardem",
    version,
    about = "DEM virtual laboratory for the stacked-ring simple shear test"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The scenario a simulating command works on, with its overrides.
#[derive(Args)]
struct Model {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Override a scenario key by its dotted path, e.g. --set simulation.dt_s=1e-7 or
    /// --set effects.cap_friction.mu=0.4 (an unknown key is an error).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

/// How a long command reports.
#[derive(Args)]
struct Voice {
    /// Print one JSON object instead of the summary.
    #[arg(long)]
    json: bool,
    /// No progress lines.
    #[arg(long)]
    quiet: bool,
}

/// What diagnose and calibrate share: the model, the measurements, where the runs go.
#[derive(Args)]
struct Lab {
    #[command(flatten)]
    model: Model,
    /// Measured-data CSV.
    #[arg(long)]
    measured: PathBuf,
    /// Output directory for the runs and the command's JSON (default: out/<scenario>-<command>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Packing seed of the model (default: the scenario's).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    #[command(flatten)]
    voice: Voice,
}

#[derive(Subcommand)]
enum Command {
    /// Run every stage of a scenario and write its outputs.
    ///
    /// Example: sheardem run scenarios/verification/hertz-impact.toml --out out/impact
    Run {
        #[command(flatten)]
        model: Model,
        /// Output directory (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Random seed for generated specimens.
        #[arg(long)]
        seed: Option<u64>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Continue from the newest checkpoint in the output directory.
        #[arg(long)]
        resume: bool,
        /// Overwrite a non-empty output directory.
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        voice: Voice,
    },
    /// Prepare and consolidate a simple-shear specimen, without shearing it: writes
    /// consolidation.csv, prepare.json (void ratio, tries, the radius expansion's peak speed
    /// and kinetic energy) and checkpoints/consolidated.ckpt, which `run --resume` on the same
    /// directory shears.
    ///
    /// Example: sheardem prepare scenarios/quick/steel/A-1.toml --seed 7 --out out/A-1-s7
    Prepare {
        #[command(flatten)]
        model: Model,
        /// Output directory (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Packing seed (default: the scenario's).
        #[arg(long)]
        seed: Option<u64>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Overwrite a non-empty output directory.
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        voice: Voice,
    },
    /// Run a scenario and write only what a laboratory would have measured (strain, shear
    /// stress, vertical stress, r_u, time, cycle), resampled like a logger, with optional
    /// relative noise, from a packing seed of its own; FILE.json holds the metadata.
    ///
    /// Example: sheardem synth scenarios/quick/steel/A-5.toml --out lab/a5.csv --noise 0.02
    Synth {
        #[command(flatten)]
        model: Model,
        /// Measured-data CSV to write (its sidecar FILE.json beside it).
        #[arg(long)]
        out: PathBuf,
        /// Packing seed (default: the scenario's seed + 1000, so the "specimen" differs from the model's).
        #[arg(long)]
        seed: Option<u64>,
        /// Relative Gaussian noise on the stresses, e.g. 0.02.
        #[arg(long, default_value_t = 0.0)]
        noise: f64,
        /// Logged points over the test.
        #[arg(long, default_value_t = 300)]
        points: usize,
        /// Overwrite existing files.
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        voice: Voice,
    },
    /// Error of a simulation against measurements: overall, per channel (tau, sigma_v, ru),
    /// per feature, and the strain ranges where each channel fails most.
    ///
    /// Example: sheardem compare --measured lab/a5.csv --simulated out/A-5 --json
    Compare {
        /// Measured-data CSV (gamma_pct,tau_kpa,sigma_v_kpa[,time_s,cycle,ru]).
        #[arg(long)]
        measured: PathBuf,
        /// A run directory (its shear.csv) or a CSV with the same columns.
        #[arg(long)]
        simulated: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Which physical effect the model most likely lacks: runs the scenario as it is, probes
    /// every catalogue effect it lacks (in parallel), and ranks them by the share of the error
    /// they remove, with a parameter estimate and the reason in words.
    ///
    /// Example: sheardem diagnose scenarios/quick/steel/A-1.toml --measured lab/a5.csv --out out/diag
    Diagnose {
        #[command(flatten)]
        lab: Lab,
    },
    /// Add an effect and fit its parameter to the measurements; prints the error at every
    /// iteration and reports the error before and after.
    ///
    /// Example: sheardem calibrate scenarios/quick/steel/A-1.toml --measured lab/a5.csv --with cap_friction
    Calibrate {
        #[command(flatten)]
        lab: Lab,
        /// Effect to add and fit (see `sheardem effects`).
        #[arg(long = "with")]
        with: String,
        /// Start value of the parameter (e.g. diagnose's estimate).
        #[arg(long)]
        start: Option<f64>,
        /// Runs of the search.
        #[arg(long, default_value_t = 8)]
        iterations: usize,
    },
    /// Write DIR/report.html: one self-contained page (plots inline, opens from disk) of a
    /// run, or of a diagnose or calibrate output (its best run, the effect ranking and the
    /// error history), with the measurements overlaid and the misfit ranges shaded when
    /// --measured is given; every plot also as DIR/plots/ID.svg.
    ///
    /// Example: sheardem report out/A-1 --measured lab/a1.csv
    Report {
        /// A run's output directory, or a diagnose/calibrate output directory.
        dir: PathBuf,
        /// Measured-data CSV to overlay and compare with.
        #[arg(long)]
        measured: Option<PathBuf>,
    },
    /// List the catalogue of physical effects: parameters, units, defaults, ranges, physics
    /// and signature in the measurements.
    ///
    /// Example: sheardem effects --json
    Effects {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Time N steps from a given packing (CONTRACT.md "Benchmark").
    ///
    /// Example: sheardem bench ringpack --input benches/data/ringpack.xyzr --steps 2000
    Bench {
        /// Benchmark name: ringpack.
        name: String,
        /// Packing file (x y z radius ..., one header line).
        #[arg(long)]
        input: PathBuf,
        /// Steps to time.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Broad phase: parry or cells.
        #[arg(long, default_value = "parry")]
        broadphase: String,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Verlet skin in metres (the peers' runs use 1 mm).
        #[arg(long, default_value_t = 1e-3)]
        skin: f64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    // a closed pipe on stdout ends the process like any Unix filter's (Rust ignores SIGPIPE,
    // and println! would panic on the write)
    #[cfg(unix)]
    // SAFETY: restoring a signal's default disposition before any thread starts
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    // The whole command runs inside the worker pool, so that each parallel section of a step
    // starts on a worker instead of being handed over from the main thread.
    let threads = match &cli.command {
        Command::Run { threads, .. }
        | Command::Prepare { threads, .. }
        | Command::Bench { threads, .. } => *threads,
        Command::Diagnose { lab } | Command::Calibrate { lab, .. } => lab.threads,
        Command::Effects { .. } | Command::Compare { .. } | Command::Report { .. } => Some(1),
        Command::Synth { .. } => None,
    };
    let result = match pool(threads) {
        Ok(pool) => pool.install(|| run(cli)),
        Err(e) => Err(e),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn pool(n: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = n {
        if n == 0 {
            bail!("--threads must be at least 1");
        }
        b = b.num_threads(n);
    }
    b.build().context("cannot set up the thread pool")
}

fn default_out(scenario: &Path) -> PathBuf {
    let stem = scenario
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "run".into());
    PathBuf::from("out").join(stem)
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run {
            model: Model {
                scenario: path,
                set,
            },
            out,
            seed,
            threads: _,
            resume,
            force,
            voice: Voice { json, quiet },
        } => {
            let sc = scenario::load(&path, &set)?;
            let dir = out.unwrap_or_else(|| default_out(&path));
            match sc {
                Scenario::Shear(mut s) => {
                    let effects = sheardem::protocol::shear_test::prepare_scenario(&mut s)?;
                    if resume {
                        if !dir.is_dir() {
                            bail!(
                                "--resume: {} does not exist; run without --resume first",
                                dir.display()
                            );
                        }
                    } else {
                        sheardem::output::prepare_dir(&dir, force)?;
                    }
                    let fingerprint = s.consolidation_fingerprint(seed.unwrap_or(s.seed));
                    let scenario_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
                    let run = sheardem::protocol::shear_test::ShearRun {
                        scenario: *s,
                        scenario_dir: &scenario_dir,
                        out: &dir,
                        seed,
                        progress: sheardem::protocol::progress::Progress::new(quiet || json),
                        checkpoint: Some((
                            dir.join("checkpoints").join("consolidated.ckpt"),
                            fingerprint,
                        )),
                        resume,
                    };
                    let summary = sheardem::protocol::shear_test::run(run, effects)?;
                    if json {
                        println!("{}", serde_json::to_string(&summary)?);
                    } else {
                        print_shear_summary(&path, &dir, &summary);
                    }
                }
                Scenario::Free(s) => {
                    if resume {
                        bail!("--resume: free-form scenarios are short and write no checkpoints; run them again");
                    }
                    let problem = s.build()?;
                    sheardem::output::prepare_dir(&dir, force)?;
                    let summary = sheardem::protocol::free::run(problem, &dir)?;
                    if json {
                        println!("{}", serde_json::to_string(&summary)?);
                    } else {
                        println!(
                            "{}: {} spheres, {} steps in {:.2} s; energy {:.6e} J -> {:.6e} J; outputs in {}",
                            path.display(),
                            summary.particles,
                            summary.steps,
                            summary.wall_s,
                            summary.energy_initial_j,
                            summary.energy_final_j,
                            dir.display()
                        );
                    }
                }
            }
            Ok(())
        }
        Command::Prepare {
            model: Model {
                scenario: path,
                set,
            },
            out,
            seed,
            threads: _,
            force,
            voice: Voice { json, quiet },
        } => {
            let Scenario::Shear(mut s) = scenario::load(&path, &set)? else {
                bail!("{}: prepare needs a simple_shear scenario", path.display());
            };
            sheardem::protocol::shear_test::prepare_scenario(&mut s)?;
            let dir = out.unwrap_or_else(|| default_out(&path));
            sheardem::output::prepare_dir(&dir, force)?;
            let seed = seed.unwrap_or(s.seed);
            let fingerprint = s.consolidation_fingerprint(seed);
            let scenario_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
            let mut progress = sheardem::protocol::progress::Progress::new(quiet || json);
            let specimen = sheardem::protocol::consolidate::consolidate(
                *s,
                &scenario_dir,
                Some(seed),
                &mut progress,
            )?;
            specimen.save(
                &dir.join("checkpoints").join("consolidated.ckpt"),
                &fingerprint,
            )?;
            specimen.write_consolidation(&dir)?;
            let summary = specimen.summary();
            let text = serde_json::to_string_pretty(&summary)?;
            sheardem::output::write_atomic(&dir.join("prepare.json"), text.as_bytes())?;
            if json {
                println!("{}", serde_json::to_string(&summary)?);
            } else {
                let x = &summary.expansion;
                println!(
                    "{}: {} (seed {})",
                    path.display(),
                    summary.title,
                    summary.seed
                );
                println!(
                    "  {} spheres; consolidated to {:.1} kPa, e = {:.4}{}, H = {:.2} mm (preparation friction {:.3}, {} tries)",
                    summary.particles,
                    summary.sigma_v_kpa,
                    summary.void_ratio_consolidated,
                    summary
                        .void_ratio_target
                        .map_or(String::new(), |t| format!(" (target {t:.3})")),
                    summary.height_m * 1e3,
                    summary.preparation_friction,
                    summary.preparation_tries
                );
                println!(
                    "  radius expansion: {} steps ({} paused), peak speed {:.2} m/s, peak kinetic energy {:.3e} J",
                    x.steps, x.paused_steps, x.peak_speed_m_s, x.peak_kinetic_j
                );
                for w in &summary.warnings {
                    println!("  warning: {w}");
                }
                let again: String = set.iter().map(|s| format!(" --set {s}")).collect();
                println!(
                    "  {} steps in {:.1} s; outputs in {}\n  shear it: sheardem run {} --out {} --seed {seed}{again} --resume",
                    summary.steps,
                    summary.wall_s,
                    dir.display(),
                    path.display(),
                    dir.display()
                );
            }
            Ok(())
        }
        Command::Synth {
            model: Model {
                scenario: path,
                set,
            },
            out,
            seed,
            noise,
            points,
            force,
            voice: Voice { json, quiet },
        } => {
            if out.exists() && !force {
                bail!("{} exists; pass --force to overwrite it", out.display());
            }
            let Scenario::Shear(s) = scenario::load(&path, &set)? else {
                bail!("{}: synth needs a simple_shear scenario", path.display());
            };
            let seed = seed.unwrap_or(s.seed + 1000);
            let scenario_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
            let (logged, meta) = sheardem::lab::synth::synthesize(
                *s,
                &scenario_dir,
                &sheardem::effects::builtin(),
                sheardem::lab::synth::Logger {
                    seed,
                    noise,
                    points,
                },
                &out,
                sheardem::protocol::progress::Progress::new(quiet || json),
            )?;
            if json {
                let v = serde_json::json!({
                    "measured": out,
                    "sidecar": sheardem::lab::measured::sidecar(&out),
                    "points": logged.len(),
                    "seed": seed,
                    "noise": noise,
                    "metadata": meta,
                });
                println!("{v}");
                return Ok(());
            }
            println!(
                "{}: {} logged points (seed {seed}, noise {noise}) in {} and {}",
                path.display(),
                logged.len(),
                out.display(),
                sheardem::lab::measured::sidecar(&out).display()
            );
            Ok(())
        }
        Command::Compare {
            measured,
            simulated,
            json,
        } => {
            let m = sheardem::lab::measured::read(&measured)?;
            let samples = sheardem::lab::synth::read_run(&simulated)?;
            let s = sheardem::lab::measured::Measured {
                samples,
                meta: m.meta.clone(),
            };
            let c = sheardem::lab::compare::compare(&m, &s);
            if c.samples_compared == 0 {
                bail!(
                    "no measured sample lies inside the simulated strain range; is {} the right run?",
                    simulated.display()
                );
            }
            if json {
                println!("{}", serde_json::to_string(&c)?);
            } else {
                println!(
                    "error {:.4} (tau {:.4}, sigma_v {:.4}, ru {:.4}) over {} samples",
                    c.error, c.channels.tau, c.channels.sigma_v, c.channels.ru, c.samples_compared
                );
                for f in &c.features {
                    let v = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.4}"));
                    println!(
                        "  {:<34} measured {:>10}  simulated {:>10}  {}",
                        f.name,
                        v(f.measured),
                        v(f.simulated),
                        f.rel_error
                            .map_or(String::new(), |r| format!("{:+.0} %", 100.0 * r))
                    );
                }
                for f in &c.fails_at {
                    println!("  fails: {}", f.note);
                }
            }
            Ok(())
        }
        Command::Diagnose { lab } => {
            let json = lab.voice.json;
            let study = study(&lab, "diagnose")?;
            let d = sheardem::lab::diagnose::diagnose(&study)?;
            sheardem::output::write_atomic(
                &study.work.join("diagnose.json"),
                serde_json::to_string_pretty(&d)?.as_bytes(),
            )?;
            if json {
                println!("{}", serde_json::to_string(&d)?);
            } else {
                println!(
                    "baseline error {:.4} (scatter between packings {:.4}); {}",
                    d.baseline_error, d.scatter, d.verdict
                );
                for r in &d.ranking {
                    let est: Vec<String> = r
                        .estimate
                        .iter()
                        .map(|(k, v)| format!("{k} = {v:.4}"))
                        .collect();
                    println!(
                        "  {:<26} explains {:>3.0} %  {}",
                        r.effect,
                        100.0 * r.explained,
                        est.join(", ")
                    );
                    println!("      {}", r.why);
                }
                for f in &d.failed_runs {
                    let instead = f
                        .replaced_by
                        .as_ref()
                        .map_or(String::new(), |r| format!(" (replaced by {r})"));
                    println!("  run {} failed{instead}: {}", f.run, f.error);
                }
                if d.reused_runs > 0 {
                    println!(
                        "  {} runs reused from an earlier diagnosis in this directory",
                        d.reused_runs
                    );
                }
                println!("  runs and diagnose.json in {}", study.work.display());
            }
            Ok(())
        }
        Command::Calibrate {
            lab,
            with,
            start,
            iterations,
        } => {
            let json = lab.voice.json;
            let study = study(&lab, "calibrate")?;
            let c = sheardem::lab::calibrate::calibrate(&study, &with, start, iterations, |it| {
                if !json {
                    let p: Vec<String> = it
                        .params
                        .iter()
                        .map(|(k, v)| format!("{k} = {v:.4}"))
                        .collect();
                    let label = if p.is_empty() {
                        "(as it is)".to_string()
                    } else {
                        p.join(", ")
                    };
                    match &it.failed {
                        Some(why) => println!("  {label:<30} failed: {why}"),
                        None => println!("  {label:<30} error {:.4}", it.error),
                    }
                }
            })?;
            sheardem::output::write_atomic(
                &study.work.join("calibrate.json"),
                serde_json::to_string_pretty(&c)?.as_bytes(),
            )?;
            let calibrated = study.work.join("calibrated.toml");
            write_calibrated(&lab.model.scenario, &lab.model.set, &c, &calibrated)?;
            if json {
                println!("{}", serde_json::to_string(&c)?);
            } else {
                println!("  calibrated scenario: {}", calibrated.display());
                let p: Vec<String> = c
                    .params
                    .iter()
                    .map(|(k, v)| format!("{k} = {v:.4}"))
                    .collect();
                println!(
                    "{}: {} -> error {:.4} -> {:.4}",
                    c.effect,
                    p.join(", "),
                    c.error_before,
                    c.error_after
                );
            }
            Ok(())
        }
        Command::Report { dir, measured } => {
            let plots = sheardem::report::write(&dir, measured.as_deref())?;
            println!(
                "{}: {} plots ({}); SVG files in {}",
                dir.join("report.html").display(),
                plots.len(),
                plots.join(", "),
                dir.join("plots").display()
            );
            Ok(())
        }
        Command::Effects { json } => {
            let c = sheardem::effects::builtin();
            let infos: Vec<_> = c.infos().collect();
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&serde_json::json!({ "effects": infos }))?
                );
            } else {
                for i in infos {
                    println!(
                        "{}{}",
                        i.name,
                        if i.shear_only {
                            " (acts during shear)"
                        } else {
                            ""
                        }
                    );
                    if i.params.is_empty() {
                        println!("  switch: [effects.{}] enabled = true", i.name);
                    }
                    for p in &i.params {
                        let d = p
                            .default
                            .map_or("the scenario's value".to_string(), |d| format!("{d}"));
                        println!(
                            "  {} [{}]: default {d}, range {} to {}",
                            p.name, p.unit, p.min, p.max
                        );
                    }
                    println!("  physics: {}", i.physics);
                    println!("  signature: {}\n", i.signature);
                }
            }
            Ok(())
        }
        Command::Bench {
            name,
            input,
            steps,
            broadphase,
            threads: _,
            skin,
            json,
        } => {
            if name != "ringpack" {
                bail!("unknown benchmark `{name}` (expected ringpack)");
            }
            let kind = BroadPhaseKind::parse(&broadphase)
                .with_context(|| format!("--broadphase {broadphase}: expected parry or cells"))?;
            let r = sheardem::bench::ringpack(&input, steps, kind, skin)?;
            if json {
                println!("{}", serde_json::to_string(&r)?);
            } else {
                println!(
                    "ringpack: {} spheres, {} steps, {} threads, broad phase {}: {:.3} s, {:.4} us/particle-step, \
                     {:.3e} contact updates/s, {} contacts ({} list pairs, {} rebuilds)",
                    r.particles,
                    r.steps,
                    r.threads,
                    r.broadphase,
                    r.wall_s,
                    r.us_per_particle_step,
                    r.contact_updates_per_s,
                    r.contacts,
                    r.neighbour_pairs,
                    r.rebuilds
                );
                println!(
                    "  stages (s): integrate {:.3}, neighbours {:.3}, contacts {:.3}, gather {:.3}",
                    r.stage_s[0], r.stage_s[1], r.stage_s[2], r.stage_s[3]
                );
                println!(
                    "  state: {} B per particle, {} B per list pair ({:.1} MB for this packing)",
                    r.bytes_per_particle,
                    r.bytes_per_pair,
                    (r.bytes_per_particle * r.particles + r.bytes_per_pair * r.neighbour_pairs)
                        as f64
                        / 1e6
                );
            }
            Ok(())
        }
    }
}

fn print_shear_summary(path: &Path, dir: &Path, s: &sheardem::protocol::shear_test::ShearSummary) {
    println!("{}: {}", path.display(), s.title);
    println!(
        "  {} spheres; consolidated to {:.1} kPa, e = {:.4}{}, H = {:.2} mm (preparation friction {:.3}, {} tries)",
        s.particles,
        s.sigma_v0_kpa,
        s.void_ratio_consolidated,
        s.void_ratio_target.map_or(String::new(), |t| format!(" (target {t:.3})")),
        s.height_m * 1e3,
        s.preparation_friction,
        s.preparation_tries
    );
    println!(
        "  shear stopped at {:.2} % strain ({}); peak tau {:.1} kPa{}",
        s.gamma_final_pct,
        s.stopped_because,
        s.tau_peak_kpa,
        s.cycles_to_liquefaction
            .map_or(String::new(), |c| format!("; liquefied in cycle {c}"))
    );
    let unbalanced = if s.unbalanced_ratio_mean.is_finite() {
        format!("{:.2e}", s.unbalanced_ratio_mean)
    } else {
        "not judged".to_string()
    };
    println!(
        "  quasi-static: unbalanced ratio {unbalanced}, inertial number {:.2e}, top/bottom tau difference {:.1} %",
        s.inertial_number,
        100.0 * s.top_bottom_difference
    );
    for w in &s.warnings {
        println!("  warning: {w}");
    }
    println!(
        "  {} steps in {:.1} s; outputs in {}",
        s.steps,
        s.wall_s,
        dir.display()
    );
}

/// Load a scenario and measurements and consolidate the model once.
fn study(lab: &Lab, what: &str) -> Result<sheardem::lab::probe::Study> {
    let path = &lab.model.scenario;
    let Scenario::Shear(s) = scenario::load(path, &lab.model.set)? else {
        bail!("{}: {what} needs a simple_shear scenario", path.display());
    };
    let m = sheardem::lab::measured::read(&lab.measured)?;
    let dir = lab.out.clone().unwrap_or_else(|| {
        let mut d = default_out(path);
        d.set_file_name(format!(
            "{}-{what}",
            d.file_name().unwrap_or_default().to_string_lossy()
        ));
        d
    });
    let scenario_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let quiet = lab.voice.quiet || lab.voice.json;
    let mut progress = sheardem::protocol::progress::Progress::new(quiet);
    sheardem::lab::probe::Study::new(*s, &scenario_dir, m, &dir, lab.seed, &mut progress)
}

/// The scenario with its `--set` overrides and the calibrated effect, as a file the next run
/// starts from (a TST table is referred to by its absolute path, so the file works anywhere).
fn write_calibrated(
    scenario: &Path,
    set: &[String],
    c: &sheardem::lab::calibrate::Calibration,
    out: &Path,
) -> Result<()> {
    let text = std::fs::read_to_string(scenario)?;
    let mut table: toml::Table =
        toml::from_str(&text).with_context(|| format!("{}: invalid TOML", scenario.display()))?;
    for o in set {
        sheardem::scenario::apply_override(&mut table, o)?;
    }
    if c.params.is_empty() {
        sheardem::scenario::apply_override(
            &mut table,
            &format!("effects.{}.enabled=true", c.effect),
        )?;
    }
    for (k, v) in &c.params {
        sheardem::scenario::apply_override(&mut table, &format!("effects.{}.{k}={v:e}", c.effect))?;
    }
    let tst = table
        .get("specimen")
        .and_then(|s| s.get("tst_table"))
        .and_then(|t| t.as_str())
        .map(PathBuf::from);
    if let Some(rel) = tst.filter(|p| p.is_relative()) {
        let dir = scenario.parent().unwrap_or(Path::new("."));
        let abs = std::fs::canonicalize(dir.join(&rel))
            .with_context(|| format!("specimen.tst_table {}", rel.display()))?;
        sheardem::scenario::apply_override(
            &mut table,
            &format!("specimen.tst_table=\"{}\"", abs.display()),
        )?;
    }
    let header = format!(
        "# {} calibrated by `sheardem calibrate --with {}` (error {:.4} -> {:.4}).\n",
        scenario.display(),
        c.effect,
        c.error_before,
        c.error_after
    );
    sheardem::output::write_atomic(
        out,
        (header + &toml::to_string(&table).context("cannot write the calibrated scenario")?)
            .as_bytes(),
    )
}
