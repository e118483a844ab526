//! Rigid walls: the device's parts as the engine sees them.
//!
//! A wall is a Parry shape at a pose with a velocity. Who moves it (a prescribed velocity, a
//! servo, a ring's equation of motion) is the device's business; the engine only reads the
//! pose and velocity and writes back what the particles exert on it.
use crate::shapes::PartShape;
use crate::Vec3;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::Contact;
use parry3d_f64::shape::SharedShape;

/// Index of a wall in its [`WallSet`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(transparent)]
pub struct WallId(pub u16);

/// A ball's contact with a wall, in the world frame ([`Wall::touch`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touch {
    /// The contact point on the wall's surface.
    pub point: Vec3,
    /// The wall's outward normal there, towards the ball.
    pub normal: Vec3,
    /// The gap between them (negative: the overlap).
    pub dist: f64,
}

/// One rigid wall.
#[derive(Clone)]
pub struct Wall {
    /// Name used in outputs (`wall:NAME`).
    pub name: String,
    /// Collision shape, in the wall's frame; fixed when the wall is made (its kind is
    /// resolved from it then), so a wall of another shape is a new wall.
    pub shape: SharedShape,
    /// Pose of the wall frame in the world.
    pub pose: Pose,
    /// Linear velocity of the wall frame (m/s).
    pub velocity: Vec3,
    /// Angular velocity about the wall frame's origin (rad/s).
    pub angular_velocity: Vec3,
    /// Material index (into [`Interactions`](super::Interactions) wall materials).
    pub material: u16,
    /// Sum of the forces the particles exert on the wall at the last step (N).
    pub force: Vec3,
    /// Sum of the moments about the wall origin at the last step (N m).
    pub moment: Vec3,
    /// Sum of the normal tangent stiffnesses of its contacts (N/m), for servo gains.
    pub stiffness: f64,
    /// Number of particles touching it.
    pub contacts: u32,
    /// Sum of the normal force magnitudes of its contacts (N), e.g. the ring pressure.
    pub normal_sum: f64,
    /// Walls that meet this one along a seam (stacked rings, a cap inside a ring). A contact
    /// whose point on this wall lies inside an adjacent wall is covered by that wall and is
    /// not counted: a sphere at the seam of two flush rings touches one continuous bore. A
    /// point exactly on both surfaces belongs to the wall with the lower id.
    pub adjacent: Vec<WallId>,
    /// The shape's kind, resolved when the wall is made (a wall keeps its shape).
    part: PartShape,
}

impl Wall {
    /// A wall at rest with no load.
    pub fn new(name: impl Into<String>, shape: SharedShape, pose: Pose, material: u16) -> Self {
        Self {
            name: name.into(),
            part: PartShape::of(shape.as_ref()),
            shape,
            pose,
            velocity: Vec3::zeros(),
            angular_velocity: Vec3::zeros(),
            material,
            force: Vec3::zeros(),
            moment: Vec3::zeros(),
            stiffness: 0.0,
            contacts: 0,
            normal_sum: 0.0,
            adjacent: Vec::new(),
        }
    }

    /// Contact of a ball of `radius` centred at `x` (world frame) with the wall, found up to
    /// a gap of `prediction`: the wall's frame is the contact's first.
    #[inline]
    pub fn ball_contact(&self, x: &Vec3, radius: f64, prediction: f64) -> Option<Contact> {
        let pos12 = self
            .pose
            .inv_mul(&Pose::from_translation(Vector::new(x.x, x.y, x.z)));
        self.part
            .contact(&pos12, self.shape.as_ref(), radius, prediction)
    }

    /// [`Wall::ball_contact`] in the world frame, as the force stage and the list builds read
    /// it: the point on the wall, the wall's outward normal there and the gap. A wall whose
    /// frame is not turned (every part of the built-in devices: they only translate) is
    /// answered in its frame without Parry's pose algebra, with the same bits but for the
    /// sign of a zero.
    #[inline]
    pub fn touch(&self, x: &Vec3, radius: f64, prediction: f64) -> Option<Touch> {
        let q = self.pose.rotation;
        let t = self.pose.translation;
        if q.x == 0.0 && q.y == 0.0 && q.z == 0.0 && q.w == 1.0 {
            let c = Vector::new(x.x - t.x, x.y - t.y, x.z - t.z);
            if let Some(found) = self.part.touch_unrotated(c, radius, prediction) {
                return found.map(|(p, n, dist)| Touch {
                    point: Vec3::new(p.x + t.x, p.y + t.y, p.z + t.z),
                    normal: Vec3::new(n.x, n.y, n.z),
                    dist,
                });
            }
        }
        let c = self.ball_contact(x, radius, prediction)?;
        let p = self.pose.transform_point(c.point1);
        let n = q * c.normal1;
        Some(Touch {
            point: Vec3::new(p.x, p.y, p.z),
            normal: Vec3::new(n.x, n.y, n.z),
            dist: c.dist,
        })
    }

    /// World position of the wall frame's origin.
    pub fn origin(&self) -> Vec3 {
        let t = self.pose.translation;
        Vec3::new(t.x, t.y, t.z)
    }

    /// Velocity of the wall material at world point `p`.
    #[inline]
    pub fn velocity_at(&self, p: &Vec3) -> Vec3 {
        self.velocity + self.angular_velocity.cross(&(p - self.origin()))
    }

    /// Whether a contact point `p` of another wall, whose outward normal there is `n`, is
    /// covered by this wall: the point just outside the other wall (`p + tol n`) lies in this
    /// wall's solid, or `p` is on this wall's surface (within `tol`) and `owns_seam` gives the
    /// shared seam to this wall.
    pub fn covers(&self, p: &Vec3, n: &Vec3, tol: f64, owns_seam: bool) -> bool {
        let v = |x: Vec3| {
            self.pose
                .inverse_transform_point(parry3d_f64::math::Vector::new(x.x, x.y, x.z))
        };
        if self.shape.contains_local_point(v(p + n * tol)) {
            return true;
        }
        owns_seam && self.shape.distance_to_local_point(v(*p), false).abs() <= tol
    }

    /// Move the wall frame by `d` (m).
    pub fn translate(&mut self, d: Vec3) {
        self.pose.translation.x += d.x;
        self.pose.translation.y += d.y;
        self.pose.translation.z += d.z;
    }
}

/// A wall contact point closer than this to an adjacent wall's solid is covered by it (m).
pub const SEAM_TOLERANCE: f64 = 1e-9;

/// All walls of a simulation, addressed by [`WallId`].
#[derive(Clone, Default)]
pub struct WallSet {
    /// The walls, in id order.
    pub walls: Vec<Wall>,
}

impl WallSet {
    /// Add a wall; returns its id.
    pub fn push(&mut self, wall: Wall) -> WallId {
        self.walls.push(wall);
        WallId((self.walls.len() - 1) as u16)
    }
    /// Number of walls.
    pub fn len(&self) -> usize {
        self.walls.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.walls.is_empty()
    }
    /// The wall with this id.
    pub fn get(&self, id: WallId) -> &Wall {
        &self.walls[id.0 as usize]
    }
    /// The wall with this id, mutably.
    pub fn get_mut(&mut self, id: WallId) -> &mut Wall {
        &mut self.walls[id.0 as usize]
    }
    /// Find a wall by name.
    pub fn find(&self, name: &str) -> Option<WallId> {
        self.walls
            .iter()
            .position(|w| w.name == name)
            .map(|i| WallId(i as u16))
    }
    /// Unit normal from a sphere (centre, radius) towards wall `w`, through the same Parry
    /// query as the force stage (outputs only: the force stage does not keep normals); None
    /// when they do not touch.
    pub fn normal_towards(&self, w: u16, centre: Vec3, radius: f64) -> Option<Vec3> {
        Some(-self.walls[w as usize].touch(&centre, radius, 0.0)?.normal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::{DiscShape, RingShape};
    use parry3d_f64::math::Rotation;
    use rand::{Rng, SeedableRng};

    /// The force stage's contact with an unturned wall (answered in the wall's frame) must
    /// be Parry's, through the pose algebra, for every kind of part: the same point, normal
    /// and gap for balls all round a ring, a cap disc and a box wall, touching, overlapping,
    /// inside a cuboid and apart; a turned wall goes the general way. The walls sit off the
    /// origin, so a translation dropped or applied twice moves every point.
    #[test]
    fn an_unturned_wall_touches_a_ball_as_parrys_query_does() {
        let at = |x: f64, y: f64, z: f64| Pose::from_translation(Vector::new(x, y, z));
        let ring = SharedShape::new(RingShape {
            inner_radius: 0.05,
            outer_radius: 0.06,
            half_height: 0.004,
        });
        let disc = SharedShape::new(DiscShape {
            radius: 0.05,
            half_height: 0.005,
        });
        let plate = SharedShape::cuboid(0.04, 0.03, 0.005);
        let turned = Pose::from_parts(
            Vector::new(0.01, -0.02, 0.03),
            Rotation::from_axis_angle(Vector::new(1.0, 2.0, 0.5).normalize(), 0.3),
        );
        let walls = [
            Wall::new("ring", ring, at(0.01, -0.02, 0.03), 0),
            Wall::new("disc", disc, at(-0.01, 0.02, 0.045), 0),
            Wall::new("plate", plate.clone(), at(0.02, 0.01, -0.01), 0),
            Wall::new("turned", plate, turned, 0),
        ];
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let (mut touching, mut apart) = (0, 0);
        for wall in &walls {
            let o = wall.origin();
            for _ in 0..4000 {
                let d = Vec3::new(
                    rng.gen_range(-0.07..0.07),
                    rng.gen_range(-0.07..0.07),
                    rng.gen_range(-0.02..0.02),
                );
                let (x, r) = (o + d, rng.gen_range(0.002..0.006));
                let prediction = 2e-4;
                let general = wall.ball_contact(&x, r, prediction).map(|c| {
                    let p = wall.pose.transform_point(c.point1);
                    let n = wall.pose.rotation * c.normal1;
                    (Vec3::new(p.x, p.y, p.z), Vec3::new(n.x, n.y, n.z), c.dist)
                });
                let fast = wall
                    .touch(&x, r, prediction)
                    .map(|t| (t.point, t.normal, t.dist));
                assert_eq!(fast, general, "{} at {x:?}, radius {r}", wall.name);
                match general {
                    Some((_, _, d)) if d < 0.0 => touching += 1,
                    Some(_) => {}
                    None => apart += 1,
                }
            }
        }
        assert!(
            touching > 1000 && apart > 1000,
            "{touching} touching, {apart} apart"
        );
    }
}
