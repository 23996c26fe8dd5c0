//! Memory freed by one stage of the pipeline, given back to the system before the next:
//! glibc keeps freed blocks in its arenas (one per thread that allocated), and a stage
//! run on other threads does not reuse them, so the resident peak is higher than the heap
//! needs.

/// Gives the allocator's free memory back to the system (glibc's `malloc_trim`); nothing
/// elsewhere.
pub fn give_back_freed() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only releases memory that is free; it takes no pointers.
    unsafe {
        libc::malloc_trim(0);
    }
}
