//! A contact model: one law per slot, evaluated in a fixed order.
use crate::damping::Dashpot;
use crate::kinematics::{Kinematics, Vec3};
use crate::normal::{NormalLaw, NormalModel};
use crate::rolling::{RollingLaw, RollingModel};
use crate::tangential::{shear_update, TangentialLaw, TangentialModel};

/// Per-contact history owned by the engine: the stored shear force and rolling moment, both
/// on body 1. When the bodies of a contact swap roles the history changes sign.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct History {
    /// Stored tangential spring force on body 1 (N).
    pub ft: Vec3,
    /// Stored rolling moment on body 1 (N m).
    pub mr: Vec3,
}

/// Everything a contact exerts on body 1 at this step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactForce {
    /// Total normal force magnitude (elastic + dashpot, clamped >= 0) in N.
    pub normal: f64,
    /// Elastic part of the normal force in N.
    pub normal_elastic: f64,
    /// Tangential force on body 1 (N), in the contact plane.
    pub tangential: Vec3,
    /// Total contact force on body 1: -normal * n + tangential (N).
    pub force: Vec3,
    /// Rolling moment on body 1 (N m).
    pub rolling_moment: Vec3,
    /// Normal tangent stiffness dF_n/d(delta) (N/m), e.g. for servo gains and time steps.
    pub stiffness: f64,
    /// Whether the contact slides (Coulomb limit reached).
    pub sliding: bool,
}

/// Normal law x dashpot x tangential law x rolling law.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ContactModel {
    /// Normal slot.
    pub normal: NormalModel,
    /// Damping slot.
    pub damping: Dashpot,
    /// Tangential slot.
    pub tangential: TangentialModel,
    /// Rolling slot.
    pub rolling: RollingModel,
    /// Clamp the total normal force at zero, so the dashpot never pulls the bodies together
    /// (default true; PFC's "no tension" dashpot mode).
    pub no_tension: bool,
}

impl ContactModel {
    /// Evaluate one contact with `kin.overlap > 0`, updating its history.
    ///
    /// Order: normal -> normal dashpot -> clamp (no tension, if set) -> tangential with Coulomb
    /// limit mu * F_n(elastic) -> rolling with limit mu_r R* F_n(elastic).
    #[inline(always)]
    pub fn evaluate(&self, kin: &Kinematics, dt: f64, history: &mut History) -> ContactForce {
        let nr = self.normal.response(kin.overlap, kin.radius_eff);
        let gn = self.normal_damping(kin.mass_eff, nr.stiffness);
        let mut normal = nr.force + gn * kin.approach_speed();
        if self.no_tension && normal < 0.0 {
            normal = 0.0;
        }

        let k_s = self.tangential.stiffness(&nr);
        let gs = Dashpot::coefficient(self.damping.shear_ratio, kin.mass_eff, k_s);
        let limit = self.tangential.friction() * nr.force;
        let (tangential, sliding) = shear_update(kin, k_s, gs, limit, dt, &mut history.ft);

        let rolling_moment = self.rolling.moment(kin, k_s, nr.force, dt, &mut history.mr);
        ContactForce {
            normal,
            normal_elastic: nr.force,
            tangential,
            force: tangential - kin.normal * normal,
            rolling_moment,
            stiffness: nr.stiffness,
            sliding,
        }
    }

    /// Coefficient of the normal dashpot (N s/m) for a contact of effective mass `mass_eff`
    /// whose normal tangent stiffness is `stiffness`: the instant force per unit approach
    /// speed, e.g. for a servo that must count what its own motion adds at once.
    #[inline(always)]
    pub fn normal_damping(&self, mass_eff: f64, stiffness: f64) -> f64 {
        Dashpot::coefficient(self.damping.normal_ratio, mass_eff, stiffness)
    }

    /// Whether the rolling slot holds a law: without one, the rolling moment is zero and the
    /// stored moment and the contact's mu_r are never read.
    #[inline]
    pub fn has_rolling(&self) -> bool {
        !matches!(self.rolling, RollingModel::None)
    }

    /// The tangential law's friction coefficient.
    pub fn tangential_friction(&self) -> f64 {
        use crate::tangential::TangentialLaw;
        self.tangential.friction()
    }

    /// Elastic energy of the normal spring at `overlap` (J).
    pub fn normal_energy(&self, overlap: f64, radius_eff: f64) -> f64 {
        self.normal.energy(overlap, radius_eff)
    }
}
