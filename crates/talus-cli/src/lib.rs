//! The `talus` command line, as a library so that the validation suite in `tests/` can drive
//! runs in-process. The binary is `main.rs`.

pub mod bench;
pub mod bench_terrain;
pub mod calibrate;
pub mod compare;
mod drive;
pub mod fabric;
pub mod run;
pub mod runlock;
pub mod study;
pub mod sweep;
pub mod threads;
pub mod view;

/// The span-preserving RON editor and the field paths of `talus sweep` (`set`), kept in
/// talus-scenario so that the Python package edits scenarios by the same paths.
pub use talus_scenario::{ronedit, ronpath};
