//! sheardem: a discrete-element virtual laboratory for the constant-volume stacked-ring simple
//! shear test of granular soils.
//!
//! The pipeline, one module per stage:
//!
//! - [`engine`]: particles, walls, broad phase, contacts, force stage, integration, one step;
//! - [`device`]: the device's parts (planes, caps, rings) as Parry shapes and the bodies that
//!   carry them;
//! - [`scenario`]: TOML scenario files and their validation;
//! - [`output`]: CSV files and run summaries;
//! - [`bench`]: the `ringpack` benchmark.
//!
//! Contact laws themselves live in the `contact` crate; this crate only evaluates them.

// Validations are written `!(x > 0.0)` on purpose: a NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bench;
pub mod device;
pub mod effects;
pub mod engine;
pub mod lab;
pub mod measure;
pub mod output;
pub mod protocol;
pub mod report;
pub mod scenario;
pub mod specimen;

/// Three-vector of f64, the type of every position, velocity and force.
pub type Vec3 = nalgebra::Vector3<f64>;
