//! icemill: explicit finite-element simulation of a ship propeller milling an ice block.
//!
//! The pipeline has three stages, each a module:
//! - [`mesh`]: the propeller surface (parametric generator or a user's STL) and the ice
//!   block's hexahedral mesh, with a cohesive element in every internal face when the
//!   scene asks for fracture;
//! - `solve`: explicit dynamics (later issues);
//! - `post`: loads, statistics and fields (later issues).
//!
//! A run is described by one YAML scene ([`scene`]), parsed raw and then validated into a
//! [`scene::Scene`] that the rest of the program trusts. Units inside the program are SI.

pub mod io;
pub mod math;
pub mod mesh;
pub mod post;
pub mod scene;
pub mod solve;
