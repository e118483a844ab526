//! Velocity Verlet for translation and rotation (seed 2.3-2.8).
//!
//! `v(t + dt/2) = v(t) + F(t) dt / 2m`, `x(t + dt) = x(t) + v(t + dt/2) dt`, forces at
//! `t + dt`, then `v(t + dt) = v(t + dt/2) + F(t + dt) dt / 2m`; the same for spins with the
//! moment and the moment of inertia. Spheres need no orientation.
use super::particles::Particles;
use rayon::prelude::*;

/// Half a velocity update: `v += F dt/2 / m`, `w += M dt/2 / I`.
pub fn half_kick(p: &mut Particles, dt: f64) {
    let h = 0.5 * dt;
    let Particles {
        vel,
        omega,
        force,
        torque,
        mass,
        inertia,
        ..
    } = p;
    vel.par_iter_mut()
        .zip(omega.par_iter_mut())
        .enumerate()
        .with_min_len(1024)
        .for_each(|(i, (v, w))| {
            *v += force[i] * (h / mass[i]);
            *w += torque[i] * (h / inertia[i]);
        });
}

/// Position update with the half-step velocity: `x += v dt`.
pub fn drift(p: &mut Particles, dt: f64) {
    let Particles { pos, vel, .. } = p;
    pos.par_iter_mut()
        .zip(vel.par_iter())
        .with_min_len(1024)
        .for_each(|(x, v)| *x += v * dt);
}
