//! The critical timestep of a set of particles and contact models.
use super::interactions::Interactions;
use super::particles::Particles;
use contact::stability::{rayleigh_time, spring_time};
use contact::{Material, NormalModel};

/// Default fraction of the critical step a scenario may use.
pub const DEFAULT_SAFETY: f64 = 0.35;

/// The critical timestep (s): the smallest over particles of the Rayleigh time (Hertz
/// contacts) and of sqrt(m / k) (linear contacts; k the largest normal stiffness any of the
/// particle's models uses). Both take the particle's mass as it is, so a mass scaling
/// counts. A stable explicit step is a fraction of it (`DEFAULT_SAFETY`).
pub fn critical_timestep(p: &Particles, materials: &[Material], inter: &Interactions) -> f64 {
    let mut dt = f64::INFINITY;
    for i in 0..p.len() {
        let a = p.material[i];
        let m = &materials[a as usize];
        let models = (0..inter.materials as u16).map(|b| inter.pair(a, b)).chain(
            (0..inter.wall.len() / inter.materials.max(1)).map(|w| inter.with_wall(w as u16, a)),
        );
        for model in models {
            let t = match model.normal {
                NormalModel::Hertz(_) => rayleigh_time(
                    p.radius[i],
                    density(p, i),
                    m.shear_modulus_pa(),
                    m.poisson_ratio,
                ),
                NormalModel::Linear(l) => spring_time(p.mass[i], l.k_n),
            };
            dt = dt.min(t);
        }
    }
    dt
}

/// Particle `i`'s density as its mass makes it (kg/m^3): its material's, times any mass
/// scaling.
fn density(p: &Particles, i: usize) -> f64 {
    p.mass[i] / (4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::common::ContactSpec;
    use crate::Vec3;

    /// The critical step of Hertz contacts is the Rayleigh time of the smallest sphere,
    /// pi r sqrt(rho / G) / (0.1631 nu + 0.8766), written out here; a sphere made four times
    /// heavier (a mass scaling) has a step twice as long, not sqrt(2) or four times.
    #[test]
    fn the_critical_step_is_the_rayleigh_time_of_the_mass_as_it_is() {
        let (g, nu, rho) = (78.1e9, 0.28, 7830.0);
        let steel = Material::from_shear_modulus(g, nu, rho).unwrap();
        let interactions = ContactSpec::default()
            .interactions(std::slice::from_ref(&steel), &[])
            .unwrap();
        let mut p = Particles::default();
        let r = 0.0047625;
        p.push(Vec3::zeros(), r, rho, 0);
        p.push(Vec3::new(0.1, 0.0, 0.0), 2.0 * r, rho, 0);
        let rayleigh = std::f64::consts::PI * r * (rho / g).sqrt() / (0.1631 * nu + 0.8766);
        let real = critical_timestep(&p, &[steel], &interactions);
        assert!(
            (real / rayleigh - 1.0).abs() < 1e-9,
            "{real} against {rayleigh}"
        );
        for i in 0..p.len() {
            p.mass[i] *= 4.0;
        }
        let heavy = critical_timestep(&p, &[steel], &interactions);
        assert!(
            (heavy / real - 2.0).abs() < 1e-9,
            "{heavy} against 2 x {real}"
        );
    }
}
