//! The payloads on the wire: `#[repr(C)]`, no pointers, no heap, no `Drop`.
//!
//! Every type carries an explicit `#[type_name]`, so a base written in C, C++ or Python that
//! declares the same layout and name connects to the same service (iceoryx2 compares both).
//! Fields are ordered 8-byte first and padded explicitly (`_reserved`), so the layout is the
//! same on every 64-bit target without relying on implicit padding. The exact layout of each
//! type is documented in `shared-types/README.md`.
//!
//! Units and frames follow ROS REP-103/105: metres, radians, seconds, right-handed frames, yaw
//! counter-clockwise from +x. Poses are in the map frame (the stack assumes perfect
//! localisation: odom frame = map frame). Stamps are nanoseconds of the system-wide monotonic
//! clock ([`crate::clock::monotonic_ns`]), so stamps from different processes compare.

use iceoryx2::prelude::ZeroCopySend;

/// A pose on the plane: position \[m\] and heading \[rad\], in the map frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::Pose2D")]
pub struct Pose2D {
    /// x \[m\].
    pub x: f64,
    /// y \[m\].
    pub y: f64,
    /// Heading \[rad\], counter-clockwise from +x.
    pub yaw: f64,
}

impl Pose2D {
    /// A pose from its parts.
    pub const fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self { x, y, yaw }
    }
}

/// A velocity in the robot's body frame: v_x forward [m/s], v_y left [m/s], w yaw rate [rad/s].
///
/// A differential-drive base always has `v_y = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::Twist2D")]
pub struct Twist2D {
    /// Forward speed [m/s].
    pub v_x: f64,
    /// Sideways speed [m/s], positive to the left (holonomic bases only).
    pub v_y: f64,
    /// Yaw rate [rad/s], positive counter-clockwise.
    pub w: f64,
}

impl Twist2D {
    /// The zero twist: stand still.
    pub const ZERO: Twist2D = Twist2D {
        v_x: 0.0,
        v_y: 0.0,
        w: 0.0,
    };
}

/// Header of the `map` topic; the cells follow as an `[i8]` slice of `width * height` values.
///
/// Cells are row-major, row 0 at the origin (the bottom of a PGM image), values -1 unknown,
/// 0 free .. 100 occupied, as ROS `nav_msgs/OccupancyGrid`. Cell (c, r) is the square whose
/// lower-left corner is `origin + (c, r) * resolution` (rotated by the origin's yaw).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::GridHeader")]
pub struct GridHeader {
    /// Increments when the map changes; a restarted map-server serving the same file starts at
    /// the same `map_id` (see below), so subscribers can tell "same map again" from "new map".
    pub seq: u64,
    /// When this map was published [ns, monotonic].
    pub stamp_ns: u64,
    /// A hash of the cells and geometry: equal for equal maps, across restarts.
    pub map_id: u64,
    /// Cell edge [m/cell], > 0.
    pub resolution: f64,
    /// The pose of cell (0, 0)'s lower-left corner in the map frame.
    pub origin: Pose2D,
    /// Cells per row (> 0).
    pub width: u32,
    /// Rows (> 0).
    pub height: u32,
}

/// The `goal` topic: where the robot should go.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::Goal")]
pub struct Goal {
    /// Increments with every new goal from one sender.
    pub seq: u64,
    /// When it was sent [ns, monotonic].
    pub stamp_ns: u64,
    /// Target pose in the map frame; `yaw` is used only when `use_yaw` is 1.
    pub pose: Pose2D,
    /// 1: the final heading matters; 0: only the position.
    pub use_yaw: u32,
    /// Zero; keeps the layout explicit.
    pub _reserved: u32,
}

/// The `odom` topic: the base's pose and velocity, once per control tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::Odometry")]
pub struct Odometry {
    /// Tick number; the local planner echoes it in [`CmdVel::odom_seq`].
    pub seq: u64,
    /// Taken immediately before sending [ns, monotonic]; echoed in [`CmdVel::odom_stamp_ns`].
    pub stamp_ns: u64,
    /// Simulated (or robot) time of this tick [ns since the base started its run].
    pub sim_time_ns: u64,
    /// Pose in the map frame.
    pub pose: Pose2D,
    /// Velocity in the body frame.
    pub twist: Twist2D,
}

/// Header of the `scan` topic; the ranges follow as an `[f32]` slice of `count` values.
///
/// As ROS `sensor_msgs/LaserScan`: beam i points at `angle_min + i * angle_increment` \[rad\] in
/// the laser frame (the robot's body frame, laser at the robot centre); a beam that hits
/// nothing within `range_max` reads `+inf`.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::ScanHeader")]
pub struct ScanHeader {
    /// Tick number: the same as the odometry taken at the same tick.
    pub seq: u64,
    /// Taken immediately before sending [ns, monotonic].
    pub stamp_ns: u64,
    /// The robot's pose when the scan was taken, in the map frame.
    pub pose: Pose2D,
    /// Angle of the first beam \[rad\].
    pub angle_min: f32,
    /// Angle between beams \[rad\].
    pub angle_increment: f32,
    /// Readings below this are invalid \[m\].
    pub range_min: f32,
    /// Readings above this are invalid; +inf means "nothing hit" \[m\].
    pub range_max: f32,
    /// Number of beams, equal to the slice length.
    pub count: u32,
    /// Zero; keeps the layout explicit.
    pub _reserved: u32,
}

/// What a published plan means (the `status` field of [`PlanHeader`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum PlanStatus {
    /// A path to the current goal; the poses are its points, start first, goal last.
    Valid = 0,
    /// No path exists (or the search hit its limit); the pose slice is empty. Stop.
    NoPath = 1,
    /// The goal lies outside the map or in an obstacle; the pose slice is empty. Stop.
    InvalidGoal = 2,
    /// The start lies outside the map or in an obstacle; the pose slice is empty. Stop.
    InvalidStart = 3,
}

impl PlanStatus {
    /// The status from its wire value, `None` when out of range.
    pub fn from_wire(value: u32) -> Option<Self> {
        Some(match value {
            0 => Self::Valid,
            1 => Self::NoPath,
            2 => Self::InvalidGoal,
            3 => Self::InvalidStart,
            _ => return None,
        })
    }

    /// A lowercase name for logs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Valid => "valid",
            Self::NoPath => "no_path",
            Self::InvalidGoal => "invalid_goal",
            Self::InvalidStart => "invalid_start",
        }
    }
}

/// Header of the `plan` topic; the path follows as a `[Pose2D]` slice of `count` points.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::PlanHeader")]
pub struct PlanHeader {
    /// Increments with every plan.
    pub seq: u64,
    /// When it was published [ns, monotonic].
    pub stamp_ns: u64,
    /// The `seq` of the goal this plan answers.
    pub goal_seq: u64,
    /// Length of the path \[m\] (sum of its segments).
    pub length_m: f64,
    /// Length of the search's path before point optimisation \[m\].
    pub raw_length_m: f64,
    /// A [`PlanStatus`] as `u32`.
    pub status: u32,
    /// Number of points, equal to the slice length.
    pub count: u32,
    /// Number of points before point optimisation.
    pub raw_count: u32,
    /// Zero; keeps the layout explicit.
    pub _reserved: u32,
}

/// The local planner's state, reported with each command (the `state` field of [`CmdVel`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum PlannerState {
    /// No plan (or no map) yet: standing still.
    Idle = 0,
    /// Following the plan.
    Tracking = 1,
    /// Within the goal tolerance: standing still.
    GoalReached = 2,
    /// No admissible velocity, or no progress: braking, asking for a new plan.
    Blocked = 3,
    /// Odometry or scan older than the staleness timeout: standing still.
    Stale = 4,
}

impl PlannerState {
    /// The state from its wire value, `None` when out of range.
    pub fn from_wire(value: u32) -> Option<Self> {
        Some(match value {
            0 => Self::Idle,
            1 => Self::Tracking,
            2 => Self::GoalReached,
            3 => Self::Blocked,
            4 => Self::Stale,
            _ => return None,
        })
    }

    /// A lowercase name for logs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::Tracking => "tracking",
            Self::GoalReached => "goal_reached",
            Self::Blocked => "blocked",
            Self::Stale => "stale",
        }
    }
}

/// The DWA weights a command was chosen with (eq. 5 and 6), published so they can be plotted.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::DwaWeights")]
pub struct DwaWeights {
    /// Heading toward the sub-target.
    pub alpha: f32,
    /// Clearance.
    pub beta: f32,
    /// Velocity.
    pub gamma: f32,
    /// Heading toward the smooth point (eq. 6); 0 when smoothing is off.
    pub smooth: f32,
}

/// The `cmd_vel` topic: the local planner's answer to one odometry message.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::CmdVel")]
pub struct CmdVel {
    /// The commanded velocity in the body frame.
    pub twist: Twist2D,
    /// The [`Odometry::seq`] this answers.
    pub odom_seq: u64,
    /// The [`Odometry::stamp_ns`] this answers [ns, monotonic].
    pub odom_stamp_ns: u64,
    /// When the planner received that odometry [ns, monotonic].
    pub receive_stamp_ns: u64,
    /// When the planner finished computing, immediately before sending [ns, monotonic].
    pub send_stamp_ns: u64,
    /// The weights used this cycle.
    pub weights: DwaWeights,
    /// A [`PlannerState`] as `u32`.
    pub state: u32,
    /// Index of the sub-target being tracked (0 when there is no plan).
    pub sub_target: u32,
    /// The [`PlanHeader::seq`] of the plan this command follows (0 before the first plan), so
    /// a recording says which plan each command came from.
    pub plan_seq: u64,
}

/// The `cmd_receipt` topic: a base's word that it applied one command, and when it received
/// it, so the loop's latency is measured where the loop ends (optional for a base; the
/// launcher observes `cmd_vel` itself when a base does not report).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::CmdReceipt")]
pub struct CmdReceipt {
    /// The command's [`CmdVel::odom_seq`].
    pub odom_seq: u64,
    /// The command's [`CmdVel::odom_stamp_ns`] [ns, monotonic].
    pub odom_stamp_ns: u64,
    /// The command's [`CmdVel::receive_stamp_ns`] [ns, monotonic].
    pub receive_stamp_ns: u64,
    /// The command's [`CmdVel::send_stamp_ns`] [ns, monotonic].
    pub send_stamp_ns: u64,
    /// When the base received the command [ns, monotonic].
    pub base_receive_stamp_ns: u64,
}

impl CmdReceipt {
    /// The receipt of `command`, received by the base at `base_receive_stamp_ns`.
    pub fn of(command: &CmdVel, base_receive_stamp_ns: u64) -> Self {
        CmdReceipt {
            odom_seq: command.odom_seq,
            odom_stamp_ns: command.odom_stamp_ns,
            receive_stamp_ns: command.receive_stamp_ns,
            send_stamp_ns: command.send_stamp_ns,
            base_receive_stamp_ns,
        }
    }
}

/// Which process a [`Status`] comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum ProcessKind {
    /// Anything else (tools, user processes).
    Other = 0,
    /// map-server.
    MapServer = 1,
    /// global-planner.
    GlobalPlanner = 2,
    /// local-planner.
    LocalPlanner = 3,
    /// The base (sim-base, or a real one).
    Base = 4,
    /// The launcher.
    Launcher = 5,
}

impl ProcessKind {
    /// The kind from its wire value, `None` when out of range.
    pub fn from_wire(value: u32) -> Option<Self> {
        Some(match value {
            0 => Self::Other,
            1 => Self::MapServer,
            2 => Self::GlobalPlanner,
            3 => Self::LocalPlanner,
            4 => Self::Base,
            5 => Self::Launcher,
            _ => return None,
        })
    }

    /// The process's name as in a launch file.
    pub fn name(self) -> &'static str {
        match self {
            Self::Other => "other",
            Self::MapServer => "map-server",
            Self::GlobalPlanner => "global-planner",
            Self::LocalPlanner => "local-planner",
            Self::Base => "base",
            Self::Launcher => "launcher",
        }
    }
}

/// What a [`Status`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum StatusEvent {
    /// The process has created all its ports and is serving.
    Ready = 0,
    /// The process is about to exit normally.
    Stopping = 1,
    /// A recoverable error; `text` says what.
    Error = 2,
    /// A received message was refused; `code` is the topic's index, `text` the reason.
    Rejected = 3,
    /// global-planner: a plan was published (`value` = length \[m\]).
    Planned = 4,
    /// global-planner: no path to the goal (`text` says why).
    NoPath = 5,
    /// global-planner: replanning (`text` says why: the local planner is blocked, the path is
    /// blocked by what the laser sees, a recovery, marked obstacles cleared).
    Replanning = 6,
    /// local-planner: within the goal tolerance.
    GoalReached = 7,
    /// local-planner: blocked (no admissible velocity, or no progress).
    Blocked = 8,
    /// local-planner: a recovery behaviour began; `code` is its [`RecoveryKind`], `text`
    /// what blocks.
    Recovery = 9,
    /// local-planner: every recovery of a blockage, or the goal's last, was tried and the
    /// robot is still blocked; `text` says which were tried and what blocks. The robot stands
    /// still until a plan for a new goal.
    GaveUp = 10,
    /// local-planner: a [`ParameterSet`] was applied (`code` 0, `value` the new value) or
    /// refused (`code` 1); `text` names it and says why.
    Parameter = 11,
    /// base (a bridge to a robot): the robot's odometry stopped for longer than the command
    /// timeout; the robot is commanded zero and commands are held back until it returns
    /// (`value` the seconds since the last odometry).
    OdometryStopped = 12,
    /// base (a bridge to a robot): odometry is back, commands go through again (`value` how
    /// long it was missing \[s\]).
    OdometryResumed = 13,
}

impl StatusEvent {
    /// The event from its wire value, `None` when out of range.
    pub fn from_wire(value: u32) -> Option<Self> {
        Some(match value {
            0 => Self::Ready,
            1 => Self::Stopping,
            2 => Self::Error,
            3 => Self::Rejected,
            4 => Self::Planned,
            5 => Self::NoPath,
            6 => Self::Replanning,
            7 => Self::GoalReached,
            8 => Self::Blocked,
            9 => Self::Recovery,
            10 => Self::GaveUp,
            11 => Self::Parameter,
            12 => Self::OdometryStopped,
            13 => Self::OdometryResumed,
            _ => return None,
        })
    }

    /// A lowercase name for logs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ready => "ready",
            Self::Stopping => "stopping",
            Self::Error => "error",
            Self::Rejected => "rejected",
            Self::Planned => "planned",
            Self::NoPath => "no_path",
            Self::Replanning => "replanning",
            Self::GoalReached => "goal_reached",
            Self::Blocked => "blocked",
            Self::Recovery => "recovery",
            Self::GaveUp => "gave_up",
            Self::Parameter => "parameter",
            Self::OdometryStopped => "odometry_stopped",
            Self::OdometryResumed => "odometry_resumed",
        }
    }
}

/// The recovery behaviours of a blocked local planner, in the order it tries them (the `code`
/// of a [`StatusEvent::Recovery`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum RecoveryKind {
    /// Stand still for a while: what blocks may move away.
    Wait = 0,
    /// Ask the global planner to forget the obstacles it saw around the robot and to replan.
    ClearAndReplan = 1,
    /// Back up a short way, when nothing is behind.
    BackUp = 2,
    /// Turn in place toward free space.
    Spin = 3,
}

impl RecoveryKind {
    /// Every kind, in the order they are tried.
    pub const ALL: [RecoveryKind; 4] = [Self::Wait, Self::ClearAndReplan, Self::BackUp, Self::Spin];

    /// The kind from its wire value, `None` when out of range.
    pub fn from_wire(value: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|k| *k as u32 == value)
    }

    /// A lowercase name for logs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Wait => "wait",
            Self::ClearAndReplan => "clear_and_replan",
            Self::BackUp => "back_up",
            Self::Spin => "spin",
        }
    }
}

/// Header of the `trajectories` topic; the local planner's rollouts of one cycle follow as a
/// [`Rollout`] slice of `count` entries.
///
/// Each rollout is the velocity pair held for `predict_time` from `pose` (eq. 4, in steps of
/// `sim_step`), so a viewer redraws it exactly.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::TrajectoriesHeader")]
pub struct TrajectoriesHeader {
    /// The odometry message of the cycle.
    pub odom_seq: u64,
    /// When it was published [ns, monotonic].
    pub stamp_ns: u64,
    /// Where the rollouts start (the robot at the cycle).
    pub pose: Pose2D,
    /// How long each rollout runs \[s\].
    pub predict_time: f64,
    /// The motion model's step \[s\].
    pub sim_step: f64,
    /// Number of rollouts, equal to the slice length.
    pub count: u32,
    /// Index of the chosen rollout; `u32::MAX` when the command came from elsewhere (turning
    /// in place, braking).
    pub chosen: u32,
}

/// One rollout of a cycle (an element of the `trajectories` topic).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::Rollout")]
pub struct Rollout {
    /// Forward velocity \[m/s\].
    pub v: f64,
    /// Yaw rate \[rad/s\].
    pub w: f64,
    /// Its value by eq. 5 / 6 among the cycle's admissible rollouts (higher is better); 0 for
    /// an inadmissible one.
    pub score: f64,
    /// 1 when admissible (clear of obstacles, and the robot can stop within its clearance).
    pub admissible: u32,
    /// Zero; keeps the layout explicit.
    pub _reserved: u32,
}

/// Header of the `obstacles` topic; the tracked obstacles follow as a [`TrackedObstacle`]
/// slice of `count` entries.
///
/// What the local planner's laser sees that the map does not explain, cut into objects and
/// tracked from scan to scan; the global planner marks the ones that stand still on its
/// obstacle layer.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::ObstaclesHeader")]
pub struct ObstaclesHeader {
    /// The `seq` of the scan the obstacles were seen in.
    pub scan_seq: u64,
    /// When it was published [ns, monotonic].
    pub stamp_ns: u64,
    /// The robot's time of that scan [ns, as [`Odometry::sim_time_ns`]].
    pub sim_time_ns: u64,
    /// Number of obstacles, equal to the slice length.
    pub count: u32,
    /// Zero; keeps the layout explicit.
    pub _reserved: u32,
}

/// One tracked obstacle (an element of the `obstacles` topic).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::TrackedObstacle")]
pub struct TrackedObstacle {
    /// Centre of its points in the map frame \[m\].
    pub x: f64,
    /// Centre of its points in the map frame \[m\].
    pub y: f64,
    /// Estimated velocity, map frame [m/s].
    pub v_x: f64,
    /// Estimated velocity, map frame [m/s].
    pub v_y: f64,
    /// Distance from the centre to its farthest point \[m\].
    pub radius: f64,
    /// How long it has been tracked \[s of the robot's time\].
    pub tracked_s: f64,
}
/// Capacity of [`ParameterSet::name`] in bytes.
pub const PARAMETER_NAME_LEN: usize = 48;

/// The `parameter` topic: a request to change one numeric parameter of the local planner
/// while it runs (from a viewer); it answers on `status` (event `parameter`).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::ParameterSet")]
pub struct ParameterSet {
    /// Increments with every request from one sender.
    pub seq: u64,
    /// When it was sent [ns, monotonic].
    pub stamp_ns: u64,
    /// The new value, in the parameter's unit (as in the launch file).
    pub value: f64,
    /// The parameter's name in the `[local_planner]` table, UTF-8, NUL-padded.
    pub name: [u8; PARAMETER_NAME_LEN],
}

impl Default for ParameterSet {
    fn default() -> Self {
        Self {
            seq: 0,
            stamp_ns: 0,
            value: 0.0,
            name: [0; PARAMETER_NAME_LEN],
        }
    }
}

impl ParameterSet {
    /// A request; `None` when the name does not fit [`PARAMETER_NAME_LEN`] bytes.
    pub fn new(name: &str, value: f64) -> Option<Self> {
        let mut p = Self {
            value,
            ..Self::default()
        };
        p.name
            .get_mut(..name.len())?
            .copy_from_slice(name.as_bytes());
        Some(p)
    }

    /// The name up to the first NUL; `None` when it is not UTF-8.
    pub fn name(&self) -> Option<&str> {
        let end = self
            .name
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(self.name.len());
        std::str::from_utf8(&self.name[..end]).ok()
    }
}

/// Capacity of [`Status::text`] in bytes.
pub const STATUS_TEXT_LEN: usize = 192;

/// The `status` topic: per-process state and events, for the launcher and `topic echo`.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::Status")]
pub struct Status {
    /// Increments with every status message from one process.
    pub seq: u64,
    /// When it was sent [ns, monotonic].
    pub stamp_ns: u64,
    /// A number that goes with the event (see [`StatusEvent`]); 0 when none.
    pub value: f64,
    /// The sender's process id.
    pub pid: u32,
    /// A [`ProcessKind`] as `u32`.
    pub process: u32,
    /// A [`StatusEvent`] as `u32`.
    pub event: u32,
    /// An event-specific code; 0 when none.
    pub code: u32,
    /// UTF-8 text, NUL-padded; [`Status::text`] reads it.
    pub text: [u8; STATUS_TEXT_LEN],
}

impl Default for Status {
    fn default() -> Self {
        Self {
            seq: 0,
            stamp_ns: 0,
            value: 0.0,
            pid: 0,
            process: 0,
            event: 0,
            code: 0,
            text: [0; STATUS_TEXT_LEN],
        }
    }
}

impl Status {
    /// A status message with its text truncated to [`STATUS_TEXT_LEN`] bytes on a character
    /// boundary.
    pub fn new(process: ProcessKind, event: StatusEvent, text: &str) -> Self {
        let mut status = Status {
            pid: std::process::id(),
            process: process as u32,
            event: event as u32,
            ..Status::default()
        };
        let mut end = text.len().min(STATUS_TEXT_LEN);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        status.text[..end].copy_from_slice(&text.as_bytes()[..end]);
        status
    }

    /// The text up to the first NUL; invalid UTF-8 is replaced.
    pub fn text(&self) -> String {
        let end = self
            .text
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(STATUS_TEXT_LEN);
        String::from_utf8_lossy(&self.text[..end]).into_owned()
    }
}

/// Most moving obstacles whose positions [`SimTruth`] carries.
pub const TRUTH_OBSTACLES: usize = 8;

/// Percentiles of one latency distribution \[ns\].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::LatencySummary")]
pub struct LatencySummary {
    /// Samples recorded.
    pub count: u64,
    /// Median.
    pub p50: u64,
    /// 90th percentile.
    pub p90: u64,
    /// 99th percentile.
    pub p99: u64,
    /// 99.9th percentile.
    pub p999: u64,
    /// Largest.
    pub max: u64,
}

/// The `truth` topic: a simulated base's ground truth, once per tick, for the launcher's
/// report (a real base does not publish it).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::SimTruth")]
pub struct SimTruth {
    /// Tick number (the odometry's seq).
    pub seq: u64,
    /// Simulated time \[ns\].
    pub sim_time_ns: u64,
    /// True pose.
    pub pose: Pose2D,
    /// True velocity.
    pub twist: Twist2D,
    /// Distance driven so far \[m\].
    pub driven_m: f64,
    /// Integral of |w| dt so far \[rad\].
    pub turning_rad: f64,
    /// Smallest surface-to-surface distance to any obstacle so far \[m\].
    pub min_clearance_m: f64,
    /// Smallest surface-to-surface distance to a moving obstacle so far \[m\] (+inf: none).
    pub min_obstacle_gap_m: f64,
    /// Where the first collision happened (valid when `collisions` > 0).
    pub collision_pose: Pose2D,
    /// Control-loop latency: odom stamp to command receipt.
    pub latency: LatencySummary,
    /// Its part from odom stamp to the planner's receipt.
    pub odom_delivery: LatencySummary,
    /// Its part from the planner's receipt to its send.
    pub compute: LatencySummary,
    /// Its part from the planner's send to the base's receipt.
    pub cmd_delivery: LatencySummary,
    /// Positions of the first moving obstacles.
    pub obstacles: [Pose2D; TRUTH_OBSTACLES],
    /// How many of `obstacles` are valid.
    pub obstacle_count: u32,
    /// Collisions so far.
    pub collisions: u32,
    /// Commands refused (non-finite, beyond limits).
    pub rejected_commands: u32,
    /// Ticks whose command did not arrive before the next tick was due (realtime clock).
    pub missed_deadlines: u32,
    /// Ticks in which the command was older than the command timeout (the base braked).
    pub stale_command_ticks: u32,
    /// Zero; keeps the layout explicit.
    pub _reserved: u32,
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::{align_of, size_of};

    #[test]
    fn layouts_are_what_the_contract_documents() {
        // These sizes are part of the contract in shared-types/README.md: a C, C++ or Python
        // base declares the same structs. A change here is a breaking change of the contract.
        assert_eq!(size_of::<Pose2D>(), 24);
        assert_eq!(size_of::<Twist2D>(), 24);
        assert_eq!(size_of::<GridHeader>(), 64);
        assert_eq!(size_of::<Goal>(), 48);
        assert_eq!(size_of::<Odometry>(), 72);
        assert_eq!(size_of::<ScanHeader>(), 64);
        assert_eq!(size_of::<PlanHeader>(), 56);
        assert_eq!(size_of::<DwaWeights>(), 16);
        assert_eq!(size_of::<CmdVel>(), 88);
        assert_eq!(size_of::<CmdReceipt>(), 40);
        assert_eq!(size_of::<Status>(), 232);
        assert_eq!(size_of::<ObstaclesHeader>(), 32);
        assert_eq!(size_of::<TrackedObstacle>(), 48);
        assert_eq!(size_of::<TrajectoriesHeader>(), 64);
        assert_eq!(size_of::<Rollout>(), 32);
        assert_eq!(size_of::<ParameterSet>(), 72);
        for align in [
            align_of::<GridHeader>(),
            align_of::<Odometry>(),
            align_of::<CmdVel>(),
            align_of::<Status>(),
        ] {
            assert_eq!(align, 8);
        }
    }

    #[test]
    fn offsets_are_what_the_contract_documents() {
        use core::mem::offset_of;
        assert_eq!(offset_of!(Odometry, sim_time_ns), 16);
        assert_eq!(offset_of!(Odometry, pose), 24);
        assert_eq!(offset_of!(Odometry, twist), 48);
        assert_eq!(offset_of!(ScanHeader, pose), 16);
        assert_eq!(offset_of!(ScanHeader, angle_min), 40);
        assert_eq!(offset_of!(ScanHeader, range_max), 52);
        assert_eq!(offset_of!(ScanHeader, count), 56);
        assert_eq!(offset_of!(CmdVel, odom_seq), 24);
        assert_eq!(offset_of!(CmdVel, send_stamp_ns), 48);
        assert_eq!(offset_of!(CmdVel, weights), 56);
        assert_eq!(offset_of!(CmdVel, state), 72);
        assert_eq!(offset_of!(CmdVel, sub_target), 76);
        assert_eq!(offset_of!(CmdVel, plan_seq), 80);
        assert_eq!(offset_of!(CmdReceipt, odom_stamp_ns), 8);
        assert_eq!(offset_of!(CmdReceipt, receive_stamp_ns), 16);
        assert_eq!(offset_of!(CmdReceipt, send_stamp_ns), 24);
        assert_eq!(offset_of!(CmdReceipt, base_receive_stamp_ns), 32);
        assert_eq!(offset_of!(Status, value), 16);
        assert_eq!(offset_of!(Status, process), 28);
        assert_eq!(offset_of!(Status, text), 40);
    }

    #[test]
    fn status_text_round_trips_and_truncates_on_char_boundary() {
        let s = Status::new(ProcessKind::MapServer, StatusEvent::Ready, "serving paper");
        assert_eq!(s.text(), "serving paper");
        let long = "é".repeat(100); // 200 bytes, 2 per char
        let s = Status::new(ProcessKind::Other, StatusEvent::Error, &long);
        assert_eq!(s.text(), "é".repeat(STATUS_TEXT_LEN / 2));
    }

    #[test]
    fn wire_enums_round_trip_and_reject_out_of_range() {
        for v in 0..4 {
            assert_eq!(PlanStatus::from_wire(v).unwrap() as u32, v);
        }
        assert_eq!(PlanStatus::from_wire(4), None);
        for v in 0..5 {
            assert_eq!(PlannerState::from_wire(v).unwrap() as u32, v);
        }
        assert_eq!(PlannerState::from_wire(5), None);
        for v in 0..6 {
            assert_eq!(ProcessKind::from_wire(v).unwrap() as u32, v);
        }
        assert_eq!(ProcessKind::from_wire(6), None);
        for v in 0..14 {
            assert_eq!(StatusEvent::from_wire(v).unwrap() as u32, v);
        }
        assert_eq!(StatusEvent::from_wire(14), None);
        for v in 0..4 {
            assert_eq!(RecoveryKind::from_wire(v).unwrap() as u32, v);
        }
        assert_eq!(RecoveryKind::from_wire(4), None);
    }
}
