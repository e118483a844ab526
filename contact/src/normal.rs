//! Normal laws: elastic normal force as a function of overlap.
use crate::error::{check, ParamError};
use crate::material::Material;

/// What a normal law returns for one contact.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NormalResponse {
    /// Elastic normal force in N (repulsive, >= 0).
    pub force: f64,
    /// Tangent stiffness dF/d(delta) in N/m.
    pub stiffness: f64,
    /// Radius of the contact area a in m (sqrt(R* delta) for both laws).
    pub contact_radius: f64,
}

/// An elastic normal force law.
pub trait NormalLaw {
    /// Force, tangent stiffness and contact radius at `overlap` (m) for effective radius
    /// `radius_eff` (m). Callers only ask for `overlap > 0`.
    fn response(&self, overlap: f64, radius_eff: f64) -> NormalResponse;
    /// Elastic energy stored at `overlap` (J): the integral of the force.
    fn energy(&self, overlap: f64, radius_eff: f64) -> f64;
}

/// Classical Hertz: F = (4/3) E* sqrt(R*) delta^(3/2).
///
/// E* is the pair modulus of [`Material::effective_youngs`] and R* the effective radius. This is
/// the classical, unambiguous form; the dissertation's `h_n = 2 G sqrt(2 Rbar) / (3 (1 - nu))`
/// equals it for like materials when Rbar = 2 R1 R2 / (R1 + R2).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Hertz {
    /// Effective Young's modulus E* in Pa.
    pub e_star: f64,
}

impl Hertz {
    /// Hertz law for a pair of materials.
    pub fn between(a: &Material, b: &Material) -> Self {
        Self {
            e_star: Material::effective_youngs(a, b),
        }
    }
}

impl NormalLaw for Hertz {
    #[inline]
    fn response(&self, overlap: f64, radius_eff: f64) -> NormalResponse {
        let a = (radius_eff * overlap).sqrt();
        NormalResponse {
            force: 4.0 / 3.0 * self.e_star * a * overlap,
            stiffness: 2.0 * self.e_star * a,
            contact_radius: a,
        }
    }
    fn energy(&self, overlap: f64, radius_eff: f64) -> f64 {
        // integral of (4/3) E* sqrt(R) d^1.5 = (8/15) E* sqrt(R) d^2.5
        8.0 / 15.0 * self.e_star * radius_eff.sqrt() * overlap.powf(2.5)
    }
}

/// Linear spring: F = k_n delta (PFC `linear` / `rrlinear`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinearSpring {
    /// Normal stiffness k_n in N/m.
    pub k_n: f64,
}

impl LinearSpring {
    /// A validated linear spring.
    pub fn new(k_n: f64) -> Result<Self, ParamError> {
        check("linear normal", "k_n", k_n, k_n > 0.0, "k_n > 0 N/m")?;
        Ok(Self { k_n })
    }
}

impl NormalLaw for LinearSpring {
    #[inline]
    fn response(&self, overlap: f64, radius_eff: f64) -> NormalResponse {
        NormalResponse {
            force: self.k_n * overlap,
            stiffness: self.k_n,
            contact_radius: (radius_eff * overlap).sqrt(),
        }
    }
    fn energy(&self, overlap: f64, _radius_eff: f64) -> f64 {
        0.5 * self.k_n * overlap * overlap
    }
}

/// Run-time choice of normal law.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum NormalModel {
    /// Classical Hertz.
    Hertz(Hertz),
    /// Linear spring.
    Linear(LinearSpring),
}

impl NormalLaw for NormalModel {
    #[inline]
    fn response(&self, overlap: f64, radius_eff: f64) -> NormalResponse {
        match self {
            NormalModel::Hertz(l) => l.response(overlap, radius_eff),
            NormalModel::Linear(l) => l.response(overlap, radius_eff),
        }
    }
    fn energy(&self, overlap: f64, radius_eff: f64) -> f64 {
        match self {
            NormalModel::Hertz(l) => l.energy(overlap, radius_eff),
            NormalModel::Linear(l) => l.energy(overlap, radius_eff),
        }
    }
}
