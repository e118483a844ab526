//! The DEM engine: one explicit step is
//! half-kick -> drift -> kinematic bodies -> neighbour lists (when the skin is used up) ->
//! contact forces -> gather -> hooks -> half-kick.
//!
//! - [`particles`]: structure-of-arrays particle state;
//! - [`walls`]: rigid walls (device parts) and the forces they receive;
//! - [`interactions`]: the contact model of every material pair and every wall;
//! - [`broad_phase`]: candidate pairs, through Parry's Bvh or a cell list;
//! - [`neighbours`]: Verlet lists with skin and the contact history they carry;
//! - [`force`]: the force stage (parallel, bit-identical for any thread count);
//! - [`integrate`]: velocity Verlet for translation and rotation;
//! - [`timestep`]: the critical timestep;
//! - [`step`]: the [`Engine`] that runs all of it.

pub mod broad_phase;
pub mod energy;
pub mod force;
pub mod integrate;
pub mod interactions;
pub mod neighbours;
pub mod particles;
pub mod step;
pub mod timestep;
pub mod walls;

pub use broad_phase::{BroadPhase, BroadPhaseKind};
pub use interactions::Interactions;
pub use neighbours::Neighbours;
pub use particles::Particles;
pub use step::{Engine, Guard, StepError, StepHook, World};
pub use walls::{Wall, WallId, WallSet};

/// Smallest piece of a per-step loop worth handing to another thread. A loop over fewer items
/// than [`SERIAL_BELOW`] runs on the calling thread alone: waking workers costs more than it
/// saves. The result is the same either way (every sum has a fixed order).
#[inline]
pub(crate) fn grain(len: usize, piece: usize) -> usize {
    if len < SERIAL_BELOW {
        len.max(1)
    } else {
        piece
    }
}

/// Loops shorter than this run serially (see [`grain`]).
pub const SERIAL_BELOW: usize = 6000;
