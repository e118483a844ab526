//! A user's own effect, outside the catalogue, walked through the whole lab loop.
//!
//! `load_cell_crosstalk`: the vertical load cell picks up a share of the shear force (a
//! two-axis cell whose axes are coupled, or a cap that tilts as it is pushed), so the
//! laboratory reads sigma_v + c tau instead of sigma_v. It acts on the measurement chain
//! through [`Effect::measure`], like the catalogue's `device_friction`, and nothing in the
//! catalogue leaves its signature: a vertical stress that is too high exactly where the shear
//! stress is high, with the shear stress itself right.
//!
//! The loop: measurements are synthesised with the crosstalk hidden; diagnose with the
//! built-in catalogue finds that no catalogued effect explains them well; with the effect
//! registered (the same door as the built-in effects) diagnose ranks it first and calibrate
//! fits its coefficient.
//!
//! Run: cargo run --release --example load_cell_crosstalk -- scenarios/quick/shear_box/lab-box.toml out/crosstalk
use anyhow::Result;
use sheardem::device::Device;
use sheardem::effects::{self, Catalogue, Effect, EffectInfo, Param};
use sheardem::engine::World;
use sheardem::lab::calibrate::{self, Calibration};
use sheardem::lab::diagnose::{self, Diagnosis};
use sheardem::lab::measured::Measured;
use sheardem::lab::probe::Study;
use sheardem::lab::synth::{self, Logger};
use sheardem::measure::boundary::Channels;
use sheardem::protocol::progress::Progress;
use sheardem::scenario::shear::ShearScenario;
use sheardem::scenario::{self, Scenario};
use std::path::{Path, PathBuf};

/// The effect's catalogue name.
pub const NAME: &str = "load_cell_crosstalk";

/// The vertical reading picks up `coefficient` times the shear stress.
struct LoadCellCrosstalk {
    coefficient: f64,
}

impl Effect for LoadCellCrosstalk {
    fn name(&self) -> &str {
        NAME
    }
    fn measure(&self, c: &mut Channels, _world: &World, _device: &Device) {
        let extra = self.coefficient * c.tau_kpa;
        // r_u = 1 - sigma_v / sigma_v0 follows the reading
        if c.ru < 1.0 {
            let sigma0 = c.sigma_v_kpa / (1.0 - c.ru);
            c.ru -= extra / sigma0;
        }
        c.sigma_v_kpa += extra;
    }
}

/// The built-in catalogue plus `load_cell_crosstalk`.
pub fn catalogue() -> Catalogue {
    let mut c = effects::builtin();
    c.register(
        EffectInfo {
            name: NAME,
            params: vec![Param {
                name: "coefficient",
                unit: "-",
                default: Some(0.0),
                min: 0.0,
                max: 1.0,
                probe: 0.2,
            }],
            physics: "The vertical load cell reads sigma_v + c tau: a share of the shear force leaks into it.",
            signature: "sigma_v (and r_u) off in proportion to tau, tau itself unchanged.",
            shear_only: true,
            keys: Vec::new(),
        },
        |v| {
            Ok(Box::new(LoadCellCrosstalk {
                coefficient: v["coefficient"],
            }))
        },
    );
    c
}

/// What the loop found.
pub struct Walk {
    /// Diagnosis with the built-in catalogue only.
    pub builtin: Diagnosis,
    /// Diagnosis with the effect registered.
    pub extended: Diagnosis,
    /// Calibration of the effect, from the extended diagnosis' estimate.
    pub calibration: Calibration,
}

/// Walk the loop on `scenario`: measurements with the crosstalk at `truth` (packing seed of
/// the scenario + 1000, relative noise `noise`), then diagnose twice and calibrate, all under
/// `work`.
pub fn walk(scenario_path: &Path, work: &Path, truth: f64, noise: f64) -> Result<Walk> {
    let measured = synthesize(scenario_path, &work.join("lab.csv"), truth, noise)?;
    let study = Study::new(
        load(scenario_path, &[])?,
        &scenario_dir(scenario_path),
        measured,
        &work.join("study"),
        None,
        &mut Progress::silent(),
    )?;
    walk_study(study)
}

/// The loop's measurements: `scenario` with the crosstalk at `truth`, on the packing seed of
/// the scenario + 1000, logged at 200 points with relative noise `noise` into `lab` (and its
/// sidecar), read back.
pub fn synthesize(scenario_path: &Path, lab: &Path, truth: f64, noise: f64) -> Result<Measured> {
    let hidden = load(
        scenario_path,
        &[format!("effects.{NAME}.coefficient={truth}")],
    )?;
    let seed = hidden.seed + 1000;
    synth::synthesize(
        hidden,
        &scenario_dir(scenario_path),
        &catalogue(),
        Logger {
            seed,
            noise,
            points: 200,
            k: false,
            rings: false,
        },
        lab,
        Progress::silent(),
    )?;
    Ok(sheardem::lab::measured::read(lab)?)
}

/// The loop on a study of the scenario as it is against the measurements: diagnose with the
/// built-in catalogue, again with the effect registered (only its probes run: the study keeps
/// the runs it made), then calibrate it from the second diagnosis' estimate.
pub fn walk_study(mut study: Study) -> Result<Walk> {
    study.catalogue = effects::builtin();
    let builtin = diagnose::diagnose(&study)?;
    study.catalogue = catalogue();
    let extended = diagnose::diagnose(&study)?;
    let start = extended
        .ranking
        .iter()
        .find(|r| r.effect == NAME)
        .and_then(|r| r.estimate.get("coefficient").copied());
    let calibration = calibrate::calibrate(&study, NAME, start, 4, |_| {})?;
    Ok(Walk {
        builtin,
        extended,
        calibration,
    })
}

fn load(scenario_path: &Path, set: &[String]) -> Result<ShearScenario> {
    match scenario::load(scenario_path, set)? {
        Scenario::Shear(s) => Ok(*s),
        _ => anyhow::bail!("{} is not a simple_shear scenario", scenario_path.display()),
    }
}

fn scenario_dir(scenario_path: &Path) -> PathBuf {
    scenario_path
        .parent()
        .unwrap_or(Path::new("."))
        .to_path_buf()
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = PathBuf::from(
        args.first()
            .map_or("scenarios/quick/shear_box/lab-box.toml", String::as_str),
    );
    let work = PathBuf::from(args.get(1).map_or("out/crosstalk", String::as_str));
    sheardem::output::prepare_dir(&work, true)?;
    let truth: f64 = args.get(2).map_or(Ok(0.8), |a| a.parse())?;
    let w = walk(&path, &work, truth, 0.015)?;
    let show = |title: &str, d: &Diagnosis| {
        println!(
            "{title}: baseline error {:.4}; {}",
            d.baseline_error, d.verdict
        );
        for r in d.ranking.iter().take(4) {
            println!("  {:<26} explains {:>3.0} %", r.effect, 100.0 * r.explained);
        }
    };
    show("built-in catalogue", &w.builtin);
    show("with load_cell_crosstalk", &w.extended);
    let c = &w.calibration;
    println!(
        "calibrated coefficient {:.3} (hidden {truth}): error {:.4} -> {:.4}; runs in {}",
        c.params["coefficient"],
        c.error_before,
        c.error_after,
        work.display()
    );
    Ok(())
}
