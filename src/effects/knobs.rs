//! The calibration knobs' effects: each sets its scenario keys on the typed scenario, as the
//! scenario file would (`EffectInfo::keys` says which).
use super::Effect;
use crate::error::{bail, Result};
use crate::scenario::shear::ShearScenario;

pub(super) struct RollingResistance {
    pub(super) mu_r: f64,
}
impl Effect for RollingResistance {
    fn name(&self) -> &str {
        "rolling_resistance"
    }
    fn configure(&self, s: &mut ShearScenario) -> Result<()> {
        s.contact.rolling = contact::RollingChoice::RrLinear.name().into();
        s.specimen.mu_r = Some(self.mu_r);
        Ok(())
    }
}

pub(super) struct ShapeRollingResistance {
    pub(super) multiplier: f64,
}
impl Effect for ShapeRollingResistance {
    fn name(&self) -> &str {
        "shape_rolling_resistance"
    }
    fn configure(&self, s: &mut ShearScenario) -> Result<()> {
        if s.specimen.kind != "tst" {
            bail!(
                "effects.shape_rolling_resistance needs a TST specimen (specimen.type = \"tst\")"
            );
        }
        s.contact.rolling = contact::RollingChoice::RrLinear.name().into();
        s.specimen.mu_r = None;
        s.specimen.mu_r_multiplier = self.multiplier;
        Ok(())
    }
}

pub(super) struct WallFriction {
    pub(super) caps: bool,
    pub(super) mu: Option<f64>,
}
impl Effect for WallFriction {
    fn name(&self) -> &str {
        if self.caps {
            "cap_friction"
        } else {
            "ring_friction"
        }
    }
    fn configure(&self, s: &mut ShearScenario) -> Result<()> {
        if let Some(mu) = self.mu {
            if self.caps {
                s.device.cap_friction = mu;
            } else {
                s.device.ring_friction = mu;
            }
        }
        Ok(())
    }
}

pub(super) struct EndRingsFixed {
    pub(super) count: Option<f64>,
}
impl Effect for EndRingsFixed {
    fn name(&self) -> &str {
        "end_rings_fixed"
    }
    fn configure(&self, s: &mut ShearScenario) -> Result<()> {
        if let Some(n) = self.count {
            match s.device.stacked_ring.as_mut() {
                Some(g) => g.end_rings_fixed = n.round() as usize,
                None => bail!("effects.end_rings_fixed needs a stacked-ring device"),
            }
        }
        Ok(())
    }
}

pub(super) struct ViscousDamping {
    pub(super) beta: Option<f64>,
}
impl Effect for ViscousDamping {
    fn name(&self) -> &str {
        "viscous_damping"
    }
    fn configure(&self, s: &mut ShearScenario) -> Result<()> {
        if let Some(beta) = self.beta {
            s.contact.restitution = None;
            s.contact.normal_damping_ratio = Some(beta);
            s.contact.shear_damping_ratio = Some(beta);
        }
        Ok(())
    }
}
