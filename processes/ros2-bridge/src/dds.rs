//! The DDS side shared by the bridge and its benchmark peers: a participant on the configured
//! addresses only, topics by their ROS names, and ROS 2's QoS presets.

use crate::config::{self, Reliability};
use anyhow::Context as _;
use ros2_client::qos::{Durability, History, QosProfile, WhenFull};
use ros2_client::{Context, MessageTypeName, Name, Node, NodeName, NodeOptions};
use rustdds::Topic;
use std::net::IpAddr;

/// A ROS 2 context on domain `ROS_DOMAIN_ID`, using only `networks` (every interface when
/// `None`) for multicast and in what it advertises.
pub fn context(networks: Option<Vec<IpAddr>>) -> anyhow::Result<Context> {
    let domain = config::domain_id()?;
    let mut participant = rustdds::DomainParticipantBuilder::new(domain);
    if let Some(networks) = networks {
        participant = participant.with_only_networks(networks);
    }
    let participant = participant
        .build()
        .with_context(|| format!("creating a DDS participant on domain {domain}"))?;
    Context::from_domain_participant(participant).context("creating the ROS 2 context")
}

/// A ROS 2 node named `name` (in the root namespace), without rosout or parameter services.
pub fn node(context: &Context, name: &str) -> anyhow::Result<Node> {
    let name = NodeName::new("/", name).with_context(|| format!("ROS node name {name:?}"))?;
    context
        .new_node(name, NodeOptions::new().enable_rosout(false))
        .context("creating the ROS 2 node")
}

/// The topic `name` (a ROS name: `/odom`, `robot1/scan`) of `type_name`.
pub fn topic(
    node: &mut Node,
    name: &str,
    type_name: MessageTypeName,
    qos: &QosProfile,
) -> anyhow::Result<Topic> {
    let parsed = Name::parse(name).with_context(|| format!("ROS topic name {name:?}"))?;
    node.create_topic(&parsed, type_name, qos)
        .with_context(|| format!("creating the ROS topic {name}"))
}

/// ROS 2's default QoS (`rmw_qos_profile_default`: keep last 10, volatile) with the given
/// reliability; `best_effort` with depth 5 is its sensor-data preset.
pub fn qos(reliability: Reliability) -> QosProfile {
    match reliability {
        Reliability::Reliable => QosProfile::publisher_default()
            .reliability_reliable(WhenFull::DEFAULT)
            .durability(Durability::Volatile)
            .history(History::KeepLast { depth: 10 }),
        Reliability::BestEffort => QosProfile::subscription_default()
            .reliability_best_effort()
            .durability(Durability::Volatile)
            .history(History::KeepLast { depth: 5 }),
    }
}

/// A latched topic: reliable, transient local, the last message kept for late joiners (as
/// map_server publishes `/map`).
pub fn latched() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}
