//! Where the robot is on the map: the localizer's estimate, its particles, and an initial pose
//! given by hand (REP-105: map -> odom -> base_link).

use super::Pose2D;
use iceoryx2::prelude::ZeroCopySend;

/// The state of a localization, the `state` field of [`PoseEstimate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum LocalizationState {
    /// The filter has not yet taken a scan, or is spread over several places (global
    /// localization, an ambiguous map): the estimate is not to be trusted yet.
    Initializing = 0,
    /// The estimate is confident.
    Tracking = 1,
    /// The estimate was confident and no longer is (its covariance grew past its bound, or
    /// the scans stopped fitting the map): the robot must not drive on it.
    Lost = 2,
}

impl LocalizationState {
    /// The state from its wire value, `None` when out of range.
    pub fn from_wire(value: u32) -> Option<Self> {
        Some(match value {
            0 => Self::Initializing,
            1 => Self::Tracking,
            2 => Self::Lost,
            _ => return None,
        })
    }

    /// A lowercase name for logs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Initializing => "initializing",
            Self::Tracking => "tracking",
            Self::Lost => "lost",
        }
    }
}

/// The `localization` topic: the robot's pose on the map and the map -> odom transform that
/// gives it, from the localizer (or from a base that localizes itself).
///
/// A consumer corrects every odometry pose with the newest transform
/// (`pose_in_map = map_to_odom * odom_pose`), so the control loop never waits for it.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v10::PoseEstimate")]
pub struct PoseEstimate {
    /// Increments with every estimate from one sender.
    pub seq: u64,
    /// Taken immediately before sending [ns, monotonic].
    pub stamp_ns: u64,
    /// The [`super::Odometry::seq`] (and scan) the estimate is based on.
    pub odom_seq: u64,
    /// That odometry's simulated (or robot) time [ns].
    pub sim_time_ns: u64,
    /// How long the update took to compute [ns] (0 for a source that does not say).
    pub update_ns: u64,
    /// The odom frame's pose in the map frame.
    pub map_to_odom: Pose2D,
    /// The robot's pose in the map frame when the odometry was at `odom_seq`.
    pub pose: Pose2D,
    /// Covariance of (x \[m\], y \[m\], yaw \[rad\]), row-major.
    pub covariance: [f64; 9],
    /// How many particles the estimate comes from (0 for a source that has none).
    pub particles: u32,
    /// A [`LocalizationState`].
    pub state: u32,
    /// 1 when the filter updated on this scan; 0 when the message only acknowledges the tick
    /// with the estimate unchanged (in lockstep the localizer answers every tick, and the base
    /// waits for the answer as for the command).
    pub updated: u32,
    /// Zero; keeps the layout explicit.
    pub _reserved: u32,
}

impl PoseEstimate {
    /// The state, `None` when the wire value is unknown.
    pub fn localization_state(&self) -> Option<LocalizationState> {
        LocalizationState::from_wire(self.state)
    }
}

/// The `initial_pose` topic: where the robot is, given by hand or by a tool (RViz's
/// "2D Pose Estimate"); the localizer starts over around it.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v10::InitialPose")]
pub struct InitialPose {
    /// Increments with every pose from one sender.
    pub seq: u64,
    /// When it was sent [ns, monotonic].
    pub stamp_ns: u64,
    /// The pose in the map frame.
    pub pose: Pose2D,
    /// Covariance of (x \[m\], y \[m\], yaw \[rad\]), row-major; its diagonal is the spread
    /// the particles are drawn with.
    pub covariance: [f64; 9],
}

/// Header of the `particles` topic; the particles' poses in the map frame follow as a slice of
/// `count` [`Pose2D`], equally weighted (published after resampling).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v10::ParticlesHeader")]
pub struct ParticlesHeader {
    /// The [`PoseEstimate::seq`] these particles belong to.
    pub seq: u64,
    /// Taken immediately before sending [ns, monotonic].
    pub stamp_ns: u64,
    /// Number of particles, equal to the slice length.
    pub count: u32,
    /// Zero; keeps the layout explicit.
    pub _reserved: u32,
}

super::layout!(PoseEstimate, size = 176, odom_seq @ 16, sim_time_ns @ 24, update_ns @ 32,
    map_to_odom @ 40, pose @ 64, covariance @ 88, particles @ 160, state @ 164, updated @ 168);
super::layout!(InitialPose, size = 112, pose @ 16, covariance @ 40);
super::layout!(ParticlesHeader, size = 24, count @ 16);
