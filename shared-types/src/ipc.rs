//! The one IPC layer: typed publish/subscribe over iceoryx2, paired with event notification.
//!
//! iceoryx2 moves samples through shared memory but wakes nobody by itself, so each topic is
//! two services of one name: publish/subscribe for the data and an event service whose
//! notification follows every send. A subscriber sleeps on its listener's file descriptor
//! (`poll(2)`, no busy polling) until data arrives or its timeout passes, so a silent peer is
//! noticed. [`wait_any`] sleeps on several at once.
//!
//! History topics (map, goal, plan) keep the last sample for late joiners. iceoryx2 hands
//! history to a new subscriber only when the publisher updates its connections, so a new
//! subscriber announces itself on `<topic>/joins` and the publisher, woken there, calls
//! `update_connections()` and notifies ([`Publisher::serve_late_joiners`]).
//!
//! A send notifies unless every subscriber of the topic is one of this layer's and is polling
//! right now (the notification costs the sender 8-18 us, measured): see `pollers.rs`
//! for why a base written against raw iceoryx2, as `shared-types/README.md` allows, is still
//! always notified.
//!
//! Every received sample is validated ([`crate::validate`]); a bad one is counted and skipped,
//! never returned.
//!
//! ```no_run
//! use shared_types::ipc::Node;
//! use shared_types::topics::OdomTopic;
//! use std::time::Duration;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let node = Node::new("demo", "odom-printer")?;
//! let odom = node.subscriber::<OdomTopic>()?;
//! while !Node::termination_requested() {
//!     if let Some(sample) = odom.wait(Duration::from_millis(500))? {
//!         println!("x = {:.2} m", sample.pose.x);
//!     }
//! }
//! # Ok(())
//! # }
//! ```

use crate::clock::monotonic_ns;
use crate::pollers::{Pollers, LEASE_NS};
use crate::topics::{self, FixedTopic, SliceTopic, Topic};
use crate::validate::{InvalidMessage, Validate};
use core::cell::{Cell, RefCell};
use core::mem::MaybeUninit;
use core::time::Duration;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::update_connections::UpdateConnections;
pub use iceoryx2::prelude::ZeroCopySend;
use iceoryx2::prelude::*;
use iceoryx2::service::static_config::messaging_pattern::MessagingPattern as StaticPattern;
use std::os::fd::RawFd;
use std::time::Instant;

/// The iceoryx2 service variant: inter-process, shared memory.
pub type Svc = ipc::Service;

/// A received fixed-size sample; derefs to the payload. Holding it keeps the shared memory
/// chunk borrowed (no copy was made).
pub type Sample<T> = iceoryx2::sample::Sample<Svc, <T as FixedTopic>::Payload, ()>;

/// A received slice sample: `user_header()` is the header, `payload()` the slice.
pub type SliceSample<T> =
    iceoryx2::sample::Sample<Svc, [<T as SliceTopic>::Element], <T as SliceTopic>::Header>;

/// What went wrong in the IPC layer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IpcError {
    /// The namespace is not a valid path segment.
    #[error(transparent)]
    Namespace(#[from] topics::InvalidNamespace),
    /// A node, service or port could not be created (iceoryx2's reason in `detail`).
    #[error("cannot create {what} for {service}: {detail}")]
    Create {
        /// What was being created ("node", "publisher", ...).
        what: &'static str,
        /// The service (or node) name.
        service: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// Loaning or sending a sample failed.
    #[error("cannot send on {service}: {detail}")]
    Send {
        /// The service name.
        service: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// Receiving failed (not a bad message: those are counted, not errors).
    #[error("cannot receive on {service}: {detail}")]
    Receive {
        /// The service name.
        service: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// Waiting for events failed.
    #[error("cannot wait for events: {0}")]
    Wait(String),
}

fn create_err(what: &'static str, service: &str, e: impl core::fmt::Debug) -> IpcError {
    IpcError::Create {
        what,
        service: service.to_string(),
        detail: format!("{e:?}"),
    }
}

/// Sets iceoryx2's log level once: `IOX2_LOG_LEVEL` when set, otherwise `Error`, so a normal
/// run does not print the "no config file" warning.
pub fn quiet_iceoryx2_logs() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| set_log_level_from_env_or(LogLevel::Error));
}

/// Two processes may open the same service at the same moment; iceoryx2 then reports the
/// service as being created or not yet initialised. Such a failure passes within milliseconds.
fn retry<R, E: core::fmt::Debug>(mut f: impl FnMut() -> Result<R, E>) -> Result<R, E> {
    const ATTEMPTS: u32 = 50;
    const PAUSE: Duration = Duration::from_millis(10);
    let mut attempt = 0;
    loop {
        match f() {
            Ok(r) => return Ok(r),
            Err(e) if attempt + 1 >= ATTEMPTS => return Err(e),
            Err(_) => {
                attempt += 1;
                std::thread::sleep(PAUSE);
            }
        }
    }
}

/// One process's handle on the stack's IPC: an iceoryx2 node in a namespace.
#[derive(Debug)]
pub struct Node {
    node: iceoryx2::node::Node<Svc>,
    namespace: String,
}

impl Node {
    /// Creates the node `name@namespace`, installs the SIGINT/SIGTERM handler that
    /// [`Node::termination_requested`] reads, and removes the resources of dead nodes (so a
    /// restart after `kill -9` never trips over stale shared memory).
    pub fn new(namespace: &str, name: &str) -> Result<Self, IpcError> {
        topics::check_namespace(namespace)?;
        quiet_iceoryx2_logs();
        let full = format!("{name}@{namespace}");
        let node_name = NodeName::new(&full).map_err(|e| create_err("node", &full, e))?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<Svc>()
            .map_err(|e| create_err("node", &full, e))?;
        // installs the handler now
        let _ = Self::termination_requested();
        // the adaptive waiter sleeps until just before a message is due
        without_timer_slack();
        node.try_cleanup_dead_nodes();
        crate::pollers::sweep();
        Ok(Self {
            node,
            namespace: namespace.to_string(),
        })
    }

    /// The namespace this node's topics live in.
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// True once SIGINT or SIGTERM was received, and from then on (iceoryx2's own query
    /// forgets the signal once read; this one remembers it).
    pub fn termination_requested() -> bool {
        static REQUESTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
        use std::sync::atomic::Ordering::Relaxed;
        if REQUESTED.load(Relaxed) {
            return true;
        }
        if iceoryx2_bb_posix::signal::SignalHandler::termination_requested() {
            REQUESTED.store(true, Relaxed);
            return true;
        }
        false
    }

    fn service_name(&self, topic: &str) -> Result<(String, ServiceName), IpcError> {
        let name = topics::service_name(&self.namespace, topic);
        let service = ServiceName::new(&name).map_err(|e| create_err("service name", &name, e))?;
        Ok((name, service))
    }

    fn event(&self, name: &str) -> Result<PortFactoryEvent, IpcError> {
        let service = ServiceName::new(name).map_err(|e| create_err("service name", name, e))?;
        retry(|| {
            self.node
                .service_builder(&service)
                .event()
                .max_nodes(topics::MAX_NODES)
                .max_listeners(topics::MAX_SUBSCRIBERS + 1)
                .max_notifiers(topics::MAX_PUBLISHERS + topics::MAX_SUBSCRIBERS)
                .open_or_create()
        })
        .map_err(|e| create_err("event service", name, e))
    }

    fn announcer<T: Topic>(&self, name: &str) -> Result<Announcer, IpcError> {
        let notifier = self
            .event(name)?
            .notifier_builder()
            .create()
            .map_err(|e| create_err("notifier", name, e))?;
        let joins = if T::HISTORY > 0 {
            let joins_name = topics::joins_service_name(&self.namespace, T::NAME);
            let listener = self
                .event(&joins_name)?
                .listener_builder()
                .create()
                .map_err(|e| create_err("listener", &joins_name, e))?;
            Some(listener)
        } else {
            None
        };
        Ok(Announcer {
            notifier,
            joins,
            pollers: Pollers::open(name),
            service: name.to_string(),
        })
    }

    fn wakeup(&self, name: &str) -> Result<Wakeup, IpcError> {
        let listener = self
            .event(name)?
            .listener_builder()
            .create()
            .map_err(|e| create_err("listener", name, e))?;
        let poll_slot = Pollers::open(name).and_then(|pollers| {
            let slot = pollers.claim()?;
            Some(PollSlot { pollers, slot })
        });
        Ok(Wakeup {
            poll_slot,
            sampling: Cell::new(false),
            listener,
            rejected: Cell::new(0),
            last_rejection: RefCell::new(None),
            service: name.to_string(),
        })
    }

    /// Tells the publisher of a history topic that a subscriber joined.
    fn announce_join<T: Topic>(&self) -> Result<(), IpcError> {
        if T::HISTORY == 0 {
            return Ok(());
        }
        let name = topics::joins_service_name(&self.namespace, T::NAME);
        let notifier = self
            .event(&name)?
            .notifier_builder()
            .create()
            .map_err(|e| create_err("notifier", &name, e))?;
        notifier.notify().map_err(|e| IpcError::Send {
            service: name,
            detail: format!("{e:?}"),
        })?;
        Ok(())
    }

    /// A publisher of a fixed-size topic.
    pub fn publisher<T: FixedTopic>(&self) -> Result<Publisher<T>, IpcError> {
        let (name, service) = self.service_name(T::NAME)?;
        let factory = retry(|| {
            self.node
                .service_builder(&service)
                .publish_subscribe::<T::Payload>()
                .history_size(T::HISTORY)
                .subscriber_max_buffer_size(T::BUFFER)
                .subscriber_max_borrowed_samples(topics::MAX_BORROWED)
                .max_publishers(topics::MAX_PUBLISHERS)
                .max_subscribers(topics::MAX_SUBSCRIBERS)
                .max_nodes(topics::MAX_NODES)
                .enable_safe_overflow(true)
                .open_or_create()
        })
        .map_err(|e| create_err("service", &name, e))?;
        let port = factory
            .publisher_builder()
            .create()
            .map_err(|e| create_err("publisher", &name, e))?;
        Ok(Publisher {
            announcer: self.announcer::<T>(&name)?,
            port,
            factory,
        })
    }

    /// A subscriber of a fixed-size topic.
    pub fn subscriber<T: FixedTopic>(&self) -> Result<Subscriber<T>, IpcError> {
        let (name, service) = self.service_name(T::NAME)?;
        let factory = retry(|| {
            self.node
                .service_builder(&service)
                .publish_subscribe::<T::Payload>()
                .history_size(T::HISTORY)
                .subscriber_max_buffer_size(T::BUFFER)
                .subscriber_max_borrowed_samples(topics::MAX_BORROWED)
                .max_publishers(topics::MAX_PUBLISHERS)
                .max_subscribers(topics::MAX_SUBSCRIBERS)
                .max_nodes(topics::MAX_NODES)
                .enable_safe_overflow(true)
                .open_or_create()
        })
        .map_err(|e| create_err("service", &name, e))?;
        let wakeup = self.wakeup(&name)?;
        let port = factory
            .subscriber_builder()
            .buffer_size(T::BUFFER)
            .create()
            .map_err(|e| create_err("subscriber", &name, e))?;
        self.announce_join::<T>()?;
        Ok(Subscriber { port, wakeup })
    }

    /// A publisher of a slice topic. `initial_max_len` sizes the first shared memory segment;
    /// longer slices get a larger one (power-of-two growth), so any length can be sent.
    pub fn slice_publisher<T: SliceTopic>(
        &self,
        initial_max_len: usize,
    ) -> Result<SlicePublisher<T>, IpcError> {
        let (name, service) = self.service_name(T::NAME)?;
        let factory = retry(|| {
            self.node
                .service_builder(&service)
                .publish_subscribe::<[T::Element]>()
                .user_header::<T::Header>()
                .history_size(T::HISTORY)
                .subscriber_max_buffer_size(T::BUFFER)
                .subscriber_max_borrowed_samples(topics::MAX_BORROWED)
                .max_publishers(topics::MAX_PUBLISHERS)
                .max_subscribers(topics::MAX_SUBSCRIBERS)
                .max_nodes(topics::MAX_NODES)
                .enable_safe_overflow(true)
                .open_or_create()
        })
        .map_err(|e| create_err("service", &name, e))?;
        let port = factory
            .publisher_builder()
            .initial_max_slice_len(initial_max_len.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| create_err("publisher", &name, e))?;
        Ok(SlicePublisher {
            announcer: self.announcer::<T>(&name)?,
            port,
            factory,
        })
    }

    /// A subscriber of a slice topic.
    pub fn slice_subscriber<T: SliceTopic>(&self) -> Result<SliceSubscriber<T>, IpcError> {
        let (name, service) = self.service_name(T::NAME)?;
        let factory = retry(|| {
            self.node
                .service_builder(&service)
                .publish_subscribe::<[T::Element]>()
                .user_header::<T::Header>()
                .history_size(T::HISTORY)
                .subscriber_max_buffer_size(T::BUFFER)
                .subscriber_max_borrowed_samples(topics::MAX_BORROWED)
                .max_publishers(topics::MAX_PUBLISHERS)
                .max_subscribers(topics::MAX_SUBSCRIBERS)
                .max_nodes(topics::MAX_NODES)
                .enable_safe_overflow(true)
                .open_or_create()
        })
        .map_err(|e| create_err("service", &name, e))?;
        let wakeup = self.wakeup(&name)?;
        let port = factory
            .subscriber_builder()
            .buffer_size(T::BUFFER)
            .create()
            .map_err(|e| create_err("subscriber", &name, e))?;
        self.announce_join::<T>()?;
        Ok(SliceSubscriber { port, wakeup })
    }
}

type PortFactoryEvent = iceoryx2::service::port_factory::event::PortFactory<Svc>;

/// Something a process can sleep on: it has a file descriptor that becomes readable when there
/// is something to do.
pub trait Wakeable {
    /// The descriptor to poll.
    fn wake_fd(&self) -> RawFd;
}

/// The sending half shared by both publisher kinds: the data notification, and for history
/// topics the listener on which late joiners announce themselves.
#[derive(Debug)]
struct Announcer {
    notifier: Notifier<Svc>,
    joins: Option<Listener<Svc>>,
    /// Which subscribers are polling; `None` (no shared memory): always notify.
    pollers: Option<Pollers>,
    service: String,
}

impl Announcer {
    /// Announces a sent sample to the service's `subscribers` (iceoryx2's count), unless all
    /// of them are polling.
    fn announce(&self, subscribers: usize) -> Result<(), IpcError> {
        if self.would_skip(subscribers) {
            return Ok(());
        }
        self.notify()
    }

    /// A failed loan or send on this service.
    fn send_error(&self, e: &dyn core::fmt::Debug) -> IpcError {
        IpcError::Send {
            service: self.service.clone(),
            detail: format!("{e:?}"),
        }
    }

    /// Whether [`Announcer::announce`] would skip the notification now (a read only).
    fn would_skip(&self, subscribers: usize) -> bool {
        self.pollers
            .as_ref()
            .is_some_and(|p| p.all_polling(subscribers, monotonic_ns()))
    }

    fn notify(&self) -> Result<(), IpcError> {
        self.notifier.notify().map_err(|e| self.send_error(&e))?;
        Ok(())
    }

    fn serve_late_joiners(&self, port: &impl UpdateConnections) -> Result<bool, IpcError> {
        let Some(joins) = &self.joins else {
            return Ok(false);
        };
        let joined = joins
            .try_wait(|_| {})
            .map_err(|e| IpcError::Wait(format!("{e:?}")))?;
        if joined == 0 {
            return Ok(false);
        }
        port.update_connections().map_err(|e| IpcError::Send {
            service: self.service.clone(),
            detail: format!("{e:?}"),
        })?;
        self.notify()?;
        Ok(true)
    }

    fn joins_fd(&self) -> Option<RawFd> {
        self.joins
            .as_ref()
            .map(|l| unsafe { l.file_descriptor().native_handle() })
    }
}

/// Publishes one fixed-size message type.
#[derive(Debug)]
pub struct Publisher<T: FixedTopic> {
    port: iceoryx2::port::publisher::Publisher<Svc, T::Payload, ()>,
    announcer: Announcer,
    factory: iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, T::Payload, ()>,
}

impl<T: FixedTopic> Publisher<T> {
    /// Sends one message (written straight into shared memory) and wakes the subscribers.
    pub fn send(&self, value: T::Payload) -> Result<(), IpcError> {
        let sample = self
            .port
            .loan_uninit()
            .map_err(|e| self.announcer.send_error(&e))?;
        sample
            .write_payload(value)
            .send()
            .map_err(|e| self.announcer.send_error(&e))?;
        self.announcer
            .announce(self.factory.dynamic_config().number_of_subscribers())
    }

    /// Walks the send path without sending: loans a sample and gives it back, and reads what
    /// the next [`Publisher::send`] will read to decide whether to notify.
    ///
    /// After a few milliseconds asleep a process's caches and TLB are cold (on a VM the host
    /// runs other work on the core), and the first send costs 10-15 us instead of 0.3 us
    /// (measured here). Calling this shortly before a send that must be fast moves that cost
    /// off the critical path: the base before it stamps its odometry, the local planner while
    /// it polls for odometry (see [`Subscriber::wait_preparing`]).
    pub fn prepare(&self) -> Result<(), IpcError> {
        let sample = self
            .port
            .loan_uninit()
            .map_err(|e| self.announcer.send_error(&e))?;
        drop(sample);
        self.announcer
            .would_skip(self.factory.dynamic_config().number_of_subscribers());
        Ok(())
    }

    /// For history topics: if subscribers joined since the last call, hands them the latest
    /// message. Call it when [`Publisher::joins_fd`] becomes readable (or periodically).
    /// Returns whether anyone joined.
    pub fn serve_late_joiners(&self) -> Result<bool, IpcError> {
        self.announcer.serve_late_joiners(&self.port)
    }

    /// For history topics, the descriptor that becomes readable when a subscriber joins.
    pub fn joins_fd(&self) -> Option<RawFd> {
        self.announcer.joins_fd()
    }
}

/// Publishes one slice message type (header + elements).
#[derive(Debug)]
pub struct SlicePublisher<T: SliceTopic> {
    port: iceoryx2::port::publisher::Publisher<Svc, [T::Element], T::Header>,
    announcer: Announcer,
    factory: iceoryx2::service::port_factory::publish_subscribe::PortFactory<
        Svc,
        [T::Element],
        T::Header,
    >,
}

impl<T: SliceTopic> SlicePublisher<T> {
    /// Loans `len` elements of shared memory, lets `fill` write the header and every element
    /// in place (no intermediate buffer), sends, and wakes the subscribers.
    pub fn send_with(
        &self,
        len: usize,
        fill: impl FnOnce(&mut T::Header, &mut [MaybeUninit<T::Element>]),
    ) -> Result<(), IpcError> {
        let mut sample = self
            .port
            .loan_slice_uninit(len)
            .map_err(|e| self.announcer.send_error(&e))?;
        let mut header = T::Header::default();
        fill(&mut header, sample.payload_mut());
        *sample.user_header_mut() = header;
        // SAFETY: `fill` is documented to write every element; the element types are plain
        // data (ZeroCopySend + Copy), so even a careless `fill` exposes no invalid value
        // beyond stale bytes of a previous sample.
        let sample = unsafe { sample.assume_init() };
        sample.send().map_err(|e| self.announcer.send_error(&e))?;
        self.announcer
            .announce(self.factory.dynamic_config().number_of_subscribers())
    }

    /// As [`Publisher::prepare`], for a message of `len` elements.
    pub fn prepare(&self, len: usize) -> Result<(), IpcError> {
        let sample = self
            .port
            .loan_slice_uninit(len)
            .map_err(|e| self.announcer.send_error(&e))?;
        drop(sample);
        self.announcer
            .would_skip(self.factory.dynamic_config().number_of_subscribers());
        Ok(())
    }

    /// Sends a header and a copy of `elements` (one copy, straight into shared memory).
    pub fn send_slice(&self, header: T::Header, elements: &[T::Element]) -> Result<(), IpcError> {
        self.send_with(elements.len(), |h, out| {
            *h = header;
            for (o, e) in out.iter_mut().zip(elements) {
                o.write(*e);
            }
        })
    }

    /// See [`Publisher::serve_late_joiners`].
    pub fn serve_late_joiners(&self) -> Result<bool, IpcError> {
        self.announcer.serve_late_joiners(&self.port)
    }

    /// See [`Publisher::joins_fd`].
    pub fn joins_fd(&self) -> Option<RawFd> {
        self.announcer.joins_fd()
    }
}

/// The receiving half shared by both subscriber kinds: the listener to sleep on, and the count
/// of refused messages.
#[derive(Debug)]
struct Wakeup {
    /// This subscriber's slot among the service's pollers (`None`: always notified).
    poll_slot: Option<PollSlot>,
    /// Set by `never_notify`: publishers skip it, and receiving does not drain its listener.
    sampling: Cell<bool>,
    listener: Listener<Svc>,
    rejected: Cell<u64>,
    last_rejection: RefCell<Option<InvalidMessage>>,
    service: String,
}

/// A claimed slot in a service's [`Pollers`], given back on drop.
#[derive(Debug)]
struct PollSlot {
    pollers: Pollers,
    slot: usize,
}

impl Drop for PollSlot {
    fn drop(&mut self) {
        self.pollers.release(self.slot);
    }
}

/// Holds a subscriber's polling lease while alive; dropping it ends the lease (with the fence
/// after which the caller must look for samples once more before sleeping).
struct PollLease<'a>(Option<&'a PollSlot>);

impl PollLease<'_> {
    fn renew(&self, now_ns: u64) {
        if let Some(s) = self.0 {
            s.pollers.renew(s.slot, now_ns + LEASE_NS);
        }
    }
}

impl Drop for PollLease<'_> {
    fn drop(&mut self) {
        if let Some(s) = self.0 {
            s.pollers.end(s.slot);
        }
    }
}

impl Wakeup {
    /// Consumes pending notifications. Called before receiving, so a sample that arrives after
    /// the receive loop leaves a fresh notification behind and is never missed.
    fn drain(&self) -> Result<(), IpcError> {
        self.listener
            .try_wait(|_| {})
            .map_err(|e| IpcError::Wait(format!("{e:?}")))?;
        Ok(())
    }

    /// The descriptor to sleep on. Sleeping needs notifications: it ends `never_notify`.
    fn fd(&self) -> RawFd {
        self.stop_sampling();
        unsafe { self.listener.file_descriptor().native_handle() }
    }

    /// Ends `never_notify` (with the fence after which the caller must look once more before
    /// sleeping, as after polling).
    fn stop_sampling(&self) {
        if self.sampling.replace(false) {
            if let Some(s) = &self.poll_slot {
                s.pollers.end(s.slot);
            }
        }
    }

    fn reject(&self, why: InvalidMessage) {
        self.rejected.set(self.rejected.get() + 1);
        *self.last_rejection.borrow_mut() = Some(why);
    }

    fn receive_err(&self, e: impl core::fmt::Debug) -> IpcError {
        IpcError::Receive {
            service: self.service.clone(),
            detail: format!("{e:?}"),
        }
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

/// Messages refused since the last call, and the reason for the last one.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejections {
    /// How many.
    pub count: u64,
    /// Why the last one was refused.
    pub last: InvalidMessage,
}

macro_rules! subscriber_common {
    () => {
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
        pub fn receive(&self) -> Result<Option<<Self as Receive>::Item>, IpcError> {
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
        /// A notification is a syscall on the sender's critical path, and wakes the process:
        /// the global planner, which only needs the robot's pose when it plans, was woken by
        /// every odometry message at 200 Hz. Receiving then makes no syscall either. Waiting
        /// on this subscriber afterwards (any `wait`, or [`wait_any`]) ends the arrangement:
        /// it is notified again. Without the shared-memory registry it has no effect.
        pub fn never_notify(&self) {
            if let Some(s) = &self.wakeup.poll_slot {
                self.wakeup.sampling.set(true);
                s.pollers.renew(s.slot, u64::MAX);
            }
        }

        /// The newest valid message, dropping older ones; `None` when nothing new arrived.
        pub fn latest(&self) -> Result<Option<<Self as Receive>::Item>, IpcError> {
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
        ) -> Result<Option<<Self as Receive>::Item>, IpcError> {
            self.wait_preparing(waiter, sent, deadline, || ())
        }

        /// As [`Self::wait_with`], and runs `prepare` once when polling begins: time spent
        /// waiting anyway, in which to warm what must be fast once the message is in, such
        /// as the answer's [`Publisher::prepare`]. Not run when the waiter only sleeps.
        pub fn wait_preparing(
            &self,
            waiter: &mut Waiter,
            sent: Option<Instant>,
            deadline: Instant,
            prepare: impl FnOnce(),
        ) -> Result<Option<<Self as Receive>::Item>, IpcError> {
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

        /// Sleeps until a valid message arrives (returns the newest) or `timeout` passes
        /// (returns `None`, also on SIGINT/SIGTERM).
        pub fn wait(&self, timeout: Duration) -> Result<Option<<Self as Receive>::Item>, IpcError> {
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
    };
}

/// How a subscriber waits for its next message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WaitStrategy {
    /// Sleep until notified (an iceoryx2 event: a Unix datagram wakes the process).
    Block,
    /// Poll without sleeping: lowest latency, a whole core. For experiments only.
    Spin,
    /// Learn when the message is due (the period and phase of periodic messages, or the
    /// delay of an answer after its request), sleep until shortly before, poll for a bounded
    /// window, then fall back to sleeping. The default: in `launch bench latency` (six runs,
    /// 2026-12-17) its p50 was 0.20-0.26x `Block`'s and 0.25-0.33x a Unix socket's (no
    /// notification is sent while the other side polls), its p99 0.27-0.63x the socket's, at
    /// about `Block`'s CPU (2.8-4.7 % of a core, both sides, 200 Hz); its p99.9 is worse than
    /// `Block`'s (0.1-0.3 % of ticks take milliseconds).
    #[default]
    Adaptive,
}

impl WaitStrategy {
    /// Every strategy, in the order the benchmark reports them.
    const ALL: [WaitStrategy; 3] = [Self::Adaptive, Self::Block, Self::Spin];

    /// The strategy as the command line and the launch file spell it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Block => "block",
            Self::Spin => "spin",
            Self::Adaptive => "adaptive",
        }
    }
}

impl std::str::FromStr for WaitStrategy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|w| w.name() == s)
            .ok_or_else(|| format!("wait strategy must be block, spin or adaptive, got {s:?}"))
    }
}

/// The state of one waiting strategy: what it has learned about when messages arrive.
///
/// Adaptive waiting keeps two estimates, each an exponentially weighted mean with its mean
/// absolute deviation: the delay of an answer after its request, and how far periodic
/// messages arrive from the ticks of a tracked period and phase (`Ticks`). It sleeps (no
/// CPU) until `expected - guard`, polls until
/// `expected + window`, and then sleeps on the notification as `Block` does, so a late
/// or missing message costs at most the window of polling. The guard is a few deviations
/// wide, bounded by [`Waiter::MAX_GUARD`] (periodic messages) or [`Waiter::MAX_ANSWER_GUARD`]
/// (answers). The window is [`Waiter::TICK_WINDOW`] for a periodic message, and for an
/// answer a few deviations wide, at most [`Waiter::MAX_WINDOW`]. Until an estimate is
/// learned it polls the widest: an answer (after the first) from its request for
/// [`Waiter::MAX_WINDOW`], a periodic message from [`Waiter::MAX_GUARD`] before the tick its
/// first two arrivals predict.
///
/// A third estimate is how late this process's own timed sleeps end: on a VM a 5 ms sleep
/// ends 50-165 us late, so without it the waiter woke after the message had come and was
/// woken by the notification, as `Block` is, 80 % of the time (measured). The sleep is cut
/// short by that lateness (mean + 2 deviations, at most 250 us: `TimerLead`).
#[derive(Debug, Clone)]
pub struct Waiter {
    strategy: WaitStrategy,
    delay: Estimate,
    ticks: Ticks,
    timer: TimerLead,
}

/// The period and phase of a periodic message, tracked from its arrivals (an alpha-beta
/// tracker), and how far arrivals fall from the tracked ticks.
///
/// Why the phase and not just the period: a periodic sender sleeps until each tick and its
/// timer wakes it 50-280 us late on a VM. Predicting the next arrival as the last one plus
/// the period carries the last tick's lateness over, so after every late tick the receiver
/// woke after an on-time message had come. Tracked ticks sit at the sender's mean lateness,
/// and the arrivals' deviation from them is that of one lateness, not of a difference of two.
#[derive(Debug, Clone, Default)]
struct Ticks {
    /// The tracked tick the next arrival is expected at.
    next: Option<Instant>,
    /// Seconds.
    period: f64,
    /// Arrival minus tracked tick, seconds.
    residual: Estimate,
    /// Arrivals in a row too far from their ticks.
    outliers: u32,
    last_arrival: Option<Instant>,
    /// Arrivals since tracking (re)started, the two it started from included.
    arrivals: u32,
}

impl Ticks {
    /// Weight of a residual in the phase.
    const ALPHA: f64 = 0.1;
    /// Weight of a residual in the period: critically damped for `ALPHA`
    /// (beta = alpha^2 / (2 - alpha)).
    const BETA: f64 = Self::ALPHA * Self::ALPHA / (2.0 - Self::ALPHA);
    /// Until the residuals are learned, an arrival further than this share of the period from
    /// its tick is an outlier.
    const RESYNC: f64 = 0.25;
    /// Once they are, an arrival is an outlier beyond a few deviations of them, but never
    /// within this share of the period: the track lags a little while it settles, and a
    /// tight bound made it start again and again.
    const OUTLIER: f64 = 0.05;
    /// Consecutive outliers that mean the period or the phase changed: tracking starts again.
    const OUTLIERS: u32 = 3;

    /// Learns from a message that arrived at `now`.
    fn add(&mut self, now: Instant) {
        let last = self.last_arrival.replace(now);
        let Some(tick) = self.next else {
            if let Some(last) = last {
                self.start(now, (now - last).as_secs_f64());
            }
            return;
        };
        // A late or early arrival (a sender's timer waking it a millisecond late, a receiver
        // that took it late) moves the track by a bounded step only: unbounded, one 1 ms
        // outlier moved the period by 5 us, and the drift made the receiver wake late for
        // the next 20 ticks.
        let bound = if self.residual.ready() {
            (4.0 * self.residual.deviation + Waiter::MIN_GUARD.as_secs_f64())
                .max(Self::OUTLIER * self.period)
        } else {
            Self::RESYNC * self.period
        };
        let r = signed_secs(now, tick);
        if r.abs() > bound {
            self.outliers += 1;
            if self.outliers >= Self::OUTLIERS {
                let period = last.map_or(self.period, |l| (now - l).as_secs_f64());
                *self = Ticks {
                    last_arrival: Some(now),
                    ..Ticks::default()
                };
                self.start(now, period);
                return;
            }
        } else {
            self.outliers = 0;
        }
        let r = r.clamp(-bound, bound);
        self.residual.add(r);
        self.arrivals = self.arrivals.saturating_add(1);
        let (alpha, beta) = Self::gains(self.arrivals);
        self.period += beta * r;
        self.next = Some(offset(tick, alpha * r + self.period));
    }

    /// The gains for the `n`-th arrival of a track: those of a least-squares line through
    /// all `n` until they fall to the steady `ALPHA` and `BETA` (about 40 arrivals).
    ///
    /// Why: a track starts from one interval, off by the difference of two latenesses
    /// (up to 230 us on this VM). With the steady gains from the start, that error drifted the
    /// track past its bounds before it was corrected, and with lateness alternating by 120 us
    /// it started again and again and was never ready. A line through the arrivals so far is
    /// the best estimate there is, and it is the alpha-beta tracker with these gains.
    fn gains(n: u32) -> (f64, f64) {
        let n = f64::from(n.max(2));
        let alpha = 2.0 * (2.0 * n - 1.0) / (n * (n + 1.0));
        let beta = 6.0 / (n * (n + 1.0));
        (alpha.max(Self::ALPHA), beta.max(Self::BETA))
    }

    fn start(&mut self, now: Instant, period: f64) {
        self.period = period;
        self.next = (period > 0.0).then(|| offset(now, period));
        self.arrivals = 2;
    }

    /// The tracked tick of the next arrival, once two arrivals gave a period, and whether
    /// enough arrivals fell near their ticks for their spread to be known.
    fn expected(&self) -> Option<(Instant, bool)> {
        self.next.map(|next| (next, self.residual.ready()))
    }
}

/// `a - b` in seconds, negative when `a` is earlier.
fn signed_secs(a: Instant, b: Instant) -> f64 {
    if a >= b {
        (a - b).as_secs_f64()
    } else {
        -(b - a).as_secs_f64()
    }
}

/// `t + secs`, for `secs` of either sign.
fn offset(t: Instant, secs: f64) -> Instant {
    let d = Duration::from_secs_f64(secs.abs());
    if secs >= 0.0 {
        t + d
    } else {
        t.checked_sub(d).unwrap_or(t)
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Estimate {
    mean: f64,
    deviation: f64,
    samples: u32,
}

impl Estimate {
    /// Samples before an estimate is trusted.
    const WARMUP: u32 = 8;
    /// Weight of a new sample.
    const GAIN: f64 = 0.1;

    fn add(&mut self, x: f64) {
        if self.samples == 0 {
            self.mean = x;
            self.deviation = 0.0;
        } else {
            let err = x - self.mean;
            self.mean += Self::GAIN * err;
            self.deviation += Self::GAIN * (err.abs() - self.deviation);
        }
        self.samples = self.samples.saturating_add(1);
    }

    fn ready(&self) -> bool {
        self.samples >= Self::WARMUP
    }
}

impl Waiter {
    /// The longest adaptive polling before a periodic message is due: paid on every tick
    /// whose sender's lateness varies this much. At 200 Hz a waiter polling this long uses 3%
    /// of a core. Against 50 us, the transport's p99 fell from 69 to 60 us (medians of 12
    /// alternating runs, p50 unchanged) for 3.6% of a core instead of 2.8% (both sides).
    pub const MAX_GUARD: Duration = Duration::from_micros(150);
    /// The longest adaptive polling before an answer is due, counted from its request: the
    /// requester polls through most of the other side's compute. In the stack (a DWA tick of
    /// ~110 us) the loop's p50 fell from 144-159 us to 113-125 us against polling at most
    /// 50 us of it (measured side by side), for about 2% of a core at 200 Hz.
    pub const MAX_ANSWER_GUARD: Duration = Duration::from_micros(400);
    /// The longest adaptive polling after a message is due. It is spent only when the message
    /// is late, so a long one costs little CPU, and it saves a late message the second
    /// wake-up: with 50 us the transport p99 was 127-138 us, with 500 us 73-108 us, at the
    /// same CPU (measured side by side).
    pub const MAX_WINDOW: Duration = Duration::from_micros(500);
    /// How long adaptive polling goes on after a periodic message is due (at most half its
    /// period). On this VM about 1 % of the base's ticks go out 0.4-4 ms late (its vCPU or
    /// timer held up by the host). With a window of a few deviations the planner had gone back
    /// to sleep by then and paid a wake-up by notification, 50-100 us more than polling. The
    /// window is spent only when the message is late, and only once when the sender stops
    /// (its next tick is then expected in the past). Over five alternating runs the stack's
    /// p99 beyond the DWA's compute p99 fell from a median 44 to 35 us; a window this long
    /// for answers too gained nothing more, and cost the transport 0.2-0.6 % of a core.
    pub const TICK_WINDOW: Duration = Duration::from_millis(2);
    /// The earliest adaptive waking before a message is due.
    pub const MIN_GUARD: Duration = Duration::from_micros(30);

    /// A waiter with `strategy` and nothing learned yet.
    pub fn new(strategy: WaitStrategy) -> Self {
        Waiter {
            strategy,
            delay: Estimate::default(),
            ticks: Ticks::default(),
            timer: TimerLead::default(),
        }
    }

    /// The strategy.
    pub fn strategy(&self) -> WaitStrategy {
        self.strategy
    }

    /// When the next message is expected, and how long to poll around it.
    fn expected(&self, sent: Option<Instant>) -> Option<(Instant, Duration, Duration)> {
        // when it is due, how long until then at most, its spread, and the most to poll before
        let (due, ahead, est, max_guard, tick_window) = match sent {
            Some(sent) if self.delay.ready() => {
                let delay = Duration::from_secs_f64(self.delay.mean.max(0.0));
                (
                    sent + delay,
                    delay,
                    self.delay,
                    Self::MAX_ANSWER_GUARD,
                    None,
                )
            }
            // Still learning the delay, once an answer showed the other side is there: poll
            // from the request for the longest window. Sleeping instead, the first answers
            // were woken by notification (60-170 us in the stack), and those few ticks made
            // up half of its slowest 1 % (2,000 ticks).
            Some(sent) if self.delay.samples > 0 => {
                return Some((sent, Duration::ZERO, Self::MAX_WINDOW))
            }
            Some(_) => return None,
            None => {
                let (due, learned) = self.ticks.expected()?;
                let period = Duration::from_secs_f64(self.ticks.period.max(0.0));
                let window = Self::TICK_WINDOW.min(period / 2);
                if !learned {
                    // still learning the phase: the widest guard, as for a first answer
                    let guard = Self::MAX_GUARD.min(period);
                    return Some((due - guard, guard, window));
                }
                (
                    due,
                    period,
                    self.ticks.residual,
                    Self::MAX_GUARD,
                    Some(window),
                )
            }
        };
        let spread = Duration::from_secs_f64((4.0 * est.deviation).max(0.0));
        let guard = (spread + Self::MIN_GUARD).min(ahead).min(max_guard);
        let window =
            tick_window.unwrap_or_else(|| (spread * 4 + Self::MIN_GUARD * 2).min(Self::MAX_WINDOW));
        Some((due - guard, guard, window))
    }

    fn learn(&mut self, sent: Option<Instant>, now: Instant) {
        match sent {
            Some(sent) => self.delay.add((now - sent).as_secs_f64()),
            None => self.ticks.add(now),
        }
    }

    /// Waits on descriptor `fd` until `try_take` yields or `deadline` passes. `try_take(true)`
    /// may make syscalls (drain notifications); `try_take(false)` must not (it is polled).
    fn wait<T>(
        &mut self,
        fd: RawFd,
        poll_slot: Option<&PollSlot>,
        sent: Option<Instant>,
        deadline: Instant,
        prepare: impl FnOnce(),
        mut try_take: impl FnMut(bool) -> Result<Option<T>, IpcError>,
    ) -> Result<Option<T>, IpcError> {
        let done = |this: &mut Self, v: T| {
            this.learn(sent, Instant::now());
            Ok(Some(v))
        };
        // No syscall before the first look: this is on the critical path when an answer is
        // awaited right after its request. A stale notification is drained before any sleep
        // (it ends the adaptive pre-sleep at once, which then looks again and drains).
        if let Some(v) = try_take(false)? {
            return done(self, v);
        }
        let spin_until = match self.strategy {
            WaitStrategy::Block => None,
            WaitStrategy::Spin => Some(deadline),
            WaitStrategy::Adaptive => match self.expected(sent) {
                None => None,
                Some((wake, guard, window)) => {
                    // Sleep until shortly before the message is due, woken early if it comes.
                    // A notification can trail the sample it announces (the sample was taken
                    // by polling before it arrived): such a stale wake-up is consumed and the
                    // sleep goes on, rather than turning into a long poll.
                    let wake = wake.min(deadline);
                    let sleep_until = wake - self.timer.lead();
                    loop {
                        let now = Instant::now();
                        if now >= sleep_until {
                            break;
                        }
                        if wait_fds(&[fd], sleep_until - now)? == 0 {
                            self.timer.woke(sleep_until);
                        } else if let Some(v) = try_take(true)? {
                            return done(self, v);
                        }
                        if Node::termination_requested() {
                            return Ok(None);
                        }
                    }
                    Some((wake + guard + window).min(deadline))
                }
            },
        };
        if let Some(until) = spin_until {
            // while polling, publishers may skip notifying this subscriber; the lease ends
            // (and the loop below looks once more) before any sleep
            let lease = PollLease(poll_slot);
            prepare();
            while Instant::now() < until {
                lease.renew(monotonic_ns());
                if let Some(v) = try_take(false)? {
                    drop(lease);
                    return done(self, v);
                }
                if Node::termination_requested() {
                    return Ok(None);
                }
                // Yield rather than spin: a process this one woke is often queued on this
                // CPU (Unix-socket wake-ups are "sync", made for a waker about to sleep), and
                // a spinning waker kept it from running: adaptive's p50 was 100 us against
                // block's 56 us when the base polled for its answer (measured).
                // SAFETY: sched_yield has no arguments and cannot fail.
                unsafe { libc::sched_yield() };
            }
        }
        loop {
            if let Some(v) = try_take(true)? {
                return done(self, v);
            }
            let now = Instant::now();
            if now >= deadline || Node::termination_requested() {
                return Ok(None);
            }
            wait_fds(&[fd], deadline - now)?;
        }
    }
}

/// What a subscriber yields.
pub trait Receive {
    /// The sample type.
    type Item;
}

/// Subscribes to one fixed-size message type.
#[derive(Debug)]
pub struct Subscriber<T: FixedTopic> {
    port: iceoryx2::port::subscriber::Subscriber<Svc, T::Payload, ()>,
    wakeup: Wakeup,
}

impl<T: FixedTopic> Receive for Subscriber<T> {
    type Item = Sample<T>;
}

impl<T: FixedTopic> Subscriber<T> {
    /// The next valid message in arrival order, without waiting and without touching the
    /// notifications; invalid ones are counted and skipped.
    fn receive_raw(&self) -> Result<Option<Sample<T>>, IpcError> {
        loop {
            let Some(sample) = self
                .port
                .receive()
                .map_err(|e| self.wakeup.receive_err(e))?
            else {
                return Ok(None);
            };
            match sample.payload().validate() {
                Ok(()) => return Ok(Some(sample)),
                Err(why) => self.wakeup.reject(why),
            }
        }
    }

    subscriber_common!();
}

impl<T: FixedTopic> Wakeable for Subscriber<T> {
    fn wake_fd(&self) -> RawFd {
        self.wakeup.fd()
    }
}

/// Subscribes to one slice message type.
#[derive(Debug)]
pub struct SliceSubscriber<T: SliceTopic> {
    port: iceoryx2::port::subscriber::Subscriber<Svc, [T::Element], T::Header>,
    wakeup: Wakeup,
}

impl<T: SliceTopic> Receive for SliceSubscriber<T> {
    type Item = SliceSample<T>;
}

impl<T: SliceTopic> SliceSubscriber<T> {
    /// The next valid message in arrival order, without waiting and without touching the
    /// notifications; invalid ones are counted and skipped.
    fn receive_raw(&self) -> Result<Option<SliceSample<T>>, IpcError> {
        loop {
            let Some(sample) = self
                .port
                .receive()
                .map_err(|e| self.wakeup.receive_err(e))?
            else {
                return Ok(None);
            };
            match T::validate(sample.user_header(), sample.payload()) {
                Ok(()) => return Ok(Some(sample)),
                Err(why) => self.wakeup.reject(why),
            }
        }
    }

    subscriber_common!();
}

impl<T: SliceTopic> Wakeable for SliceSubscriber<T> {
    fn wake_fd(&self) -> RawFd {
        self.wakeup.fd()
    }
}

/// A raw descriptor as a [`Wakeable`] (e.g. [`Publisher::joins_fd`]).
#[derive(Debug, Clone, Copy)]
pub struct Fd(pub RawFd);

impl Wakeable for Fd {
    fn wake_fd(&self) -> RawFd {
        self.0
    }
}

/// Sleeps until one of `sources` has something to do or `timeout` passes; returns a bit mask
/// of the ready sources (bit i for `sources[i]`, at most 64), 0 on timeout or when a signal
/// interrupted the sleep (check [`Node::termination_requested`]).
pub fn wait_any(sources: &[&dyn Wakeable], timeout: Duration) -> Result<u64, IpcError> {
    let fds: Vec<RawFd> = sources.iter().map(|s| s.wake_fd()).collect();
    wait_fds(&fds, timeout)
}

fn wait_fds(fds: &[RawFd], timeout: Duration) -> Result<u64, IpcError> {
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

/// Makes the calling thread's timed sleeps (and those of threads it starts later) end when
/// asked, not up to 50 us later (Linux's default timer slack).
pub fn without_timer_slack() {
    // SAFETY: prctl with PR_SET_TIMERSLACK takes a plain integer.
    unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong) };
}

/// Sleeps until `deadline` on the monotonic clock (an absolute deadline: periodic loops do
/// not drift by the time their work took).
pub fn sleep_until(deadline: Instant) {
    let now = Instant::now();
    if deadline <= now {
        return;
    }
    let target = crate::clock::monotonic_ns() + (deadline - now).as_nanos() as u64;
    let ts = libc::timespec {
        tv_sec: (target / 1_000_000_000) as libc::time_t,
        tv_nsec: (target % 1_000_000_000) as libc::c_long,
    };
    // SAFETY: a valid timespec; EINTR just ends the sleep early.
    unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            std::ptr::null_mut(),
        )
    };
}

/// How late this process's timed sleeps end, learned from them: a sleep meant to end by a
/// time is asked to end this much earlier.
#[derive(Debug, Clone, Default)]
struct TimerLead {
    oversleep: Estimate,
}

impl TimerLead {
    /// The most a sleep is cut short.
    const MAX: Duration = Duration::from_micros(250);

    /// How much earlier than it must end to ask a sleep to end.
    fn lead(&self) -> Duration {
        if !self.oversleep.ready() {
            return Duration::ZERO;
        }
        let lead = self.oversleep.mean + 2.0 * self.oversleep.deviation;
        Duration::from_secs_f64(lead.max(0.0)).min(Self::MAX)
    }

    /// Learns from a sleep asked to end at `asked` that has just ended on its timer.
    fn woke(&mut self, asked: Instant) {
        let late = Instant::now().saturating_duration_since(asked);
        self.oversleep.add(late.as_secs_f64());
    }
}

/// A periodic loop's sleeps, ending on its ticks rather than up to a timer's lateness after
/// them (50-280 us on a VM).
///
/// It sleeps until shortly before each tick, by the lateness its timer has shown, and yields
/// the CPU until the tick. A sender publishing on its ticks lets a receiver waiting adaptively
/// expect each message closely: with the bench's base on a ticker, the adaptive transport's p99
/// fell from 64 to 42 us at the same CPU of both sides (medians of seven alternating runs).
#[derive(Debug, Default)]
pub struct Ticker {
    timer: TimerLead,
}

impl Ticker {
    /// A ticker with nothing learned yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sleeps until `tick`.
    pub fn sleep_until(&mut self, tick: Instant) {
        let wake = tick.checked_sub(self.timer.lead()).unwrap_or(tick);
        if wake > Instant::now() {
            sleep_until(wake);
            self.timer.woke(wake);
        }
        while Instant::now() < tick {
            // SAFETY: sched_yield has no arguments and cannot fail.
            unsafe { libc::sched_yield() };
        }
    }
}

/// One live service of the stack, as `topic list` shows it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceEntry {
    /// The full service name (`zeronav/<ns>/<topic>`).
    pub name: String,
    /// "publish_subscribe" or "event".
    pub pattern: &'static str,
}

/// Lists the stack's live services, in `namespace` or in every namespace.
pub fn list_services(namespace: Option<&str>) -> Result<Vec<ServiceEntry>, IpcError> {
    quiet_iceoryx2_logs();
    let prefix = match namespace {
        Some(ns) => format!("{}/{ns}/", topics::PREFIX),
        None => format!("{}/", topics::PREFIX),
    };
    let mut out = Vec::new();
    <Svc as iceoryx2::service::Service>::list(iceoryx2::config::Config::global_config(), |s| {
        let name = s.static_details.name().as_str().to_string();
        if name.starts_with(&prefix) {
            let pattern = match s.static_details.messaging_pattern() {
                StaticPattern::PublishSubscribe(_) => "publish_subscribe",
                StaticPattern::Event(_) => "event",
                _ => "other",
            };
            out.push(ServiceEntry { name, pattern });
        }
        CallbackProgression::Continue
    })
    .map_err(|e| IpcError::Receive {
        service: prefix.clone(),
        detail: format!("{e:?}"),
    })?;
    out.sort_by(|a, b| a.name.cmp(&b.name).then(a.pattern.cmp(b.pattern)));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::Odometry;
    use crate::topics::OdomTopic;
    use std::sync::mpsc;

    fn namespace(tag: &str) -> String {
        format!("ipc-test-{tag}-{}", std::process::id())
    }

    /// Whether `publisher` would skip its notification now.
    fn would_skip(publisher: &Publisher<OdomTopic>) -> bool {
        assert!(publisher.announcer.pollers.is_some(), "shared memory");
        let subscribers = publisher.factory.dynamic_config().number_of_subscribers();
        publisher.announcer.would_skip(subscribers)
    }

    #[test]
    fn a_wait_strategy_is_spelt_one_way_on_the_command_line_and_in_launch_files() {
        for w in WaitStrategy::ALL {
            assert_eq!(w.name().parse::<WaitStrategy>(), Ok(w));
            assert_eq!(
                serde_json::to_value(w).unwrap(),
                w.name(),
                "serde spells it too"
            );
        }
        let err = "fast".parse::<WaitStrategy>().unwrap_err();
        assert!(err.contains("\"fast\""), "{err}");
    }

    #[test]
    fn prepare_sends_nothing_and_gives_every_sample_back() {
        let ns = namespace("prepare");
        let node = Node::new(&ns, "both").unwrap();
        let odom = node.publisher::<OdomTopic>().unwrap();
        let sub = node.subscriber::<OdomTopic>().unwrap();
        // far more than the samples a publisher may hold: a kept loan would exhaust them
        for _ in 0..1000 {
            odom.prepare().unwrap();
        }
        assert!(
            sub.receive().unwrap().is_none(),
            "prepare delivered something"
        );
        odom.send(Odometry {
            seq: 7,
            ..Odometry::default()
        })
        .unwrap();
        assert_eq!(sub.receive().unwrap().expect("the message").seq, 7);
        assert!(sub.receive().unwrap().is_none());
    }

    #[test]
    fn a_subscriber_that_never_wants_notifications_is_skipped_and_still_samples() {
        let ns = namespace("never");
        let node = Node::new(&ns, "both").unwrap();
        let odom = node.publisher::<OdomTopic>().unwrap();
        let sampler = node.subscriber::<OdomTopic>().unwrap();
        assert!(!would_skip(&odom), "a sleeping subscriber is notified");
        sampler.never_notify();
        assert!(would_skip(&odom), "nobody wants the notification");
        odom.send(Odometry {
            seq: 3,
            ..Odometry::default()
        })
        .unwrap();
        assert_eq!(sampler.latest().unwrap().expect("the message").seq, 3);
        {
            let other = node.subscriber::<OdomTopic>().unwrap();
            assert!(
                !would_skip(&odom),
                "a second, sleeping subscriber is notified"
            );
            drop(other);
        }
        assert!(would_skip(&odom));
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
            assert!(would_skip(&odom));
            wait(&sampler);
            assert!(!would_skip(&odom), "after {how} it must be notified again");
        }
    }

    #[test]
    fn an_answer_is_polled_for_longer_before_it_is_due_than_a_periodic_message() {
        // both vary by +-60 us: a spread wider than a periodic message's guard allows
        let jitter = |k: u64| Duration::from_micros(120 * (k % 2));
        let t0 = Instant::now();
        let mut answers = Waiter::new(WaitStrategy::Adaptive);
        let mut ticks = Waiter::new(WaitStrategy::Adaptive);
        for k in 0..50 {
            let request = t0 + Duration::from_millis(5 * k);
            answers.learn(
                Some(request),
                request + Duration::from_micros(130) + jitter(k),
            );
            ticks.learn(None, request + jitter(k));
        }
        let request = t0 + Duration::from_secs(1);
        let (_, answer_guard, answer_window) = answers.expected(Some(request)).unwrap();
        let (_, tick_guard, tick_window) = ticks.expected(None).unwrap();
        assert_eq!(tick_guard, Waiter::MAX_GUARD);
        assert!(answer_guard > Waiter::MAX_GUARD, "{answer_guard:?}");
        assert!(
            answer_guard <= Duration::from_micros(300),
            "{answer_guard:?}"
        );
        // after it is due, a late message of either kind is polled for well past the guard;
        // a late tick for up to half the period (its sender was held up)
        assert!(answer_window > 2 * Waiter::MAX_GUARD && answer_window <= Waiter::MAX_WINDOW);
        assert_eq!(
            tick_window,
            Waiter::TICK_WINDOW.min(Duration::from_micros(2500))
        );
    }

    #[test]
    fn a_waiter_still_learning_polls_widest_for_first_answers_and_ticks() {
        let t0 = Instant::now();
        let mut waiter = Waiter::new(WaitStrategy::Adaptive);
        // an answer: nothing to go on before the first (the other side may not be there)
        assert!(waiter.expected(Some(t0)).is_none());
        waiter.learn(Some(t0), t0 + Duration::from_micros(200));
        // then from its request, for the longest window
        let t1 = t0 + Duration::from_millis(5);
        let (poll_from, guard, window) = waiter.expected(Some(t1)).unwrap();
        assert_eq!(
            (poll_from, guard, window),
            (t1, Duration::ZERO, Waiter::MAX_WINDOW)
        );
        // a periodic message: nothing to go on before two arrivals give a period
        assert!(waiter.expected(None).is_none());
        waiter.learn(None, t0);
        assert!(waiter.expected(None).is_none());
        waiter.learn(None, t0 + Duration::from_millis(5));
        // then the widest guard before the next tick, and the tick window after it
        let (poll_from, guard, window) = waiter.expected(None).unwrap();
        assert_eq!(guard, Waiter::MAX_GUARD);
        assert_eq!(poll_from + guard, t0 + Duration::from_millis(10));
        assert_eq!(window, Waiter::TICK_WINDOW);
        // once learned, the guard narrows to the arrivals' spread (here none)
        for k in 2..20 {
            waiter.learn(None, t0 + Duration::from_millis(5 * k));
        }
        let (_, guard, _) = waiter.expected(None).unwrap();
        assert!(
            guard < Waiter::MIN_GUARD + Duration::from_micros(5),
            "{guard:?}"
        );
    }

    #[test]
    fn a_periodic_sender_that_stopped_is_polled_for_once_at_most() {
        let ns = namespace("stopped");
        let node = Node::new(&ns, "n").unwrap();
        let _odom_pub = node.publisher::<OdomTopic>().unwrap();
        let odom_sub = node.subscriber::<OdomTopic>().unwrap();
        let mut waiter = Waiter::new(WaitStrategy::Adaptive);
        // 200 Hz ticks up to now; then the sender stops
        let now = Instant::now();
        for k in (1..=100u64).rev() {
            waiter.learn(None, now - Duration::from_millis(5 * k));
        }
        let (poll_from, guard, window) = waiter.expected(None).unwrap();
        assert_eq!(window, Waiter::TICK_WINDOW);
        // the first wait polls through its window and sleeps out the rest
        let got = odom_sub
            .wait_with(
                &mut waiter,
                None,
                poll_from + guard + window + Duration::from_millis(5),
            )
            .unwrap();
        assert!(got.is_none());
        // later waits expect nothing they could poll for: the next tick lies in the past
        let (poll_from, guard, window) = waiter.expected(None).unwrap();
        assert!(poll_from + guard + window < Instant::now());
    }

    /// Arrival `k` of a sender ticking every 5 ms whose timer wakes it `late(k)` us late.
    fn arrival(t0: Instant, k: u64, late: impl Fn(u64) -> u64) -> Instant {
        t0 + Duration::from_millis(5 * k) + Duration::from_micros(late(k))
    }

    #[test]
    fn after_a_late_tick_the_next_message_is_expected_on_time() {
        // lateness 60-80 us, and every 10th tick 300 us: the sender's timer on a VM
        let late = |k: u64| if k % 10 == 9 { 300 } else { 60 + 20 * (k % 2) };
        let t0 = Instant::now();
        let mut waiter = Waiter::new(WaitStrategy::Adaptive);
        for k in 0..200 {
            waiter.learn(None, arrival(t0, k, late));
        }
        // tick 199 was late; 200 comes 60 us late again: the polling must start before it,
        // where the last arrival plus the period would have been 240 us after it
        let (poll_from, guard, window) = waiter.expected(None).unwrap();
        let on_time = arrival(t0, 200, late);
        assert!(poll_from <= on_time, "{:?} after it", poll_from - on_time);
        assert!(on_time - poll_from <= guard + Duration::from_micros(60));
        // and the late tick is still polled for when it comes
        assert!(poll_from + guard + window >= arrival(t0, 200, |_| 300));
    }

    #[test]
    fn a_ticker_never_ends_a_sleep_before_its_tick() {
        let mut ticker = Ticker::new();
        let mut tick = Instant::now();
        for _ in 0..30 {
            tick += Duration::from_millis(2);
            ticker.sleep_until(tick);
            assert!(Instant::now() >= tick);
        }
        // by now it has learned to wake early and yields the rest of the way
        assert!(ticker.timer.oversleep.ready());
    }

    #[test]
    fn the_timer_lead_is_the_lateness_seen_and_bounded() {
        let mut timer = TimerLead::default();
        assert_eq!(timer.lead(), Duration::ZERO, "nothing learned: no lead");
        for _ in 0..Estimate::WARMUP {
            timer.oversleep.add(100e-6);
        }
        assert_eq!(timer.lead(), Duration::from_micros(100));
        for _ in 0..50 {
            timer.oversleep.add(5e-3);
        }
        assert_eq!(timer.lead(), TimerLead::MAX);
    }

    #[test]
    fn a_track_settles_from_its_first_ticks_when_their_lateness_alternates() {
        // lateness alternating 60 and 180 us: the first interval is 120 us off the period
        let late = |k: u64| if k.is_multiple_of(2) { 60 } else { 180 };
        let t0 = Instant::now();
        let mut waiter = Waiter::new(WaitStrategy::Adaptive);
        for k in 0..12 {
            waiter.learn(None, arrival(t0, k, late));
        }
        // after a dozen ticks it is expected between its two latenesses, and polled for
        let (poll_from, guard, _) = waiter.expected(None).expect("tracked after 12 ticks");
        let due = poll_from + guard;
        let slack = Duration::from_micros(10);
        assert!(due + slack >= arrival(t0, 12, |_| 60), "{:?}", due);
        assert!(due <= arrival(t0, 12, |_| 180) + slack);
        assert!(poll_from <= arrival(t0, 12, late));
    }

    #[test]
    fn a_changed_period_or_phase_is_learned_again() {
        let t0 = Instant::now();
        let mut waiter = Waiter::new(WaitStrategy::Adaptive);
        for k in 0..50 {
            waiter.learn(None, arrival(t0, k, |_| 70));
        }
        // the sender moves to 10 ms ticks, starting 2.3 ms off the old phase
        let t1 = arrival(t0, 50, |_| 2370);
        let at = |k: u64| t1 + Duration::from_millis(10 * k);
        for k in 0..30 {
            waiter.learn(None, at(k));
        }
        let (poll_from, _, _) = waiter.expected(None).unwrap();
        assert!(poll_from <= at(30) && at(30) - poll_from <= Waiter::MAX_GUARD * 2);
    }

    #[test]
    fn wait_preparing_prepares_once_when_it_polls_and_never_when_it_only_sleeps() {
        let ns = namespace("prepare-wait");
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
        let ns = namespace("lease");
        let node = Node::new(&ns, "pub").unwrap();
        let odom = node.publisher::<OdomTopic>().unwrap();
        let (reports, go, thread) = polling_subscriber(ns, Duration::from_millis(600), false);
        assert_eq!(reports.recv().unwrap(), "subscribed");
        std::thread::sleep(Duration::from_millis(200));
        assert!(would_skip(&odom), "the subscriber is polling");
        assert_eq!(reports.recv().unwrap(), "stopped polling");
        assert!(
            !would_skip(&odom),
            "it stopped polling: it must be notified"
        );
        go.send(()).unwrap();
        thread.join().unwrap();
    }

    #[test]
    fn a_raw_iceoryx2_subscriber_is_notified_while_ours_polls() {
        let ns = namespace("raw");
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
