//! The topics of the stack: name, payload and quality of service, each declared once.
//!
//! Every process that opens a topic opens it with exactly these settings, so iceoryx2 never
//! sees two incompatible versions of one service. A topic lives at
//! `zeronav/<namespace>/<name>` ([`service_name`]).

use crate::messages::*;
use crate::validate::{self, InvalidMessage, Validate};
use core::fmt::Debug;
use iceoryx2::prelude::ZeroCopySend;

/// What every topic declares.
pub trait Topic {
    /// The last part of the service name.
    const NAME: &'static str;
    /// How many past messages a late joiner receives (1 for map, goal and plan).
    const HISTORY: usize;
    /// How many unread messages a subscriber keeps before the oldest is dropped.
    const BUFFER: usize;
}

/// A topic whose payload is one fixed-size struct.
pub trait FixedTopic: Topic {
    /// The payload type.
    type Payload: Debug + Copy + ZeroCopySend + Validate + 'static;
}

/// A topic whose payload is a slice of elements with a header carrying the metadata.
pub trait SliceTopic: Topic {
    /// The user header with the metadata (sizes, stamps).
    type Header: Debug + Copy + Default + ZeroCopySend + 'static;
    /// The slice's element type.
    type Element: Debug + Copy + ZeroCopySend + 'static;
    /// Checks that the header and the slice agree and hold sane values.
    fn validate(header: &Self::Header, elements: &[Self::Element]) -> Result<(), InvalidMessage>;
}

/// Most publishers of one topic: the regular one, a restarted one whose dead predecessor is not
/// yet cleaned up, and `topic pub`.
pub const MAX_PUBLISHERS: usize = 4;
/// Most subscribers of one topic (the stack, the launcher, a few `topic echo`s).
pub const MAX_SUBSCRIBERS: usize = 16;
/// Most nodes that may open one topic.
pub const MAX_NODES: usize = 32;
/// Most samples a subscriber may hold at once (a planner keeps the map sample while it uses it).
pub const MAX_BORROWED: usize = 4;

/// `map`: the occupancy grid, from map-server.
#[derive(Debug)]
pub struct MapTopic;
impl Topic for MapTopic {
    const NAME: &'static str = "map";
    const HISTORY: usize = 1;
    const BUFFER: usize = 2;
}
impl SliceTopic for MapTopic {
    type Header = GridHeader;
    type Element = i8;
    fn validate(header: &GridHeader, cells: &[i8]) -> Result<(), InvalidMessage> {
        validate::validate_grid(header, cells)
    }
}

/// `scan`: the laser scan, from the base, once per tick.
#[derive(Debug)]
pub struct ScanTopic;
impl Topic for ScanTopic {
    const NAME: &'static str = "scan";
    const HISTORY: usize = 0;
    const BUFFER: usize = 2;
}
impl SliceTopic for ScanTopic {
    type Header = ScanHeader;
    type Element = f32;
    fn validate(header: &ScanHeader, ranges: &[f32]) -> Result<(), InvalidMessage> {
        validate::validate_scan(header, ranges)
    }
}

/// `plan`: the global path, from global-planner.
#[derive(Debug)]
pub struct PlanTopic;
impl Topic for PlanTopic {
    const NAME: &'static str = "plan";
    const HISTORY: usize = 1;
    const BUFFER: usize = 2;
}
impl SliceTopic for PlanTopic {
    type Header = PlanHeader;
    type Element = Pose2D;
    fn validate(header: &PlanHeader, poses: &[Pose2D]) -> Result<(), InvalidMessage> {
        validate::validate_plan(header, poses)
    }
}

/// `goal`: where to go, from the launcher or any tool.
#[derive(Debug)]
pub struct GoalTopic;
impl Topic for GoalTopic {
    const NAME: &'static str = "goal";
    const HISTORY: usize = 1;
    const BUFFER: usize = 4;
}
impl FixedTopic for GoalTopic {
    type Payload = Goal;
}

/// `odom`: pose and velocity, from the base, once per tick.
#[derive(Debug)]
pub struct OdomTopic;
impl Topic for OdomTopic {
    const NAME: &'static str = "odom";
    const HISTORY: usize = 0;
    const BUFFER: usize = 4;
}
impl FixedTopic for OdomTopic {
    type Payload = Odometry;
}

/// `cmd_vel`: the velocity command, from local-planner, one per odometry message.
#[derive(Debug)]
pub struct CmdVelTopic;
impl Topic for CmdVelTopic {
    const NAME: &'static str = "cmd_vel";
    const HISTORY: usize = 0;
    const BUFFER: usize = 4;
}
impl FixedTopic for CmdVelTopic {
    type Payload = CmdVel;
}

/// `status`: per-process state and events, for the launcher.
#[derive(Debug)]
pub struct StatusTopic;
impl Topic for StatusTopic {
    const NAME: &'static str = "status";
    const HISTORY: usize = 0;
    // Several processes report at start-up at once; the launcher must see every `ready`.
    const BUFFER: usize = 64;
}
impl FixedTopic for StatusTopic {
    type Payload = Status;
}

/// `truth`: a simulated base's ground truth, for the launcher's report.
#[derive(Debug)]
pub struct TruthTopic;
impl Topic for TruthTopic {
    const NAME: &'static str = "truth";
    const HISTORY: usize = 0;
    const BUFFER: usize = 4;
}
impl FixedTopic for TruthTopic {
    type Payload = SimTruth;
}

/// The names of all topics, for `topic list` and `topic echo`.
pub const ALL: [&str; 8] = [
    MapTopic::NAME,
    GoalTopic::NAME,
    OdomTopic::NAME,
    ScanTopic::NAME,
    PlanTopic::NAME,
    CmdVelTopic::NAME,
    StatusTopic::NAME,
    TruthTopic::NAME,
];

/// The prefix shared by every service of the stack.
pub const PREFIX: &str = "zeronav";

/// Why a namespace was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("namespace {0:?} must be 1 to 64 characters of ASCII letters, digits, '-' or '_'")]
pub struct InvalidNamespace(pub String);

/// Checks a namespace: 1 to 64 ASCII letters, digits, `-` or `_` (so it is one path segment
/// of a service name and one word on a command line).
pub fn check_namespace(namespace: &str) -> Result<(), InvalidNamespace> {
    let ok = !namespace.is_empty()
        && namespace.len() <= 64
        && namespace
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    if ok {
        Ok(())
    } else {
        Err(InvalidNamespace(namespace.to_string()))
    }
}

/// The service name of a topic in a namespace: `zeronav/<namespace>/<topic>`.
pub fn service_name(namespace: &str, topic: &str) -> String {
    format!("{PREFIX}/{namespace}/{topic}")
}

/// The service on which subscribers of a history topic announce themselves, so its publisher
/// hands them the latest message (iceoryx2 delivers history only when the publisher updates
/// its connections).
pub fn joins_service_name(namespace: &str, topic: &str) -> String {
    format!("{PREFIX}/{namespace}/{topic}/joins")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn namespaces() {
        assert!(check_namespace("run-1_a").is_ok());
        assert!(check_namespace("").is_err());
        assert!(check_namespace("a/b").is_err());
        assert!(check_namespace(&"x".repeat(65)).is_err());
        assert_eq!(service_name("t1", "odom"), "zeronav/t1/odom");
    }

    #[test]
    fn history_topics_are_map_goal_plan() {
        assert_eq!(MapTopic::HISTORY, 1);
        assert_eq!(GoalTopic::HISTORY, 1);
        assert_eq!(PlanTopic::HISTORY, 1);
        assert_eq!(OdomTopic::HISTORY, 0);
    }
}
