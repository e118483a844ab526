use crate::error::{check, ParamError};

/// Elastic properties and density of a solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus E in Pa.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio nu (dimensionless, 0 <= nu < 0.5).
    pub poisson_ratio: f64,
    /// Density in kg/m^3.
    pub density_kg_m3: f64,
}

impl Material {
    /// A validated material from Young's modulus, Poisson's ratio and density.
    pub fn new(
        youngs_modulus_pa: f64,
        poisson_ratio: f64,
        density_kg_m3: f64,
    ) -> Result<Self, ParamError> {
        check(
            "material",
            "youngs_modulus_pa",
            youngs_modulus_pa,
            youngs_modulus_pa > 0.0,
            "E > 0",
        )?;
        check(
            "material",
            "poisson_ratio",
            poisson_ratio,
            (-1.0..0.5).contains(&poisson_ratio),
            "-1 < nu < 0.5",
        )?;
        check(
            "material",
            "density_kg_m3",
            density_kg_m3,
            density_kg_m3 > 0.0,
            "density > 0",
        )?;
        Ok(Self {
            youngs_modulus_pa,
            poisson_ratio,
            density_kg_m3,
        })
    }

    /// A validated material from shear modulus G, using E = 2 G (1 + nu).
    pub fn from_shear_modulus(
        shear_modulus_pa: f64,
        poisson_ratio: f64,
        density_kg_m3: f64,
    ) -> Result<Self, ParamError> {
        check(
            "material",
            "shear_modulus_pa",
            shear_modulus_pa,
            shear_modulus_pa > 0.0,
            "G > 0",
        )?;
        Self::new(
            2.0 * shear_modulus_pa * (1.0 + poisson_ratio),
            poisson_ratio,
            density_kg_m3,
        )
    }

    /// Shear modulus G = E / (2 (1 + nu)) in Pa.
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Hertz effective modulus E* of a pair: 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2.
    pub fn effective_youngs(a: &Material, b: &Material) -> f64 {
        let c = |m: &Material| (1.0 - m.poisson_ratio * m.poisson_ratio) / m.youngs_modulus_pa;
        1.0 / (c(a) + c(b))
    }

    /// Mindlin effective shear modulus G* of a pair: 1/G* = (2 - nu1)/G1 + (2 - nu2)/G2.
    pub fn effective_shear(a: &Material, b: &Material) -> f64 {
        let c = |m: &Material| (2.0 - m.poisson_ratio) / m.shear_modulus_pa();
        1.0 / (c(a) + c(b))
    }
}
