//! The shapes of the device's parts as Parry shapes, and the dispatcher that answers
//! sphere-part contact queries: geometry only, below the engine (which queries walls of
//! these shapes) and the device (which builds its parts from them).
//!
//! - a plane is Parry's `HalfSpace` (the free-form scenario's walls, box walls);
//! - a ring is [`RingShape`], a hollow cylinder band, a custom Parry shape;
//! - a cap is [`DiscShape`], a solid disc of the inner diameter;
//! - box walls are Parry's `Cuboid` (answered here with Parry's own arithmetic, without the
//!   feature search it needs only for a ball centre on the surface).
//!
//! The engine always queries with the part first and the ball second: Parry 0.31 gets
//! `HalfSpace` contacts wrong the other way round.
mod disc;
mod ring;

pub use disc::DiscShape;
pub use ring::RingShape;

use parry3d_f64::math::{Pose, Real, Vector, DEFAULT_EPSILON};
use parry3d_f64::query::details::{contact_convex_polyhedron_ball, contact_halfspace_support_map};
use parry3d_f64::query::{
    ClosestPoints, Contact, DefaultQueryDispatcher, NonlinearRigidMotion, QueryDispatcher,
    QueryDispatcherChain, ShapeCastHit, ShapeCastOptions, ShapeDistance, ShapeIntersection,
    Unsupported,
};
use parry3d_f64::shape::{Ball, Cuboid, HalfSpace, Shape};

/// The dispatcher for sphere-part queries: device shapes first, Parry's defaults after.
pub type PartDispatcher = QueryDispatcherChain<DeviceDispatcher, DefaultQueryDispatcher>;

/// The dispatcher every engine query goes through.
pub fn dispatcher() -> PartDispatcher {
    DeviceDispatcher.chain(DefaultQueryDispatcher)
}

/// Answers contact queries between a ball and the project's custom shapes; falls through
/// (`Err(Unsupported)`) for everything else.
#[derive(Debug, Clone, Copy, Default)]
pub struct DeviceDispatcher;

/// Parry's cuboid-ball contact (`contact_convex_polyhedron_ball`) for a ball centred at `c`
/// (in the cuboid's frame) outside the cuboid, with the same arithmetic and so the same bits,
/// without the search for the feature Parry only needs when the centre lies on the surface:
/// the point on the cuboid, its outward normal and the gap, in that frame. `None` (centre
/// inside or on the surface): ask Parry.
#[inline(always)]
fn cuboid_ball_local(
    c: Vector,
    cuboid: &Cuboid,
    radius: Real,
    prediction: Real,
) -> Option<Option<(Vector, Vector, Real)>> {
    let (mins, maxs) = (-cuboid.half_extents, cuboid.half_extents);
    // Aabb::do_project_local_point of a point outside the box
    let shift = (mins - c).max(Vector::ZERO) - (c - maxs).max(Vector::ZERO);
    if shift == Vector::ZERO {
        return None;
    }
    let proj = c + shift;
    let (dir, len) = (proj - c).normalize_and_length();
    if len < DEFAULT_EPSILON {
        return None;
    }
    let dist = len - radius;
    if dist > prediction {
        return Some(None);
    }
    Some(Some((proj, -dir, dist)))
}

/// A part's shape resolved once to the kind whose ball contact this module answers, so
/// that a query a step does not ask the shape what it is (a wall keeps one).
#[derive(Debug, Clone, Copy)]
pub enum PartShape {
    /// A [`RingShape`].
    Ring(RingShape),
    /// A [`DiscShape`].
    Disc(DiscShape),
    /// Parry's `HalfSpace`.
    HalfSpace(HalfSpace),
    /// Parry's `Cuboid`.
    Cuboid(Cuboid),
    /// Any other shape: Parry's dispatcher answers it.
    Other,
}

impl PartShape {
    /// The kind of `shape`.
    pub fn of(shape: &dyn Shape) -> Self {
        if let Some(r) = shape.as_shape::<RingShape>() {
            Self::Ring(*r)
        } else if let Some(d) = shape.as_shape::<DiscShape>() {
            Self::Disc(*d)
        } else if let Some(h) = shape.as_shape::<HalfSpace>() {
            Self::HalfSpace(*h)
        } else if let Some(b) = shape.as_shape::<Cuboid>() {
            Self::Cuboid(*b)
        } else {
            Self::Other
        }
    }

    /// Contact of `ball` at `pos` (in the part's frame) with the part, the part first;
    /// `None` for [`PartShape::Other`], which this module does not answer.
    #[inline]
    fn ball_contact(&self, pos: &Pose, ball: &Ball, prediction: Real) -> Option<Option<Contact>> {
        if let Some(found) = self.touch_unrotated(pos.translation, ball.radius, prediction) {
            return Some(found.map(|(p, n1, dist)| {
                let n2 = pos.rotation.inverse() * -n1;
                Contact::new(p, n2 * ball.radius, n1, n2, dist)
            }));
        }
        match self {
            // Parry's own functions, called for a ball rather than through its dispatcher
            Self::HalfSpace(h) => Some(contact_halfspace_support_map(pos, h, ball, prediction)),
            Self::Cuboid(b) => Some(contact_convex_polyhedron_ball(pos, b, ball, prediction)),
            // a ring and a disc are always answered in their frame
            Self::Ring(_) | Self::Disc(_) | Self::Other => None,
        }
    }

    /// Contact of a ball of `radius` centred at `c` in the part's frame: the point on the
    /// part, its outward normal (both in that frame) and the gap; `Some(None)` when they do
    /// not touch within `prediction`, `None` for what only Parry answers (a cuboid's inside,
    /// a half-space, another shape). Every contact this module gives starts here, so a wall
    /// whose frame is the world's turned by no rotation ([`crate::engine::Wall::touch`]) reads
    /// the same bits as the dispatcher, but for the sign of a zero.
    #[inline]
    pub fn touch_unrotated(
        &self,
        c: Vector,
        radius: Real,
        prediction: Real,
    ) -> Option<Option<(Vector, Vector, Real)>> {
        // beyond the prediction is no contact (a NaN gap is one)
        let within = |(p, n, dist): (Vector, Vector, Real)| {
            (dist <= prediction || dist.is_nan()).then_some((p, n, dist))
        };
        match self {
            Self::Ring(r) => Some(within(r.ball_contact_local(c, radius))),
            Self::Disc(d) => Some(within(d.ball_contact_local(c, radius))),
            Self::Cuboid(b) => cuboid_ball_local(c, b, radius, prediction),
            Self::HalfSpace(_) | Self::Other => None,
        }
    }

    /// Contact of a ball of `radius` at `pos12` (in the frame of `shape`, whose kind this
    /// is) with the part, the part first: what [`dispatcher`] answers, to the bit.
    #[inline]
    pub fn contact(
        &self,
        pos12: &Pose,
        shape: &dyn Shape,
        radius: Real,
        prediction: Real,
    ) -> Option<Contact> {
        let ball = Ball::new(radius);
        match self.ball_contact(pos12, &ball, prediction) {
            Some(c) => c,
            None => DefaultQueryDispatcher
                .contact(pos12, shape, &ball, prediction)
                .ok()
                .flatten(),
        }
    }
}

impl QueryDispatcher for DeviceDispatcher {
    fn contact(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        prediction: Real,
    ) -> Result<Option<Contact>, Unsupported> {
        let (part, ball, pos, flipped) = match (g1.as_shape::<Ball>(), g2.as_shape::<Ball>()) {
            (None, Some(b)) => (g1, b, *pos12, false),
            (Some(b), None) => (g2, b, pos12.inverse(), true),
            _ => return Err(Unsupported),
        };
        let c = PartShape::of(part)
            .ball_contact(&pos, ball, prediction)
            .ok_or(Unsupported)?;
        Ok(if flipped { c.map(|c| c.flipped()) } else { c })
    }
    fn intersection_test(
        &self,
        _: &Pose,
        _: &dyn Shape,
        _: &dyn Shape,
    ) -> Result<ShapeIntersection, Unsupported> {
        Err(Unsupported)
    }
    fn distance(
        &self,
        _: &Pose,
        _: &dyn Shape,
        _: &dyn Shape,
    ) -> Result<ShapeDistance, Unsupported> {
        Err(Unsupported)
    }
    fn closest_points(
        &self,
        _: &Pose,
        _: &dyn Shape,
        _: &dyn Shape,
        _: Real,
    ) -> Result<ClosestPoints, Unsupported> {
        Err(Unsupported)
    }
    fn cast_shapes(
        &self,
        _: &Pose,
        _: Vector,
        _: &dyn Shape,
        _: &dyn Shape,
        _: ShapeCastOptions,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        Err(Unsupported)
    }
    fn cast_shapes_nonlinear(
        &self,
        _: &NonlinearRigidMotion,
        _: &dyn Shape,
        _: &NonlinearRigidMotion,
        _: &dyn Shape,
        _: Real,
        _: Real,
        _: bool,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        Err(Unsupported)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d_f64::math::Rotation;
    use rand::{Rng, SeedableRng};

    /// The cuboid's own path gives Parry's contact to the bit, outside, inside, on edges and
    /// corners, from either side of the query and in a turned frame; so does a plane's, and
    /// so does each through the kind a wall resolves once.
    #[test]
    fn a_cuboid_contact_is_parrys_to_the_bit() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let cuboid = Cuboid::new(Vector::new(0.04, 0.002, 0.03));
        let ball = Ball::new(0.0047625);
        let plane = HalfSpace::new(Vector::new(0.6, 0.0, 0.8));
        let (ours, parry) = (dispatcher(), DefaultQueryDispatcher);
        let mut outside = 0;
        let mut touching = 0;
        for k in 0..20_000 {
            let p = Vector::new(
                rng.gen_range(-0.05..0.05),
                rng.gen_range(-0.01..0.01),
                rng.gen_range(-0.04..0.04),
            );
            // some centres exactly on a face, an edge or a corner plane
            let p = match k % 4 {
                0 => Vector::new(p.x, 0.002, p.z),
                1 => Vector::new(0.04, p.y, -0.03),
                _ => p,
            };
            let rot = if k % 3 == 0 {
                Rotation::from_scaled_axis(Vector::new(0.3, -0.2, 0.7))
            } else {
                Rotation::IDENTITY
            };
            let pos12 = Pose::from_parts(p, rot);
            for (pos, g1, g2) in [
                (pos12, &cuboid as &dyn Shape, &ball as &dyn Shape),
                (pos12.inverse(), &ball as &dyn Shape, &cuboid as &dyn Shape),
                (pos12, &plane as &dyn Shape, &ball as &dyn Shape),
            ] {
                let a = ours.contact(&pos, g1, g2, 0.0).unwrap();
                let b = parry.contact(&pos, g1, g2, 0.0).unwrap();
                let bits = |c: &Option<Contact>| {
                    c.map(|c| {
                        [
                            c.point1.to_array(),
                            c.point2.to_array(),
                            c.normal1.to_array(),
                            c.normal2.to_array(),
                            [c.dist; 3],
                        ]
                        .map(|v| v.map(f64::to_bits))
                    })
                };
                assert_eq!(bits(&a), bits(&b), "centre {p:?}, turned {}", k % 3 == 0);
                // a wall's resolved kind, the part first, answers the same
                if g2.as_shape::<Ball>().is_some() {
                    let w = PartShape::of(g1).contact(&pos, g1, ball.radius, 0.0);
                    assert_eq!(bits(&w), bits(&b), "kind of {:?}", PartShape::of(g1));
                }
                if a.is_some() {
                    touching += 1;
                }
            }
            outside += (cuboid.half_extents - p.abs()).min_element().lt(&0.0) as usize;
        }
        assert!(
            outside > 1000 && touching > 1000,
            "{outside} outside, {touching} touching"
        );
    }
}
