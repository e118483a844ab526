//! Laws that act on a body rather than on a contact.
use crate::kinematics::Vec3;

/// PFC local damping: each component of the unbalanced force (or moment) `f` is reduced by
/// alpha |f_i| in the direction of the velocity component v_i (seed 3.3; alpha <= 0.1 in the
/// seed's preparation stages). Returns the damped force.
#[inline]
pub fn local_damping(f: Vec3, v: Vec3, alpha: f64) -> Vec3 {
    let s = |x: f64| {
        if x > 0.0 {
            1.0
        } else if x < 0.0 {
            -1.0
        } else {
            0.0
        }
    };
    Vec3::new(
        f.x - alpha * f.x.abs() * s(v.x),
        f.y - alpha * f.y.abs() * s(v.y),
        f.z - alpha * f.z.abs() * s(v.z),
    )
}
