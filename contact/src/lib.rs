//! Pure contact laws for soft-sphere discrete-element simulation.
//!
//! This crate knows nothing about geometry, neighbour lists or files: a law receives the
//! kinematics of one contact ([`Kinematics`]) and the contact's history, and returns the
//! forces. The engine owns the history and the geometry.
//!
//! A [`ContactModel`] is composed from one law per slot, evaluated in this order:
//!
//! 1. [`NormalLaw`]: elastic normal force, tangent stiffness and contact radius
//!    (classical [`Hertz`] or [`LinearSpring`]);
//! 2. [`Dashpot`]: viscous normal and shear damping from damping ratios;
//! 3. [`TangentialLaw`]: incremental shear spring rotated into the current contact plane,
//!    with a Coulomb limit ([`Mindlin`] stiffness for Hertz, constant stiffness for linear);
//! 4. [`RollingLaw`]: none, or the bend-only elastic-plastic spring of PFC's `rrlinear`.
//!
//! Any normal law goes with any tangential and any rolling law. Body-level laws that act on a
//! particle rather than on a contact (PFC local damping) live in [`body`].
//!
//! Sign conventions (used everywhere in this crate): the unit normal `n` points from body 1
//! towards body 2; overlap `delta > 0` means contact; `v_rel` is the velocity of body 2 relative
//! to body 1 at the contact point; every force and moment returned is the one acting **on body
//! 1**. Body 2 receives the opposite force and the opposite rolling moment.
#![warn(missing_docs)]

pub mod body;
mod choice;
mod damping;
mod error;
mod kinematics;
mod material;
mod model;
mod normal;
mod rolling;
pub mod stability;
mod tangential;

pub use choice::{NormalChoice, RollingChoice, TangentialChoice};
pub use damping::{Dashpot, Spring};
pub use error::ParamError;
pub use kinematics::{Kinematics, Vec3};
pub use material::Material;
pub use model::{ContactForce, ContactModel, History};
pub use normal::{Hertz, LinearSpring, NormalLaw, NormalModel, NormalResponse};
pub use rolling::{MuRMix, NoRolling, RollingLaw, RollingModel, RollingSpring};
pub use tangential::{LinearShear, Mindlin, TangentialLaw, TangentialModel};
