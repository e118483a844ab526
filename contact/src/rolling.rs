//! Rolling-resistance laws: a moment opposing relative bend rotation.
use crate::kinematics::{rotate_into_plane, Kinematics, Vec3};

/// A rolling-resistance law. The stored moment `mr` (on body 1) is the law's history.
pub trait RollingLaw {
    /// Update the stored moment and return the rolling moment on body 1.
    /// `k_s` is the contact's shear stiffness and `fn_elastic` its elastic normal force.
    fn moment(&self, kin: &Kinematics, k_s: f64, fn_elastic: f64, dt: f64, mr: &mut Vec3) -> Vec3;
}

/// No rolling resistance.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NoRolling;

impl RollingLaw for NoRolling {
    #[inline]
    fn moment(&self, _: &Kinematics, _: f64, _: f64, _: f64, _: &mut Vec3) -> Vec3 {
        Vec3::zeros()
    }
}

/// Elastic-perfectly-plastic bend spring of PFC's `rrlinear` (seed 2.18-2.26).
///
/// M_r := M_r - k_r d(theta_b), k_r = k_s R*^2, |M_r| <= mu_r R* F_n, where d(theta_b) is the
/// relative bend rotation increment (twist excluded) and mu_r the contact's coefficient
/// ([`Kinematics::mu_r`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RollingSpring;

impl RollingLaw for RollingSpring {
    #[inline]
    fn moment(&self, kin: &Kinematics, k_s: f64, fn_elastic: f64, dt: f64, mr: &mut Vec3) -> Vec3 {
        let r = kin.radius_eff;
        let k_r = k_s * r * r;
        // Body 1 is dragged along by body 2's relative rotation, so its moment grows with w_rel.
        let m = rotate_into_plane(*mr, &kin.normal) + kin.w_bend() * (k_r * dt);
        let limit = kin.mu_r * r * fn_elastic;
        let m2 = m.norm_squared();
        let m = if m2 > limit * limit && m2 > 0.0 {
            m * (limit / m2.sqrt())
        } else {
            m
        };
        *mr = m;
        m
    }
}

/// Run-time choice of rolling law. Room is left for constant-torque and EPSD laws: each is a
/// new [`RollingLaw`] and a new variant here.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum RollingModel {
    /// No rolling resistance.
    #[default]
    None,
    /// PFC `rrlinear` bend spring.
    Spring(RollingSpring),
}

impl RollingLaw for RollingModel {
    #[inline]
    fn moment(&self, kin: &Kinematics, k_s: f64, fn_elastic: f64, dt: f64, mr: &mut Vec3) -> Vec3 {
        match self {
            RollingModel::None => Vec3::zeros(),
            RollingModel::Spring(l) => l.moment(kin, k_s, fn_elastic, dt, mr),
        }
    }
}

/// How a contact's mu_r comes from the two particles' values. A wall contact uses the particle's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum MuRMix {
    /// Arithmetic mean (default).
    #[default]
    Mean,
    /// The smaller of the two.
    Min,
    /// The larger of the two.
    Max,
}

impl MuRMix {
    /// Combine two particle coefficients.
    #[inline]
    pub fn mix(self, a: f64, b: f64) -> f64 {
        match self {
            MuRMix::Mean => 0.5 * (a + b),
            MuRMix::Min => a.min(b),
            MuRMix::Max => a.max(b),
        }
    }
}
