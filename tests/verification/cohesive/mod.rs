//! Fracture: every test of the cohesive element, intrinsic and extrinsic, and of its
//! deletion.

mod deletion;
mod extrinsic;
mod intrinsic;
