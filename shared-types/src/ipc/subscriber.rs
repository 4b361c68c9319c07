//! Subscribers: every sample validated before anyone reads it, the newest taken, and waiting
//! done by a [`Waiter`] or by sleeping on the topic's notification.
//!
//! Both kinds of subscriber are one type, [`Subscription`], over the kind of port
//! ([`FixedPort`] for one struct per message, [`SlicePort`] for a header and a slice): what
//! differs between them is only how a raw sample is received and validated.

use super::error::wait_err;
use super::poll::{wait_fds, Wakeable};
use super::pollers::{PollSlot, Pollers};
use super::waiter::Waiter;
use super::{FixedPort, IpcError, Node, Sample, SlicePort, SliceSample, Svc};
use crate::topics::{FixedTopic, SliceTopic};
use crate::validate::{InvalidMessage, Validate};
use core::cell::{Cell, RefCell};
use core::time::Duration;
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::FileDescriptorBased;
use std::os::fd::RawFd;
use std::time::Instant;

/// A subscriber of a fixed-size topic.
pub type Subscriber<T> = Subscription<FixedPort<T>>;
/// A subscriber of a slice topic.
pub type SliceSubscriber<T> = Subscription<SlicePort<T>>;

/// What a kind of subscriber port receives, and how a raw sample is checked.
pub trait Receive {
    /// The iceoryx2 port.
    type Port: core::fmt::Debug;
    /// The sample a receive yields.
    type Item;
    /// The next raw sample, unchecked.
    fn receive(port: &Self::Port) -> Result<Option<Self::Item>, String>;
    /// Whether a raw sample may be handed out.
    fn validate(item: &Self::Item) -> Result<(), InvalidMessage>;
}

impl<T: FixedTopic> Receive for FixedPort<T> {
    type Port = iceoryx2::port::subscriber::Subscriber<Svc, T::Payload, ()>;
    type Item = Sample<T>;
    fn receive(port: &Self::Port) -> Result<Option<Sample<T>>, String> {
        port.receive().map_err(|e| format!("{e:?}"))
    }
    fn validate(sample: &Sample<T>) -> Result<(), InvalidMessage> {
        sample.payload().validate()
    }
}

impl<T: SliceTopic> Receive for SlicePort<T> {
    type Port = iceoryx2::port::subscriber::Subscriber<Svc, [T::Element], T::Header>;
    type Item = SliceSample<T>;
    fn receive(port: &Self::Port) -> Result<Option<SliceSample<T>>, String> {
        port.receive().map_err(|e| format!("{e:?}"))
    }
    fn validate(sample: &SliceSample<T>) -> Result<(), InvalidMessage> {
        T::validate(sample.user_header(), sample.payload())
    }
}

/// A subscriber's count of the messages it refused, for reporting
/// ([`crate::cli::RejectionReport`]).
pub trait Rejecting {
    /// The total number of messages refused by validation so far.
    fn rejected(&self) -> u64;
    /// The reason for the last refused message since the previous call.
    fn take_rejection(&self) -> Option<InvalidMessage>;
}

/// The receiving half shared by both subscriber kinds: the listener to sleep on, and the count
/// of refused messages.
#[derive(Debug)]
pub(crate) struct Wakeup {
    /// This subscriber's slot among the service's pollers (`None`: always notified).
    poll_slot: Option<PollSlot>,
    /// Set by `never_notify`: publishers skip it, and receiving does not drain its listener.
    sampling: Cell<bool>,
    listener: Listener<Svc>,
    rejected: Cell<u64>,
    last_rejection: RefCell<Option<InvalidMessage>>,
    service: String,
}

impl Wakeup {
    /// The wake-up of `service`'s subscriber: its listener, and a claimed polling slot. It
    /// must exist before the subscriber's port does (see `pollers.rs`).
    /// `registry` names its polling registry (the service, qualified by its domain).
    pub(crate) fn new(listener: Listener<Svc>, service: &str, registry: &str) -> Self {
        Wakeup {
            poll_slot: Pollers::open(registry).and_then(PollSlot::claim),
            sampling: Cell::new(false),
            listener,
            rejected: Cell::new(0),
            last_rejection: RefCell::new(None),
            service: service.to_string(),
        }
    }

    /// Consumes pending notifications. Called before receiving, so a sample that arrives after
    /// the receive loop leaves a fresh notification behind and is never missed.
    fn drain(&self) -> Result<(), IpcError> {
        self.listener.try_wait(|_| {}).map_err(wait_err)?;
        Ok(())
    }

    /// The descriptor to sleep on. Sleeping needs notifications: it ends `never_notify`.
    fn fd(&self) -> RawFd {
        self.stop_sampling();
        // SAFETY: the descriptor is only polled while the listener that owns it lives (the
        // subscriber's lifetime, see `Wakeable`'s contract); nothing closes it.
        unsafe { self.listener.file_descriptor().native_handle() }
    }

    /// Ends `never_notify` (with the fence after which the caller must look once more before
    /// sleeping, as after polling).
    fn stop_sampling(&self) {
        if self.sampling.replace(false) {
            if let Some(s) = &self.poll_slot {
                s.end_lease();
            }
        }
    }

    fn reject(&self, why: InvalidMessage) {
        self.rejected.set(self.rejected.get() + 1);
        *self.last_rejection.borrow_mut() = Some(why);
    }

    /// Sleeps until the descriptor is readable or `deadline` passes.
    fn sleep_until(&self, deadline: Instant) -> Result<bool, IpcError> {
        let now = Instant::now();
        if now >= deadline {
            return Ok(false);
        }
        let ready = wait_fds(&[self.fd()], deadline - now)?;
        Ok(ready != 0)
    }
}

/// Subscribes to one topic: a [`Subscriber`] or a [`SliceSubscriber`].
#[derive(Debug)]
pub struct Subscription<K: Receive> {
    port: K::Port,
    wakeup: Wakeup,
}

impl<K: Receive> Subscription<K> {
    pub(crate) fn new(port: K::Port, wakeup: Wakeup) -> Self {
        Subscription { port, wakeup }
    }

    /// The next valid message in arrival order, without waiting and without touching the
    /// notifications; invalid ones are counted and skipped.
    fn receive_raw(&self) -> Result<Option<K::Item>, IpcError> {
        loop {
            let Some(sample) = K::receive(&self.port).map_err(|detail| IpcError::Receive {
                service: self.wakeup.service.clone(),
                detail,
            })?
            else {
                return Ok(None);
            };
            match K::validate(&sample) {
                Ok(()) => return Ok(Some(sample)),
                Err(why) => self.wakeup.reject(why),
            }
        }
    }

    /// The total number of messages refused by validation so far.
    pub fn rejected(&self) -> u64 {
        self.wakeup.rejected.get()
    }

    /// The reason for the last refused message since the previous call, for logging.
    pub fn take_rejection(&self) -> Option<InvalidMessage> {
        self.wakeup.last_rejection.borrow_mut().take()
    }

    /// The next valid message in arrival order, without waiting; invalid ones are counted
    /// and skipped. When none is left it consumes the pending notifications (and looks
    /// once more, for a message that came meanwhile), so a caller that receives until
    /// `None` leaves nothing to wake it spuriously.
    pub fn receive(&self) -> Result<Option<K::Item>, IpcError> {
        if let Some(sample) = self.receive_raw()? {
            return Ok(Some(sample));
        }
        if self.wakeup.sampling.get() {
            // nothing sleeps on it: a notification left behind costs nothing (iceoryx2
            // sends one datagram until it is consumed), and draining is a syscall
            return Ok(None);
        }
        self.wakeup.drain()?;
        self.receive_raw()
    }

    /// Tells zeronav's publishers never to notify this subscriber: it takes the newest
    /// message when it wants one ([`Self::latest`]) and does not sleep on this topic.
    ///
    /// A notification is a syscall on the sender's critical path, and wakes the process: a
    /// process that only needs the robot's pose when it plans should not be woken by every
    /// odometry message. Receiving then makes no syscall either. Waiting on this subscriber
    /// afterwards (any `wait`, or [`wait_any`](super::wait_any)) ends the arrangement: it is
    /// notified again. Without the shared-memory registry it has no effect.
    pub fn never_notify(&self) {
        if let Some(s) = &self.wakeup.poll_slot {
            self.wakeup.sampling.set(true);
            s.hold_lease_forever();
        }
    }

    /// The newest valid message, dropping older ones; `None` when nothing new arrived.
    pub fn latest(&self) -> Result<Option<K::Item>, IpcError> {
        let mut newest = None;
        while let Some(sample) = self.receive()? {
            newest = Some(sample);
        }
        Ok(newest)
    }

    /// Waits for the newest valid message with `waiter`'s strategy until `deadline`;
    /// `sent` is when the request this answers was sent (None for periodic messages).
    pub fn wait_with(
        &self,
        waiter: &mut Waiter,
        sent: Option<Instant>,
        deadline: Instant,
    ) -> Result<Option<K::Item>, IpcError> {
        self.wait_preparing(waiter, sent, deadline, || ())
    }

    /// As [`Self::wait_with`], and runs `prepare` once when polling begins: time spent
    /// waiting anyway, in which to warm what must be fast once the message is in, such
    /// as the answer's [`Publisher::prepare`](super::Publisher::prepare). Not run when the
    /// waiter only sleeps.
    pub fn wait_preparing(
        &self,
        waiter: &mut Waiter,
        sent: Option<Instant>,
        deadline: Instant,
        prepare: impl FnOnce(),
    ) -> Result<Option<K::Item>, IpcError> {
        // `fd` ends `never_notify` before the first look
        let fd = self.wakeup.fd();
        let slot = self.wakeup.poll_slot.as_ref();
        waiter.wait(fd, slot, sent, deadline, prepare, |drain| {
            if drain {
                self.latest()
            } else {
                // polling: no syscall on the way to the message; a notification left
                // behind is drained by the next wait before it sleeps
                let mut newest = None;
                while let Some(sample) = self.receive_raw()? {
                    newest = Some(sample);
                }
                Ok(newest)
            }
        })
    }

    /// As [`Self::wait_with`] for periodic messages, but hands every message that came to
    /// `each`, oldest first, where `wait_with` keeps only the newest: for an observer that
    /// must see them all. Returns how many it handed, 0 when `deadline` passed.
    pub fn wait_each(
        &self,
        waiter: &mut Waiter,
        deadline: Instant,
        mut each: impl FnMut(K::Item),
    ) -> Result<usize, IpcError> {
        let fd = self.wakeup.fd();
        let slot = self.wakeup.poll_slot.as_ref();
        let handed = waiter.wait(
            fd,
            slot,
            None,
            deadline,
            || (),
            |drain| {
                let mut n = 0;
                loop {
                    let next = if drain {
                        self.receive()?
                    } else {
                        self.receive_raw()?
                    };
                    let Some(sample) = next else { break };
                    each(sample);
                    n += 1;
                }
                Ok((n > 0).then_some(n))
            },
        )?;
        Ok(handed.unwrap_or(0))
    }

    /// Sleeps until a valid message arrives (returns the newest) or `timeout` passes
    /// (returns `None`, also on SIGINT/SIGTERM).
    pub fn wait(&self, timeout: Duration) -> Result<Option<K::Item>, IpcError> {
        let deadline = Instant::now() + timeout;
        // before the first look: see `stop_sampling`
        self.wakeup.stop_sampling();
        loop {
            if let Some(sample) = self.latest()? {
                return Ok(Some(sample));
            }
            if Node::termination_requested() || !self.wakeup.sleep_until(deadline)? {
                return Ok(None);
            }
        }
    }
}

impl<K: Receive> Rejecting for Subscription<K> {
    fn rejected(&self) -> u64 {
        Subscription::rejected(self)
    }
    fn take_rejection(&self) -> Option<InvalidMessage> {
        Subscription::take_rejection(self)
    }
}

impl<K: Receive> Wakeable for Subscription<K> {
    fn wake_fd(&self) -> RawFd {
        self.wakeup.fd()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ipc::{test_namespace, wait_any, WaitStrategy};
    use crate::messages::Odometry;
    use crate::topics::{self, OdomTopic, Topic};
    use iceoryx2::prelude::{NodeBuilder, ServiceName};
    use std::sync::mpsc;

    #[test]
    fn a_subscriber_that_never_wants_notifications_is_skipped_and_still_samples() {
        let ns = test_namespace("never");
        let node = Node::new(&ns, "both").unwrap();
        let odom = node.publisher::<OdomTopic>().unwrap();
        let sampler = node.subscriber::<OdomTopic>().unwrap();
        assert!(!odom.would_skip_now(), "a sleeping subscriber is notified");
        sampler.never_notify();
        assert!(odom.would_skip_now(), "nobody wants the notification");
        odom.send(Odometry {
            seq: 3,
            ..Odometry::default()
        })
        .unwrap();
        assert_eq!(sampler.latest().unwrap().expect("the message").seq, 3);
        {
            let other = node.subscriber::<OdomTopic>().unwrap();
            assert!(
                !odom.would_skip_now(),
                "a second, sleeping subscriber is notified"
            );
            drop(other);
        }
        assert!(odom.would_skip_now());
        // waiting on it, any way, ends the arrangement
        let block = |s: &Subscriber<OdomTopic>| {
            assert!(s.wait(Duration::from_millis(5)).unwrap().is_none());
        };
        let spin = |s: &Subscriber<OdomTopic>| {
            let mut waiter = Waiter::new(WaitStrategy::Spin);
            let deadline = Instant::now() + Duration::from_millis(5);
            assert!(s.wait_with(&mut waiter, None, deadline).unwrap().is_none());
        };
        let any = |s: &Subscriber<OdomTopic>| {
            wait_any(&[s], Duration::from_millis(5)).unwrap();
        };
        type Wait<'a> = &'a dyn Fn(&Subscriber<OdomTopic>);
        let ways: [(&str, Wait); 3] = [("wait", &block), ("wait_with", &spin), ("wait_any", &any)];
        for (how, wait) in ways {
            sampler.never_notify();
            assert!(odom.would_skip_now());
            wait(&sampler);
            assert!(
                !odom.would_skip_now(),
                "after {how} it must be notified again"
            );
        }
    }

    #[test]
    fn wait_preparing_prepares_once_when_it_polls_and_never_when_it_only_sleeps() {
        let ns = test_namespace("prepare-wait");
        let node = Node::new(&ns, "sub").unwrap();
        let _odom = node.publisher::<OdomTopic>().unwrap();
        let sub = node.subscriber::<OdomTopic>().unwrap();
        // an adaptive waiter that has seen no periodic message yet sleeps as block does
        for (strategy, runs) in [
            (WaitStrategy::Spin, 1),
            (WaitStrategy::Block, 0),
            (WaitStrategy::Adaptive, 0),
        ] {
            let mut waiter = Waiter::new(strategy);
            let mut prepared = 0;
            let deadline = Instant::now() + Duration::from_millis(20);
            let got = sub
                .wait_preparing(&mut waiter, None, deadline, || prepared += 1)
                .unwrap();
            assert!(got.is_none());
            assert_eq!(prepared, runs, "{strategy:?}");
        }
        // awaiting its second answer, an adaptive waiter polls (and prepares) from the request
        let mut waiter = Waiter::new(WaitStrategy::Adaptive);
        let mut prepared = 0;
        let sent = Instant::now();
        waiter.learn(Some(sent - Duration::from_millis(5)), sent);
        let got = sub
            .wait_preparing(
                &mut waiter,
                Some(sent),
                sent + Duration::from_millis(2),
                || prepared += 1,
            )
            .unwrap();
        assert!(got.is_none());
        assert_eq!(prepared, 1);
    }

    /// A subscriber in its own thread: polls with `Spin` until `poll` passes with no message
    /// (or, with `until_told`, until told to stop), reports, then lives on until told to go.
    fn polling_subscriber(
        ns: String,
        poll: Duration,
        until_told: bool,
    ) -> (
        mpsc::Receiver<&'static str>,
        mpsc::Sender<()>,
        std::thread::JoinHandle<()>,
    ) {
        let (report, reports) = mpsc::channel();
        let (go, gone) = mpsc::channel();
        let thread = std::thread::spawn(move || {
            let node = Node::new(&ns, "sub").unwrap();
            let odom = node.subscriber::<OdomTopic>().unwrap();
            report.send("subscribed").unwrap();
            let mut waiter = Waiter::new(WaitStrategy::Spin);
            loop {
                let got = odom
                    .wait_with(&mut waiter, None, Instant::now() + poll)
                    .unwrap();
                if !until_told && got.is_none() {
                    break;
                }
                if until_told && gone.try_recv().is_ok() {
                    return;
                }
            }
            report.send("stopped polling").unwrap();
            let _ = gone.recv();
        });
        (reports, go, thread)
    }

    #[test]
    fn a_subscriber_holds_its_polling_lease_only_while_it_polls() {
        let ns = test_namespace("lease");
        let node = Node::new(&ns, "pub").unwrap();
        let odom = node.publisher::<OdomTopic>().unwrap();
        let (reports, go, thread) = polling_subscriber(ns, Duration::from_millis(600), false);
        assert_eq!(reports.recv().unwrap(), "subscribed");
        // while it polls (600 ms) its lease is seen held, though a loaded machine may
        // deschedule it for longer than one lease now and then
        let polling = Instant::now();
        let mut seen = false;
        while !seen && polling.elapsed() < Duration::from_millis(400) {
            seen = odom.would_skip_now();
            std::thread::sleep(Duration::from_millis(1));
        }
        assert!(seen, "the subscriber is polling");
        assert_eq!(reports.recv().unwrap(), "stopped polling");
        assert!(
            !odom.would_skip_now(),
            "it stopped polling: it must be notified"
        );
        go.send(()).unwrap();
        thread.join().unwrap();
    }

    #[test]
    fn a_raw_iceoryx2_subscriber_is_notified_while_ours_polls() {
        let ns = test_namespace("raw");
        let node = Node::new(&ns, "pub").unwrap();
        let odom = node.publisher::<OdomTopic>().unwrap();
        let (reports, go, thread) = polling_subscriber(ns.clone(), Duration::from_millis(50), true);
        assert_eq!(reports.recv().unwrap(), "subscribed");
        // a base written against iceoryx2 alone, as shared-types/README.md allows
        let raw = NodeBuilder::new().create::<Svc>().unwrap();
        let name = ServiceName::new(&topics::service_name(&ns, OdomTopic::NAME)).unwrap();
        let data = raw
            .service_builder(&name)
            .publish_subscribe::<Odometry>()
            .open()
            .unwrap();
        let subscriber = data.subscriber_builder().create().unwrap();
        let listener = raw
            .service_builder(&name)
            .event()
            .open()
            .unwrap()
            .listener_builder()
            .create()
            .unwrap();
        std::thread::sleep(Duration::from_millis(100));
        for seq in 1..=20u64 {
            odom.send(Odometry {
                seq,
                ..Odometry::default()
            })
            .unwrap();
            let asked = Instant::now();
            let mut woken = false;
            listener
                .timed_wait(|_| woken = true, Duration::from_secs(2))
                .unwrap();
            assert!(woken, "message {seq}: the raw subscriber was not notified");
            assert!(asked.elapsed() < Duration::from_secs(1));
            let sample = subscriber.receive().unwrap().expect("the sample");
            assert_eq!(sample.seq, seq);
        }
        drop(reports);
        go.send(()).unwrap();
        thread.join().unwrap();
    }
}
