//! The `talus` command line, as a library so that the validation suite in `tests/` can drive
//! runs in-process. The binary is `main.rs`.

pub mod bench;
pub mod calibrate;
pub mod ronedit;
pub mod run;
pub mod sweep;

/// Hands the heap memory freed so far back to the system (glibc keeps it otherwise): called once
/// the loading of a state is done, before a long run (Linux with glibc; nothing elsewhere).
pub(crate) fn release_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        extern "C" {
            fn malloc_trim(pad: usize) -> i32;
        }
        // SAFETY: glibc's malloc_trim only releases free heap pages; it has no preconditions.
        unsafe {
            malloc_trim(0);
        }
    }
}
