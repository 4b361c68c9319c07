//! The launcher's own look at `cmd_vel`, for a base that does not say when it received each
//! command: a thread of its own that takes every command as it comes and stamps it, waiting
//! as the stack's processes wait (so the local planner pays no notification while it polls).

use super::measure::CommandArrival;
use anyhow::Context;
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{Domain, Node, WaitStrategy, Waiter};
use shared_types::topics::{CmdVelTopic, OBSERVER_BUFFER};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How often the thread looks whether it is asked to stop, when no command comes.
const STOP_CHECK: Duration = Duration::from_millis(100);

/// A running observer of `cmd_vel`.
pub struct CommandObserver {
    stop: Arc<AtomicBool>,
    arrivals: Receiver<CommandArrival>,
    thread: Option<JoinHandle<anyhow::Result<()>>>,
}

impl CommandObserver {
    /// Starts observing `cmd_vel` in `namespace` of `domain`, waiting with `wait`; returns once the
    /// subscription exists, so no later command is missed.
    pub fn start(namespace: &str, domain: &Domain, wait: WaitStrategy) -> anyhow::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, arrivals) = mpsc::channel();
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
                        let _ = tx.send(CommandArrival::observed(&c, at));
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

    /// The commands observed since the last call, oldest first.
    pub fn arrivals(&self) -> impl Iterator<Item = CommandArrival> + '_ {
        self.arrivals.try_iter()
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

impl Drop for CommandObserver {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
