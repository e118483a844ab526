//! Sections shared by every scenario kind: materials and the contact law.
use crate::engine::Interactions;
use crate::error::{bail, Context, Result};
use contact::{
    ContactModel, Dashpot, Hertz, LinearShear, LinearSpring, Material, Mindlin, MuRMix,
    NormalChoice, NormalModel, RollingChoice, RollingModel, RollingSpring, Spring,
    TangentialChoice, TangentialModel,
};
use serde::Deserialize;

/// `[[materials]]`: a named solid.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Name other sections refer to.
    pub name: String,
    /// Young's modulus (Pa); give this or `shear_modulus_pa`.
    pub youngs_modulus_pa: Option<f64>,
    /// Shear modulus (Pa).
    pub shear_modulus_pa: Option<f64>,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Density (kg/m^3).
    pub density_kg_m3: f64,
}

impl MaterialSpec {
    /// The validated material.
    pub fn material(&self) -> Result<Material> {
        let m = match (self.youngs_modulus_pa, self.shear_modulus_pa) {
            (Some(e), None) => Material::new(e, self.poisson_ratio, self.density_kg_m3),
            (None, Some(g)) => {
                Material::from_shear_modulus(g, self.poisson_ratio, self.density_kg_m3)
            }
            _ => bail!(
                "material `{}`: give exactly one of youngs_modulus_pa and shear_modulus_pa",
                self.name
            ),
        };
        m.with_context(|| format!("material `{}`", self.name))
    }
}

/// `[contact]`: which law goes in each slot, and its parameters.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// `hertz` (classical, from the materials) or `linear`.
    #[serde(default = "default_normal")]
    pub normal: String,
    /// `mindlin` (8 G* a) or `linear` (constant k_s). Default: mindlin for hertz, linear for linear.
    pub tangential: Option<String>,
    /// `none` or `rrlinear`.
    #[serde(default = "default_rolling")]
    pub rolling: String,
    /// Particle-particle friction coefficient.
    #[serde(default)]
    pub friction: f64,
    /// Linear normal stiffness, particle-particle (N/m).
    pub k_n_n_m: Option<f64>,
    /// Linear shear stiffness, particle-particle (N/m); default k_n (k_n / k_s = 1).
    pub k_s_n_m: Option<f64>,
    /// Linear normal stiffness, particle-wall (N/m); default `k_n_n_m`.
    pub wall_k_n_n_m: Option<f64>,
    /// Linear shear stiffness, particle-wall (N/m); default `wall_k_n_n_m`.
    pub wall_k_s_n_m: Option<f64>,
    /// Normal damping ratio.
    pub normal_damping_ratio: Option<f64>,
    /// Shear damping ratio.
    pub shear_damping_ratio: Option<f64>,
    /// Coefficient of restitution; sets both damping ratios (exclusive with the ratios).
    pub restitution: Option<f64>,
    /// How a contact's mu_r comes from its particles: `mean`, `min` or `max`.
    #[serde(default = "default_mix")]
    pub mu_r_mix: String,
    /// Clamp the normal force at zero (no dashpot tension).
    #[serde(default = "yes")]
    pub no_tension: bool,
}

fn default_normal() -> String {
    NormalChoice::Hertz.name().into()
}
fn default_rolling() -> String {
    RollingChoice::None.name().into()
}
fn default_mix() -> String {
    "mean".into()
}
fn yes() -> bool {
    true
}

impl Default for ContactSpec {
    fn default() -> Self {
        Self {
            normal: default_normal(),
            tangential: None,
            rolling: default_rolling(),
            friction: 0.0,
            k_n_n_m: None,
            k_s_n_m: None,
            wall_k_n_n_m: None,
            wall_k_s_n_m: None,
            normal_damping_ratio: None,
            shear_damping_ratio: None,
            restitution: None,
            mu_r_mix: default_mix(),
            no_tension: true,
        }
    }
}

/// A wall as the interaction table needs it: its material index and its friction.
#[derive(Debug, Clone, Copy)]
pub struct WallContact {
    /// Index into the materials list.
    pub material: u16,
    /// Particle-wall friction.
    pub friction: f64,
}

impl ContactSpec {
    /// The dashpot of every contact. A restitution is met exactly for the normal law and the
    /// clamp setting in force (`Dashpot::ratio_for_restitution`).
    fn dashpot(&self) -> Result<Dashpot> {
        let spring = match self.normal_choice()? {
            NormalChoice::Linear => Spring::Linear,
            NormalChoice::Hertz => Spring::Hertz,
        };
        match (
            self.restitution,
            self.normal_damping_ratio,
            self.shear_damping_ratio,
        ) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                bail!("contact: give either `restitution` or the damping ratios, not both")
            }
            (Some(e), None, None) => {
                let b = Dashpot::ratio_for_restitution(e, spring, self.no_tension)
                    .context("contact.restitution")?;
                Ok(Dashpot::new(b, b)?)
            }
            (None, n, s) => Ok(Dashpot::new(n.unwrap_or(0.0), s.unwrap_or(0.0))
                .context("contact damping ratios")?),
        }
    }

    /// The normal law named by `contact.normal`.
    pub fn normal_choice(&self) -> Result<NormalChoice> {
        NormalChoice::parse(&self.normal).with_context(|| {
            format!(
                "contact.normal = \"{}\" is unknown (expected {})",
                self.normal,
                NormalChoice::names()
            )
        })
    }

    /// The tangential law named by `contact.tangential`, or the one that goes with `normal`.
    pub fn tangential_choice(&self, normal: NormalChoice) -> Result<TangentialChoice> {
        match &self.tangential {
            None => Ok(normal.default_tangential()),
            Some(t) => TangentialChoice::parse(t).with_context(|| {
                format!(
                    "contact.tangential = \"{t}\" is unknown (expected {})",
                    TangentialChoice::names()
                )
            }),
        }
    }

    /// The rolling law named by `contact.rolling`.
    pub fn rolling_choice(&self) -> Result<RollingChoice> {
        RollingChoice::parse(&self.rolling).with_context(|| {
            format!(
                "contact.rolling = \"{}\" is unknown (expected {})",
                self.rolling,
                RollingChoice::names()
            )
        })
    }

    fn model(
        &self,
        a: &Material,
        b: &Material,
        mu: f64,
        wall: bool,
        damping: Dashpot,
    ) -> Result<ContactModel> {
        if !(mu >= 0.0) || !mu.is_finite() {
            bail!("friction = {mu} is invalid (expected a coefficient >= 0)");
        }
        let normal_law = self.normal_choice()?;
        let hertz = normal_law == NormalChoice::Hertz;
        let (kn, ks) = if hertz {
            (None, None)
        } else {
            let kn = if wall {
                self.wall_k_n_n_m.or(self.k_n_n_m)
            } else {
                self.k_n_n_m
            };
            let kn =
                kn.with_context(|| "contact.k_n_n_m is required when contact.normal = \"linear\"")?;
            let ks = if wall {
                self.wall_k_s_n_m
                    .or(self.wall_k_n_n_m.map(|_| kn))
                    .or(self.k_s_n_m)
                    .unwrap_or(kn)
            } else {
                self.k_s_n_m.unwrap_or(kn)
            };
            (Some(kn), Some(ks))
        };
        let normal = match kn {
            None => NormalModel::Hertz(Hertz::between(a, b)),
            Some(k) => NormalModel::Linear(LinearSpring::new(k).context("contact.k_n_n_m")?),
        };
        let tangential = match self.tangential_choice(normal_law)? {
            TangentialChoice::Mindlin => TangentialModel::Mindlin(Mindlin::between(a, b, mu)?),
            TangentialChoice::Linear => {
                let ks = match ks {
                    Some(k) => k,
                    None => bail!("contact.tangential = \"linear\" needs contact.normal = \"linear\" (k_s from k_s_n_m)"),
                };
                TangentialModel::Linear(LinearShear::new(ks, mu).context("contact.k_s_n_m")?)
            }
        };
        let rolling = match self.rolling_choice()? {
            RollingChoice::None => RollingModel::None,
            RollingChoice::RrLinear => RollingModel::Spring(RollingSpring),
        };
        Ok(ContactModel {
            normal,
            damping,
            tangential,
            rolling,
            no_tension: self.no_tension,
        })
    }

    /// The interaction table for `materials` and `walls`.
    pub fn interactions(
        &self,
        materials: &[Material],
        walls: &[WallContact],
    ) -> Result<Interactions> {
        let n = materials.len();
        let damping = self.dashpot()?;
        let mut particle = Vec::with_capacity(n * n);
        for a in materials {
            for b in materials {
                particle.push(
                    self.model(a, b, self.friction, false, damping)
                        .context("contact")?,
                );
            }
        }
        let mut wall = Vec::with_capacity(walls.len() * n);
        for w in walls {
            for a in materials {
                wall.push(self.model(
                    a,
                    &materials[w.material as usize],
                    w.friction,
                    true,
                    damping,
                )?);
            }
        }
        let mu_r_mix = match self.mu_r_mix.as_str() {
            "mean" => MuRMix::Mean,
            "min" => MuRMix::Min,
            "max" => MuRMix::Max,
            other => bail!("contact.mu_r_mix = \"{other}\" is unknown (expected mean, min or max)"),
        };
        Ok(Interactions {
            materials: n,
            particle,
            wall,
            mu_r_mix,
        })
    }
}

/// Index of the material called `name`, or an error naming `what`.
pub fn material_index(specs: &[MaterialSpec], name: &str, what: &str) -> Result<u16> {
    specs
        .iter()
        .position(|m| m.name == name)
        .map(|i| i as u16)
        .with_context(|| {
            let names: Vec<&str> = specs.iter().map(|m| m.name.as_str()).collect();
            format!(
                "{what}: material `{name}` is not defined (defined: {})",
                names.join(", ")
            )
        })
}

/// A 3-vector from a TOML array, checked finite.
pub fn vec3(v: [f64; 3], what: &str) -> Result<crate::Vec3> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(crate::Vec3::new(v[0], v[1], v[2]))
    } else {
        bail!("{what} = {v:?} has a non-finite component")
    }
}
