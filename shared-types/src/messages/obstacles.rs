//! The `obstacles` topic (what the laser sees that the map does not explain) and the
//! `trajectories` topic (the local planner's rollouts of one cycle).

use super::Pose2D;
use iceoryx2::prelude::ZeroCopySend;

/// Header of the `trajectories` topic; the local planner's rollouts of one cycle follow as a
/// [`Rollout`] slice of `count` entries.
///
/// Each rollout is the velocity pair held for `predict_time` from `pose` (eq. 4, in steps of
/// `sim_step`), so a viewer redraws it exactly.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v10::TrajectoriesHeader")]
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
#[type_name("zeronav::v10::Rollout")]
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
#[type_name("zeronav::v10::ObstaclesHeader")]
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
#[type_name("zeronav::v10::TrackedObstacle")]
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

super::layout!(TrajectoriesHeader, size = 64);
super::layout!(Rollout, size = 32);
super::layout!(ObstaclesHeader, size = 32);
super::layout!(TrackedObstacle, size = 48);
