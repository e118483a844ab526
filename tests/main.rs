//! Integration tests of the sheardem crate and binary, one module per subject.
mod common;

mod any_seed;
mod architecture;
mod bad_input;
mod broad_phase;
mod device;
mod free_form;
mod fuzz;
mod guard;
mod lab;
mod lab_calibrate;
mod lab_draw;
mod lab_hidden;
mod lab_rings;
mod measure;
mod protocol;
mod report;
mod restart;
mod ringpack;
mod servo;
mod slurm;
mod specimen;
mod study_faults;
mod sweep;
mod validation;
