//! The free-form scenario kind: explicit spheres and planar walls, for verification problems.
use super::common::{material_index, vec3, ContactSpec, MaterialSpec, WallContact};
use super::simulation::{Kind, SimulationSpec};
use crate::engine::{timestep, BroadPhaseKind, Wall, WallSet, World};
use crate::engine::{Particles, StepHook};
use crate::error::{bail, Context, Result};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::shape::SharedShape;
use serde::Deserialize;

/// A free-form scenario file (`kind = "free"`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FreeScenario {
    /// Always `free`.
    pub kind: String,
    /// Optional title.
    #[serde(default)]
    pub title: String,
    /// Time stepping and outputs.
    pub simulation: SimulationSpec,
    /// Contact law.
    #[serde(default)]
    pub contact: ContactSpec,
    /// Materials.
    pub materials: Vec<MaterialSpec>,
    /// Spheres.
    #[serde(default)]
    pub spheres: Vec<SphereSpec>,
    /// Planar walls.
    #[serde(default)]
    pub walls: Vec<PlaneSpec>,
}

/// `[[spheres]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereSpec {
    /// Centre (m).
    pub position_m: [f64; 3],
    /// Radius (m).
    pub radius_m: f64,
    /// Material name.
    pub material: String,
    /// Initial velocity (m/s).
    #[serde(default)]
    pub velocity_m_s: [f64; 3],
    /// Initial angular velocity (rad/s).
    #[serde(default)]
    pub angular_velocity_rad_s: [f64; 3],
    /// Rolling-resistance coefficient.
    #[serde(default)]
    pub mu_r: f64,
}

/// `[[walls]]`: an infinite plane.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    /// Name (outputs say `wall:NAME`).
    pub name: String,
    /// A point on the plane (m).
    pub point_m: [f64; 3],
    /// Normal pointing into the space where the spheres are.
    pub normal: [f64; 3],
    /// Material name.
    pub material: String,
    /// Sphere-wall friction.
    #[serde(default)]
    pub friction: f64,
}

/// A built free-form problem, ready to run.
pub struct FreeProblem {
    /// The state.
    pub world: World,
    /// Broad phase.
    pub broadphase: BroadPhaseKind,
    /// Verlet skin (m).
    pub skin: f64,
    /// Runaway limits.
    pub guard: crate::engine::Guard,
    /// End time (s).
    pub end_time: f64,
    /// Output interval (s).
    pub output_interval: f64,
}

impl FreeScenario {
    /// Check values that the types cannot.
    pub fn validate(&self) -> Result<()> {
        self.simulation.validate(Kind::Free)?;
        if self.materials.is_empty() {
            bail!("no [[materials]] given");
        }
        for (i, sp) in self.spheres.iter().enumerate() {
            if !(sp.radius_m > 0.0) || !sp.radius_m.is_finite() {
                bail!(
                    "spheres[{i}].radius_m = {} must be a positive length",
                    sp.radius_m
                );
            }
            if !(sp.mu_r >= 0.0) {
                bail!("spheres[{i}].mu_r = {} must be >= 0", sp.mu_r);
            }
        }
        Ok(())
    }

    /// Build the world and check the timestep against the critical one.
    pub fn build(&self) -> Result<FreeProblem> {
        let materials = self
            .materials
            .iter()
            .map(|m| m.material())
            .collect::<Result<Vec<_>>>()?;
        let mut particles = Particles::default();
        for (i, s) in self.spheres.iter().enumerate() {
            let what = format!("spheres[{i}]");
            let m = material_index(&self.materials, &s.material, &what)?;
            let id = particles.push(
                vec3(s.position_m, &format!("{what}.position_m"))?,
                s.radius_m,
                materials[m as usize].density_kg_m3,
                m,
            ) as usize;
            particles.vel[id] = vec3(s.velocity_m_s, &format!("{what}.velocity_m_s"))?;
            particles.omega[id] = vec3(
                s.angular_velocity_rad_s,
                &format!("{what}.angular_velocity_rad_s"),
            )?;
            particles.mu_r[id] = s.mu_r;
        }
        let mut walls = WallSet::default();
        let mut wall_contacts = Vec::new();
        for (i, w) in self.walls.iter().enumerate() {
            let what = format!("walls[{i}] ({})", w.name);
            let n = vec3(w.normal, &format!("{what}.normal"))?;
            if n.norm() < 1e-12 {
                bail!("{what}.normal must not be zero");
            }
            let n = n.normalize();
            let p = vec3(w.point_m, &format!("{what}.point_m"))?;
            let m = material_index(&self.materials, &w.material, &what)?;
            if walls.find(&w.name).is_some() {
                bail!("{what}: two walls are called `{}`", w.name);
            }
            let shape = SharedShape::halfspace(Vector::new(n.x, n.y, n.z));
            walls.push(Wall::new(
                &w.name,
                shape,
                Pose::from_translation(Vector::new(p.x, p.y, p.z)),
                m,
            ));
            wall_contacts.push(WallContact {
                material: m,
                friction: w.friction,
            });
        }
        let interactions = self
            .contact
            .interactions(&materials, &wall_contacts)
            .context("in [contact] or [[walls]]")?;
        let s = &self.simulation;
        s.check_timestep(timestep::critical_timestep(
            &particles,
            &materials,
            &interactions,
        ))?;
        let skin = s.skin(particles.radius.iter().copied());
        Ok(FreeProblem {
            world: World::new(particles, walls, interactions, s.dt_s)
                .with_gravity(s.gravity(Kind::Free))
                .with_local_damping(s.local_damping.unwrap_or(0.0)),
            broadphase: s.broadphase_kind(),
            skin,
            guard: s.guard()?,
            // both required by `validate`
            end_time: s.end_time_s.unwrap_or(0.0),
            output_interval: s.output_interval_s.unwrap_or(0.0),
        })
    }
}

/// The free-form kind has no moving bodies.
impl StepHook for FreeProblem {}
