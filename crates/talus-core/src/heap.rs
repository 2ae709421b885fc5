//! Giving freed heap memory back to the system.
//!
//! glibc's allocator keeps the pages of freed blocks resident: after a level-1 rebuild, which
//! lays the contact lists out anew and frees the old layout, or after loading a state, they
//! would count in the process's memory until reused. Elsewhere this does nothing.

/// Returns the whole free pages of the heap to the system (Linux with glibc; nothing elsewhere).
/// Costs a walk over the allocator's free lists, a fraction of a millisecond for the 25000-brick
/// bench; the layout walk of a level-1 rebuild calls it before, every 32 old blocks during and
/// after the walk (15 times at 25000 bricks), and the pages it hands back are faulted in again
/// as the new layout is written.
pub fn release_free_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        extern "C" {
            fn malloc_trim(pad: usize) -> i32;
        }
        // SAFETY: malloc_trim only hands free pages back; it has no precondition.
        unsafe {
            malloc_trim(0);
        }
    }
}
