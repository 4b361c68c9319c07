//! [`Node`]: one process's handle on the stack's IPC, and the one place where services are
//! opened, each with its topic's quality of service.

use super::error::{create_err, send_err, wait_err};
use super::orphans;
use super::pollers::{PollSlot, Pollers};
use super::publisher::{Announcer, Publisher, SlicePublisher};
use super::subscriber::{SliceSubscriber, Subscriber, Wakeup};
use super::versions;
use super::{Domain, IpcError, Svc};
use crate::topics::{self, FixedTopic, SliceTopic, Topic};
use crate::topics::{
    CmdReceiptTopic, CmdVelTopic, GoalTopic, InitialPoseTopic, LocalizationTopic, MapTopic,
    ObstaclesTopic, OdomTopic, ParameterTopic, ParticlesTopic, PlanTopic, PlannedTickTopic,
    RawPlanTopic, ScanTopic, StatusTopic, TrajectoriesTopic, TruthTopic,
};
use core::fmt::Debug;
use core::time::Duration;
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::{EventOpenError, EventOpenOrCreateError};
use iceoryx2::service::builder::publish_subscribe::Builder as PubSubBuilder;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;
use iceoryx2::service::messaging_pattern::MessagingPattern;
use iceoryx2::service::port_factory::PortFactory;
use iceoryx2::service::service_hash::ServiceHash;

type EventFactory = iceoryx2::service::port_factory::event::PortFactory<Svc>;
type PubSubFactory<P, H> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, P, H>;
type FixedFactory<T> = PubSubFactory<<T as FixedTopic>::Payload, ()>;
type SliceFactory<T> = PubSubFactory<[<T as SliceTopic>::Element], <T as SliceTopic>::Header>;

/// Sets iceoryx2's log level once: `IOX2_LOG_LEVEL` when set, otherwise `Error`, so a normal
/// run does not print the "no config file" warning.
pub fn quiet_iceoryx2_logs() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| set_log_level_from_env_or(LogLevel::Error));
}

/// Runs `f` until it succeeds, a few hundred milliseconds at most.
///
/// Two processes may open the same service at the same moment; iceoryx2 then reports the
/// service as being created or not yet initialised. Such a failure passes within milliseconds.
fn retry<R, E: Debug>(mut f: impl FnMut() -> Result<R, E>) -> Result<R, E> {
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

/// The quality of service of topic `T`, the same for publishers and subscribers (iceoryx2
/// refuses to open a service with settings other than its creator's).
fn with_qos<T: Topic, P: Debug + IceoryxSend + ?Sized, H: Debug + ZeroCopySend>(
    builder: PubSubBuilder<P, H, Svc>,
) -> PubSubBuilder<P, H, Svc> {
    builder
        .history_size(T::HISTORY)
        .subscriber_max_buffer_size(T::MAX_BUFFER)
        .subscriber_max_borrowed_samples(topics::MAX_BORROWED)
        .max_publishers(topics::MAX_PUBLISHERS)
        .max_subscribers(topics::MAX_SUBSCRIBERS)
        .max_nodes(topics::MAX_NODES)
        .enable_safe_overflow(true)
}

/// A topic's services held open ([`Node::hold_topic`]), with a listener on each event
/// service: it wakes on every message announced and on every late joiner.
pub struct HeldTopic {
    hash: ServiceHash,
    service: String,
    listener: Listener<Svc>,
    /// For [`HeldTopic::announce`].
    notifier: iceoryx2::port::notifier::Notifier<Svc>,
    joins: Option<(Listener<Svc>, iceoryx2::port::notifier::Notifier<Svc>)>,
    /// The topic's polling registry, and the slot claimed by [`HeldTopic::sample_only`].
    registry: String,
    sampling: Option<PollSlot>,
    _data: Box<dyn Debug>,
}

impl Debug for HeldTopic {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("HeldTopic")
            .field("service", &self.service)
            .finish_non_exhaustive()
    }
}

impl HeldTopic {
    /// The publish-subscribe service's full name.
    pub fn service(&self) -> &str {
        &self.service
    }

    /// The publish-subscribe service's iceoryx2 hash (what a tunnel's bridges are keyed by).
    pub fn service_hash(&self) -> &ServiceHash {
        &self.hash
    }

    /// The descriptors to sleep on: the data's event service, then (history topics) the
    /// joins'. Valid while `self` lives; poll them, never close them.
    pub fn fds(&self) -> Vec<std::os::fd::RawFd> {
        let fd = |l: &Listener<Svc>| {
            // SAFETY: handed out for `poll(2)` only while the listener that owns it lives (this
            // value's lifetime, as documented); nothing closes it.
            unsafe { l.file_descriptor().native_handle() }
        };
        let mut fds = vec![fd(&self.listener)];
        if let Some((joins, _)) = &self.joins {
            fds.push(fd(joins));
        }
        fds
    }

    /// Consumes pending notifications; returns whether a late joiner announced itself.
    pub fn drain(&self) -> Result<bool, IpcError> {
        self.listener.try_wait(|_| {}).map_err(wait_err)?;
        match &self.joins {
            Some((joins, _)) => Ok(joins.try_wait(|_| {}).map_err(wait_err)? > 0),
            None => Ok(false),
        }
    }

    /// For a history topic: asks its publishers to hand their latest message to subscribers
    /// that joined (as a new subscriber does). No effect on other topics.
    pub fn request_history(&self) -> Result<(), IpcError> {
        if let Some((_, notifier)) = &self.joins {
            notifier.notify().map_err(|e| send_err(&self.service, e))?;
        }
        Ok(())
    }

    /// Notifies the topic's listeners, as a publisher does after it sends: for a process
    /// that puts messages in place by other means (a tunnel's link), once they are there.
    pub fn announce(&self) -> Result<(), IpcError> {
        self.notifier
            .notify()
            .map_err(|e| send_err(&self.service, e))?;
        Ok(())
    }

    /// Whether this is a history topic (map, goal, plan, parameter).
    pub fn has_history(&self) -> bool {
        self.joins.is_some()
    }

    /// Stands for one raw iceoryx2 subscriber of this process on the topic (an iceoryx2
    /// link's, which knows nothing of the polling registry) as a subscriber that only samples:
    /// publishers then skip the notification whenever the stack's own subscribers poll, and
    /// neither that subscriber nor this topic's listener is woken again. For a process that
    /// takes the topic at its own pace. Without the shared-memory registry it has no effect
    /// (publishers keep notifying).
    pub fn sample_only(&mut self) {
        if self.sampling.is_none() {
            self.sampling = Pollers::open(&self.registry).and_then(PollSlot::claim);
            if let Some(s) = &self.sampling {
                s.hold_lease_forever();
            }
        }
    }
}

/// One process's handle on the stack's IPC: an iceoryx2 node in a namespace.
#[derive(Debug)]
pub struct Node {
    node: iceoryx2::node::Node<Svc>,
    namespace: String,
    domain: Domain,
}

impl Node {
    /// Creates the node `name@namespace`, installs the SIGINT/SIGTERM handler that
    /// [`Node::termination_requested`] reads, and removes the resources of dead nodes (so a
    /// restart after `kill -9` never trips over stale shared memory).
    /// The node lives in this process's domain ([`Domain::from_env`]).
    pub fn new(namespace: &str, name: &str) -> Result<Self, IpcError> {
        Self::in_domain(&Domain::from_env()?, namespace, name)
    }

    /// As [`Node::new`], in `domain` (a launcher that supervises several domains holds a node
    /// in each).
    pub fn in_domain(domain: &Domain, namespace: &str, name: &str) -> Result<Self, IpcError> {
        topics::check_namespace(namespace)?;
        quiet_iceoryx2_logs();
        let full = format!("{name}@{namespace}");
        let node_name = NodeName::new(&full).map_err(|e| create_err("node", &full, e))?;
        let config = domain.config()?;
        let node = NodeBuilder::new()
            .config(&config)
            .name(&node_name)
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<Svc>()
            .map_err(|e| create_err("node", &full, e))?;
        // installs the handler now
        let _ = Self::termination_requested();
        // the adaptive waiter sleeps until just before a message is due
        super::timer::without_timer_slack();
        node.try_cleanup_dead_nodes();
        super::pollers::sweep();
        Ok(Self {
            node,
            namespace: namespace.to_string(),
            domain: domain.clone(),
        })
    }

    /// The domain this node lives in.
    pub fn domain(&self) -> &Domain {
        &self.domain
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

    /// A publisher of a fixed-size topic.
    pub fn publisher<T: FixedTopic>(&self) -> Result<Publisher<T>, IpcError> {
        let (name, factory) = self.fixed_service::<T>()?;
        let port = factory
            .publisher_builder()
            .create()
            .map_err(|e| create_err("publisher", &name, e))?;
        Ok(Publisher::new(port, factory, self.announcer::<T>(&name)?))
    }

    /// A subscriber of a fixed-size topic, keeping [`Topic::BUFFER`] unread messages.
    pub fn subscriber<T: FixedTopic>(&self) -> Result<Subscriber<T>, IpcError> {
        self.subscriber_keeping::<T>(T::BUFFER)
    }

    /// A subscriber of a fixed-size topic that keeps up to `buffer` unread messages (at most
    /// [`Topic::MAX_BUFFER`]), for one that must see every message but looks only now and then.
    pub fn subscriber_keeping<T: FixedTopic>(
        &self,
        buffer: usize,
    ) -> Result<Subscriber<T>, IpcError> {
        let (name, factory) = self.fixed_service::<T>()?;
        let (port, wakeup) =
            self.subscription::<T, _, _>(&name, &factory, buffer.min(T::MAX_BUFFER))?;
        Ok(Subscriber::new(port, wakeup))
    }

    /// A publisher of a slice topic. `initial_max_len` sizes the first shared memory segment;
    /// longer slices get a larger one (power-of-two growth), so any length can be sent.
    pub fn slice_publisher<T: SliceTopic>(
        &self,
        initial_max_len: usize,
    ) -> Result<SlicePublisher<T>, IpcError> {
        let (name, factory) = self.slice_service::<T>()?;
        let port = factory
            .publisher_builder()
            .initial_max_slice_len(initial_max_len.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| create_err("publisher", &name, e))?;
        Ok(SlicePublisher::new(
            port,
            factory,
            self.announcer::<T>(&name)?,
        ))
    }

    /// A subscriber of a slice topic, keeping [`Topic::BUFFER`] unread messages.
    pub fn slice_subscriber<T: SliceTopic>(&self) -> Result<SliceSubscriber<T>, IpcError> {
        self.slice_subscriber_keeping::<T>(T::BUFFER)
    }

    /// As [`Node::subscriber_keeping`], for a slice topic.
    pub fn slice_subscriber_keeping<T: SliceTopic>(
        &self,
        buffer: usize,
    ) -> Result<SliceSubscriber<T>, IpcError> {
        let (name, factory) = self.slice_service::<T>()?;
        let (port, wakeup) =
            self.subscription::<T, _, _>(&name, &factory, buffer.min(T::MAX_BUFFER))?;
        Ok(SliceSubscriber::new(port, wakeup))
    }

    /// Opens (or creates) topic `topic`'s services with the stack's QoS and holds them while
    /// the returned [`HeldTopic`] lives: its publish-subscribe service, the event service
    /// that wakes its subscribers and, for a history topic, the one on which late joiners
    /// announce themselves. For a tunnel: a service it mirrors from another domain must exist
    /// with these settings before the mirror does, or the stack's processes could not open it
    /// (iceoryx2 refuses settings other than the creator's).
    pub fn hold_topic(&self, topic: &str) -> Result<HeldTopic, IpcError> {
        let (name, _) = self.service_name(topic)?;
        // the service's hash, its factory (held), and whether topic `T` keeps history
        fn held<T: Topic, F: PortFactory + Debug + 'static>(
            f: F,
        ) -> (ServiceHash, Box<dyn Debug>, bool) {
            (*f.service_hash(), Box::new(f), T::HISTORY > 0)
        }
        let (hash, data, history) = match topic {
            MapTopic::NAME => held::<MapTopic, _>(self.slice_service::<MapTopic>()?.1),
            ScanTopic::NAME => held::<ScanTopic, _>(self.slice_service::<ScanTopic>()?.1),
            PlanTopic::NAME => held::<PlanTopic, _>(self.slice_service::<PlanTopic>()?.1),
            RawPlanTopic::NAME => held::<RawPlanTopic, _>(self.slice_service::<RawPlanTopic>()?.1),
            TrajectoriesTopic::NAME => {
                held::<TrajectoriesTopic, _>(self.slice_service::<TrajectoriesTopic>()?.1)
            }
            ObstaclesTopic::NAME => {
                held::<ObstaclesTopic, _>(self.slice_service::<ObstaclesTopic>()?.1)
            }
            GoalTopic::NAME => held::<GoalTopic, _>(self.fixed_service::<GoalTopic>()?.1),
            OdomTopic::NAME => held::<OdomTopic, _>(self.fixed_service::<OdomTopic>()?.1),
            CmdVelTopic::NAME => held::<CmdVelTopic, _>(self.fixed_service::<CmdVelTopic>()?.1),
            CmdReceiptTopic::NAME => {
                held::<CmdReceiptTopic, _>(self.fixed_service::<CmdReceiptTopic>()?.1)
            }
            StatusTopic::NAME => held::<StatusTopic, _>(self.fixed_service::<StatusTopic>()?.1),
            ParameterTopic::NAME => {
                held::<ParameterTopic, _>(self.fixed_service::<ParameterTopic>()?.1)
            }
            TruthTopic::NAME => held::<TruthTopic, _>(self.fixed_service::<TruthTopic>()?.1),
            LocalizationTopic::NAME => {
                held::<LocalizationTopic, _>(self.fixed_service::<LocalizationTopic>()?.1)
            }
            ParticlesTopic::NAME => {
                held::<ParticlesTopic, _>(self.slice_service::<ParticlesTopic>()?.1)
            }
            InitialPoseTopic::NAME => {
                held::<InitialPoseTopic, _>(self.fixed_service::<InitialPoseTopic>()?.1)
            }
            PlannedTickTopic::NAME => {
                held::<PlannedTickTopic, _>(self.fixed_service::<PlannedTickTopic>()?.1)
            }
            _ => {
                return Err(create_err(
                    "service",
                    &name,
                    format!(
                        "no topic {topic:?}; the topics are {}",
                        topics::ALL.join(", ")
                    ),
                ))
            }
        };
        let joins = if history {
            let joins = topics::joins_service_name(&self.namespace, topic);
            Some((self.listener(&joins)?, self.notifier(&joins)?))
        } else {
            None
        };
        Ok(HeldTopic {
            hash,
            service: name.clone(),
            listener: self.listener(&name)?,
            notifier: self.notifier(&name)?,
            joins,
            registry: self.domain.registry_key(&name),
            sampling: None,
            _data: data,
        })
    }

    /// The publish-subscribe service of fixed-size topic `T`, opened (or created) with its
    /// QoS, and its full name.
    fn fixed_service<T: FixedTopic>(&self) -> Result<(String, FixedFactory<T>), IpcError> {
        let (name, service) = self.service_name(T::NAME)?;
        let factory = retry(|| {
            with_qos::<T, _, _>(
                self.node
                    .service_builder(&service)
                    .publish_subscribe::<T::Payload>(),
            )
            .open_or_create()
            .inspect_err(|e| self.remove_if_half_created(e, &service))
        })
        .map_err(|e| {
            let ours = versions::ours::<T::Payload, ()>(false);
            versions::mismatch(self.node.config(), &service, &name, &ours, false)
                .unwrap_or_else(|| create_err("service", &name, e))
        })?;
        Ok((name, factory))
    }

    /// As [`Node::fixed_service`], for slice topic `T` (elements and a header).
    fn slice_service<T: SliceTopic>(&self) -> Result<(String, SliceFactory<T>), IpcError> {
        let (name, service) = self.service_name(T::NAME)?;
        let factory = retry(|| {
            with_qos::<T, _, _>(
                self.node
                    .service_builder(&service)
                    .publish_subscribe::<[T::Element]>()
                    .user_header::<T::Header>(),
            )
            .open_or_create()
            .inspect_err(|e| self.remove_if_half_created(e, &service))
        })
        .map_err(|e| {
            let ours = versions::ours::<T::Element, T::Header>(true);
            versions::mismatch(self.node.config(), &service, &name, &ours, true)
                .unwrap_or_else(|| create_err("service", &name, e))
        })?;
        Ok((name, factory))
    }

    /// A subscriber port of `factory` (topic `T`, service `name`) and its wake-up, which is
    /// made first (its polling slot must exist before the port: see `pollers.rs`); for a
    /// history topic, the join is announced so the publisher hands over the latest message.
    fn subscription<T: Topic, P: IceoryxSend + Debug + ?Sized, H: Debug + ZeroCopySend>(
        &self,
        name: &str,
        factory: &PubSubFactory<P, H>,
        buffer: usize,
    ) -> Result<(iceoryx2::port::subscriber::Subscriber<Svc, P, H>, Wakeup), IpcError> {
        let wakeup = Wakeup::new(self.listener(name)?, name, &self.domain.registry_key(name));
        let port = factory
            .subscriber_builder()
            .buffer_size(buffer)
            .create()
            .map_err(|e| create_err("subscriber", name, e))?;
        self.announce_join::<T>()?;
        Ok((port, wakeup))
    }

    /// After `e`, removes the publish-subscribe `service` if a killed creator left it
    /// half-made ([`orphans`]), so the next attempt creates it.
    fn remove_if_half_created(&self, e: &PublishSubscribeOpenOrCreateError, service: &ServiceName) {
        if orphans::pubsub_hangs(e) {
            let pubsub = MessagingPattern::PublishSubscribe;
            orphans::remove_half_created(self.node.config(), service, pubsub);
        }
    }

    fn service_name(&self, topic: &str) -> Result<(String, ServiceName), IpcError> {
        let name = topics::service_name(&self.namespace, topic);
        let service = ServiceName::new(&name).map_err(|e| create_err("service name", &name, e))?;
        Ok((name, service))
    }

    /// The event service of a topic (or of its `joins`), sized for the stack.
    fn event(&self, name: &str) -> Result<EventFactory, IpcError> {
        let service = ServiceName::new(name).map_err(|e| create_err("service name", name, e))?;
        let builder = || {
            self.node
                .service_builder(&service)
                .event()
                .max_nodes(topics::MAX_NODES)
                .max_listeners(topics::MAX_SUBSCRIBERS + 1)
                .max_notifiers(topics::MAX_PUBLISHERS + topics::MAX_SUBSCRIBERS)
        };
        // created with the contract's version for any base to read; one that a base of any
        // language made first, without it (or a process of another version, whose data
        // services will say so), is opened as it is
        retry(
            || match builder().open_or_create_with_attributes(&versions::event_attributes()) {
                Err(EventOpenOrCreateError::EventOpenError(
                    EventOpenError::IncompatibleAttributes,
                )) => builder().open().map_err(|e| format!("{e:?}")),
                Err(e) if orphans::event_hangs(&e) => {
                    let event = MessagingPattern::Event;
                    orphans::remove_half_created(self.node.config(), &service, event);
                    Err(format!("{e:?}"))
                }
                made => made.map_err(|e| format!("{e:?}")),
            },
        )
        .map_err(|e| create_err("event service", name, e))
    }

    fn listener(&self, name: &str) -> Result<Listener<Svc>, IpcError> {
        self.event(name)?
            .listener_builder()
            .create()
            .map_err(|e| create_err("listener", name, e))
    }

    fn notifier(&self, name: &str) -> Result<iceoryx2::port::notifier::Notifier<Svc>, IpcError> {
        self.event(name)?
            .notifier_builder()
            .create()
            .map_err(|e| create_err("notifier", name, e))
    }

    /// The notifier of topic `T`'s data, and for a history topic the listener on which late
    /// joiners announce themselves.
    fn announcer<T: Topic>(&self, name: &str) -> Result<Announcer, IpcError> {
        let joins = if T::HISTORY > 0 {
            Some(self.listener(&topics::joins_service_name(&self.namespace, T::NAME))?)
        } else {
            None
        };
        Ok(Announcer::new(
            self.notifier(name)?,
            joins,
            name,
            &self.domain.registry_key(name),
        ))
    }

    /// Tells the publisher of a history topic that a subscriber joined.
    fn announce_join<T: Topic>(&self) -> Result<(), IpcError> {
        if T::HISTORY == 0 {
            return Ok(());
        }
        let name = topics::joins_service_name(&self.namespace, T::NAME);
        self.notifier(&name)?
            .notify()
            .map_err(|e| send_err(&name, e))?;
        Ok(())
    }
}
