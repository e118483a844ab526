//! The lab workflow: measured data, synthetic measurements from a run, and the comparison
//! that says how far a simulation is from the laboratory and where.
//!
//! - [`measured`]: the measured-data CSV and its JSON sidecar, read strictly; [`rings`]:
//!   the ring displacements beside them;
//! - [`synth`]: what a laboratory would have logged, from a run's `shear.csv`;
//! - [`compare`]: one scale-free error, per-channel errors, features, and `fails_at`;
//! - [`probe`]: runs with one more effect, scored against measurements, on the model's
//!   packing or another (`specimens` keeps each packing's consolidated specimen, `runs`
//!   the record of the runs made and the ones an earlier study left);
//! - [`diagnose`]: which effect the model lacks, ranked, the best judged on an ensemble of
//!   packings ([`ensemble`]; `ensemble_runs`: each candidate there at the value the other
//!   packings choose; [`spread`]: the data against the ensemble's spread; `mistakable`: two
//!   candidates the measurements' own packing cannot tell apart);
//! - [`stepwise`]: more than one effect missing: the next diagnosed on top of the first
//!   (`on_top`: its study, on the first one's specimens where the effects act in shear);
//! - [`parabola`]: the parameter estimate from a probed effect's errors;
//! - [`calibrate`]: fit the chosen effect's parameter, with an interval for another packing
//!   (`interval`: from the packings' own estimates and from the scatter between packings;
//!   `student`: the t quantiles and the ensemble's paired test); [`joint`]: two
//!   or more effects, each in turn on top of the others;
//! - [`sweep`]: one scenario over a product of key values and packing seeds;
//! - [`executor`]: where a study's runs go (this machine, or Slurm), with [`slurm`] (a
//!   round of runs as one job array) and [`task`] (what one array task does).
pub mod calibrate;
pub mod compare;
pub mod diagnose;
pub mod distortion;
pub mod ensemble;
mod ensemble_runs;
pub mod executor;
mod interval;
pub mod joint;
pub mod measured;
mod mistakable;
mod on_top;
pub mod parabola;
pub mod plan;
pub mod pool;
pub mod probe;
mod probe_cluster;
mod ranking;
pub mod rings;
mod runs;
mod search;
pub mod slurm;
mod specimens;
pub mod spread;
pub mod stepwise;
mod student;
pub mod sweep;
pub mod synth;
pub mod task;
mod verdict;
