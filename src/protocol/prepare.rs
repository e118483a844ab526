//! Stage 1, preparation (seed 3.3): grains placed without overlap at a fraction of their
//! radius, grown to full size frictionless, then given the preparation friction and gravity
//! and left to settle on the bottom cap.
//!
//! The radius expansion is gated by speed: a growth step is taken only while every grain
//! moves slower than `preparation.expansion_max_speed_m_s`; otherwise the packing cycles at
//! its present radii until it has calmed. Growing radii push on their contacts, and a packing
//! that keeps growing while it is agitated pumps energy in faster than its contacts dissipate
//! it: ungated, every quick steel twin passed 35 m/s and some seeds tripped the 50 m/s
//! runaway guard. The gate bounds what the growth can inject.
use super::progress::Progress;
use super::stopped;
use crate::device::{Device, Drive};
use crate::engine::{Engine, Particles, World};
use crate::error::{bail, Result};
use crate::scenario::shear::{Built, ShearScenario};
use crate::scenario::simulation::Kind;
use crate::specimen::{placement, solid_volume, Grain};
use crate::Vec3;
use std::path::Path;

/// How much lower than `preparation.initial_void_ratio` a packing's generation volume may be
/// when the device cannot hold the scenario's value for the grains drawn: the grains of a
/// TST table have another total volume for each seed, and a device sized for one seed is a
/// little short for some others. Beyond it the preparation refuses and names the keys.
pub const START_VOID_RATIO_MARGIN: f64 = 0.05;

/// The densest generation volume the placement accepts (as a void ratio at full radii).
const MIN_GENERATION_VOID_RATIO: f64 = 0.35;

/// The grains, the device and the placement of a scenario: what every preparation starts from.
#[derive(Clone)]
pub(crate) struct Stages {
    pub sc: ShearScenario,
    pub built: Built,
    pub grains: Vec<Grain>,
    pub positions: Vec<Vec3>,
    /// Solid volume of the grains (m^3).
    pub solid: f64,
    /// Height of the generation volume, where the top cap starts (m).
    pub start_height: f64,
    /// Why the generation volume is not the scenario's, if it is not.
    pub start_note: Option<String>,
}

/// What the radius expansion went through.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExpansionStats {
    /// Steps of the expansion, paused ones included.
    pub steps: u64,
    /// Steps in which the growth waited for the packing to calm.
    pub paused_steps: u64,
    /// Largest grain speed reached (m/s).
    pub peak_speed_m_s: f64,
    /// Largest kinetic energy of the grains (J).
    pub peak_kinetic_j: f64,
}

/// Grains, device and placement for packing seed `seed`.
pub(crate) fn stages(sc: ShearScenario, scenario_dir: &Path, seed: u64) -> Result<Stages> {
    let built = sc.build_device()?;
    let grains = sc.specimen.grains(scenario_dir, seed)?;
    let solid = solid_volume(&grains);
    let dev = &built.device;
    let (start_height, start_note) = start_height(&sc, dev, solid)?;
    let e_max_gen = dev.area_m2 * start_height / solid - 1.0;
    if e_max_gen < MIN_GENERATION_VOID_RATIO {
        bail!(
            "the device is too small for the specimen: {} grains would fill it at void ratio {e_max_gen:.3}",
            grains.len()
        );
    }
    let region = if sc.device.kind == "shear_box" {
        placement::Region::Box {
            half: dev.half_width_m,
            z0: 0.0,
            z1: start_height,
        }
    } else {
        placement::Region::Cylinder {
            radius: dev.half_width_m,
            z0: 0.0,
            z1: start_height,
        }
    };
    let positions = placement::place(
        &grains,
        sc.preparation.initial_radius_fraction,
        region,
        seed,
    )?;
    Ok(Stages {
        sc,
        built,
        grains,
        positions,
        solid,
        start_height,
        start_note,
    })
}

/// Where the top cap starts: at `preparation.initial_void_ratio` for these grains, or at the
/// top of the device when that is a little higher than the device (within
/// [`START_VOID_RATIO_MARGIN`]), with a note saying so.
fn start_height(sc: &ShearScenario, dev: &Device, solid: f64) -> Result<(f64, Option<String>)> {
    let Some(e0) = sc.preparation.initial_void_ratio else {
        return Ok((dev.height_m, None));
    };
    let h = solid * (1.0 + e0) / dev.area_m2;
    let e_device = dev.area_m2 * dev.height_m / solid - 1.0;
    if h <= dev.height_m + 1e-12 {
        return Ok((h, None));
    }
    if e0 - e_device <= START_VOID_RATIO_MARGIN {
        let note = format!(
            "preparation.initial_void_ratio = {e0} needs {h:.4} m for this packing's grains; the device \
             holds {:.4} m, so the top cap starts at its top (generation void ratio {e_device:.4})",
            dev.height_m
        );
        return Ok((dev.height_m, Some(note)));
    }
    let taller = match &sc.device.stacked_ring {
        Some(r) => {
            let rings = ((h - dev.height_m) / r.ring_thickness_m).ceil() as usize;
            format!(
                "add rings (device.stacked_ring.rings = {}, {rings} more)",
                r.rings + rings
            )
        }
        None => format!("raise the box (device.shear_box.height_m = {h:.4})"),
    };
    // below this the grains could not be placed in the device at any generation void ratio
    let lowest = e_device + START_VOID_RATIO_MARGIN;
    let lower = if lowest >= MIN_GENERATION_VOID_RATIO {
        format!(" or set preparation.initial_void_ratio to at most {lowest:.3}")
    } else {
        String::new()
    };
    bail!(
        "preparation.initial_void_ratio = {e0} needs a height of {h:.4} m for these grains but the device holds \
         {:.4} m ({:.1} % short, more than the {START_VOID_RATIO_MARGIN} the preparation may take off the void \
         ratio); {taller}{lower}",
        dev.height_m,
        100.0 * (h / dev.height_m - 1.0),
    )
}

/// Verlet skin ([`SimulationSpec::skin`](crate::scenario::simulation::SimulationSpec::skin)).
pub(crate) fn skin(sc: &ShearScenario, grains: &[Grain]) -> f64 {
    sc.simulation.skin(grains.iter().map(|g| g.radius))
}

impl Stages {
    /// Interaction table with particle friction `mu`, rolling on or off, and the device's
    /// friction or none.
    pub fn interactions(
        &self,
        mu: f64,
        rolling: bool,
        walls: bool,
    ) -> Result<crate::engine::Interactions> {
        let mut c = self.sc.contact.clone();
        c.friction = mu;
        if !rolling {
            c.rolling = "none".into();
        }
        let (cap, ring) = if walls {
            (self.sc.device.cap_friction, self.sc.device.ring_friction)
        } else {
            (0.0, 0.0)
        };
        let wc = self.sc.wall_contacts(&self.built.device, cap, ring);
        c.interactions(&self.built.materials, &wc)
    }

    /// A fresh world at the start of preparation: small grains, top cap at the start height,
    /// every contact frictionless, grain to grain and grain to part (seed 3.2 and 4.2: "the
    /// friction value between all the elements are set as zero during the radius expansion"),
    /// unless `preparation.expansion_part_friction` keeps the parts' friction.
    pub fn initial(&self, fraction: f64) -> Result<(World, Device)> {
        let mut device = self.built.device.clone();
        // rings and box walls are held in line until shear starts
        for b in device.bodies.bodies.iter_mut() {
            b.drive = [Drive::Fixed; 3];
        }
        let mut walls = std::mem::take(&mut device.walls);
        let top = walls.find("top_cap").expect("top cap");
        let drop = device.height_m - self.start_height;
        walls.get_mut(top).translate(Vec3::new(0.0, 0.0, -drop));
        let mut p = Particles::default();
        let m = &self.built.materials[self.built.particle_material as usize];
        let scale = self.sc.simulation.density_scaling();
        for (g, x) in self.grains.iter().zip(&self.positions) {
            let i = p.push(
                *x,
                g.radius * fraction,
                m.density_kg_m3 * scale,
                self.built.particle_material,
            ) as usize;
            p.mu_r[i] = 0.0;
        }
        let interactions =
            self.interactions(0.0, false, self.sc.preparation.expansion_part_friction)?;
        let mut world = World::new(p, walls, interactions, self.sc.simulation.dt_s)
            .with_local_damping(self.sc.preparation.local_damping);
        world.mass_scaling = scale;
        Ok((world, device))
    }
}

/// Largest grain speed (m/s) and the grains' kinetic energy (J).
fn agitation(p: &Particles) -> (f64, f64) {
    let mut v2max: f64 = 0.0;
    let mut kinetic = 0.0;
    for (v, m) in p.vel.iter().zip(&p.mass) {
        let v2 = v.norm_squared();
        v2max = v2max.max(v2);
        kinetic += 0.5 * m * v2;
    }
    (v2max.sqrt(), kinetic)
}

/// Grow the radii from the placement fraction to full size in `expansion_stages` stages; in
/// each, the radii grow smoothly over half of `cycles_per_stage` growth steps, then the
/// packing relaxes for the other half. A growth step is taken only while the fastest grain is
/// slower than `expansion_max_speed_m_s`.
pub(crate) fn expand(
    st: &Stages,
    world: &mut World,
    device: &mut Device,
    engine: &mut Engine,
    progress: &mut Progress,
) -> Result<ExpansionStats> {
    let pr = &st.sc.preparation;
    let f = pr.initial_radius_fraction;
    let gate = pr.expansion_max_speed_m_s;
    let grow = (pr.cycles_per_stage / 2).max(1);
    // a packing that will not calm within this many paused steps a stage is not a packing
    let max_paused = 50 * pr.cycles_per_stage.max(1);
    let mut stats = ExpansionStats::default();
    for k in 1..=pr.expansion_stages {
        let s0 = f + (1.0 - f) * (k - 1) as f64 / pr.expansion_stages as f64;
        let s1 = f + (1.0 - f) * k as f64 / pr.expansion_stages as f64;
        let (mut grown, mut relaxed, mut paused) = (0, 0, 0);
        while relaxed < pr.cycles_per_stage - grow.min(pr.cycles_per_stage) || grown < grow {
            let (speed, kinetic) = agitation(&world.particles);
            stats.peak_speed_m_s = stats.peak_speed_m_s.max(speed);
            stats.peak_kinetic_j = stats.peak_kinetic_j.max(kinetic);
            if grown < grow {
                if speed < gate {
                    grown += 1;
                    let s = s0 + (s1 - s0) * grown as f64 / grow as f64;
                    for (i, g) in st.grains.iter().enumerate() {
                        world.particles.set_radius(i, g.radius * s);
                    }
                } else {
                    paused += 1;
                    if paused > max_paused {
                        bail!(
                            "preparation: the radius expansion paused {paused} steps in stage {k} waiting for the \
                             grains to move slower than preparation.expansion_max_speed_m_s = {gate} m/s (now \
                             {speed:.3} m/s); raise it, or raise preparation.local_damping"
                        );
                    }
                }
            } else {
                relaxed += 1;
            }
            engine
                .step(world, &mut device.bodies)
                .map_err(stopped("preparation (radius expansion)"))?;
            stats.steps += 1;
            if stats.steps % 256 == 0 {
                let frac = ((k - 1) as f64 + (grown + relaxed) as f64 / pr.cycles_per_stage as f64)
                    / pr.expansion_stages as f64;
                progress.update(
                    "prepare",
                    &format!("expansion {k}/{}", pr.expansion_stages),
                    frac.min(1.0),
                    world.steps,
                );
            }
        }
        stats.paused_steps += paused;
    }
    Ok(stats)
}

/// Give the grains the preparation friction and their mu_r (each its own, or
/// `preparation.mu_r` where it is given), switch gravity on and let the bed settle for
/// `settle_steps`.
pub(crate) fn settle(
    st: &Stages,
    mu_prep: f64,
    world: &mut World,
    device: &mut Device,
    engine: &mut Engine,
    progress: &mut Progress,
) -> Result<()> {
    let sc = &st.sc;
    let pr = &sc.preparation;
    // each grain's own mu_r from here on (the seed), or the preparation's uniform one
    let rolling = match pr.mu_r {
        Some(m) => m > 0.0,
        None => st.grains.iter().any(|g| g.mu_r > 0.0),
    };
    world.interactions = st.interactions(mu_prep, rolling, true)?;
    for (m, g) in world.particles.mu_r.iter_mut().zip(&st.grains) {
        *m = pr.mu_r.unwrap_or(g.mu_r);
    }
    // with density scaling the inertia grows but the weight must not
    world.gravity = sc.simulation.gravity(Kind::Shear) / world.mass_scaling;
    for n in 0..pr.settle_steps {
        engine
            .step(world, &mut device.bodies)
            .map_err(stopped("preparation (settling)"))?;
        if n % 256 == 0 {
            progress.update(
                "prepare",
                "settling",
                n as f64 / pr.settle_steps as f64,
                world.steps,
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{self, Scenario};

    /// The quick gravel twin at 100 kPa, Dr 49 %, prepared the seed's way (its two pins on the
    /// preparation taken out), with `prep_mu_r` as its `preparation.mu_r` line.
    fn gravel(prep_mu_r: &str) -> Stages {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios/quick/gravel/mono-100kPa-Dr49.toml");
        let text = std::fs::read_to_string(&path).unwrap();
        let pinned = "\nexpansion_part_friction = true\n";
        assert!(
            text.contains("\nmu_r = 0.0\n") && text.contains(pinned),
            "the twin pins preparation.mu_r and the parts' friction in the expansion"
        );
        let text = text
            .replace("\nmu_r = 0.0\n", &format!("\n{prep_mu_r}\n"))
            .replace(pinned, "\n");
        let sc = match scenario::parse(&text, &path, &["preparation.settle_steps=1".into()]) {
            Ok(Scenario::Shear(sc)) => *sc,
            _ => panic!("the quick gravel twin is a shear scenario"),
        };
        stages(sc, path.parent().unwrap(), 3).unwrap()
    }

    /// Seed section 4.2: the grains' mu_r distribution is given after the radius expansion,
    /// before gravity and consolidation; `preparation.mu_r` replaces it by one value until
    /// the final hold.
    #[test]
    fn grains_carry_their_own_mu_r_from_settling_unless_the_preparation_names_one() {
        for (line, uniform) in [("", None), ("mu_r = 0.05", Some(0.05))] {
            let st = gravel(line);
            let own: Vec<f64> = st.grains.iter().map(|g| g.mu_r).collect();
            assert!(
                own.iter().any(|m| *m > 0.01),
                "the twin's grains have a mu_r"
            );
            let (mut world, mut device) = st
                .initial(st.sc.preparation.initial_radius_fraction)
                .unwrap();
            assert!(
                world.particles.mu_r.iter().all(|m| *m == 0.0),
                "none while expanding"
            );
            // nothing has friction while the radii grow, the parts included
            let friction = |w: &World| {
                let parts = w.interactions.wall.iter();
                parts.map(|m| m.tangential_friction()).fold(0.0, f64::max)
            };
            assert_eq!(friction(&world), 0.0);
            assert_eq!(world.interactions.pair(0, 0).tangential_friction(), 0.0);
            let mut engine = Engine::new(st.built.broadphase, skin(&st.sc, &st.grains));
            let mut progress = Progress::silent();
            settle(
                &st,
                0.1,
                &mut world,
                &mut device,
                &mut engine,
                &mut progress,
            )
            .unwrap();
            let expected: Vec<f64> = match uniform {
                None => own,
                Some(m) => vec![m; own.len()],
            };
            assert_eq!(world.particles.mu_r, expected, "preparation line {line:?}");
            // the parts have theirs from settling on
            let parts = st.sc.device.cap_friction.max(st.sc.device.ring_friction);
            assert!(parts > 0.0 && friction(&world) == parts);
        }
    }
}
