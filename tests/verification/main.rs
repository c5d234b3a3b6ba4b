//! Verification: the solver and the mesher against known answers (analytic solutions,
//! conservation laws, measured bounds), one module per feature. Tolerances are stated
//! per test.
//!
//! The other tiers: `tests/end_to_end` (the binary on real scenes and run directories),
//! `tests/inputs` (bad input, damaged files and checkpoints) and `tests/validation.rs`
//! (the committed studies recomputed from their data).

#[path = "../common/mod.rs"]
mod common;

mod cohesive;
mod contact;
mod elements;
mod face_points;
mod ice_contact;
mod ice_mesh;
mod mass_scaling;
mod milling;
mod propeller;
mod sleep;
mod stability;
mod thin_ice;
