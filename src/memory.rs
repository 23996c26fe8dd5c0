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

/// The machine's memory in bytes (`MemTotal` of /proc/meminfo), if known.
pub fn total_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The machine's memory in GiB if `bytes` would not fit in it.
pub fn over_memory(bytes: f64) -> Option<f64> {
    total_memory().filter(|&t| bytes > t as f64).map(|t| gib(t as f64))
}

pub fn gib(bytes: f64) -> f64 {
    bytes / (1u64 << 30) as f64
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_machine_has_some_memory() {
        let total = super::total_memory().expect("/proc/meminfo on Linux");
        assert!(total > 1 << 28, "{total} bytes");
    }
}
