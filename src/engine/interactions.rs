//! The contact model of every pair of particle materials and of every wall.
use contact::{ContactModel, MuRMix};

/// Contact models indexed by material pair (particle-particle) and by (wall, material).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Interactions {
    /// Number of particle materials.
    pub materials: usize,
    /// Particle-particle models, `[a * materials + b]` (symmetric).
    pub particle: Vec<ContactModel>,
    /// Particle-wall models, `[wall * materials + a]`.
    pub wall: Vec<ContactModel>,
    /// How a contact's mu_r comes from its two particles.
    pub mu_r_mix: MuRMix,
}

impl Interactions {
    /// Model between particle materials `a` and `b`.
    #[inline]
    pub fn pair(&self, a: u16, b: u16) -> &ContactModel {
        &self.particle[a as usize * self.materials + b as usize]
    }
    /// Model between wall `w` and particle material `a`.
    #[inline]
    pub fn with_wall(&self, w: u16, a: u16) -> &ContactModel {
        &self.wall[w as usize * self.materials + a as usize]
    }
    /// Every model, particle pairs first.
    pub fn all_mut(&mut self) -> impl Iterator<Item = &mut ContactModel> {
        self.particle.iter_mut().chain(self.wall.iter_mut())
    }
}
