//! Velocity Verlet for translation and rotation (seed 2.3-2.8).
//!
//! `v(t + dt/2) = v(t) + F(t) dt / 2m`, `x(t + dt) = x(t) + v(t + dt/2) dt`, forces at
//! `t + dt`, then `v(t + dt) = v(t + dt/2) + F(t + dt) dt / 2m`; the same for spins with the
//! moment and the moment of inertia. Spheres need no orientation.
use super::particles::{Particles, GLUE_HOLDS};
use crate::Vec3;
use rayon::prelude::*;

/// Half a velocity update: `v += F dt/2 / m`, `w += M dt/2 / I`; glued particles take their
/// group's velocity along the axes of [`GLUE_HOLDS`], spin-locked ones keep zero spin.
pub fn half_kick(p: &mut Particles, dt: f64, glue_velocity: &[Vec3]) {
    kick(p, dt, glue_velocity, false);
}

/// Half a velocity update followed by the position update with the new velocity,
/// `x += v(t + dt/2) dt`, in one pass over the particles.
pub fn half_kick_drift(p: &mut Particles, dt: f64, glue_velocity: &[Vec3]) {
    kick(p, dt, glue_velocity, true);
}

fn kick(p: &mut Particles, dt: f64, glue_velocity: &[Vec3], drift: bool) {
    let h = 0.5 * dt;
    let Particles {
        pos,
        vel,
        omega,
        force,
        torque,
        mass,
        inertia,
        glue,
        spin_lock,
        ..
    } = p;
    let n = vel.len();
    vel.par_iter_mut()
        .zip(omega.par_iter_mut())
        .zip(pos.par_iter_mut())
        .enumerate()
        .with_min_len(super::grain(n, n, 1024))
        .for_each(|(i, ((v, w), x))| {
            *v += force[i] * (h / mass[i]);
            *w += torque[i] * (h / inertia[i]);
            if glue[i] > 0 {
                let g = glue_velocity[glue[i] as usize - 1];
                for k in 0..3 {
                    if GLUE_HOLDS[k] {
                        v[k] = g[k];
                    }
                }
            }
            if spin_lock[i] {
                *w = Vec3::zeros();
            }
            if drift {
                *x += *v * dt;
            }
        });
}
