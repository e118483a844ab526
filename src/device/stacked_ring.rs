//! The NGI-type stacked-ring simple shear device (seed section 3), built from parts.
//!
//! Layout (z up, shear along x): the bottom cap's face is at z = 0. Optional thick end rings sit
//! around each cap, with only `end_ring_contact_share` of their thickness beside the soil (the
//! gravel device: 5/6). Thin rings are stacked between them. The top cap's face starts at the
//! top of the stack and moves down inside the topmost ring during consolidation.
use super::body::{Bodies, Drive};
use super::Device;
use crate::engine::{Wall, WallId, WallSet};
use crate::error::{bail, Result};
use crate::shapes::{DiscShape, RingShape};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::shape::SharedShape;
use serde::Deserialize;

/// How the free rings move in x (seed Table 3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RingCoupling {
    /// Each ring obeys its own equation of motion.
    Free,
    /// All free rings move together as one rigid body.
    RigidStack,
}

/// `[device]` of a stacked-ring scenario.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StackedRingSpec {
    /// Inner diameter of rings and caps (m); the seed's device: 0.3075.
    pub inner_diameter_m: f64,
    /// Thickness of a thin ring (m); seed 0.00665.
    #[serde(default = "default_ring_t")]
    pub ring_thickness_m: f64,
    /// Number of thin rings.
    pub rings: usize,
    /// Mass of a thin ring (kg); seed 0.584. End rings weigh in proportion to thickness.
    #[serde(default = "default_ring_mass")]
    pub ring_mass_kg: f64,
    /// Radial width of a ring (m); only its bore touches the spheres.
    #[serde(default = "default_ring_width")]
    pub ring_width_m: f64,
    /// Thickness of each thick end ring (m); 0 = none (the steel device).
    #[serde(default)]
    pub end_ring_thickness_m: f64,
    /// Share of an end ring's thickness beside the soil (gravel device: 5/6).
    #[serde(default = "default_share")]
    pub end_ring_contact_share: f64,
    /// How free rings move: `free` or `rigid_stack`.
    #[serde(default = "default_coupling")]
    pub coupling: RingCoupling,
    /// Thin rings that move with each cap (A-3: 1): at the bottom the ones next to the cap,
    /// at the top the ones below the ring the cap sits in (which always stays with it). End
    /// rings always move with their cap.
    #[serde(default)]
    pub end_rings_fixed: usize,
    /// Cap thickness (m).
    #[serde(default = "default_cap_t")]
    pub cap_thickness_m: f64,
}

fn default_ring_t() -> f64 {
    0.00665
}
fn default_ring_mass() -> f64 {
    0.584
}
fn default_ring_width() -> f64 {
    0.02
}
fn default_share() -> f64 {
    5.0 / 6.0
}
fn default_coupling() -> RingCoupling {
    RingCoupling::Free
}
fn default_cap_t() -> f64 {
    0.02
}

/// Material index of each wall role in the interaction table.
#[derive(Debug, Clone, Copy)]
pub struct PartMaterials {
    /// Material of the caps.
    pub cap: u16,
    /// Material of the rings.
    pub ring: u16,
}

impl StackedRingSpec {
    /// Check the geometry.
    pub fn validate(&self) -> Result<()> {
        /// Wall ids are 16-bit and every ring is a wall.
        const MAX_RINGS: usize = 10_000;
        let pos = |k: &str, v: f64| -> Result<()> {
            if !(v > 0.0) || !v.is_finite() {
                bail!("device.{k} = {v} must be positive");
            }
            Ok(())
        };
        pos("inner_diameter_m", self.inner_diameter_m)?;
        pos("ring_thickness_m", self.ring_thickness_m)?;
        pos("ring_mass_kg", self.ring_mass_kg)?;
        pos("ring_width_m", self.ring_width_m)?;
        pos("cap_thickness_m", self.cap_thickness_m)?;
        if self.rings == 0 || self.rings > MAX_RINGS {
            bail!(
                "device.stacked_ring.rings = {} must be between 1 and {MAX_RINGS}",
                self.rings
            );
        }
        if !(self.end_ring_thickness_m >= 0.0) {
            bail!(
                "device.end_ring_thickness_m = {} must be >= 0",
                self.end_ring_thickness_m
            );
        }
        if !(self.end_ring_contact_share > 0.0 && self.end_ring_contact_share <= 1.0) {
            bail!(
                "device.end_ring_contact_share = {} must be in (0, 1]",
                self.end_ring_contact_share
            );
        }
        if 2 * self.end_rings_fixed >= self.rings {
            bail!(
                "device.end_rings_fixed = {} leaves no free ring among {} rings",
                self.end_rings_fixed,
                self.rings
            );
        }
        Ok(())
    }

    /// Height between the caps at generation (m).
    pub fn height_m(&self) -> f64 {
        let end = if self.end_ring_thickness_m > 0.0 {
            2.0 * self.end_ring_contact_share * self.end_ring_thickness_m
        } else {
            0.0
        };
        end + self.rings as f64 * self.ring_thickness_m
    }

    /// Build walls and bodies. Wall order: bottom cap, top cap, then rings bottom to top.
    pub fn build(&self, materials: PartMaterials) -> Device {
        let ri = 0.5 * self.inner_diameter_m;
        let mut walls = WallSet::default();
        let h = self.height_m();
        let ct = self.cap_thickness_m;
        let cap = SharedShape::new(DiscShape {
            radius: ri,
            half_height: 0.5 * ct,
        });
        let at = |z: f64| Pose::from_translation(Vector::new(0.0, 0.0, z));
        let bottom = walls.push(Wall::new(
            "bottom_cap",
            cap.clone(),
            at(-0.5 * ct),
            materials.cap,
        ));
        let top = walls.push(Wall::new("top_cap", cap, at(h + 0.5 * ct), materials.cap));

        // ring spans, bottom to top: (z_low, thickness, is_end_ring)
        let mut spans = Vec::new();
        let te = self.end_ring_thickness_m;
        let mut z = 0.0;
        if te > 0.0 {
            let below = (1.0 - self.end_ring_contact_share) * te;
            spans.push((-below, te, true));
            z = te - below;
        }
        for _ in 0..self.rings {
            spans.push((z, self.ring_thickness_m, false));
            z += self.ring_thickness_m;
        }
        if te > 0.0 {
            spans.push((z, te, true));
        }
        let mut rings = Vec::new();
        for (k, &(z0, t, _)) in spans.iter().enumerate() {
            let shape = SharedShape::new(RingShape {
                inner_radius: ri,
                outer_radius: ri + self.ring_width_m,
                half_height: 0.5 * t,
            });
            rings.push(walls.push(Wall::new(
                format!("ring{k:02}"),
                shape,
                at(z0 + 0.5 * t),
                materials.ring,
            )));
        }
        // seams: ring to ring, and each cap to the rings around its face
        for k in 0..rings.len() {
            let mut adj = Vec::new();
            if k > 0 {
                adj.push(rings[k - 1]);
            }
            if k + 1 < rings.len() {
                adj.push(rings[k + 1]);
            }
            adj.push(bottom);
            adj.push(top);
            walls.get_mut(rings[k]).adjacent = adj;
        }
        walls.get_mut(bottom).adjacent = rings.clone();
        walls.get_mut(top).adjacent = rings.clone();

        let mut bodies = Bodies::default();
        let fixed = [Drive::Fixed; 3];
        let mut bottom_walls = vec![bottom];
        let mut top_walls = vec![top];
        let mut free: Vec<(WallId, f64)> = Vec::new();
        let n = spans.len();
        // at the bottom the end ring and `end_rings_fixed` rings move with the cap from the
        // start; at the top the end ring does, and the ring the cap comes to sit in and the
        // `end_rings_fixed` below it join the cap when shear starts
        // (`Device::carry_rings_with_top_cap`), since which ring that is depends on the
        // consolidation
        let end = usize::from(te > 0.0);
        for (k, &(_, t, _)) in spans.iter().enumerate() {
            if k < end + self.end_rings_fixed {
                bottom_walls.push(rings[k]);
            } else if k >= n - end {
                top_walls.push(rings[k]);
            } else {
                free.push((rings[k], self.ring_mass_kg * t / self.ring_thickness_m));
            }
        }
        let bottom_cap = bodies.add("bottom_cap", bottom_walls, 1.0, fixed);
        let top_cap = bodies.add("top_cap", top_walls, 1.0, fixed);
        let free_drive = [Drive::Free, Drive::Fixed, Drive::Fixed];
        let lateral = match self.coupling {
            RingCoupling::Free => free
                .iter()
                .map(|(w, m)| {
                    let name = walls.get(*w).name.clone();
                    bodies.add(name, vec![*w], *m, free_drive)
                })
                .collect(),
            RingCoupling::RigidStack => {
                let m = free.iter().map(|x| x.1).sum();
                vec![bodies.add(
                    "ring_stack",
                    free.iter().map(|x| x.0).collect(),
                    m,
                    free_drive,
                )]
            }
        };
        Device {
            walls,
            bodies,
            bottom_cap,
            top_cap,
            lateral,
            area_m2: std::f64::consts::PI * ri * ri,
            half_width_m: ri,
            height_m: h,
            shear_followers: Vec::new(),
            rings_fixed_below_top_cap: self.end_rings_fixed,
        }
    }
}
