//! The built-in effects. Each is a small struct implementing [`Effect`] and one catalogue row.
use super::{Catalogue, Effect, EffectInfo, KnobKey, KnobValue, Param, RunCtx, Stage};
use crate::device::{Device, Drive};
use crate::engine::World;
use crate::error::{bail, Result};
use crate::measure::boundary::Channels;
use crate::scenario::shear::{ShearScenario, CAP_FRICTION_RANGE, RING_FRICTION_RANGE};
use crate::Vec3;

fn p(
    name: &'static str,
    unit: &'static str,
    default: Option<f64>,
    min: f64,
    max: f64,
    probe: f64,
) -> Param {
    Param {
        name,
        unit,
        default,
        min,
        max,
        probe,
    }
}

fn switch() -> Vec<Param> {
    Vec::new()
}

/// A knob's key set to its parameter `param`.
fn key(key: &'static str, param: &'static str) -> KnobKey {
    KnobKey {
        key,
        value: KnobValue::Param(param),
    }
}

/// A knob's key set to a fixed TOML value.
fn fixed(key: &'static str, value: &'static str) -> KnobKey {
    KnobKey {
        key,
        value: KnobValue::Fixed(value),
    }
}

/// The catalogue of built-in effects.
pub fn builtin() -> Catalogue {
    let mut c = Catalogue::empty();
    contact_and_device(&mut c);
    runtime(&mut c);
    c
}

/// The knobs over contact and device keys, and the ring-to-ring friction.
fn contact_and_device(c: &mut Catalogue) {
    c.register(
        EffectInfo {
            name: "rolling_resistance",
            params: vec![p("mu_r", "-", Some(0.0), 0.0, 1.0, 0.1)],
            physics: "Uniform rolling resistance (rrlinear bend spring, M_r <= mu_r R* F_n) at every particle contact: stands for grain angularity that spheres lack.",
            signature: "Higher peak and residual tau/sigma'_v, stiffer small-strain response, more dilation (smaller r_u) after phase transformation.",
            shear_only: false,
            keys: vec![fixed("contact.rolling", "\"rrlinear\""), key("specimen.mu_r", "mu_r")],
        },
        |v| Ok(Box::new(RollingResistance { mu_r: v["mu_r"] })),
    );
    c.register(
        EffectInfo {
            name: "shape_rolling_resistance",
            params: vec![p("multiplier", "-", Some(0.0), 0.0, 1.0, 0.3)],
            physics: "Per-particle mu_r = multiplier (1 - sphericity) from the TST table (seed eq. 4.4): rolling resistance distributed by shape.",
            signature: "Like uniform rolling resistance but with a broader fabric: changes the cycles to liquefaction and post-peak softening more than the peak.",
            shear_only: false,
            keys: vec![fixed("contact.rolling", "\"rrlinear\""), key("specimen.mu_r_multiplier", "multiplier")],
        },
        |v| Ok(Box::new(ShapeRollingResistance { multiplier: v["multiplier"] })),
    );
    c.register(
        EffectInfo {
            name: "cap_friction",
            params: vec![p("mu", "-", None, CAP_FRICTION_RANGE.0, CAP_FRICTION_RANGE.1, 0.5)],
            physics: "Particle-cap friction: how much shear the caps can transmit into the specimen (seed groups A, B, C, D).",
            signature: "Low friction: tau limited by sliding at the caps, early plateau, ring profile with gaps at the caps; high friction: simple shear reaches the specimen.",
            shear_only: false,
            keys: vec![key("device.cap_friction", "mu")],
        },
        |v| Ok(Box::new(WallFriction { caps: true, mu: v.get("mu").copied() })),
    );
    c.register(
        EffectInfo {
            name: "ring_friction",
            params: vec![p("mu", "-", None, RING_FRICTION_RANGE.0, RING_FRICTION_RANGE.1, 0.2)],
            physics: "Particle-ring friction (Teflon-coated rings are frictionless in the seed): shear carried by the rings instead of the specimen.",
            signature: "tau rises more slowly at small strain, sigma'_v drops less; K changes.",
            shear_only: false,
            keys: vec![key("device.ring_friction", "mu")],
        },
        |v| Ok(Box::new(WallFriction { caps: false, mu: v.get("mu").copied() })),
    );
    c.register(
        EffectInfo {
            name: "ring_ring_friction",
            params: vec![p("mu", "-", Some(0.0), 0.0, 1.0, 0.2)],
            physics: "Coulomb friction between adjacent rings under the weight of the rings above: the stack resists being sheared.",
            signature: "Rings lag behind the caps (displacement gaps), tau slightly higher at small strain.",
            shear_only: true,
            keys: Vec::new(),
        },
        |v| Ok(Box::new(RingRingFriction { mu: v["mu"] })),
    );
    c.register(
        EffectInfo {
            name: "end_rings_fixed",
            params: vec![p("count", "rings", None, 0.0, 10.0, 1.0)],
            physics:
                "Rings held by each cap (seed A-3, B-3): at the bottom the ones next to it move with it, at the top the ones below the ring the cap sits in stay with it.",
            signature:
                "Better shear transfer: smaller gaps at the caps, higher tau after the peak.",
            shear_only: false,
            keys: vec![KnobKey {
                key: "device.stacked_ring.end_rings_fixed",
                value: KnobValue::Whole("count"),
            }],
        },
        |v| {
            Ok(Box::new(EndRingsFixed {
                count: v.get("count").copied(),
            }))
        },
    );
}

/// The runtime effects of the cap, the device and the friction schedule, and the dashpots.
fn runtime(c: &mut Catalogue) {
    c.register(
        EffectInfo {
            name: "cap_glue",
            params: switch(),
            physics: "Spheres touching the caps at the end of consolidation cannot slide: their x and y move with the cap (seed A-5).",
            signature: "Ring profile follows ideal simple shear; typical undrained response with a clear phase transformation.",
            shear_only: true,
            keys: Vec::new(),
        },
        |_| Ok(Box::new(CapGlue { glue: true })),
    );
    c.register(
        EffectInfo {
            name: "cap_rotation_lock",
            params: switch(),
            physics: "Spheres touching the caps at the end of consolidation cannot rotate (seed A-4).",
            signature: "With low cap friction less shear reaches the specimen; the ring profile freezes early.",
            shear_only: true,
            keys: Vec::new(),
        },
        |_| Ok(Box::new(CapGlue { glue: false })),
    );
    c.register(
        EffectInfo {
            name: "vertical_compliance",
            params: vec![p("stiffness_n_m", "N/m", Some(0.0), 0.0, 1e12, 1e7)],
            physics: "The top cap rests on a spring during shear (0 = rigid): constant volume is imperfect, the specimen can dilate or contract a little.",
            signature: "Smaller excursions of r_u (both signs), softer stress path.",
            shear_only: true,
            keys: Vec::new(),
        },
        |v| Ok(Box::new(VerticalCompliance { stiffness: v["stiffness_n_m"], z0: None, f0: 0.0, k0: 0.0 })),
    );
    c.register(
        EffectInfo {
            name: "device_friction",
            params: vec![p("force_n", "N", Some(0.0), 0.0, 1e4, 20.0)],
            physics: "Coulomb friction in the horizontal drive, added to the measured shear force (in the direction of motion).",
            signature: "A constant offset of tau that flips sign with the direction of shear; largest relative error at small strain.",
            shear_only: true,
            keys: Vec::new(),
        },
        |v| Ok(Box::new(DeviceFriction { force: v["force_n"] })),
    );
    c.register(
        EffectInfo {
            name: "friction_schedule",
            params: switch(),
            physics: "The seed's gravel friction during shear: 0.5 falling to 0.365 by 0.5 % strain, 0.325 from about 1 to 2.5 %, back to 0.365 after 3 % (cyclic: 0.5 falling to 0.365 through the first cycle, by its stress path, then constant). Caps follow the particles.",
            signature: "Higher tau at small strain, a dip at medium strain, recovery at large strain.",
            shear_only: true,
            keys: Vec::new(),
        },
        |_| Ok(Box::new(FrictionSchedule)),
    );
    c.register(
        EffectInfo {
            name: "viscous_damping",
            params: vec![p("beta", "-", Some(0.0), 0.0, 1.0, 0.1)],
            physics: "Contact dashpots in the normal and shear directions with damping ratio beta, in place of the scenario's restitution or damping ratios.",
            signature: "Rate-dependent extra tau that grows with the shear rate; quieter curves.",
            shear_only: false,
            keys: Vec::new(),
        },
        |v| Ok(Box::new(ViscousDamping { beta: v["beta"] })),
    );
}

struct RollingResistance {
    mu_r: f64,
}
impl Effect for RollingResistance {
    fn name(&self) -> &str {
        "rolling_resistance"
    }
    fn configure(&self, s: &mut ShearScenario) -> Result<()> {
        s.contact.rolling = contact::RollingChoice::RrLinear.name().into();
        s.specimen.mu_r = Some(self.mu_r);
        Ok(())
    }
}

struct ShapeRollingResistance {
    multiplier: f64,
}
impl Effect for ShapeRollingResistance {
    fn name(&self) -> &str {
        "shape_rolling_resistance"
    }
    fn configure(&self, s: &mut ShearScenario) -> Result<()> {
        if s.specimen.kind != "tst" {
            bail!(
                "effects.shape_rolling_resistance needs a TST specimen (specimen.type = \"tst\")"
            );
        }
        s.contact.rolling = contact::RollingChoice::RrLinear.name().into();
        s.specimen.mu_r = None;
        s.specimen.mu_r_multiplier = self.multiplier;
        Ok(())
    }
}

struct WallFriction {
    caps: bool,
    mu: Option<f64>,
}
impl Effect for WallFriction {
    fn name(&self) -> &str {
        if self.caps {
            "cap_friction"
        } else {
            "ring_friction"
        }
    }
    fn configure(&self, s: &mut ShearScenario) -> Result<()> {
        if let Some(mu) = self.mu {
            if self.caps {
                s.device.cap_friction = mu;
            } else {
                s.device.ring_friction = mu;
            }
        }
        Ok(())
    }
}

struct EndRingsFixed {
    count: Option<f64>,
}
impl Effect for EndRingsFixed {
    fn name(&self) -> &str {
        "end_rings_fixed"
    }
    fn configure(&self, s: &mut ShearScenario) -> Result<()> {
        if let Some(n) = self.count {
            match s.device.stacked_ring.as_mut() {
                Some(g) => g.end_rings_fixed = n.round() as usize,
                None => bail!("effects.end_rings_fixed needs a stacked-ring device"),
            }
        }
        Ok(())
    }
}

struct ViscousDamping {
    beta: f64,
}
impl Effect for ViscousDamping {
    fn name(&self) -> &str {
        "viscous_damping"
    }
    fn configure(&self, s: &mut ShearScenario) -> Result<()> {
        if self.beta > 0.0 {
            s.contact.restitution = None;
            s.contact.normal_damping_ratio = Some(self.beta);
            s.contact.shear_damping_ratio = Some(self.beta);
        }
        Ok(())
    }
}

/// Glue (x, y tied to the cap) or rotation lock for the spheres touching a cap at the start
/// of shear.
struct CapGlue {
    glue: bool,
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

struct RingRingFriction {
    mu: f64,
}
impl Effect for RingRingFriction {
    fn name(&self) -> &str {
        "ring_ring_friction"
    }
    fn each_step(&mut self, ctx: &mut RunCtx) {
        if ctx.stage != Stage::Shear || self.mu == 0.0 {
            return;
        }
        let g = ctx.world.gravity.norm();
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

struct VerticalCompliance {
    stiffness: f64,
    /// Cap position, force and contact stiffness when shear began.
    z0: Option<f64>,
    f0: f64,
    k0: f64,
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

struct DeviceFriction {
    force: f64,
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
struct FrictionSchedule;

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

    #[test]
    fn catalogue_checks_names_and_ranges() {
        let c = builtin();
        let t: toml::Table = toml::from_str("mu = 0.4").unwrap();
        assert!(c.make("cap_friction", &t).unwrap().is_some());
        let bad: toml::Table = toml::from_str("mu = 7.0").unwrap();
        let err = |r: Result<Option<Box<dyn Effect>>>| r.err().expect("an error").to_string();
        assert!(err(c.make("cap_friction", &bad)).contains("outside"));
        let unknown: toml::Table = toml::from_str("grip = 1").unwrap();
        assert!(err(c.make("cap_friction", &unknown)).contains("grip"));
        assert!(c.make("warp_drive", &toml::Table::new()).is_err());
        let off: toml::Table = toml::from_str("enabled = false").unwrap();
        assert!(c.make("cap_glue", &off).unwrap().is_none());
    }
}
