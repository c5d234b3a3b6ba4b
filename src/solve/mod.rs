//! `icemill solve`: explicit dynamics of the ice block (SPEC §4, §5, §7, §8).
//!
//! One file per physical effect: [`hex8`] (uniform-strain hexahedron), [`hourglass`]
//! (Flanagan–Belytschko control), [`full`] (the fully integrated hex), [`crushing`] (elasticity and the softening crush law),
//! [`cohesive`] (traction–separation), [`energy`] (the ledger), and [`model`] (the state and
//! the central-difference step, one file per stage of the step: see its table).

pub mod calibrate;
pub mod checkpoint;
pub mod cohesive;
pub mod contact;
pub mod crushing;
pub mod energy;
pub mod estimate;
pub mod full;
pub mod hex8;
pub mod hourglass;
pub mod hydrodynamic;
pub mod ice_contact;
pub mod model;

pub mod simd;
pub mod timestep;

pub use energy::Ledger;
pub use model::{Model, SolveError, SolverOptions};
