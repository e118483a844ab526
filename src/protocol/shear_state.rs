//! The state of the shear stage: its constants ([`ShearSetup`]) and where its loop stands
//! ([`ShearLoop`], saved in the shear checkpoint). The stage (`shear.rs`), its cyclic
//! reversals (`cyclic.rs`) and its files (`shear_files.rs`) all read these.
use super::prepare::Stages;

/// Measurement spheres as (centre, radius) and their reference (sigma'_zz, p') (Pa).
type SavedSpheres = (Vec<([f64; 3], f64)>, Vec<(f64, f64)>);

/// Where the loop of the shear stage stands: everything that is not in the world, the device
/// or the engine, so that a checkpoint taken at the top of an iteration resumes exactly.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct ShearLoop {
    pub(super) h0: f64,
    pub(super) sigma_v0: f64,
    pub(super) x0: f64,
    pub(super) wall_x0: Vec<f64>,
    pub(super) t_start: f64,
    pub(super) cycle: u32,
    pub(super) phase: f64,
    /// The fraction of the present cycle done (cyclic shear), by the stress path.
    #[serde(default)]
    pub(super) cycle_progress: f64,
    pub(super) next_out: f64,
    pub(super) path: f64,
    pub(super) last_gamma: f64,
    pub(super) tau_peak: f64,
    pub(super) ub_sum: f64,
    pub(super) ub_n: usize,
    /// Output rows not judged by the unbalanced ratio (sigma'_v below its floor).
    pub(super) ub_unloaded: usize,
    pub(super) top_bottom: f64,
    pub(super) liquefied: Option<u32>,
    pub(super) n: u64,
    pub(super) next_snapshot: f64,
    pub(super) effects: Vec<Vec<f64>>,
    /// Byte lengths of shear.csv, rings.csv, ms.csv and ms_uniformity.csv.
    pub(super) lengths: [u64; 4],
    /// Measurement spheres (centre, radius) and their reference (sigma'_zz, p').
    pub(super) ms: Option<SavedSpheres>,
    pub(super) frames: Vec<(f64, String, String)>,
}

/// Constants of the shear stage a step of it needs.
pub(super) struct ShearSetup {
    pub(super) cyclic: bool,
    pub(super) csr: f64,
    pub(super) rate: f64,
    pub(super) d_mean: f64,
    pub(super) rho: f64,
    pub(super) max_steps: u64,
}

impl ShearSetup {
    pub(super) fn new(st: &Stages, h0: f64, dt: f64) -> Self {
        let sc = &st.sc;
        let sh = &sc.shear;
        let cyclic = sh.mode == "cyclic";
        Self {
            cyclic,
            csr: sh.csr.unwrap_or(0.0),
            rate: sh.velocity_m_s / h0,
            d_mean: 2.0 * st.grains.iter().map(|g| g.radius).sum::<f64>() / st.grains.len() as f64,
            rho: st.built.materials[st.built.particle_material as usize].density_kg_m3
                * sc.shear_density_scaling(),
            max_steps: (10.0 * sh.target_strain_pct / 100.0 * h0 / sh.velocity_m_s / dt) as u64
                * if cyclic {
                    (sh.max_cycles as u64 + 1) * 4
                } else {
                    1
                },
        }
    }
}
