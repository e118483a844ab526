//! The consolidated specimens of a study's other packings: one per packing seed, prepared
//! once and kept in the study's folder, so that the scenario as it is and every probe of an
//! effect that acts only during shear shear the same specimen of that packing (an ensemble's
//! members differ by their packing only, and each member's candidates by the effect only).
use crate::error::Result;
use crate::protocol::progress::Progress;
use crate::protocol::shear_test::{self, ConsolidatedSpecimen};
use crate::scenario::shear::ShearScenario;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// One packing's specimen: not made yet, made, or why it could not be.
type Slot = Arc<Mutex<Option<std::result::Result<Arc<ConsolidatedSpecimen>, String>>>>;

/// The specimens of a study's packings other than the model's.
pub(crate) struct Specimens {
    /// The scenario as it is, its own effects configured.
    configured: ShearScenario,
    scenario_dir: PathBuf,
    /// Where their checkpoints are kept.
    dir: PathBuf,
    /// Whether a missing one may be prepared here (a cluster task only loads them: its
    /// driver prepared them before submitting).
    may_prepare: bool,
    /// Another study's specimens, the same up to shear, that a missing one is taken from
    /// (and saved here) before it is prepared.
    from: Option<Arc<Specimens>>,
    slots: Mutex<BTreeMap<u64, Slot>>,
}

impl Specimens {
    pub(crate) fn new(
        configured: ShearScenario,
        scenario_dir: &Path,
        work: &Path,
        may_prepare: bool,
        from: Option<Arc<Specimens>>,
    ) -> Self {
        Self {
            configured,
            scenario_dir: scenario_dir.to_path_buf(),
            dir: work.join("checkpoints"),
            may_prepare,
            from,
            slots: Mutex::new(BTreeMap::new()),
        }
    }

    /// Whether the specimen of `seed` is in memory (made or refused).
    pub(crate) fn known(&self, seed: u64) -> bool {
        let slot = self.slots.lock().unwrap().get(&seed).cloned();
        slot.is_some_and(|s| s.lock().unwrap().is_some())
    }

    /// The consolidated specimen of packing `seed`: from memory, from its checkpoint, or
    /// prepared now (and saved). Two runs asking for one packing at once wait for one
    /// preparation; a packing that cannot be prepared fails every run on it with one error.
    pub(crate) fn get(&self, seed: u64) -> Result<Arc<ConsolidatedSpecimen>> {
        let slot = Arc::clone(self.slots.lock().unwrap().entry(seed).or_default());
        let mut slot = slot.lock().unwrap();
        if slot.is_none() {
            *slot = Some(self.make(seed).map_err(|e| format!("{e:#}")));
        }
        match slot.as_ref().expect("filled above") {
            Ok(s) => Ok(Arc::clone(s)),
            Err(e) => crate::bail!("packing {seed}: {e}"),
        }
    }

    fn make(&self, seed: u64) -> Result<Arc<ConsolidatedSpecimen>> {
        let path = self.dir.join(format!("consolidated-{seed}.ckpt"));
        let fingerprint = self.configured.consolidation_fingerprint(seed);
        let saved = ConsolidatedSpecimen::load(
            self.configured.clone(),
            &self.scenario_dir,
            &path,
            &fingerprint,
        );
        match saved {
            Ok(s) => Ok(Arc::new(s)),
            Err(_) if self.may_prepare && self.from.is_some() => {
                let from = self.from.as_ref().expect("checked above");
                let s = from.get(seed)?;
                s.save(&path, &fingerprint)?;
                Ok(s)
            }
            Err(_) if self.may_prepare => {
                let s = shear_test::consolidate(
                    self.configured.clone(),
                    &self.scenario_dir,
                    Some(seed),
                    &mut Progress::silent(),
                )?;
                s.save(&path, &fingerprint)?;
                Ok(Arc::new(s))
            }
            Err(e) => Err(e),
        }
    }
}
