//! The control loop's payloads: the goal, the base's odometry and scan, the local planner's
//! command and the base's receipt of it.

use super::{Pose2D, Twist2D};
use iceoryx2::prelude::ZeroCopySend;

/// The `goal` topic: where the robot should go.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v10::Goal")]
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
#[type_name("zeronav::v10::Odometry")]
pub struct Odometry {
    /// Tick number; the local planner echoes it in [`CmdVel::odom_seq`].
    pub seq: u64,
    /// Taken immediately before sending [ns, monotonic]; echoed in [`CmdVel::odom_stamp_ns`].
    pub stamp_ns: u64,
    /// Simulated (or robot) time of this tick [ns since the base started its run].
    pub sim_time_ns: u64,
    /// Pose in the base's odometry frame (`odom`, REP-105); the stack puts it on the map
    /// with the newest `localization` ([`crate::frames::MapFrame`]).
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
#[type_name("zeronav::v10::ScanHeader")]
pub struct ScanHeader {
    /// Tick number: the same as the odometry taken at the same tick.
    pub seq: u64,
    /// Taken immediately before sending [ns, monotonic].
    pub stamp_ns: u64,
    /// The robot's pose when the scan was taken, in the odometry frame (as the odometry of
    /// the same tick).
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
    /// The localization is lost: turning in place to relocalize, then standing still.
    Lost = 5,
    /// Out of the way of a moving obstacle that would reach the robot where it stood: going
    /// to a place its swept region leaves free, then waiting there until it has passed.
    Yielding = 6,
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
            5 => Self::Lost,
            6 => Self::Yielding,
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
            Self::Lost => "lost",
            Self::Yielding => "yielding",
        }
    }
}

/// The DWA weights a command was chosen with (eq. 5 and 6), published so they can be plotted.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v10::DwaWeights")]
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
#[type_name("zeronav::v10::CmdVel")]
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
#[type_name("zeronav::v10::CmdReceipt")]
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

super::layout!(Goal, size = 48);
super::layout!(Odometry, size = 72, seq @ 0, stamp_ns @ 8, sim_time_ns @ 16, pose @ 24, twist @ 48);
super::layout!(
    ScanHeader,
    size = 64,
    pose @ 16,
    angle_min @ 40,
    range_max @ 52,
    count @ 56,
);
super::layout!(DwaWeights, size = 16);
super::layout!(
    CmdVel,
    size = 88,
    twist @ 0,
    odom_seq @ 24,
    send_stamp_ns @ 48,
    weights @ 56,
    state @ 72,
    sub_target @ 76,
    plan_seq @ 80,
);
super::layout!(
    CmdReceipt,
    size = 40,
    odom_seq @ 0,
    odom_stamp_ns @ 8,
    receive_stamp_ns @ 16,
    send_stamp_ns @ 24,
    base_receive_stamp_ns @ 32,
);
