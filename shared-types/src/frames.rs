//! The map frame from the odometry frame (REP-105: map -> odom -> base_link).
//!
//! A base reports its pose in its own odometry frame, which drifts from the map. The localizer
//! (or a base that localizes itself) publishes the map -> odom transform on `localization`;
//! every consumer keeps the newest in a [`MapFrame`] and corrects each odometry pose with it
//! as it arrives, so the control loop never waits for the localizer. Without any estimate the
//! odometry frame is the map frame, and poses pass through unchanged.

use crate::geometry::compose;
use crate::messages::{LocalizationState, Odometry, Pose2D, PoseEstimate, ScanHeader};
use std::collections::VecDeque;

/// A correction that moves the robot's pose on the map by more than this is worth a line in
/// the log \[m\]: the estimate jumped (a relocalization, a kidnapping, a new initial pose).
pub const LARGE_CORRECTION_M: f64 = 0.5;

/// The newest map -> odom transform and the estimate it came with.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MapFrame {
    estimate: Option<PoseEstimate>,
}

/// What taking an estimate changed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correction {
    /// How far the robot's pose on the map moved, at the odometry pose it was taken at \[m\].
    pub jump_m: f64,
    /// The state before, `None` when this is the first estimate.
    pub was: Option<LocalizationState>,
    /// The state now.
    pub now: LocalizationState,
}

impl MapFrame {
    /// The identity: the odometry is the map until an estimate comes.
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes a newer estimate (a validated message); `odom` is the newest odometry pose, at
    /// which the jump is measured. An estimate with an unknown state is taken as lost.
    pub fn take(&mut self, estimate: &PoseEstimate, odom: Pose2D) -> Correction {
        let before = self.to_map(odom);
        let was = self.state();
        self.estimate = Some(*estimate);
        let after = self.to_map(odom);
        Correction {
            jump_m: (after.x - before.x).hypot(after.y - before.y),
            was,
            now: self.state().unwrap_or(LocalizationState::Lost),
        }
    }

    /// The odometry pose `pose` on the map.
    pub fn to_map(&self, pose: Pose2D) -> Pose2D {
        match &self.estimate {
            Some(e) => compose(e.map_to_odom, pose),
            None => pose,
        }
    }

    /// An odometry message with its pose on the map (the twist is in the body frame and
    /// stays).
    pub fn odometry(&self, odom: &Odometry) -> Odometry {
        Odometry {
            pose: self.to_map(odom.pose),
            ..*odom
        }
    }

    /// A scan's header with the pose it was taken at on the map.
    pub fn scan(&self, header: &ScanHeader) -> ScanHeader {
        ScanHeader {
            pose: self.to_map(header.pose),
            ..*header
        }
    }

    /// The state of the newest estimate; `None` before the first (the odometry is the map).
    pub fn state(&self) -> Option<LocalizationState> {
        self.estimate
            .map(|e| LocalizationState::from_wire(e.state).unwrap_or(LocalizationState::Lost))
    }

    /// True when the robot may drive on its pose: no localization at all, or one that is not
    /// lost.
    pub fn may_drive(&self) -> bool {
        self.state() != Some(LocalizationState::Lost)
    }

    /// The newest estimate.
    pub fn estimate(&self) -> Option<&PoseEstimate> {
        self.estimate.as_ref()
    }
}

/// The recent estimates, by the tick each was based on: for a scan handled some ticks after
/// it was taken (the global planner's obstacle layer), the transform of its own tick. The
/// odometry's own noise moves map -> odom from tick to tick; the newest transform applied to
/// an older scan would put its far returns beside the walls that made them.
#[derive(Debug, Clone, Default)]
pub struct FrameHistory {
    recent: VecDeque<PoseEstimate>,
}

impl FrameHistory {
    /// How many estimates are kept.
    pub const KEPT: usize = 64;

    /// Nothing known: every tick's frame is the identity.
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes a newer estimate (a validated message).
    pub fn push(&mut self, estimate: &PoseEstimate) {
        if self.recent.len() == Self::KEPT {
            self.recent.pop_front();
        }
        self.recent.push_back(*estimate);
    }

    /// The newest estimate based on a tick before `seq`: what a consumer of the odometry of
    /// tick `seq` applies. The estimate of tick `seq` itself races with that odometry's
    /// consumers (the localizer answers the tick while they do), so it waits for the next
    /// tick: that makes the correction each tick gets the same in every lockstep run.
    pub fn before(&self, seq: u64) -> Option<&PoseEstimate> {
        self.recent.iter().rev().find(|e| e.odom_seq < seq)
    }

    /// The map frame for the odometry of tick `seq`: the newest estimate based on that tick
    /// or an earlier one; the newest of all when none is that old (a base that restarted
    /// counts from 0 again); the identity before any.
    pub fn at(&self, seq: u64) -> MapFrame {
        let chosen = self
            .recent
            .iter()
            .rev()
            .find(|e| e.odom_seq <= seq)
            .or(self.recent.back());
        MapFrame {
            estimate: chosen.copied(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn estimate(map_to_odom: Pose2D, state: LocalizationState) -> PoseEstimate {
        PoseEstimate {
            map_to_odom,
            state: state as u32,
            ..PoseEstimate::default()
        }
    }

    #[test]
    fn without_an_estimate_poses_pass_unchanged_even_unnormalised() {
        let f = MapFrame::new();
        let p = Pose2D::new(1.0, 2.0, 7.0);
        assert_eq!(f.to_map(p), p);
        assert!(f.may_drive());
        assert_eq!(f.state(), None);
    }

    #[test]
    fn a_correction_moves_later_odometry_and_says_how_far() {
        let mut f = MapFrame::new();
        let odom = Pose2D::new(2.0, 0.0, 0.0);
        // the odom frame sits 1 m up and turned a quarter left on the map
        let c = f.take(
            &estimate(
                Pose2D::new(0.0, 1.0, std::f64::consts::FRAC_PI_2),
                LocalizationState::Tracking,
            ),
            odom,
        );
        let on_map = f.to_map(odom);
        assert!(on_map.x.abs() < 1e-12 && (on_map.y - 3.0).abs() < 1e-12);
        assert!((on_map.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((c.jump_m - 2.0f64.hypot(3.0)).abs() < 1e-12);
        assert_eq!((c.was, c.now), (None, LocalizationState::Tracking));
        let scan = f.scan(&ScanHeader {
            pose: odom,
            count: 3,
            ..ScanHeader::default()
        });
        assert_eq!((scan.pose, scan.count), (on_map, 3));
    }

    #[test]
    fn a_scan_is_put_on_the_map_by_the_estimate_of_its_own_tick() {
        let mut h = FrameHistory::new();
        assert_eq!(h.at(5).to_map(Pose2D::new(1.0, 0.0, 0.0)).x, 1.0);
        for seq in [10, 11, 12] {
            h.push(&PoseEstimate {
                odom_seq: seq,
                map_to_odom: Pose2D::new(seq as f64, 0.0, 0.0),
                state: LocalizationState::Tracking as u32,
                ..PoseEstimate::default()
            });
        }
        let x = |seq| h.at(seq).to_map(Pose2D::default()).x;
        assert_eq!((x(11), x(12), x(40)), (11.0, 12.0, 12.0));
        // older than all kept (or a restarted count): the newest
        assert_eq!(x(3), 12.0);
        // for a consumer of tick 12's odometry, tick 12's own estimate is not yet due
        assert_eq!(h.before(12).map(|e| e.odom_seq), Some(11));
        assert_eq!(h.before(10), None);
    }

    #[test]
    fn a_lost_estimate_stops_the_robot_and_an_unknown_state_counts_as_lost() {
        let mut f = MapFrame::new();
        f.take(
            &estimate(Pose2D::default(), LocalizationState::Lost),
            Pose2D::default(),
        );
        assert!(!f.may_drive());
        let mut odd = estimate(Pose2D::default(), LocalizationState::Tracking);
        odd.state = 9;
        let c = f.take(&odd, Pose2D::default());
        assert_eq!(c.now, LocalizationState::Lost);
        assert!(!f.may_drive());
    }
}
