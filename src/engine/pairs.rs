//! The sphere-sphere half of the force stage.
//!
//! The slots are sorted by first particle, so a run of particles owns a run of slots: work is
//! split into runs of [`PARTICLE_CHUNK`] particles. Each particle's slots are evaluated in
//! list order and their force and moment on it summed as they come into the particle's force
//! and moment, where the gather goes on; only the second particle's share ([`PairForce`]) is
//! written out, for the gather. No slot's output goes through memory twice.
use super::interactions::Interactions;
use super::neighbours::{Neighbours, PairContact, PairForce};
use super::particles::Particles;
use crate::Vec3;
use contact::{History, Kinematics};
use rayon::prelude::*;

/// Particles whose pair slots make one piece of parallel work.
const PARTICLE_CHUNK: usize = 64;

/// The pair-slot arrays of one run of particles, indexed from the run's first slot.
struct Slots<'a> {
    ft: &'a mut [Vec3],
    mr: &'a mut [Vec3],
    force: &'a mut [PairForce],
    contact: &'a mut [PairContact],
}

/// Evaluate every particle-particle slot, and set each particle's force and moment to the sum
/// of its slots as first body (in slot order); [`gather`](super::force::gather) adds the rest.
pub fn pair_forces(p: &mut Particles, nb: &mut Neighbours, inter: &Interactions, dt: f64) {
    let n = p.len();
    let Neighbours {
        pj,
        i_start,
        pair_shear,
        pair_rolling,
        pair_force,
        pair_contact,
        ..
    } = nb;
    let Particles {
        pos,
        vel,
        omega,
        force,
        torque,
        radius,
        mass,
        material,
        mu_r,
        ..
    } = p;
    // split the slot arrays and the sums at run boundaries into disjoint pieces
    let mut pieces = Vec::with_capacity(n.div_ceil(PARTICLE_CHUNK));
    let (mut ft, mut mr) = (&mut pair_shear[..], &mut pair_rolling[..]);
    let (mut f, mut c) = (&mut pair_force[..], &mut pair_contact[..]);
    let (mut fo, mut to) = (&mut force[..], &mut torque[..]);
    for c0 in (0..n).step_by(PARTICLE_CHUNK) {
        let c1 = (c0 + PARTICLE_CHUNK).min(n);
        let len = (i_start[c1] - i_start[c0]) as usize;
        let (t0, t1) = std::mem::take(&mut ft).split_at_mut(len);
        let (m0, m1) = std::mem::take(&mut mr).split_at_mut(len);
        let (f0, f1) = std::mem::take(&mut f).split_at_mut(len);
        let (k0, k1) = std::mem::take(&mut c).split_at_mut(len);
        let (p0, p1) = std::mem::take(&mut fo).split_at_mut(c1 - c0);
        let (q0, q1) = std::mem::take(&mut to).split_at_mut(c1 - c0);
        (ft, mr, f, c, fo, to) = (t1, m1, f1, k1, p1, q1);
        let slots = Slots {
            ft: t0,
            mr: m0,
            force: f0,
            contact: k0,
        };
        pieces.push((c0, slots, p0, q0));
    }
    let serial = super::grain(n, pj.len(), 1) > 1;
    let min_len = if serial { pieces.len().max(1) } else { 1 };
    let run = Run {
        pos,
        vel,
        omega,
        radius,
        mass,
        material,
        mu_r,
        inter,
        pj,
        i_start,
        dt,
    };
    pieces
        .into_par_iter()
        .with_min_len(min_len)
        .for_each(|(c0, mut slots, f, t)| run.particles(c0, &mut slots, f, t));
}

/// What the law reads of one particle.
struct Body {
    pos: Vec3,
    vel: Vec3,
    omega: Vec3,
    radius: f64,
    mass: f64,
    material: u16,
    mu_r: f64,
}

/// What every run of particles reads.
struct Run<'a> {
    pos: &'a [Vec3],
    vel: &'a [Vec3],
    omega: &'a [Vec3],
    radius: &'a [f64],
    mass: &'a [f64],
    material: &'a [u16],
    mu_r: &'a [f64],
    inter: &'a Interactions,
    pj: &'a [u32],
    i_start: &'a [u32],
    dt: f64,
}

impl Run<'_> {
    /// The slots of the particles `c0..c0 + force.len()`; each particle's first-body sums.
    fn particles(&self, c0: usize, slots: &mut Slots, force: &mut [Vec3], torque: &mut [Vec3]) {
        let base = self.i_start[c0] as usize;
        for (k, (fi, ti)) in force.iter_mut().zip(torque.iter_mut()).enumerate() {
            let i = c0 + k;
            // a slot apart adds nothing: a sum that starts at +0 is never -0, so adding its
            // zero would not change a bit
            let (mut fs, mut ts) = (Vec3::zeros(), Vec3::zeros());
            let first = self.body(i);
            for s in self.i_start[i] as usize..self.i_start[i + 1] as usize {
                if let Some([f, t]) = self.slot(&first, self.pj[s] as usize, s - base, slots) {
                    fs += f;
                    ts += t;
                }
            }
            (*fi, *ti) = (fs, ts);
        }
    }

    /// What the law reads of particle `i`.
    #[inline(always)]
    fn body(&self, i: usize) -> Body {
        Body {
            pos: self.pos[i],
            vel: self.vel[i],
            omega: self.omega[i],
            radius: self.radius[i],
            mass: self.mass[i],
            material: self.material[i],
            mu_r: self.mu_r[i],
        }
    }

    /// One slot (`l` from the run's first) of first particle `a`: its law when the particles
    /// overlap, clearing otherwise. Updates the slot; returns the force and moment on `a`.
    #[inline(always)]
    fn slot(&self, a: &Body, j: usize, l: usize, slots: &mut Slots) -> Option<[Vec3; 2]> {
        let d = self.pos[j] - a.pos;
        let (ri, rj) = (a.radius, self.radius[j]);
        let rs = ri + rj;
        let dist2 = d.norm_squared();
        if dist2 >= rs * rs {
            if slots.contact[l].overlap != 0.0 {
                // parted since the last step: forget the spring, clear the output
                slots.ft[l] = Vec3::zeros();
                slots.mr[l] = Vec3::zeros();
                slots.force[l] = PairForce::default();
                slots.contact[l] = PairContact::default();
            }
            return None;
        }
        let dist = dist2.sqrt();
        // one division instead of three (nalgebra divides component by component)
        let n = d * (1.0 / dist);
        let overlap = rs - dist;
        let (li, lj) = (ri - 0.5 * overlap, rj - 0.5 * overlap);
        let (vj, wj) = (self.vel[j], self.omega[j]);
        let vci = a.vel + a.omega.cross(&(n * li));
        let vcj = vj - wj.cross(&(n * lj));
        let (mi, mj) = (a.mass, self.mass[j]);
        let ms = mi + mj;
        // R* = ri rj / rs and m* = mi mj / ms with one division
        let q = 1.0 / (rs * ms);
        let model = self.inter.pair(a.material, self.material[j]);
        // without a rolling law the stored moment and mu_r are never read: leave them in memory
        let rolls = model.has_rolling();
        let kin = Kinematics {
            normal: n,
            overlap,
            radius_eff: ri * rj * ms * q,
            mass_eff: mi * mj * rs * q,
            v_rel: vcj - vci,
            w_rel: wj - a.omega,
            mu_r: if rolls {
                self.inter.mu_r_mix.mix(a.mu_r, self.mu_r[j])
            } else {
                0.0
            },
        };
        let mut h = History {
            ft: slots.ft[l],
            mr: if rolls { slots.mr[l] } else { Vec3::zeros() },
        };
        let c = model.evaluate(&kin, self.dt, &mut h);
        slots.ft[l] = h.ft;
        if rolls {
            slots.mr[l] = h.mr;
        }
        let nxt = n.cross(&c.tangential);
        slots.force[l] = PairForce {
            force: c.force,
            torque_2: nxt * lj - c.rolling_moment,
        };
        slots.contact[l] = PairContact {
            overlap,
            normal: c.normal,
            tangential_sq: c.tangential.norm_squared(),
        };
        Some([c.force, nxt * li + c.rolling_moment])
    }
}
