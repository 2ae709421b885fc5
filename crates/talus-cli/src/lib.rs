//! The `talus` command line, as a library so that the validation suite in `tests/` can drive
//! runs in-process. The binary is `main.rs`.

pub mod bench;
pub mod calibrate;
pub mod compare;
pub mod fabric;
pub mod ronedit;
pub mod ronpath;
pub mod run;
pub mod runlock;
pub mod sweep;
pub mod threads;
pub mod view;
