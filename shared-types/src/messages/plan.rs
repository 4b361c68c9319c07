//! The header of the `plan` and `raw_plan` topics.

use iceoryx2::prelude::ZeroCopySend;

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
#[type_name("zeronav::v10::PlanHeader")]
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

super::layout!(PlanHeader, size = 56);

/// The `planned_tick` topic, lockstep only: the global planner has taken in everything the
/// tick `odom_seq` brought (its odometry and estimate, the local planner's events and tracked
/// obstacles of that tick), and the plan it made from them, if any, is out. A lockstep base
/// does not publish the next tick before it, so every plan reaches the local planner at a tick
/// the launch file and its seeds decide, not the machine's load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v10::PlannedTick")]
pub struct PlannedTick {
    /// The tick (odometry seq) taken in.
    pub odom_seq: u64,
    /// When it was published [ns, monotonic].
    pub stamp_ns: u64,
    /// The `seq` of the newest plan published (0: none yet).
    pub plan_seq: u64,
}

super::layout!(PlannedTick, size = 24);
