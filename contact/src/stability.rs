//! Time scales of contacts: critical timesteps and the analytical Hertz impact.

/// Rayleigh time of a sphere (s): pi R sqrt(rho / G) / (0.1631 nu + 0.8766). The usual bound
/// for Hertz contacts; stable explicit steps are a fraction of it.
pub fn rayleigh_time(radius: f64, density: f64, shear_modulus: f64, poisson_ratio: f64) -> f64 {
    std::f64::consts::PI * radius * (density / shear_modulus).sqrt()
        / (0.1631 * poisson_ratio + 0.8766)
}

/// Spring time sqrt(m / k) (s): the PFC critical-step estimate for a linear spring.
pub fn spring_time(mass: f64, stiffness: f64) -> f64 {
    (mass / stiffness).sqrt()
}

/// Analytical frictionless Hertz impact at approach speed `v` (Hertz 1882; Johnson 1985).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzImpact {
    /// Largest overlap (m): (15 m* v^2 / (16 E* sqrt(R*)))^(2/5).
    pub peak_overlap: f64,
    /// Largest force (N): (4/3) E* sqrt(R*) delta_max^(3/2).
    pub peak_force: f64,
    /// Contact duration (s): 2.943 delta_max / v.
    pub duration: f64,
}

impl HertzImpact {
    /// Closed-form impact of effective mass `m_eff`, radius `r_eff`, modulus `e_star`.
    pub fn new(m_eff: f64, r_eff: f64, e_star: f64, v: f64) -> Self {
        let d = (15.0 * m_eff * v * v / (16.0 * e_star * r_eff.sqrt())).powf(0.4);
        // 2 * integral_0^1 (1 - x^{5/2})^{-1/2} dx = 2.943 28...
        const DURATION_FACTOR: f64 = 2.943_275_2;
        Self {
            peak_overlap: d,
            peak_force: 4.0 / 3.0 * e_star * r_eff.sqrt() * d.powf(1.5),
            duration: DURATION_FACTOR * d / v,
        }
    }
}
