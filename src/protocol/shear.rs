//! Stage 3, shear (seed 3.3): the working friction and mu_r are in place; the caps are held
//! vertically (constant volume) and the bottom cap is driven in x, strain-controlled
//! (monotonic) or stress-controlled by a servo (cyclic, reversal at +-CSR), until the target
//! strain, liquefaction or the cycle limit. Rows of shear.csv, rings.csv and ms.csv are written
//! as the stage goes, with checkpoints at a wall-clock interval.
use super::consolidate::Consolidated;
use super::consolidate::ConsolidatedSpecimen;
use super::cyclic::{cyclic_chatter, follow_cycle, set_cyclic_target};
use super::prepare::Stages;
use super::progress::Progress;
use super::shear_files::ShearFiles;
use super::shear_state::{ShearLoop, ShearSetup};
use super::stopped;
use crate::device::{Device, Drive};
use crate::effects::{Effect, RunCtx, Stage};
use crate::engine::{Engine, World};
use crate::measure::boundary::{self, Channels, Reference};
use crate::measure::quasi_static;
use crate::output::num;
use crate::scenario::shear::ShearSpec;
use crate::Result;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub(super) struct ShearOutcome {
    pub(super) height_m: f64,
    pub(super) sigma_v0_kpa: f64,
    pub(super) cycles_to_liquefaction: Option<u32>,
    pub(super) stopped_because: String,
    pub(super) gamma_final_pct: f64,
    pub(super) tau_peak_kpa: f64,
    pub(super) unbalanced_mean: f64,
    pub(super) inertial_number: f64,
    pub(super) top_bottom: f64,
    pub(super) warnings: Vec<String>,
    pub(super) effects: Vec<String>,
}

/// Where and how often the shear stage writes its checkpoint.
pub(crate) struct ShearSaver<'a> {
    pub(super) specimen: &'a ConsolidatedSpecimen,
    pub(super) path: PathBuf,
    pub(super) fingerprint: String,
    pub(super) interval: std::time::Duration,
}

/// One place for every stop criterion of the shear loop.
fn stop_reason(sh: &ShearSpec, setup: &ShearSetup, ls: &ShearLoop, g: f64) -> Option<&'static str> {
    if setup.cyclic && ls.liquefied.is_some() && sh.stop_at_liquefaction {
        Some("liquefaction")
    } else if setup.cyclic && g.abs() >= sh.target_strain_pct {
        Some("target_strain")
    } else if setup.cyclic && ls.cycle >= sh.max_cycles {
        Some("cycle_limit")
    } else if !setup.cyclic && g >= sh.target_strain_pct {
        Some("target_strain")
    } else if ls.n >= setup.max_steps {
        Some("step_limit")
    } else {
        None
    }
}

/// An output row: the logged peak, the top/bottom check, the files, and the unbalanced-force
/// ratio's running mean.
fn log_row(
    files: &mut ShearFiles,
    (world, device, engine): (&World, &Device, &Engine),
    ls: &mut ShearLoop,
    setup: &ShearSetup,
    ch: &Channels,
) -> Result<()> {
    // the peak is the logged curve's, as a laboratory reads it (the force on the cap between
    // two rows jumps with every rearrangement)
    ls.tau_peak = ls.tau_peak.max(ch.tau_kpa.abs());
    // the seed's check, on output rows once shear is established
    if ls.path > 0.1 && ch.tau_kpa.abs() > 0.2 * ls.tau_peak {
        ls.top_bottom = ls
            .top_bottom
            .max((ch.tau_top_kpa - ch.tau_kpa).abs() / ch.tau_kpa.abs());
    }
    let ub = record(files, world, device, engine, ls, setup, ch)?;
    if ch.sigma_v_kpa < quasi_static::UNBALANCED_STRESS_FLOOR * ls.sigma_v0 {
        ls.ub_unloaded += 1;
    } else if ub.is_finite() {
        ls.ub_sum += ub;
        ls.ub_n += 1;
    }
    Ok(())
}

/// The start of shear: rings carried by the top cap, drives, effects' stage start, the warm
/// steps at the working friction, the reference state and the first files.
fn begin_shear(
    st: &Stages,
    r: &mut Consolidated,
    effects_list: &mut [Box<dyn Effect>],
    out: &Path,
) -> Result<(ShearLoop, ShearFiles)> {
    let sc = &st.sc;
    let sh = &sc.shear;
    let Consolidated {
        world,
        device,
        engine,
        ..
    } = r;
    // the working friction and mu_r are in place since the end of consolidation; no local
    // damping in shear; the shear stage's own timestep, if it has one
    world.local_damping = 0.0;
    // checked here too: a consolidated checkpoint may be sheared with another timestep or
    // mass scaling
    let critical = crate::engine::timestep::critical_timestep(
        &world.particles,
        &st.built.materials,
        &world.interactions,
    );
    sc.check_shear_timestep(critical)?;
    if let Some(dt) = sh.dt_s {
        world.dt = dt;
    }
    // the shear's own mass scaling, on top of the one the specimen was made with
    world.scale_masses(sc.shear_mass_ratio());
    // the rings the top cap sits in, and those fixed below them, stay with it
    if sc.device.kind == "stacked_ring" {
        let (_, top_face) = boundary::cap_faces(world, device);
        device.carry_rings_with_top_cap(&world.walls, top_face);
    }
    let (bottom, top) = (device.bottom_cap, device.top_cap);
    // the consolidation servo holds sigma'_v0 while the working friction settles in
    device.bodies.bodies[bottom].drive = [Drive::Fixed; 3];
    for b in &device.lateral {
        if sc.device.kind == "stacked_ring" {
            device.bodies.bodies[*b].drive = [Drive::Free, Drive::Fixed, Drive::Fixed];
        }
    }
    {
        let mut ctx = RunCtx {
            world,
            device,
            neighbours: &engine.neighbours,
            stage: Stage::Shear,
            gamma_pct: 0.0,
            cycle: 0,
            cycle_progress: None,
        };
        for e in effects_list.iter_mut() {
            e.begin_stage(&mut ctx);
        }
    }
    // settle at the working friction, servo on; then both caps are fixed vertically
    for _ in 0..sh.warm_steps {
        step_with_effects(world, device, engine, effects_list, (0.0, 0, None))?;
    }
    device.bodies.bodies[top].drive = [Drive::Fixed; 3];
    let h0 = boundary::height(world, device);
    let sigma_v0 = device.bodies.bodies[top].force.z / device.area_m2 / 1e3;
    let x0 = world.walls.get(device.caps()[0]).origin().x;
    let cyclic = sh.mode == "cyclic";
    if cyclic {
        set_cyclic_target(sh, device, sigma_v0, sh.csr.unwrap_or(0.0), 1.0);
    } else {
        device.bodies.bodies[bottom].drive[0] = Drive::Velocity(sh.velocity_m_s);
    }
    for (b, share) in device.shear_followers.clone() {
        if !cyclic {
            device.bodies.bodies[b].drive[0] = Drive::Velocity(share * sh.velocity_m_s);
        }
    }
    let files = ShearFiles::create(st, world, device, engine, out)?;
    let ls = ShearLoop {
        h0,
        sigma_v0,
        x0,
        // every wall's x at the start of shear: rings.csv reports displacements from it
        wall_x0: world.walls.walls.iter().map(|w| w.origin().x).collect(),
        t_start: world.time,
        cycle: 0,
        phase: 1.0,
        cycle_progress: 0.0,
        next_out: 0.0,
        path: 0.0,
        last_gamma: 0.0,
        tau_peak: 0.0,
        ub_sum: 0.0,
        ub_n: 0,
        ub_unloaded: 0,
        top_bottom: 0.0,
        liquefied: None,
        n: 0,
        next_snapshot: 0.0,
        effects: Vec::new(),
        lengths: [0; 4],
        ms: None,
        frames: Vec::new(),
    };
    Ok((ls, files))
}

/// One output row: shear.csv, the measurement spheres, rings.csv. Returns the unbalanced
/// force ratio.
fn record(
    files: &mut ShearFiles,
    world: &World,
    device: &Device,
    engine: &Engine,
    ls: &ShearLoop,
    setup: &ShearSetup,
    ch: &Channels,
) -> Result<f64> {
    let ub = quasi_static::unbalanced_ratio(world, &engine.neighbours);
    let z = quasi_static::coordination(world, &engine.neighbours);
    let inertial = quasi_static::inertial_number(
        setup.rate,
        setup.d_mean,
        setup.rho,
        ch.sigma_v_kpa.max(1e-9) * 1e3,
    );
    let mu = world.interactions.particle[0].tangential_friction();
    let t = num(world.time - ls.t_start);
    files.shear.row([
        t.clone(),
        ls.cycle.to_string(),
        num(ch.gamma_pct),
        num(ch.tau_kpa),
        num(ch.sigma_v_kpa),
        num(ch.ru),
        num(ch.tau_top_kpa),
        num(ch.k),
        num(ch.gamma_actual_pct),
        num(ch.void_ratio),
        num(ch.height_m),
        num(ub),
        num(z),
        num(inertial),
        num(mu),
        world.steps.to_string(),
        num(device.bodies.bodies[device.bottom_cap].force.z / -device.area_m2 / 1e3),
        num(specimen_szz(world, device, engine) / 1e3),
    ])?;
    if let Some(m) = files.ms.as_mut() {
        m.row(
            world.time - ls.t_start,
            ch.gamma_pct,
            world,
            &engine.neighbours,
        )?;
    }
    let (bz, _) = boundary::cap_faces(world, device);
    for b in std::iter::once(&device.bottom_cap)
        .chain(device.lateral.iter())
        .chain(std::iter::once(&device.top_cap))
    {
        for w in &device.bodies.bodies[*b].walls {
            if device.is_cap(*w) {
                continue;
            }
            let wall = world.walls.get(*w);
            files.rings.row([
                t.clone(),
                num(ch.gamma_pct),
                wall.name.trim_start_matches("ring").to_string(),
                num((wall.origin().z - bz) * 1e3),
                num((wall.origin().x - ls.wall_x0[w.0 as usize]) * 1e3),
            ])?;
        }
    }
    Ok(ub)
}

pub(super) fn shear_stage(
    st: &Stages,
    r: &mut Consolidated,
    mut effects_list: Vec<Box<dyn Effect>>,
    progress: &mut Progress,
    out: &Path,
    saver: Option<&ShearSaver>,
    resume: Option<ShearLoop>,
) -> Result<ShearOutcome> {
    let sc = &st.sc;
    let sh = &sc.shear;
    let names: Vec<String> = effects_list.iter().map(|e| e.name().to_string()).collect();
    let snapshots = sh.snapshot_interval_strain_pct > 0.0;
    let (mut ls, mut files) = match resume {
        Some(ls) => {
            for (e, s) in effects_list.iter_mut().zip(&ls.effects) {
                e.restore(s);
            }
            let files = ShearFiles::reopen(out, &ls, snapshots)?;
            (ls, files)
        }
        None => begin_shear(st, r, &mut effects_list, out)?,
    };
    let reference = Reference {
        height_m: ls.h0,
        sigma_v0_kpa: ls.sigma_v0,
        x0_m: ls.x0,
        solid_volume_m3: st.solid,
    };
    let setup = ShearSetup::new(st, ls.h0, r.world.dt);
    let stopped;
    let mut last_save = Instant::now();
    loop {
        let Consolidated {
            world,
            device,
            engine,
            ..
        } = &mut *r;
        // a checkpoint at the top of an iteration: resuming re-enters the loop here
        if let Some(s) = saver {
            if last_save.elapsed() >= s.interval {
                ls.effects = effects_list.iter().map(|e| e.state()).collect();
                files.mark(&mut ls)?;
                s.specimen
                    .save_state(&s.path, &s.fingerprint, world, device, engine, Some(&ls))?;
                last_save = Instant::now();
            }
        }
        let ch = channels(world, device, engine, &reference, &effects_list);
        let g = ch.gamma_pct;
        ls.path += (g - ls.last_gamma).abs();
        ls.last_gamma = g;
        if let Some(s) = files.snapshots.as_mut() {
            if ls.path >= ls.next_snapshot {
                s.frame(world, g)?;
                ls.next_snapshot += sh.snapshot_interval_strain_pct;
            }
        }
        if ls.path >= ls.next_out {
            log_row(&mut files, (world, device, engine), &mut ls, &setup, &ch)?;
            ls.next_out += sh.output_interval_strain_pct;
        }
        if setup.cyclic {
            follow_cycle(sh, &setup, device, &mut ls, &ch);
            progress.update(
                "shear",
                &format!("cycle {}, gamma {g:.3} %", ls.cycle + 1),
                ls.cycle as f64 / sh.max_cycles as f64,
                world.steps,
            );
        } else {
            progress.update(
                "shear",
                &format!("gamma {g:.3} %"),
                g / sh.target_strain_pct,
                world.steps,
            );
        }
        // at a stop: a last row, then out
        if let Some(why) = stop_reason(sh, &setup, &ls, g) {
            ls.tau_peak = ls.tau_peak.max(ch.tau_kpa.abs());
            record(&mut files, world, device, engine, &ls, &setup, &ch)?;
            stopped = why.to_string();
            break;
        }
        let progress_in_cycle = setup.cyclic.then_some(ls.cycle_progress);
        let at = (g, ls.cycle, progress_in_cycle);
        step_with_effects(world, device, engine, &mut effects_list, at)?;
        ls.n += 1;
    }
    let Consolidated {
        world,
        device,
        engine,
        ..
    } = &mut *r;
    if let Some(s) = files.snapshots.as_mut() {
        let g = boundary::sample(world, device, &engine.neighbours, &reference).gamma_pct;
        s.frame(world, g)?;
    }
    files.shear.finish()?;
    files.rings.finish()?;
    if let Some(m) = files.ms {
        m.finish()?;
    }
    let gamma_final_pct = channels(world, device, engine, &reference, &effects_list).gamma_pct;
    let mut out = outcome(&ls, &setup, stopped, gamma_final_pct, names);
    if setup.cyclic {
        out.warnings.extend(cyclic_chatter(world, device, engine));
    }
    Ok(out)
}

/// What the shear stage reports: its numbers and the quasi-static criteria it missed.
fn outcome(
    ls: &ShearLoop,
    setup: &ShearSetup,
    stopped_because: String,
    gamma_final_pct: f64,
    effects: Vec<String>,
) -> ShearOutcome {
    let unbalanced_mean = if ls.ub_n > 0 {
        ls.ub_sum / ls.ub_n as f64
    } else {
        f64::NAN
    };
    let inertial_number =
        quasi_static::inertial_number(setup.rate, setup.d_mean, setup.rho, ls.sigma_v0 * 1e3);
    let warnings = quasi_static::Checks {
        unbalanced_mean,
        judged_rows: ls.ub_n,
        unloaded_rows: ls.ub_unloaded,
        inertial_number,
        top_bottom: ls.top_bottom,
    }
    .warnings();
    ShearOutcome {
        height_m: ls.h0,
        sigma_v0_kpa: ls.sigma_v0,
        cycles_to_liquefaction: ls.liquefied,
        stopped_because,
        gamma_final_pct,
        tau_peak_kpa: ls.tau_peak,
        unbalanced_mean,
        inertial_number,
        top_bottom: ls.top_bottom,
        warnings,
        effects,
    }
}

fn channels(
    world: &World,
    device: &Device,
    engine: &Engine,
    r: &Reference,
    effects_list: &[Box<dyn Effect>],
) -> Channels {
    let mut ch = boundary::sample(world, device, &engine.neighbours, r);
    for e in effects_list {
        e.measure(&mut ch, world, device);
    }
    ch
}

/// sigma_zz of the whole specimen from its contacts (Pa).
fn specimen_szz(world: &World, device: &Device, engine: &Engine) -> f64 {
    let v = device.area_m2 * boundary::height(world, device);
    crate::measure::stress::contact_stress(world, &engine.neighbours, v, |_| true)[(2, 2)]
}

fn step_with_effects(
    world: &mut World,
    device: &mut Device,
    engine: &mut Engine,
    effects_list: &mut [Box<dyn Effect>],
    (gamma_pct, cycle, cycle_progress): (f64, u32, Option<f64>),
) -> Result<()> {
    if !effects_list.is_empty() {
        let mut ctx = RunCtx {
            world,
            device,
            neighbours: &engine.neighbours,
            stage: Stage::Shear,
            gamma_pct,
            cycle,
            cycle_progress,
        };
        for e in effects_list.iter_mut() {
            e.each_step(&mut ctx);
        }
    }
    engine
        .step(world, &mut device.bodies)
        .map_err(stopped("shear"))?;
    Ok(())
}
