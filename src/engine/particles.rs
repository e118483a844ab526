//! Particle state as a structure of arrays: one `Vec` per field, indexed by particle id.
use crate::Vec3;

/// All spheres of a simulation. Every field has one entry per particle.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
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
    /// Glue group: 0 = free; g > 0 = its velocity along the axes of [`GLUE_HOLDS`] is that of
    /// group g (a cap), see [`World::glue_velocity`](super::World::glue_velocity).
    pub glue: Vec<u8>,
    /// Spin held at zero.
    pub spin_lock: Vec<bool>,
}

impl Particles {
    /// Bytes the particle arrays hold (their lengths times their element sizes). The
    /// destructuring names every field, so a field added to the struct must be counted here.
    pub fn bytes(&self) -> usize {
        use super::slice_bytes as b;
        let Particles {
            pos,
            vel,
            omega,
            force,
            torque,
            radius,
            mass,
            inertia,
            material,
            mu_r,
            glue,
            spin_lock,
        } = self;
        b(pos)
            + b(vel)
            + b(omega)
            + b(force)
            + b(torque)
            + b(radius)
            + b(mass)
            + b(inertia)
            + b(material)
            + b(mu_r)
            + b(glue)
            + b(spin_lock)
    }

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
        self.glue.push(0);
        self.spin_lock.push(false);
        (self.pos.len() - 1) as u32
    }

    /// Change the radius of particle `i`, keeping its density.
    pub fn set_radius(&mut self, i: usize, radius: f64) {
        let s = radius / self.radius[i];
        self.radius[i] = radius;
        self.mass[i] *= s * s * s;
        self.inertia[i] = 0.4 * self.mass[i] * radius * radius;
    }

    /// Largest radius (0 when empty).
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().copied().fold(0.0, f64::max)
    }
}

/// The axes along which a glued sphere moves with its group, x y z: the cap carries it in the
/// direction of shear and across it (the seed holds x only; holding x alone lets the glued
/// spheres plough sideways), while z stays free so that the sphere still takes its share of
/// the vertical load. The kick, the unbalanced-force ratio and the glue effect's measured
/// shear force all follow this one definition.
pub const GLUE_HOLDS: [bool; 3] = [true, true, false];

/// The part of a glued sphere's force (or velocity) along the axes its group leaves free.
#[inline]
pub fn glue_free_part(v: Vec3) -> Vec3 {
    Vec3::from_fn(|k, _| if GLUE_HOLDS[k] { 0.0 } else { v[k] })
}

/// Order items along a Morton (Z-order) curve of cells of size `cell`, so that neighbours in
/// space are near each other in memory. Generators call this before numbering particles.
pub fn sort_spatially<T>(items: &mut [T], pos: impl Fn(&T) -> Vec3, cell: f64) {
    if items.is_empty() {
        return;
    }
    let mut lo = pos(&items[0]);
    for it in items.iter() {
        lo = lo.inf(&pos(it));
    }
    let spread = |mut v: u64| {
        v &= 0x1f_ffff;
        v = (v | v << 32) & 0x1f00000000ffff;
        v = (v | v << 16) & 0x1f0000ff0000ff;
        v = (v | v << 8) & 0x100f00f00f00f00f;
        v = (v | v << 4) & 0x10c30c30c30c30c3;
        (v | v << 2) & 0x1249249249249249
    };
    let key = |x: &Vec3| {
        let c = (x - lo) / cell;
        spread(c.x as u64) | spread(c.y as u64) << 1 | spread(c.z as u64) << 2
    };
    items.sort_by_cached_key(|it| key(&pos(it)));
}
