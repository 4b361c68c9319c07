//! The dynamic window (Sec. III b) and the motion model (eq. 4): which velocities a cycle may
//! command, and where each takes the robot.

use crate::config::LocalPlannerConfig;
use shared_types::messages::{Pose2D, Twist2D};

/// eq. 4: one step of the motion model, `twist` (body frame) held for `dt` seconds from
/// `pose`.
#[inline]
pub fn motion_step(pose: Pose2D, twist: Twist2D, dt: f64) -> Pose2D {
    let (s, c) = pose.yaw.sin_cos();
    Pose2D {
        x: pose.x + (twist.v_x * c - twist.v_y * s) * dt,
        y: pose.y + (twist.v_x * s + twist.v_y * c) * dt,
        yaw: pose.yaw + twist.w * dt,
    }
}

/// The dynamic window V = V1 ∩ V2 (Sec. III b): the speeds the limits allow that the
/// accelerations reach within one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityWindow {
    /// Slowest forward speed [m/s].
    pub v_min: f64,
    /// Fastest forward speed [m/s].
    pub v_max: f64,
    /// Lowest yaw rate [rad/s].
    pub w_min: f64,
    /// Highest yaw rate [rad/s].
    pub w_max: f64,
}

impl VelocityWindow {
    /// The window around the current speed `v` and yaw rate `w`. A measured speed beyond the
    /// limits is taken at the limit: a wheel odometry that reads 2 % fast reports a robot at
    /// full speed above it, and a window around that reading would hold the robot at full
    /// speed (it could not brake in one period from where it is not).
    pub fn new(c: &LocalPlannerConfig, v: f64, w: f64) -> Self {
        let v = v.clamp(c.min_v, c.max_v);
        let w = w.clamp(-c.max_w, c.max_w);
        let t = c.control_period;
        let v_lo = (v - c.acc_v * t).max(c.min_v);
        let v_hi = (v + c.acc_v * t).min(c.max_v);
        let w_lo = (w - c.acc_w * t).max(-c.max_w);
        let w_hi = (w + c.acc_w * t).min(c.max_w);
        VelocityWindow {
            v_min: v_lo.min(v_hi),
            v_max: v_hi.max(v_lo),
            w_min: w_lo.min(w_hi),
            w_max: w_hi.max(w_lo),
        }
    }

    /// The window with forward speeds above `v_cap` left out, as far as the deceleration
    /// allows (a robot faster than the cap keeps its slowest reachable speed).
    pub fn capped(self, v_cap: f64) -> Self {
        VelocityWindow {
            v_max: self.v_max.min(v_cap.max(self.v_min)),
            ..self
        }
    }

    /// The forward speeds sampled at `resolution` (Table IV), both edges included.
    pub fn v_samples(&self, resolution: f64) -> impl Iterator<Item = f64> {
        window_samples(self.v_min, self.v_max, resolution)
    }

    /// The yaw rates sampled at `resolution` (Table IV), both edges included.
    pub fn w_samples(&self, resolution: f64) -> impl Iterator<Item = f64> {
        window_samples(self.w_min, self.w_max, resolution)
    }
}

/// The fastest forward speed from which a robot at `pose`, turning at `max_w`, can still pass
/// within `tolerance` of `target` [m/s]: the circle tangent to its heading through the target
/// has radius (d / 2) / sin(bearing), and a turn of radius v / max_w must fit inside it. A
/// target to the side or behind needs the tightest circle, radius d / 2. Without this a robot
/// coming fast past a sub-target circles it at its turning radius for ever (a DWA with a
/// large speed weight does not slow down by itself); Nav2's Regulated Pure Pursuit slows on
/// curvature for the same reason.
pub fn turning_reach_speed(pose: Pose2D, target: (f64, f64), tolerance: f64, max_w: f64) -> f64 {
    let (dx, dy) = (target.0 - pose.x, target.1 - pose.y);
    let d = dx.hypot(dy) + tolerance;
    let bearing = shared_types::geometry::angle_diff(dy.atan2(dx), pose.yaw).abs();
    let sin = bearing.min(std::f64::consts::FRAC_PI_2).sin();
    if sin <= 0.0 {
        return f64::INFINITY;
    }
    max_w * d / (2.0 * sin)
}

/// The samples of one axis of the dynamic window: `lo`, `lo + res`, ..., and the window's
/// edge `hi` itself (unless the grid already ends there), so the extremes are always tried.
pub fn window_samples(lo: f64, hi: f64, res: f64) -> impl Iterator<Item = f64> {
    let n = ((hi - lo) / res + 1e-9).floor() as usize + 1;
    let last = lo + (n - 1) as f64 * res;
    let edge = (hi - last > 1e-9).then_some(hi);
    (0..n).map(move |i| lo + i as f64 * res).chain(edge)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn the_turning_reach_speed_lets_the_robot_turn_onto_the_target() {
        let w = 20f64.to_radians();
        let at = Pose2D::new(0.0, 0.0, 0.0);
        // straight ahead: no limit
        assert_eq!(turning_reach_speed(at, (3.0, 0.0), 0.25, w), f64::INFINITY);
        // 2 m to the left: a circle of 1 m radius (plus the tolerance's half)
        let v = turning_reach_speed(at, (0.0, 2.0), 0.0, w);
        assert!((v - w * 1.0).abs() < 1e-12, "{v}");
        // at that speed the robot's own circle (radius v / w) passes through the target
        let r = v / w;
        assert!(((0.0f64 - 0.0).hypot(2.0 - r) - r).abs() < 1e-12);
        // behind: as tight as to the side
        assert!((turning_reach_speed(at, (-2.0, 0.0), 0.0, w) - w).abs() < 1e-12);
        // 45 deg off, 2 m: radius sqrt 2
        let v = turning_reach_speed(at, (2f64.sqrt(), 2f64.sqrt()), 0.0, w);
        assert!((v - w * 2f64.sqrt()).abs() < 1e-9, "{v}");
        // a capped window keeps what the deceleration cannot leave
        let c = LocalPlannerConfig::default();
        let win = VelocityWindow::new(&c, 0.5, 0.0);
        assert!((win.capped(0.3).v_max - win.v_min).abs() < 1e-12);
        assert!((win.capped(0.49).v_max - 0.49).abs() < 1e-12);
        assert_eq!(win.capped(2.0), win);
    }

    #[test]
    fn window_is_limits_intersected_with_reachable() {
        let c = LocalPlannerConfig::default();
        let w = VelocityWindow::new(&c, 0.5, 0.0);
        assert!((w.v_min - 0.48).abs() < 1e-12 && (w.v_max - 0.52).abs() < 1e-12);
        assert!(
            (w.w_max - 5f64.to_radians()).abs() < 1e-12
                && (w.w_min + 5f64.to_radians()).abs() < 1e-12
        );
        let w = VelocityWindow::new(&c, 0.0, 0.0);
        assert_eq!(w.v_min, 0.0);
        assert!((w.v_max - 0.02).abs() < 1e-12);
        let w = VelocityWindow::new(&c, 1.0, c.max_w);
        assert_eq!(w.v_max, 1.0);
        assert_eq!(w.w_max, c.max_w);
        // an odometry reading above the limits: the window is the one at the limits, so the
        // robot can still brake and turn back
        let over = VelocityWindow::new(&c, 1.02 * c.max_v, 1.05 * c.max_w);
        assert_eq!(over, VelocityWindow::new(&c, c.max_v, c.max_w));
        assert!(over.v_min < c.max_v && over.w_min < c.max_w);
    }

    #[test]
    fn window_samples_include_both_edges_once() {
        let v: Vec<f64> = window_samples(0.48, 0.52, 0.02).collect();
        assert_eq!(v.len(), 3);
        assert!((v[2] - 0.52).abs() < 1e-12);
        let w: Vec<f64> = window_samples(-0.1, 0.1, 0.03).collect();
        assert_eq!(w.len(), 8, "7 on the grid plus the edge: {w:?}");
        assert_eq!(*w.last().unwrap(), 0.1);
        assert_eq!(
            window_samples(0.3, 0.3, 0.02).collect::<Vec<_>>(),
            vec![0.3]
        );
    }

    #[test]
    fn motion_model_straight_and_turning() {
        let twist = |v_x, v_y, w| Twist2D { v_x, v_y, w };
        let origin = Pose2D::default();
        let p = motion_step(origin, twist(1.0, 0.0, 0.0), 0.5);
        assert_eq!((p.x, p.y, p.yaw), (0.5, 0.0, 0.0));
        let p = motion_step(Pose2D::new(0.0, 0.0, PI / 2.0), twist(1.0, 0.0, 0.0), 1.0);
        assert!(p.x.abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12);
        // holonomic: v_y moves sideways
        let p = motion_step(origin, twist(0.0, 1.0, 0.0), 1.0);
        assert!(p.x.abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12);
        let p = motion_step(origin, twist(0.0, 0.0, 0.3), 2.0);
        assert!((p.yaw - 0.6).abs() < 1e-12);
    }
}
