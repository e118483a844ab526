//! The simple-shear scenario kind (`kind = "simple_shear"`): specimen, device, protocol.
use super::common::{material_index, ContactSpec, MaterialSpec, WallContact};
use super::simulation::SimulationSpec;
use crate::device::shear_box::ShearBoxSpec;
use crate::device::stacked_ring::{PartMaterials, StackedRingSpec};
use crate::device::Device;
use crate::engine::BroadPhaseKind;
use crate::error::{bail, Context, Result};
use crate::specimen::SpecimenSpec;
use contact::Material;
use serde::Deserialize;

/// A simple-shear scenario file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShearScenario {
    /// Always `simple_shear`.
    pub kind: String,
    /// Free text.
    #[serde(default)]
    pub title: String,
    /// Seed of the specimen's random placement (`--seed` overrides).
    #[serde(default = "one")]
    pub seed: u64,
    /// Numerics.
    pub simulation: SimulationSpec,
    /// Materials.
    pub materials: Vec<MaterialSpec>,
    /// Specimen.
    pub specimen: SpecimenSpec,
    /// Device.
    pub device: DeviceSpec,
    /// Contact law and working friction (shear stage).
    #[serde(default)]
    pub contact: ContactSpec,
    /// Preparation stage.
    #[serde(default)]
    pub preparation: PreparationSpec,
    /// Consolidation stage.
    pub consolidation: ConsolidationSpec,
    /// Shear stage.
    pub shear: ShearSpec,
    /// Measurement spheres inside the specimen.
    #[serde(default)]
    pub measurement: MeasurementSpec,
    /// Physical effects by name (see `sheardem effects`).
    #[serde(default)]
    pub effects: toml::Table,
}

fn one() -> u64 {
    1
}
fn unit() -> f64 {
    1.0
}

/// `[device]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeviceSpec {
    /// `stacked_ring` or `shear_box`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Material of the caps.
    pub cap_material: String,
    /// Material of the rings or box walls.
    pub ring_material: String,
    /// Particle-cap friction.
    #[serde(default)]
    pub cap_friction: f64,
    /// Particle-ring friction (rings are frictionless in the seed).
    #[serde(default)]
    pub ring_friction: f64,
    /// Geometry of the stacked-ring device.
    pub stacked_ring: Option<StackedRingSpec>,
    /// Geometry of the shear box.
    pub shear_box: Option<ShearBoxSpec>,
}

/// The range of `device.cap_friction`, and of the cap-friction effect's `mu` that sets it.
pub const CAP_FRICTION_RANGE: (f64, f64) = (0.0, 2.0);
/// The range of `device.ring_friction`, and of the ring-friction effect's `mu` that sets it.
pub const RING_FRICTION_RANGE: (f64, f64) = (0.0, 1.0);

/// `[preparation]` (seed protocol steps 1-3).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PreparationSpec {
    /// Radius at generation as a fraction of the final radius.
    #[serde(default = "frac")]
    pub initial_radius_fraction: f64,
    /// Void ratio of the generation volume; sets the top cap's starting height (default:
    /// the whole device height).
    pub initial_void_ratio: Option<f64>,
    /// Radius expansion steps.
    #[serde(default = "six")]
    pub expansion_stages: usize,
    /// Steps of cycling after each expansion.
    #[serde(default = "cycles")]
    pub cycles_per_stage: u64,
    /// Friction during settling and consolidation (tuned by void-ratio targeting).
    #[serde(default = "prep_mu")]
    pub friction: f64,
    /// A uniform mu_r for every grain while settling and consolidating, each grain's own from
    /// the final hold of consolidation on. Unset (the seed, section 4.2): every grain carries
    /// its own mu_r (`specimen.mu_r` or the shape distribution) from settling on.
    #[serde(default)]
    pub mu_r: Option<f64>,
    /// Steps of settling with gravity and the preparation friction.
    #[serde(default = "settle")]
    pub settle_steps: u64,
    /// PFC local damping alpha during preparation and consolidation (seed: <= 0.1).
    #[serde(default = "damp")]
    pub local_damping: f64,
    /// The radius expansion grows the radii only while every grain is slower than this
    /// (m/s); otherwise it cycles at the present radii until the packing calms.
    #[serde(default = "expansion_speed")]
    pub expansion_max_speed_m_s: f64,
    /// Whether the caps and rings (or box walls) keep their friction while the radii grow.
    /// `false` (the seed, sections 3.2 and 4.2): every contact is frictionless then.
    #[serde(default)]
    pub expansion_part_friction: bool,
}

fn frac() -> f64 {
    0.6
}
fn six() -> usize {
    6
}
fn cycles() -> u64 {
    1500
}
fn prep_mu() -> f64 {
    0.1
}
fn settle() -> u64 {
    3000
}
fn damp() -> f64 {
    0.1
}
/// Default of `preparation.expansion_max_speed_m_s`: a tenth of the runaway guard's speed
/// limit. A 9.525 mm steel sphere striking another at 5 m/s overlaps it by 0.8 % of its
/// radius (Hertz); a 3.7 mm gravel grain striking the seed's soft cap (1e5 N/m) by 7 %.
fn expansion_speed() -> f64 {
    5.0
}

impl Default for PreparationSpec {
    fn default() -> Self {
        Self {
            initial_radius_fraction: frac(),
            initial_void_ratio: None,
            expansion_stages: six(),
            cycles_per_stage: cycles(),
            friction: prep_mu(),
            mu_r: None,
            settle_steps: settle(),
            local_damping: damp(),
            expansion_max_speed_m_s: expansion_speed(),
            expansion_part_friction: false,
        }
    }
}

/// `[consolidation]` (seed protocol step 4).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConsolidationSpec {
    /// Target vertical effective stress (kPa).
    pub sigma_v_kpa: f64,
    /// Number of equal stress increments to the target.
    #[serde(default = "four")]
    pub increments: usize,
    /// `pfc` or `pid`.
    #[serde(default = "pfc")]
    pub servo: String,
    /// PFC relaxation factor alpha (or PID Kp).
    #[serde(default = "alpha")]
    pub servo_gain: f64,
    /// PID integral gain.
    #[serde(default)]
    pub servo_ki: f64,
    /// PID derivative gain.
    #[serde(default)]
    pub servo_kd: f64,
    /// PID time scale (s).
    #[serde(default = "pid_t")]
    pub servo_time_s: f64,
    /// Whether the servo's scale counts the cap contacts' dashpots (k + c/dt) or their
    /// springs only (k, PFC's scale, the default; see [`crate::device::servo`]).
    #[serde(default)]
    pub servo_dashpots: bool,
    /// Largest cap speed (m/s).
    #[serde(default = "vmax")]
    pub max_speed_m_s: f64,
    /// Relative stress tolerance for an increment to count as reached.
    #[serde(default = "tol")]
    pub tolerance: f64,
    /// Window (steps) over which the mean stress must be within tolerance.
    #[serde(default = "hold")]
    pub hold_steps: u64,
    /// Step limit per increment.
    #[serde(default = "maxsteps")]
    pub max_steps_per_increment: u64,
    /// Target void ratio after consolidation (optional).
    pub target_void_ratio: Option<f64>,
    /// Accepted distance from the target void ratio.
    #[serde(default = "etol")]
    pub void_ratio_tolerance: f64,
    /// Preparation runs allowed to hit the target void ratio.
    #[serde(default = "tries")]
    pub max_tries: usize,
    /// Rows written to consolidation.csv per increment (about).
    #[serde(default = "rows")]
    pub output_rows: u64,
}

fn four() -> usize {
    4
}
fn pfc() -> String {
    "pfc".into()
}
fn alpha() -> f64 {
    0.5
}
fn pid_t() -> f64 {
    1e-4
}
fn vmax() -> f64 {
    0.05
}
fn tol() -> f64 {
    0.01
}
fn hold() -> u64 {
    500
}
fn maxsteps() -> u64 {
    100_000
}
fn etol() -> f64 {
    0.002
}
fn tries() -> usize {
    4
}
fn rows() -> u64 {
    20
}

/// `[shear]` (seed protocol step 5).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShearSpec {
    /// `monotonic` (strain controlled) or `cyclic` (stress controlled).
    pub mode: String,
    /// Bottom-cap speed (m/s): the monotonic rate, and the cyclic servo's speed limit.
    #[serde(default = "vshear")]
    pub velocity_m_s: f64,
    /// Stop at this shear strain (%).
    #[serde(default = "ten")]
    pub target_strain_pct: f64,
    /// Cyclic stress ratio tau / sigma'_v0.
    pub csr: Option<f64>,
    /// Stop after this many cycles.
    #[serde(default = "ten_cycles")]
    pub max_cycles: u32,
    /// Liquefaction: single-amplitude strain (%).
    #[serde(default = "liq")]
    pub liquefaction_strain_pct: f64,
    /// Whether reaching the liquefaction strain ends a cyclic test (default true); false goes
    /// on to `max_cycles` (cyclic mobility of a dense specimen, seed 4.4.3), stopping only at
    /// `target_strain_pct`.
    #[serde(default = "yes")]
    pub stop_at_liquefaction: bool,
    /// Strain between output rows (%).
    #[serde(default = "dg")]
    pub output_interval_strain_pct: f64,
    /// Steps at the working friction before shearing starts.
    #[serde(default = "warm")]
    pub warm_steps: u64,
    /// PFC gain alpha of the bottom cap's stress servo in cyclic shear (the shear response is
    /// softer than the contacts' normal stiffness the gain is scaled by, hence a small value).
    #[serde(default = "cyclic_gain")]
    pub servo_gain: f64,
    /// Whether that servo's scale counts the cap contacts' dashpots, as
    /// `consolidation.servo_dashpots` (default false, PFC's scale).
    #[serde(default)]
    pub servo_dashpots: bool,
    /// Strain path between ParaView snapshots in `vtk/` (%); 0 = none.
    #[serde(default = "snap")]
    pub snapshot_interval_strain_pct: f64,
    /// Timestep of the shear stage (s); default `simulation.dt_s`. Checked against the
    /// critical timestep like `simulation.dt_s`; the consolidated specimen is the same either
    /// way, so runs that differ only by it shear one specimen.
    pub dt_s: Option<f64>,
    /// Mass scaling of the shear stage (>= 1); default `simulation.density_scaling`. The
    /// grains' masses and moments of inertia are this many times their real ones in shear,
    /// their weights true; the critical timestep grows by its square root. The consolidated
    /// specimen is the same either way ([`ShearScenario::shear_density_scaling`]).
    pub density_scaling: Option<f64>,
}

/// `[measurement]`: the measurement spheres MS1-MS13 (layout in
/// [`crate::measure::regions::layout`]), sampled on every shear output row into `ms.csv`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementSpec {
    /// Write `ms.csv` and `ms_uniformity.csv`.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Diameter of MS1, the central sphere, in D50 (the seed's 8).
    #[serde(default = "eight")]
    pub ms1_diameter_d50: f64,
    /// Diameter of MS2-MS13 in D50.
    #[serde(default = "four_f")]
    pub ms_diameter_d50: f64,
    /// Least gap between a measurement sphere and the rings or caps, in D50.
    #[serde(default = "unit")]
    pub clearance_d50: f64,
    /// Radius of the MS2-MS5 circle as a fraction of the MS6-MS13 circle's.
    #[serde(default = "half")]
    pub inner_circle_fraction: f64,
}

impl Default for MeasurementSpec {
    fn default() -> Self {
        let l = crate::measure::regions::Layout::default();
        Self {
            enabled: true,
            ms1_diameter_d50: l.ms1_diameter_d50,
            ms_diameter_d50: l.ms_diameter_d50,
            clearance_d50: l.clearance_d50,
            inner_circle_fraction: l.inner_circle_fraction,
        }
    }
}

impl MeasurementSpec {
    /// The layout it describes.
    pub fn layout(&self) -> crate::measure::regions::Layout {
        crate::measure::regions::Layout {
            ms1_diameter_d50: self.ms1_diameter_d50,
            ms_diameter_d50: self.ms_diameter_d50,
            clearance_d50: self.clearance_d50,
            inner_circle_fraction: self.inner_circle_fraction,
        }
    }
}

fn yes() -> bool {
    true
}
fn eight() -> f64 {
    8.0
}
fn four_f() -> f64 {
    4.0
}
fn half() -> f64 {
    0.5
}

fn cyclic_gain() -> f64 {
    0.05
}
fn snap() -> f64 {
    1.0
}

fn vshear() -> f64 {
    4.8e-3
}
fn ten() -> f64 {
    10.0
}
fn ten_cycles() -> u32 {
    10
}
fn liq() -> f64 {
    3.75
}
fn dg() -> f64 {
    0.02
}
fn warm() -> u64 {
    1000
}

/// Materials, device and interaction table built from a scenario.
#[derive(Clone)]
pub struct Built {
    /// Materials in scenario order.
    pub materials: Vec<Material>,
    /// Particle material index.
    pub particle_material: u16,
    /// The device.
    pub device: Device,
    /// Broad phase.
    pub broadphase: BroadPhaseKind,
}

impl ShearScenario {
    /// What a consolidated specimen depends on, as text: every section but `[shear]`,
    /// `[measurement]`, the title and the runaway guard. A checkpoint written under one
    /// fingerprint serves every scenario with the same one, so the shear settings can change
    /// between a run and its `--resume`.
    pub fn consolidation_fingerprint(&self, seed: u64) -> String {
        let mut sim = self.simulation.clone();
        sim.max_overlap_fraction = 0.0;
        sim.max_speed_m_s = 0.0;
        sim.checkpoint_interval_s = None;
        format!(
            "seed {seed}\n{sim:?}\n{:?}\n{:?}\n{:?}\n{:?}\n{:?}\n{:?}\n{:?}",
            self.materials,
            self.specimen,
            self.device,
            self.contact,
            self.preparation,
            self.consolidation,
            self.effects
        )
    }

    /// The runaway guard of `[simulation]`.
    pub fn guard(&self) -> Result<crate::engine::Guard> {
        self.simulation.guard()
    }

    /// Materials, device and broad phase.
    pub fn build_device(&self) -> Result<Built> {
        let materials = self
            .materials
            .iter()
            .map(|m| m.material())
            .collect::<Result<Vec<_>>>()?;
        let particle_material =
            material_index(&self.materials, &self.specimen.material, "specimen")?;
        let cap = material_index(
            &self.materials,
            &self.device.cap_material,
            "device.cap_material",
        )?;
        let ring = material_index(
            &self.materials,
            &self.device.ring_material,
            "device.ring_material",
        )?;
        let device = match self.device.kind.as_str() {
            "stacked_ring" => {
                let g = self.device.stacked_ring.as_ref().context(
                    "[device.stacked_ring] is required for device.type = \"stacked_ring\"",
                )?;
                g.validate()?;
                g.build(PartMaterials { cap, ring })
            }
            "shear_box" => {
                let g =
                    self.device.shear_box.as_ref().context(
                        "[device.shear_box] is required for device.type = \"shear_box\"",
                    )?;
                g.validate()?;
                g.build(cap, ring)
            }
            other => {
                bail!("device.type = \"{other}\" is unknown (expected stacked_ring or shear_box)")
            }
        };
        Ok(Built {
            materials,
            particle_material,
            device,
            broadphase: self.simulation.broadphase_kind(),
        })
    }

    /// Friction of every wall in wall order: caps get `cap`, rings `ring`.
    pub fn wall_contacts(&self, device: &Device, cap: f64, ring: f64) -> Vec<WallContact> {
        let is_cap = device.cap_walls();
        device
            .walls
            .walls
            .iter()
            .enumerate()
            .map(|(k, w)| WallContact {
                material: w.material,
                friction: if is_cap[k] { cap } else { ring },
            })
            .collect()
    }
}
