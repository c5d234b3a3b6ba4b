//! Input and faults: bad scenes refused by name (by hand, by property tests and by the
//! schema), damaged checkpoints and CSVs refused, and a checkpoint that carries the whole
//! state, including one an earlier build wrote.
//!
//! The other tiers: `tests/verification` (known answers), `tests/end_to_end` (the binary
//! on real scenes) and `tests/validation.rs` (the committed studies).

#[path = "../common/mod.rs"]
mod common;

mod checkpoint;
mod damaged_files;
mod fuzz_scene;
mod scene_errors;
mod schema;
