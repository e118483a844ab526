//! Tangential laws: incremental shear spring with a Coulomb limit.
use crate::error::{check, ParamError};
use crate::kinematics::{rotate_into_plane, Kinematics, Vec3};
use crate::material::Material;
use crate::normal::NormalResponse;

/// An incremental tangential (shear) law.
///
/// The stored shear force `ft` (on body 1) is first rotated into the current contact plane,
/// then incremented by `k_s * v_t * dt` (seed 2.14-2.15). The caller applies the Coulomb limit
/// through [`ContactModel`](crate::ContactModel), so a law only gives its stiffness and friction.
pub trait TangentialLaw {
    /// Tangent shear stiffness k_s (N/m) at the current normal state.
    fn stiffness(&self, normal: &NormalResponse) -> f64;
    /// Coulomb friction coefficient mu.
    fn friction(&self) -> f64;
}

/// Mindlin no-slip tangential stiffness for Hertz contacts: k_s = 8 G* a.
///
/// For like materials this equals `2 (1 - nu) / (2 - nu) * dF_n/d(delta)` (seed 2.17), the
/// ratio of Mindlin's to Hertz's tangent stiffness; for unlike materials G* is the Mindlin
/// pair modulus of [`Material::effective_shear`]. No continuous slip nonlinearity (as PFC).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Mindlin {
    /// Effective shear modulus G* in Pa.
    pub g_star: f64,
    /// Coulomb friction coefficient.
    pub mu: f64,
}

impl Mindlin {
    /// Mindlin law for a pair of materials with friction `mu`.
    pub fn between(a: &Material, b: &Material, mu: f64) -> Result<Self, ParamError> {
        check("mindlin", "friction", mu, mu >= 0.0, "mu >= 0")?;
        Ok(Self {
            g_star: Material::effective_shear(a, b),
            mu,
        })
    }
}

impl TangentialLaw for Mindlin {
    #[inline]
    fn stiffness(&self, normal: &NormalResponse) -> f64 {
        8.0 * self.g_star * normal.contact_radius
    }
    #[inline]
    fn friction(&self) -> f64 {
        self.mu
    }
}

/// Constant shear stiffness (PFC `linear`, `rrlinear`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinearShear {
    /// Shear stiffness k_s in N/m.
    pub k_s: f64,
    /// Coulomb friction coefficient.
    pub mu: f64,
}

impl LinearShear {
    /// A validated constant-stiffness shear law.
    pub fn new(k_s: f64, mu: f64) -> Result<Self, ParamError> {
        check("linear shear", "k_s", k_s, k_s >= 0.0, "k_s >= 0 N/m")?;
        check("linear shear", "friction", mu, mu >= 0.0, "mu >= 0")?;
        Ok(Self { k_s, mu })
    }
}

impl TangentialLaw for LinearShear {
    #[inline]
    fn stiffness(&self, _normal: &NormalResponse) -> f64 {
        self.k_s
    }
    #[inline]
    fn friction(&self) -> f64 {
        self.mu
    }
}

/// Run-time choice of tangential law.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum TangentialModel {
    /// Mindlin stiffness 8 G* a.
    Mindlin(Mindlin),
    /// Constant stiffness.
    Linear(LinearShear),
}

impl TangentialModel {
    /// Replace the friction coefficient (used by friction schedules and effects).
    pub fn set_friction(&mut self, mu: f64) {
        match self {
            TangentialModel::Mindlin(l) => l.mu = mu,
            TangentialModel::Linear(l) => l.mu = mu,
        }
    }
}

impl TangentialLaw for TangentialModel {
    #[inline]
    fn stiffness(&self, normal: &NormalResponse) -> f64 {
        match self {
            TangentialModel::Mindlin(l) => l.stiffness(normal),
            TangentialModel::Linear(l) => l.stiffness(normal),
        }
    }
    #[inline]
    fn friction(&self) -> f64 {
        match self {
            TangentialModel::Mindlin(l) => l.mu,
            TangentialModel::Linear(l) => l.mu,
        }
    }
}

/// Shear spring update shared by every tangential law: rotate, increment, add the dashpot,
/// cap at `limit`. Returns (total tangential force on body 1, sliding). The stored spring
/// force is updated in place; while sliding it is set to the capped total (the dashpot then
/// does no work, as in PFC's slip state).
#[inline]
pub(crate) fn shear_update(
    kin: &Kinematics,
    k_s: f64,
    damping_coefficient: f64,
    limit: f64,
    dt: f64,
    ft: &mut Vec3,
) -> (Vec3, bool) {
    let vt = kin.v_tangential();
    let spring = rotate_into_plane(*ft, &kin.normal) + vt * (k_s * dt);
    let total = spring + vt * damping_coefficient;
    let t2 = total.norm_squared();
    if t2 > limit * limit {
        let capped = if t2 > 0.0 {
            total * (limit / t2.sqrt())
        } else {
            total
        };
        *ft = capped;
        (capped, true)
    } else {
        *ft = spring;
        (total, false)
    }
}
