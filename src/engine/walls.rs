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
        let wall = &self.walls[w as usize];
        let c = wall.ball_contact(&centre, radius, 0.0)?;
        let nw = wall.pose.rotation * c.normal1;
        Some(-Vec3::new(nw.x, nw.y, nw.z))
    }
}
