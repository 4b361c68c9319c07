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
    /// The most a subscriber may ask to keep ([`crate::ipc::Node::subscriber_keeping`]): a
    /// service setting, so one observer can take every message while the others keep
    /// [`Topic::BUFFER`].
    const MAX_BUFFER: usize = Self::BUFFER;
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
    type Element: Debug + Copy + ZeroCopySend + AnyBitPattern + 'static;
    /// Checks that the header and the slice agree and hold sane values.
    fn validate(header: &Self::Header, elements: &[Self::Element]) -> Result<(), InvalidMessage>;
}

/// Element types of slice topics: plain data for which any bytes are a value, so a publisher
/// may leave elements as an earlier sample wrote them ([`crate::ipc::SlicePublisher::send_with`]).
///
/// # Safety
/// Every bit pattern of `size_of::<Self>()` bytes must be a valid value of the type: no padding
/// bytes, and no `bool`, `char`, enum, reference or pointer inside.
pub unsafe trait AnyBitPattern: Copy {}

// SAFETY: integers and floats are valid for every bit pattern and have no padding.
unsafe impl AnyBitPattern for i8 {}
// SAFETY: as above.
unsafe impl AnyBitPattern for u8 {}
// SAFETY: as above.
unsafe impl AnyBitPattern for f32 {}
// SAFETY: three f64 fields in a #[repr(C)] struct of 24 bytes: no padding, every bit pattern
// is a value (the layout test in `messages` checks the size).
unsafe impl AnyBitPattern for Pose2D {}
// SAFETY: six f64 fields in a #[repr(C)] struct of 48 bytes: no padding, every bit pattern is
// a value (the layout test in `messages` checks the size).
unsafe impl AnyBitPattern for TrackedObstacle {}
// SAFETY: three f64 and two u32 fields in a #[repr(C)] struct of 32 bytes: no padding, every
// bit pattern is a value (the layout test in `messages` checks the size).
unsafe impl AnyBitPattern for Rollout {}
// SAFETY: as the headers below.
unsafe impl AnyBitPattern for TrajectoriesHeader {}
// SAFETY: as the headers below.
unsafe impl AnyBitPattern for ParameterSet {}

// SAFETY: each is a #[repr(C)] struct of integers, floats and arrays of them, laid out without
// padding (explicit `_reserved` fields; the layout tests in `messages` check every size and
// offset against the contract), so every bit pattern is a value.
unsafe impl AnyBitPattern for GridHeader {}
// SAFETY: as above.
unsafe impl AnyBitPattern for ScanHeader {}
// SAFETY: as above.
unsafe impl AnyBitPattern for PlanHeader {}
// SAFETY: as above.
unsafe impl AnyBitPattern for ObstaclesHeader {}
// SAFETY: as above.
unsafe impl AnyBitPattern for Goal {}
// SAFETY: as above.
unsafe impl AnyBitPattern for Odometry {}
// SAFETY: as above.
unsafe impl AnyBitPattern for CmdVel {}
// SAFETY: as above.
unsafe impl AnyBitPattern for CmdReceipt {}
// SAFETY: as above.
unsafe impl AnyBitPattern for Status {}
// SAFETY: as above.
unsafe impl AnyBitPattern for SimTruth {}
// SAFETY: as above.
unsafe impl AnyBitPattern for PoseEstimate {}
// SAFETY: as above.
unsafe impl AnyBitPattern for InitialPose {}
// SAFETY: as above.
unsafe impl AnyBitPattern for ParticlesHeader {}
// SAFETY: as above.
unsafe impl AnyBitPattern for PlannedTick {}

/// A message's bytes as they lie in shared memory (`#[repr(C)]`, the machine's byte order):
/// what a recording keeps so a replay republishes exactly what crossed.
pub fn bytes_of<T: AnyBitPattern>(value: &T) -> &[u8] {
    bytes_of_slice(core::slice::from_ref(value))
}

/// As [`bytes_of`], for a slice of elements.
pub fn bytes_of_slice<T: AnyBitPattern>(values: &[T]) -> &[u8] {
    // SAFETY: `T` has no padding (AnyBitPattern's contract), so every byte of the slice is
    // initialised; the length is the slice's size in bytes and u8 has no alignment.
    unsafe {
        core::slice::from_raw_parts(values.as_ptr().cast::<u8>(), core::mem::size_of_val(values))
    }
}

/// Reads a `T` from the start of `bytes` (any alignment); `None` when `bytes` is too short.
pub fn read_from_bytes<T: AnyBitPattern>(bytes: &[u8]) -> Option<T> {
    if bytes.len() < core::mem::size_of::<T>() {
        return None;
    }
    // SAFETY: enough bytes are there, any bit pattern is a `T` (AnyBitPattern), and
    // read_unaligned has no alignment requirement.
    Some(unsafe { bytes.as_ptr().cast::<T>().read_unaligned() })
}

/// Reads a whole number of `T`s from `bytes`; `None` when the length is not a multiple.
pub fn read_slice_from_bytes<T: AnyBitPattern>(bytes: &[u8]) -> Option<Vec<T>> {
    let size = core::mem::size_of::<T>();
    if size == 0 || !bytes.len().is_multiple_of(size) {
        return None;
    }
    bytes.chunks_exact(size).map(read_from_bytes).collect()
}

/// The whole number of `T`s in `bytes`, borrowed when `bytes` is aligned for `T` (no copy),
/// copied otherwise; `None` when the length is not a multiple.
pub fn slice_from_bytes<T: AnyBitPattern>(bytes: &[u8]) -> Option<std::borrow::Cow<'_, [T]>> {
    let size = core::mem::size_of::<T>();
    if size == 0 || !bytes.len().is_multiple_of(size) {
        return None;
    }
    if bytes.as_ptr().align_offset(core::mem::align_of::<T>()) == 0 {
        // SAFETY: aligned for T, a whole number of Ts long, borrowed for as long as `bytes`,
        // and any bit pattern is a T (AnyBitPattern).
        let values =
            unsafe { core::slice::from_raw_parts(bytes.as_ptr().cast::<T>(), bytes.len() / size) };
        return Some(std::borrow::Cow::Borrowed(values));
    }
    read_slice_from_bytes(bytes).map(std::borrow::Cow::Owned)
}

/// Declares a topic of one fixed-size payload: a unit struct with [`Topic`] and [`FixedTopic`].
///
/// ```
/// shared_types::fixed_topic! {
///     /// `ping`: a test payload.
///     pub PingTopic: shared_types::Goal, name = "ping", history = 0, buffer = 4
/// }
/// # use shared_types::topics::Topic;
/// assert_eq!(PingTopic::NAME, "ping");
/// ```
#[macro_export]
macro_rules! fixed_topic {
    ($(#[$meta:meta])* $vis:vis $topic:ident: $payload:ty, name = $name:literal,
     history = $history:expr, buffer = $buffer:expr $(, max_buffer = $max_buffer:expr)? $(,)?) => {
        $(#[$meta])*
        #[derive(Debug)]
        $vis struct $topic;
        impl $crate::topics::Topic for $topic {
            const NAME: &'static str = $name;
            const HISTORY: usize = $history;
            const BUFFER: usize = $buffer;
            $(const MAX_BUFFER: usize = $max_buffer;)?
        }
        impl $crate::topics::FixedTopic for $topic {
            type Payload = $payload;
        }
    };
}

/// Declares a topic of a header and a slice: a unit struct with [`Topic`] and [`SliceTopic`],
/// checked by `validate` (a `fn(&Header, &[Element]) -> Result<(), InvalidMessage>`).
#[macro_export]
macro_rules! slice_topic {
    ($(#[$meta:meta])* $vis:vis $topic:ident: [$element:ty] + $header:ty, name = $name:literal,
     history = $history:expr, buffer = $buffer:expr $(, max_buffer = $max_buffer:expr)?,
     validate = $validate:expr $(,)?) => {
        $(#[$meta])*
        #[derive(Debug)]
        $vis struct $topic;
        impl $crate::topics::Topic for $topic {
            const NAME: &'static str = $name;
            const HISTORY: usize = $history;
            const BUFFER: usize = $buffer;
            $(const MAX_BUFFER: usize = $max_buffer;)?
        }
        impl $crate::topics::SliceTopic for $topic {
            type Header = $header;
            type Element = $element;
            fn validate(
                header: &$header,
                elements: &[$element],
            ) -> Result<(), $crate::validate::InvalidMessage> {
                ($validate)(header, elements)
            }
        }
    };
}

/// Why a message that arrived as bytes (from another host, through a tunnel) is not let in.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RefusedFrame {
    /// The bytes are not the topic's layout (another version of the contract, or not ours).
    #[error(
        "{topic}: a {header}-byte header and {payload} bytes of payload are not its layout \
         ({expected})"
    )]
    Layout {
        /// The topic.
        topic: &'static str,
        /// The header's length.
        header: usize,
        /// The payload's length.
        payload: usize,
        /// What the topic's messages are.
        expected: String,
    },
    /// The message breaks the contract.
    #[error("{topic}: {invalid}")]
    Invalid {
        /// The topic.
        topic: &'static str,
        /// What is wrong.
        invalid: InvalidMessage,
    },
    /// No topic of the stack has this name.
    #[error("{0:?} is no topic of the stack")]
    NoSuchTopic(String),
}

/// Checks a message of `topic` given as its user header's and its payload's bytes (as
/// iceoryx2's tunnel carries it): the layout, then every check a subscriber of the stack
/// makes ([`Validate`], [`SliceTopic::validate`]). What passes can be published as it is.
pub fn check_frame(topic: &str, header: &[u8], payload: &[u8]) -> Result<(), RefusedFrame> {
    fn fixed<T: FixedTopic>(header: &[u8], payload: &[u8]) -> Result<(), RefusedFrame>
    where
        T::Payload: AnyBitPattern,
    {
        let layout = || RefusedFrame::Layout {
            topic: T::NAME,
            header: header.len(),
            payload: payload.len(),
            expected: format!("no header, {} bytes", size_of::<T::Payload>()),
        };
        if !header.is_empty() || payload.len() != size_of::<T::Payload>() {
            return Err(layout());
        }
        let message = read_from_bytes::<T::Payload>(payload).ok_or_else(layout)?;
        message.validate().map_err(|invalid| RefusedFrame::Invalid {
            topic: T::NAME,
            invalid,
        })
    }
    fn slice<T: SliceTopic>(header: &[u8], payload: &[u8]) -> Result<(), RefusedFrame>
    where
        T::Header: AnyBitPattern,
    {
        let layout = || RefusedFrame::Layout {
            topic: T::NAME,
            header: header.len(),
            payload: payload.len(),
            expected: format!(
                "a {}-byte header, whole {}-byte elements",
                size_of::<T::Header>(),
                size_of::<T::Element>()
            ),
        };
        if header.len() != size_of::<T::Header>() {
            return Err(layout());
        }
        let h = read_from_bytes::<T::Header>(header).ok_or_else(layout)?;
        let elements = slice_from_bytes::<T::Element>(payload).ok_or_else(layout)?;
        T::validate(&h, &elements).map_err(|invalid| RefusedFrame::Invalid {
            topic: T::NAME,
            invalid,
        })
    }
    match topic {
        MapTopic::NAME => slice::<MapTopic>(header, payload),
        ScanTopic::NAME => slice::<ScanTopic>(header, payload),
        PlanTopic::NAME => slice::<PlanTopic>(header, payload),
        RawPlanTopic::NAME => slice::<RawPlanTopic>(header, payload),
        TrajectoriesTopic::NAME => slice::<TrajectoriesTopic>(header, payload),
        ObstaclesTopic::NAME => slice::<ObstaclesTopic>(header, payload),
        ParticlesTopic::NAME => slice::<ParticlesTopic>(header, payload),
        LocalizationTopic::NAME => fixed::<LocalizationTopic>(header, payload),
        InitialPoseTopic::NAME => fixed::<InitialPoseTopic>(header, payload),
        GoalTopic::NAME => fixed::<GoalTopic>(header, payload),
        OdomTopic::NAME => fixed::<OdomTopic>(header, payload),
        CmdVelTopic::NAME => fixed::<CmdVelTopic>(header, payload),
        CmdReceiptTopic::NAME => fixed::<CmdReceiptTopic>(header, payload),
        StatusTopic::NAME => fixed::<StatusTopic>(header, payload),
        ParameterTopic::NAME => fixed::<ParameterTopic>(header, payload),
        TruthTopic::NAME => fixed::<TruthTopic>(header, payload),
        PlannedTickTopic::NAME => fixed::<PlannedTickTopic>(header, payload),
        other => Err(RefusedFrame::NoSuchTopic(other.to_string())),
    }
}

/// Most publishers of one topic: `status` has one per process of the stack, and any topic may
/// have besides a restarted one whose dead predecessor is not yet cleaned up, a tunnel's
/// (which publishes what crosses from other domains) and `topic pub`.
pub const MAX_PUBLISHERS: usize = 8;
/// Most subscribers of one topic (the stack, the launcher, a few `topic echo`s).
pub const MAX_SUBSCRIBERS: usize = 16;
/// Most nodes that may open one topic.
pub const MAX_NODES: usize = 32;
/// Most samples a subscriber may hold at once (a planner keeps the map sample while it uses it).
pub const MAX_BORROWED: usize = 4;

/// How many messages an observer (the launcher, the viewer) keeps of the topics it must see
/// whole (every odometry, scan, command and receipt) while it looks only every few ticks.
pub const OBSERVER_BUFFER: usize = 1024;

/// How many plans an observer keeps: replans can come several to a look.
pub const EVENT_BUFFER: usize = 16;

slice_topic! {
    /// `map`: the occupancy grid, from map-server.
    pub MapTopic: [i8] + GridHeader, name = "map", history = 1, buffer = 2,
    validate = validate::validate_grid
}

slice_topic! {
    /// `scan`: the laser scan, from the base, once per tick.
    pub ScanTopic: [f32] + ScanHeader, name = "scan", history = 0, buffer = 2,
    max_buffer = OBSERVER_BUFFER, validate = validate::validate_scan
}

slice_topic! {
    /// `plan`: the global path, from global-planner.
    pub PlanTopic: [Pose2D] + PlanHeader, name = "plan", history = 1, buffer = 2,
    max_buffer = EVENT_BUFFER, validate = validate::validate_plan
}

slice_topic! {
    /// `raw_plan`: the global path as the search found it, before point optimisation, from
    /// global-planner just before each `plan`, with the plan's header: the slice holds
    /// `raw_count` points. For viewers; no history (one that joins late sees the next).
    pub RawPlanTopic: [Pose2D] + PlanHeader, name = "raw_plan", history = 0, buffer = 2,
    max_buffer = EVENT_BUFFER, validate = validate::validate_raw_plan
}

slice_topic! {
    /// `trajectories`: every rollout of the local planner's last cycle with its score, for
    /// viewers; published after the command, and only while someone subscribes.
    pub TrajectoriesTopic: [Rollout] + TrajectoriesHeader, name = "trajectories",
    history = 0, buffer = 2, max_buffer = EVENT_BUFFER,
    validate = validate::validate_trajectories
}

slice_topic! {
    /// `obstacles`: what the local planner's laser sees that the map does not explain, as
    /// tracked objects; published when that changes (and at least every second while
    /// anything is tracked), so a subscriber may sleep on it.
    pub ObstaclesTopic: [TrackedObstacle] + ObstaclesHeader, name = "obstacles", history = 0,
    buffer = 2, max_buffer = OBSERVER_BUFFER, validate = validate::validate_obstacles
}

slice_topic! {
    /// `particles`: the localizer's particles after each update, for viewers.
    pub ParticlesTopic: [Pose2D] + ParticlesHeader, name = "particles", history = 0,
    buffer = 2, max_buffer = EVENT_BUFFER, validate = validate::validate_particles
}

fixed_topic! {
    /// `localization`: the robot's pose on the map and the map -> odom transform, from the
    /// localizer after each update (or from a base that localizes itself). The latest is kept
    /// for a process that starts (or restarts) after it.
    pub LocalizationTopic: PoseEstimate, name = "localization", history = 1, buffer = 4,
    max_buffer = OBSERVER_BUFFER
}

fixed_topic! {
    /// `initial_pose`: where the robot is, given by hand (RViz's "2D Pose Estimate"); the
    /// localizer starts over around it.
    pub InitialPoseTopic: InitialPose, name = "initial_pose", history = 0, buffer = 4
}

fixed_topic! {
    /// `goal`: where to go, from the launcher or any tool.
    pub GoalTopic: Goal, name = "goal", history = 1, buffer = 4
}

fixed_topic! {
    /// `odom`: pose and velocity, from the base, once per tick.
    pub OdomTopic: Odometry, name = "odom", history = 0, buffer = 4,
    max_buffer = OBSERVER_BUFFER
}

fixed_topic! {
    /// `cmd_vel`: the velocity command, from local-planner, one per odometry message.
    pub CmdVelTopic: CmdVel, name = "cmd_vel", history = 0, buffer = 4,
    max_buffer = OBSERVER_BUFFER
}

fixed_topic! {
    /// `cmd_receipt`: from the base, one per command it applied, with its receive time
    /// (optional: a base that does not publish it is measured from `cmd_vel`).
    pub CmdReceiptTopic: CmdReceipt, name = "cmd_receipt", history = 0,
    buffer = OBSERVER_BUFFER
}

fixed_topic! {
    /// `status`: per-process state and events, for the launcher. Several processes report at
    /// start-up at once, and the launcher must see every `ready`: a deep buffer.
    pub StatusTopic: Status, name = "status", history = 0, buffer = 64
}

fixed_topic! {
    /// `parameter`: a live change of one local planner parameter, from a viewer. The last
    /// changes are kept for a local planner that starts (or restarts) after them.
    pub ParameterTopic: ParameterSet, name = "parameter", history = 16, buffer = 16
}

fixed_topic! {
    /// `truth`: a simulated base's ground truth, for the launcher's report.
    pub TruthTopic: SimTruth, name = "truth", history = 0, buffer = 4,
    max_buffer = OBSERVER_BUFFER
}

fixed_topic! {
    /// `planned_tick`: lockstep only, from the global planner, one per tick: that tick is taken
    /// in and its plan, if any, is out (the base waits for it before its next tick).
    pub PlannedTickTopic: PlannedTick, name = "planned_tick", history = 0, buffer = 4,
    max_buffer = OBSERVER_BUFFER
}

/// The names of all topics, for `topic list` and `topic echo`.
pub const ALL: [&str; 17] = [
    MapTopic::NAME,
    GoalTopic::NAME,
    OdomTopic::NAME,
    ScanTopic::NAME,
    PlanTopic::NAME,
    RawPlanTopic::NAME,
    CmdVelTopic::NAME,
    CmdReceiptTopic::NAME,
    StatusTopic::NAME,
    TruthTopic::NAME,
    ObstaclesTopic::NAME,
    TrajectoriesTopic::NAME,
    ParameterTopic::NAME,
    LocalizationTopic::NAME,
    ParticlesTopic::NAME,
    InitialPoseTopic::NAME,
    PlannedTickTopic::NAME,
];

/// The topics whose newest message supersedes every earlier one (a state, published each
/// tick or on change): a consumer far away that needs only the latest may take them at a
/// lower rate ([`crate::ipc::Domain`]'s tunnels). Events (`status`), commands and their
/// receipts, and the history topics are never among them.
pub const STREAMS: [&str; 7] = [
    OdomTopic::NAME,
    LocalizationTopic::NAME,
    ParticlesTopic::NAME,
    ScanTopic::NAME,
    TruthTopic::NAME,
    ObstaclesTopic::NAME,
    TrajectoriesTopic::NAME,
];

/// Why `topic` may not cross a tunnel at most `hz` times a second, with `crossing` the
/// topics that cross it; `None` when it may.
pub fn max_rate_refused(topic: &str, hz: f64, crossing: &[String]) -> Option<String> {
    if !crossing.iter().any(|t| t == topic) {
        return Some(format!("{topic} does not cross"));
    }
    if !STREAMS.contains(&topic) {
        return Some(format!(
            "only a stream whose newest message supersedes the others may cross at a limited \
             rate ({})",
            STREAMS.join(", ")
        ));
    }
    if !(hz.is_finite() && hz > 0.0) {
        return Some(format!("{hz} Hz: the rate must be > 0"));
    }
    None
}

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
    fn history_topics_are_map_goal_plan_parameter_and_localization() {
        assert_eq!(MapTopic::HISTORY, 1);
        assert_eq!(GoalTopic::HISTORY, 1);
        assert_eq!(PlanTopic::HISTORY, 1);
        assert_eq!(OdomTopic::HISTORY, 0);
        assert_eq!(ParameterTopic::HISTORY, 16);
        assert_eq!(LocalizationTopic::HISTORY, 1);
    }

    #[test]
    fn a_frame_is_let_in_only_with_its_topic_s_layout_and_contract() {
        let mut goal = Goal::default();
        goal.pose.x = 28.0;
        assert_eq!(check_frame("goal", &[], bytes_of(&goal)), Ok(()));
        goal.pose.x = f64::NAN;
        let e = check_frame("goal", &[], bytes_of(&goal)).unwrap_err();
        assert!(
            matches!(e, RefusedFrame::Invalid { topic: "goal", .. }),
            "{e}"
        );
        assert!(e.to_string().contains("pose.x"), "{e}");
        // a command's bytes are not a goal, nor is a goal with a header
        let cmd = CmdVel::default();
        assert!(matches!(
            check_frame("goal", &[], bytes_of(&cmd)),
            Err(RefusedFrame::Layout { topic: "goal", .. })
        ));
        assert!(matches!(
            check_frame("goal", &[0; 8], bytes_of(&Goal::default())),
            Err(RefusedFrame::Layout { .. })
        ));
        // a map whose header disagrees with its cells, and one that agrees
        let header = GridHeader {
            resolution: 0.5,
            width: 4,
            height: 2,
            ..Default::default()
        };
        let cells = [0i8; 8];
        assert_eq!(
            check_frame("map", bytes_of(&header), bytes_of_slice(&cells)),
            Ok(())
        );
        let e = check_frame("map", bytes_of(&header), bytes_of_slice(&cells[..7])).unwrap_err();
        assert!(
            matches!(e, RefusedFrame::Invalid { topic: "map", .. }),
            "{e}"
        );
        assert!(matches!(
            check_frame("map", &[1, 2, 3], &[]),
            Err(RefusedFrame::Layout { topic: "map", .. })
        ));
        // a slice read in place or copied, whatever its alignment
        let bytes: Vec<u8> = (0..17u8).collect();
        for start in [0, 1] {
            let read = slice_from_bytes::<f32>(&bytes[start..start + 16]).unwrap();
            assert_eq!(
                read[1].to_bits(),
                u32::from_le_bytes([4, 5, 6, 7].map(|b| b + start as u8))
            );
        }
        assert!(slice_from_bytes::<f32>(&bytes[..5]).is_none());
        // every topic of the stack is known
        for topic in ALL {
            assert!(
                !matches!(
                    check_frame(topic, &[], &[]),
                    Err(RefusedFrame::NoSuchTopic(_))
                ),
                "{topic}"
            );
        }
        assert!(matches!(
            check_frame("teleport", &[], &[]),
            Err(RefusedFrame::NoSuchTopic(_))
        ));
    }
}
