//! Quasi-static checks (SPEC 2.3): mean unbalanced-force ratio, inertial number,
//! coordination number.
use crate::engine::particles::glue_free_part;
use crate::engine::{Neighbours, World};

/// The seed's limit on the mean unbalanced-force ratio.
pub const UNBALANCED_LIMIT: f64 = 1e-3;
/// The seed's limit on the top/bottom shear stress difference.
pub const TOP_BOTTOM_LIMIT: f64 = 0.025;
/// The usual quasi-static limit on the inertial number.
pub const INERTIAL_LIMIT: f64 = 1e-3;
/// Output rows where sigma'_v is below this share of sigma'_v0 are not judged by the
/// unbalanced-force ratio: it divides by the mean contact force, which all but vanishes in a
/// liquefied specimen (r_u above 0.95), so it would read large however slowly it shears.
pub const UNBALANCED_STRESS_FLOOR: f64 = 0.05;

/// Mean unbalanced force over mean contact force (PFC's ratio). Gravity is part of the
/// unbalanced force, as in PFC.
pub fn unbalanced_ratio(world: &World, nb: &Neighbours) -> f64 {
    let p = &world.particles;
    if p.is_empty() {
        return 0.0;
    }
    // a glued sphere is held by its cap along GLUE_HOLDS: only the rest is out of balance
    let unbalanced: f64 = p
        .force
        .iter()
        .zip(&p.glue)
        .map(|(f, &g)| {
            if g > 0 {
                glue_free_part(*f).norm()
            } else {
                f.norm()
            }
        })
        .sum::<f64>()
        / p.len() as f64;
    let (mut sum, mut n) = (0.0, 0usize);
    for o in nb.pair_contact.iter().chain(nb.wall_contact.iter()) {
        if o.overlap > 0.0 {
            sum += o.normal;
            n += 1;
        }
    }
    if n == 0 || sum == 0.0 {
        return f64::INFINITY;
    }
    unbalanced / (sum / n as f64)
}

/// Mean coordination number 2 N_c / N_p over sphere-sphere contacts.
pub fn coordination(world: &World, nb: &Neighbours) -> f64 {
    let n = world.particles.len().max(1) as f64;
    2.0 * nb.pair_contact.iter().filter(|o| o.overlap > 0.0).count() as f64 / n
}

/// Inertial number I = gamma_dot d sqrt(rho / p).
pub fn inertial_number(strain_rate: f64, diameter: f64, density: f64, pressure: f64) -> f64 {
    if pressure <= 0.0 {
        return f64::INFINITY;
    }
    strain_rate.abs() * diameter * (density / pressure).sqrt()
}

/// What a shear stage measured of the seed's quasi-static criteria.
#[derive(Debug, Clone, Copy)]
pub struct Checks {
    /// Mean unbalanced-force ratio over the judged output rows (NaN when none).
    pub unbalanced_mean: f64,
    /// Output rows judged (sigma'_v at least [`UNBALANCED_STRESS_FLOOR`] of sigma'_v0).
    pub judged_rows: usize,
    /// Output rows not judged because sigma'_v was below that floor.
    pub unloaded_rows: usize,
    /// Inertial number of the shear stage.
    pub inertial_number: f64,
    /// Largest top/bottom shear stress difference over |tau|.
    pub top_bottom: f64,
}

/// How each failed check's warning begins (what [`is_check`] recognises).
const FAILED: [&str; 3] = [
    "mean unbalanced-force ratio ",
    "inertial number ",
    "top and bottom shear stresses differ",
];

/// Whether a run's warning is one of a failed quasi-static check (a diagnosis reads its
/// host's from the baseline run's summary).
pub fn is_check(warning: &str) -> bool {
    FAILED.iter().any(|f| warning.starts_with(f))
}

impl Checks {
    /// A warning for each criterion the stage did not meet.
    pub fn warnings(&self) -> Vec<String> {
        let mut warnings = Vec::new();
        let floor_pct = 100.0 * UNBALANCED_STRESS_FLOOR;
        if self.judged_rows == 0 && self.unloaded_rows > 0 {
            warnings.push(format!(
                "unbalanced-force ratio not judged: sigma'_v was below {floor_pct:.0} % of sigma'_v0 \
                 at every output row (the specimen liquefied)"
            ));
        } else if self.unbalanced_mean > UNBALANCED_LIMIT {
            let over = if self.unloaded_rows > 0 {
                format!(
                    " (over the {} output rows with sigma'_v above {floor_pct:.0} % of sigma'_v0; \
                     {} liquefied rows not judged)",
                    self.judged_rows, self.unloaded_rows
                )
            } else {
                String::new()
            };
            warnings.push(format!(
                "{}{:.2e} exceeds the seed's {:.0e}{over}: shear more slowly",
                FAILED[0], self.unbalanced_mean, UNBALANCED_LIMIT
            ));
        }
        if self.inertial_number > INERTIAL_LIMIT {
            warnings.push(format!(
                "{}{:.2e} exceeds {:.0e}: not quasi-static",
                FAILED[1], self.inertial_number, INERTIAL_LIMIT
            ));
        }
        if self.top_bottom > TOP_BOTTOM_LIMIT {
            warnings.push(format!(
                "{} by up to {:.1} % (seed's limit {:.1} %)",
                FAILED[2],
                100.0 * self.top_bottom,
                100.0 * TOP_BOTTOM_LIMIT
            ));
        }
        warnings
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_failed_check_is_recognised_in_its_warning() {
        let failing = Checks {
            unbalanced_mean: 5e-3,
            judged_rows: 10,
            unloaded_rows: 0,
            inertial_number: 2e-3,
            top_bottom: 0.1,
        };
        let w = failing.warnings();
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(w.iter().all(|w| is_check(w)), "{w:?}");
        let passing = Checks {
            unbalanced_mean: 5e-4,
            inertial_number: 1e-5,
            top_bottom: 0.01,
            ..failing
        };
        assert!(passing.warnings().is_empty());
        assert!(!is_check(
            "consolidation increment 1 ended at 94.4 kPa for 100.0 kPa"
        ));
    }
}
