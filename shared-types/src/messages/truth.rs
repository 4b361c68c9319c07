//! The `truth` topic: a simulated base's ground truth.

use super::{Pose2D, Twist2D};
use iceoryx2::prelude::ZeroCopySend;

/// Most moving obstacles whose positions [`SimTruth`] carries.
pub const TRUTH_OBSTACLES: usize = 8;

/// Percentiles of one latency distribution \[ns\].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v10::LatencySummary")]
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
#[type_name("zeronav::v10::SimTruth")]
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
    /// The [`super::PlannerState`] of the command answering this tick's odometry, as `u32`
    /// (`u32::MAX`: none answered it): the tick at which the local planner said "reached".
    pub planner_state: u32,
    /// A digest of the run so far ([`crate::digest`]): every tick's odometry, the command
    /// applied and the global planner's plan. Two lockstep runs of one launch file give the
    /// same; under the realtime clock it is a record, not a promise (0: not computed).
    pub run_digest: u64,
    /// What the first collision was with, a [`CollisionWith`] as `u32` (0: none yet).
    pub collision_with: u32,
    /// What the robot was doing then, a [`CollisionBlame`] as `u32` (0: no collision yet).
    pub collision_blame: u32,
    /// The robot's speed toward what it hit at the first collision (negative: away from it)
    /// \[m/s\].
    pub collision_robot_speed: f64,
    /// The speed of what it hit then (0 for the map and parked obstacles) \[m/s\].
    pub collision_obstacle_speed: f64,
}

/// What a collision was with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum CollisionWith {
    /// No collision.
    None = 0,
    /// The map (a wall).
    Map = 1,
    /// An obstacle the map does not have that stands still.
    ParkedObstacle = 2,
    /// An obstacle that moves.
    MovingObstacle = 3,
}

impl CollisionWith {
    /// From its wire value, `None` when out of range.
    pub fn from_wire(value: u32) -> Option<Self> {
        Some(match value {
            0 => Self::None,
            1 => Self::Map,
            2 => Self::ParkedObstacle,
            3 => Self::MovingObstacle,
            _ => return None,
        })
    }

    /// A lowercase name for logs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Map => "map",
            Self::ParkedObstacle => "parked_obstacle",
            Self::MovingObstacle => "moving_obstacle",
        }
    }
}

/// What the robot was doing when it collided: the blame a report gives it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum CollisionBlame {
    /// No collision.
    None = 0,
    /// Moving toward what it hit.
    MovingToward = 1,
    /// Standing (slower than [`STANDING_SPEED`] toward or away from it, and not turning).
    Standing = 2,
    /// Moving away from what it hit (it was run into from behind or aside).
    MovingAway = 3,
}

/// Slower than this along the line to what it hit, the robot counts as standing \[m/s\].
pub const STANDING_SPEED: f64 = 0.05;

impl CollisionBlame {
    /// From its wire value, `None` when out of range.
    pub fn from_wire(value: u32) -> Option<Self> {
        Some(match value {
            0 => Self::None,
            1 => Self::MovingToward,
            2 => Self::Standing,
            3 => Self::MovingAway,
            _ => return None,
        })
    }

    /// The blame of a robot moving at `speed_toward` \[m/s\] toward what it hit.
    pub fn of(speed_toward: f64) -> Self {
        if speed_toward >= STANDING_SPEED {
            Self::MovingToward
        } else if speed_toward <= -STANDING_SPEED {
            Self::MovingAway
        } else {
            Self::Standing
        }
    }

    /// A lowercase name for logs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::MovingToward => "moving_toward",
            Self::Standing => "standing",
            Self::MovingAway => "moving_away",
        }
    }
}

super::layout!(LatencySummary, size = 48);
super::layout!(
    SimTruth,
    size = 560,
    planner_state @ 524,
    run_digest @ 528,
    collision_with @ 536,
    collision_blame @ 540,
    collision_robot_speed @ 544,
    collision_obstacle_speed @ 552
);
