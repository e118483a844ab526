//! Energy bookkeeping, for conservation checks and quasi-static diagnostics.
use super::interactions::Interactions;
use super::neighbours::Neighbours;
use super::particles::Particles;
use crate::Vec3;

/// Energies of the particle system (J).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Energy {
    /// Translational kinetic energy.
    pub translational: f64,
    /// Rotational kinetic energy.
    pub rotational: f64,
    /// Gravitational potential energy relative to the origin.
    pub gravitational: f64,
    /// Elastic energy of the normal springs.
    pub elastic: f64,
}

impl Energy {
    /// Sum of all parts.
    pub fn total(&self) -> f64 {
        self.translational + self.rotational + self.gravitational + self.elastic
    }
}

/// Energy of the current state (uses the overlaps of the last force stage).
pub fn energy(p: &Particles, nb: &Neighbours, inter: &Interactions, gravity: Vec3) -> Energy {
    let mut e = Energy::default();
    for i in 0..p.len() {
        e.translational += 0.5 * p.mass[i] * p.vel[i].norm_squared();
        e.rotational += 0.5 * p.inertia[i] * p.omega[i].norm_squared();
        e.gravitational -= p.mass[i] * gravity.dot(&p.pos[i]);
    }
    for (s, o) in nb.pair_contact.iter().enumerate() {
        if o.overlap > 0.0 {
            let (i, j) = (nb.pi[s] as usize, nb.pj[s] as usize);
            let r = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
            e.elastic += inter
                .pair(p.material[i], p.material[j])
                .normal_energy(o.overlap, r);
        }
    }
    for (s, o) in nb.wall_contact.iter().enumerate() {
        if o.overlap > 0.0 {
            let i = nb.wp[s] as usize;
            e.elastic += inter
                .with_wall(nb.ww[s], p.material[i])
                .normal_energy(o.overlap, p.radius[i]);
        }
    }
    e
}
