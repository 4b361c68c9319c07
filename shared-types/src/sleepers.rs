//! How many subscribers of one service are asleep on its notification, counted in shared
//! memory, so a publisher whose subscribers are all polling or busy skips the notification.
//!
//! Why: the notification is a Unix datagram, and on this kind of VM sending it costs the
//! publisher 8-18 us at the median and up to 90 us when it has to wake a sleeping CPU
//! (measured in `launch bench latency`, base side): most of a control-loop round trip when the
//! other side is polling anyway. The count makes it free in that case.
//!
//! The protocol is the one of a futex or an eventcount. A subscriber about to sleep counts
//! itself in, then looks for samples once more, and only then sleeps; a publisher sends its
//! sample, then reads the count, and notifies only when it is not zero. A sequentially
//! consistent fence between the write and the read on each side means at least one of the two
//! sees the other: either the subscriber finds the sample, or the publisher finds the sleeper.
//! A subscriber that crashes while counted in leaves the count high: publishers then notify as
//! before, which is safe.
//!
//! The count lives in a one-page file in `/dev/shm` named after the service. Opening and the
//! last close (which removes the file) hold an exclusive `flock`, and an opener checks that
//! the file it locked is still linked, so two processes never count in two different files.
//! When the file cannot be made, publishers always notify.

use std::fs::{File, OpenOptions};
use std::os::fd::AsRawFd;
use std::path::PathBuf;
use std::sync::atomic::{fence, AtomicU32, Ordering};

/// Where the counts live: one file per service.
const DIR: &str = "/dev/shm";

/// The shared count of one service's sleeping subscribers (and how many ports use it).
#[derive(Debug)]
pub(crate) struct Sleepers {
    file: File,
    path: PathBuf,
    /// Two counters, mapped shared: `[sleepers, users]`.
    map: *mut AtomicU32,
}

// SAFETY: the mapping is only accessed through atomics.
unsafe impl Send for Sleepers {}
unsafe impl Sync for Sleepers {}

const MAP_LEN: usize = 4096;

/// Holds an exclusive flock on `file` while alive.
struct Locked<'a>(&'a File);

impl<'a> Locked<'a> {
    fn new(file: &'a File) -> std::io::Result<Self> {
        // SAFETY: flock on an open descriptor.
        if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok(Locked(file))
    }
}

impl Drop for Locked<'_> {
    fn drop(&mut self) {
        // SAFETY: unlocking our own lock.
        unsafe { libc::flock(self.0.as_raw_fd(), libc::LOCK_UN) };
    }
}

impl Sleepers {
    /// Opens (or creates) the count of `service` and counts this port as a user. `None` when
    /// shared memory is not available: the caller then always notifies.
    pub(crate) fn open(service: &str) -> Option<Self> {
        let name: String = service
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        let path = PathBuf::from(DIR).join(format!("zeronav-sleepers-{name}"));
        // an opener can race the last close's unlink: retry on a file that was removed
        for _ in 0..8 {
            let file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .ok()?;
            let lock = Locked::new(&file).ok()?;
            // SAFETY: fstat fills the struct.
            let mut st: libc::stat = unsafe { std::mem::zeroed() };
            if unsafe { libc::fstat(file.as_raw_fd(), &mut st) } != 0 {
                return None;
            }
            if st.st_nlink == 0 {
                drop(lock);
                continue;
            }
            if (st.st_size as usize) < MAP_LEN {
                file.set_len(MAP_LEN as u64).ok()?;
            }
            // SAFETY: a shared mapping of a file of at least MAP_LEN bytes; new bytes are 0.
            let map = unsafe {
                libc::mmap(
                    std::ptr::null_mut(),
                    MAP_LEN,
                    libc::PROT_READ | libc::PROT_WRITE,
                    libc::MAP_SHARED,
                    file.as_raw_fd(),
                    0,
                )
            };
            if map == libc::MAP_FAILED {
                return None;
            }
            let s = Sleepers {
                map: map.cast(),
                path: path.clone(),
                file: file.try_clone().ok()?,
            };
            s.users().fetch_add(1, Ordering::SeqCst);
            drop(lock);
            return Some(s);
        }
        None
    }

    fn sleepers(&self) -> &AtomicU32 {
        // SAFETY: the mapping holds two aligned u32 and lives as long as self.
        unsafe { &*self.map }
    }

    fn users(&self) -> &AtomicU32 {
        // SAFETY: as above.
        unsafe { &*self.map.add(1) }
    }

    /// Subscriber: counts itself in before its last look for samples and its sleep.
    pub(crate) fn enter(&self) {
        self.sleepers().fetch_add(1, Ordering::SeqCst);
        fence(Ordering::SeqCst);
    }

    /// Subscriber: counts itself out after sleeping.
    pub(crate) fn leave(&self) {
        self.sleepers().fetch_sub(1, Ordering::SeqCst);
    }

    /// Publisher, after sending: whether a subscriber may be asleep and needs notifying.
    pub(crate) fn anyone_asleep(&self) -> bool {
        fence(Ordering::SeqCst);
        self.sleepers().load(Ordering::SeqCst) != 0
    }
}

impl Drop for Sleepers {
    fn drop(&mut self) {
        if let Ok(_lock) = Locked::new(&self.file) {
            if self.users().fetch_sub(1, Ordering::SeqCst) == 1 {
                let _ = std::fs::remove_file(&self.path);
            }
        }
        // SAFETY: unmapping our own mapping once.
        unsafe { libc::munmap(self.map.cast(), MAP_LEN) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_count_is_shared_and_the_file_goes_with_the_last_user() {
        let service = format!("zeronav-test/sleepers/{}", std::process::id());
        let a = Sleepers::open(&service).expect("shared memory");
        let b = Sleepers::open(&service).expect("shared memory");
        assert!(!b.anyone_asleep());
        a.enter();
        assert!(b.anyone_asleep());
        a.leave();
        assert!(!b.anyone_asleep());
        let path = a.path.clone();
        drop(a);
        assert!(path.exists(), "b still uses it");
        drop(b);
        assert!(!path.exists(), "removed with the last user");
        // and a new user starts from zero
        let c = Sleepers::open(&service).expect("shared memory");
        assert!(!c.anyone_asleep());
    }
}
