//! A ring: a hollow cylinder band, as a custom Parry shape.
use parry3d_f64::bounding_volume::{Aabb, BoundingSphere};
use parry3d_f64::mass_properties::MassProperties;
use parry3d_f64::math::{Real, Vector};
use parry3d_f64::query::{PointProjection, PointQuery, Ray, RayCast, RayIntersection};
use parry3d_f64::shape::{FeatureId, Shape, ShapeType, TypedShape};

/// Solid annulus `inner_radius <= rho <= outer_radius`, `|z| <= half_height`, axis local z.
///
/// A sphere inside the ring touches its inner face (normal radial) or, near the ring's upper
/// and lower ends, one of the two inner edge circles (normal from the circle to the centre).
/// Both come from one projection of the sphere centre onto the (rho, z) rectangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RingShape {
    /// Inner (bore) radius (m).
    pub inner_radius: Real,
    /// Outer radius (m).
    pub outer_radius: Real,
    /// Half the ring's thickness along its axis (m).
    pub half_height: Real,
}

impl RingShape {
    /// Closest point of the solid annulus to `p` and whether `p` is inside the solid.
    pub fn project(&self, p: Vector, solid: bool) -> (Vector, bool, u32) {
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        let e = if rho > 1e-300 {
            Vector::new(p.x / rho, p.y / rho, 0.0)
        } else {
            Vector::X
        };
        let (ri, ro, h) = (self.inner_radius, self.outer_radius, self.half_height);
        let inside = rho >= ri && rho <= ro && p.z.abs() <= h;
        let (pr, pz, f) = if !inside {
            let f = if rho < ri {
                0
            } else if rho > ro {
                1
            } else if p.z > h {
                2
            } else {
                3
            };
            (rho.clamp(ri, ro), p.z.clamp(-h, h), f)
        } else if solid {
            (rho, p.z, 0)
        } else {
            let d = [rho - ri, ro - rho, h - p.z, p.z + h];
            let mut k = 0;
            for m in 1..4 {
                if d[m] < d[k] {
                    k = m;
                }
            }
            match k {
                0 => (ri, p.z, 0),
                1 => (ro, p.z, 1),
                2 => (rho, h, 2),
                _ => (rho, -h, 3),
            }
        };
        (e * pr + Vector::Z * pz, inside, f)
    }

    /// For a ball of radius `r` centred at `c` (ring frame): the closest ring point, the unit
    /// normal from the ring towards the ball centre, and the signed gap (negative = overlap).
    pub fn ball_contact_local(&self, c: Vector, r: Real) -> (Vector, Vector, Real) {
        let (p, inside, _) = self.project(c, false);
        let d = c - p;
        let len = d.length();
        let n = if len > 0.0 {
            d / len
        } else {
            -Vector::new(c.x, c.y, 0.0).normalize_or(Vector::X)
        };
        if inside {
            (p, -n, -len - r)
        } else {
            (p, n, len - r)
        }
    }
}

impl PointQuery for RingShape {
    fn project_local_point(&self, pt: Vector, solid: bool) -> PointProjection {
        let (p, inside, _) = self.project(pt, solid);
        PointProjection::new(inside, p)
    }
    fn project_local_point_and_get_feature(&self, pt: Vector) -> (PointProjection, FeatureId) {
        let (p, inside, f) = self.project(pt, false);
        (PointProjection::new(inside, p), FeatureId::Face(f))
    }
}

impl RayCast for RingShape {
    fn cast_local_ray_and_get_normal(&self, _: &Ray, _: Real, _: bool) -> Option<RayIntersection> {
        None
    }
}

impl Shape for RingShape {
    fn compute_local_aabb(&self) -> Aabb {
        let he = Vector::new(self.outer_radius, self.outer_radius, self.half_height);
        Aabb::new(-he, he)
    }
    fn compute_local_bounding_sphere(&self) -> BoundingSphere {
        BoundingSphere::new(Vector::ZERO, self.outer_radius.hypot(self.half_height))
    }
    fn clone_dyn(&self) -> Box<dyn Shape> {
        Box::new(*self)
    }
    fn scale_dyn(&self, _: Vector, _: u32) -> Option<Box<dyn Shape>> {
        None
    }
    fn mass_properties(&self, rho: Real) -> MassProperties {
        let (a, b, h) = (self.inner_radius, self.outer_radius, 2.0 * self.half_height);
        let m = rho * std::f64::consts::PI * (b * b - a * a) * h;
        let ixx = m * (3.0 * (a * a + b * b) + h * h) / 12.0;
        MassProperties::new(
            Vector::ZERO,
            m,
            Vector::new(ixx, ixx, 0.5 * m * (a * a + b * b)),
        )
    }
    fn shape_type(&self) -> ShapeType {
        ShapeType::Custom
    }
    fn as_typed_shape(&self) -> TypedShape<'_> {
        TypedShape::Custom(self)
    }
    fn ccd_thickness(&self) -> Real {
        self.outer_radius - self.inner_radius
    }
    fn ccd_angular_thickness(&self) -> Real {
        std::f64::consts::FRAC_PI_2
    }
}
