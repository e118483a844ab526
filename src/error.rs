//! The library's error type.
//!
//! Every fallible function of the library returns [`Result`], whose [`Error`] says what kind
//! of failure it is: input that cannot be used (a scenario key, a measured file, an option),
//! a file that cannot be read or written, a run that blew up, a cluster that refused a job.
//! [`Context`] adds what was being done when it failed (`"consolidation.csv"`,
//! `"effects.cap_glue"`), as a chain read outermost first: `preparation: contact.restitution:
//! 0.05 is below ...`; [`Error::kind`] looks through that chain at what failed. The command
//! line wraps these in `anyhow` and prints the chain.
use std::fmt::Display;
use std::path::PathBuf;

/// What went wrong.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Input that cannot be used: a scenario key, a table a user hands in, an option, a
    /// request the model cannot meet. The message names the culprit.
    #[error("{0}")]
    Input(String),
    /// A file could not be read or written.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A TOML file or value that does not parse.
    #[error(transparent)]
    Toml(#[from] toml::de::Error),
    /// A value that cannot be written as TOML.
    #[error(transparent)]
    TomlWrite(#[from] toml::ser::Error),
    /// A JSON file that does not parse or cannot be written.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A CSV file that does not parse or cannot be written.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// A contact-law parameter outside its range.
    #[error(transparent)]
    ContactParam(#[from] contact::ParamError),
    /// A step that failed: non-finite state, runaway, overlap.
    #[error(transparent)]
    Step(#[from] StepError),
    /// A study's executor (local pool or Slurm) that cannot run or refused a job.
    #[error(transparent)]
    Executor(#[from] ExecutorError),
    /// A number that does not parse.
    #[error(transparent)]
    Number(#[from] std::num::ParseFloatError),
    /// A whole number that does not parse.
    #[error(transparent)]
    WholeNumber(#[from] std::num::ParseIntError),
    /// A checkpoint that cannot be encoded or decoded.
    #[error(transparent)]
    Checkpoint(#[from] Box<bincode::ErrorKind>),
    /// Text that could not be formatted.
    #[error(transparent)]
    Format(#[from] std::fmt::Error),
    /// A plot that could not be drawn.
    #[error("plot: {0}")]
    Plot(String),
    /// What was being done when `inner` happened.
    #[error("{context}: {inner}")]
    Context {
        /// What was being done.
        context: String,
        /// What went wrong.
        inner: Box<Error>,
    },
}

/// Why a step failed.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum StepError {
    /// A particle's position, velocity or force is not finite.
    #[error("particle {particle} has a non-finite state at step {step} (t = {time:.6e} s); the timestep is probably too large for the contact stiffness")]
    NonFinite {
        /// Particle id.
        particle: usize,
        /// Step number.
        step: u64,
        /// Simulated time.
        time: f64,
    },
    /// A contact overlaps by more than the guard allows.
    #[error("particle {particle} overlaps {other} by {overlap:.3e} m, {percent:.1} % of its radius (limit {limit:.1} %), at step {step} (t = {time:.6e} s); likely causes: a timestep too large for the contact stiffness, bodies driven into each other too fast, or a radius change too abrupt")]
    Overlap {
        /// Particle id.
        particle: usize,
        /// The other body ("particle 7" or "wall ring3").
        other: String,
        /// Overlap (m).
        overlap: f64,
        /// Overlap over the smaller radius (%).
        percent: f64,
        /// The guard's limit (%).
        limit: f64,
        /// Step number.
        step: u64,
        /// Simulated time.
        time: f64,
    },
    /// A particle moves faster than the guard allows.
    #[error("particle {particle} at ({:.4}, {:.4}, {:.4}) m moves at {speed:.3} m/s (limit {limit:.3} m/s; total kinetic energy {kinetic_j:.3e} J) at step {step} (t = {time:.6e} s); the run is blowing up: likely a timestep too large for the contact stiffness, overlaps made by a radius change, or a wall driven too fast", position.x, position.y, position.z)]
    Runaway {
        /// Particle id.
        particle: usize,
        /// Its position (m).
        position: crate::Vec3,
        /// Its speed (m/s).
        speed: f64,
        /// The guard's limit (m/s).
        limit: f64,
        /// Translational kinetic energy of all particles (J).
        kinetic_j: f64,
        /// Step number.
        step: u64,
        /// Simulated time.
        time: f64,
    },
}

/// What can be wrong with the executor's settings.
#[derive(Debug, thiserror::Error)]
pub enum ExecutorError {
    /// The cluster configuration file cannot be read.
    #[error("cannot read the cluster configuration {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The cluster configuration file is not valid.
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A setting out of its range.
    #[error("{0}")]
    Setting(String),
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An [`Error::Input`] with this message.
    pub fn input(message: impl Display) -> Self {
        Error::Input(message.to_string())
    }

    /// The error under every [`Error::Context`]: what failed, rather than where.
    pub fn kind(&self) -> &Error {
        match self {
            Error::Context { inner, .. } => inner.kind(),
            e => e,
        }
    }

    /// This error with what was being done when it happened.
    pub fn within(self, context: impl Display) -> Self {
        Error::Context {
            context: context.to_string(),
            inner: Box::new(self),
        }
    }
}

/// Adds what was being done to a failure, like `anyhow::Context`.
pub trait Context<T> {
    /// Wrap the error with `context`.
    fn context<C: Display>(self, context: C) -> Result<T>;
    /// Wrap the error with the context `f` gives (evaluated only on failure).
    fn with_context<C: Display, F: FnOnce() -> C>(self, f: F) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context<C: Display>(self, context: C) -> Result<T> {
        self.map_err(|e| e.into().within(context))
    }
    fn with_context<C: Display, F: FnOnce() -> C>(self, f: F) -> Result<T> {
        self.map_err(|e| e.into().within(f()))
    }
}

/// A missing value is an input error that says what is missing.
impl<T> Context<T> for Option<T> {
    fn context<C: Display>(self, context: C) -> Result<T> {
        self.ok_or_else(|| Error::input(context))
    }
    fn with_context<C: Display, F: FnOnce() -> C>(self, f: F) -> Result<T> {
        self.ok_or_else(|| Error::input(f()))
    }
}

/// An [`Error::Input`] from a format string, like `anyhow!`.
#[macro_export]
macro_rules! input_error {
    ($($arg:tt)*) => {
        $crate::error::Error::Input(format!($($arg)*))
    };
}

/// Return an [`Error::Input`] from a format string, like `anyhow::bail!`.
#[macro_export]
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::input_error!($($arg)*).into())
    };
}

/// Return an [`Error::Input`] unless `cond` holds, like `anyhow::ensure!`.
#[macro_export]
macro_rules! ensure {
    ($cond:expr, $($arg:tt)*) => {
        if !($cond) {
            $crate::bail!($($arg)*);
        }
    };
}

pub use crate::{bail, ensure, input_error};

#[cfg(test)]
mod tests {
    use super::*;

    fn read(path: &str) -> Result<String> {
        std::fs::read_to_string(path).with_context(|| format!("{path}: cannot read"))
    }

    #[test]
    fn context_reads_outermost_first_and_keeps_the_kind() {
        let e = read("/nonexistent/sheardem")
            .context("measured data")
            .unwrap_err();
        let text = e.to_string();
        assert!(
            text.starts_with("measured data: /nonexistent/sheardem: cannot read: "),
            "{text}"
        );
        assert!(matches!(e.kind(), Error::Io(_)), "{e:?}");
    }

    #[test]
    fn bail_is_an_input_error_and_a_missing_value_says_what_is_missing() {
        fn check(x: f64) -> Result<f64> {
            ensure!(x > 0.0, "x = {x} must be positive");
            Ok(x)
        }
        let e = check(-1.0).unwrap_err();
        assert!(matches!(e, Error::Input(ref m) if m == "x = -1 must be positive"));
        let e = None::<u8>.context("shear.csv has no rows").unwrap_err();
        assert_eq!(e.to_string(), "shear.csv has no rows");
        assert!(matches!(e.kind(), Error::Input(_)));
    }
}
