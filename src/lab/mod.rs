//! The lab workflow: measured data, synthetic measurements from a run, and the comparison
//! that says how far a simulation is from the laboratory and where.
//!
//! - [`measured`]: the measured-data CSV and its JSON sidecar, read strictly;
//! - [`synth`]: what a laboratory would have logged, from a run's `shear.csv`;
//! - [`compare`]: one scale-free error, per-channel errors, features, and `fails_at`.
pub mod compare;
pub mod measured;
pub mod synth;
