//! The device: rigid parts (the shapes of [`crate::shapes`] as walls) and the kinematic
//! bodies that carry them.
//!
//! - [`body`]: kinematic bodies with a drive per axis (fixed, velocity, equation of motion,
//!   servo); they move the walls;
//! - [`servo`]: PFC and PID servo laws;
//! - [`stacked_ring`]: the NGI-type stacked-ring simple shear device (seed section 3);
//! - [`shear_box`]: a Cambridge-type simple shear box with rigid walls, built from the same
//!   parts.

pub mod body;
pub mod servo;
pub mod shear_box;
pub mod stacked_ring;

pub use body::{Bodies, Body, BodyId, Drive};
pub use servo::{Servo, ServoLaw};

use crate::engine::{WallId, WallSet};

/// A built device: its walls (for the engine), its bodies (which move them), and the roles
/// the protocol needs.
#[derive(Clone)]
pub struct Device {
    /// Walls, in the order the engine's interaction table expects.
    pub walls: WallSet,
    /// Kinematic bodies.
    pub bodies: Bodies,
    /// Body of the bottom cap (pushed in x during shear).
    pub bottom_cap: BodyId,
    /// Body of the top cap (servo in z during consolidation; fixed in x).
    pub top_cap: BodyId,
    /// Lateral confinement bodies (free rings, or box walls), bottom to top.
    pub lateral: Vec<BodyId>,
    /// Cross-section area (m^2).
    pub area_m2: f64,
    /// Inner radius, or half the box width (m).
    pub half_width_m: f64,
    /// Height available to the specimen at generation (m).
    pub height_m: f64,
    /// Bodies that move in x at a fixed fraction of the bottom cap's shear velocity (the
    /// shear box's end walls); empty for the stacked rings, which move by themselves.
    pub shear_followers: Vec<(BodyId, f64)>,
    /// Rings below the one the top cap sits in that stay with the top cap from the start of
    /// shear (`device.stacked_ring.end_rings_fixed`; 0 for the shear box).
    pub rings_fixed_below_top_cap: usize,
}

impl Device {
    /// The cap walls, bottom then top: the first wall of each cap body (the device builders put
    /// it there; a cap body also carries the end rings fixed to it).
    pub fn caps(&self) -> [WallId; 2] {
        let b = &self.bodies.bodies;
        [b[self.bottom_cap].walls[0], b[self.top_cap].walls[0]]
    }

    /// Whether wall `w` is one of the two caps (and not, say, a ring fixed to a cap).
    pub fn is_cap(&self, w: WallId) -> bool {
        self.caps().contains(&w)
    }

    /// At the start of shear, the lateral walls that the top cap sits in (those whose top is
    /// above the cap's face, at `top_face`), and the `rings_fixed_below_top_cap` walls next
    /// below them, leave their bodies and stay with the top cap (seed section 3: the top cap
    /// sits inside the topmost ring, which stays with it in every model; A-3 and B-3 also hold
    /// the ring next to it). A wall takes its share of its body's mass (by thickness) with it;
    /// a body left without walls is no longer lateral. Returns how many walls were carried.
    pub fn carry_rings_with_top_cap(&mut self, walls: &WallSet, top_face: f64) -> usize {
        let half = |w: WallId| walls.get(w).shape.compute_local_aabb().half_extents().z;
        // lateral walls, top first
        let mut lateral: Vec<(WallId, BodyId)> = self
            .lateral
            .iter()
            .flat_map(|&b| self.bodies.bodies[b].walls.iter().map(move |&w| (w, b)))
            .collect();
        lateral.sort_by(|a, b| {
            walls
                .get(b.0)
                .origin()
                .z
                .total_cmp(&walls.get(a.0).origin().z)
        });
        let above = lateral
            .iter()
            .take_while(|(w, _)| walls.get(*w).origin().z + half(*w) > top_face + 1e-9)
            .count();
        let carried = (above + self.rings_fixed_below_top_cap).min(lateral.len());
        for &(w, b) in &lateral[..carried] {
            let body = &self.bodies.bodies[b];
            let thickness: f64 = body.walls.iter().map(|x| half(*x)).sum();
            let share = half(w) / thickness;
            self.bodies.bodies[b].mass_kg *= 1.0 - share;
            self.bodies.reassign(w, self.top_cap);
        }
        let bodies = &self.bodies.bodies;
        self.lateral.retain(|b| !bodies[*b].walls.is_empty());
        carried
    }

    /// Which walls are caps (true) or lateral parts (false), in wall order.
    pub fn cap_walls(&self) -> Vec<bool> {
        (0..self.walls.len())
            .map(|i| self.is_cap(WallId(i as u16)))
            .collect()
    }
}
