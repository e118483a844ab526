//! `sheardem run` and `sheardem prepare`: one scenario, its outputs and its summary.
use crate::*;
use anyhow::{bail, Result};
use sheardem::scenario::{self, Scenario};
use std::path::{Path, PathBuf};

pub(crate) fn run(args: RunArgs) -> Result<()> {
    let RunArgs {
        model: Model {
            scenario: path,
            set,
        },
        place:
            Place {
                out,
                seed,
                threads: _,
                force,
            },
        resume,
        voice: Voice { json, quiet },
    } = args;
    let sc = scenario::load(&path, &set)?;
    let dir = out.unwrap_or_else(|| default_out(&path));
    match sc {
        Scenario::Shear(mut s) => {
            let effects = sheardem::protocol::shear_test::prepare_scenario(&mut s)?;
            if resume {
                if !dir.is_dir() {
                    bail!(
                        "--resume: {} does not exist; run without --resume first",
                        dir.display()
                    );
                }
            } else {
                sheardem::output::prepare_dir(&dir, force)?;
            }
            let fingerprint = s.consolidation_fingerprint(seed.unwrap_or(s.seed));
            let scenario_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
            let run = sheardem::protocol::shear_test::ShearRun {
                scenario: *s,
                scenario_dir: &scenario_dir,
                out: &dir,
                seed,
                progress: sheardem::protocol::progress::Progress::new(quiet || json),
                checkpoint: Some((
                    dir.join("checkpoints").join("consolidated.ckpt"),
                    fingerprint,
                )),
                resume,
            };
            let summary = sheardem::protocol::shear_test::run(run, effects)?;
            if json {
                println!("{}", serde_json::to_string(&summary)?);
            } else {
                print_shear_summary(&path, &dir, &summary);
            }
        }
        Scenario::Free(s) => {
            if resume {
                bail!("--resume: free-form scenarios are short and write no checkpoints; run them again");
            }
            let problem = s.build()?;
            sheardem::output::prepare_dir(&dir, force)?;
            let summary = sheardem::protocol::free::run(problem, &dir)?;
            if json {
                println!("{}", serde_json::to_string(&summary)?);
            } else {
                println!(
                    "{}: {} spheres, {} steps in {:.2} s; energy {:.6e} J -> {:.6e} J; outputs in {}",
                    path.display(),
                    summary.particles,
                    summary.steps,
                    summary.wall_s,
                    summary.energy_initial_j,
                    summary.energy_final_j,
                    dir.display()
                );
            }
        }
    }
    Ok(())
}

pub(crate) fn prepare(args: PrepareArgs) -> Result<()> {
    let PrepareArgs {
        model: Model {
            scenario: path,
            set,
        },
        place:
            Place {
                out,
                seed,
                threads: _,
                force,
            },
        voice: Voice { json, quiet },
    } = args;
    let Scenario::Shear(mut s) = scenario::load(&path, &set)? else {
        bail!("{}: prepare needs a simple_shear scenario", path.display());
    };
    sheardem::protocol::shear_test::prepare_scenario(&mut s)?;
    let dir = out.unwrap_or_else(|| default_out(&path));
    sheardem::output::prepare_dir(&dir, force)?;
    let seed = seed.unwrap_or(s.seed);
    let fingerprint = s.consolidation_fingerprint(seed);
    let scenario_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut progress = sheardem::protocol::progress::Progress::new(quiet || json);
    let specimen =
        sheardem::protocol::consolidate::consolidate(*s, &scenario_dir, Some(seed), &mut progress)?;
    specimen.save(
        &dir.join("checkpoints").join("consolidated.ckpt"),
        &fingerprint,
    )?;
    specimen.write_consolidation(&dir)?;
    let summary = specimen.summary();
    let text = serde_json::to_string_pretty(&summary)?;
    sheardem::output::write_atomic(&dir.join("prepare.json"), text.as_bytes())?;
    if json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        let x = &summary.expansion;
        println!(
            "{}: {} (seed {})",
            path.display(),
            summary.title,
            summary.seed
        );
        println!(
            "  {} spheres; consolidated to {:.1} kPa, e = {:.4}{}, H = {:.2} mm (preparation friction {:.3}, {} tries)",
            summary.particles,
            summary.sigma_v_kpa,
            summary.void_ratio_consolidated,
            summary
                .void_ratio_target
                .map_or(String::new(), |t| format!(" (target {t:.3})")),
            summary.height_m * 1e3,
            summary.preparation_friction,
            summary.preparation_tries
        );
        println!(
            "  radius expansion: {} steps ({} paused), peak speed {:.2} m/s, peak kinetic energy {:.3e} J",
            x.steps, x.paused_steps, x.peak_speed_m_s, x.peak_kinetic_j
        );
        for w in &summary.warnings {
            println!("  warning: {w}");
        }
        let again: String = set.iter().map(|s| format!(" --set {s}")).collect();
        println!(
            "  {} steps in {:.1} s; outputs in {}\n  shear it: sheardem run {} --out {} --seed {seed}{again} --resume",
            summary.steps,
            summary.wall_s,
            dir.display(),
            path.display(),
            dir.display()
        );
    }
    Ok(())
}

pub(crate) fn print_shear_summary(
    path: &Path,
    dir: &Path,
    s: &sheardem::protocol::shear_test::ShearSummary,
) {
    println!("{}: {}", path.display(), s.title);
    println!(
        "  {} spheres; consolidated to {:.1} kPa, e = {:.4}{}, H = {:.2} mm (preparation friction {:.3}, {} tries)",
        s.particles,
        s.sigma_v0_kpa,
        s.void_ratio_consolidated,
        s.void_ratio_target.map_or(String::new(), |t| format!(" (target {t:.3})")),
        s.height_m * 1e3,
        s.preparation_friction,
        s.preparation_tries
    );
    println!(
        "  shear stopped at {:.2} % strain ({}); peak tau {:.1} kPa{}",
        s.gamma_final_pct,
        s.stopped_because,
        s.tau_peak_kpa,
        s.cycles_to_liquefaction
            .map_or(String::new(), |c| format!("; liquefied in cycle {c}"))
    );
    let unbalanced = if s.unbalanced_ratio_mean.is_finite() {
        format!("{:.2e}", s.unbalanced_ratio_mean)
    } else {
        "not judged".to_string()
    };
    println!(
        "  quasi-static: unbalanced ratio {unbalanced}, inertial number {:.2e}, top/bottom tau difference {:.1} %",
        s.inertial_number,
        100.0 * s.top_bottom_difference
    );
    for w in &s.warnings {
        println!("  warning: {w}");
    }
    println!(
        "  {} steps in {:.1} s; outputs in {}",
        s.steps,
        s.wall_s,
        dir.display()
    );
}

pub(crate) fn default_out(scenario: &Path) -> PathBuf {
    let stem = scenario
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "run".into());
    PathBuf::from("out").join(stem)
}
