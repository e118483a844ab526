//! The `sheardem` command line. No physics here: commands parse their arguments, call the
//! library and print a summary (or one JSON object with `--json`).
use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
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

/// Where and how a single run goes: run and prepare share it.
#[derive(Args)]
struct Place {
    /// Output directory (default: out/<scenario name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Packing seed of generated specimens (default: the scenario's).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Overwrite a non-empty output directory.
    #[arg(long)]
    force: bool,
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
    Run(RunArgs),
    /// Prepare and consolidate a simple-shear specimen, without shearing it: writes
    /// consolidation.csv, prepare.json (void ratio, tries, the radius expansion's peak speed
    /// and kinetic energy) and checkpoints/consolidated.ckpt, which `run --resume` on the same
    /// directory shears.
    ///
    /// Example: sheardem prepare scenarios/quick/steel/A-1.toml --seed 7 --out out/A-1-s7
    Prepare(PrepareArgs),
    /// Run a scenario and write only what a laboratory would have measured (strain, shear
    /// stress, vertical stress, r_u, time, cycle), resampled like a logger, with optional
    /// relative noise, from a packing seed of its own; FILE.json holds the metadata.
    ///
    /// Example: sheardem synth scenarios/quick/steel/A-5.toml --out lab/a5.csv --noise 0.02
    Synth(SynthArgs),
    /// Error of a simulation against measurements: overall, per channel (tau, sigma_v, ru),
    /// per feature, and the strain ranges where each channel fails most.
    ///
    /// Example: sheardem compare --measured lab/a5.csv --simulated out/A-5 --json
    Compare(CompareArgs),
    /// Which physical effect the model most likely lacks: runs the scenario as it is, probes
    /// every catalogue effect it lacks (in parallel), and ranks them by the share of the error
    /// they remove, with a parameter estimate and the reason in words.
    ///
    /// Example: sheardem diagnose scenarios/quick/steel/A-1.toml --measured lab/a5.csv --out out/diag
    Diagnose(DiagnoseArgs),
    /// Add an effect and fit its parameter to the measurements; prints the error at every
    /// iteration and reports the error before and after.
    ///
    /// Example: sheardem calibrate scenarios/quick/steel/A-1.toml --measured lab/a5.csv --with cap_friction
    Calibrate(CalibrateArgs),
    /// Write DIR/report.html: one self-contained page (plots inline, opens from disk) of a
    /// run, or of a diagnose or calibrate output (its best run, the effect ranking and the
    /// error history), with the measurements overlaid and the misfit ranges shaded when
    /// --measured is given; every plot also as DIR/plots/ID.svg.
    ///
    /// Example: sheardem report out/A-1 --measured lab/a1.csv
    Report(ReportArgs),
    /// List the catalogue of physical effects: parameters, units, defaults, ranges, physics
    /// and signature in the measurements.
    ///
    /// Example: sheardem effects --json
    Effects(EffectsArgs),
    /// Time N steps from a given packing (CONTRACT.md "Benchmark").
    ///
    /// Example: sheardem bench ringpack --input benches/data/ringpack.xyzr --steps 2000
    Bench(BenchArgs),
}

/// Arguments of `sheardem run`.
#[derive(Args)]
struct RunArgs {
    #[command(flatten)]
    model: Model,
    #[command(flatten)]
    place: Place,
    /// Continue from the newest checkpoint in the output directory.
    #[arg(long)]
    resume: bool,
    #[command(flatten)]
    voice: Voice,
}

/// Arguments of `sheardem prepare`.
#[derive(Args)]
struct PrepareArgs {
    #[command(flatten)]
    model: Model,
    #[command(flatten)]
    place: Place,
    #[command(flatten)]
    voice: Voice,
}

/// Arguments of `sheardem synth`.
#[derive(Args)]
struct SynthArgs {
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
}

/// Arguments of `sheardem compare`.
#[derive(Args)]
struct CompareArgs {
    /// Measured-data CSV (gamma_pct,tau_kpa,sigma_v_kpa[,time_s,cycle,ru]).
    #[arg(long)]
    measured: PathBuf,
    /// A run directory (its shear.csv) or a CSV with the same columns.
    #[arg(long)]
    simulated: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Arguments of `sheardem diagnose`.
#[derive(Args)]
struct DiagnoseArgs {
    #[command(flatten)]
    lab: Lab,
}

/// Arguments of `sheardem calibrate`.
#[derive(Args)]
struct CalibrateArgs {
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
}

/// Arguments of `sheardem report`.
#[derive(Args)]
struct ReportArgs {
    /// A run's output directory, or a diagnose/calibrate output directory.
    dir: PathBuf,
    /// Measured-data CSV to overlay and compare with.
    #[arg(long)]
    measured: Option<PathBuf>,
}

/// Arguments of `sheardem effects`.
#[derive(Args)]
struct EffectsArgs {
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Arguments of `sheardem bench`.
#[derive(Args)]
struct BenchArgs {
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
        Command::Run(a) => a.place.threads,
        Command::Prepare(a) => a.place.threads,
        Command::Bench(a) => a.threads,
        Command::Diagnose(a) => a.lab.threads,
        Command::Calibrate(a) => a.lab.threads,
        Command::Effects(_) | Command::Compare(_) | Command::Report(_) => Some(1),
        Command::Synth(_) => None,
    };
    let result = match pool(threads) {
        Ok(pool) => pool.install(|| dispatch(cli)),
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

mod commands;
use commands::{lab, run, tools};

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(a) => run::run(a),
        Command::Prepare(a) => run::prepare(a),
        Command::Synth(a) => lab::synth(a),
        Command::Compare(a) => lab::compare(a),
        Command::Diagnose(a) => lab::diagnose(a),
        Command::Calibrate(a) => lab::calibrate(a),
        Command::Report(a) => tools::report(a),
        Command::Effects(a) => tools::effects(a),
        Command::Bench(a) => tools::bench(a),
    }
}
