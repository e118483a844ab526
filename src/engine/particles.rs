//! Particle state as a structure of arrays: one `Vec` per field, indexed by particle id.
use crate::Vec3;

/// All spheres of a simulation. Every field has one entry per particle.
#[derive(Debug, Clone, Default)]
pub struct Particles {
    /// Centre positions (m).
    pub pos: Vec<Vec3>,
    /// Velocities (m/s).
    pub vel: Vec<Vec3>,
    /// Angular velocities (rad/s).
    pub omega: Vec<Vec3>,
    /// Force of the last force stage (N), gravity and damping included.
    pub force: Vec<Vec3>,
    /// Moment of the last force stage (N m).
    pub torque: Vec<Vec3>,
    /// Radii (m).
    pub radius: Vec<f64>,
    /// Masses (kg).
    pub mass: Vec<f64>,
    /// Moments of inertia 2/5 m r^2 (kg m^2).
    pub inertia: Vec<f64>,
    /// Material index into [`Interactions`](super::Interactions).
    pub material: Vec<u16>,
    /// Rolling-resistance coefficient of each particle.
    pub mu_r: Vec<f64>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Add a sphere of radius `radius` and density `density`; returns its id.
    pub fn push(&mut self, pos: Vec3, radius: f64, density: f64, material: u16) -> u32 {
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        self.pos.push(pos);
        self.vel.push(Vec3::zeros());
        self.omega.push(Vec3::zeros());
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        self.radius.push(radius);
        self.mass.push(mass);
        self.inertia.push(0.4 * mass * radius * radius);
        self.material.push(material);
        self.mu_r.push(0.0);
        (self.pos.len() - 1) as u32
    }

    /// Largest radius (0 when empty).
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().copied().fold(0.0, f64::max)
    }
}
