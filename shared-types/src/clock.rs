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
