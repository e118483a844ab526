//! One explicit DEM step and the bundle of state it advances.
use super::broad_phase::{BroadPhase, BroadPhaseKind};
use super::force;
use super::integrate;
use super::interactions::Interactions;
use super::neighbours::Neighbours;
use super::particles::Particles;
use super::walls::WallSet;
pub use crate::error::StepError;
use crate::Vec3;
use std::time::{Duration, Instant};

/// Everything a step advances: particles, walls, their interactions and the clock.
#[derive(Clone)]
pub struct World {
    /// The spheres.
    pub particles: Particles,
    /// The walls (device parts).
    pub walls: WallSet,
    /// Contact models.
    pub interactions: Interactions,
    /// Gravitational acceleration on the grains' masses as they are (m/s^2): the real one
    /// over `mass_scaling`, so that weights stay true ([`World::real_gravity`]).
    pub gravity: Vec3,
    /// How many times the grains' masses and moments of inertia exceed their real ones
    /// (1 = none; a scenario's `density_scaling`).
    pub mass_scaling: f64,
    /// Timestep (s).
    pub dt: f64,
    /// Simulated time (s).
    pub time: f64,
    /// Steps done.
    pub steps: u64,
    /// PFC local damping coefficient alpha (0 = none).
    pub local_damping: f64,
    /// Velocity of each glue group (index g - 1 for `Particles::glue == g`).
    pub glue_velocity: Vec<Vec3>,
}

/// Code that runs inside a step: device bodies, servos, effects. Every method defaults to
/// doing nothing.
pub trait StepHook {
    /// After the particles drifted, before neighbour lists and forces: move kinematic bodies.
    fn pre_force(&mut self, _world: &mut World) {}
    /// After the force stage, before the closing half-kick: read wall loads, edit forces.
    fn post_force(&mut self, _world: &mut World, _neighbours: &Neighbours) {}
}

impl StepHook for () {}

impl World {
    /// A world at time zero: no gravity, no local damping, no glue groups.
    pub fn new(particles: Particles, walls: WallSet, interactions: Interactions, dt: f64) -> Self {
        Self {
            particles,
            walls,
            interactions,
            gravity: Vec3::zeros(),
            mass_scaling: 1.0,
            dt,
            time: 0.0,
            steps: 0,
            local_damping: 0.0,
            glue_velocity: Vec::new(),
        }
    }

    /// The same world under gravitational acceleration `g` (m/s^2).
    pub fn with_gravity(self, gravity: Vec3) -> Self {
        Self { gravity, ..self }
    }

    /// The real gravitational acceleration (m/s^2), whatever the mass scaling: what bodies
    /// of real mass (rings, caps) weigh under.
    pub fn real_gravity(&self) -> Vec3 {
        self.gravity * self.mass_scaling
    }

    /// Make every grain's mass and moment of inertia `ratio` times heavier and gravity as
    /// many times weaker, so that weights stay as they were (a ratio of 1 changes nothing, to
    /// the bit).
    pub fn scale_masses(&mut self, ratio: f64) {
        if ratio == 1.0 {
            return;
        }
        let p = &mut self.particles;
        for (m, j) in p.mass.iter_mut().zip(p.inertia.iter_mut()) {
            *m *= ratio;
            *j *= ratio;
        }
        self.gravity /= ratio;
        self.mass_scaling *= ratio;
    }

    /// The same world with PFC local damping `alpha`.
    pub fn with_local_damping(self, local_damping: f64) -> Self {
        Self {
            local_damping,
            ..self
        }
    }
}

/// Steps between two runaway checks.
pub const GUARD_INTERVAL: u64 = 16;

/// Limits beyond which a run is stopped as a runaway, checked every [`GUARD_INTERVAL`] steps
/// with the finiteness check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guard {
    /// Largest overlap as a fraction of the smaller radius of the contact.
    pub max_overlap_fraction: f64,
    /// Largest particle speed (m/s).
    pub max_speed_m_s: f64,
}

impl Default for Guard {
    fn default() -> Self {
        Self {
            // a soft-contact model means nothing beyond half a radius; the radius expansion of
            // the quick gravel twin presses grains 25 % of a radius into its soft caps
            max_overlap_fraction: 0.5,
            max_speed_m_s: 50.0,
        }
    }
}

/// Wall-clock time spent in each stage.
#[derive(Debug, Clone, Copy, Default)]
pub struct StageTimes {
    /// Integration (kicks and drift).
    pub integrate: Duration,
    /// Neighbour-list checks and rebuilds.
    pub neighbours: Duration,
    /// Contact force evaluation.
    pub contacts: Duration,
    /// Gather into particles and walls.
    pub gather: Duration,
}

/// The engine: broad phase, neighbour lists and scratch. The state lives in [`World`].
pub struct Engine {
    /// Broad phase used for list rebuilds.
    pub broad_phase: Box<dyn BroadPhase>,
    /// Verlet lists and contact history.
    pub neighbours: Neighbours,
    /// Time per stage.
    pub times: StageTimes,
    /// Runaway limits.
    pub guard: Guard,
    kind: BroadPhaseKind,
    primed: bool,
}

impl Engine {
    /// An engine with the given broad phase and Verlet skin (m).
    pub fn new(kind: BroadPhaseKind, skin: f64) -> Self {
        Self {
            broad_phase: kind.create(),
            neighbours: Neighbours::new(skin),
            times: StageTimes::default(),
            kind,
            primed: false,
            guard: Guard::default(),
        }
    }

    /// An independent copy: the same lists and history, a fresh broad phase (it is rebuilt
    /// with the lists). Several shear runs can start from one consolidated state this way.
    pub fn fork(&self) -> Engine {
        Engine {
            broad_phase: self.kind.create(),
            neighbours: self.neighbours.clone(),
            times: StageTimes::default(),
            kind: self.kind,
            primed: self.primed,
            guard: self.guard,
        }
    }

    /// Whether the first force evaluation has been made.
    pub fn is_primed(&self) -> bool {
        self.primed
    }

    /// An engine around saved lists (a checkpoint), primed or not.
    pub fn from_parts(kind: BroadPhaseKind, neighbours: Neighbours, primed: bool) -> Self {
        Self {
            broad_phase: kind.create(),
            neighbours,
            times: StageTimes::default(),
            kind,
            primed,
            guard: Guard::default(),
        }
    }

    /// Build the lists and evaluate forces at the current state (called by the first step).
    pub fn prime(&mut self, world: &mut World) {
        self.refresh_lists(world);
        self.forces(world);
        self.primed = true;
    }

    fn refresh_lists(&mut self, world: &World) {
        let t = Instant::now();
        if self
            .neighbours
            .stale(&world.particles.pos, &world.particles.radius, &world.walls)
        {
            self.neighbours.rebuild(
                self.broad_phase.as_mut(),
                &world.particles.pos,
                &world.particles.radius,
                &world.walls,
            );
        }
        self.times.neighbours += t.elapsed();
    }

    fn forces(&mut self, world: &mut World) {
        let t = Instant::now();
        force::pair_forces(
            &mut world.particles,
            &mut self.neighbours,
            &world.interactions,
            world.dt,
        );
        force::wall_forces(
            &world.particles,
            &world.walls,
            &mut self.neighbours,
            &world.interactions,
            world.dt,
        );
        let t2 = Instant::now();
        self.times.contacts += t2 - t;
        force::gather(
            &mut world.particles,
            &self.neighbours,
            world.gravity,
            world.local_damping,
        );
        force::wall_loads(&mut world.walls, &self.neighbours);
        self.times.gather += t2.elapsed();
    }

    /// Advance `world` by one timestep.
    pub fn step(&mut self, world: &mut World, hook: &mut dyn StepHook) -> Result<(), StepError> {
        if !self.primed {
            self.prime(world);
        }
        let dt = world.dt;
        let t = Instant::now();
        integrate::half_kick_drift(&mut world.particles, dt, &world.glue_velocity);
        self.times.integrate += t.elapsed();
        hook.pre_force(world);
        self.refresh_lists(world);
        self.forces(world);
        hook.post_force(world, &self.neighbours);
        let t = Instant::now();
        integrate::half_kick(&mut world.particles, dt, &world.glue_velocity);
        self.times.integrate += t.elapsed();
        world.steps += 1;
        // steps x dt, the same bits in every run and resume; a stage that changes the step
        // (shear.dt_s) measures its own time from its start (shear.csv's time_s)
        world.time = world.steps as f64 * dt;
        // often enough to catch an impact that lasts a few dozen steps, rare enough to cost
        // well under 1 % of a step
        if world.steps.is_multiple_of(GUARD_INTERVAL) {
            self.check_finite(world)?;
            self.check_guard(world)?;
        }
        Ok(())
    }

    /// Fail if any particle state is not finite.
    pub fn check_finite(&self, world: &World) -> Result<(), StepError> {
        let p = &world.particles;
        for i in 0..p.len() {
            let ok = p.pos[i]
                .iter()
                .chain(p.vel[i].iter())
                .chain(p.force[i].iter())
                .all(|x| x.is_finite());
            if !ok {
                return Err(StepError::NonFinite {
                    particle: i,
                    step: world.steps,
                    time: world.time,
                });
            }
        }
        Ok(())
    }

    /// Fail if a contact overlaps or a particle moves beyond the guard's limits.
    pub fn check_guard(&self, world: &World) -> Result<(), StepError> {
        let p = &world.particles;
        let nb = &self.neighbours;
        let g = self.guard;
        let over = |particle: usize, other: String, overlap: f64, r: f64| StepError::Overlap {
            particle,
            other,
            overlap,
            percent: 100.0 * overlap / r,
            limit: 100.0 * g.max_overlap_fraction,
            step: world.steps,
            time: world.time,
        };
        for (k, o) in nb.pair_contact.iter().enumerate() {
            let (i, j) = (nb.pi[k] as usize, nb.pj[k] as usize);
            let r = p.radius[i].min(p.radius[j]);
            if o.overlap > g.max_overlap_fraction * r {
                return Err(over(i, format!("particle {j}"), o.overlap, r));
            }
        }
        for (k, o) in nb.wall_contact.iter().enumerate() {
            let i = nb.wp[k] as usize;
            if o.overlap > g.max_overlap_fraction * p.radius[i] {
                let name = &world.walls.walls[nb.ww[k] as usize].name;
                return Err(over(i, format!("wall {name}"), o.overlap, p.radius[i]));
            }
        }
        let limit2 = g.max_speed_m_s * g.max_speed_m_s;
        if let Some(i) = (0..p.len()).find(|&i| p.vel[i].norm_squared() > limit2) {
            let kinetic_j = (0..p.len())
                .map(|k| 0.5 * p.mass[k] * p.vel[k].norm_squared())
                .sum();
            return Err(StepError::Runaway {
                particle: i,
                position: p.pos[i],
                speed: p.vel[i].norm(),
                limit: g.max_speed_m_s,
                kinetic_j,
                step: world.steps,
                time: world.time,
            });
        }
        Ok(())
    }

    /// Overlapping particle pairs at the last force stage.
    pub fn contact_count(&self) -> usize {
        self.neighbours
            .pair_contact
            .iter()
            .filter(|o| o.overlap > 0.0)
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mass scaling makes the grains heavier and leaves their weights, and the real
    /// gravity that bodies of real mass weigh under, as they were; a ratio of 1 changes no bit.
    #[test]
    fn a_mass_scaling_keeps_the_weights_and_the_real_gravity() {
        let mut p = Particles::default();
        p.push(Vec3::zeros(), 0.003, 2650.0, 0);
        p.push(Vec3::new(0.01, 0.0, 0.0), 0.005, 2650.0, 0);
        let interactions = crate::scenario::common::ContactSpec::default()
            .interactions(&[contact::Material::new(70e9, 0.25, 2650.0).unwrap()], &[])
            .unwrap();
        let g = Vec3::new(0.0, 0.0, -9.81);
        let mut w = World::new(p, Default::default(), interactions, 1e-6).with_gravity(g);
        let (m0, j0) = (w.particles.mass.clone(), w.particles.inertia.clone());
        w.scale_masses(1.0);
        assert_eq!((w.particles.mass.clone(), w.gravity), (m0.clone(), g));
        w.scale_masses(3.0);
        w.scale_masses(1.5);
        for i in 0..2 {
            assert!((w.particles.mass[i] / m0[i] - 4.5).abs() < 1e-14);
            assert!((w.particles.inertia[i] / j0[i] - 4.5).abs() < 1e-14);
            let weight = w.particles.mass[i] * w.gravity.z;
            assert!(
                (weight / (m0[i] * g.z) - 1.0).abs() < 1e-14,
                "weight {weight}"
            );
        }
        assert_eq!(w.mass_scaling, 4.5);
        assert!((w.real_gravity() - g).norm() < 1e-14 * g.norm());
    }
}
