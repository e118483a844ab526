//! Stage 2, consolidation (seed 3.3), and the void-ratio targeting around stages 1 and 2:
//! with a target void ratio, the preparation is repeated with another preparation friction
//! until the consolidated void ratio is within tolerance, or the closest is kept and
//! reported. [`ConsolidatedSpecimen`] is what every shear run starts from.
use super::increment_budget::{Budget, Judged};
use super::prepare::{self, ExpansionStats, Stages};
use super::progress::Progress;
use crate::device::{Device, Drive, Servo, ServoLaw};
use crate::engine::{timestep, Engine, World};
use crate::error::{bail, Result};
use crate::measure::boundary;
use crate::measure::fabric::{self, Fabric};
use crate::measure::quasi_static;
use crate::output::{num, CsvOut};
use crate::scenario::shear::ShearScenario;
use std::path::Path;
use std::time::Instant;

/// Result of one preparation + consolidation.
pub(crate) struct Consolidated {
    pub world: World,
    pub device: Device,
    pub engine: Engine,
    pub void_ratio: f64,
    pub rows: Vec<[f64; 5]>,
    pub notes: Vec<String>,
    pub expansion: ExpansionStats,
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
            expansion: self.expansion,
        }
    }
}

/// The grains grown to full size in the generation volume, with no grain friction (the
/// parts' is the device's, where a twin keeps it): what each try of the void-ratio targeting
/// starts from, since nothing in it depends on the preparation friction the tries search (a try that misses its target costs its settling
/// and consolidation, not another radius expansion).
struct Expanded {
    world: World,
    device: Device,
    engine: Engine,
    stats: ExpansionStats,
}

impl Expanded {
    fn new(st: &Stages, progress: &mut Progress) -> Result<Self> {
        let sc = &st.sc;
        let (mut world, mut device) = st.initial(sc.preparation.initial_radius_fraction)?;
        let mut engine = Engine::new(st.built.broadphase, prepare::skin(sc, &st.grains));
        engine.guard = sc.guard()?;
        let stats = prepare::expand(st, &mut world, &mut device, &mut engine, progress)?;
        Ok(Self {
            world,
            device,
            engine,
            stats,
        })
    }
}

/// One preparation and consolidation at preparation friction `mu_prep`, from the expanded
/// packing.
fn prepare_and_consolidate(
    st: &Stages,
    expanded: &Expanded,
    mu_prep: f64,
    progress: &mut Progress,
) -> Result<Consolidated> {
    let mut world = expanded.world.clone();
    let mut device = expanded.device.clone();
    let mut engine = expanded.engine.fork();
    prepare::settle(st, mu_prep, &mut world, &mut device, &mut engine, progress)?;
    let (rows, notes) = servo(st, &mut world, &mut device, &mut engine, progress)?;
    let void_ratio = boundary::void_ratio(&world, &device, st.solid);
    Ok(Consolidated {
        world,
        device,
        engine,
        void_ratio,
        rows,
        notes,
        expansion: expanded.stats,
    })
}

/// Stage 2, consolidation: the top cap's servo loads the bed to sigma'_v0 in increments with
/// the preparation friction, then holds it while the working friction and mu_r replace the
/// preparation values, so that the shear stage starts from equilibrium with its own
/// parameters. Returns the rows of consolidation.csv and notes on increments that ended short.
fn servo(
    st: &Stages,
    world: &mut World,
    device: &mut Device,
    engine: &mut Engine,
    progress: &mut Progress,
) -> Result<(Vec<[f64; 5]>, Vec<String>)> {
    let sc = &st.sc;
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
    let mut chattered = false;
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
        let inc = Increment { k, last, target };
        notes.extend(hold_increment(
            st, world, device, engine, progress, inc, &mut rows,
        )?);
        if !chattered {
            if let Some(note) = chatter_note(world, device, engine, k) {
                notes.push(note);
                chattered = true;
            }
        }
    }
    Ok((rows, notes))
}

/// A note when the cap's contacts, at the end of increment `k`, give the dashpot share of
/// the servo's loop gain, c / (k dt), beyond what a servo on PFC's scale stands: it then
/// overshoots every step and chatters at its speed limit (the full-size steel A-1 with
/// restitution 0.9 held its first increment 5 % above the target for 200,000 steps so).
fn chatter_note(world: &World, device: &Device, engine: &Engine, k: usize) -> Option<String> {
    super::servo_chatter(
        (world, device, engine),
        (device.top_cap, 2),
        &format!(
            "consolidation increment {k}: the cap contacts' dashpots give the servo's loop gain"
        ),
        "consolidation.servo_dashpots",
    )
}

/// One load increment of the consolidation servo.
#[derive(Debug, Clone, Copy)]
struct Increment {
    /// Its number, from 1; the last is the hold at the working friction.
    k: usize,
    /// Whether it is the hold at the working friction.
    last: bool,
    /// The cap force it loads to (N).
    target: f64,
}

/// Step until the top cap's servo holds `inc.target`: the rows of consolidation.csv as it
/// goes, and a note when it ends close to the target at its budget.
fn hold_increment(
    st: &Stages,
    world: &mut World,
    device: &mut Device,
    engine: &mut Engine,
    progress: &mut Progress,
    inc: Increment,
    rows: &mut Vec<[f64; 5]>,
) -> Result<Option<String>> {
    let c = &st.sc.consolidation;
    let Increment { k, last, target } = inc;
    let area = device.area_m2;
    let top = device.top_cap;
    let every = (c.max_steps_per_increment / c.output_rows.max(1)).max(1);
    // reached when the mean force over a window of hold_steps is within tolerance (the
    // instantaneous force fluctuates with every rearrangement)
    let mut window = 0.0;
    let mut budget = Budget::new(c.max_steps_per_increment);
    let mut done = false;
    let mut n = 0;
    loop {
        engine
            .step(world, &mut device.bodies)
            .map_err(super::stopped("consolidation"))?;
        n += 1;
        let fz = device.bodies.bodies[top].force.z;
        window += fz;
        budget.step(n, fz);
        if n % c.hold_steps.max(1) == 0 {
            let mean = window / c.hold_steps.max(1) as f64;
            done = ((mean - target) / target).abs() < c.tolerance;
            budget.window(n, mean >= 0.1 * target);
            window = 0.0;
        }
        if n % every == 0 || done {
            let h = boundary::height(world, device);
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
            return Ok(None);
        }
        if n >= budget.limit() {
            let kpa = |f: f64| f / area / 1e3;
            match budget.judge(n, fz, target, 10.0 * c.tolerance) {
                Judged::Extended => continue,
                // close enough to go on; the summary says so
                Judged::CloseEnough { force, mean_of } => {
                    return Ok(Some(format!(
                        "consolidation increment {k} ended at {:.1} kPa{} for {:.1} kPa after {n} steps",
                        kpa(force),
                        mean_of.map_or(String::new(), |m| format!(" (the mean of its last {m} steps)")),
                        kpa(target),
                    )))
                }
                Judged::Short { mean, mean_of } => bail!(
                    "consolidation did not reach {:.1} kPa within {n} steps (at {:.1} kPa, the mean of \
                     its last {mean_of} steps); \
                     raise consolidation.max_steps_per_increment or consolidation.servo_gain",
                    kpa(target),
                    kpa(mean),
                ),
            }
        }
    }
}

/// A specimen at the end of consolidation, at equilibrium with the working friction: what
/// every shear run starts from. Several shear runs (probes of a diagnosis, calibration
/// iterations) can share one.
#[derive(Clone)]
pub struct ConsolidatedSpecimen {
    pub(crate) stages: Stages,
    pub(crate) state: Consolidated,
    pub(crate) seed: u64,
    pub(crate) best_mu: f64,
    pub(crate) tries: usize,
    pub(crate) warnings: Vec<String>,
    pub(crate) elapsed_s: f64,
    pub(crate) coordination: f64,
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
    /// What the preparation and consolidation reached (`sheardem prepare`'s `prepare.json`).
    pub fn summary(&self) -> PreparationSummary {
        let sc = &self.stages.sc;
        let c = &sc.consolidation;
        let w = &self.state.world;
        PreparationSummary {
            title: sc.title.clone(),
            seed: self.seed,
            particles: w.particles.len(),
            start_height_m: self.stages.start_height,
            void_ratio_consolidated: self.state.void_ratio,
            void_ratio_target: c.target_void_ratio,
            void_ratio_tolerance: c.void_ratio_tolerance,
            preparation_friction: self.best_mu,
            preparation_tries: self.tries,
            sigma_v_kpa: self.state.device.bodies.bodies[self.state.device.top_cap]
                .force
                .z
                / self.state.device.area_m2
                / 1e3,
            height_m: boundary::height(w, &self.state.device),
            coordination: self.coordination,
            fabric: fabric::fabric(w, &self.state.engine.neighbours),
            expansion: self.state.expansion,
            steps: w.steps,
            wall_s: self.elapsed_s,
            warnings: self.warnings.clone(),
            sheardem: crate::build_id::build_id().to_string(),
        }
    }
}

/// What `sheardem prepare` reports: the specimen at the end of consolidation.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PreparationSummary {
    /// Scenario title.
    pub title: String,
    /// Packing seed.
    pub seed: u64,
    /// Number of spheres.
    pub particles: usize,
    /// Where the top cap started (m).
    pub start_height_m: f64,
    /// Void ratio at the end of consolidation.
    pub void_ratio_consolidated: f64,
    /// Target void ratio, if any.
    pub void_ratio_target: Option<f64>,
    /// Its tolerance.
    pub void_ratio_tolerance: f64,
    /// Preparation friction of the kept preparation.
    pub preparation_friction: f64,
    /// Preparations made.
    pub preparation_tries: usize,
    /// sigma'_v on the top cap at the last step (kPa).
    pub sigma_v_kpa: f64,
    /// Specimen height (m).
    pub height_m: f64,
    /// Mean coordination number.
    pub coordination: f64,
    /// Rattlers, the coordination without them and by size, near contacts.
    pub fabric: Fabric,
    /// The kept preparation's radius expansion.
    pub expansion: ExpansionStats,
    /// Steps of the kept preparation and consolidation.
    pub steps: u64,
    /// Wall-clock seconds of all preparations.
    pub wall_s: f64,
    /// Notes: a generation volume lowered, a missed target, an increment ended short.
    pub warnings: Vec<String>,
    /// The build that made it ([`crate::build_id::build_id`]).
    pub sheardem: String,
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
    let st = prepare::stages(sc, scenario_dir, seed)?;
    consolidate_stages(st, seed, t0, progress)
}

pub(crate) fn consolidate_stages(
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
        sc.simulation.check_timestep(critical)?;
        sc.check_shear_timestep(critical)?;
    }

    // preparation and consolidation, with void-ratio targeting
    let c = &sc.consolidation;
    let mut mu = sc.preparation.friction;
    let mut best: Option<Consolidated> = None;
    let mut best_mu = mu;
    let mut tries = 0;
    let mut tried: Vec<(f64, f64)> = Vec::new();
    let expanded = Expanded::new(&st, progress)?;
    while tries < c.max_tries {
        tries += 1;
        let r = prepare_and_consolidate(&st, &expanded, mu, progress)?;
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
    let mut warnings: Vec<String> = st.start_note.iter().cloned().collect();
    warnings.extend(r.notes.iter().cloned());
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
        // only a secant that rises with the friction, as the void ratio does: a flat or
        // falling one (two noisy tries close together) points the wrong way, to no friction
        if (e1 - e0).abs() > 1e-6 && (m1 - m0).abs() > 1e-9 && (e1 - e0) / (m1 - m0) > 0.0 {
            let m = m1 + (target - e1) * (m1 - m0) / (e1 - e0);
            return m.clamp(0.0, 2.0 * m1.max(m0).max(0.05));
        }
    }
    // every try on one side: beyond the farthest of them, in the direction the target lies
    let frictions = tried.iter().map(|t| t.0);
    if e1 < target {
        (2.0 * frictions.fold(m1, f64::max)).max(0.05)
    } else {
        0.5 * frictions.fold(m1, f64::min)
    }
}

pub(crate) fn write_consolidation(out: &Path, rows: &[[f64; 5]]) -> Result<()> {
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

    #[test]
    fn void_ratio_targeting_never_steps_against_the_friction() {
        // two tries too dense, the second (more friction) a little denser by packing noise:
        // the secant through them falls, and would send the next try to no friction at all
        let m = next_friction(&[(0.2, 0.700), (0.4, 0.695)], 0.74);
        assert!((m - 0.8).abs() < 1e-12, "{m}");
        // two tries too loose, the second (less friction) a little looser
        let m = next_friction(&[(0.4, 0.780), (0.2, 0.790)], 0.74);
        assert!((m - 0.1).abs() < 1e-12, "{m}");
        // a flat response steps on likewise
        let m = next_friction(&[(0.2, 0.700), (0.4, 0.700)], 0.74);
        assert!((m - 0.8).abs() < 1e-12, "{m}");
        // a secant that rises is still followed
        let m = next_friction(&[(0.2, 0.700), (0.4, 0.720)], 0.74);
        assert!((m - 0.6).abs() < 1e-12, "{m}");
    }
}
