//! The launcher's own look at `cmd_vel`, for a base that does not say when it received each
//! command: a thread of its own that takes every command as it comes and stamps it, waiting
//! as the stack's processes wait (so the local planner pays no notification while it polls).
//!
//! The thread runs at the idle priority, so on a busy machine it may stand still for seconds,
//! anywhere, holding whatever it holds: the launcher's loop never waits on it. The arrivals
//! cross in a vector the loop only takes when the thread does not hold it (a channel's reader
//! waits for a writer it finds half-way through a send; the loop then stood still for
//! seconds at a time and missed what happened meanwhile).

use super::measure::CommandArrival;
use anyhow::Context;
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{Domain, Node, WaitStrategy, Waiter};
use shared_types::topics::{CmdVelTopic, OBSERVER_BUFFER};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex, TryLockError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How often the thread looks whether it is asked to stop, when no command comes.
const STOP_CHECK: Duration = Duration::from_millis(100);

/// A running observer of `cmd_vel`.
pub struct CommandObserver {
    stop: Arc<AtomicBool>,
    arrivals: Arrivals,
    thread: Option<JoinHandle<anyhow::Result<()>>>,
}

impl CommandObserver {
    /// Starts observing `cmd_vel` in `namespace` of `domain`, waiting with `wait`; returns once the
    /// subscription exists, so no later command is missed.
    pub fn start(namespace: &str, domain: &Domain, wait: WaitStrategy) -> anyhow::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let arrivals = Arrivals::default();
        let seen = arrivals.clone();
        let (opened_tx, opened) = mpsc::sync_channel::<anyhow::Result<()>>(1);
        let (ns, asked_to_stop) = (namespace.to_string(), stop.clone());
        let domain = domain.clone();
        let thread = std::thread::Builder::new()
            .name("cmd_vel observer".into())
            .spawn(move || -> anyhow::Result<()> {
                let subscribed = Node::in_domain(&domain, &ns, "launcher-observer")
                    .context("starting the launcher's observer node")
                    .and_then(|node| {
                        let sub = node.subscriber_keeping::<CmdVelTopic>(OBSERVER_BUFFER)?;
                        Ok((node, sub))
                    });
                let (_node, sub) = match subscribed {
                    Ok(s) => {
                        let _ = opened_tx.send(Ok(()));
                        s
                    }
                    Err(e) => {
                        let _ = opened_tx.send(Err(e));
                        return Ok(());
                    }
                };
                // it must not take a CPU from the loop it measures
                if let Err(e) = crate::sched::idle_this_thread() {
                    tracing::warn!("the cmd_vel observer runs at the normal priority: {e}");
                }
                let mut waiter = Waiter::new(wait);
                while !asked_to_stop.load(Ordering::Relaxed) && !Node::termination_requested() {
                    let mut arrived_ns = None;
                    sub.wait_each(&mut waiter, Instant::now() + STOP_CHECK, |c| {
                        let at = *arrived_ns.get_or_insert_with(monotonic_ns);
                        seen.push(CommandArrival::observed(&c, at));
                    })?;
                }
                Ok(())
            })
            .context("starting the cmd_vel observer thread")?;
        opened
            .recv()
            .context("the cmd_vel observer thread ended at once")??;
        Ok(CommandObserver {
            stop,
            arrivals,
            thread: Some(thread),
        })
    }

    /// The commands observed since the last call, oldest first (see [`Arrivals::take_now`]).
    pub fn arrivals(&self) -> Vec<CommandArrival> {
        self.arrivals.take_now()
    }

    /// Asks the thread to stop, without waiting for it: at SCHED_IDLE it may not run for a
    /// long while on a busy machine, and the launcher must not wait with it.
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    /// Stops the thread and waits for it (when the run's processes are gone and the machine
    /// has room); its error, if it failed.
    pub fn stop(mut self) -> anyhow::Result<()> {
        self.stop.store(true, Ordering::Relaxed);
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => anyhow::bail!("the cmd_vel observer thread panicked"),
            None => Ok(()),
        }
    }
}

/// The arrivals the observer's thread hands the launcher's loop.
#[derive(Debug, Clone, Default)]
struct Arrivals(Arc<Mutex<Vec<CommandArrival>>>);

impl Arrivals {
    /// Appends one (the thread may wait for the loop: it takes the vector for a moment only).
    fn push(&self, a: CommandArrival) {
        let mut seen = self.0.lock().unwrap_or_else(|p| p.into_inner());
        seen.push(a);
    }

    /// Everything appended since the last call, oldest first; nothing while the thread holds
    /// the vector (it comes with the next call): the caller never waits for the thread.
    fn take_now(&self) -> Vec<CommandArrival> {
        match self.0.try_lock() {
            Ok(mut seen) => std::mem::take(&mut *seen),
            Err(TryLockError::WouldBlock) => Vec::new(),
            Err(TryLockError::Poisoned(p)) => std::mem::take(&mut *p.into_inner()),
        }
    }
}

impl Drop for CommandObserver {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::messages::{CmdVel, Twist2D};

    fn arrival(seq: u64) -> CommandArrival {
        let c = CmdVel {
            odom_seq: seq,
            twist: Twist2D::ZERO,
            ..CmdVel::default()
        };
        CommandArrival::observed(&c, seq)
    }

    #[test]
    fn the_loop_takes_what_came_and_never_waits_for_a_thread_that_holds_the_arrivals() {
        let a = Arrivals::default();
        a.push(arrival(1));
        a.push(arrival(2));
        assert_eq!(a.take_now(), vec![arrival(1), arrival(2)]);
        assert!(a.take_now().is_empty());
        // the thread stands still while it holds the vector (preempted at the idle priority)
        let held = a.0.clone();
        let (locked_tx, locked) = mpsc::channel();
        let (release_tx, release) = mpsc::channel::<()>();
        let holder = std::thread::spawn(move || {
            let mut v = held.lock().unwrap();
            v.push(arrival(3));
            locked_tx.send(()).unwrap();
            release.recv().unwrap();
        });
        locked.recv().unwrap();
        // not waited for: nothing now ...
        assert!(a.take_now().is_empty());
        release_tx.send(()).unwrap();
        holder.join().unwrap();
        // ... and everything with the next look
        assert_eq!(a.take_now(), vec![arrival(3)]);
    }
}
