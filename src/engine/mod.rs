//! The DEM engine: one explicit step is
//! half-kick -> drift -> kinematic bodies -> neighbour lists (when the skin is used up) ->
//! contact forces -> gather -> hooks -> half-kick.
//!
//! - [`particles`]: structure-of-arrays particle state;
//! - [`walls`]: rigid walls (device parts) and the forces they receive;
//! - [`interactions`]: the contact model of every material pair and every wall;
//! - [`broad_phase`]: candidate pairs, through Parry's Bvh or a cell list;
//! - [`neighbours`]: Verlet lists with skin and the contact history they carry;
//! - [`force`]: the force stage (parallel, bit-identical for any thread count), whose
//!   sphere-sphere half is [`pairs`];
//! - [`integrate`]: velocity Verlet for translation and rotation;
//! - [`timestep`]: the critical timestep;
//! - [`step`]: the [`Engine`] that runs all of it.

pub mod broad_phase;
pub mod energy;
pub mod force;
pub mod integrate;
pub mod interactions;
pub mod neighbours;
pub mod pairs;
pub mod particles;
pub mod step;
pub mod timestep;
pub mod walls;

pub use broad_phase::{BroadPhase, BroadPhaseKind};
pub use interactions::Interactions;
pub use neighbours::Neighbours;
pub use particles::Particles;
pub use step::{Engine, Guard, StepError, StepHook, World};
pub use walls::{Touch, Wall, WallId, WallSet};

/// Smallest piece of a per-step loop worth handing to another thread, for a loop of `len`
/// items in a specimen of `particles`. A specimen of fewer than [`SERIAL_PARTICLES`] steps on
/// the calling thread alone, and so does any loop shorter than [`SERIAL_BELOW`]: waking
/// workers costs more than it saves. The result is the same either way (every sum has a fixed
/// order).
#[inline]
pub(crate) fn grain(particles: usize, len: usize, piece: usize) -> usize {
    if serial(particles, len) {
        len.max(1)
    } else {
        piece
    }
}

/// Whether a loop of `len` items in a specimen of `particles` runs on the calling thread
/// alone (see [`grain`]).
#[inline]
pub(crate) fn serial(particles: usize, len: usize) -> bool {
    particles < SERIAL_PARTICLES || len < SERIAL_BELOW
}

/// Bytes a slice holds (its length times its element size): what the state's `bytes`
/// methods add up.
pub(crate) fn slice_bytes<T>(v: &[T]) -> usize {
    std::mem::size_of_val(v)
}

/// Loops shorter than this run serially (see `engine::grain`).
pub const SERIAL_BELOW: usize = 1500;

/// Specimens smaller than this step serially (see `engine::grain`). Measured on 2 cores: the
/// 1,000-sphere quick twins shear 10-15 % slower when loops over more than 600 or 1,500 items
/// are shared; the 2,250-sphere bidisperse twin 15 % faster when every loop over 1,500 items or
/// more is (against 6,000).
pub const SERIAL_PARTICLES: usize = 2000;
