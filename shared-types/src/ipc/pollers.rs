//! Which subscribers of one service are polling right now, in shared memory, so a publisher
//! whose every subscriber is polling skips the notification.
//!
//! Why: the notification is a Unix datagram, and sending it costs the publisher a syscall on
//! the control loop's critical path: much of a round trip when the other side is polling
//! anyway (`docs/latency.md`).
//!
//! Why it is safe for subscribers that know nothing of it: a subscriber of this layer claims a
//! slot before its iceoryx2 port exists, and a publisher skips the notification only when
//! iceoryx2's count of the service's subscribers equals the number of claimed slots and every
//! claimed slot holds a lease that has not run out. A base written against raw iceoryx2
//! claims no slot, so the counts differ and it is always notified. A slot's lease is held only
//! inside the bounded polling loop of [`crate::ipc::Waiter`]; every other way of waiting
//! (blocking, [`crate::ipc::wait_any`], being busy) leaves it at zero, which means "notify me".
//!
//! The hand-over from polling to sleeping is the one of a futex: the subscriber clears its
//! lease, then looks for samples once more, and only then sleeps; a publisher sends, then
//! reads the leases. A sequentially consistent fence between the write and the read on each
//! side means at least one sees the other: the subscriber finds the sample, or the publisher
//! finds the lease cleared and notifies.
//!
//! A process that dies holding a slot leaves a lease that runs out within [`LEASE_NS`] and a
//! slot that keeps `all_polling` false (publishers then notify as before) until a new
//! subscriber reclaims it. The file lives in `/dev/shm`, named after the service and its domain
//! ([`crate::ipc::Domain`]), and lists
//! the processes using it; opening and closing hold an exclusive `flock`, the last live user
//! removes it, and an opener checks that the file it locked is still linked. A file whose
//! users all died is removed by the next [`sweep`] (every node's start). Losing or splitting a
//! file can only make publishers notify: a subscriber missing from a publisher's file makes the
//! counts differ. When the file cannot be made, subscribers claim nothing and publishers
//! always notify.

use std::fs::{File, OpenOptions};
use std::os::fd::AsRawFd;
use std::path::PathBuf;
use std::sync::atomic::{fence, AtomicU32, AtomicU64, Ordering};

/// Where the registries live: one file per service.
const DIR: &str = "/dev/shm";
/// Slots per service: iceoryx2's subscriber limit of the stack's services.
const SLOTS: usize = crate::topics::MAX_SUBSCRIBERS;
/// How long a lease lasts unless renewed \[ns\]: a poller stopped longer (preempted, stopped,
/// dead) is notified again.
const LEASE_NS: u64 = 1_000_000;
const MAP_LEN: usize = 4096;

/// One subscriber's slot: its process, and until when it is polling (monotonic ns; 0: not).
#[repr(C)]
struct Slot {
    pid: AtomicU32,
    _pad: u32,
    lease_until_ns: AtomicU64,
}

/// Most ports (publishers and subscribers) using one file.
const USERS: usize = 2 * (crate::topics::MAX_SUBSCRIBERS + crate::topics::MAX_PUBLISHERS);

/// The mapped page: the process of each port using the file (0: free), then the slots.
#[repr(C)]
struct Page {
    users: [AtomicU32; USERS],
    slots: [Slot; SLOTS],
}

const _: () = assert!(std::mem::size_of::<Page>() <= MAP_LEN);

impl Page {
    /// Whether a process still alive uses the file (else it can go).
    fn has_live_user(&self) -> bool {
        self.users.iter().any(|u| {
            let pid = u.load(Ordering::SeqCst);
            pid != 0 && alive(pid)
        })
    }
}

/// One registry file, open and mapped: unmapped and closed when it drops.
#[derive(Debug)]
struct Mapping {
    file: File,
    page: *const Page,
}

// SAFETY: `page` points into a shared mapping that this value owns (unmapped only when it
// drops) and that holds only atomics: moving the value to another thread moves nothing the
// mapping depends on.
unsafe impl Send for Mapping {}
// SAFETY: every access through `&Mapping` is an atomic load or store on the mapping, so
// concurrent use from several threads is as sound as from several processes.
unsafe impl Sync for Mapping {}

impl Mapping {
    /// Maps an open registry file, growing it to `MAP_LEN` when shorter; `None` when it was
    /// unlinked meanwhile or cannot be mapped.
    fn new(file: File) -> Option<Self> {
        // SAFETY: `libc::stat` is a C struct of integers, for which all zeroes is a value.
        let mut st: libc::stat = unsafe { std::mem::zeroed() };
        // SAFETY: `st` is a valid, writable stat and the descriptor is open (owned by `file`).
        let failed = unsafe { libc::fstat(file.as_raw_fd(), &mut st) } != 0;
        if failed || st.st_nlink == 0 {
            return None;
        }
        if (st.st_size as usize) < MAP_LEN {
            file.set_len(MAP_LEN as u64).ok()?;
        }
        // SAFETY: a new shared mapping of MAP_LEN bytes of a file at least that long (set
        // above) and open for reading and writing; it aliases no memory of ours. Bytes the file
        // grew by are 0, which is a valid Page (atomics only).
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
        Some(Mapping {
            page: map.cast(),
            file,
        })
    }

    fn page(&self) -> &Page {
        // SAFETY: `page` points at the start of a live, page-aligned mapping of MAP_LEN >=
        // size_of::<Page>() bytes (the const assertion above) that lives as long as `self`; a
        // Page is atomics only, valid for any bytes, and only ever accessed through them.
        unsafe { &*self.page }
    }
}

impl Drop for Mapping {
    fn drop(&mut self) {
        // SAFETY: `page` is this value's own mapping of MAP_LEN bytes, unmapped once, as the
        // value goes; no reference into it outlives `self`. The file closes after this.
        unsafe { libc::munmap(self.page as *mut libc::c_void, MAP_LEN) };
    }
}

/// The shared registry of one service's polling subscribers, with this process registered as
/// one of its users until it drops.
#[derive(Debug)]
pub(crate) struct Pollers {
    map: Mapping,
    path: PathBuf,
}

/// Holds an exclusive flock on `file` while alive.
struct Locked<'a>(&'a File);

impl<'a> Locked<'a> {
    fn new(file: &'a File) -> std::io::Result<Self> {
        // SAFETY: flock takes an open descriptor (owned by `file`, alive for this call) and a
        // constant; it touches no memory of ours.
        if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok(Locked(file))
    }
}

impl Drop for Locked<'_> {
    fn drop(&mut self) {
        // SAFETY: as in `new`: an open descriptor and a constant.
        unsafe { libc::flock(self.0.as_raw_fd(), libc::LOCK_UN) };
    }
}

fn alive(pid: u32) -> bool {
    // SAFETY: kill with signal 0 sends nothing and touches no memory: it only checks that
    // the process exists.
    let r = unsafe { libc::kill(pid as libc::pid_t, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
}

const FILE_PREFIX: &str = "zeronav-pollers-";

/// Removes the registries whose users all died (killed before they could close them).
pub(crate) fn sweep() {
    let Ok(dir) = std::fs::read_dir(DIR) else {
        return;
    };
    for entry in dir.flatten() {
        if !entry.file_name().to_string_lossy().starts_with(FILE_PREFIX) {
            continue;
        }
        let path = entry.path();
        let Ok(file) = OpenOptions::new().read(true).write(true).open(&path) else {
            continue;
        };
        let Ok(_lock) = Locked::new(&file) else {
            continue;
        };
        let Some(map) = file.try_clone().ok().and_then(Mapping::new) else {
            continue;
        };
        if !map.page().has_live_user() {
            let _ = std::fs::remove_file(&path);
        }
    }
}

impl Pollers {
    /// Opens (or creates) the registry of `service` and registers this port as a user.
    /// `None` when shared memory is not available: publishers then always notify.
    pub(crate) fn open(service: &str) -> Option<Self> {
        let name: String = service
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        let path = PathBuf::from(DIR).join(format!("{FILE_PREFIX}{name}"));
        let me = std::process::id();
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
            let Some(map) = Mapping::new(file.try_clone().ok()?) else {
                drop(lock);
                continue;
            };
            // a free entry, or one of a dead process
            let users = &map.page().users;
            let entry = users.iter().find(|u| {
                let pid = u.load(Ordering::SeqCst);
                pid == 0 || !alive(pid)
            })?;
            entry.store(me, Ordering::SeqCst);
            drop(lock);
            return Some(Pollers { map, path });
        }
        None
    }

    fn page(&self) -> &Page {
        self.map.page()
    }

    /// Subscriber: claims a free slot (or one left by a dead process) for this process.
    /// `None` when all are held: the subscriber is then never skipped.
    pub(crate) fn claim(&self) -> Option<usize> {
        let me = std::process::id();
        let slots = &self.page().slots;
        let free = |k: usize, pid: u32| {
            slots[k]
                .pid
                .compare_exchange(pid, me, Ordering::SeqCst, Ordering::SeqCst)
                .is_ok()
        };
        let k = (0..SLOTS).find(|&k| free(k, 0)).or_else(|| {
            (0..SLOTS).find(|&k| {
                let pid = slots[k].pid.load(Ordering::SeqCst);
                pid != 0 && !alive(pid) && free(k, pid)
            })
        })?;
        slots[k].lease_until_ns.store(0, Ordering::SeqCst);
        Some(k)
    }

    /// Subscriber: gives the slot back (after its port is gone).
    pub(crate) fn release(&self, k: usize) {
        let slot = &self.page().slots[k];
        slot.lease_until_ns.store(0, Ordering::SeqCst);
        slot.pid.store(0, Ordering::SeqCst);
    }

    /// Subscriber, while polling: publishers may skip notifying it until `until_ns`.
    pub(crate) fn renew(&self, k: usize, until_ns: u64) {
        self.page().slots[k]
            .lease_until_ns
            .store(until_ns, Ordering::Relaxed);
    }

    /// Subscriber, done polling: notify it again. Look for samples once more after this and
    /// before sleeping.
    pub(crate) fn end(&self, k: usize) {
        self.page().slots[k]
            .lease_until_ns
            .store(0, Ordering::SeqCst);
        fence(Ordering::SeqCst);
    }

    /// Publisher, after sending: true when all `subscribers` (iceoryx2's count) hold a slot
    /// here and are polling at `now_ns`, so nobody needs the notification.
    pub(crate) fn all_polling(&self, subscribers: usize, now_ns: u64) -> bool {
        fence(Ordering::SeqCst);
        let mut claimed = 0;
        for slot in &self.page().slots {
            if slot.pid.load(Ordering::SeqCst) != 0 {
                if slot.lease_until_ns.load(Ordering::SeqCst) <= now_ns {
                    return false;
                }
                claimed += 1;
            }
        }
        claimed == subscribers
    }
}

impl Drop for Pollers {
    fn drop(&mut self) {
        if let Ok(_lock) = Locked::new(&self.map.file) {
            let me = std::process::id();
            let users = &self.page().users;
            if let Some(entry) = users.iter().find(|u| u.load(Ordering::SeqCst) == me) {
                entry.store(0, Ordering::SeqCst);
            }
            if !self.page().has_live_user() {
                let _ = std::fs::remove_file(&self.path);
            }
        }
        // the mapping is unmapped and the file closed as the fields drop
    }
}

/// A subscriber's claimed slot in its service's [`Pollers`], given back on drop.
#[derive(Debug)]
pub(crate) struct PollSlot {
    pollers: Pollers,
    slot: usize,
}

impl PollSlot {
    /// Claims a slot of `pollers` for this subscriber; `None` when all are held (it is then
    /// always notified).
    pub(crate) fn claim(pollers: Pollers) -> Option<Self> {
        let slot = pollers.claim()?;
        Some(PollSlot { pollers, slot })
    }

    /// Publishers may skip this subscriber until it ends the lease (it only samples).
    pub(crate) fn hold_lease_forever(&self) {
        self.pollers.renew(self.slot, u64::MAX);
    }

    /// Notify this subscriber again; look for samples once more before sleeping.
    pub(crate) fn end_lease(&self) {
        self.pollers.end(self.slot);
    }
}

impl Drop for PollSlot {
    fn drop(&mut self) {
        self.pollers.release(self.slot);
    }
}

/// Holds a subscriber's polling lease while alive; dropping it ends the lease (with the fence
/// after which the caller must look for samples once more before sleeping).
pub(crate) struct PollLease<'a>(Option<&'a PollSlot>);

impl<'a> PollLease<'a> {
    /// A lease on `slot` (none without a slot), not yet held: [`PollLease::renew`] takes it.
    pub(crate) fn new(slot: Option<&'a PollSlot>) -> Self {
        PollLease(slot)
    }

    /// Holds the lease for [`LEASE_NS`] from `now_ns`.
    pub(crate) fn renew(&self, now_ns: u64) {
        if let Some(s) = self.0 {
            s.pollers.renew(s.slot, now_ns + LEASE_NS);
        }
    }
}

impl Drop for PollLease<'_> {
    fn drop(&mut self) {
        if let Some(s) = self.0 {
            s.end_lease();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn service(tag: &str) -> String {
        format!("zeronav-test/pollers/{tag}/{}", std::process::id())
    }

    #[test]
    fn a_publisher_skips_only_when_every_subscriber_is_ours_and_polling() {
        let s = service("skip");
        let publisher = Pollers::open(&s).expect("shared memory");
        let subscriber = Pollers::open(&s).expect("shared memory");
        let a = subscriber.claim().expect("a slot");
        let b = subscriber.claim().expect("a slot");
        assert_ne!(a, b);
        let now = 1_000_000_000;
        // both claimed, neither polling
        assert!(!publisher.all_polling(2, now));
        subscriber.renew(a, now + LEASE_NS);
        assert!(!publisher.all_polling(2, now), "b is not polling");
        subscriber.renew(b, now + LEASE_NS);
        assert!(publisher.all_polling(2, now));
        // a third subscriber that claimed nothing (raw iceoryx2) must be notified
        assert!(!publisher.all_polling(3, now));
        // a lease runs out
        assert!(!publisher.all_polling(2, now + LEASE_NS));
        subscriber.end(a);
        assert!(!publisher.all_polling(2, now));
        subscriber.release(a);
        subscriber.release(b);
        assert!(
            publisher.all_polling(0, now),
            "no subscriber: nobody to wake"
        );
    }

    #[test]
    fn a_dead_process_slot_is_reclaimed_and_the_file_goes_with_the_last_user() {
        let s = service("dead");
        let p = Pollers::open(&s).expect("shared memory");
        // fill every slot with a process that does not exist (pid beyond pid_max)
        let ghost = 0x3fff_fff0;
        assert!(!alive(ghost));
        for slot in &p.page().slots {
            slot.pid.store(ghost, Ordering::SeqCst);
        }
        assert!(!p.all_polling(SLOTS, 0), "dead slots hold no lease");
        let k = p.claim().expect("a dead slot is reclaimed");
        assert_eq!(
            p.page().slots[k].pid.load(Ordering::SeqCst),
            std::process::id()
        );
        let path = p.path.clone();
        assert!(path.exists());
        drop(p);
        assert!(!path.exists(), "removed with the last user");
    }

    #[test]
    fn a_registry_whose_users_died_is_swept() {
        let s = service("sweep");
        let p = Pollers::open(&s).expect("shared memory");
        let path = p.path.clone();
        // as if this process had been killed: its entry stays, the process is gone
        for u in &p.page().users {
            if u.load(Ordering::SeqCst) == std::process::id() {
                u.store(0x3fff_fff0, Ordering::SeqCst);
            }
        }
        // as if killed: neither unregistered nor left mapped
        std::mem::forget(p);
        assert!(path.exists());
        sweep();
        assert!(!path.exists(), "swept");
        // a live user's registry stays
        let q = Pollers::open(&s).expect("shared memory");
        sweep();
        assert!(q.path.exists());
        drop(q);
        assert!(!path.exists());
    }
}
