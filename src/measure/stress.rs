//! Stress and fabric from contacts (seed 2.29): sigma_ij = -(1/V) sum_c f_i l_j, with f the
//! force on the first body of contact c and l the branch vector from its centre to the other
//! centre (to the contact point for a wall). Compression is positive, as in soil mechanics.
use crate::engine::{Neighbours, World};
use crate::Vec3;
use nalgebra::Matrix3;

/// Which contacts count: those whose contact point satisfies `inside`.
pub fn contact_stress(
    world: &World,
    nb: &Neighbours,
    volume: f64,
    inside: impl Fn(&Vec3) -> bool,
) -> Matrix3<f64> {
    super::regions::stress_sum(&super::regions::contacts(world, nb), inside) / volume
}

/// Unit normal from particle `i` towards wall `w`, through the same Parry query as the force
/// stage (outputs only: the force stage does not keep normals).
pub fn wall_normal(world: &World, i: usize, w: u16) -> Option<Vec3> {
    use parry3d_f64::math::{Pose, Vector};
    use parry3d_f64::query::QueryDispatcher;
    let wall = &world.walls.walls[w as usize];
    let x = world.particles.pos[i];
    let pos12 = wall
        .pose
        .inv_mul(&Pose::from_translation(Vector::new(x.x, x.y, x.z)));
    let ball = parry3d_f64::shape::Ball::new(world.particles.radius[i]);
    let c = crate::device::parts::dispatcher()
        .contact(&pos12, wall.shape.as_ref(), &ball, 0.0)
        .ok()??;
    let nw = wall.pose.rotation * c.normal1;
    Some(-Vec3::new(nw.x, nw.y, nw.z))
}
