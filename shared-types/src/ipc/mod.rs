//! The one IPC layer: typed publish/subscribe over iceoryx2, paired with event notification.
//!
//! iceoryx2 moves samples through shared memory but wakes nobody by itself, so each topic is
//! two services of one name: publish/subscribe for the data and an event service whose
//! notification follows every send. A subscriber sleeps on its listener's file descriptor
//! (`poll(2)`, no busy polling) until data arrives or its timeout passes, so a silent peer is
//! noticed. [`wait_any`] sleeps on several at once.
//!
//! - [`node`]: [`Node`], one process's handle; it opens every service with the topic's QoS.
//! - [`publisher`]: [`Publisher`] and [`SlicePublisher`], which send and decide whether to
//!   notify.
//! - [`subscriber`]: [`Subscriber`] and [`SliceSubscriber`], which validate every sample and
//!   wait for the next one.
//! - [`waiter`]: [`WaitStrategy`] and [`Waiter`], how a subscriber waits (block, spin, or
//!   adaptive: sleep until shortly before a message is due, then poll briefly).
//! - [`tracking`]: the pure estimators adaptive waiting learns from (testable without shared
//!   memory).
//! - [`timer`]: absolute sleeps, timer-lateness compensation, [`Ticker`] for periodic loops.
//! - [`poll`]: sleeping on descriptors ([`wait_any`], [`Wakeable`]).
//! - [`discovery`]: the live services of the stack ([`list_services`]).
//! - [`domain`]: [`Domain`], the iceoryx2 system a process belongs to (one per host, joined
//!   by tunnels).
//! - `versions`: which contract version a refused service speaks; the version on event
//!   services.
//! - `pollers`: the shared-memory registry of polling subscribers, which lets a publisher skip
//!   the notification when nobody sleeps.
//!
//! History topics (map, goal, plan) keep the last sample for late joiners. iceoryx2 hands
//! history to a new subscriber only when the publisher updates its connections, so a new
//! subscriber announces itself on `<topic>/joins` and the publisher, woken there, calls
//! `update_connections()` and notifies ([`Publisher::serve_late_joiners`]).
//!
//! A send notifies unless every subscriber of the topic is one of this layer's and is polling
//! right now: see `pollers.rs` for why a base written against raw iceoryx2, as
//! `shared-types/README.md` allows, is still always notified.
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

pub mod discovery;
pub mod domain;
mod error;
pub mod node;
mod orphans;
pub mod poll;
mod pollers;
pub mod publisher;
pub mod subscriber;
pub mod timer;
pub mod tracking;
mod versions;
pub mod waiter;

pub use discovery::{list_services, ServiceEntry};
pub use domain::{parse_endpoint, Domain, EndpointError, Endpoints, Transport, DOMAIN_ENV};
pub use error::IpcError;
pub use iceoryx2::prelude::ZeroCopySend;
pub use node::{quiet_iceoryx2_logs, HeldTopic, Node};
pub use poll::{wait_any, Fd, Wakeable};
pub use publisher::{Publication, Publish, Publisher, SlicePublisher};
pub use subscriber::{Receive, Rejecting, SliceSubscriber, Subscriber, Subscription};
pub use timer::{sleep_until, without_timer_slack, Ticker};
pub use waiter::{WaitStrategy, Waiter};

use crate::topics::{FixedTopic, SliceTopic};

/// The kind of a fixed-size topic `T`'s ports: one struct per message.
#[derive(Debug)]
pub struct FixedPort<T>(core::marker::PhantomData<T>);

/// The kind of a slice topic `T`'s ports: a header and a slice per message.
#[derive(Debug)]
pub struct SlicePort<T>(core::marker::PhantomData<T>);

/// The iceoryx2 service variant: inter-process, shared memory.
pub type Svc = iceoryx2::prelude::ipc::Service;

/// A received fixed-size sample; derefs to the payload. Holding it keeps the shared memory
/// chunk borrowed (no copy was made).
pub type Sample<T> = iceoryx2::sample::Sample<Svc, <T as FixedTopic>::Payload, ()>;

/// A received slice sample: `user_header()` is the header, `payload()` the slice.
pub type SliceSample<T> =
    iceoryx2::sample::Sample<Svc, [<T as SliceTopic>::Element], <T as SliceTopic>::Header>;

/// A namespace of its own for one test of this layer.
#[cfg(test)]
pub(crate) fn test_namespace(tag: &str) -> String {
    format!("ipc-test-{tag}-{}", std::process::id())
}
