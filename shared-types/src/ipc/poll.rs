//! Sleeping on descriptors: a process that waits for several things at once (the global
//! planner on map, goal, status and late joiners) sleeps in one `ppoll(2)` on all of them.

use super::IpcError;
use core::time::Duration;
use std::os::fd::RawFd;

/// Something a process can sleep on: it has a file descriptor that becomes readable when there
/// is something to do. The descriptor is valid while the value lives; poll it, never close it.
pub trait Wakeable {
    /// The descriptor to poll.
    fn wake_fd(&self) -> RawFd;
}

/// A raw descriptor as a [`Wakeable`], e.g. a publisher's
/// [`joins_fd`](super::Publisher::joins_fd).
#[derive(Debug, Clone, Copy)]
pub struct Fd(pub RawFd);

impl Wakeable for Fd {
    fn wake_fd(&self) -> RawFd {
        self.0
    }
}

/// Sleeps until one of `sources` has something to do or `timeout` passes; returns a bit mask
/// of the ready sources (bit i for `sources[i]`, at most 64), 0 on timeout or when a signal
/// interrupted the sleep (then check
/// [`Node::termination_requested`](super::Node::termination_requested)).
pub fn wait_any(sources: &[&dyn Wakeable], timeout: Duration) -> Result<u64, IpcError> {
    let fds: Vec<RawFd> = sources.iter().map(|s| s.wake_fd()).collect();
    wait_fds(&fds, timeout)
}

pub(crate) fn wait_fds(fds: &[RawFd], timeout: Duration) -> Result<u64, IpcError> {
    assert!(fds.len() <= 64, "wait_any takes at most 64 sources");
    let mut polls = [libc::pollfd {
        fd: -1,
        events: 0,
        revents: 0,
    }; 64];
    for (p, &fd) in polls.iter_mut().zip(fds) {
        p.fd = fd;
        p.events = libc::POLLIN;
    }
    // ppoll takes nanoseconds: an adaptive waiter can sleep until just before a message.
    let ts = libc::timespec {
        tv_sec: timeout.as_secs().min(i32::MAX as u64) as libc::time_t,
        tv_nsec: timeout.subsec_nanos() as libc::c_long,
    };
    // SAFETY: `polls` holds `fds.len()` initialised entries; no signal mask is changed.
    let n = unsafe {
        libc::ppoll(
            polls.as_mut_ptr(),
            fds.len() as libc::nfds_t,
            &ts,
            std::ptr::null(),
        )
    };
    if n < 0 {
        let err = std::io::Error::last_os_error();
        if err.kind() == std::io::ErrorKind::Interrupted {
            return Ok(0);
        }
        return Err(IpcError::Wait(err.to_string()));
    }
    let mut mask = 0u64;
    for (i, p) in polls.iter().take(fds.len()).enumerate() {
        if p.revents != 0 {
            mask |= 1 << i;
        }
    }
    Ok(mask)
}
