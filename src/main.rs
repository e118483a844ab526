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
    /// --set device.cap_friction=0.4 (an unknown key is an error); KEY= with nothing after
    /// the = removes the key, so that its default applies.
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
    /// Go on with a study that was stopped (its driver killed): the output directory must
    /// hold its consolidated specimen; runs that finished are not made again, and jobs it
    /// had submitted to Slurm that still run are waited for.
    #[arg(long)]
    resume: bool,
    #[command(flatten)]
    cluster: Cluster,
    #[command(flatten)]
    voice: Voice,
}

/// Where a study's runs go (docs/cluster.md). Flags win over the `--cluster-config` file.
#[derive(Args, Default)]
struct Cluster {
    /// `local` (this machine's threads, the default) or `slurm` (each round of runs one
    /// `sbatch --array` job; the output directory must be on a filesystem the nodes share).
    #[arg(long, value_name = "local|slurm")]
    executor: Option<String>,
    /// A TOML file with a [cluster] table of the options below (and `executor`).
    #[arg(long, value_name = "FILE")]
    cluster_config: Option<PathBuf>,
    /// Slurm partition.
    #[arg(long)]
    partition: Option<String>,
    /// Slurm account.
    #[arg(long)]
    account: Option<String>,
    /// Time limit of each task, in Slurm's format (e.g. 02:00:00).
    #[arg(long)]
    time_limit: Option<String>,
    /// CPUs of each task; its run uses that many threads (default 1).
    #[arg(long)]
    cpus_per_task: Option<usize>,
    /// At most this many tasks of a round running at once (the array's %N).
    #[arg(long)]
    max_running: Option<usize>,
    /// A line to add to the batch script, e.g. --sbatch-line "#SBATCH --qos=short" (repeat
    /// for more).
    #[arg(long = "sbatch-line", value_name = "LINE")]
    sbatch_lines: Vec<String>,
    /// Resubmissions of a task that ended without a result (cancelled, timed out); default 2.
    #[arg(long)]
    retries: Option<usize>,
}

#[derive(Subcommand)]
enum Command {
    /// Run every stage of a scenario and write its outputs.
    ///
    /// Example: sheardem run scenarios/verification/hertz-impact.toml --out out/impact
    Run(RunArgs),
    /// Prepare and consolidate a simple-shear specimen, without shearing it: writes
    /// consolidation.csv, prepare.json (void ratio, tries, the radius expansion's peak speed
    /// and kinetic energy, the fabric: rattlers, the coordination without them and by grain
    /// size, pairs that nearly touch) and checkpoints/consolidated.ckpt, which `run --resume`
    /// on the same directory shears.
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
    /// Run a scenario over the cartesian product of values of some of its keys (and packing
    /// seeds 1..N), each run in its own folder, here or on Slurm; writes DIR/sweep.csv, one
    /// row a run, and DIR/report.html comparing them. A sweep run again into its directory
    /// reuses the runs that finished.
    ///
    /// Example: sheardem sweep scenarios/quick/steel/A-1.toml --vary contact.friction=0.1,0.3 --seeds 2 --out out/sweep
    Sweep(SweepArgs),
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
    /// Put sheardem's numbers beside the seed's: writes docs/validation.md from the runs
    /// committed under validation/runs/ (every number the seed gives, sheardem's, the
    /// difference and a verdict), or with --collect RUN --name NAME first adds a finished run
    /// there, thinned to a few hundred rows, with where it came from.
    ///
    /// Example: sheardem validate --collect out/A-1 --name A-1-s1 --scenario steel/A-1
    Validate(ValidateArgs),
    /// Time N steps from a given packing (CONTRACT.md "Benchmark").
    ///
    /// Example: sheardem bench ringpack --input benches/data/ringpack.xyzr --steps 2000
    Bench(BenchArgs),
    /// One run of a study's plan, as a Slurm array task makes it (the executor writes the
    /// plan and the batch script that calls this).
    #[command(hide = true)]
    Task(TaskArgs),
}

/// Arguments of `sheardem sweep`.
#[derive(Args)]
struct SweepArgs {
    #[command(flatten)]
    model: Model,
    /// A key and its values, KEY=V1,V2,... (repeat for more keys: their product is swept).
    #[arg(long, value_name = "KEY=V1,V2,...")]
    vary: Vec<String>,
    /// Run every combination on packing seeds 1..N (default: the scenario's own seed).
    #[arg(long, value_name = "N")]
    seeds: Option<u64>,
    /// Output directory (default: out/<scenario>-sweep).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Go on with a sweep that was stopped (its driver killed): the output directory must
    /// exist; runs that finished are not made again, and a job it had submitted to Slurm that
    /// still runs is waited for.
    #[arg(long)]
    resume: bool,
    #[command(flatten)]
    cluster: Cluster,
    #[command(flatten)]
    voice: Voice,
}

/// Arguments of the hidden `sheardem task`.
#[derive(Args)]
struct TaskArgs {
    /// The plan a round wrote.
    plan: PathBuf,
    /// Which run of it.
    #[arg(long)]
    index: usize,
    /// Worker threads of the run.
    #[arg(long)]
    threads: Option<usize>,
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
    /// Log the lateral stress ratio K (column `k`, with the same relative noise) beside the
    /// stresses, as a device with lateral load cells or instrumented rings records it.
    #[arg(long)]
    log_k: bool,
    /// Log the thin rings' horizontal displacements and heights at the same times (beside
    /// the CSV as FILE.rings.csv, with noise of the same relative size of the rings' largest
    /// displacement), as LVDTs on a stacked-ring device's rings record them.
    #[arg(long)]
    log_rings: bool,
    /// Overwrite existing files.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    voice: Voice,
}

/// Arguments of `sheardem compare`.
#[derive(Args)]
struct CompareArgs {
    /// Measured-data CSV (gamma_pct,tau_kpa,sigma_v_kpa[,time_s,cycle,ru,k]).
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
    /// Effects to name at most: past the first, each next one is diagnosed on top of those
    /// named before (added at their estimates), until the evidence stops rising.
    #[arg(long, default_value_t = 1)]
    effects: usize,
}

/// Arguments of `sheardem calibrate`.
#[derive(Args)]
struct CalibrateArgs {
    #[command(flatten)]
    lab: Lab,
    /// Effect to add and fit (see `sheardem effects`); given twice or more, the effects are
    /// fitted together, each in turn on top of the others at their latest values.
    #[arg(long = "with", required = true)]
    with: Vec<String>,
    /// Start value of the parameter (one effect only).
    #[arg(long, conflicts_with = "from")]
    start: Option<f64>,
    /// Start from this diagnosis' estimate of the effect (a diagnose.json); without --start
    /// or --from, a diagnose.json in the output directory is used when there is one.
    #[arg(long, value_name = "DIAGNOSE.json")]
    from: Option<PathBuf>,
    /// Points of the search (each run on every packing), besides the surrogate's minimum.
    #[arg(long, default_value_t = 8)]
    iterations: usize,
    /// Points of each round of the search (at least 2): on a cluster, as many as it has
    /// slots over the packings. The points tried depend on it, not on the executor or the
    /// threads.
    #[arg(long, default_value_t = 2)]
    batch: usize,
    /// Packings every point runs on (the model's and the ones diagnose measures its scatter
    /// with): the error is their mean, the interval comes from their spread. Default: as
    /// many as the ensemble of the diagnosis it follows (--from, or a diagnose.json in --out)
    /// ended with, else 3.
    #[arg(long)]
    packings: Option<usize>,
    /// Passes over the effects of a joint calibration (two `--with` or more), one turn an
    /// effect each.
    #[arg(long, default_value_t = 2)]
    passes: usize,
    /// Rounds the interval may add after the search, one or two points each on every
    /// packing: a side no point bounds is tried further out, an edge a coarse step set is
    /// halved toward the last point inside. 0 reads the interval from the search's points.
    #[arg(long, default_value_t = sheardem::lab::calibrate::DEFAULT_INTERVAL_ROUNDS)]
    interval_rounds: usize,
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

/// Arguments of `sheardem validate`.
#[derive(Args)]
struct ValidateArgs {
    /// The committed runs, one folder each.
    #[arg(long, default_value = "validation/runs")]
    results: PathBuf,
    /// The document written.
    #[arg(long, default_value = "docs/validation.md")]
    out: PathBuf,
    /// Notes on the rows that are not reproduced, appended to the document.
    #[arg(long, default_value = "validation/notes.md")]
    notes: PathBuf,
    /// A finished shear run to add to the results first (then --name and --scenario).
    #[arg(long, value_name = "RUN")]
    collect: Option<PathBuf>,
    /// Its folder name under the results.
    #[arg(long, requires = "collect")]
    name: Option<String>,
    /// Its scenario as a path under scenarios/ without .toml, e.g. steel/A-1 or
    /// quick/steel/A-1.
    #[arg(long, requires = "collect")]
    scenario: Option<String>,
    /// The machine it ran on, in words (default: this one's CPU and core count).
    #[arg(long, requires = "collect")]
    machine: Option<String>,
    /// The command that made it (default: sheardem run scenarios/SCENARIO.toml with the
    /// run's seed).
    #[arg(long, requires = "collect")]
    command: Option<String>,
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
        Command::Sweep(a) => a.threads,
        Command::Task(a) => a.threads,
        Command::Effects(_) | Command::Compare(_) | Command::Report(_) | Command::Validate(_) => {
            Some(1)
        }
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
use commands::{joint, lab, run, study, tools, validate};

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(a) => run::run(a),
        Command::Prepare(a) => run::prepare(a),
        Command::Synth(a) => lab::synth(a),
        Command::Compare(a) => lab::compare(a),
        Command::Diagnose(a) => lab::diagnose(a),
        Command::Calibrate(a) if a.with.len() > 1 => joint::calibrate(a),
        Command::Calibrate(a) => lab::calibrate(a),
        Command::Report(a) => tools::report(a),
        Command::Effects(a) => tools::effects(a),
        Command::Validate(a) => validate::validate(a),
        Command::Bench(a) => tools::bench(a),
        Command::Sweep(a) => study::sweep(a),
        Command::Task(a) => study::task(a),
    }
}
