//! The device: a library of rigid parts (planes, caps, rings) that the engine sees as walls.
//!
//! Parts are Parry shapes; [`parts::dispatcher`] is the query dispatcher that gives overlap and
//! normal for a sphere against any of them.

pub mod parts;
