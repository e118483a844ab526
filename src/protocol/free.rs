//! Running a free-form problem: steps to the end time, snapshots of particles and contacts.
use crate::engine::energy::energy;
use crate::engine::Engine;
use crate::output::{num, write_atomic, CsvOut};
use crate::scenario::free::FreeProblem;
use crate::Result;
use serde_json::json;
use std::path::Path;
use std::time::Instant;

/// Result of a free-form run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FreeSummary {
    /// Number of particles.
    pub particles: usize,
    /// Steps run.
    pub steps: u64,
    /// Wall-clock seconds.
    pub wall_s: f64,
    /// Why the run ended.
    pub stopped_because: String,
    /// Total energy at the start (J).
    pub energy_initial_j: f64,
    /// Total energy at the end (J).
    pub energy_final_j: f64,
    /// Neighbour-list builds.
    pub neighbour_builds: u64,
    /// The build that made the run ([`crate::build_id::build_id`]).
    pub sheardem: String,
}

/// Run `problem`, writing `particles.csv`, `contacts.csv` and `summary.json` in `dir`.
pub fn run(mut problem: FreeProblem, dir: &Path) -> Result<FreeSummary> {
    let start = Instant::now();
    let mut engine = Engine::new(problem.broadphase, problem.skin);
    engine.guard = problem.guard;
    engine.prime(&mut problem.world);
    let mut particles = CsvOut::create(
        &dir.join("particles.csv"),
        &[
            "time_s", "id", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s",
            "wy_rad_s", "wz_rad_s",
        ],
    )?;
    let mut contacts = CsvOut::create(
        &dir.join("contacts.csv"),
        &["time_s", "i", "j", "overlap_m", "fn_n", "ft_n"],
    )?;
    let e0 = energy(
        &problem.world.particles,
        &engine.neighbours,
        &problem.world.interactions,
        problem.world.gravity,
    )
    .total();
    let total_steps = (problem.end_time / problem.world.dt).round() as u64;
    let every = ((problem.output_interval / problem.world.dt).round() as u64).max(1);
    snapshot(&problem, &engine, &mut particles, &mut contacts)?;
    for s in 1..=total_steps {
        let world = &mut problem.world;
        engine.step(world, &mut ())?;
        if s % every == 0 || s == total_steps {
            snapshot(&problem, &engine, &mut particles, &mut contacts)?;
        }
    }
    engine.check_finite(&problem.world)?;
    particles.finish()?;
    contacts.finish()?;
    let e1 = energy(
        &problem.world.particles,
        &engine.neighbours,
        &problem.world.interactions,
        problem.world.gravity,
    )
    .total();
    let summary = FreeSummary {
        particles: problem.world.particles.len(),
        steps: problem.world.steps,
        wall_s: start.elapsed().as_secs_f64(),
        stopped_because: "end_time".into(),
        energy_initial_j: e0,
        energy_final_j: e1,
        neighbour_builds: engine.neighbours.builds,
        sheardem: crate::build_id::build_id().to_string(),
    };
    write_atomic(
        &dir.join("summary.json"),
        serde_json::to_string_pretty(&json!(summary))?.as_bytes(),
    )?;
    Ok(summary)
}

fn snapshot(
    problem: &FreeProblem,
    engine: &Engine,
    particles: &mut CsvOut,
    contacts: &mut CsvOut,
) -> Result<()> {
    let w = &problem.world;
    let p = &w.particles;
    let t = num(w.time);
    for i in 0..p.len() {
        let (x, v, o) = (p.pos[i], p.vel[i], p.omega[i]);
        particles.row([
            t.clone(),
            i.to_string(),
            num(x.x),
            num(x.y),
            num(x.z),
            num(v.x),
            num(v.y),
            num(v.z),
            num(o.x),
            num(o.y),
            num(o.z),
        ])?;
    }
    let nb = &engine.neighbours;
    for (s, o) in nb.pair_contact.iter().enumerate() {
        if o.overlap > 0.0 {
            contacts.row([
                t.clone(),
                nb.pi[s].to_string(),
                nb.pj[s].to_string(),
                num(o.overlap),
                num(o.normal),
                num(o.tangential()),
            ])?;
        }
    }
    for (s, o) in nb.wall_contact.iter().enumerate() {
        if o.overlap > 0.0 {
            contacts.row([
                t.clone(),
                nb.wp[s].to_string(),
                format!("wall:{}", w.walls.walls[nb.ww[s] as usize].name),
                num(o.overlap),
                num(o.normal),
                num(o.tangential()),
            ])?;
        }
    }
    Ok(())
}
