//! The critical timestep of a set of particles and contact models.
use super::interactions::Interactions;
use super::particles::Particles;
use contact::stability::{rayleigh_time, spring_time};
use contact::{Material, NormalModel};

/// Default fraction of the critical step a scenario may use.
pub const DEFAULT_SAFETY: f64 = 0.35;

/// The critical timestep (s): the smallest over particles of the Rayleigh time (Hertz
/// contacts) and of sqrt(m / k) (linear contacts; k the largest normal stiffness any of the
/// particle's models uses). A stable explicit step is a fraction of it (`DEFAULT_SAFETY`).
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
                    m.density_kg_m3,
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
