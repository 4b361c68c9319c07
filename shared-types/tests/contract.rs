//! A process built for another version of the contract is refused with both versions named,
//! whichever side opened the service first: here a base declaring `CmdVel` as the contract
//! declared it before `plan_seq` was added (80 bytes, the unversioned type name of v1 to v4),
//! and one built for a later version.

use iceoryx2::prelude::*;
use shared_types::contract::{CHANGELOG, CONTRACT_VERSION};
use shared_types::topics::{CmdVelTopic, OdomTopic};
use shared_types::validate::{InvalidMessage, Validate};
use shared_types::{Node, Pose2D, Twist2D};

/// `CmdVel` before `plan_seq`: 80 bytes, named as v1 to v4 named it.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::CmdVel")]
struct CmdVelBeforePlanSeq {
    twist: Twist2D,
    odom_seq: u64,
    odom_stamp_ns: u64,
    receive_stamp_ns: u64,
    send_stamp_ns: u64,
    weights: [f32; 4],
    state: u32,
    sub_target: u32,
}

/// `Odometry` as a later version of the contract would name it.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v11::Odometry")]
struct OdometryV11 {
    seq: u64,
    stamp_ns: u64,
    sim_time_ns: u64,
    pose: Pose2D,
    twist: Twist2D,
}

impl Validate for CmdVelBeforePlanSeq {
    fn validate(&self) -> Result<(), InvalidMessage> {
        Ok(())
    }
}

impl Validate for OdometryV11 {
    fn validate(&self) -> Result<(), InvalidMessage> {
        Ok(())
    }
}

shared_types::fixed_topic! {
    /// `cmd_vel` as an old base opens it (its QoS unchanged).
    OldCmdVelTopic: CmdVelBeforePlanSeq, name = "cmd_vel", history = 0, buffer = 4,
    max_buffer = shared_types::topics::OBSERVER_BUFFER
}

shared_types::fixed_topic! {
    /// `odom` as a base of v11 publishes it.
    NewerOdomTopic: OdometryV11, name = "odom", history = 0, buffer = 4,
    max_buffer = shared_types::topics::OBSERVER_BUFFER
}

fn assert_names_both(text: &str, parts: &[&str]) {
    for part in parts.iter().chain([&CHANGELOG]) {
        assert!(text.contains(part), "{text:?} does not say {part:?}");
    }
}

#[test]
fn a_base_opening_cmd_vel_with_the_layout_before_plan_seq_is_told_both_versions() {
    let ns = format!("contract-old-{}", std::process::id());
    let stack = Node::new(&ns, "local-planner").unwrap();
    let _commands = stack.publisher::<CmdVelTopic>().unwrap();
    let base = Node::new(&ns, "old-base").unwrap();
    let err = base
        .subscriber::<OldCmdVelTopic>()
        .expect_err("a base of another contract must be refused");
    assert_names_both(
        &err.to_string(),
        &[
            &format!("zeronav/{ns}/cmd_vel"),
            "contract v10 (zeronav::v10::CmdVel, 88 bytes)",
            "v4 or earlier",
            "zeronav::CmdVel, 80 bytes",
        ],
    );
    assert_eq!(CONTRACT_VERSION, 10);
}

#[test]
fn the_stack_opening_odom_that_a_newer_base_created_is_told_both_versions() {
    let ns = format!("contract-new-{}", std::process::id());
    let base = Node::new(&ns, "newer-base").unwrap();
    let _odom = base.publisher::<NewerOdomTopic>().unwrap();
    let stack = Node::new(&ns, "local-planner").unwrap();
    let err = stack
        .subscriber::<OdomTopic>()
        .expect_err("the stack must refuse a base of another contract");
    assert_names_both(
        &err.to_string(),
        &[
            &format!("zeronav/{ns}/odom"),
            "contract v11 (zeronav::v11::Odometry, 72 bytes)",
            "this process speaks contract v10 (zeronav::v10::Odometry, 72 bytes)",
        ],
    );
}

#[test]
fn a_tunnel_can_hold_every_topic_of_the_contract() {
    // a tunnel opens each crossing topic's services with the stack's QoS before it mirrors
    // them: every topic of the contract must be one it can open
    let ns = format!("hold-every-topic-{}", std::process::id());
    let node = Node::new(&ns, "tunnel").unwrap();
    for topic in shared_types::topics::ALL {
        node.hold_topic(topic)
            .unwrap_or_else(|e| panic!("{topic}: {e}"));
    }
}
