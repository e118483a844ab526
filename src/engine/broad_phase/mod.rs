//! Broad phase: which particle pairs and particle-wall pairs may touch within a skin.
//!
//! Two implementations behind one trait: [`ParryBvh`] (Parry's bounding-volume hierarchy) and
//! [`CellList`] (a hand-written uniform grid). Both return exactly the same sorted pair list:
//! AABB candidates are filtered by the same exact sphere-distance test.
use crate::Vec3;
use parry3d_f64::bounding_volume::Aabb;

mod bvh;
mod cells;

pub use bvh::ParryBvh;
pub use cells::CellList;

/// A broad phase over the particles' spheres inflated by half the skin each.
pub trait BroadPhase: Send + Sync {
    /// Short name for reports (`parry`, `cells`).
    fn name(&self) -> &'static str;
    /// Rebuild from the current positions. Afterwards [`pairs`](Self::pairs) and
    /// [`query_aabb`](Self::query_aabb) answer for these positions.
    fn build(&mut self, pos: &[Vec3], radius: &[f64], skin: f64);
    /// Every pair `(i, j)`, `i < j`, with `|x_i - x_j| < r_i + r_j + skin`, sorted.
    fn pairs(&mut self, pos: &[Vec3], radius: &[f64], skin: f64, out: &mut Vec<(u32, u32)>);
    /// Every particle whose inflated AABB meets `aabb`, in ascending order.
    fn query_aabb(&self, aabb: &Aabb, out: &mut Vec<u32>);
}

/// Which broad phase to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BroadPhaseKind {
    /// Parry's Bvh (default).
    #[default]
    Parry,
    /// Hand-written cell list.
    Cells,
}

impl BroadPhaseKind {
    /// A fresh broad phase of this kind.
    pub fn create(self) -> Box<dyn BroadPhase> {
        match self {
            BroadPhaseKind::Parry => Box::new(ParryBvh::default()),
            BroadPhaseKind::Cells => Box::new(CellList::default()),
        }
    }
    /// Parse `parry` or `cells`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "parry" => Some(Self::Parry),
            "cells" => Some(Self::Cells),
            _ => None,
        }
    }
}

/// The exact test both broad phases apply to their AABB candidates.
#[inline]
pub(crate) fn within_skin(pos: &[Vec3], radius: &[f64], skin: f64, i: usize, j: usize) -> bool {
    let reach = radius[i] + radius[j] + skin;
    (pos[i] - pos[j]).norm_squared() < reach * reach
}

/// Refill `out` with every particle's inflated AABB.
pub(crate) fn fill_aabbs(out: &mut Vec<Aabb>, pos: &[Vec3], radius: &[f64], skin: f64) {
    out.clear();
    out.extend(
        pos.iter()
            .zip(radius)
            .map(|(c, &r)| sphere_aabb(c, r, skin)),
    );
}

/// Inflated AABB of particle i.
#[inline]
pub(crate) fn sphere_aabb(c: &Vec3, r: f64, skin: f64) -> Aabb {
    let h = r + 0.5 * skin;
    Aabb::new(
        parry3d_f64::math::Vector::new(c.x - h, c.y - h, c.z - h),
        parry3d_f64::math::Vector::new(c.x + h, c.y + h, c.z + h),
    )
}
