//! The `truth` topic: a simulated base's ground truth.

use super::{Pose2D, Twist2D};
use iceoryx2::prelude::ZeroCopySend;

/// Most moving obstacles whose positions [`SimTruth`] carries.
pub const TRUTH_OBSTACLES: usize = 8;

/// Percentiles of one latency distribution \[ns\].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v8::LatencySummary")]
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
#[type_name("zeronav::v8::SimTruth")]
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
}

super::layout!(LatencySummary, size = 48);
super::layout!(SimTruth, size = 536, planner_state @ 524, run_digest @ 528);
