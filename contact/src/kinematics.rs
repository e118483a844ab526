/// Three-vector of f64 used by every law.
pub type Vec3 = nalgebra::Vector3<f64>;

/// What a law needs to know about one contact at the current step.
///
/// Filled by the engine from the two bodies' positions, velocities and sizes; see the crate
/// documentation for the sign conventions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Unit normal from body 1 towards body 2.
    pub normal: Vec3,
    /// Overlap in m (positive in contact).
    pub overlap: f64,
    /// Effective radius R* = R1 R2 / (R1 + R2) in m (R1 for a wall contact).
    pub radius_eff: f64,
    /// Effective mass m* = m1 m2 / (m1 + m2) in kg (m1 for a wall contact).
    pub mass_eff: f64,
    /// Velocity of body 2 relative to body 1 at the contact point, m/s.
    pub v_rel: Vec3,
    /// Angular velocity of body 2 minus that of body 1, rad/s.
    pub w_rel: Vec3,
    /// Rolling-resistance coefficient of this contact (dimensionless), used by rolling laws.
    pub mu_r: f64,
}

impl Kinematics {
    /// Normal approach speed, positive when the bodies move towards each other (m/s).
    #[inline]
    pub fn approach_speed(&self) -> f64 {
        -self.v_rel.dot(&self.normal)
    }

    /// Tangential part of the relative velocity at the contact point (m/s).
    #[inline]
    pub fn v_tangential(&self) -> Vec3 {
        self.v_rel - self.normal * self.v_rel.dot(&self.normal)
    }

    /// Bend part of the relative angular velocity (the twist about the normal removed).
    #[inline]
    pub fn w_bend(&self) -> Vec3 {
        self.w_rel - self.normal * self.w_rel.dot(&self.normal)
    }
}

/// Rotate a stored tangential vector into the plane normal to `n`, keeping its magnitude.
///
/// This is the objectivity correction of incremental spring models (Luding 2008, eq. 17): the
/// stored vector loses its normal component and is rescaled to its former length.
#[inline]
pub(crate) fn rotate_into_plane(v: Vec3, n: &Vec3) -> Vec3 {
    let before = v.norm_squared();
    if before == 0.0 {
        return v;
    }
    let p = v - n * v.dot(n);
    let after = p.norm_squared();
    if after <= 0.0 {
        return Vec3::zeros();
    }
    // rescale by sqrt(before / after); the contact plane turns by a tiny angle per step, so a
    // two-term series is exact to rounding (|x| < 1e-4 gives an error below 1e-12 * x)
    let x = (before - after) / after;
    if x.abs() < 1e-4 {
        p * (1.0 + x * (0.5 - 0.125 * x))
    } else {
        p * (1.0 + x).sqrt()
    }
}
