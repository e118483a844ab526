//! Test protocols: the stages a scenario runs through.
//!
//! - [`free`]: the free-form kind, one stage from t = 0 to the end time;
//! - [`shear_test`]: the simple shear test, prepare -> consolidate -> shear;
//! - [`progress`]: progress lines on a terminal.

pub mod free;
pub mod progress;
pub mod shear_test;
