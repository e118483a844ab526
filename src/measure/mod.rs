//! Measurements: what the laboratory sees at the boundaries ([`boundary`]) and the
//! quasi-static checks of a run ([`quasi_static`]).
pub mod boundary;
pub mod quasi_static;
pub mod stress;
