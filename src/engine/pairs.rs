//! The sphere-sphere half of the force stage.
//!
//! The slots are sorted by first particle, so a run of particles owns a run of slots: work is
//! split into runs of [`PARTICLE_CHUNK`] particles. Each particle's slots are evaluated in
//! list order and their force and moment on it summed as they come into the particle's force
//! and moment, where the gather goes on; only the second particle's share ([`PairForce`]) is
//! written out, for the gather. No slot's output goes through memory twice.
use super::interactions::Interactions;
use super::neighbours::{Neighbours, PairForce, SlotContact};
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
    contact: &'a mut [SlotContact],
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
        let slots = Slots {
            ft: front(&mut ft, len),
            mr: front(&mut mr, len),
            force: front(&mut f, len),
            contact: front(&mut c, len),
        };
        pieces.push((c0, slots, front(&mut fo, c1 - c0), front(&mut to, c1 - c0)));
    }
    let min_len = if super::serial(n, pj.len()) {
        pieces.len().max(1)
    } else {
        1
    };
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

/// The first `len` items of `rest`, which keeps the others.
fn front<'a, T>(rest: &mut &'a mut [T], len: usize) -> &'a mut [T] {
    let (head, tail) = std::mem::take(rest).split_at_mut(len);
    *rest = tail;
    head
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
                slots.contact[l] = SlotContact::default();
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
        slots.contact[l] = SlotContact {
            overlap,
            normal: c.normal,
            tangential_sq: c.tangential.norm_squared(),
            stiffness: c.stiffness,
        };
        Some([c.force, nxt * li + c.rolling_moment])
    }
}

#[cfg(test)]
mod tests {
    use crate::engine::{BroadPhaseKind, Engine, Particles, World};
    use crate::scenario::common::ContactSpec;
    use crate::Vec3;
    use contact::Material;

    /// Two unequal spheres pressed together, sliding and spinning, with and without rolling
    /// resistance: the pair stage and the gather must give them opposite forces and moments
    /// that balance about the origin, (x1 - x2) x F1 + M1 + M2 = 0. A lever arm taken from
    /// the wrong sphere (l_i for l_j) breaks the balance by (r_j - r_i) |n x F_t|: half the
    /// largest moment here (measured).
    #[test]
    fn a_pair_contact_balances_forces_and_moments() {
        for rolling in ["none", "rrlinear"] {
            let steel = Material::new(200e9, 0.3, 7800.0).unwrap();
            let mut p = Particles::default();
            let (r1, r2) = (0.004, 0.006);
            let n = Vec3::new(1.0, 0.5, -0.3).normalize();
            p.push(Vec3::new(0.01, 0.02, 0.03), r1, 7800.0, 0);
            p.push(
                Vec3::new(0.01, 0.02, 0.03) + n * (r1 + r2 - 2e-5),
                r2,
                7800.0,
                0,
            );
            p.vel[1] = Vec3::new(0.0, 0.3, 0.2);
            p.omega[0] = Vec3::new(5.0, -2.0, 1.0);
            p.omega[1] = Vec3::new(-1.0, 4.0, 3.0);
            p.mu_r = vec![0.1, 0.3];
            let spec = ContactSpec {
                friction: 0.5,
                rolling: rolling.into(),
                ..ContactSpec::default()
            };
            let interactions = spec.interactions(&[steel], &[]).unwrap();
            let mut world = World::new(p, Default::default(), interactions, 1e-7);
            let mut engine = Engine::new(BroadPhaseKind::Parry, 1e-3);
            // a few steps, so that the shear spring and the rolling moment have history
            for _ in 0..20 {
                engine.step(&mut world, &mut ()).unwrap();
            }
            let p = &world.particles;
            let (f1, f2) = (p.force[0], p.force[1]);
            assert!(f1.norm() > 100.0, "{rolling}: the spheres must press: {f1}");
            assert!(
                (f1 + f2).norm() <= 1e-12 * f1.norm(),
                "{rolling}: {f1} and {f2}"
            );
            let tangential = f1 - n * f1.dot(&n);
            assert!(
                tangential.norm() > 1e-3 * f1.norm(),
                "{rolling}: no sliding force"
            );
            let balance = (p.pos[0] - p.pos[1]).cross(&f1) + p.torque[0] + p.torque[1];
            let scale = p.torque[0].norm().max(p.torque[1].norm());
            assert!(scale > 0.0);
            assert!(
                balance.norm() <= 1e-9 * scale,
                "{rolling}: moments off balance by {:e} of {scale:e}",
                balance.norm()
            );
            let history = engine.neighbours.pair_rolling[0].norm();
            assert_eq!(
                history > 0.0,
                rolling == "rrlinear",
                "{rolling}: rolling moment {history}"
            );
        }
    }
}
