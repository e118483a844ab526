//! Every key of a simple-shear scenario checked once, a section at a time, before anything
//! runs; the contact laws are checked by building them, as the run will.
use super::shear::{
    ConsolidationSpec, MeasurementSpec, PreparationSpec, ShearScenario, ShearSpec,
    CAP_FRICTION_RANGE, RING_FRICTION_RANGE,
};
use super::simulation::Kind;
use crate::error::{bail, Result};

impl ShearScenario {
    /// The shear stage's timestep (its own, or `simulation.dt_s`) against the specimen's
    /// critical step (by the rule of `simulation.dt_s`): checked before the preparation and
    /// again when a prepared specimen is sheared. `critical` is the consolidated specimen's;
    /// the shear's mass scaling changes it by the square root of
    /// [`ShearScenario::shear_mass_ratio`], so a shear lighter than the specimen is checked
    /// even at the scenario's step.
    pub fn check_shear_timestep(&self, critical: f64) -> Result<()> {
        let (key, dt) = match self.shear.dt_s {
            Some(dt) => ("shear.dt_s", dt),
            None => ("simulation.dt_s", self.simulation.dt_s),
        };
        self.simulation
            .check_stage_timestep(key, dt, critical * self.shear_mass_ratio().sqrt())
    }

    /// The shear stage's mass scaling: `shear.density_scaling`, or the one of all stages.
    pub fn shear_density_scaling(&self) -> f64 {
        self.shear
            .density_scaling
            .unwrap_or_else(|| self.simulation.density_scaling())
    }

    /// How many times heavier the grains are in shear than in the consolidated specimen.
    pub fn shear_mass_ratio(&self) -> f64 {
        self.shear_density_scaling() / self.simulation.density_scaling()
    }

    /// Check every section; the first key out of its range is named.
    pub fn validate(&self) -> Result<()> {
        self.simulation.validate(Kind::Shear)?;
        self.measurement.validate()?;
        self.preparation.validate()?;
        // the guard's own limits first: the expansion's gate is compared with its speed
        let (gate, guard) = (
            self.preparation.expansion_max_speed_m_s,
            self.simulation.max_speed_m_s,
        );
        if !(gate > 0.0 && gate <= guard) {
            bail!(
                "preparation.expansion_max_speed_m_s = {gate} must be positive and at most the runaway guard's \
                 simulation.max_speed_m_s = {guard}"
            );
        }
        for (key, v, (lo, hi)) in [
            ("cap_friction", self.device.cap_friction, CAP_FRICTION_RANGE),
            (
                "ring_friction",
                self.device.ring_friction,
                RING_FRICTION_RANGE,
            ),
        ] {
            if !(v >= lo && v <= hi) {
                bail!("device.{key} = {v} must be in [{lo}, {hi}]");
            }
        }
        self.consolidation.validate()?;
        self.shear.validate()?;
        let materials = self
            .materials
            .iter()
            .map(|m| m.material())
            .collect::<Result<Vec<_>>>()?;
        self.contact.interactions(&materials, &[])?;
        Ok(())
    }
}

impl MeasurementSpec {
    fn validate(&self) -> Result<()> {
        let m = self;
        for (v, k) in [
            (m.ms1_diameter_d50, "ms1_diameter_d50"),
            (m.ms_diameter_d50, "ms_diameter_d50"),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                bail!("measurement.{k} = {v} must be a positive number of D50");
            }
        }
        if !(m.clearance_d50 >= 0.0 && m.clearance_d50.is_finite()) {
            bail!(
                "measurement.clearance_d50 = {} must be >= 0",
                m.clearance_d50
            );
        }
        if !(m.inner_circle_fraction >= 0.0 && m.inner_circle_fraction <= 1.0) {
            bail!(
                "measurement.inner_circle_fraction = {} must be in [0, 1]",
                m.inner_circle_fraction
            );
        }
        Ok(())
    }
}

impl PreparationSpec {
    fn validate(&self) -> Result<()> {
        let p = self;
        if !(p.initial_radius_fraction > 0.0 && p.initial_radius_fraction <= 1.0) {
            bail!(
                "preparation.initial_radius_fraction = {} must be in (0, 1]",
                p.initial_radius_fraction
            );
        }
        if p.expansion_stages == 0 {
            bail!("preparation.expansion_stages must be at least 1");
        }
        if !(p.friction >= 0.0) || !p.mu_r.is_none_or(|m| m >= 0.0 && m.is_finite()) {
            bail!("preparation.friction and preparation.mu_r must be >= 0");
        }
        if !(0.0..1.0).contains(&p.local_damping) {
            bail!(
                "preparation.local_damping = {} must be in [0, 1)",
                p.local_damping
            );
        }
        Ok(())
    }
}

impl ConsolidationSpec {
    fn validate(&self) -> Result<()> {
        let c = self;
        if !(c.sigma_v_kpa > 0.0) {
            bail!(
                "consolidation.sigma_v_kpa = {} must be positive",
                c.sigma_v_kpa
            );
        }
        if c.increments == 0 {
            bail!("consolidation.increments must be at least 1");
        }
        if !matches!(c.servo.as_str(), "pfc" | "pid") {
            bail!(
                "consolidation.servo = \"{}\" is unknown (expected pfc or pid)",
                c.servo
            );
        }
        if !(c.servo_gain > 0.0 && c.servo_gain <= 1.0) {
            bail!(
                "consolidation.servo_gain = {} must be in (0, 1]",
                c.servo_gain
            );
        }
        if !(c.tolerance > 0.0) || c.max_tries == 0 {
            bail!("consolidation.tolerance must be positive and max_tries at least 1");
        }
        Ok(())
    }
}

impl ShearSpec {
    fn validate(&self) -> Result<()> {
        let sh = self;
        match sh.mode.as_str() {
            "monotonic" => {}
            "cyclic" => match sh.csr {
                Some(x) if x > 0.0 => {}
                _ => bail!("shear.csr must be given and positive for shear.mode = \"cyclic\""),
            },
            other => bail!("shear.mode = \"{other}\" is unknown (expected monotonic or cyclic)"),
        }
        if !(sh.velocity_m_s > 0.0) {
            bail!("shear.velocity_m_s = {} must be positive", sh.velocity_m_s);
        }
        if !(sh.servo_gain > 0.0 && sh.servo_gain <= 1.0) {
            bail!("shear.servo_gain = {} must be in (0, 1]", sh.servo_gain);
        }
        if !(sh.target_strain_pct > 0.0) || !(sh.output_interval_strain_pct > 0.0) {
            bail!("shear.target_strain_pct and shear.output_interval_strain_pct must be positive");
        }
        if let Some(dt) = sh.dt_s {
            if !(dt > 0.0) || !dt.is_finite() {
                bail!("shear.dt_s = {dt} must be a positive time (s)");
            }
        }
        if let Some(d) = sh.density_scaling {
            super::simulation::density_scaling("shear.density_scaling", d)?;
        }
        Ok(())
    }
}
