//! Device parts as Parry shapes, and the dispatcher that answers sphere-part contact queries.
//!
//! - a plane is Parry's `HalfSpace` (the free-form scenario's walls, box walls);
//! - a ring is [`RingShape`], a hollow cylinder band, a custom Parry shape;
//! - caps are discs of the inner diameter, also Parry shapes.
//!
//! The engine always queries with the part first and the ball second: Parry 0.31 gets
//! `HalfSpace` contacts wrong the other way round.
mod ring;

pub use ring::RingShape;

use parry3d_f64::math::{Pose, Real, Vector};
use parry3d_f64::query::{
    ClosestPoints, Contact, DefaultQueryDispatcher, NonlinearRigidMotion, QueryDispatcher,
    QueryDispatcherChain, ShapeCastHit, ShapeCastOptions, ShapeDistance, ShapeIntersection,
    Unsupported,
};
use parry3d_f64::shape::{Ball, Shape};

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

impl DeviceDispatcher {
    fn ball_ring(pos12: &Pose, ring: &RingShape, ball: &Ball, prediction: Real) -> Option<Contact> {
        // pos12: ball pose in the ring frame
        let c = pos12.translation;
        let (p, n, dist) = ring.ball_contact_local(c, ball.radius);
        if dist > prediction {
            return None;
        }
        let n2 = pos12.rotation.inverse() * (-n);
        Some(Contact::new(p, n2 * ball.radius, n, n2, dist))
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
        if let (Some(r), Some(b)) = (g1.as_shape::<RingShape>(), g2.as_shape::<Ball>()) {
            return Ok(Self::ball_ring(pos12, r, b, prediction));
        }
        if let (Some(b), Some(r)) = (g1.as_shape::<Ball>(), g2.as_shape::<RingShape>()) {
            return Ok(Self::ball_ring(&pos12.inverse(), r, b, prediction).map(|c| c.flipped()));
        }
        Err(Unsupported)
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
