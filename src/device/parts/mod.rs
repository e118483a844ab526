//! Device parts as Parry shapes, and the dispatcher that answers sphere-part contact queries.
//!
//! - a plane is Parry's `HalfSpace` (the free-form scenario's walls, box walls);
//! - a ring is [`RingShape`], a hollow cylinder band, a custom Parry shape;
//! - a cap is [`DiscShape`], a solid disc of the inner diameter;
//! - box walls are Parry's `Cuboid`.
//!
//! The engine always queries with the part first and the ball second: Parry 0.31 gets
//! `HalfSpace` contacts wrong the other way round.
mod disc;
mod ring;

pub use disc::DiscShape;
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
    /// Contact of a ball (pose `pos12` in the part's frame) with a part whose
    /// `ball_contact_local` gives (closest point, normal towards the ball, gap).
    fn ball_part(
        pos12: &Pose,
        ball: &Ball,
        prediction: Real,
        local: impl Fn(Vector, Real) -> (Vector, Vector, Real),
    ) -> Option<Contact> {
        let c = pos12.translation;
        let (p, n, dist) = local(c, ball.radius);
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
        let (part, ball, pos, flipped) = match (g1.as_shape::<Ball>(), g2.as_shape::<Ball>()) {
            (None, Some(b)) => (g1, b, *pos12, false),
            (Some(b), None) => (g2, b, pos12.inverse(), true),
            _ => return Err(Unsupported),
        };
        let c = if let Some(r) = part.as_shape::<RingShape>() {
            Self::ball_part(&pos, ball, prediction, |c, rad| {
                r.ball_contact_local(c, rad)
            })
        } else if let Some(d) = part.as_shape::<DiscShape>() {
            Self::ball_part(&pos, ball, prediction, |c, rad| {
                d.ball_contact_local(c, rad)
            })
        } else {
            return Err(Unsupported);
        };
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
