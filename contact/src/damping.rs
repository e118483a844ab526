//! Viscous dashpots in the normal and shear directions.
use crate::error::{check, ParamError};

/// Normal and shear dashpots given by damping ratios.
///
/// The dashpot force is F_d = 2 beta sqrt(m* k) v, with k the tangent stiffness of the
/// spring it sits beside (normal: dF_n/d(delta); shear: the tangential law's stiffness) and
/// m* the effective mass (seed eq. 2.9-2.17, PFC `dp_nratio`, `dp_sratio`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Dashpot {
    /// Normal damping ratio beta_n (0 = none, 1 = critical).
    pub normal_ratio: f64,
    /// Shear damping ratio beta_s.
    pub shear_ratio: f64,
}

impl Dashpot {
    /// No damping.
    pub const NONE: Dashpot = Dashpot {
        normal_ratio: 0.0,
        shear_ratio: 0.0,
    };

    /// Validated damping ratios (each in [0, 1]).
    pub fn new(normal_ratio: f64, shear_ratio: f64) -> Result<Self, ParamError> {
        check(
            "dashpot",
            "normal_ratio",
            normal_ratio,
            (0.0..=1.0).contains(&normal_ratio),
            "0 <= beta_n <= 1",
        )?;
        check(
            "dashpot",
            "shear_ratio",
            shear_ratio,
            (0.0..=1.0).contains(&shear_ratio),
            "0 <= beta_s <= 1",
        )?;
        Ok(Self {
            normal_ratio,
            shear_ratio,
        })
    }

    /// Damping ratio that gives restitution `e` for a **linear** spring-dashpot exactly:
    /// beta = -ln e / sqrt(ln^2 e + pi^2), the inverse of
    /// e = exp(-beta pi / sqrt(1 - beta^2)).
    pub fn ratio_for_restitution_linear(e: f64) -> Result<f64, ParamError> {
        check(
            "dashpot",
            "restitution",
            e,
            e > 0.0 && e <= 1.0,
            "0 < e <= 1",
        )?;
        let l = e.ln();
        Ok(-l / (l * l + std::f64::consts::PI * std::f64::consts::PI).sqrt())
    }

    /// Damping ratio for restitution `e` with a **Hertz** spring in the convention of
    /// LIGGGHTS' `model hertz` (Tsuji): sqrt(5/6) times the linear ratio, applied on the Hertz
    /// tangent stiffness. The restitution it gives is close to, not exactly, `e`
    /// (see this crate's tests for the measured value).
    pub fn ratio_for_restitution_hertz(e: f64) -> Result<f64, ParamError> {
        Ok((5.0f64 / 6.0).sqrt() * Self::ratio_for_restitution_linear(e)?)
    }

    /// Restitution of a linear spring-dashpot with damping ratio `beta` (< 1).
    pub fn restitution_linear(beta: f64) -> f64 {
        (-beta * std::f64::consts::PI / (1.0 - beta * beta).sqrt()).exp()
    }

    /// Damping coefficient (N s/m) for a spring of stiffness `k` and effective mass `m`.
    #[inline]
    pub fn coefficient(ratio: f64, mass_eff: f64, k: f64) -> f64 {
        if ratio == 0.0 {
            0.0
        } else {
            2.0 * ratio * (mass_eff * k).sqrt()
        }
    }
}
