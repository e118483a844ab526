//! Physical effects: small units that hook into the run, like LAMMPS fixes.
//!
//! Every effect, built in or a user's own, implements [`Effect`] and is listed in a
//! [`Catalogue`]. A catalogue entry is one of two kinds:
//! - a **runtime effect** (glue, rotation lock, compliance, drive friction, friction
//!   schedule, ring-to-ring friction, a user's effect): a scenario switches it on in its
//!   `[effects]` table (`[effects.vertical_compliance] stiffness_n_m = 1e7`);
//! - a **calibration knob** over scenario keys (cap friction, ring friction, rolling
//!   resistance, end rings, the contact dashpots): the physical parameter has one name, its
//!   scenario key (`device.cap_friction`), which a scenario sets itself; the catalogue entry
//!   is how diagnose probes it and calibrate fits it ([`EffectInfo::keys`]). Writing a knob
//!   in `[effects]` is an error that names its key.
//!
//! `sheardem effects` prints the catalogue.
//!
//! An effect can act at three places:
//! - [`Effect::configure`]: before the run is built, on the model's parameters (friction,
//!   rolling resistance, ring coupling);
//! - [`Effect::begin_stage`] and [`Effect::each_step`]: during the run, on particles and
//!   device bodies (glue spheres to a cap, change friction with strain);
//! - [`Effect::measure`]: on what the laboratory reads (device friction in the shear force).
//!
//! Each parameter has a unit, a default that leaves the model as it was, and a range.
mod catalogue;
mod knobs;
mod runtime;

pub use catalogue::builtin;

use crate::device::Device;
use crate::engine::{Neighbours, World};
use crate::error::{bail, Result};
use crate::measure::boundary::Channels;
use crate::scenario::shear::ShearScenario;
use std::collections::BTreeMap;

/// The stage a run is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Generation, radius expansion, settling.
    Prepare,
    /// Servo consolidation.
    Consolidate,
    /// Constant-volume shear.
    Shear,
}

/// What an effect sees and may change during a run.
pub struct RunCtx<'a> {
    /// Particles, walls, interactions.
    pub world: &'a mut World,
    /// The device's bodies and roles.
    pub device: &'a mut Device,
    /// Contact lists of the last step.
    pub neighbours: &'a Neighbours,
    /// Current stage.
    pub stage: Stage,
    /// Current shear strain (%), 0 before shear.
    pub gamma_pct: f64,
    /// Current cycle (cyclic shear), 0 otherwise.
    pub cycle: u32,
    /// Cyclic shear: the fraction of the present cycle done, by its stress path (the first
    /// cycle runs 0 -> +CSR -> -CSR, the others -CSR -> +CSR -> -CSR), never falling inside a
    /// cycle. `None` outside cyclic shear.
    pub cycle_progress: Option<f64>,
}

/// A physical effect.
pub trait Effect: Send {
    /// Catalogue name.
    fn name(&self) -> &str;
    /// Change the model's parameters before the run is built.
    fn configure(&self, _scenario: &mut ShearScenario) -> Result<()> {
        Ok(())
    }
    /// Called when a stage starts.
    fn begin_stage(&mut self, _ctx: &mut RunCtx) {}
    /// Called before every step of a stage.
    fn each_step(&mut self, _ctx: &mut RunCtx) {}
    /// Adjust what the laboratory would measure.
    fn measure(&self, _channels: &mut Channels, _world: &World, _device: &Device) {}
    /// State the effect keeps between steps beyond the world and the device (for exact
    /// checkpoints of the shear stage); empty for an effect that keeps none.
    fn state(&self) -> Vec<f64> {
        Vec::new()
    }
    /// Take back a state [`Effect::state`] returned.
    fn restore(&mut self, _state: &[f64]) {}
}

/// A parameter of an effect.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Param {
    /// Name in the scenario table.
    pub name: &'static str,
    /// Unit ("-" for none, "bool" for switches).
    pub unit: &'static str,
    /// Value that leaves the model unchanged; `None` means "the scenario's own value".
    pub default: Option<f64>,
    /// Allowed range.
    pub min: f64,
    /// Allowed range.
    pub max: f64,
    /// A value a diagnosis probes with.
    pub probe: f64,
}

/// What the catalogue says about an effect.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EffectInfo {
    /// Name.
    pub name: &'static str,
    /// Parameters.
    pub params: Vec<Param>,
    /// What it changes physically.
    pub physics: &'static str,
    /// Where it shows in the measurements.
    pub signature: &'static str,
    /// Whether it acts only during shear (a diagnosis can then share the consolidated state).
    pub shear_only: bool,
    /// For a calibration knob, the scenario keys it sets (empty for a runtime effect).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub keys: Vec<KnobKey>,
}

/// A scenario key a calibration knob sets.
#[derive(Debug, Clone, serde::Serialize)]
pub struct KnobKey {
    /// The dotted scenario key.
    pub key: &'static str,
    /// What it is set to.
    pub value: KnobValue,
}

/// The value a knob gives its key.
#[derive(Debug, Clone, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum KnobValue {
    /// The knob's parameter of this name.
    Param(&'static str),
    /// The knob's parameter of this name, rounded to a whole number (a count).
    Whole(&'static str),
    /// This TOML value, whatever the parameter.
    Fixed(&'static str),
    /// The key removed, whatever the parameter (a key the knob's own keys exclude).
    Remove,
}

impl EffectInfo {
    /// Whether the entry is a calibration knob over scenario keys.
    pub fn is_knob(&self) -> bool {
        !self.keys.is_empty()
    }

    /// The knob's scenario keys at `params`, as `--set` overrides (`device.cap_friction=0.4`);
    /// a parameter not given shows as `<name>`.
    pub fn overrides(&self, params: &BTreeMap<String, f64>) -> Vec<String> {
        self.keys
            .iter()
            .map(|k| match &k.value {
                KnobValue::Param(p) => match params.get(*p) {
                    Some(v) => format!("{}={v}", k.key),
                    None => format!("{}=<{p}>", k.key),
                },
                KnobValue::Whole(p) => match params.get(*p) {
                    Some(v) => format!("{}={}", k.key, v.round() as i64),
                    None => format!("{}=<{p}>", k.key),
                },
                KnobValue::Fixed(v) => format!("{}={v}", k.key),
                KnobValue::Remove => format!("{}=", k.key),
            })
            .collect()
    }

    /// The effect at `params` as `--set` overrides of a scenario, the way a scenario file
    /// holds it: a knob as its keys, a runtime effect as its `[effects]` table (a switch as
    /// `enabled = true`).
    pub fn scenario_overrides(&self, params: &BTreeMap<String, f64>) -> Vec<String> {
        if self.is_knob() {
            return self.overrides(params);
        }
        if params.is_empty() {
            return vec![format!("effects.{}.enabled=true", self.name)];
        }
        params
            .iter()
            .map(|(k, v)| format!("effects.{}.{k}={v:e}", self.name))
            .collect()
    }

    /// The knob's keys at `params` as a sentence for a scenario file
    /// (`device.cap_friction = 0.4`, `remove contact.restitution`).
    pub fn in_words(&self, params: &BTreeMap<String, f64>) -> String {
        let (removed, written): (Vec<String>, Vec<String>) = self
            .overrides(params)
            .into_iter()
            .partition(|o| o.ends_with('='));
        let mut words = Vec::new();
        if !removed.is_empty() {
            let keys: Vec<&str> = removed.iter().map(|o| o.trim_end_matches('=')).collect();
            words.push(format!("remove {}", keys.join(" and ")));
        }
        if !written.is_empty() {
            let keys: Vec<String> = written.iter().map(|o| o.replacen('=', " = ", 1)).collect();
            words.push(format!("write {}", keys.join(" and ")));
        }
        words.join(", ")
    }
}

/// Builds an effect from its parameter values.
pub type Maker = fn(&BTreeMap<String, f64>) -> Result<Box<dyn Effect>>;

/// The catalogue of effects: built-in and registered ones through the same door.
#[derive(Clone)]
pub struct Catalogue {
    entries: Vec<(EffectInfo, Maker)>,
}

impl Catalogue {
    /// An empty catalogue.
    pub fn empty() -> Self {
        Self {
            entries: Vec::new(),
        }
    }
    /// Register an effect.
    pub fn register(&mut self, info: EffectInfo, make: Maker) {
        self.entries.push((info, make));
    }
    /// Every entry's description.
    pub fn infos(&self) -> impl Iterator<Item = &EffectInfo> {
        self.entries.iter().map(|e| &e.0)
    }
    /// Description of `name`.
    pub fn info(&self, name: &str) -> Option<&EffectInfo> {
        self.infos().find(|i| i.name == name)
    }
    /// Build `name` from a scenario table, checking every key against the catalogue.
    pub fn make(&self, name: &str, table: &toml::Table) -> Result<Option<Box<dyn Effect>>> {
        let Some((info, make)) = self.entries.iter().find(|e| e.0.name == name) else {
            let names: Vec<&str> = self.infos().map(|i| i.name).collect();
            bail!(
                "effects.{name}: unknown effect (known: {})",
                names.join(", ")
            );
        };
        let mut values = BTreeMap::new();
        let mut enabled = true;
        for (k, v) in table {
            if k == "enabled" {
                enabled = v.as_bool().ok_or_else(|| {
                    crate::input_error!("effects.{name}.enabled must be true or false")
                })?;
                continue;
            }
            let Some(p) = info.params.iter().find(|p| p.name == k) else {
                let names: Vec<&str> = info.params.iter().map(|p| p.name).collect();
                bail!(
                    "effects.{name}.{k}: unknown parameter (expected: enabled, {})",
                    names.join(", ")
                );
            };
            let x = match v {
                toml::Value::Float(f) => *f,
                toml::Value::Integer(i) => *i as f64,
                toml::Value::Boolean(b) => f64::from(u8::from(*b)),
                _ => bail!("effects.{name}.{k} must be a number"),
            };
            if !(x >= p.min && x <= p.max) {
                bail!(
                    "effects.{name}.{k} = {x} is outside [{}, {}] {}",
                    p.min,
                    p.max,
                    p.unit
                );
            }
            values.insert(k.clone(), x);
        }
        if !enabled {
            return Ok(None);
        }
        for p in &info.params {
            if let Some(d) = p.default {
                values.entry(p.name.to_string()).or_insert(d);
            }
        }
        make(&values).map(Some)
    }

    /// Every effect switched on in a scenario.
    pub fn from_scenario(&self, effects: &toml::Table) -> Result<Vec<Box<dyn Effect>>> {
        let mut out = Vec::new();
        for (name, v) in effects {
            let table = match v {
                toml::Value::Table(t) => t.clone(),
                toml::Value::Boolean(true) => toml::Table::new(),
                toml::Value::Boolean(false) => continue,
                _ => bail!("effects.{name} must be a table ([effects.{name}]) or true/false"),
            };
            if let Some(info) = self.info(name).filter(|i| i.is_knob()) {
                let given: BTreeMap<String, f64> = table
                    .iter()
                    .filter_map(|(k, v)| {
                        let x = v.as_float().or_else(|| v.as_integer().map(|i| i as f64))?;
                        Some((k.clone(), x))
                    })
                    .collect();
                bail!(
                    "effects.{name} is not an effect but a scenario key: {} in the scenario (on the command line, --set {}); diagnose and calibrate still probe and fit it as `{name}`",
                    info.in_words(&given),
                    info.overrides(&given).join(" --set ")
                );
            }
            if let Some(e) = self.make(name, &table)? {
                out.push(e);
            }
        }
        Ok(out)
    }
}
