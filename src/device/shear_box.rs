//! A Cambridge-type simple shear box with rigid walls, built from the same parts as the
//! stacked-ring device: two planar caps (bottom pushed, top servo) and four box walls. The
//! side walls normal to x rotate about their lower edge in the real apparatus; here they
//! translate with the shear as a rigid frame (a first-order stand-in), and the walls normal
//! to y stay fixed.
use super::body::{Bodies, Drive};
use super::Device;
use crate::engine::{Wall, WallSet};
use crate::error::{bail, Result};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::shape::SharedShape;
use serde::Deserialize;

/// `[device]` of a shear-box scenario.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShearBoxSpec {
    /// Side of the square cross-section (m).
    pub width_m: f64,
    /// Height between the caps at generation (m).
    pub height_m: f64,
    /// Wall thickness (m).
    #[serde(default = "default_t")]
    pub wall_thickness_m: f64,
}

fn default_t() -> f64 {
    0.02
}

impl ShearBoxSpec {
    /// Check the geometry.
    pub fn validate(&self) -> Result<()> {
        for (k, v) in [
            ("width_m", self.width_m),
            ("height_m", self.height_m),
            ("wall_thickness_m", self.wall_thickness_m),
        ] {
            if !(v > 0.0) || !v.is_finite() {
                bail!("device.{k} = {v} must be positive");
            }
        }
        Ok(())
    }

    /// Build the box: caps are cuboids, the side walls cuboids; x-walls ride with the shear.
    pub fn build(&self, cap_material: u16, wall_material: u16) -> Device {
        let (w, h, t) = (self.width_m, self.height_m, self.wall_thickness_m);
        let half = 0.5 * w;
        let mut walls = WallSet::default();
        let at = |x: f64, y: f64, z: f64| Pose::from_translation(Vector::new(x, y, z));
        let plate = SharedShape::cuboid(half + t, half + t, 0.5 * t);
        let bottom = walls.push(Wall::new(
            "bottom_cap",
            plate.clone(),
            at(0.0, 0.0, -0.5 * t),
            cap_material,
        ));
        let top = walls.push(Wall::new(
            "top_cap",
            plate,
            at(0.0, 0.0, h + 0.5 * t),
            cap_material,
        ));
        let xwall = SharedShape::cuboid(0.5 * t, half, h);
        let ywall = SharedShape::cuboid(half + t, 0.5 * t, h);
        let xm = walls.push(Wall::new(
            "wall_x-",
            xwall.clone(),
            at(-half - 0.5 * t, 0.0, 0.5 * h),
            wall_material,
        ));
        let xp = walls.push(Wall::new(
            "wall_x+",
            xwall,
            at(half + 0.5 * t, 0.0, 0.5 * h),
            wall_material,
        ));
        let ym = walls.push(Wall::new(
            "wall_y-",
            ywall.clone(),
            at(0.0, -half - 0.5 * t, 0.5 * h),
            wall_material,
        ));
        let yp = walls.push(Wall::new(
            "wall_y+",
            ywall,
            at(0.0, half + 0.5 * t, 0.5 * h),
            wall_material,
        ));
        let mut bodies = Bodies::default();
        let fixed = [Drive::Fixed; 3];
        let bottom_cap = bodies.add("bottom_cap", vec![bottom], 1.0, fixed);
        let top_cap = bodies.add("top_cap", vec![top], 1.0, fixed);
        let frame = bodies.add("x_walls", vec![xm, xp], 1.0, fixed);
        let side = bodies.add("y_walls", vec![ym, yp], 1.0, fixed);
        Device {
            walls,
            bodies,
            bottom_cap,
            top_cap,
            lateral: vec![frame, side],
            area_m2: w * w,
            half_width_m: half,
            height_m: h,
            shear_followers: vec![(frame, 0.5)],
            rings_fixed_below_top_cap: 0,
        }
    }
}
