//! A cap: a solid disc (short cylinder) with axis local z, as a custom Parry shape.
use parry3d_f64::bounding_volume::{Aabb, BoundingSphere};
use parry3d_f64::mass_properties::MassProperties;
use parry3d_f64::math::{Real, Vector};
use parry3d_f64::query::{PointProjection, PointQuery, Ray, RayCast, RayIntersection};
use parry3d_f64::shape::{FeatureId, Shape, ShapeType, TypedShape};

/// Solid cylinder `rho <= radius`, `|z| <= half_height`, axis local z. A cap of the device's
/// inner diameter: spheres touch its flat face, and where a ring meets the cap, its rim.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscShape {
    /// Radius (m), the device's inner radius for a cap.
    pub radius: Real,
    /// Half the thickness (m).
    pub half_height: Real,
}

impl DiscShape {
    /// Closest boundary point to `p`, and whether `p` is inside the solid.
    pub fn project(&self, p: Vector) -> (Vector, bool) {
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        let e = if rho > 1e-300 {
            Vector::new(p.x / rho, p.y / rho, 0.0)
        } else {
            Vector::X
        };
        let (r, h) = (self.radius, self.half_height);
        let inside = rho <= r && p.z.abs() <= h;
        if !inside {
            return (e * rho.min(r) + Vector::Z * p.z.clamp(-h, h), false);
        }
        // nearest of the rim and the two faces
        let (dr, dt, db) = (r - rho, h - p.z, p.z + h);
        let q = if dr <= dt && dr <= db {
            e * r + Vector::Z * p.z
        } else if dt <= db {
            e * rho + Vector::Z * h
        } else {
            e * rho - Vector::Z * h
        };
        (q, true)
    }

    /// (closest point, unit normal from the disc towards the ball centre, signed gap).
    pub fn ball_contact_local(&self, c: Vector, r: Real) -> (Vector, Vector, Real) {
        let (p, inside) = self.project(c);
        let d = c - p;
        let len = d.length();
        let n = if len > 0.0 { d / len } else { Vector::Z };
        if inside {
            (p, -n, -len - r)
        } else {
            (p, n, len - r)
        }
    }
}

impl PointQuery for DiscShape {
    fn project_local_point(&self, pt: Vector, solid: bool) -> PointProjection {
        let (p, inside) = self.project(pt);
        if inside && solid {
            PointProjection::new(true, pt)
        } else {
            PointProjection::new(inside, p)
        }
    }
    fn project_local_point_and_get_feature(&self, pt: Vector) -> (PointProjection, FeatureId) {
        let (p, inside) = self.project(pt);
        (PointProjection::new(inside, p), FeatureId::Face(0))
    }
}

impl RayCast for DiscShape {
    fn cast_local_ray_and_get_normal(&self, _: &Ray, _: Real, _: bool) -> Option<RayIntersection> {
        None
    }
}

impl Shape for DiscShape {
    fn compute_local_aabb(&self) -> Aabb {
        let he = Vector::new(self.radius, self.radius, self.half_height);
        Aabb::new(-he, he)
    }
    fn compute_local_bounding_sphere(&self) -> BoundingSphere {
        BoundingSphere::new(Vector::ZERO, self.radius.hypot(self.half_height))
    }
    fn clone_dyn(&self) -> Box<dyn Shape> {
        Box::new(*self)
    }
    fn scale_dyn(&self, _: Vector, _: u32) -> Option<Box<dyn Shape>> {
        None
    }
    fn mass_properties(&self, rho: Real) -> MassProperties {
        let (r, h) = (self.radius, 2.0 * self.half_height);
        let m = rho * std::f64::consts::PI * r * r * h;
        let ixx = m * (3.0 * r * r + h * h) / 12.0;
        MassProperties::new(Vector::ZERO, m, Vector::new(ixx, ixx, 0.5 * m * r * r))
    }
    fn shape_type(&self) -> ShapeType {
        ShapeType::Custom
    }
    fn as_typed_shape(&self) -> TypedShape<'_> {
        TypedShape::Custom(self)
    }
    fn ccd_thickness(&self) -> Real {
        self.half_height
    }
    fn ccd_angular_thickness(&self) -> Real {
        std::f64::consts::FRAC_PI_2
    }
}
