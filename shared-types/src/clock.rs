//! The system-wide monotonic clock every stamp on the wire is read from.
//!
//! `CLOCK_MONOTONIC` is one clock for all processes of a machine, so a stamp taken in the base
//! and one taken in the local planner subtract to a latency. It never jumps with NTP or the
//! wall clock.

/// Nanoseconds of `CLOCK_MONOTONIC` (since an unspecified point, usually boot).
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// CPU time \[s\] of every thread of process `pid` so far, to the nanosecond
/// (`/proc/<pid>/task/*/schedstat`); 0 when it cannot be read. For benchmarks that report
/// what a transport costs both of its ends.
pub fn process_cpu_seconds(pid: u32) -> f64 {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return 0.0;
    };
    let ns: u64 = tasks
        .flatten()
        .filter_map(|t| std::fs::read_to_string(t.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .sum();
    ns as f64 * 1e-9
}

#[cfg(test)]
mod tests {
    #[test]
    fn monotonic_never_goes_back() {
        let a = super::monotonic_ns();
        let b = super::monotonic_ns();
        assert!(b >= a);
        assert!(a > 0);
    }
}
