//! The commands, one module per family; `main.rs` parses the arguments and dispatches here.
pub(crate) mod calibrated;
pub(crate) mod joint;
pub(crate) mod lab;
pub(crate) mod run;
pub(crate) mod study;
pub(crate) mod tools;
pub(crate) mod validate;
