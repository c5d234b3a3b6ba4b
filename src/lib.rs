//! icemill: explicit finite-element simulation of a ship propeller milling an ice block.
//!
//! The pipeline has three stages, each a module:
//! - [`mesh`]: the propeller surface (parametric generator or a user's STL) and the ice
//!   block's hexahedral mesh, with a cohesive element in every internal face when the
//!   scene asks for fracture;
//! - [`solve`]: explicit dynamics, the model and its step;
//! - [`post`]: loads, statistics, filtered signals, plots, studies and the VTK frames.
//!
//! [`run`] sits above them: it takes a scene through mesh, model, time loop, frames and
//! checkpoints into a run directory. The layers point one way: `scene` (what a run is)
//! at the bottom, `mesh` and `solve` on it, `post` and `run` above, `main` (the command
//! line) on top.
//!
//! A run is described by one YAML scene ([`scene`]), parsed raw and then validated into a
//! [`scene::Scene`] that the rest of the program trusts. Units inside the program are SI.

// Every unsafe operation sits in its own `unsafe` block with the reason it is sound.
#![deny(unsafe_op_in_unsafe_fn)]
#![deny(clippy::undocumented_unsafe_blocks)]

pub mod bench;
pub mod console;
pub mod error;
pub mod export;
pub mod io;
pub mod math;
pub mod mesh;
pub mod post;
pub mod run;
pub mod scene;
pub mod solve;
pub mod study;
