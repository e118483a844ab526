//! A whole simple shear test (seed 3.3, 4.3) as a user starts it: prepare
//! ([`super::prepare`]) -> consolidate ([`super::consolidate`]) -> shear ([`super::shear`]),
//! with its outputs, `summary.json` and checkpoints ([`super::checkpoint`]).
pub use super::consolidate::ConsolidatedSpecimen;
use super::progress::Progress;
use super::shear::{shear_stage, ShearSaver};
use super::shear_files::ShearFiles;
use super::shear_state::ShearLoop;
use crate::effects::{self, Effect};
use crate::error::{Context, Result};
use crate::output::write_atomic;
use crate::scenario::shear::ShearScenario;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct ShearSummary {
    /// Scenario title.
    pub title: String,
    /// `monotonic` or `cyclic` (`shear.mode`).
    pub shear_mode: String,
    /// Number of spheres.
    pub particles: usize,
    /// Void ratio at the end of consolidation.
    pub void_ratio_consolidated: f64,
    /// Target void ratio, if any.
    pub void_ratio_target: Option<f64>,
    /// Preparation friction used (after targeting).
    pub preparation_friction: f64,
    /// Preparation runs made.
    pub preparation_tries: usize,
    /// Height at the end of consolidation (m).
    pub height_m: f64,
    /// sigma'_v at the start of shear (kPa).
    pub sigma_v0_kpa: f64,
    /// Steps in all stages.
    pub steps: u64,
    /// Wall-clock seconds.
    pub wall_s: f64,
    /// Cycles to liquefaction (cyclic), null if none.
    pub cycles_to_liquefaction: Option<u32>,
    /// Why the shear stage ended.
    pub stopped_because: String,
    /// Shear strain reached (%).
    pub gamma_final_pct: f64,
    /// Peak |tau| over the output rows of shear.csv (kPa): the logged curve's peak.
    pub tau_peak_kpa: f64,
    /// Mean unbalanced-force ratio during shear, over the output rows where sigma'_v is at
    /// least [`quasi_static::UNBALANCED_STRESS_FLOOR`] of sigma'_v0 (NaN, null in JSON, when
    /// there is none: the specimen liquefied at once).
    pub unbalanced_ratio_mean: f64,
    /// Inertial number of the shear stage.
    pub inertial_number: f64,
    /// Largest top/bottom shear stress difference over |tau| on output rows past 0.1 % strain
    /// path where |tau| is above 20 % of its running peak.
    pub top_bottom_difference: f64,
    /// Warnings about the quasi-static criteria.
    pub warnings: Vec<String>,
    /// Mean coordination number at the end of consolidation.
    pub coordination_consolidated: f64,
    /// Effects switched on.
    pub effects: Vec<String>,
    /// Mass scaling of preparation and consolidation (`simulation.density_scaling`).
    pub density_scaling: f64,
    /// Mass scaling of the shear stage (`shear.density_scaling`, default the one above).
    pub shear_density_scaling: f64,
    /// Seed of the specimen.
    pub seed: u64,
    /// Neighbour-list builds in the kept preparation and the shear stage.
    pub neighbour_builds: u64,
    /// The step of the shear checkpoint this run resumed from, if it did.
    pub resumed_at_step: Option<u64>,
    /// Height of the generation volume: where the top cap started (m).
    pub start_height_m: f64,
    /// What the kept preparation's radius expansion went through.
    pub expansion: super::prepare::ExpansionStats,
    /// The build that made the run ([`crate::build_id::build_id`]).
    pub sheardem: String,
}

/// Everything a run needs.
pub struct ShearRun<'a> {
    /// The scenario (effects already configured by [`prepare_scenario`]).
    pub scenario: ShearScenario,
    /// Directory of the scenario file (TST tables are relative to it).
    pub scenario_dir: &'a Path,
    /// Output directory (prepared).
    pub out: &'a Path,
    /// Seed override.
    pub seed: Option<u64>,
    /// Progress printer.
    pub progress: Progress,
    /// Where the consolidated state is checkpointed, and the scenario's fingerprint.
    pub checkpoint: Option<(PathBuf, String)>,
    /// Start from the checkpoint when there is one.
    pub resume: bool,
}

/// Apply the effects' parameter changes to the scenario; returns the effects.
pub fn prepare_scenario(sc: &mut ShearScenario) -> Result<Vec<Box<dyn Effect>>> {
    prepare_scenario_with(sc, &effects::builtin())
}

/// [`prepare_scenario`] with another catalogue (the built-in one plus a user's effects).
pub fn prepare_scenario_with(
    sc: &mut ShearScenario,
    catalogue: &effects::Catalogue,
) -> Result<Vec<Box<dyn Effect>>> {
    let list = catalogue.from_scenario(&sc.effects)?;
    for e in &list {
        e.configure(sc)
            .with_context(|| format!("effects.{}", e.name()))?;
    }
    sc.validate()?;
    Ok(list)
}

pub use super::consolidate::consolidate;

/// Shear a copy of a consolidated specimen with `effects_list`, writing shear.csv, rings.csv
/// and summary.json into `out`.
pub fn shear(
    specimen: &ConsolidatedSpecimen,
    effects_list: Vec<Box<dyn Effect>>,
    out: &Path,
    progress: &mut Progress,
) -> Result<ShearSummary> {
    shear_with(specimen, effects_list, out, progress, None, None)
}

/// [`shear`] that can be stopped and started again (a cluster task's way): it checkpoints
/// to `out/checkpoints/shear.ckpt` every `simulation.checkpoint_interval_s`, and goes on
/// from a checkpoint an earlier attempt left there with the same `fingerprint` (what the run
/// is: its effects and their parameters). The result is the same as [`shear`]'s.
pub fn shear_resumable(
    specimen: &ConsolidatedSpecimen,
    effects_list: Vec<Box<dyn Effect>>,
    out: &Path,
    progress: &mut Progress,
    scenario_dir: &Path,
    fingerprint: &str,
) -> Result<ShearSummary> {
    let sc = &specimen.stages.sc;
    let path = out.join("checkpoints").join("shear.ckpt");
    let fp = format!(
        "{fingerprint}\nshear {:?}\nmeasurement {:?}",
        sc.shear, sc.measurement
    );
    if path.exists() {
        if let Ok((earlier, Some(ls))) =
            ConsolidatedSpecimen::load_any(sc.clone(), scenario_dir, &path, &fp)
        {
            if ShearFiles::can_reopen(out, &ls) {
                return shear_with(
                    &earlier,
                    effects_list,
                    out,
                    progress,
                    Some((path, fp)),
                    Some(ls),
                );
            }
        }
    }
    shear_with(
        specimen,
        effects_list,
        out,
        progress,
        Some((path, fp)),
        None,
    )
}

/// [`shear`], writing a checkpoint to `checkpoint` (path, fingerprint) every
/// `simulation.checkpoint_interval_s` of wall-clock time, and going on from `resume` when
/// the specimen came from such a checkpoint.
fn shear_with(
    specimen: &ConsolidatedSpecimen,
    effects_list: Vec<Box<dyn Effect>>,
    out: &Path,
    progress: &mut Progress,
    checkpoint: Option<(PathBuf, String)>,
    resume: Option<ShearLoop>,
) -> Result<ShearSummary> {
    let t0 = Instant::now();
    let st = &specimen.stages;
    let sc = &st.sc;
    let c = &sc.consolidation;
    let mut r = specimen.state.clone();
    let resumed_at_step = resume.as_ref().map(|_| r.world.steps);
    let saver = checkpoint.map(|(path, fingerprint)| ShearSaver {
        specimen,
        path,
        fingerprint,
        interval: std::time::Duration::from_secs_f64(sc.simulation.checkpoint_interval_s()),
    });
    let shear = shear_stage(
        st,
        &mut r,
        effects_list,
        progress,
        out,
        saver.as_ref(),
        resume,
    )?;
    if let Some(s) = &saver {
        // the run is whole: its shear checkpoint would only point at files moved into place
        let _ = std::fs::remove_file(&s.path);
    }
    progress.finish_line();
    let mut warnings = specimen.warnings.clone();
    warnings.extend(shear.warnings.iter().cloned());
    let summary = ShearSummary {
        title: sc.title.clone(),
        shear_mode: sc.shear.mode.clone(),
        particles: r.world.particles.len(),
        void_ratio_consolidated: specimen.state.void_ratio,
        void_ratio_target: c.target_void_ratio,
        preparation_friction: specimen.best_mu,
        preparation_tries: specimen.tries,
        height_m: shear.height_m,
        sigma_v0_kpa: shear.sigma_v0_kpa,
        steps: r.world.steps,
        wall_s: specimen.elapsed_s + t0.elapsed().as_secs_f64(),
        cycles_to_liquefaction: shear.cycles_to_liquefaction,
        stopped_because: shear.stopped_because.clone(),
        gamma_final_pct: shear.gamma_final_pct,
        tau_peak_kpa: shear.tau_peak_kpa,
        unbalanced_ratio_mean: shear.unbalanced_mean,
        inertial_number: shear.inertial_number,
        top_bottom_difference: shear.top_bottom,
        warnings,
        coordination_consolidated: specimen.coordination,
        effects: shear.effects.clone(),
        density_scaling: sc.simulation.density_scaling(),
        shear_density_scaling: sc.shear_density_scaling(),
        seed: specimen.seed,
        neighbour_builds: r.engine.neighbours.builds,
        resumed_at_step,
        start_height_m: st.start_height,
        expansion: specimen.state.expansion,
        sheardem: crate::build_id::build_id().to_string(),
    };
    write_atomic(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    Ok(summary)
}

/// Run the whole test and write its outputs.
pub fn run(run: ShearRun, effects_list: Vec<Box<dyn Effect>>) -> Result<ShearSummary> {
    let ShearRun {
        scenario,
        scenario_dir,
        out,
        seed,
        mut progress,
        checkpoint,
        resume,
    } = run;
    // the shear checkpoint also depends on the shear and measurement settings
    let shear_checkpoint = checkpoint.as_ref().map(|(p, fp)| {
        (
            p.with_file_name("shear.ckpt"),
            format!(
                "{fp}\nshear {:?}\nmeasurement {:?}",
                scenario.shear, scenario.measurement
            ),
        )
    });
    if let (true, Some((path, fp))) = (resume, &shear_checkpoint) {
        if path.exists() {
            match ConsolidatedSpecimen::load_any(scenario.clone(), scenario_dir, path, fp) {
                Ok((specimen, Some(ls))) if ShearFiles::can_reopen(out, &ls) => {
                    specimen.write_consolidation(out)?;
                    return shear_with(
                        &specimen,
                        effects_list,
                        out,
                        &mut progress,
                        shear_checkpoint,
                        Some(ls),
                    );
                }
                // another shear setting, a damaged file or outputs that went missing: shear
                // again from the consolidated specimen (the result is the same)
                _ => {}
            }
        }
    }
    let specimen = match &checkpoint {
        Some((path, fp)) if resume && path.exists() => {
            ConsolidatedSpecimen::load(scenario, scenario_dir, path, fp)?
        }
        _ => {
            let s = consolidate(scenario, scenario_dir, seed, &mut progress)?;
            if let Some((path, fp)) = &checkpoint {
                s.save(path, fp)?;
            }
            s
        }
    };
    specimen.write_consolidation(out)?;
    shear_with(
        &specimen,
        effects_list,
        out,
        &mut progress,
        shear_checkpoint,
        None,
    )
    .map_err(|e| match &checkpoint {
        Some((path, _)) if path.exists() => crate::input_error!(
            "{e:#}\n  the consolidated specimen is kept in {}: change the shear settings and \
             run again with --resume to shear it without preparing it again",
            path.display()
        ),
        _ => e,
    })
}
