//! sheardem: a discrete-element virtual laboratory for the constant-volume stacked-ring simple
//! shear test of granular soils.
//!
//! The pipeline, one module per stage, in the order a run goes through them:
//!
//! - [`scenario`]: TOML scenario files, strict, with `--set` overrides;
//! - [`specimen`]: which grains (radius, rolling resistance) and where they start;
//! - [`shapes`]: the parts' shapes (cap disc, ring, plane, box wall) for Parry, and the
//!   dispatcher of sphere-part contact queries;
//! - [`device`]: a library of rigid parts (planes, caps, rings, boxes) as Parry shapes and the
//!   kinematic bodies that carry them, with their servos;
//! - [`engine`]: particles, walls, broad phase, contacts, force stage, integration, one step;
//! - [`effects`]: physical effects that hook into the run through one trait (LAMMPS fixes);
//! - [`protocol`]: the stages of a test (prepare, consolidate, shear);
//! - [`measure`]: what the laboratory sees at the boundaries, measurement spheres,
//!   quasi-static checks;
//! - [`output`]: CSV tables, VTK snapshots and summaries, written atomically;
//! - [`lab`]: the lab workflow (measured data, synth, compare, diagnose, calibrate);
//! - [`report`]: one self-contained HTML page of a run or a diagnosis;
//! - [`table`]: strict reading of the CSV tables users hand in;
//! - [`bench`](mod@bench): the `ringpack` benchmark;
//! - [`build_id`](mod@build_id): which build made a run.
//!
//! Contact laws themselves live in the `contact` crate; this crate only evaluates them.

// Validations are written `!(x > 0.0)` on purpose: a NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bench;
pub mod build_id;
pub mod device;
pub mod effects;
pub mod engine;
pub mod error;
pub mod lab;
pub mod measure;
pub mod output;
pub mod protocol;
pub mod report;
pub mod scenario;
pub mod shapes;
pub mod specimen;
pub mod table;
pub mod validation;

pub use error::{Error, Result};

/// Three-vector of f64, the type of every position, velocity and force.
pub type Vec3 = nalgebra::Vector3<f64>;
