//! The study of the scenario with more effects, on top of a study of it: the next step of a
//! diagnosis of several effects. Where the effects added act only during shear, it shears
//! the first study's consolidated specimens instead of preparing its own.
use super::probe::Study;
use super::specimens::Specimens;
use crate::error::{Context, Result};
use crate::protocol::progress::Progress;
use crate::protocol::shear_test;
use crate::scenario::shear::ShearScenario;
use std::path::Path;
use std::sync::Arc;

impl Study {
    /// The scenario with effects that act only during shear added to this study's (the
    /// effects a diagnosis named, at their estimates): its study shears this study's
    /// consolidated specimens, none prepared again, and keeps copies of them in its own
    /// `work` for a cluster task or a study made again there. A scenario that changes
    /// anything before shear is prepared and consolidated anew, as [`Study::new`] does.
    pub fn on_top(
        &self,
        scenario: ShearScenario,
        work: &Path,
        progress: &mut Progress,
    ) -> Result<Self> {
        let mut configured = scenario.clone();
        shear_test::prepare_scenario_with(&mut configured, &self.catalogue)?;
        let seed = self.model_seed();
        let before_shear = |sc: &ShearScenario| {
            let mut sc = sc.clone();
            sc.effects
                .retain(|name, _| !self.catalogue.info(name).is_some_and(|i| i.shear_only));
            sc.consolidation_fingerprint(seed)
        };
        if before_shear(&configured) != before_shear(self.specimen.scenario()) {
            return Self::with_catalogue(
                scenario,
                &self.scenario_dir,
                self.measured.clone(),
                work,
                self.seed,
                self.catalogue.clone(),
                progress,
            );
        }
        let fingerprint = configured.consolidation_fingerprint(seed);
        std::fs::create_dir_all(work.join("checkpoints"))
            .with_context(|| format!("cannot create {}", work.display()))?;
        self.specimen.save(
            &work.join("checkpoints").join("consolidated.ckpt"),
            &fingerprint,
        )?;
        let specimens = Specimens::new(
            configured,
            &self.scenario_dir,
            work,
            true,
            Some(Arc::clone(&self.specimens)),
        );
        Ok(Self::fresh(
            (
                scenario,
                &self.scenario_dir,
                self.measured.clone(),
                self.catalogue.clone(),
            ),
            Arc::clone(&self.specimen),
            Arc::new(specimens),
            work,
            self.seed,
        ))
    }
}
