//! Plane geometry every part of the stack uses alike: angle arithmetic, and where a laser
//! scan's beams go (REP-103 angles, REP-117 readings).

use crate::messages::{Pose2D, ScanHeader};

/// `a - b` wrapped to (-pi, pi] \[rad\].
#[inline]
pub fn angle_diff(a: f64, b: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut d = a - b;
    if d > -PI && d <= PI {
        return d; // as `%` would leave it (it is exact), without its cost
    }
    d %= TAU;
    if d > PI {
        d -= TAU;
    } else if d <= -PI {
        d += TAU;
    }
    d
}

/// `a` then `b`: the pose `b`, given in the frame whose pose is `a`, in `a`'s parent frame
/// (REP-105's `map -> odom` composed with an odometry pose is that pose on the map).
pub fn compose(a: Pose2D, b: Pose2D) -> Pose2D {
    let (s, c) = a.yaw.sin_cos();
    Pose2D::new(
        a.x + c * b.x - s * b.y,
        a.y + s * b.x + c * b.y,
        angle_diff(a.yaw + b.yaw, 0.0),
    )
}

/// The inverse transform of `a`: `compose(a, invert(a))` is the identity.
pub fn invert(a: Pose2D) -> Pose2D {
    let (s, c) = a.yaw.sin_cos();
    Pose2D::new(
        -c * a.x - s * a.y,
        s * a.x - c * a.y,
        angle_diff(-a.yaw, 0.0),
    )
}

/// A translation below this has no direction of travel \[m\].
const STILL_M: f64 = 1e-9;

/// A motion from `before` to `after` as the odometry motion model sees it (Probabilistic
/// Robotics, 5.4): a turn toward the direction of travel, a straight translation (negative
/// when driving backwards), a turn to the final heading: (rot1 \[rad\], trans \[m\], rot2 \[rad\]).
pub fn odometry_motion(before: Pose2D, after: Pose2D) -> (f64, f64, f64) {
    let (dx, dy) = (after.x - before.x, after.y - before.y);
    let mut trans = dx.hypot(dy);
    let mut rot1 = if trans < STILL_M {
        0.0
    } else {
        angle_diff(dy.atan2(dx), before.yaw)
    };
    // backing up: the direction of travel is behind the robot
    if rot1.abs() > std::f64::consts::FRAC_PI_2 {
        trans = -trans;
        rot1 = angle_diff(rot1, std::f64::consts::PI);
    }
    let rot2 = angle_diff(after.yaw - before.yaw, rot1);
    (rot1, trans, rot2)
}

/// Where a scan's beams go: the laser's pose in the map frame when the scan was taken (the
/// laser at the robot's centre), the first beam's angle and the angle between beams in the
/// laser frame, and the range of valid readings.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ScanGeometry {
    /// The laser's pose in the map frame.
    pub pose: Pose2D,
    /// Angle of beam 0 in the laser frame \[rad\].
    pub angle_min: f64,
    /// Angle from one beam to the next \[rad\].
    pub angle_increment: f64,
    /// Readings below this are invalid \[m\].
    pub range_min: f64,
    /// Readings at or beyond this are not returns \[m\].
    pub range_max: f64,
}

impl ScanGeometry {
    /// The geometry a `scan` message's header gives.
    pub fn from_header(h: &ScanHeader) -> Self {
        ScanGeometry {
            pose: h.pose,
            angle_min: h.angle_min as f64,
            angle_increment: h.angle_increment as f64,
            range_min: h.range_min as f64,
            range_max: h.range_max as f64,
        }
    }

    /// The direction of beam `i` in the map frame \[rad\].
    #[inline]
    pub fn beam_angle(&self, i: usize) -> f64 {
        self.pose.yaw + self.angle_min + i as f64 * self.angle_increment
    }

    /// True when `range` is a return: finite and within `[range_min, range_max)`. NaN, +inf
    /// (nothing hit) and readings out of range are not (REP-117).
    #[inline]
    pub fn is_return(&self, range: f64) -> bool {
        range.is_finite() && range >= self.range_min && range < self.range_max
    }

    /// The point beam `i` hit at `range`, in the map frame \[m\].
    #[inline]
    pub fn point(&self, i: usize, range: f64) -> (f64, f64) {
        let (s, c) = self.beam_angle(i).sin_cos();
        (self.pose.x + range * c, self.pose.y + range * s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_transform_composed_with_its_inverse_is_the_identity() {
        let a = Pose2D::new(1.5, -2.0, 2.9);
        let b = Pose2D::new(-0.3, 0.7, -1.2);
        let id = compose(a, invert(a));
        assert!(id.x.abs() < 1e-12 && id.y.abs() < 1e-12 && id.yaw.abs() < 1e-12);
        let back = compose(invert(a), compose(a, b));
        assert!((back.x - b.x).abs() < 1e-12 && (back.y - b.y).abs() < 1e-12);
        assert!(angle_diff(back.yaw, b.yaw).abs() < 1e-12);
    }

    #[test]
    fn a_motion_is_decomposed_and_backing_up_is_a_negative_translation() {
        let before = Pose2D::new(0.0, 0.0, 0.0);
        let (r1, t, r2) = odometry_motion(before, Pose2D::new(1.0, 1.0, 1.0));
        assert!((r1 - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!((t - 2f64.sqrt()).abs() < 1e-12);
        assert!((r1 + r2 - 1.0).abs() < 1e-12);
        let (r1, t, r2) = odometry_motion(before, Pose2D::new(-0.5, 0.0, 0.0));
        assert_eq!((r1, t, r2), (0.0, -0.5, 0.0));
    }

    #[test]
    fn angle_diff_wraps_into_minus_pi_to_pi() {
        use std::f64::consts::{PI, TAU};
        assert!((angle_diff(3.0, -3.0) - (6.0 - TAU)).abs() < 1e-12);
        assert_eq!(angle_diff(0.5, 0.25), 0.25);
        assert_eq!(angle_diff(PI, 0.0), PI);
        assert_eq!(angle_diff(-PI, 0.0), PI);
        assert!((angle_diff(10.0 * TAU + 0.1, 0.0) - 0.1).abs() < 1e-9);
    }

    #[test]
    fn beams_point_from_the_laser_pose_and_only_valid_readings_are_returns() {
        let g = ScanGeometry {
            pose: Pose2D::new(1.0, 2.0, std::f64::consts::FRAC_PI_2),
            angle_min: 0.0,
            angle_increment: std::f64::consts::FRAC_PI_2,
            range_min: 0.1,
            range_max: 10.0,
        };
        let (x, y) = g.point(1, 2.0);
        assert!((x + 1.0).abs() < 1e-12 && (y - 2.0).abs() < 1e-12);
        assert!(g.is_return(0.1) && g.is_return(9.99));
        for r in [f64::NAN, f64::INFINITY, 0.05, 10.0, 12.0] {
            assert!(!g.is_return(r), "{r}");
        }
    }
}
