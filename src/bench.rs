//! The `ringpack` benchmark (CONTRACT.md "Benchmark"): a settled bed of 10,636 chrome-steel
//! spheres in a frictionless cylinder on a floor, Hertz-Mindlin with restitution 0.9, timed
//! over N steps of 1e-6 s, the set-up of the LIGGGHTS and LAMMPS inputs in `benches/peers/`.
use crate::engine::{BroadPhaseKind, Engine, Particles, Wall, WallSet, World};
use crate::error::{bail, Context, Result};
use crate::scenario::common::{ContactSpec, WallContact};
use crate::shapes::RingShape;
use crate::Vec3;
use contact::Material;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::shape::SharedShape;
use std::path::Path;
use std::time::Instant;

/// Cylinder radius of the benchmark (m).
pub const CYLINDER_RADIUS: f64 = 0.15375;

/// Benchmark figures, as `--json` prints them.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchReport {
    /// Spheres.
    pub particles: usize,
    /// Timed steps.
    pub steps: u64,
    /// Overlapping sphere-sphere pairs at the end.
    pub contacts: usize,
    /// Seconds for the timed steps.
    pub wall_s: f64,
    /// wall_s / (steps x particles), in microseconds.
    pub us_per_particle_step: f64,
    /// contacts x steps / wall_s.
    pub contact_updates_per_s: f64,
    /// Broad phase used.
    pub broadphase: String,
    /// Threads used.
    pub threads: usize,
    /// Sphere-sphere pairs in the Verlet list.
    pub neighbour_pairs: usize,
    /// Neighbour-list builds during the timed steps.
    pub rebuilds: u64,
    /// Seconds per stage: integrate, neighbours, contacts, gather.
    pub stage_s: [f64; 4],
    /// Engine state per particle in bytes: its arrays and its share of the list indexes.
    pub bytes_per_particle: usize,
    /// Engine state per sphere-sphere list slot (a potential contact) in bytes: the pair,
    /// its history, its last output and its place in the gather's index.
    pub bytes_per_pair: usize,
}

/// Bytes of engine state per particle and per sphere-sphere list slot (see [`BenchReport`]),
/// from the lengths of the live arrays.
pub fn state_bytes(world: &World, nb: &crate::engine::Neighbours) -> (usize, usize) {
    let n = world.particles.len().max(1);
    let lists = nb.bytes();
    (
        (world.particles.bytes() + lists.per_particle) / n,
        lists.pairs / nb.pi.len().max(1),
    )
}

/// Read an `x y z radius ...` file (one header line; extra columns ignored).
pub fn read_xyzr(path: &Path) -> Result<Vec<(Vec3, f64)>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read packing {}", path.display()))?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if n == 0 || line.is_empty() || line.starts_with('#') {
            continue;
        }
        let v: Vec<f64> = line
            .split_whitespace()
            .take(4)
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{}: line {}: not a number", path.display(), n + 1))?;
        if v.len() < 4 || v.iter().any(|x| !x.is_finite()) {
            bail!(
                "{}: line {}: expected finite x y z radius",
                path.display(),
                n + 1
            );
        }
        if v[3] <= 0.0 {
            bail!(
                "{}: line {}: radius {} must be positive",
                path.display(),
                n + 1,
                v[3]
            );
        }
        out.push((Vec3::new(v[0], v[1], v[2]), v[3]));
    }
    if out.is_empty() {
        bail!("{}: no spheres", path.display());
    }
    Ok(out)
}

/// The benchmark's spheres as every timing of them uses them: read, then numbered along a
/// Morton curve of cells about a diameter wide (as the generators number theirs).
pub fn read_ringpack(path: &Path) -> Result<Vec<(Vec3, f64)>> {
    let mut spheres = read_xyzr(path)?;
    crate::engine::particles::sort_spatially(&mut spheres, |s| s.0, 0.0096);
    Ok(spheres)
}

/// The benchmark's world: spheres at rest, cylinder, floor, gravity, dt = 1e-6 s.
pub fn ringpack_world(spheres: &[(Vec3, f64)]) -> Result<World> {
    let steel = Material::new(199.936e9, 0.28, 7830.0)?;
    let mut particles = Particles::default();
    for (x, r) in spheres {
        particles.push(*x, *r, steel.density_kg_m3, 0);
    }
    let mut walls = WallSet::default();
    let top = spheres.iter().map(|(x, r)| x.z + r).fold(0.0, f64::max);
    let half = 0.5 * top + 0.05;
    let ring = RingShape {
        inner_radius: CYLINDER_RADIUS,
        outer_radius: CYLINDER_RADIUS + 0.01,
        half_height: half,
    };
    walls.push(Wall::new(
        "cylinder",
        SharedShape::new(ring),
        Pose::from_translation(Vector::new(0.0, 0.0, half - 0.05)),
        0,
    ));
    walls.push(Wall::new(
        "floor",
        SharedShape::halfspace(Vector::Z),
        Pose::IDENTITY,
        0,
    ));
    // the peers' inputs give restitution 0.9 in LIGGGHTS' Tsuji convention; the same ratios
    // here, so that the three codes integrate the same dashpots
    let beta = contact::Dashpot::ratio_for_restitution_hertz(0.9)?;
    let spec = ContactSpec {
        friction: 0.096,
        normal_damping_ratio: Some(beta),
        shear_damping_ratio: Some(beta),
        ..ContactSpec::default()
    };
    let interactions = spec.interactions(
        &[steel],
        &[
            WallContact {
                material: 0,
                friction: 0.0,
            },
            WallContact {
                material: 0,
                friction: 0.125,
            },
        ],
    )?;
    Ok(World::new(particles, walls, interactions, 1e-6).with_gravity(Vec3::new(0.0, 0.0, -9.81)))
}

/// Run the benchmark: load, prime (untimed), time `steps` steps.
pub fn ringpack(path: &Path, steps: u64, kind: BroadPhaseKind, skin: f64) -> Result<BenchReport> {
    let spheres = read_ringpack(path)?;
    let mut world = ringpack_world(&spheres)?;
    let mut engine = Engine::new(kind, skin);
    engine.prime(&mut world);
    engine.times = Default::default();
    let builds0 = engine.neighbours.builds;
    let t = Instant::now();
    for _ in 0..steps {
        engine.step(&mut world, &mut ())?;
    }
    let wall_s = t.elapsed().as_secs_f64();
    engine.check_finite(&world)?;
    let contacts = engine.contact_count();
    let n = world.particles.len();
    let ts = engine.times;
    let bytes = state_bytes(&world, &engine.neighbours);
    Ok(BenchReport {
        particles: n,
        steps,
        contacts,
        wall_s,
        us_per_particle_step: wall_s / (steps as f64 * n as f64) * 1e6,
        contact_updates_per_s: contacts as f64 * steps as f64 / wall_s,
        broadphase: engine.broad_phase.name().into(),
        threads: rayon::current_num_threads(),
        neighbour_pairs: engine.neighbours.pi.len(),
        rebuilds: engine.neighbours.builds - builds0,
        stage_s: [
            ts.integrate.as_secs_f64(),
            ts.neighbours.as_secs_f64(),
            ts.contacts.as_secs_f64(),
            ts.gather.as_secs_f64(),
        ],
        bytes_per_particle: bytes.0,
        bytes_per_pair: bytes.1,
    })
}
