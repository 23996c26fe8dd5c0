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
    meminfo("MemTotal:")
}

fn meminfo(key: &str) -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with(key))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The memory limit of this process's cgroup (v2 `memory.max`, else v1
/// `memory.limit_in_bytes`), if it has one.
fn cgroup_limit() -> Option<u64> {
    let own = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    for line in own.lines() {
        let mut parts = line.splitn(3, ':');
        let (_, controllers, path) = (parts.next()?, parts.next()?, parts.next()?);
        let file = match controllers {
            "" => format!("/sys/fs/cgroup{path}/memory.max"),
            c if c.split(',').any(|c| c == "memory") => format!("/sys/fs/cgroup/memory{path}/memory.limit_in_bytes"),
            _ => continue,
        };
        // "max", or v1's huge number for none, parse to no limit.
        if let Some(limit) = std::fs::read_to_string(file).ok().and_then(|t| t.trim().parse::<u64>().ok()).filter(|&l| l < 1 << 60) {
            return Some(limit);
        }
    }
    None
}

/// A soft resource limit, if one is set.
fn rlimit(resource: libc::__rlimit_resource_t) -> Option<u64> {
    let mut r = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit writes the one struct it is given.
    let ok = unsafe { libc::getrlimit(resource, &mut r) } == 0;
    (ok && r.rlim_cur != libc::RLIM_INFINITY).then_some(r.rlim_cur)
}

/// The memory this process may use, in bytes, and what sets it: the least of the machine's
/// memory, the memory available now, its cgroup's limit and its address-space and data
/// ulimits.
pub fn usable_memory() -> Option<(u64, &'static str)> {
    [
        (total_memory(), "the machine's memory"),
        (meminfo("MemAvailable:"), "the memory available now"),
        (cgroup_limit(), "the cgroup's memory limit"),
        (rlimit(libc::RLIMIT_AS), "ulimit -v"),
        (rlimit(libc::RLIMIT_DATA), "ulimit -d"),
    ]
    .into_iter()
    .filter_map(|(bytes, what)| bytes.map(|b| (b, what)))
    .min_by_key(|&(b, _)| b)
}

/// If `bytes` would not fit in the memory this process may use: that memory, said in
/// words ("the 23 GiB of the memory available now").
pub fn over_memory(bytes: f64) -> Option<String> {
    usable_memory().filter(|&(b, _)| bytes > b as f64).map(|(b, what)| format!("the {:.1} GiB of {what}", gib(b as f64)))
}

/// GiB in words: one decimal, in powers of ten past a thousand (a mistyped --h can ask for
/// 10⁸ GiB).
pub fn gib_text(gib: f64) -> String {
    if gib < 1000.0 {
        format!("{gib:.1}")
    } else {
        format!("{gib:.1e}")
    }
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
        let (usable, _) = super::usable_memory().unwrap();
        assert!(usable <= total && usable > 1 << 26, "{usable} bytes usable of {total}");
    }
}
