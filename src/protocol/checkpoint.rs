//! Checkpoints: a consolidated specimen, or a shear stage under way, written atomically and
//! read back so that a resumed run writes the same bytes as an uninterrupted one.
use super::consolidate::Consolidated;
use super::consolidate::ConsolidatedSpecimen;
use super::prepare::stages;
use super::shear_state::ShearLoop;
use crate::device::{Device, Drive};
use crate::engine::{Engine, Particles, World};
use crate::error::{bail, Context, Result};
use crate::output::write_atomic;
use crate::scenario::shear::ShearScenario;
use crate::Vec3;
use std::path::Path;

/// Format version of checkpoint files; a file of another version is refused. Bump it with
/// every change to what a checkpoint holds (3: the shear loop counts its unloaded rows; 4:
/// a slot's force and its contact state are kept apart; 5: bodies keep their dashpot
/// coefficient, servos whether they count it; 6: a pair slot keeps only its second particle's
/// share of the output; 7: what the radius expansion went through; 8: the build that wrote
/// it).
pub const CHECKPOINT_FORMAT: u32 = 8;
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
    /// [`crate::build_id::build_id`] of the build that wrote it: only that build goes on
    /// from it byte for byte.
    build: String,
    seed: u64,
    best_mu: f64,
    tries: usize,
    warnings: Vec<String>,
    elapsed_s: f64,
    coordination: f64,
    void_ratio: f64,
    rows: Vec<[f64; 5]>,
    notes: Vec<String>,
    expansion: super::prepare::ExpansionStats,
    particles: Particles,
    walls: Vec<WallState>,
    /// Contact models as they were (effects may change friction during shear).
    interactions: crate::engine::Interactions,
    gravity: Vec3,
    mass_scaling: f64,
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
            build: crate::build_id::build_id().into(),
            seed: self.seed,
            best_mu: self.best_mu,
            tries: self.tries,
            warnings: self.warnings.clone(),
            elapsed_s: self.elapsed_s,
            coordination: self.coordination,
            void_ratio: s.void_ratio,
            rows: s.rows.clone(),
            notes: s.notes.clone(),
            expansion: s.expansion,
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
            mass_scaling: w.mass_scaling,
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
        let ck = read_checkpoint(path, fingerprint)?;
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
        world.mass_scaling = ck.mass_scaling;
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
                    expansion: ck.expansion,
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

/// Read the checkpoint at `path` and check that it is one, of this format, written by this
/// build for `fingerprint`; each refusal names the file and what to do.
fn read_checkpoint(path: &Path, fingerprint: &str) -> Result<Checkpoint> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("cannot read checkpoint {}", path.display()))?;
    let damaged = |e: bincode::Error| {
        crate::input_error!(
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
    if ck.build != crate::build_id::build_id() {
        bail!(
            "{} was written by {}, and this is {}: only the build that wrote a checkpoint goes on from it \
             as an uninterrupted run would; run again without --resume, or resume with that build",
            path.display(),
            ck.build,
            crate::build_id::build_id()
        );
    }
    Ok(ck)
}
