//! Publishers: a sample written into shared memory, then a notification unless every
//! subscriber is polling.

use super::error::{send_err, wait_err};
use super::pollers::Pollers;
use super::{FixedPort, IpcError, SlicePort, Svc};
use crate::clock::monotonic_ns;
use crate::topics::{FixedTopic, SliceTopic};
use core::mem::MaybeUninit;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::{FileDescriptorBased, PortFactory};
use std::os::fd::RawFd;

type PubSubFactory<P, H> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, P, H>;

/// The sending half shared by both publisher kinds: the data notification, and for history
/// topics the listener on which late joiners announce themselves.
#[derive(Debug)]
pub(crate) struct Announcer {
    notifier: Notifier<Svc>,
    joins: Option<Listener<Svc>>,
    /// Which subscribers are polling; `None` (no shared memory): always notify.
    pollers: Option<Pollers>,
    service: String,
}

impl Announcer {
    pub(crate) fn new(
        notifier: Notifier<Svc>,
        joins: Option<Listener<Svc>>,
        service: &str,
        registry: &str,
    ) -> Self {
        Announcer {
            notifier,
            joins,
            pollers: Pollers::open(registry),
            service: service.to_string(),
        }
    }

    /// Announces a sent sample to the service's `subscribers` (iceoryx2's count), unless all
    /// of them are polling.
    fn announce(&self, subscribers: usize) -> Result<(), IpcError> {
        if self.would_skip(subscribers) {
            return Ok(());
        }
        self.notify()
    }

    fn send_error(&self, e: impl core::fmt::Debug) -> IpcError {
        send_err(&self.service, e)
    }

    /// Whether [`Announcer::announce`] would skip the notification now (a read only).
    fn would_skip(&self, subscribers: usize) -> bool {
        self.pollers
            .as_ref()
            .is_some_and(|p| p.all_polling(subscribers, monotonic_ns()))
    }

    fn notify(&self) -> Result<(), IpcError> {
        self.notifier.notify().map_err(|e| self.send_error(e))?;
        Ok(())
    }

    fn serve_late_joiners(&self, port: &impl UpdateConnections) -> Result<bool, IpcError> {
        let Some(joins) = &self.joins else {
            return Ok(false);
        };
        let joined = joins.try_wait(|_| {}).map_err(wait_err)?;
        if joined == 0 {
            return Ok(false);
        }
        port.update_connections().map_err(|e| self.send_error(e))?;
        self.notify()?;
        Ok(true)
    }

    fn joins_fd(&self) -> Option<RawFd> {
        // SAFETY: the descriptor is only handed out for `poll(2)` while the listener that owns
        // it lives (the publisher's lifetime, see `joins_fd`'s contract); nothing closes it.
        self.joins
            .as_ref()
            .map(|l| unsafe { l.file_descriptor().native_handle() })
    }
}

/// What a kind of publisher port is made of ([`FixedPort`] for one struct per message,
/// [`SlicePort`] for a header and a slice).
pub trait Publish {
    /// The iceoryx2 port.
    type Port: core::fmt::Debug + UpdateConnections;
    /// The service's port factory (it counts the subscribers).
    type Factory: core::fmt::Debug;
    /// How many subscribers the service has now.
    fn subscribers(factory: &Self::Factory) -> usize;
}

impl<T: FixedTopic> Publish for FixedPort<T> {
    type Port = iceoryx2::port::publisher::Publisher<Svc, T::Payload, ()>;
    type Factory = PubSubFactory<T::Payload, ()>;
    fn subscribers(factory: &Self::Factory) -> usize {
        factory.dynamic_config().number_of_subscribers()
    }
}

impl<T: SliceTopic> Publish for SlicePort<T> {
    type Port = iceoryx2::port::publisher::Publisher<Svc, [T::Element], T::Header>;
    type Factory = PubSubFactory<[T::Element], T::Header>;
    fn subscribers(factory: &Self::Factory) -> usize {
        factory.dynamic_config().number_of_subscribers()
    }
}

/// A publisher of a fixed-size topic.
pub type Publisher<T> = Publication<FixedPort<T>>;
/// A publisher of a slice topic.
pub type SlicePublisher<T> = Publication<SlicePort<T>>;

/// Publishes one topic: a [`Publisher`] or a [`SlicePublisher`].
#[derive(Debug)]
pub struct Publication<K: Publish> {
    port: K::Port,
    announcer: Announcer,
    factory: K::Factory,
}

impl<K: Publish> Publication<K> {
    pub(crate) fn new(port: K::Port, factory: K::Factory, announcer: Announcer) -> Self {
        Publication {
            port,
            announcer,
            factory,
        }
    }

    /// For history topics: if subscribers joined since the last call, hands them the latest
    /// message. Call it when [`Publication::joins_fd`] becomes readable (or periodically).
    /// Returns whether anyone joined.
    pub fn serve_late_joiners(&self) -> Result<bool, IpcError> {
        self.announcer.serve_late_joiners(&self.port)
    }

    /// For history topics, the descriptor that becomes readable when a subscriber joins. It
    /// is valid while this publisher lives; poll it, never close it.
    pub fn joins_fd(&self) -> Option<RawFd> {
        self.announcer.joins_fd()
    }

    fn subscribers(&self) -> usize {
        K::subscribers(&self.factory)
    }

    /// Whether anyone subscribes to the topic now: a publisher of something costly to make
    /// (the local planner's rollouts) makes it only for someone.
    pub fn has_subscribers(&self) -> bool {
        self.subscribers() > 0
    }

    /// Announces a sent sample.
    fn announce(&self) -> Result<(), IpcError> {
        self.announcer.announce(self.subscribers())
    }

    /// Reads what the next send reads to decide whether to notify (part of `prepare`).
    fn prepare_announce(&self) {
        self.announcer.would_skip(self.subscribers());
    }

    /// Whether a send now would skip its notification.
    #[cfg(test)]
    pub(crate) fn would_skip_now(&self) -> bool {
        assert!(self.announcer.pollers.is_some(), "shared memory");
        self.announcer.would_skip(self.subscribers())
    }
}

impl<T: FixedTopic> Publication<FixedPort<T>> {
    /// Sends one message (written straight into shared memory) and wakes the subscribers.
    pub fn send(&self, value: T::Payload) -> Result<(), IpcError> {
        let sample = self
            .port
            .loan_uninit()
            .map_err(|e| self.announcer.send_error(e))?;
        sample
            .write_payload(value)
            .send()
            .map_err(|e| self.announcer.send_error(e))?;
        self.announce()
    }

    /// Walks the send path without sending: loans a sample and gives it back, and reads what
    /// the next [`Publication::send`] will read to decide whether to notify.
    ///
    /// After a few milliseconds asleep a process's caches and TLB are cold, and the first send
    /// costs many times a warm one. Calling this shortly before a send that must be fast moves
    /// that cost off the critical path: the base before it stamps its odometry, the local
    /// planner while it polls for odometry (see
    /// [`Subscription::wait_preparing`](super::Subscription::wait_preparing)).
    pub fn prepare(&self) -> Result<(), IpcError> {
        let sample = self
            .port
            .loan_uninit()
            .map_err(|e| self.announcer.send_error(e))?;
        drop(sample);
        self.prepare_announce();
        Ok(())
    }
}

impl<T: SliceTopic> Publication<SlicePort<T>> {
    /// Loans `len` elements of shared memory, lets `fill` write the header and the elements
    /// in place (no intermediate buffer), sends, and wakes the subscribers.
    ///
    /// Elements `fill` leaves unwritten hold whatever the chunk held before: zeros, or an
    /// earlier sample's values (what a publisher that rewrites only a header wants, as the
    /// benchmarks of a grid's delivery do).
    pub fn send_with(
        &self,
        len: usize,
        fill: impl FnOnce(&mut T::Header, &mut [MaybeUninit<T::Element>]),
    ) -> Result<(), IpcError> {
        let mut sample = self
            .port
            .loan_slice_uninit(len)
            .map_err(|e| self.announcer.send_error(e))?;
        let mut header = T::Header::default();
        fill(&mut header, sample.payload_mut());
        *sample.user_header_mut() = header;
        // SAFETY: the chunk lies in the publisher's shared-memory data segment, which the OS
        // zero-fills when it is created and earlier samples wrote since: every byte of it is
        // initialised, whatever `fill` wrote. `T::Element: AnyBitPattern` makes any such
        // bytes a valid element.
        let sample = unsafe { sample.assume_init() };
        sample.send().map_err(|e| self.announcer.send_error(e))?;
        self.announce()
    }

    /// As the fixed-size publisher's `prepare`, for a message of `len` elements.
    pub fn prepare(&self, len: usize) -> Result<(), IpcError> {
        let sample = self
            .port
            .loan_slice_uninit(len)
            .map_err(|e| self.announcer.send_error(e))?;
        drop(sample);
        self.prepare_announce();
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
}

#[cfg(test)]
mod tests {
    use crate::ipc::{test_namespace, Node};
    use crate::messages::Odometry;
    use crate::topics::OdomTopic;

    #[test]
    fn prepare_sends_nothing_and_gives_every_sample_back() {
        let ns = test_namespace("prepare");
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
}
