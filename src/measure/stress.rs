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
