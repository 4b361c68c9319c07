//! The robot's own map -> odom (`map_to_odom = "tf"`): the transforms its localization (AMCL,
//! slam_toolbox) publishes on `/tf`, kept by stamp and looked up at each odometry message's
//! stamp as tf2 does: interpolated between the two around it, never extrapolated beyond the
//! newest by more than a timeout.

use crate::convert::wrap;
use shared_types::messages::Pose2D;
use std::collections::VecDeque;

/// How much of the past is kept \[ns\] (tf2's default cache, 10 s).
pub const KEPT_NS: i64 = 10_000_000_000;

/// Why there is no transform for a stamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gap {
    /// No transform has come yet.
    Missing,
    /// The newest is older than the stamp by more than the timeout (`age_s` \[s\]).
    Stale {
        /// How much older \[s\].
        age_s: f64,
    },
}

/// The recent map -> odom transforms, oldest first.
#[derive(Debug, Clone, Default)]
pub struct TransformBuffer {
    recent: VecDeque<(i64, Pose2D)>,
}

impl TransformBuffer {
    /// Keeps `transform`, stamped `stamp_ns` (the robot's clock); one of the same stamp is
    /// replaced, and what is older than [`KEPT_NS`] before the newest is dropped.
    pub fn insert(&mut self, stamp_ns: i64, transform: Pose2D) {
        let at = self.recent.partition_point(|&(s, _)| s < stamp_ns);
        match self.recent.get_mut(at) {
            Some(entry) if entry.0 == stamp_ns => entry.1 = transform,
            _ => self.recent.insert(at, (stamp_ns, transform)),
        }
        let newest = self.recent.back().map_or(stamp_ns, |&(s, _)| s);
        while self
            .recent
            .front()
            .is_some_and(|&(s, _)| s < newest - KEPT_NS)
        {
            self.recent.pop_front();
        }
    }

    /// The stamp of the newest transform.
    pub fn newest_stamp(&self) -> Option<i64> {
        self.recent.back().map(|&(s, _)| s)
    }

    /// map -> odom at `stamp_ns`: interpolated between the transforms around it (the yaw
    /// the short way round); the newest when the stamp is after it by at most `timeout_ns`
    /// (a transform is published after the scan it comes from); the oldest before it.
    pub fn at(&self, stamp_ns: i64, timeout_ns: i64) -> Result<Pose2D, Gap> {
        let (&(newest_ns, newest), &(oldest_ns, oldest)) =
            match (self.recent.back(), self.recent.front()) {
                (Some(n), Some(o)) => (n, o),
                _ => return Err(Gap::Missing),
            };
        if stamp_ns >= newest_ns {
            let age_ns = stamp_ns - newest_ns;
            return if age_ns <= timeout_ns {
                Ok(newest)
            } else {
                Err(Gap::Stale {
                    age_s: age_ns as f64 * 1e-9,
                })
            };
        }
        if stamp_ns <= oldest_ns {
            return Ok(oldest);
        }
        let after = self.recent.partition_point(|&(s, _)| s <= stamp_ns);
        let ((s0, a), (s1, b)) = (self.recent[after - 1], self.recent[after]);
        let f = (stamp_ns - s0) as f64 / (s1 - s0) as f64;
        Ok(Pose2D::new(
            a.x + f * (b.x - a.x),
            a.y + f * (b.y - a.y),
            wrap(a.yaw + f * wrap(b.yaw - a.yaw)),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const S: i64 = 1_000_000_000;

    #[test]
    fn a_stamp_between_two_transforms_is_interpolated_the_short_way_round() {
        let mut b = TransformBuffer::default();
        // inserted out of order: kept by stamp
        b.insert(2 * S, Pose2D::new(2.0, 4.0, -PI + 0.1));
        b.insert(S, Pose2D::new(1.0, 2.0, PI - 0.1));
        let t = b.at(S + S / 4, S).unwrap();
        assert!(
            (t.x - 1.25).abs() < 1e-12 && (t.y - 2.5).abs() < 1e-12,
            "{t:?}"
        );
        // a quarter of 0.2 rad across +-pi, not of 2 pi - 0.2 the long way
        assert!((t.yaw - (PI - 0.05)).abs() < 1e-12, "{t:?}");
        let halfway = b.at(S + S / 2, S).unwrap();
        assert!((halfway.yaw.abs() - PI).abs() < 1e-12, "{halfway:?}");
    }

    #[test]
    fn after_the_newest_it_holds_until_the_timeout_then_is_stale() {
        let mut b = TransformBuffer::default();
        assert_eq!(b.at(S, S), Err(Gap::Missing));
        b.insert(S, Pose2D::new(1.0, 0.0, 0.0));
        b.insert(2 * S, Pose2D::new(2.0, 0.0, 0.0));
        assert_eq!(b.at(3 * S, S), Ok(Pose2D::new(2.0, 0.0, 0.0)));
        match b.at(3 * S + S / 2, S) {
            Err(Gap::Stale { age_s }) => assert!((age_s - 1.5).abs() < 1e-9),
            other => panic!("{other:?}"),
        }
        // before the oldest: the oldest
        assert_eq!(b.at(0, S), Ok(Pose2D::new(1.0, 0.0, 0.0)));
        // the same stamp again replaces it
        b.insert(2 * S, Pose2D::new(5.0, 0.0, 0.0));
        assert_eq!(b.at(2 * S, S), Ok(Pose2D::new(5.0, 0.0, 0.0)));
        assert_eq!(b.newest_stamp(), Some(2 * S));
    }

    #[test]
    fn only_the_last_ten_seconds_are_kept() {
        let mut b = TransformBuffer::default();
        for k in 0..=200 {
            b.insert(k * S / 10, Pose2D::new(k as f64, 0.0, 0.0));
        }
        assert_eq!(b.recent.len(), 101);
        // older than what is kept: the oldest kept
        assert_eq!(b.at(0, S).unwrap().x, 100.0);
    }
}
