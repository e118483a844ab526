//! Kinematic bodies that carry device parts: caps and rings.
//!
//! A body owns one or more walls and moves them together. Each axis has its own [`Drive`]:
//! fixed, a prescribed velocity, its own equation of motion `m x'' = F` (velocity Verlet, the
//! force from the particles plus any applied force), or a servo. The bodies' poses and
//! velocities are kept in a Rapier `RigidBodySet` (kinematic, velocity-based), so the device
//! can be handed to Rapier's query tools; no Rapier pipeline is ever stepped.
use super::servo::Servo;
use crate::engine::{Neighbours, StepHook, WallId, World};
use crate::Vec3;
use rapier3d_f64::dynamics::{RigidBodyBuilder, RigidBodyHandle, RigidBodySet};
use rapier3d_f64::math::Vector;

/// How one axis of a body moves.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Drive {
    /// Does not move.
    Fixed,
    /// Moves at a prescribed speed (m/s).
    Velocity(f64),
    /// Obeys m x'' = F (seed 3.1-3.4).
    Free,
    /// Moves as a servo commands.
    Servo(Servo),
}

/// One kinematic body.
#[derive(Debug, Clone)]
pub struct Body {
    /// Name used in outputs.
    pub name: String,
    /// Walls it carries.
    pub walls: Vec<WallId>,
    /// Mass for its equation of motion (kg).
    pub mass_kg: f64,
    /// Drive of the x, y and z axes.
    pub drive: [Drive; 3],
    /// Force applied from outside the specimen (N), e.g. a test load or device friction.
    pub applied_force: Vec3,
    /// Force the particles exert on the body's walls at the last step (N).
    pub force: Vec3,
    /// Moment the particles exert about each wall's origin, summed (N m).
    pub moment: Vec3,
    /// Summed normal stiffness of the body's contacts (N/m).
    pub stiffness: f64,
    /// Summed normal dashpot coefficient of the body's contacts (N s/m), kept only while a
    /// servo of the body counts it (0 otherwise).
    pub damping: f64,
    /// Velocity (m/s).
    pub velocity: Vec3,
    /// Displacement since the body was made (m).
    pub displacement: Vec3,
    handle: RigidBodyHandle,
}

/// Index of a body in its [`Bodies`].
pub type BodyId = usize;

/// All kinematic bodies of a device.
#[derive(Debug, Clone, Default)]
pub struct Bodies {
    /// The bodies.
    pub bodies: Vec<Body>,
    /// Poses and velocities, mirrored in Rapier's body set.
    pub rapier: RigidBodySet,
}

impl Bodies {
    /// Add a body carrying `walls`; returns its id.
    pub fn add(
        &mut self,
        name: impl Into<String>,
        walls: Vec<WallId>,
        mass_kg: f64,
        drive: [Drive; 3],
    ) -> BodyId {
        let handle = self
            .rapier
            .insert(RigidBodyBuilder::kinematic_velocity_based().build());
        self.bodies.push(Body {
            name: name.into(),
            walls,
            mass_kg,
            drive,
            applied_force: Vec3::zeros(),
            force: Vec3::zeros(),
            moment: Vec3::zeros(),
            stiffness: 0.0,
            damping: 0.0,
            velocity: Vec3::zeros(),
            displacement: Vec3::zeros(),
            handle,
        });
        self.bodies.len() - 1
    }

    /// Body by name.
    pub fn find(&self, name: &str) -> Option<BodyId> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Move wall `w` from whichever body holds it to body `to`.
    pub fn reassign(&mut self, w: WallId, to: BodyId) {
        for b in &mut self.bodies {
            b.walls.retain(|x| *x != w);
        }
        self.bodies[to].walls.push(w);
    }

    /// Put the Rapier mirror back in line with the bodies' displacements and velocities
    /// (after a checkpoint is read).
    pub fn sync_mirror(&mut self) {
        for b in &self.bodies {
            if let Some(rb) = self.rapier.get_mut(b.handle) {
                let (d, v) = (b.displacement, b.velocity);
                rb.set_translation(Vector::new(d.x, d.y, d.z), false);
                rb.set_linvel(Vector::new(v.x, v.y, v.z), false);
            }
        }
    }

    /// Sum the particle loads on each body from its walls.
    pub fn collect_loads(&mut self, world: &World) {
        for b in &mut self.bodies {
            b.force = Vec3::zeros();
            b.moment = Vec3::zeros();
            b.stiffness = 0.0;
            for w in &b.walls {
                let wall = world.walls.get(*w);
                b.force += wall.force;
                b.moment += wall.moment;
                b.stiffness += wall.stiffness;
            }
        }
    }

    /// Sum the normal dashpot coefficients of the contacts of each body with a servo that
    /// counts them, in slot order; only for those, since each costs a square root a step.
    pub fn collect_dashpots(&mut self, world: &World, nb: &Neighbours) {
        for b in 0..self.bodies.len() {
            let counts = self.bodies[b]
                .drive
                .iter()
                .any(|d| matches!(d, Drive::Servo(s) if s.dashpots));
            self.bodies[b].damping = if counts {
                self.dashpot_sum(b, world, nb)
            } else {
                0.0
            };
        }
    }

    /// For a spring-only servo on `axis` of body `b`: the share c / (k dt) the contacts'
    /// dashpots give its loop gain, and the bound it stands
    /// ([`Servo::stable_dashpot_share`]), when the share is beyond it (the servo then
    /// overshoots every step and chatters at its speed limit); `None` otherwise.
    pub fn dashpot_share_beyond(
        &self,
        b: BodyId,
        axis: usize,
        world: &World,
        nb: &Neighbours,
    ) -> Option<(f64, f64)> {
        let body = &self.bodies[b];
        let Drive::Servo(servo) = body.drive[axis] else {
            return None;
        };
        let bound = servo.stable_dashpot_share()?;
        if body.stiffness <= 0.0 {
            return None;
        }
        let share = self.dashpot_sum(b, world, nb) / (body.stiffness * world.dt);
        (share > bound).then_some((share, bound))
    }

    /// The summed normal dashpot coefficient (N s/m) of the touching contacts of body `b`'s
    /// walls, in slot order.
    pub fn dashpot_sum(&self, b: BodyId, world: &World, nb: &Neighbours) -> f64 {
        let walls = &self.bodies[b].walls;
        let p = &world.particles;
        let mut c = 0.0;
        for (s, contact) in nb.wall_contact.iter().enumerate() {
            let w = nb.ww[s];
            if contact.overlap > 0.0 && walls.iter().any(|x| x.0 == w) {
                let i = nb.wp[s] as usize;
                let model = world.interactions.with_wall(w, p.material[i]);
                c += model.normal_damping(p.mass[i], contact.stiffness);
            }
        }
        c
    }
}

impl StepHook for Bodies {
    fn pre_force(&mut self, world: &mut World) {
        let dt = world.dt;
        for b in &mut self.bodies {
            let mut v = b.velocity;
            for axis in 0..3 {
                v[axis] = match &mut b.drive[axis] {
                    Drive::Fixed => 0.0,
                    Drive::Velocity(s) => *s,
                    Drive::Free => {
                        v[axis] + 0.5 * dt * (b.force[axis] + b.applied_force[axis]) / b.mass_kg
                    }
                    Drive::Servo(servo) => {
                        servo.velocity(b.force[axis], b.stiffness, b.damping, dt)
                    }
                };
            }
            b.velocity = v;
            let d = v * dt;
            b.displacement += d;
            for w in &b.walls {
                let wall = world.walls.get_mut(*w);
                wall.translate(d);
                wall.velocity = v;
            }
            if let Some(rb) = self.rapier.get_mut(b.handle) {
                let t = rb.translation();
                rb.set_translation(t + Vector::new(d.x, d.y, d.z), false);
                rb.set_linvel(Vector::new(v.x, v.y, v.z), false);
            }
        }
    }

    fn post_force(&mut self, world: &mut World, neighbours: &Neighbours) {
        self.collect_loads(world);
        self.collect_dashpots(world, neighbours);
        let dt = world.dt;
        for b in &mut self.bodies {
            for axis in 0..3 {
                if let Drive::Free = b.drive[axis] {
                    b.velocity[axis] +=
                        0.5 * dt * (b.force[axis] + b.applied_force[axis]) / b.mass_kg;
                }
            }
        }
    }
}
