//! Giving freed heap memory back to the system.
//!
//! glibc's allocator keeps the pages of freed blocks resident: after a level-1 rebuild, which
//! lays the contact lists out anew and frees the old layout, or after loading a state, they
//! would count in the process's memory until reused. Elsewhere this does nothing.
//!
//! It also gives each thread that allocates its own heap (an arena): the blocks of the contact
//! lists, grown by the solver's worker threads and freed by others, then leave holes in two
//! heaps instead of one. [`single_heap`] keeps one.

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

/// Makes every thread allocate from one heap (Linux with glibc; nothing elsewhere): with an
/// arena per thread, the contact lists grown by the solver's workers and freed by other threads
/// left holes in each (+0.3 to +0.5 MB at 25000 bricks on two threads). The solver's workers
/// keep their scratch buffers from step to step and allocate only when a block's lists outgrow
/// their room (about 30 allocations a step at 6300 bricks, most of them outside the contacts'
/// evaluation: the split of the vertex buffer among the integration's work items), so
/// the shared heap's lock costs nothing measurable. To be called by a program before it starts
/// threads.
pub fn single_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        extern "C" {
            fn mallopt(param: i32, value: i32) -> i32;
        }
        const M_ARENA_MAX: i32 = -8;
        // SAFETY: mallopt only changes the allocator's settings; it has no precondition.
        unsafe {
            mallopt(M_ARENA_MAX, 1);
        }
    }
}
