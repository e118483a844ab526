//! Runs of a scenario with one more effect, scored against measurements: the engine room of
//! `diagnose` and `calibrate`. Effects that act only during shear share the consolidated
//! specimen; the others (friction, rolling resistance, ring coupling) need their own
//! preparation.
use super::compare::{compare, Comparison};
use super::measured::{Measured, Sample};
use crate::effects::{self, Catalogue, Effect};
use crate::protocol::progress::Progress;
use crate::protocol::shear_test::{self, ConsolidatedSpecimen};
use crate::scenario::shear::ShearScenario;
use anyhow::{Context, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// The file in a study run's folder that says what the run was: a run whose file matches is
/// reused when the study runs again into the same output directory.
const RUN_KEY: &str = "run.key";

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
    /// Where probe runs write their files.
    pub work: PathBuf,
    /// Seed override.
    pub seed: Option<u64>,
    /// Channels of the runs already made, by what they ran: a second diagnosis with a wider
    /// catalogue, a calibration after a diagnosis, or the same study against other
    /// measurements ([`Study::with_measured`]) only runs what is new.
    done: Arc<Mutex<BTreeMap<String, Vec<Sample>>>>,
    /// Runs taken from an earlier study in the same output directory.
    reused: Arc<AtomicUsize>,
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
        let mut configured = scenario.clone();
        shear_test::prepare_scenario_with(&mut configured, &catalogue)?;
        std::fs::create_dir_all(work)
            .with_context(|| format!("cannot create {}", work.display()))?;
        // the consolidated specimen is kept in the output directory: a study run again into
        // it starts from there instead of preparing it again
        let checkpoint = work.join("checkpoints").join("consolidated.ckpt");
        let fingerprint = configured.consolidation_fingerprint(seed.unwrap_or(configured.seed));
        let specimen = match ConsolidatedSpecimen::load(
            configured.clone(),
            scenario_dir,
            &checkpoint,
            &fingerprint,
        ) {
            Ok(s) => s,
            Err(_) => {
                let s = shear_test::consolidate(configured, scenario_dir, seed, progress)?;
                s.save(&checkpoint, &fingerprint)?;
                s
            }
        };
        Ok(Self {
            scenario,
            scenario_dir: scenario_dir.to_path_buf(),
            measured,
            catalogue,
            specimen: Arc::new(specimen),
            work: work.to_path_buf(),
            seed,
            done: Arc::new(Mutex::new(BTreeMap::new())),
            reused: Arc::new(AtomicUsize::new(0)),
        })
    }

    /// The same model against other measurements, its new runs under `work`: the runs
    /// already made (they do not depend on the data) are scored again, not run again.
    pub fn with_measured(&self, measured: Measured, work: &Path) -> Result<Self> {
        std::fs::create_dir_all(work)
            .with_context(|| format!("cannot create {}", work.display()))?;
        Ok(Self {
            scenario: self.scenario.clone(),
            scenario_dir: self.scenario_dir.clone(),
            measured,
            catalogue: self.catalogue.clone(),
            specimen: Arc::clone(&self.specimen),
            work: work.to_path_buf(),
            seed: self.seed,
            done: Arc::clone(&self.done),
            reused: Arc::clone(&self.reused),
        })
    }

    /// The scenario's own effects, freshly made.
    fn own_effects(&self, sc: &ShearScenario) -> Result<Vec<Box<dyn Effect>>> {
        self.catalogue.from_scenario(&sc.effects)
    }

    /// Names of the effects the scenario already has.
    pub fn present(&self) -> Vec<String> {
        self.scenario.effects.keys().cloned().collect()
    }

    /// Run with `effect` (None: the scenario as it is) at `params`, in sub-folder `tag`.
    pub fn score(
        &self,
        effect: Option<&str>,
        params: &BTreeMap<String, f64>,
        tag: &str,
    ) -> Result<Scored> {
        self.once(format!("{effect:?} {params:?}"), tag, || {
            self.score_new(effect, params, tag)
        })
    }

    /// A run's channels from the record, or from a finished run of the same study in
    /// sub-folder `tag` (a study run again into the same output directory), or run now and
    /// recorded; scored against the measurements.
    fn once(
        &self,
        key: String,
        tag: &str,
        run: impl FnOnce() -> Result<PathBuf>,
    ) -> Result<Scored> {
        let known = self.done.lock().unwrap().get(&key).cloned();
        let samples = match known {
            Some(s) => s,
            None => {
                let s = match self.finished(&key, tag) {
                    Some(s) => {
                        self.reused.fetch_add(1, Ordering::Relaxed);
                        s
                    }
                    None => {
                        let dir = run()?;
                        let s = super::synth::read_run(&dir)?;
                        crate::output::write_atomic(
                            &dir.join(RUN_KEY),
                            self.run_key(&key).as_bytes(),
                        )?;
                        s
                    }
                };
                self.done.lock().unwrap().insert(key, s.clone());
                s
            }
        };
        Ok(self.scored(samples))
    }

    /// What identifies a run of this study: what it ran, the scenario as written, the
    /// model's packing seed.
    fn run_key(&self, key: &str) -> String {
        format!("{key}\nseed {}\n{:?}\n", self.model_seed(), self.scenario)
    }

    /// The channels of a run that finished in sub-folder `tag` with the same key.
    fn finished(&self, key: &str, tag: &str) -> Option<Vec<Sample>> {
        let dir = self.work.join(tag);
        let written = std::fs::read_to_string(dir.join(RUN_KEY)).ok()?;
        if written != self.run_key(key) {
            return None;
        }
        super::synth::read_run(&dir).ok()
    }

    /// How many runs of this study were taken from an earlier one in its output directory.
    pub fn reused(&self) -> usize {
        self.reused.load(Ordering::Relaxed)
    }

    fn score_new(
        &self,
        effect: Option<&str>,
        params: &BTreeMap<String, f64>,
        tag: &str,
    ) -> Result<PathBuf> {
        let out = self.work.join(tag);
        crate::output::prepare_dir(&out, true)?;
        let mut progress = Progress::silent();
        let sim_dir = match effect {
            None => {
                shear_test::shear(
                    &self.specimen,
                    self.own_effects(&self.scenario)?,
                    &out,
                    &mut progress,
                )?;
                out.clone()
            }
            Some(name) => {
                let info = self
                    .catalogue
                    .info(name)
                    .with_context(|| format!("unknown effect `{name}`"))?;
                let mut table = toml::Table::new();
                for (k, v) in params {
                    table.insert(k.clone(), toml::Value::Float(*v));
                }
                let mut sc = self.scenario.clone();
                sc.effects
                    .insert(name.to_string(), toml::Value::Table(table));
                if info.shear_only {
                    // same consolidated specimen, one more effect in shear
                    let list = self.own_effects(&sc)?;
                    for e in &list {
                        e.configure(&mut sc)?;
                    }
                    shear_test::shear(&self.specimen, list, &out, &mut progress)?;
                } else {
                    let list = shear_test::prepare_scenario_with(&mut sc, &self.catalogue)?;
                    let run = shear_test::ShearRun {
                        scenario: sc,
                        scenario_dir: &self.scenario_dir,
                        out: &out,
                        seed: self.seed,
                        progress,
                        checkpoint: None,
                        resume: false,
                    };
                    shear_test::run(run, list)?;
                }
                out.clone()
            }
        };
        Ok(sim_dir)
    }

    /// The scenario as it is, prepared from another packing seed (its own preparation and
    /// consolidation), in sub-folder `tag`.
    pub fn score_packing(&self, seed: u64, tag: &str) -> Result<Scored> {
        self.once(format!("packing {seed}"), tag, || {
            self.score_packing_new(seed, tag)
        })
    }

    fn score_packing_new(&self, seed: u64, tag: &str) -> Result<PathBuf> {
        let out = self.work.join(tag);
        crate::output::prepare_dir(&out, true)?;
        let mut sc = self.scenario.clone();
        let list = shear_test::prepare_scenario_with(&mut sc, &self.catalogue)?;
        let run = shear_test::ShearRun {
            scenario: sc,
            scenario_dir: &self.scenario_dir,
            out: &out,
            seed: Some(seed),
            progress: Progress::silent(),
            checkpoint: None,
            resume: false,
        };
        shear_test::run(run, list)?;
        Ok(out)
    }

    /// The packing seed the model runs with.
    pub fn model_seed(&self) -> u64 {
        self.seed.unwrap_or(self.scenario.seed)
    }

    fn scored(&self, samples: Vec<Sample>) -> Scored {
        let sim = Measured {
            samples,
            meta: self.measured.meta.clone(),
        };
        let comparison = compare(&self.measured, &sim);
        Scored {
            error: comparison.error,
            comparison,
            samples: sim.samples,
        }
    }

    /// The error one packing of the model scores against another, as if it were the
    /// measurements: how far apart two specimens of the same model are.
    pub fn distance(&self, a: &Scored, b: &Scored) -> f64 {
        let as_measured = |s: &Scored| Measured {
            samples: s.samples.clone(),
            meta: self.measured.meta.clone(),
        };
        compare(&as_measured(a), &as_measured(b)).error
    }
}

/// Run `f(index, item)` on every item, spread over as many workers as rayon has threads: each
/// worker takes the next item when its last run ends, the costliest first (`cost`, larger
/// first; equal costs in the items' order), and runs it on a one-thread pool of its own, so
/// that no run's engine waits on another's steps and no long run is left for the end. The
/// results come back in the items' order; each run's numbers are the same bits as on any
/// number of threads.
pub fn run_all<T: Sync, R: Send>(
    items: &[T],
    cost: impl Fn(&T) -> u32,
    f: impl Fn(usize, &T) -> R + Sync,
) -> Vec<R> {
    let workers = rayon::current_num_threads().min(items.len());
    if workers <= 1 {
        return items.iter().enumerate().map(|(i, x)| f(i, x)).collect();
    }
    let mut order: Vec<usize> = (0..items.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(cost(&items[i])));
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<R>>> = items.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .build()
                    .expect("a one-thread pool");
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&i) = order.get(k) else { break };
                    let r = pool.install(|| f(i, &items[i]));
                    *slots[i].lock().unwrap() = Some(r);
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|m| m.into_inner().unwrap().expect("every item was run"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::run_all;

    #[test]
    fn run_all_runs_each_item_once_and_returns_them_in_order() {
        let items: Vec<u32> = (0..40).collect();
        let ran = std::sync::Mutex::new(Vec::new());
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let out = pool.install(|| {
            run_all(
                &items,
                |x| x % 3,
                |i, x| {
                    ran.lock().unwrap().push(*x);
                    // each run has a pool of one thread
                    (i as u32 * x, rayon::current_num_threads())
                },
            )
        });
        let squares: Vec<u32> = out.iter().map(|o| o.0).collect();
        assert_eq!(squares, items.iter().map(|x| x * x).collect::<Vec<_>>());
        assert!(out.iter().all(|o| o.1 == 1));
        let mut ran = ran.into_inner().unwrap();
        // the costliest (x % 3 == 2) are taken first, by two workers
        assert!(ran[..2].iter().all(|x| x % 3 == 2), "{ran:?}");
        ran.sort();
        assert_eq!(ran, items);
    }
}
