//! The simple shear test (seed 3.3, 4.3): prepare -> consolidate -> shear, with outputs.
//!
//! 1. Grains are placed at a fraction of their radius without overlap, then grown in steps
//!    with cycling between them, friction and mu_r zero.
//! 2. The preparation friction and mu_r are assigned, gravity acts, the bed settles.
//! 3. The top cap's servo consolidates to sigma'_v0 in increments (local damping on), then
//!    holds it while the working friction and mu_r replace the preparation values.
//!    With a target void ratio, steps 1-3 are repeated with another preparation friction
//!    until the consolidated void ratio is within tolerance, or the closest is reported.
//! 4. The working friction and mu_r are assigned; shear at constant volume (caps fixed
//!    vertically), strain-controlled (monotonic) or stress-controlled by a servo (cyclic,
//!    reversal at +-CSR), until the target strain, liquefaction or the cycle limit.
use super::progress::Progress;
use crate::device::{Device, Drive, Servo, ServoLaw};
use crate::effects::{self, Effect, RunCtx, Stage};
use crate::engine::{timestep, Engine, Particles, World};
use crate::measure::boundary::{self, Channels, Reference};
use crate::measure::quasi_static;
use crate::measure::regions;
use crate::output::ms::MsTables;
use crate::output::{num, write_atomic, CsvOut};
use crate::scenario::common::vec3;
use crate::scenario::shear::{Built, ShearScenario, ShearSpec};
use crate::specimen::{placement, solid_volume, Grain};
use crate::Vec3;
use anyhow::{bail, Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct ShearSummary {
    /// Scenario title.
    pub title: String,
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
    /// Density scaling factor.
    pub density_scaling: f64,
    /// Seed of the specimen.
    pub seed: u64,
    /// Neighbour-list builds in the kept preparation and the shear stage.
    pub neighbour_builds: u64,
    /// The step of the shear checkpoint this run resumed from, if it did.
    pub resumed_at_step: Option<u64>,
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

#[derive(Clone)]
struct Stages {
    sc: ShearScenario,
    built: Built,
    grains: Vec<Grain>,
    positions: Vec<Vec3>,
    solid: f64,
    start_height: f64,
}

impl Stages {
    /// Interaction table with particle friction `mu` and rolling on or off.
    fn interactions(
        &self,
        mu: f64,
        rolling: bool,
        walls: bool,
    ) -> Result<crate::engine::Interactions> {
        let mut c = self.sc.contact.clone();
        c.friction = mu;
        if !rolling {
            c.rolling = "none".into();
        }
        let (cap, ring) = if walls {
            (self.sc.device.cap_friction, self.sc.device.ring_friction)
        } else {
            (0.0, 0.0)
        };
        let wc = self.sc.wall_contacts(&self.built.device, cap, ring);
        c.interactions(&self.built.materials, &wc)
    }

    /// A fresh world at the start of preparation: small grains, top cap at the start height.
    fn initial(&self, fraction: f64) -> Result<(World, Device)> {
        let mut device = self.built.device.clone();
        // rings and box walls are held in line until shear starts
        for b in device.bodies.bodies.iter_mut() {
            b.drive = [Drive::Fixed; 3];
        }
        let mut walls = std::mem::take(&mut device.walls);
        let top = walls.find("top_cap").expect("top cap");
        let drop = device.height_m - self.start_height;
        walls.get_mut(top).translate(Vec3::new(0.0, 0.0, -drop));
        let mut p = Particles::default();
        let m = &self.built.materials[self.built.particle_material as usize];
        let scale = self.sc.simulation.density_scaling;
        for (g, x) in self.grains.iter().zip(&self.positions) {
            let i = p.push(
                *x,
                g.radius * fraction,
                m.density_kg_m3 * scale,
                self.built.particle_material,
            ) as usize;
            p.mu_r[i] = 0.0;
        }
        let world = World {
            particles: p,
            walls,
            interactions: self.interactions(0.0, false, true)?,
            gravity: Vec3::zeros(),
            dt: self.sc.simulation.dt_s,
            time: 0.0,
            steps: 0,
            local_damping: self.sc.preparation.local_damping,
            glue_velocity: Vec::new(),
        };
        Ok((world, device))
    }
}

/// Verlet skin: the scenario's, or a twentieth of the mean radius (polydisperse gravel needs
/// the mean, not the smallest radius). The skin never changes a result (a slot apart adds
/// nothing to any sum), only the time: a thinner one leaves fewer slots apart to test each
/// step and rebuilds the lists more often. Measured on the quick twins (2 threads, whole
/// runs, same bytes written): a quarter of the mean radius 85.7 s and 61.1 s (gravel
/// mono 100 kPa), a twentieth 76.3 s and 58.6 s.
fn skin(sc: &ShearScenario, grains: &[Grain]) -> f64 {
    let mean = grains.iter().map(|g| g.radius).sum::<f64>() / grains.len().max(1) as f64;
    sc.simulation.skin_m.unwrap_or(0.05 * mean)
}

/// Result of one preparation + consolidation.
struct Consolidated {
    world: World,
    device: Device,
    engine: Engine,
    void_ratio: f64,
    rows: Vec<[f64; 5]>,
    notes: Vec<String>,
}

impl Clone for Consolidated {
    fn clone(&self) -> Self {
        Self {
            world: self.world.clone(),
            device: self.device.clone(),
            engine: self.engine.fork(),
            void_ratio: self.void_ratio,
            rows: self.rows.clone(),
            notes: self.notes.clone(),
        }
    }
}

fn prepare_and_consolidate(
    st: &Stages,
    mu_prep: f64,
    progress: &mut Progress,
) -> Result<Consolidated> {
    let sc = &st.sc;
    let pr = &sc.preparation;
    let f = pr.initial_radius_fraction;
    let (mut world, mut device) = st.initial(f)?;
    let mut engine = Engine::new(st.built.broadphase, skin(sc, &st.grains));
    engine.guard = sc.guard()?;
    // 1. radius expansion, frictionless: in each stage the radii grow smoothly over the first
    // half of the cycles (a sudden jump would make overlaps that blow grains apart), then
    // the packing relaxes for the second half
    for k in 1..=pr.expansion_stages {
        let s0 = f + (1.0 - f) * (k - 1) as f64 / pr.expansion_stages as f64;
        let s1 = f + (1.0 - f) * k as f64 / pr.expansion_stages as f64;
        let grow = (pr.cycles_per_stage / 2).max(1);
        for n in 0..pr.cycles_per_stage {
            if n < grow {
                let s = s0 + (s1 - s0) * (n + 1) as f64 / grow as f64;
                for (i, g) in st.grains.iter().enumerate() {
                    world.particles.set_radius(i, g.radius * s);
                }
            }
            engine
                .step(&mut world, &mut device.bodies)
                .map_err(stopped("preparation (radius expansion)"))?;
            if n % 256 == 0 {
                let frac = ((k - 1) as f64 + n as f64 / pr.cycles_per_stage as f64)
                    / pr.expansion_stages as f64;
                progress.update(
                    "prepare",
                    &format!("expansion {k}/{}", pr.expansion_stages),
                    frac,
                    world.steps,
                );
            }
        }
    }
    // 2. preparation friction and mu_r, gravity, settle
    world.interactions = st.interactions(mu_prep, pr.mu_r > 0.0, true)?;
    for m in world.particles.mu_r.iter_mut() {
        *m = pr.mu_r;
    }
    // with density scaling the inertia grows but the weight must not
    world.gravity = vec3(sc.simulation.gravity_m_s2, "simulation.gravity_m_s2")?
        / sc.simulation.density_scaling;
    for n in 0..pr.settle_steps {
        engine
            .step(&mut world, &mut device.bodies)
            .map_err(stopped("preparation (settling)"))?;
        if n % 256 == 0 {
            progress.update(
                "prepare",
                "settling",
                n as f64 / pr.settle_steps as f64,
                world.steps,
            );
        }
    }
    // 3. servo consolidation in increments
    let c = &sc.consolidation;
    let law = match c.servo.as_str() {
        "pid" => ServoLaw::Pid {
            kp: c.servo_gain,
            ki: c.servo_ki,
            kd: c.servo_kd,
            time_s: c.servo_time_s,
        },
        _ => ServoLaw::Pfc {
            alpha: c.servo_gain,
        },
    };
    let area = device.area_m2;
    let top = device.top_cap;
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    let every = (c.max_steps_per_increment / c.output_rows.max(1)).max(1);
    // the increments with the preparation friction, then the working friction and mu_r at the
    // final stress: the shear stage starts from equilibrium with its own parameters
    for k in 1..=c.increments + 1 {
        let last = k == c.increments + 1;
        if last {
            world.interactions = st.interactions(sc.contact.friction, true, true)?;
            for (i, g) in st.grains.iter().enumerate() {
                world.particles.mu_r[i] = g.mu_r;
            }
        }
        let level = (k.min(c.increments)) as f64 / c.increments as f64;
        let target = c.sigma_v_kpa * 1e3 * area * level;
        // minimum stiffness: a bed's worth of contacts, so an empty cap approaches gently
        let kmin = 1e5;
        device.bodies.bodies[top].drive[2] = Drive::Servo(
            Servo::new(target, 1.0, law, c.max_speed_m_s, kmin).with_dashpots(c.servo_dashpots),
        );
        // reached when the mean force over a window of hold_steps is within tolerance (the
        // instantaneous force fluctuates with every rearrangement)
        let mut window = 0.0;
        let mut done = false;
        let mut n = 0;
        // the step at which the cap first carried a tenth of the target over a hold window: an
        // increment still far from its target at the end of its budget gets the budget again
        // from there (the cap may have spent most of it following a packing still settling)
        let mut reached: Option<u64> = None;
        let mut limit = c.max_steps_per_increment;
        loop {
            engine
                .step(&mut world, &mut device.bodies)
                .map_err(stopped("consolidation"))?;
            n += 1;
            let fz = device.bodies.bodies[top].force.z;
            window += fz;
            if n % c.hold_steps.max(1) == 0 {
                let mean = window / c.hold_steps.max(1) as f64;
                done = ((mean - target) / target).abs() < c.tolerance;
                if reached.is_none() && mean >= 0.1 * target {
                    reached = Some(n);
                }
                window = 0.0;
            }
            if n % every == 0 || done {
                let h = boundary::height(&world, &device);
                rows.push([
                    world.time,
                    fz / area / 1e3,
                    h,
                    area * h / st.solid - 1.0,
                    k as f64,
                ]);
            }
            if n % 256 == 0 {
                let what = if last {
                    format!("{:.0} kPa at the working friction", fz / area / 1e3)
                } else {
                    format!("{:.0} of {:.0} kPa", fz / area / 1e3, target / area / 1e3)
                };
                progress.update(
                    "consolidate",
                    &what,
                    ((k - 1) as f64 + (n as f64 / c.max_steps_per_increment as f64).min(1.0))
                        / (c.increments + 1) as f64,
                    world.steps,
                );
            }
            if done {
                break;
            }
            if n >= limit {
                let err = ((fz - target) / target).abs();
                if err >= 10.0 * c.tolerance {
                    if let Some(r) = reached.filter(|r| r + c.max_steps_per_increment > n) {
                        limit = r + c.max_steps_per_increment;
                        continue;
                    }
                    bail!(
                        "consolidation did not reach {:.1} kPa within {} steps (at {:.1} kPa); \
                         raise consolidation.max_steps_per_increment or consolidation.servo_gain",
                        target / area / 1e3,
                        n,
                        fz / area / 1e3
                    );
                }
                // close enough to go on; the summary says so
                notes.push(format!(
                    "consolidation increment {k} ended at {:.1} kPa for {:.1} kPa after {n} steps",
                    fz / area / 1e3,
                    target / area / 1e3,
                ));
                break;
            }
        }
    }
    let void_ratio = boundary::void_ratio(&world, &device, st.solid);
    Ok(Consolidated {
        world,
        device,
        engine,
        void_ratio,
        rows,
        notes,
    })
}

/// A specimen at the end of consolidation, at equilibrium with the working friction: what
/// every shear run starts from. Several shear runs (probes of a diagnosis, calibration
/// iterations) can share one.
#[derive(Clone)]
pub struct ConsolidatedSpecimen {
    stages: Stages,
    state: Consolidated,
    seed: u64,
    best_mu: f64,
    tries: usize,
    warnings: Vec<String>,
    elapsed_s: f64,
    coordination: f64,
}

impl ConsolidatedSpecimen {
    /// Void ratio after consolidation.
    pub fn void_ratio(&self) -> f64 {
        self.state.void_ratio
    }
    /// The scenario it was made from (effects configured).
    pub fn scenario(&self) -> &ShearScenario {
        &self.stages.sc
    }
    /// Write `consolidation.csv` into `out`.
    pub fn write_consolidation(&self, out: &Path) -> Result<()> {
        write_consolidation(out, &self.state.rows)
    }
}

/// Prepare and consolidate a specimen (with void-ratio targeting).
pub fn consolidate(
    sc: ShearScenario,
    scenario_dir: &Path,
    seed: Option<u64>,
    progress: &mut Progress,
) -> Result<ConsolidatedSpecimen> {
    let t0 = Instant::now();
    let seed = seed.unwrap_or(sc.seed);
    let st = stages(sc, scenario_dir, seed)?;
    consolidate_stages(st, seed, t0, progress)
}

/// Grains, device and placement of a scenario: everything the stages start from.
fn stages(sc: ShearScenario, scenario_dir: &Path, seed: u64) -> Result<Stages> {
    let built = sc.build_device()?;
    let grains = sc.specimen.grains(scenario_dir, seed)?;
    let solid = solid_volume(&grains);
    let dev = &built.device;
    let start_height = match sc.preparation.initial_void_ratio {
        Some(e0) => {
            let h = solid * (1.0 + e0) / dev.area_m2;
            if h > dev.height_m + 1e-12 {
                bail!(
                    "preparation.initial_void_ratio = {e0} needs a height of {h:.4} m but the device holds {:.4} m; \
                     add rings or lower the void ratio",
                    dev.height_m
                );
            }
            h
        }
        None => dev.height_m,
    };
    let e_max_gen = dev.area_m2 * start_height / solid - 1.0;
    if e_max_gen < 0.35 {
        bail!(
            "the device is too small for the specimen: {} grains would fill it at void ratio {e_max_gen:.3}",
            grains.len()
        );
    }
    let region = if sc.device.kind == "shear_box" {
        placement::Region::Box {
            half: dev.half_width_m,
            z0: 0.0,
            z1: start_height,
        }
    } else {
        placement::Region::Cylinder {
            radius: dev.half_width_m,
            z0: 0.0,
            z1: start_height,
        }
    };
    let positions = placement::place(
        &grains,
        sc.preparation.initial_radius_fraction,
        region,
        seed,
    )?;
    Ok(Stages {
        sc,
        built,
        grains,
        positions,
        solid,
        start_height,
    })
}

fn consolidate_stages(
    st: Stages,
    seed: u64,
    t0: Instant,
    progress: &mut Progress,
) -> Result<ConsolidatedSpecimen> {
    let sc = &st.sc;
    // timestep check with the final radii
    {
        let (mut w, _) = st.initial(1.0)?;
        w.interactions = st.interactions(sc.contact.friction, true, true)?;
        for (i, g) in st.grains.iter().enumerate() {
            w.particles.set_radius(i, g.radius);
        }
        let critical =
            timestep::critical_timestep(&w.particles, &st.built.materials, &w.interactions);
        let s = &sc.simulation;
        timestep::check(s.dt_s, s.dt_safety, critical)?;
    }

    // preparation and consolidation, with void-ratio targeting
    let c = &sc.consolidation;
    let mut mu = sc.preparation.friction;
    let mut best: Option<Consolidated> = None;
    let mut best_mu = mu;
    let mut tries = 0;
    let mut tried: Vec<(f64, f64)> = Vec::new();
    while tries < c.max_tries {
        tries += 1;
        let r = prepare_and_consolidate(&st, mu, progress)?;
        progress.finish_line();
        let e = r.void_ratio;
        tried.push((mu, e));
        let better = match (&best, c.target_void_ratio) {
            (None, _) => true,
            (Some(b), Some(t)) => (e - t).abs() < (b.void_ratio - t).abs(),
            (Some(_), None) => false,
        };
        if better {
            best = Some(r);
            best_mu = mu;
        }
        let Some(target) = c.target_void_ratio else {
            break;
        };
        if (e - target).abs() <= c.void_ratio_tolerance {
            break;
        }
        // a looser packing needs more preparation friction: secant on (mu, e), else double/halve
        mu = next_friction(&tried, target);
    }
    let r = best.expect("at least one preparation");
    let void_ratio_consolidated = r.void_ratio;
    let coordination = quasi_static::coordination(&r.world, &r.engine.neighbours);
    let mut warnings = r.notes.clone();
    if let Some(t) = c.target_void_ratio {
        if (void_ratio_consolidated - t).abs() > c.void_ratio_tolerance {
            warnings.push(format!(
                "void ratio {void_ratio_consolidated:.4} misses the target {t:.4} +- {} after {tries} preparations \
                 (preparation friction tried: {}); the closest is used",
                c.void_ratio_tolerance,
                tried.iter().map(|(m, e)| format!("{m:.3} -> e {e:.4}")).collect::<Vec<_>>().join(", ")
            ));
        }
    }
    Ok(ConsolidatedSpecimen {
        stages: st,
        state: r,
        seed,
        best_mu,
        tries,
        warnings,
        elapsed_s: t0.elapsed().as_secs_f64(),
        coordination,
    })
}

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
        interval: std::time::Duration::from_secs_f64(sc.simulation.checkpoint_interval_s),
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
        density_scaling: sc.simulation.density_scaling,
        seed: specimen.seed,
        neighbour_builds: r.engine.neighbours.builds,
        resumed_at_step,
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
        Some((path, _)) if path.exists() => anyhow::anyhow!(
            "{e:#}\n  the consolidated specimen is kept in {}: change the shear settings and \
             run again with --resume to shear it without preparing it again",
            path.display()
        ),
        _ => e,
    })
}

fn next_friction(tried: &[(f64, f64)], target: f64) -> f64 {
    // once tries lie on both sides of the target, interpolate between the closest on each
    // side: the void ratio of a preparation is a noisy function of its friction, and a
    // secant through the last two tries can leave a bracket it already has
    let below = tried
        .iter()
        .filter(|t| t.1 < target)
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let above = tried
        .iter()
        .filter(|t| t.1 > target)
        .min_by(|a, b| a.1.total_cmp(&b.1));
    if let (Some(&(m0, e0)), Some(&(m1, e1))) = (below, above) {
        let m = m0 + (target - e0) * (m1 - m0) / (e1 - e0);
        // a value already tried gives the same packing again: halve the bracket instead
        return match tried
            .iter()
            .find(|t| (t.0 - m).abs() <= 1e-3 * m.abs().max(1e-3))
        {
            Some(&(seen, e)) if e < target => 0.5 * (seen + m1),
            Some(&(seen, _)) => 0.5 * (seen + m0),
            None => m,
        };
    }
    let (m1, e1) = tried[tried.len() - 1];
    if tried.len() >= 2 {
        let (m0, e0) = tried[tried.len() - 2];
        if (e1 - e0).abs() > 1e-6 && (m1 - m0).abs() > 1e-9 {
            let m = m1 + (target - e1) * (m1 - m0) / (e1 - e0);
            return m.clamp(0.0, 2.0 * m1.max(m0).max(0.05));
        }
    }
    if e1 < target {
        (2.0 * m1).max(0.05)
    } else {
        0.5 * m1
    }
}

fn write_consolidation(out: &Path, rows: &[[f64; 5]]) -> Result<()> {
    let mut csv = CsvOut::create(
        &out.join("consolidation.csv"),
        &[
            "time_s",
            "sigma_v_kpa",
            "height_m",
            "void_ratio",
            "increment",
        ],
    )?;
    for r in rows {
        csv.row([
            num(r[0]),
            num(r[1]),
            num(r[2]),
            num(r[3]),
            format!("{}", r[4] as u32),
        ])?;
    }
    csv.finish()
}

struct ShearOutcome {
    height_m: f64,
    sigma_v0_kpa: f64,
    cycles_to_liquefaction: Option<u32>,
    stopped_because: String,
    gamma_final_pct: f64,
    tau_peak_kpa: f64,
    unbalanced_mean: f64,
    inertial_number: f64,
    top_bottom: f64,
    warnings: Vec<String>,
    effects: Vec<String>,
}

const SHEAR_COLUMNS: [&str; 18] = [
    "time_s",
    "cycle",
    "gamma_pct",
    "tau_kpa",
    "sigma_v_kpa",
    "ru",
    "tau_top_kpa",
    "k",
    "gamma_actual_pct",
    "void_ratio",
    "height_m",
    "unbalanced_ratio",
    "coordination",
    "inertial_number",
    "friction",
    "step",
    "sigma_v_bottom_kpa",
    "szz_contacts_kpa",
];

/// Measurement spheres as (centre, radius) and their reference (sigma'_zz, p') (Pa).
type SavedSpheres = (Vec<([f64; 3], f64)>, Vec<(f64, f64)>);

/// Where the loop of the shear stage stands: everything that is not in the world, the device
/// or the engine, so that a checkpoint taken at the top of an iteration resumes exactly.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct ShearLoop {
    h0: f64,
    sigma_v0: f64,
    x0: f64,
    wall_x0: Vec<f64>,
    t_start: f64,
    cycle: u32,
    phase: f64,
    next_out: f64,
    path: f64,
    last_gamma: f64,
    tau_peak: f64,
    ub_sum: f64,
    ub_n: usize,
    /// Output rows not judged by the unbalanced ratio (sigma'_v below its floor).
    ub_unloaded: usize,
    top_bottom: f64,
    liquefied: Option<u32>,
    n: u64,
    next_snapshot: f64,
    effects: Vec<Vec<f64>>,
    /// Byte lengths of shear.csv, rings.csv, ms.csv and ms_uniformity.csv.
    lengths: [u64; 4],
    /// Measurement spheres (centre, radius) and their reference (sigma'_zz, p').
    ms: Option<SavedSpheres>,
    frames: Vec<(f64, String, String)>,
}

/// The files the shear stage writes as it goes.
struct ShearFiles {
    shear: CsvOut,
    rings: CsvOut,
    ms: Option<MsTables>,
    snapshots: Option<crate::output::vtk::Series>,
}

impl ShearFiles {
    /// Flush and sync everything; remember where each file stands in `ls`.
    fn mark(&mut self, ls: &mut ShearLoop) -> Result<()> {
        let ms = match self.ms.as_mut() {
            Some(m) => m.flushed_len()?,
            None => [0, 0],
        };
        ls.lengths = [
            self.shear.flushed_len()?,
            self.rings.flushed_len()?,
            ms[0],
            ms[1],
        ];
        ls.ms = self.ms.as_ref().map(|m| {
            let (s, r) = m.spheres();
            (
                s.iter()
                    .map(|x| ([x.centre.x, x.centre.y, x.centre.z], x.radius))
                    .collect(),
                r.to_vec(),
            )
        });
        ls.frames = self
            .snapshots
            .as_ref()
            .map(|s| s.frames().to_vec())
            .unwrap_or_default();
        Ok(())
    }

    /// Whether the files a checkpoint points at are still there, long enough.
    fn can_reopen(out: &Path, ls: &ShearLoop) -> bool {
        let names = ["shear.csv", "rings.csv", "ms.csv", "ms_uniformity.csv"];
        names
            .iter()
            .zip(ls.lengths)
            .enumerate()
            .all(|(k, (name, len))| {
                (k >= 2 && ls.ms.is_none())
                    || std::fs::metadata(crate::output::temp_name(&out.join(name)))
                        .map(|m| m.len() >= len)
                        .unwrap_or(false)
            })
    }

    /// Reopen the files of a checkpointed shear stage.
    fn reopen(out: &Path, ls: &ShearLoop, snapshots: bool) -> Result<Self> {
        let ms = match &ls.ms {
            Some((spheres, reference)) => Some(MsTables::resume(
                out,
                spheres
                    .iter()
                    .map(|(c, r)| regions::MeasurementSphere {
                        centre: Vec3::new(c[0], c[1], c[2]),
                        radius: *r,
                    })
                    .collect(),
                reference.clone(),
                [ls.lengths[2], ls.lengths[3]],
            )?),
            None => None,
        };
        Ok(Self {
            shear: CsvOut::resume(&out.join("shear.csv"), ls.lengths[0])?,
            rings: CsvOut::resume(&out.join("rings.csv"), ls.lengths[1])?,
            ms,
            snapshots: if snapshots {
                Some(crate::output::vtk::Series::resume(
                    &out.join("vtk"),
                    ls.frames.clone(),
                )?)
            } else {
                None
            },
        })
    }
}

/// Where and how often the shear stage writes its checkpoint.
pub(crate) struct ShearSaver<'a> {
    specimen: &'a ConsolidatedSpecimen,
    path: PathBuf,
    fingerprint: String,
    interval: std::time::Duration,
}

/// Constants of the shear stage a step of it needs.
struct ShearSetup {
    cyclic: bool,
    csr: f64,
    rate: f64,
    d_mean: f64,
    rho: f64,
    max_steps: u64,
}

/// The bottom cap's stress servo towards +-CSR sigma'_v0 (cyclic shear).
fn set_cyclic_target(sh: &ShearSpec, device: &mut Device, sigma_v0: f64, csr: f64, sign: f64) {
    let target = sign * csr * sigma_v0 * 1e3 * device.area_m2;
    let bottom = device.bottom_cap;
    device.bodies.bodies[bottom].drive[0] = Drive::Servo(
        Servo::new(
            target,
            -1.0,
            ServoLaw::Pfc {
                alpha: sh.servo_gain,
            },
            sh.velocity_m_s,
            1e5,
        )
        .with_dashpots(sh.servo_dashpots),
    );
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
    // damping in shear
    world.local_damping = 0.0;
    // rings level with or above the top cap's face move with it
    let (_, top_face) = boundary::cap_faces(world, device);
    let lateral = device.lateral.clone();
    let mut free = Vec::new();
    for b in lateral {
        let walls = device.bodies.bodies[b].walls.clone();
        let carried = walls.iter().all(|w| {
            let wall = world.walls.get(*w);
            let half = wall.shape.compute_local_aabb().half_extents().z;
            wall.origin().z + half > top_face + 1e-9 && sc.device.kind == "stacked_ring"
        });
        if carried {
            for w in walls {
                device.bodies.reassign(w, device.top_cap);
            }
        } else {
            free.push(b);
        }
    }
    device.lateral = free;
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
        };
        for e in effects_list.iter_mut() {
            e.begin_stage(&mut ctx);
        }
    }
    // settle at the working friction, servo on; then both caps are fixed vertically
    for _ in 0..sh.warm_steps {
        step_with_effects(world, device, engine, effects_list, 0.0, 0)?;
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
    let ms = if sc.measurement.enabled {
        let (bz, tz) = boundary::cap_faces(world, device);
        let axis = world.walls.get(device.caps()[0]).origin();
        let spheres = regions::layout(
            &sc.measurement.layout(),
            regions::d50(&world.particles.radius),
            (axis.x, axis.y),
            device.half_width_m,
            bz,
            tz,
        );
        Some(MsTables::create(out, spheres, world, &engine.neighbours)?)
    } else {
        None
    };
    let files = ShearFiles {
        shear: CsvOut::create(&out.join("shear.csv"), &SHEAR_COLUMNS)?,
        rings: CsvOut::create(
            &out.join("rings.csv"),
            &["time_s", "gamma_pct", "ring", "z_mm", "ux_mm"],
        )?,
        ms,
        snapshots: if sh.snapshot_interval_strain_pct > 0.0 {
            Some(crate::output::vtk::Series::new(&out.join("vtk"))?)
        } else {
            None
        },
    };
    let ls = ShearLoop {
        h0,
        sigma_v0,
        x0,
        // every wall's x at the start of shear: rings.csv reports displacements from it
        wall_x0: world.walls.walls.iter().map(|w| w.origin().x).collect(),
        t_start: world.time,
        cycle: 0,
        phase: 1.0,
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

fn shear_stage(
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
    let cyclic = sh.mode == "cyclic";
    let setup = ShearSetup {
        cyclic,
        csr: sh.csr.unwrap_or(0.0),
        rate: sh.velocity_m_s / ls.h0,
        d_mean: 2.0 * st.grains.iter().map(|g| g.radius).sum::<f64>() / st.grains.len() as f64,
        rho: st.built.materials[st.built.particle_material as usize].density_kg_m3
            * sc.simulation.density_scaling,
        max_steps: (10.0 * sh.target_strain_pct / 100.0 * ls.h0 / sh.velocity_m_s / r.world.dt)
            as u64
            * if cyclic {
                (sh.max_cycles as u64 + 1) * 4
            } else {
                1
            },
    };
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
            // the peak is the logged curve's, as a laboratory reads it (the force on the cap
            // between two rows jumps with every rearrangement)
            ls.tau_peak = ls.tau_peak.max(ch.tau_kpa.abs());
            // the seed's check, on output rows once shear is established
            if ls.path > 0.1 && ch.tau_kpa.abs() > 0.2 * ls.tau_peak {
                ls.top_bottom = ls
                    .top_bottom
                    .max((ch.tau_top_kpa - ch.tau_kpa).abs() / ch.tau_kpa.abs());
            }
            let ub = record(&mut files, world, device, engine, &ls, &setup, &ch)?;
            if ch.sigma_v_kpa < quasi_static::UNBALANCED_STRESS_FLOOR * ls.sigma_v0 {
                ls.ub_unloaded += 1;
            } else if ub.is_finite() {
                ls.ub_sum += ub;
                ls.ub_n += 1;
            }
            ls.next_out += sh.output_interval_strain_pct;
        }
        if setup.cyclic {
            let ratio = ch.tau_kpa / ls.sigma_v0;
            if ls.phase > 0.0 && ratio >= setup.csr {
                ls.phase = -1.0;
                set_cyclic_target(sh, device, ls.sigma_v0, setup.csr, -1.0);
            } else if ls.phase < 0.0 && ratio <= -setup.csr {
                ls.phase = 1.0;
                ls.cycle += 1;
                set_cyclic_target(sh, device, ls.sigma_v0, setup.csr, 1.0);
            }
            if g.abs() >= sh.liquefaction_strain_pct && ls.liquefied.is_none() {
                ls.liquefied = Some(ls.cycle + 1);
            }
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
        // one place for every stop criterion: a last row, then out
        let stop = if setup.cyclic && ls.liquefied.is_some() {
            Some("liquefaction")
        } else if setup.cyclic && ls.cycle >= sh.max_cycles {
            Some("cycle_limit")
        } else if !setup.cyclic && g >= sh.target_strain_pct {
            Some("target_strain")
        } else if ls.n >= setup.max_steps {
            Some("step_limit")
        } else {
            None
        };
        if let Some(why) = stop {
            ls.tau_peak = ls.tau_peak.max(ch.tau_kpa.abs());
            record(&mut files, world, device, engine, &ls, &setup, &ch)?;
            stopped = why.to_string();
            break;
        }
        step_with_effects(world, device, engine, &mut effects_list, g, ls.cycle)?;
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
    let ch = channels(world, device, engine, &reference, &effects_list);
    let unbalanced_mean = if ls.ub_n > 0 {
        ls.ub_sum / ls.ub_n as f64
    } else {
        f64::NAN
    };
    let inertial_number =
        quasi_static::inertial_number(setup.rate, setup.d_mean, setup.rho, ls.sigma_v0 * 1e3);
    let mut warnings = Vec::new();
    let floor_pct = 100.0 * quasi_static::UNBALANCED_STRESS_FLOOR;
    if ls.ub_n == 0 && ls.ub_unloaded > 0 {
        warnings.push(format!(
            "unbalanced-force ratio not judged: sigma'_v was below {floor_pct:.0} % of sigma'_v0 \
             at every output row (the specimen liquefied)"
        ));
    } else if unbalanced_mean > quasi_static::UNBALANCED_LIMIT {
        let over = if ls.ub_unloaded > 0 {
            format!(
                " (over the {} output rows with sigma'_v above {floor_pct:.0} % of sigma'_v0; \
                 {} liquefied rows not judged)",
                ls.ub_n, ls.ub_unloaded
            )
        } else {
            String::new()
        };
        warnings.push(format!(
            "mean unbalanced-force ratio {unbalanced_mean:.2e} exceeds the seed's {:.0e}{over}: \
             shear more slowly",
            quasi_static::UNBALANCED_LIMIT
        ));
    }
    if inertial_number > quasi_static::INERTIAL_LIMIT {
        warnings.push(format!(
            "inertial number {inertial_number:.2e} exceeds {:.0e}: not quasi-static",
            quasi_static::INERTIAL_LIMIT
        ));
    }
    if ls.top_bottom > quasi_static::TOP_BOTTOM_LIMIT {
        warnings.push(format!(
            "top and bottom shear stresses differ by up to {:.1} % (seed's limit {:.1} %)",
            100.0 * ls.top_bottom,
            100.0 * quasi_static::TOP_BOTTOM_LIMIT
        ));
    }
    Ok(ShearOutcome {
        height_m: ls.h0,
        sigma_v0_kpa: ls.sigma_v0,
        cycles_to_liquefaction: ls.liquefied,
        stopped_because: stopped,
        gamma_final_pct: ch.gamma_pct,
        tau_peak_kpa: ls.tau_peak,
        unbalanced_mean,
        inertial_number,
        top_bottom: ls.top_bottom,
        warnings,
        effects: names,
    })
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
    gamma_pct: f64,
    cycle: u32,
) -> Result<()> {
    if !effects_list.is_empty() {
        let mut ctx = RunCtx {
            world,
            device,
            neighbours: &engine.neighbours,
            stage: Stage::Shear,
            gamma_pct,
            cycle,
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

/// The error of a step that failed in `stage`.
fn stopped(stage: &'static str) -> impl Fn(crate::engine::StepError) -> anyhow::Error {
    move |e| anyhow::Error::new(e).context(format!("the {stage} stage stopped"))
}

/// Format version of checkpoint files; a file of another version is refused. Bump it with
/// every change to what a checkpoint holds (3: the shear loop counts its unloaded rows; 4:
/// a slot's force and its contact state are kept apart; 5: bodies keep their dashpot
/// coefficient, servos whether they count it; 6: a pair slot keeps only its second particle's
/// share of the output).
pub const CHECKPOINT_FORMAT: u32 = 6;
const CHECKPOINT_MAGIC: &str = "sheardem-checkpoint";

/// State of one wall in a checkpoint (its shape comes from the scenario).
#[derive(serde::Serialize, serde::Deserialize)]
struct WallState {
    translation: [f64; 3],
    rotation: [f64; 4],
    velocity: Vec3,
    angular_velocity: Vec3,
    force: Vec3,
    moment: Vec3,
    stiffness: f64,
    contacts: u32,
    normal_sum: f64,
}

/// State of one body in a checkpoint.
#[derive(serde::Serialize, serde::Deserialize)]
struct BodyState {
    walls: Vec<u16>,
    mass_kg: f64,
    drive: [Drive; 3],
    applied_force: Vec3,
    force: Vec3,
    moment: Vec3,
    stiffness: f64,
    damping: f64,
    velocity: Vec3,
    displacement: Vec3,
}

/// The first fields of every checkpoint, whatever its format.
#[derive(serde::Deserialize)]
struct CheckpointHead {
    magic: String,
    format: u32,
}

/// Everything a consolidated specimen needs beyond what its scenario rebuilds.
#[derive(serde::Serialize, serde::Deserialize)]
struct Checkpoint {
    /// [`CheckpointHead`]'s two fields come first.
    magic: String,
    format: u32,
    fingerprint: String,
    seed: u64,
    best_mu: f64,
    tries: usize,
    warnings: Vec<String>,
    elapsed_s: f64,
    coordination: f64,
    void_ratio: f64,
    rows: Vec<[f64; 5]>,
    notes: Vec<String>,
    particles: Particles,
    walls: Vec<WallState>,
    /// Contact models as they were (effects may change friction during shear).
    interactions: crate::engine::Interactions,
    gravity: Vec3,
    dt: f64,
    time: f64,
    steps: u64,
    local_damping: f64,
    glue_velocity: Vec<Vec3>,
    bodies: Vec<BodyState>,
    lateral: Vec<usize>,
    neighbours: crate::engine::Neighbours,
    primed: bool,
    /// Where the shear stage stood (a checkpoint taken during shear).
    shear: Option<ShearLoop>,
}

impl ConsolidatedSpecimen {
    /// Write the specimen to `path` atomically (temporary file, fsync, rename). `fingerprint`
    /// identifies the scenario and its overrides; [`ConsolidatedSpecimen::load`] checks it.
    pub fn save(&self, path: &Path, fingerprint: &str) -> Result<()> {
        let s = &self.state;
        self.save_state(path, fingerprint, &s.world, &s.device, &s.engine, None)
    }

    /// Write a checkpoint of this specimen's run at another state (a shear stage under way,
    /// with where its loop stands).
    pub(crate) fn save_state(
        &self,
        path: &Path,
        fingerprint: &str,
        w: &World,
        device: &Device,
        engine: &Engine,
        shear: Option<&ShearLoop>,
    ) -> Result<()> {
        let s = &self.state;
        let ck = Checkpoint {
            magic: CHECKPOINT_MAGIC.into(),
            format: CHECKPOINT_FORMAT,
            fingerprint: fingerprint.into(),
            seed: self.seed,
            best_mu: self.best_mu,
            tries: self.tries,
            warnings: self.warnings.clone(),
            elapsed_s: self.elapsed_s,
            coordination: self.coordination,
            void_ratio: s.void_ratio,
            rows: s.rows.clone(),
            notes: s.notes.clone(),
            particles: w.particles.clone(),
            walls: w
                .walls
                .walls
                .iter()
                .map(|x| WallState {
                    translation: [
                        x.pose.translation.x,
                        x.pose.translation.y,
                        x.pose.translation.z,
                    ],
                    rotation: [
                        x.pose.rotation.x,
                        x.pose.rotation.y,
                        x.pose.rotation.z,
                        x.pose.rotation.w,
                    ],
                    velocity: x.velocity,
                    angular_velocity: x.angular_velocity,
                    force: x.force,
                    moment: x.moment,
                    stiffness: x.stiffness,
                    contacts: x.contacts,
                    normal_sum: x.normal_sum,
                })
                .collect(),
            interactions: w.interactions.clone(),
            gravity: w.gravity,
            dt: w.dt,
            time: w.time,
            steps: w.steps,
            local_damping: w.local_damping,
            glue_velocity: w.glue_velocity.clone(),
            bodies: device
                .bodies
                .bodies
                .iter()
                .map(|b| BodyState {
                    walls: b.walls.iter().map(|x| x.0).collect(),
                    mass_kg: b.mass_kg,
                    drive: b.drive,
                    applied_force: b.applied_force,
                    force: b.force,
                    moment: b.moment,
                    stiffness: b.stiffness,
                    damping: b.damping,
                    velocity: b.velocity,
                    displacement: b.displacement,
                })
                .collect(),
            lateral: device.lateral.clone(),
            neighbours: engine.neighbours.clone(),
            primed: engine.is_primed(),
            shear: shear.cloned(),
        };
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d)?;
        }
        let bytes = bincode::serialize(&ck).context("cannot encode the checkpoint")?;
        write_atomic(path, &bytes)
    }

    /// Read a checkpoint written by [`ConsolidatedSpecimen::save`] for the same scenario.
    pub fn load(
        sc: ShearScenario,
        scenario_dir: &Path,
        path: &Path,
        fingerprint: &str,
    ) -> Result<Self> {
        Ok(Self::load_any(sc, scenario_dir, path, fingerprint)?.0)
    }

    /// Read a checkpoint, consolidated or taken during shear (then with where the shear loop
    /// stood).
    pub(crate) fn load_any(
        sc: ShearScenario,
        scenario_dir: &Path,
        path: &Path,
        fingerprint: &str,
    ) -> Result<(Self, Option<ShearLoop>)> {
        let bytes = std::fs::read(path)
            .with_context(|| format!("cannot read checkpoint {}", path.display()))?;
        let damaged = |e: bincode::Error| {
            anyhow::anyhow!(
                "{} is damaged or not a sheardem checkpoint ({e})",
                path.display()
            )
        };
        // the head first: a file of another format has another layout after it, and must be
        // refused for its format, not reported as damaged
        let head: CheckpointHead = bincode::deserialize(&bytes).map_err(damaged)?;
        if head.magic != CHECKPOINT_MAGIC {
            bail!("{} is not a sheardem checkpoint", path.display());
        }
        if head.format != CHECKPOINT_FORMAT {
            bail!(
                "{} has checkpoint format {}, this build reads format {CHECKPOINT_FORMAT}; run again without --resume",
                path.display(),
                head.format
            );
        }
        let ck: Checkpoint = bincode::deserialize(&bytes).map_err(damaged)?;
        if ck.fingerprint != fingerprint {
            bail!(
                "{} was written for another scenario, seed or --set overrides; run again without --resume or with the same arguments",
                path.display()
            );
        }
        let st = stages(sc, scenario_dir, ck.seed)?;
        let (mut world, mut device) = st.initial(1.0)?;
        if world.particles.len() != ck.particles.len()
            || world.walls.len() != ck.walls.len()
            || device.bodies.bodies.len() != ck.bodies.len()
        {
            bail!(
                "{} does not match the scenario's specimen or device",
                path.display()
            );
        }
        world.interactions = ck.interactions;
        world.particles = ck.particles;
        for (w, s) in world.walls.walls.iter_mut().zip(ck.walls) {
            w.pose.translation = parry3d_f64::math::Vector::new(
                s.translation[0],
                s.translation[1],
                s.translation[2],
            );
            w.pose.rotation = parry3d_f64::math::Rotation::from_xyzw(
                s.rotation[0],
                s.rotation[1],
                s.rotation[2],
                s.rotation[3],
            );
            w.velocity = s.velocity;
            w.angular_velocity = s.angular_velocity;
            w.force = s.force;
            w.moment = s.moment;
            w.stiffness = s.stiffness;
            w.contacts = s.contacts;
            w.normal_sum = s.normal_sum;
        }
        world.gravity = ck.gravity;
        world.dt = ck.dt;
        world.time = ck.time;
        world.steps = ck.steps;
        world.local_damping = ck.local_damping;
        world.glue_velocity = ck.glue_velocity;
        for (b, s) in device.bodies.bodies.iter_mut().zip(ck.bodies) {
            b.walls = s.walls.into_iter().map(crate::engine::WallId).collect();
            b.mass_kg = s.mass_kg;
            b.drive = s.drive;
            b.applied_force = s.applied_force;
            b.force = s.force;
            b.moment = s.moment;
            b.stiffness = s.stiffness;
            b.damping = s.damping;
            b.velocity = s.velocity;
            b.displacement = s.displacement;
        }
        device.bodies.sync_mirror();
        device.lateral = ck.lateral;
        let mut engine = Engine::from_parts(st.built.broadphase, ck.neighbours, ck.primed);
        engine.guard = st.sc.guard()?;
        Ok((
            Self {
                stages: st,
                state: Consolidated {
                    world,
                    device,
                    engine,
                    void_ratio: ck.void_ratio,
                    rows: ck.rows,
                    notes: ck.notes,
                },
                seed: ck.seed,
                best_mu: ck.best_mu,
                tries: ck.tries,
                warnings: ck.warnings,
                elapsed_s: ck.elapsed_s,
                coordination: ck.coordination,
            },
            ck.shear,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::next_friction;

    #[test]
    fn void_ratio_targeting_never_repeats_a_preparation() {
        // B-4's quick twin: the interpolation between the closest tries on each side of 0.73
        // proposed 0.0098 twice; the second time it must halve the bracket instead
        let mut tried = vec![(0.1, 0.7542), (0.05, 0.7444), (0.0, 0.7265)];
        let m = next_friction(&tried, 0.73);
        assert!((m - 0.0098).abs() < 2e-4, "{m}");
        tried.push((m, 0.7234));
        let again = next_friction(&tried, 0.73);
        assert!((again - 0.5 * (m + 0.05)).abs() < 1e-12, "{again}");
        // a fresh bracket still interpolates
        let m = next_friction(&[(0.0, 0.70), (0.1, 0.74)], 0.72);
        assert!((m - 0.05).abs() < 1e-12, "{m}");
    }
}
