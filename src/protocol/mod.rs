//! Test protocols: the stages a scenario runs through.
//!
//! - [`free`]: the free-form kind, one stage from t = 0 to the end time.

pub mod free;
