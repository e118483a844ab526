//! `[simulation]`, the numerics of a run, one section for both kinds: the timestep and its
//! check against the critical one, the Verlet skin, the broad phase, gravity and the runaway
//! guard, validated here once. A few keys belong to one kind and are refused in the other.
use super::common::vec3;
use crate::engine::{timestep, BroadPhaseKind, Guard};
use crate::error::{bail, Result};
use crate::Vec3;
use serde::Deserialize;

/// Which kind of scenario a `[simulation]` section is read for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A free-form verification problem.
    Free,
    /// A simple shear test.
    Shear,
}

impl Kind {
    /// The kind's name in a scenario file (`kind = "..."`).
    pub fn name(self) -> &'static str {
        match self {
            Kind::Free => "free",
            Kind::Shear => "simple_shear",
        }
    }
}

/// `[simulation]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Timestep (s).
    pub dt_s: f64,
    /// Largest allowed fraction of the critical timestep.
    #[serde(default = "safety")]
    pub dt_safety: f64,
    /// Verlet skin (m); default a twentieth of the mean radius ([`SimulationSpec::skin`]).
    pub skin_m: Option<f64>,
    /// `parry` or `cells`.
    #[serde(default = "broadphase")]
    pub broadphase: String,
    /// Gravity (m/s^2); default none in a free-form problem, Earth's in a shear test
    /// ([`SimulationSpec::gravity`]).
    pub gravity_m_s2: Option<[f64; 3]>,
    /// Runaway guard: largest overlap as a fraction of the smaller radius.
    #[serde(default = "guard_overlap")]
    pub max_overlap_fraction: f64,
    /// Runaway guard: largest particle speed (m/s).
    #[serde(default = "guard_speed")]
    pub max_speed_m_s: f64,
    /// Shear test: mass scaling for all stages (default 1, none).
    pub density_scaling: Option<f64>,
    /// Shear test: wall-clock seconds between checkpoints of the shear stage (default 300).
    pub checkpoint_interval_s: Option<f64>,
    /// Free-form problem: simulated duration (s), required.
    pub end_time_s: Option<f64>,
    /// Free-form problem: interval between output rows (s), required.
    pub output_interval_s: Option<f64>,
    /// Free-form problem: PFC local damping coefficient (default 0; a shear test sets it
    /// per stage, `preparation.local_damping` and the others).
    pub local_damping: Option<f64>,
}

fn safety() -> f64 {
    timestep::DEFAULT_SAFETY
}
fn broadphase() -> String {
    "parry".into()
}

/// Earth's gravity, a shear test's default.
const EARTH: [f64; 3] = [0.0, 0.0, -9.81];

impl SimulationSpec {
    /// Check every key once for a scenario of `kind`; the first culprit is named.
    pub fn validate(&self, kind: Kind) -> Result<()> {
        positive_seconds("dt_s", self.dt_s)?;
        if !(self.dt_safety > 0.0 && self.dt_safety <= 1.0) {
            bail!(
                "simulation.dt_safety = {} must be in (0, 1]",
                self.dt_safety
            );
        }
        if let Some(s) = self.skin_m {
            if !(s > 0.0) || !s.is_finite() {
                bail!("simulation.skin_m = {s} must be a positive length");
            }
        }
        if BroadPhaseKind::parse(&self.broadphase).is_none() {
            bail!(
                "simulation.broadphase = \"{}\" is unknown (expected \"parry\" or \"cells\")",
                self.broadphase
            );
        }
        if let Some(g) = self.gravity_m_s2 {
            vec3(g, "simulation.gravity_m_s2")?;
        }
        self.guard()?;
        // the keys of one kind, with the kind they belong to
        let kinds_own = [
            ("density_scaling", self.density_scaling, Kind::Shear),
            (
                "checkpoint_interval_s",
                self.checkpoint_interval_s,
                Kind::Shear,
            ),
            ("end_time_s", self.end_time_s, Kind::Free),
            ("output_interval_s", self.output_interval_s, Kind::Free),
            ("local_damping", self.local_damping, Kind::Free),
        ];
        if let Some((k, _, owner)) = kinds_own
            .iter()
            .find(|(_, v, owner)| v.is_some() && *owner != kind)
        {
            bail!(
                "simulation.{k} belongs to a kind = \"{}\" scenario, not to kind = \"{}\"{}",
                owner.name(),
                kind.name(),
                if *k == "local_damping" {
                    " (a shear test sets it in preparation.local_damping, for preparation and consolidation)"
                } else {
                    ""
                }
            );
        }
        if kind == Kind::Free {
            for (k, v) in [
                ("end_time_s", self.end_time_s),
                ("output_interval_s", self.output_interval_s),
            ] {
                match v {
                    Some(v) => positive_seconds(k, v)?,
                    None => bail!("simulation.{k} is required for kind = \"free\""),
                }
            }
        }
        if let Some(d) = self.density_scaling {
            density_scaling("simulation.density_scaling", d)?;
        }
        if let Some(c) = self.checkpoint_interval_s {
            positive_seconds("checkpoint_interval_s", c)?;
        }
        if let Some(a) = self.local_damping {
            if !(0.0..1.0).contains(&a) {
                bail!("simulation.local_damping = {a} must be in [0, 1)");
            }
        }
        Ok(())
    }

    /// The timestep against the critical one of the model as built: the one place a
    /// timestep is checked.
    pub fn check_timestep(&self, critical: f64) -> Result<()> {
        self.check_stage_timestep("simulation.dt_s", self.dt_s, critical)
    }

    /// A stage's own timestep `dt`, read from `key` (`shear.dt_s`), against the critical one,
    /// with the same safety fraction as [`SimulationSpec::check_timestep`].
    pub fn check_stage_timestep(&self, key: &str, dt: f64, critical: f64) -> Result<()> {
        let safety = self.dt_safety;
        if dt > safety * critical {
            bail!(
                "{key} = {dt:.4e} s exceeds the stable limit {:.4e} s ({safety} x the critical timestep \
                 {critical:.4e} s); lower {key} or, knowingly, raise simulation.dt_safety",
                safety * critical
            );
        }
        Ok(())
    }

    /// The Verlet skin: the scenario's, or a twentieth of the mean radius (polydisperse
    /// gravel needs the mean, not the smallest). The skin never changes a result (a slot
    /// apart adds nothing to any sum), only the time. Measured on the quick twins (2 threads,
    /// whole runs, same bytes written): a quarter of the mean radius 85.7 s and 61.1 s
    /// (gravel mono 100 kPa), a twentieth 76.3 s and 58.6 s.
    pub fn skin(&self, radii: impl Iterator<Item = f64>) -> f64 {
        let (sum, n) = radii.fold((0.0, 0usize), |(s, n), r| (s + r, n + 1));
        self.skin_m
            .unwrap_or(if n > 0 { 0.05 * (sum / n as f64) } else { 1e-3 })
    }

    /// Gravity (m/s^2): the scenario's, or none in a free-form problem and Earth's in a
    /// shear test.
    pub fn gravity(&self, kind: Kind) -> Vec3 {
        let g = self.gravity_m_s2.unwrap_or(match kind {
            Kind::Free => [0.0; 3],
            Kind::Shear => EARTH,
        });
        Vec3::new(g[0], g[1], g[2])
    }

    /// The runaway guard.
    pub fn guard(&self) -> Result<Guard> {
        guard(self.max_overlap_fraction, self.max_speed_m_s)
    }

    /// The broad phase (checked by [`SimulationSpec::validate`]).
    pub fn broadphase_kind(&self) -> BroadPhaseKind {
        BroadPhaseKind::parse(&self.broadphase).unwrap_or(BroadPhaseKind::Parry)
    }

    /// A shear test's mass scaling (1 = none).
    pub fn density_scaling(&self) -> f64 {
        self.density_scaling.unwrap_or(1.0)
    }

    /// A shear test's wall-clock seconds between checkpoints.
    pub fn checkpoint_interval_s(&self) -> f64 {
        self.checkpoint_interval_s.unwrap_or(300.0)
    }
}

/// A mass scaling read from `key`: a finite factor of at least 1 (1 = the real masses).
pub(crate) fn density_scaling(key: &str, d: f64) -> Result<()> {
    if !(d >= 1.0) || !d.is_finite() {
        bail!("{key} = {d} must be >= 1");
    }
    Ok(())
}

/// Default of `simulation.max_overlap_fraction`.
fn guard_overlap() -> f64 {
    crate::engine::Guard::default().max_overlap_fraction
}
/// Default of `simulation.max_speed_m_s`.
fn guard_speed() -> f64 {
    crate::engine::Guard::default().max_speed_m_s
}

/// The runaway guard of `simulation.max_overlap_fraction` and `simulation.max_speed_m_s`.
fn guard(max_overlap_fraction: f64, max_speed_m_s: f64) -> Result<crate::engine::Guard> {
    if !(max_overlap_fraction > 0.0 && max_overlap_fraction <= 1.0) {
        bail!("simulation.max_overlap_fraction = {max_overlap_fraction} must be in (0, 1]");
    }
    if !(max_speed_m_s > 0.0) {
        bail!("simulation.max_speed_m_s = {max_speed_m_s} must be a positive speed (m/s)");
    }
    Ok(crate::engine::Guard {
        max_overlap_fraction,
        max_speed_m_s,
    })
}

fn positive_seconds(key: &str, v: f64) -> Result<()> {
    if !(v > 0.0) || !v.is_finite() {
        bail!("simulation.{key} = {v} must be a positive number of seconds");
    }
    Ok(())
}
