//! Runs of a scenario with one more effect, scored against measurements: the engine room of
//! `diagnose` and `calibrate`. Effects that act only during shear share the consolidated
//! specimen; the others (friction, rolling resistance, ring coupling) need their own
//! preparation.
use super::compare::{compare, Comparison};
use super::executor::Executor;
use super::measured::{Measured, Sample};
pub use super::plan::StudyRun;
use super::plan::StudySource;
use super::pool::run_all;
use super::rings::RingSample;
use super::specimens::Specimens;
use super::synth::RunLog;
use crate::effects::{self, Catalogue, Effect};
use crate::error::{Context, Result};
use crate::protocol::progress::Progress;
use crate::protocol::shear_test::{self, ConsolidatedSpecimen};
use crate::scenario::shear::ShearScenario;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicUsize;
use std::sync::{Arc, Mutex, OnceLock};

/// The file in a study run's folder that says what the run was: a run whose file matches is
/// reused when the study runs again into the same output directory.
pub(super) const RUN_KEY: &str = "run.key";

/// The file in a run's folder that says which run a cluster task's checkpoints belong to.
pub(super) const TASK_KEY: &str = "task.key";

/// The step between the packing seeds of an ensemble.
pub const PACKING_STRIDE: u64 = 7919;

/// What every probe of one study shares.
pub struct Study {
    /// The scenario as written (its own effects not yet configured).
    pub scenario: ShearScenario,
    /// Directory of the scenario file.
    pub scenario_dir: PathBuf,
    /// The measurements.
    pub measured: Measured,
    /// The catalogue.
    pub catalogue: Catalogue,
    /// The consolidated specimen of the scenario as it is.
    pub specimen: Arc<ConsolidatedSpecimen>,
    /// The consolidated specimens of its other packings (ensembles, the scatter).
    pub(super) specimens: Arc<Specimens>,
    /// Where probe runs write their files.
    pub work: PathBuf,
    /// Seed override.
    pub seed: Option<u64>,
    /// Channels of the runs already made, by what they ran: a second diagnosis with a wider
    /// catalogue, a calibration after a diagnosis, or the same study against other
    /// measurements ([`Study::with_measured`]) only runs what is new.
    pub(super) done: Arc<Mutex<BTreeMap<String, RunLog>>>,
    /// The folder each of those runs is in (another study's, for runs it shares).
    pub(super) made_in: Arc<Mutex<BTreeMap<String, PathBuf>>>,
    /// The runs an earlier study left in any sub-folder of `work`, by what they ran (their
    /// `run.key`), read the first time a run is not found in its own sub-folder.
    pub(super) earlier: Arc<OnceLock<BTreeMap<String, PathBuf>>>,
    /// One gate a run key, held while the run is made: two studies that share their runs
    /// ([`Study::with_measured`]) and ask for one run at once make it once, the second
    /// waiting for the first.
    pub(super) making: Arc<Mutex<BTreeMap<String, Arc<Mutex<()>>>>>,
    /// Runs taken from an earlier study in the same output directory.
    pub(super) reused: Arc<AtomicUsize>,
    /// Runs whose cluster task failed, with the task's error.
    pub(super) failed: Arc<Mutex<BTreeMap<String, String>>>,
    /// Where the runs go.
    pub(super) executor: Executor,
    /// The scenario file, overrides and measurements the study was made from: what a
    /// cluster task needs to make the study's runs.
    pub(super) source: Option<StudySource>,
    /// What the cluster did: jobs submitted and tasks submitted again.
    pub(super) cluster: Arc<Mutex<ClusterLog>>,
    /// Effects the model has through its keys rather than its `[effects]` (a knob an earlier
    /// step of a diagnosis named, at its estimate): a diagnosis does not probe them again.
    pub named: Vec<String>,
}

/// What a study's runs on a cluster went through.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ClusterLog {
    /// The job arrays submitted (or found running from an earlier driver), in order.
    pub jobs: Vec<u64>,
    /// Tasks submitted again after ending without a result.
    pub resubmitted_tasks: usize,
}

/// One scored run.
#[derive(Debug, Clone)]
pub struct Scored {
    /// Error against the measurements.
    pub error: f64,
    /// The comparison.
    pub comparison: Comparison,
    /// The run's own channels, as a laboratory would log them.
    pub samples: Vec<Sample>,
    /// The run's thin rings' displacements (none for a shear box).
    pub rings: Vec<RingSample>,
}

impl Study {
    /// Prepare and consolidate the scenario as it is, with the built-in catalogue.
    pub fn new(
        scenario: ShearScenario,
        scenario_dir: &Path,
        measured: Measured,
        work: &Path,
        seed: Option<u64>,
        progress: &mut Progress,
    ) -> Result<Self> {
        Self::with_catalogue(
            scenario,
            scenario_dir,
            measured,
            work,
            seed,
            effects::builtin(),
            progress,
        )
    }

    /// [`Study::new`] with another catalogue: the built-in effects plus a user's own, which
    /// diagnose then probes and calibrate can fit like any other.
    pub fn with_catalogue(
        scenario: ShearScenario,
        scenario_dir: &Path,
        measured: Measured,
        work: &Path,
        seed: Option<u64>,
        catalogue: Catalogue,
        progress: &mut Progress,
    ) -> Result<Self> {
        std::fs::create_dir_all(work)
            .with_context(|| format!("cannot create {}", work.display()))?;
        Self::open(
            scenario,
            scenario_dir,
            measured,
            work,
            seed,
            catalogue,
            Some(progress),
        )
    }

    /// The study rebuilt by a cluster task: the consolidated specimen must be the one the
    /// driver saved in `work` (a task never prepares it: many tasks would at once).
    pub fn from_saved(
        scenario: ShearScenario,
        scenario_dir: &Path,
        measured: Measured,
        work: &Path,
        seed: Option<u64>,
        catalogue: Catalogue,
    ) -> Result<Self> {
        Self::open(
            scenario,
            scenario_dir,
            measured,
            work,
            seed,
            catalogue,
            None,
        )
        .context("the study's consolidated specimen, which its driver saves before any task starts")
    }

    /// The study with the consolidated specimen kept in `work` (a study run again into it
    /// starts from there), or, given `prepare`, one prepared now and kept there.
    fn open(
        scenario: ShearScenario,
        scenario_dir: &Path,
        measured: Measured,
        work: &Path,
        seed: Option<u64>,
        catalogue: Catalogue,
        prepare: Option<&mut Progress>,
    ) -> Result<Self> {
        let mut configured = scenario.clone();
        shear_test::prepare_scenario_with(&mut configured, &catalogue)?;
        let checkpoint = work.join("checkpoints").join("consolidated.ckpt");
        let fingerprint = configured.consolidation_fingerprint(seed.unwrap_or(configured.seed));
        let saved =
            ConsolidatedSpecimen::load(configured.clone(), scenario_dir, &checkpoint, &fingerprint);
        let may_prepare = prepare.is_some();
        let specimen = match (saved, prepare) {
            (Ok(s), _) => s,
            (Err(_), Some(progress)) => {
                let s = shear_test::consolidate(configured.clone(), scenario_dir, seed, progress)?;
                s.save(&checkpoint, &fingerprint)?;
                s
            }
            (Err(e), None) => return Err(e),
        };
        let specimens = Specimens::new(configured, scenario_dir, work, may_prepare, None);
        Ok(Self::fresh(
            (scenario, scenario_dir, measured, catalogue),
            Arc::new(specimen),
            Arc::new(specimens),
            work,
            seed,
        ))
    }

    /// A study of `model` (scenario, its folder, measurements, catalogue) on these
    /// consolidated specimens, none of its runs made yet.
    pub(super) fn fresh(
        model: (ShearScenario, &Path, Measured, Catalogue),
        specimen: Arc<ConsolidatedSpecimen>,
        specimens: Arc<Specimens>,
        work: &Path,
        seed: Option<u64>,
    ) -> Self {
        let (scenario, scenario_dir, measured, catalogue) = model;
        Self {
            scenario,
            scenario_dir: scenario_dir.to_path_buf(),
            measured,
            catalogue,
            specimen,
            specimens,
            work: work.to_path_buf(),
            seed,
            done: Arc::new(Mutex::new(BTreeMap::new())),
            made_in: Arc::new(Mutex::new(BTreeMap::new())),
            earlier: Arc::default(),
            making: Arc::default(),
            reused: Arc::new(AtomicUsize::new(0)),
            failed: Arc::new(Mutex::new(BTreeMap::new())),
            executor: Executor::Local,
            source: None,
            cluster: Arc::new(Mutex::new(ClusterLog::default())),
            named: Vec::new(),
        }
    }

    /// The study with its runs going to `executor`; `source` says where its model and
    /// measurements come from (the Slurm executor needs it).
    pub fn with_executor(mut self, executor: Executor, source: Option<StudySource>) -> Self {
        self.executor = executor;
        self.source = source;
        self
    }

    /// What the study's runs on a cluster went through (nothing for local runs).
    pub fn cluster_log(&self) -> Option<ClusterLog> {
        match self.executor {
            Executor::Local => None,
            Executor::Slurm(_) => Some(self.cluster.lock().unwrap().clone()),
        }
    }

    /// The same model against other measurements, its new runs under `work` (on this
    /// machine): the runs already made (they do not depend on the data) are scored again,
    /// not run again.
    pub fn with_measured(&self, measured: Measured, work: &Path) -> Result<Self> {
        std::fs::create_dir_all(work)
            .with_context(|| format!("cannot create {}", work.display()))?;
        Ok(Self {
            scenario: self.scenario.clone(),
            scenario_dir: self.scenario_dir.clone(),
            measured,
            catalogue: self.catalogue.clone(),
            specimen: Arc::clone(&self.specimen),
            specimens: Arc::clone(&self.specimens),
            work: work.to_path_buf(),
            seed: self.seed,
            done: Arc::clone(&self.done),
            made_in: Arc::clone(&self.made_in),
            earlier: Arc::default(),
            making: Arc::clone(&self.making),
            reused: Arc::clone(&self.reused),
            failed: Arc::clone(&self.failed),
            // its new runs are made here: a cluster's tasks would need the specimen and the
            // measurements in files of their own
            executor: Executor::Local,
            source: None,
            cluster: Arc::clone(&self.cluster),
            named: self.named.clone(),
        })
    }

    /// The scenario's own effects, freshly made.
    fn own_effects(&self, sc: &ShearScenario) -> Result<Vec<Box<dyn Effect>>> {
        self.catalogue.from_scenario(&sc.effects)
    }

    /// Names of the effects the model already has: its scenario's `[effects]` and those
    /// [`Study::named`].
    pub fn present(&self) -> Vec<String> {
        let mut v: Vec<String> = self.scenario.effects.keys().cloned().collect();
        for n in &self.named {
            if !v.contains(n) {
                v.push(n.clone());
            }
        }
        v
    }

    /// Run with `effect` (None: the scenario as it is) at `params`, in sub-folder `tag`.
    pub fn score(
        &self,
        effect: Option<&str>,
        params: &BTreeMap<String, f64>,
        tag: &str,
    ) -> Result<Scored> {
        let run = match effect {
            None => StudyRun::AsIs { tag: tag.into() },
            Some(e) => StudyRun::Probe {
                effect: e.into(),
                params: params.clone(),
                tag: tag.into(),
                seed: None,
            },
        };
        self.score_run(&run)
    }

    /// `effect` at `params` (None: the scenario as it is) on the first `k` packings of the
    /// ensemble, in sub-folders `TAG` and `TAG-packing-SEED`: each packing's score, in the
    /// order of [`Study::ensemble_seeds`].
    pub fn score_ensemble(
        &self,
        effect: Option<&str>,
        params: &BTreeMap<String, f64>,
        k: usize,
        tag: &str,
    ) -> Vec<Result<Scored>> {
        let runs: Vec<StudyRun> = self
            .ensemble_seeds(k)
            .into_iter()
            .map(|s| self.run_on(effect, params, tag, s))
            .collect();
        self.run_batch(&runs)
    }

    /// The run of `effect` at `params` (None: the scenario as it is) on packing `seed`: in
    /// sub-folder `tag` on the model's packing, `TAG-packing-SEED` on another (the scenario
    /// as it is there is that packing's `packing-SEED`).
    pub fn run_on(
        &self,
        effect: Option<&str>,
        params: &BTreeMap<String, f64>,
        tag: &str,
        seed: u64,
    ) -> StudyRun {
        let other = (seed != self.model_seed()).then_some(seed);
        match (effect, other) {
            (None, None) => StudyRun::AsIs { tag: tag.into() },
            (None, Some(seed)) => StudyRun::Packing { seed },
            (Some(e), _) => StudyRun::Probe {
                effect: e.into(),
                params: params.clone(),
                tag: match other {
                    None => tag.into(),
                    Some(s) => format!("{tag}-packing-{s}"),
                },
                seed: other,
            },
        }
    }

    /// One run, made on this machine unless it was made before; scored.
    pub fn score_run(&self, run: &StudyRun) -> Result<Scored> {
        self.once(run, || self.make(run, false))
    }

    /// The runs of one round, made where the study's executor puts them, scored in their
    /// order: on this machine's pool (the ones that prepare a specimen of their own first), or
    /// as one Slurm job array whose tasks write the same files.
    pub fn run_batch(&self, runs: &[StudyRun]) -> Vec<Result<Scored>> {
        // the other packings' specimens first, each prepared once, here: a cluster's tasks
        // and the pool's runs then only shear them
        let mut seeds: Vec<u64> = runs
            .iter()
            .filter(|r| self.shears_shared(r))
            .filter_map(|r| r.packing())
            .filter(|s| *s != self.model_seed() && !self.specimens.known(*s))
            .collect();
        seeds.sort_unstable();
        seeds.dedup();
        run_all(&seeds, |_| 1, |_, s| self.specimens.get(*s).map(|_| ()));
        if let Executor::Slurm(opts) = &self.executor {
            if let Err(e) = self.on_cluster(opts, runs) {
                let why = format!("{e:#}");
                return runs
                    .iter()
                    .map(|_| Err(crate::input_error!("{why}")))
                    .collect();
            }
        }
        run_all(
            runs,
            |r| !self.shears_shared(r) as u32,
            |_, r| self.score_run(r),
        )
    }

    /// Whether `run` shears a consolidated specimen the study keeps (the scenario as it is on
    /// any packing, an effect that acts only during shear), instead of preparing its own.
    fn shears_shared(&self, run: &StudyRun) -> bool {
        match run {
            StudyRun::AsIs { .. } | StudyRun::Packing { .. } => true,
            StudyRun::Probe { effect, .. } => {
                self.catalogue.info(effect).is_some_and(|i| i.shear_only)
            }
        }
    }

    /// The consolidated specimen of packing `seed` (`None`: the model's).
    fn specimen_of(&self, seed: Option<u64>) -> Result<Arc<ConsolidatedSpecimen>> {
        match seed {
            Some(s) if s != self.model_seed() => self.specimens.get(s),
            _ => Ok(Arc::clone(&self.specimen)),
        }
    }

    /// Make `run` into its sub-folder; `resumable`: with checkpoints, going on from an
    /// earlier attempt's (a cluster task's way; the result is the same).
    pub(super) fn make(&self, run: &StudyRun, resumable: bool) -> Result<PathBuf> {
        let out = self.work.join(run.tag());
        crate::output::prepare_dir(&out, true)?;
        let (sc, seed, list) = match run {
            StudyRun::AsIs { .. } | StudyRun::Packing { .. } => {
                let list = self.own_effects(&self.scenario)?;
                return self.shear_shared(list, &out, run, resumable);
            }
            StudyRun::Probe {
                effect,
                params,
                seed,
                ..
            } => {
                let info = self
                    .catalogue
                    .info(effect)
                    .with_context(|| format!("unknown effect `{effect}`"))?;
                let mut table = toml::Table::new();
                for (k, v) in params {
                    table.insert(k.clone(), toml::Value::Float(*v));
                }
                let mut sc = self.scenario.clone();
                if info.is_knob() {
                    // a knob sets its scenario keys, as the scenario file would
                    let knob = self
                        .catalogue
                        .make(effect, &table)?
                        .context("a probe is switched on")?;
                    knob.configure(&mut sc)
                        .with_context(|| format!("effects.{effect}"))?;
                } else {
                    sc.effects
                        .insert(effect.to_string(), toml::Value::Table(table));
                }
                if info.shear_only {
                    // same consolidated specimen, one more effect in shear
                    let list = self.own_effects(&sc)?;
                    for e in &list {
                        e.configure(&mut sc)?;
                    }
                    return self.shear_shared(list, &out, run, resumable);
                }
                let list = shear_test::prepare_scenario_with(&mut sc, &self.catalogue)?;
                (sc, seed.or(self.seed), list)
            }
        };
        let checkpoint = resumable.then(|| {
            let fp = sc.consolidation_fingerprint(seed.unwrap_or(sc.seed));
            (out.join("checkpoints").join("consolidated.ckpt"), fp)
        });
        let shear_run = shear_test::ShearRun {
            scenario: sc,
            scenario_dir: &self.scenario_dir,
            out: &out,
            seed,
            progress: Progress::silent(),
            checkpoint,
            resume: resumable,
        };
        shear_test::run(shear_run, list)?;
        Ok(out)
    }

    /// Shear the study's consolidated specimen of the run's packing with `list` into `out`.
    fn shear_shared(
        &self,
        list: Vec<Box<dyn Effect>>,
        out: &Path,
        run: &StudyRun,
        resumable: bool,
    ) -> Result<PathBuf> {
        let specimen = self.specimen_of(run.packing())?;
        let mut progress = Progress::silent();
        if resumable {
            let fingerprint = self.run_key(&run.key());
            shear_test::shear_resumable(
                &specimen,
                list,
                out,
                &mut progress,
                &self.scenario_dir,
                &fingerprint,
            )?;
        } else {
            shear_test::shear(&specimen, list, out, &mut progress)?;
        }
        Ok(out.to_path_buf())
    }

    /// The scenario as it is, prepared from another packing seed (its own preparation and
    /// consolidation), in sub-folder `packing-SEED`.
    pub fn score_packing(&self, seed: u64) -> Result<Scored> {
        self.score_run(&StudyRun::Packing { seed })
    }

    /// The packing seed the model runs with.
    pub fn model_seed(&self) -> u64 {
        self.seed.unwrap_or(self.scenario.seed)
    }

    /// The packing seeds of an ensemble of `k`: the model's, then one every
    /// [`PACKING_STRIDE`] (diagnose's scatter packings are the second and third).
    pub fn ensemble_seeds(&self, k: usize) -> Vec<u64> {
        (0..k as u64)
            .map(|i| self.model_seed().wrapping_add(i * PACKING_STRIDE))
            .collect()
    }

    pub(super) fn scored(&self, log: RunLog) -> Scored {
        let sim = Measured {
            samples: log.samples,
            rings: log.rings,
            meta: self.measured.meta.clone(),
        };
        let comparison = compare(&self.measured, &sim);
        Scored {
            error: comparison.error,
            comparison,
            samples: sim.samples,
            rings: sim.rings,
        }
    }

    /// The mean distance between every two of `packings`: the scatter between packings.
    pub fn scatter(&self, packings: &[Scored]) -> f64 {
        let mut pairs = Vec::new();
        for i in 0..packings.len() {
            for j in i + 1..packings.len() {
                pairs.push(self.distance(&packings[i], &packings[j]));
            }
        }
        pairs.iter().sum::<f64>() / pairs.len() as f64
    }

    /// The error one packing of the model scores against another, as if it were the
    /// measurements: how far apart two specimens of the same model are, on the channels the
    /// measurements have (K and the rings only where they log them).
    pub fn distance(&self, a: &Scored, b: &Scored) -> f64 {
        compare(&self.as_simulated(a), &self.as_simulated(b)).error
    }

    /// A run's channels as the measurements log them: K and the rings only where they do.
    pub fn as_simulated(&self, s: &Scored) -> Measured {
        let with_k = self.measured.has_k();
        let with_rings = !self.measured.rings.is_empty();
        Measured {
            samples: s
                .samples
                .iter()
                .map(|x| Sample {
                    k: x.k.filter(|_| with_k),
                    ..*x
                })
                .collect(),
            rings: if with_rings {
                s.rings.clone()
            } else {
                Vec::new()
            },
            meta: self.measured.meta.clone(),
        }
    }
}
