//! Viscous dashpots in the normal and shear directions.
use crate::error::{check, ParamError};

/// The normal spring whose impact a restitution is solved for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spring {
    /// F = k delta.
    Linear,
    /// F = K delta^1.5.
    Hertz,
}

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

    /// Damping ratio that gives restitution `e` for a **linear** spring-dashpot whose force may
    /// pull (no clamp), in closed form: beta = -ln e / sqrt(ln^2 e + pi^2), the inverse of
    /// e = exp(-beta pi / sqrt(1 - beta^2)).
    pub fn ratio_for_restitution_linear(e: f64) -> Result<f64, ParamError> {
        check_restitution(e)?;
        let l = e.ln();
        Ok(-l / (l * l + std::f64::consts::PI * std::f64::consts::PI).sqrt())
    }

    /// Damping ratio in the convention of LIGGGHTS' `model hertz` (Tsuji): sqrt(5/6) times the
    /// linear ratio, applied on the Hertz tangent stiffness. Its restitution is close to, not
    /// exactly, `e`; [`Dashpot::ratio_for_restitution`] is exact. Kept to reproduce a peer's
    /// input.
    pub fn ratio_for_restitution_hertz(e: f64) -> Result<f64, ParamError> {
        Ok((5.0f64 / 6.0).sqrt() * Self::ratio_for_restitution_linear(e)?)
    }

    /// Restitution of a linear spring-dashpot with damping ratio `beta` (< 1), no clamp.
    pub fn restitution_linear(beta: f64) -> f64 {
        (-beta * std::f64::consts::PI / (1.0 - beta * beta).sqrt()).exp()
    }

    /// Restitution of a head-on impact on `spring` with this crate's dashpot of ratio `beta`
    /// (on the spring's tangent stiffness), with or without the no-tension clamp.
    ///
    /// For both springs the restitution depends on `beta` alone, not on the speed, masses or
    /// stiffness (the impact is self-similar), so it is found once on the dimensionless
    /// impact m = 1, v0 = 1, F = delta (linear) or delta^1.5 (Hertz). With the clamp the
    /// bodies leave at the speed they have when the total force falls to zero, which is
    /// faster than the unclamped rebound. Closed form for linear without the clamp,
    /// otherwise fourth-order Runge-Kutta (accurate to about 1e-7).
    pub fn restitution(beta: f64, spring: Spring, no_tension: bool) -> f64 {
        if spring == Spring::Linear && !no_tension {
            return if beta >= 1.0 {
                0.0
            } else {
                Self::restitution_linear(beta)
            };
        }
        dimensionless_rebound(beta, spring, no_tension)
    }

    /// Damping ratio whose impact on `spring` rebounds with restitution `e` exactly, with or
    /// without the no-tension clamp (the inverse of [`Dashpot::restitution`], by bisection).
    /// With the clamp a restitution below the one of beta = 1 cannot be reached, and is refused
    /// with that limit.
    pub fn ratio_for_restitution(
        e: f64,
        spring: Spring,
        no_tension: bool,
    ) -> Result<f64, ParamError> {
        check_restitution(e)?;
        if spring == Spring::Linear && !no_tension {
            return Self::ratio_for_restitution_linear(e);
        }
        // without the clamp every restitution down to zero is reached below beta = 1
        let floor = if no_tension {
            Self::restitution(1.0, spring, no_tension)
        } else {
            0.0
        };
        if e < floor {
            return Err(ParamError::Unreachable {
                law: "dashpot",
                field: "restitution",
                value: e,
                limit: floor,
                reason: "a damping ratio of 1 rebounds faster; allow tension (no_tension = false) for less",
            });
        }
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for _ in 0..48 {
            let mid = 0.5 * (lo + hi);
            if Self::restitution(mid, spring, no_tension) > e {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(0.5 * (lo + hi))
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

fn check_restitution(e: f64) -> Result<(), ParamError> {
    check(
        "dashpot",
        "restitution",
        e,
        e > 0.0 && e <= 1.0,
        "0 < e <= 1",
    )
}

/// Rebound speed of the dimensionless impact (m = 1, v0 = 1, unit spring constant):
/// delta'' = -F(delta) - 2 beta sqrt(k_t(delta)) delta', clamped at zero if `no_tension`.
fn dimensionless_rebound(beta: f64, spring: Spring, no_tension: bool) -> f64 {
    let accel = |x: f64, v: f64| {
        let x = x.max(0.0);
        let (f, k) = match spring {
            Spring::Linear => (x, 1.0),
            Spring::Hertz => (x * x.sqrt(), 1.5 * x.sqrt()),
        };
        let total = f + 2.0 * beta * k.sqrt() * v;
        if no_tension {
            -total.max(0.0)
        } else {
            -total
        }
    };
    // both contacts last about pi (linear) or 2.94 (Hertz) in these units
    let h = 1e-3;
    let (mut x, mut v) = (0.0f64, 1.0f64);
    for _ in 0..400_000 {
        let (k1x, k1v) = (v, accel(x, v));
        let (k2x, k2v) = (
            v + 0.5 * h * k1v,
            accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v),
        );
        let (k3x, k3v) = (
            v + 0.5 * h * k2v,
            accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v),
        );
        let (k4x, k4v) = (v + h * k3v, accel(x + h * k3x, v + h * k3v));
        let xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        let vn = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if xn <= 0.0 {
            // the speed where delta crosses zero, interpolated inside the step
            let s = x / (x - xn);
            return -(v + s * (vn - v));
        }
        if !no_tension && vn > 0.0 && v <= 0.0 {
            return 0.0; // overdamped: it turns back inward before leaving
        }
        (x, v) = (xn, vn);
    }
    0.0
}
