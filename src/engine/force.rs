//! The force stage: contact forces on every neighbour slot, then a gather per particle.
//!
//! Sphere-sphere slots ([`pairs`](super::pairs)) are evaluated in parallel by runs of first
//! particles, each particle summing its slots as first body as they are evaluated; wall slots
//! are evaluated in parallel, each writing only its own output. The gather then adds, for
//! each particle, its slots as second body and its wall slots. Every particle's sum has one
//! fixed order (slots where it is the first body, then where it is the second, then its wall
//! slots, each in list order): no atomics, no locks, and the same floating-point sums for any
//! number of threads.
use super::interactions::Interactions;
use super::neighbours::{Neighbours, SlotContact, SlotForce};
use super::particles::Particles;
use super::walls::WallSet;
use crate::Vec3;
use contact::{History, Kinematics};
use rayon::prelude::*;

const MIN_LEN: usize = 512;

use super::walls::SEAM_TOLERANCE;

pub use super::pairs::pair_forces;

/// Clear a wall slot that is not in contact. Most such slots were already clear: test before
/// writing, so that they cost one read instead of a write of the whole slot. History is only
/// ever held by a slot in contact at its last evaluation (rebuilds carry the output with the
/// history), so the contact's overlap tells whether any of them needs clearing.
#[inline]
fn clear(h: &mut History, f: &mut SlotForce, c: &mut SlotContact) {
    if c.overlap != 0.0 {
        *f = SlotForce::default();
        *c = SlotContact::default();
        *h = History::default();
    }
}

/// Evaluate every particle-wall slot through the wall's contact query (Parry's arithmetic).
pub fn wall_forces(
    p: &Particles,
    walls: &WallSet,
    nb: &mut Neighbours,
    inter: &Interactions,
    dt: f64,
) {
    let (wp, ww, nb_seam) = (&nb.wp, &nb.ww, &nb.wall_seam);
    nb.wall_history
        .par_iter_mut()
        .zip(nb.wall_force.par_iter_mut())
        .zip(nb.wall_contact.par_iter_mut())
        .enumerate()
        .with_min_len(super::grain(p.len(), 4 * nb.wp.len(), MIN_LEN / 4))
        .for_each(|(s, ((h, f), sc))| {
            let (i, w) = (wp[s] as usize, ww[s]);
            let wall = &walls.walls[w as usize];
            let x = p.pos[i];
            let r = p.radius[i];
            let Some(touch) = wall.touch(&x, r, 0.0) else {
                clear(h, f, sc);
                return;
            };
            let covered = || {
                wall.adjacent.iter().any(|a| {
                    walls
                        .get(*a)
                        .covers(&touch.point, &touch.normal, SEAM_TOLERANCE, a.0 < w)
                })
            };
            if touch.dist >= 0.0 || (nb_seam.get(s).copied().unwrap_or(true) && covered()) {
                clear(h, f, sc);
                return;
            }
            // normal from the particle (body 1) towards the wall (body 2), in the world frame
            let n = -touch.normal;
            let overlap = -touch.dist;
            let l = r - 0.5 * overlap;
            let cp = x + n * l;
            let kin = Kinematics {
                normal: n,
                overlap,
                radius_eff: r,
                mass_eff: p.mass[i],
                v_rel: wall.velocity_at(&cp) - (p.vel[i] + p.omega[i].cross(&(n * l))),
                w_rel: wall.angular_velocity - p.omega[i],
                mu_r: p.mu_r[i],
            };
            let c = inter.with_wall(w, p.material[i]).evaluate(&kin, dt, h);
            let nxt = n.cross(&c.tangential);
            *f = SlotForce {
                force: c.force,
                torque_1: nxt * l + c.rolling_moment,
                // moment on the wall about its origin
                torque_2: (cp - wall.origin()).cross(&(-c.force)) - c.rolling_moment,
            };
            *sc = SlotContact {
                overlap,
                normal: c.normal,
                tangential_sq: c.tangential.norm_squared(),
                stiffness: c.stiffness,
            };
        });
}

/// Finish the particle forces and moments that [`pair_forces`] began with each particle's
/// slots as first body: add its slots as second body, then its wall slots (in list order),
/// gravity and local damping. Call it once after each [`pair_forces`].
pub fn gather(p: &mut Particles, nb: &Neighbours, gravity: Vec3, local_damping: f64) {
    let n = p.len();
    let Particles {
        force,
        torque,
        mass,
        vel,
        omega,
        ..
    } = p;
    force
        .par_iter_mut()
        .zip(torque.par_iter_mut())
        .enumerate()
        .with_min_len(super::grain(n, nb.i_start.len(), MIN_LEN))
        .for_each(|(i, (f, t))| {
            // the first-body sums of `pair_forces`
            let (mut fs, mut ts) = (*f, *t);
            for k in nb.j_start[i]..nb.j_start[i + 1] {
                let o = &nb.pair_force[nb.j_slots[k as usize] as usize];
                fs -= o.force;
                ts += o.torque_2;
            }
            for s in nb.w_start[i]..nb.w_start[i + 1] {
                let o = &nb.wall_force[s as usize];
                fs += o.force;
                ts += o.torque_1;
            }
            fs += gravity * mass[i];
            if local_damping > 0.0 {
                fs = contact::body::local_damping(fs, vel[i], local_damping);
                ts = contact::body::local_damping(ts, omega[i], local_damping);
            }
            *f = fs;
            *t = ts;
        });
}

/// Sum what the particles exert on each wall (sequentially, in slot order).
pub fn wall_loads(walls: &mut WallSet, nb: &Neighbours) {
    for w in &mut walls.walls {
        w.force = Vec3::zeros();
        w.moment = Vec3::zeros();
        w.stiffness = 0.0;
        w.normal_sum = 0.0;
        w.contacts = 0;
    }
    for (s, (o, c)) in nb.wall_force.iter().zip(&nb.wall_contact).enumerate() {
        if c.overlap > 0.0 {
            let w = &mut walls.walls[nb.ww[s] as usize];
            w.force -= o.force;
            w.moment += o.torque_2;
            w.stiffness += c.stiffness;
            w.normal_sum += c.normal;
            w.contacts += 1;
        }
    }
}
