//! Test protocols: the stages a scenario runs through.
//!
//! - [`free`]: the free-form kind, one stage from t = 0 to the end time;
//! - [`prepare`]: stage 1 of the simple shear test, placement, radius expansion, settling;
//! - [`consolidate`]: stage 2, the servo consolidation and the void-ratio targeting (each
//!   increment's step budget in `increment_budget`);
//! - [`shear`]: stage 3, the shear at constant volume, with its output rows;
//! - [`shear_test`]: a whole test as a user runs it, with `summary.json`;
//! - [`checkpoint`]: consolidated and shear-stage checkpoints;
//! - [`progress`]: progress lines on a terminal.

pub mod checkpoint;
pub mod consolidate;
mod cyclic;
pub mod free;
mod increment_budget;
pub mod prepare;
pub mod progress;
pub mod shear;
mod shear_files;
mod shear_state;
pub mod shear_test;

/// The error of a stage whose step failed, naming the stage: every stage's steps go through it.
pub(crate) fn stopped(stage: &'static str) -> impl Fn(crate::engine::StepError) -> crate::Error {
    move |e| crate::Error::from(e).within(format!("the {stage} stage stopped"))
}

/// A warning when the spring-only servo on `axis` of body `body` has contacts whose dashpots
/// give its loop gain a share c/(k dt) beyond the bound it stands (it then overshoots every
/// step and chatters at its speed limit): `what` says whose contacts and which servo, `key`
/// is the scenario key that makes the servo count them.
pub(crate) fn servo_chatter(
    (world, device, engine): (
        &crate::engine::World,
        &crate::device::Device,
        &crate::engine::Engine,
    ),
    (body, axis): (crate::device::BodyId, usize),
    what: &str,
    key: &str,
) -> Option<String> {
    let (share, bound) =
        device
            .bodies
            .dashpot_share_beyond(body, axis, world, &engine.neighbours)?;
    Some(format!(
        "{what} a share c/(k dt) = {share:.2}, beyond the {bound:.2} a servo on the springs' \
         scale stands, so the cap chatters at its speed limit; set {key} = true"
    ))
}
