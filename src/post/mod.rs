//! Post-processing: field frames written during a run, and `icemill post` over a run
//! directory (statistics, filtered signals, peaks, plots, report).

pub mod frames;
pub mod signal;
