//! The runtime effects: hooks called in the stages and steps they ask for (glue and rotation
//! lock at the caps, ring-to-ring friction, a compliant top cap, drive friction, the seed's
//! friction schedule).
use super::{Effect, RunCtx, Stage};
use crate::device::{Device, Drive};
use crate::engine::World;
use crate::measure::boundary::Channels;
use crate::Vec3;

/// Glue (x, y tied to the cap) or rotation lock for the spheres touching a cap at the start
/// of shear.
pub(super) struct CapGlue {
    pub(super) glue: bool,
}
impl Effect for CapGlue {
    fn name(&self) -> &str {
        if self.glue {
            "cap_glue"
        } else {
            "cap_rotation_lock"
        }
    }
    fn begin_stage(&mut self, ctx: &mut RunCtx) {
        if ctx.stage != Stage::Shear {
            return;
        }
        let nb = ctx.neighbours;
        for (group, cap_wall) in ctx.device.caps().into_iter().enumerate() {
            for s in 0..nb.wp.len() {
                if nb.ww[s] == cap_wall.0 && nb.wall_contact[s].overlap > 0.0 {
                    let i = nb.wp[s] as usize;
                    if self.glue {
                        ctx.world.particles.glue[i] = group as u8 + 1;
                    } else {
                        ctx.world.particles.spin_lock[i] = true;
                        ctx.world.particles.omega[i] = Vec3::zeros();
                    }
                }
            }
        }
        if ctx.world.glue_velocity.len() < 2 {
            ctx.world.glue_velocity = vec![Vec3::zeros(); 2];
        }
    }
    /// Each cap holds its glued spheres: the force that takes (minus the contact forces they
    /// feel along x) is part of that cap's shear force, at the bottom (tau) and at the top.
    /// It needs x among the axes a glued sphere is held along.
    fn measure(&self, c: &mut Channels, world: &World, device: &Device) {
        const _: () = assert!(crate::engine::particles::GLUE_HOLDS[0]);
        if !self.glue {
            return;
        }
        let p = &world.particles;
        let held = |group: u8| -> f64 {
            (0..p.len())
                .filter(|&i| p.glue[i] == group)
                .map(|i| p.force[i].x)
                .sum::<f64>()
                / device.area_m2
                / 1e3
        };
        c.tau_kpa -= held(1);
        c.tau_top_kpa += held(2);
    }
    fn each_step(&mut self, ctx: &mut RunCtx) {
        if self.glue && ctx.stage == Stage::Shear {
            let b = &ctx.device.bodies.bodies;
            ctx.world.glue_velocity = vec![
                b[ctx.device.bottom_cap].velocity,
                b[ctx.device.top_cap].velocity,
            ];
        }
    }
}

pub(super) struct RingRingFriction {
    pub(super) mu: f64,
}
impl Effect for RingRingFriction {
    fn name(&self) -> &str {
        "ring_ring_friction"
    }
    fn each_step(&mut self, ctx: &mut RunCtx) {
        if ctx.stage != Stage::Shear || self.mu == 0.0 {
            return;
        }
        // the rings' weights: their masses are real, whatever the grains' scaling
        let g = ctx.world.real_gravity().norm();
        let lateral = ctx.device.lateral.clone();
        let bodies = &mut ctx.device.bodies.bodies;
        let n = lateral.len();
        let v: Vec<f64> = lateral.iter().map(|b| bodies[*b].velocity.x).collect();
        let m: Vec<f64> = lateral.iter().map(|b| bodies[*b].mass_kg).collect();
        // ring k carries the rings above it; regularised sign over 1 mm/s
        let sign = |dv: f64| (dv / 1e-3).tanh();
        for k in 0..n {
            let above: f64 = m[k + 1..].iter().sum::<f64>() * g;
            let below: f64 = m[k..].iter().sum::<f64>() * g;
            let mut f = 0.0;
            if k + 1 < n {
                f -= self.mu * above * sign(v[k] - v[k + 1]);
            }
            if k > 0 {
                f -= self.mu * below * sign(v[k] - v[k - 1]);
            }
            bodies[lateral[k]].applied_force.x = f;
        }
    }
}

pub(super) struct VerticalCompliance {
    stiffness: f64,
    /// Cap position, force and contact stiffness when shear began.
    z0: Option<f64>,
    f0: f64,
    k0: f64,
}

impl VerticalCompliance {
    /// A top cap on a spring of `stiffness` (N/m) from the start of shear.
    pub(super) fn new(stiffness: f64) -> Self {
        Self {
            stiffness,
            z0: None,
            f0: 0.0,
            k0: 0.0,
        }
    }
}

/// Largest speed of a compliant top cap (m/s), as the consolidation servo's default.
const COMPLIANT_CAP_SPEED: f64 = 0.05;

impl Effect for VerticalCompliance {
    fn name(&self) -> &str {
        "vertical_compliance"
    }
    fn state(&self) -> Vec<f64> {
        match self.z0 {
            Some(z0) => vec![z0, self.f0, self.k0],
            None => Vec::new(),
        }
    }
    fn restore(&mut self, state: &[f64]) {
        if let [z0, f0, k0] = state {
            self.z0 = Some(*z0);
            self.f0 = *f0;
            self.k0 = *k0;
        }
    }
    fn each_step(&mut self, ctx: &mut RunCtx) {
        if ctx.stage != Stage::Shear || self.stiffness <= 0.0 {
            return;
        }
        let top = ctx.device.top_cap;
        let b = &mut ctx.device.bodies.bodies[top];
        let z = b.displacement.z;
        let (z0, f0) = match self.z0 {
            Some(z0) => (z0, self.f0),
            None => {
                self.z0 = Some(z);
                self.f0 = b.force.z;
                self.k0 = b.stiffness.max(0.0);
                (z, b.force.z)
            }
        };
        let target = z0 + (b.force.z - f0) / self.stiffness;
        // relax towards the spring's position: the specimen is stiffer than the spring, and a
        // full jump would overshoot and grow; k / (k + k_contacts) converges. The contact
        // stiffness is floored at a tenth of its value when shear began (a cap that loses its
        // contacts for a step must not jump), and the speed is limited.
        let kc = b.stiffness.max(0.1 * self.k0);
        let relax = self.stiffness / (self.stiffness + kc);
        let v =
            (relax * (target - z) / ctx.world.dt).clamp(-COMPLIANT_CAP_SPEED, COMPLIANT_CAP_SPEED);
        b.drive[2] = Drive::Velocity(v);
    }
}

pub(super) struct DeviceFriction {
    pub(super) force: f64,
}
impl Effect for DeviceFriction {
    fn name(&self) -> &str {
        "device_friction"
    }
    fn measure(&self, c: &mut Channels, _world: &World, device: &Device) {
        let v = device.bodies.bodies[device.bottom_cap].velocity.x;
        c.tau_kpa += (v / 1e-6).tanh() * self.force / device.area_m2 / 1e3;
    }
}

/// The seed's gravel friction schedule as a function of the strain path.
pub(super) struct FrictionSchedule;

/// Friction of the seed's schedule at shear strain `g` (%), monotonic.
pub fn scheduled_friction(g: f64) -> f64 {
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t.clamp(0.0, 1.0);
    if g <= 0.5 {
        lerp(0.5, 0.365, g / 0.5)
    } else if g <= 1.0 {
        lerp(0.365, 0.325, (g - 0.5) / 0.5)
    } else if g <= 2.5 {
        0.325
    } else {
        lerp(0.325, 0.365, (g - 2.5) / 0.5)
    }
}

/// Friction of the seed's cyclic schedule (section 5.2): "this value starts from 0.5 at the
/// initiation of shear and gradually decreases to 0.365 ... This gradual decrease ... occurs
/// during the first cycle of loading", then stays. `progress` is the fraction of the cycle done.
pub fn cyclic_friction(cycle: u32, progress: f64) -> f64 {
    if cycle == 0 {
        0.5 - 0.135 * progress.clamp(0.0, 1.0)
    } else {
        0.365
    }
}

impl Effect for FrictionSchedule {
    fn name(&self) -> &str {
        "friction_schedule"
    }
    fn each_step(&mut self, ctx: &mut RunCtx) {
        if ctx.stage != Stage::Shear {
            return;
        }
        let mu = match ctx.cycle_progress {
            Some(p) => cyclic_friction(ctx.cycle, p),
            None => scheduled_friction(ctx.gamma_pct.abs()),
        };
        let inter = &mut ctx.world.interactions;
        for m in inter.particle.iter_mut() {
            m.tangential.set_friction(mu);
        }
        let n = inter.materials;
        for w in ctx.device.caps().map(|w| w.0) {
            for a in 0..n {
                inter.wall[w as usize * n + a].tangential.set_friction(mu);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friction_schedule_follows_the_seed() {
        assert_eq!(scheduled_friction(0.0), 0.5);
        assert!((scheduled_friction(0.5) - 0.365).abs() < 1e-12);
        assert!((scheduled_friction(2.0) - 0.325).abs() < 1e-12);
        assert!((scheduled_friction(5.0) - 0.365).abs() < 1e-12);
        // cyclic: the fall spans the first cycle, whatever its strain, then it stays
        assert_eq!(cyclic_friction(0, 0.0), 0.5);
        assert!((cyclic_friction(0, 0.5) - 0.4325).abs() < 1e-12);
        assert!((cyclic_friction(0, 1.0) - 0.365).abs() < 1e-12);
        assert!((cyclic_friction(3, 0.2) - 0.365).abs() < 1e-12);
    }
}
