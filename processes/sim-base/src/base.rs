//! The base: a differential drive (unicycle) integrating the last accepted command exactly
//! along its arc, with the velocity and acceleration limits of Table III enforced as a real
//! base's controller enforces them, an emergency deceleration for stale commands, and
//! collision detection of its footprint (a circle or a polygon).

use crate::odometry::OdometryError;
use serde::{Deserialize, Serialize};
use shared_types::config::{self, ConfigError};
use shared_types::footprint::Footprint;
use shared_types::messages::{Pose2D, Twist2D};

/// The base's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BaseConfig {
    /// Largest forward speed [m/s]. Table III: 1.0.
    pub max_v: f64,
    /// Largest yaw rate [rad/s]. Table III: 20 deg/s.
    pub max_w: f64,
    /// Linear acceleration limit [m/s^2]. Table III: 0.2.
    pub acc_v: f64,
    /// Angular acceleration limit [rad/s^2]. Table III: 50 deg/s^2.
    pub acc_w: f64,
    /// Braking when the command is stale [m/s^2]. Default 2.0 (the paper's 0.2 is the
    /// planner's comfortable limit, not the base's braking).
    pub emergency_decel: f64,
    /// Commands older than this are ignored and the base brakes \[s\]. Default 0.5 (ROS's
    /// diff_drive_controller).
    pub cmd_timeout: f64,
    /// Footprint radius \[m\]. Default 0.2.
    pub robot_radius: f64,
    /// The footprint's polygon in base_link (the launch file's `robot.footprint`); empty:
    /// the circle of `robot_radius`. Default empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub footprint: Vec<[f64; 2]>,
    /// How the published odometry errs, as a real wheel base's does; none (the default):
    /// the odometry is the true pose.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub odometry_error: Option<OdometryError>,
}

impl Default for BaseConfig {
    fn default() -> Self {
        Self {
            max_v: 1.0,
            max_w: 20f64.to_radians(),
            acc_v: 0.2,
            acc_w: 50f64.to_radians(),
            emergency_decel: 2.0,
            cmd_timeout: 0.5,
            robot_radius: 0.2,
            footprint: Vec::new(),
            odometry_error: None,
        }
    }
}

impl BaseConfig {
    /// Checks every value; the error names the field and the value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        config::positive(&[
            ("max_v", self.max_v),
            ("max_w", self.max_w),
            ("acc_v", self.acc_v),
            ("acc_w", self.acc_w),
            ("emergency_decel", self.emergency_decel),
            ("cmd_timeout", self.cmd_timeout),
        ])?;
        config::non_negative(&[("robot_radius", self.robot_radius)])?;
        self.footprint()?;
        match &self.odometry_error {
            Some(e) => e.validate().map_err(|e| e.within("odometry_error")),
            None => Ok(()),
        }
    }
}

impl BaseConfig {
    /// The robot's footprint: the polygon when there is one, else the circle.
    pub fn footprint(&self) -> Result<Footprint, ConfigError> {
        Footprint::from_spec("footprint", self.robot_radius, &self.footprint)
    }
}

/// Moves `current` toward `target` by at most `max_step`.
fn approach(current: f64, target: f64, max_step: f64) -> f64 {
    current + (target - current).clamp(-max_step, max_step)
}

/// The base's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Base {
    /// Pose in the map frame.
    pub pose: Pose2D,
    /// Body velocity (v_y is always 0).
    pub twist: Twist2D,
}

impl Base {
    /// Advances `dt` seconds toward the command `cmd` (already validated), or braking when it
    /// is `None` (stale). The velocity changes by at most the acceleration limits over `dt`,
    /// then the pose follows the exact arc of that constant velocity.
    pub fn step(&mut self, config: &BaseConfig, cmd: Option<Twist2D>, dt: f64) {
        let (v, w) = match cmd {
            Some(c) => (
                approach(
                    self.twist.v_x,
                    c.v_x.clamp(-config.max_v, config.max_v),
                    config.acc_v * dt,
                ),
                approach(
                    self.twist.w,
                    c.w.clamp(-config.max_w, config.max_w),
                    config.acc_w * dt,
                ),
            ),
            None => (
                approach(self.twist.v_x, 0.0, config.emergency_decel * dt),
                approach(
                    self.twist.w,
                    0.0,
                    config.acc_w.max(config.emergency_decel) * dt,
                ),
            ),
        };
        self.twist = Twist2D {
            v_x: v,
            v_y: 0.0,
            w,
        };
        self.pose = arc(self.pose, v, w, dt);
    }
}

/// The exact unicycle motion: constant (v, w) for `dt` from `pose`.
pub fn arc(pose: Pose2D, v: f64, w: f64, dt: f64) -> Pose2D {
    let yaw1 = pose.yaw + w * dt;
    if w.abs() < 1e-12 {
        Pose2D::new(
            pose.x + v * dt * pose.yaw.cos(),
            pose.y + v * dt * pose.yaw.sin(),
            yaw1,
        )
    } else {
        let r = v / w;
        Pose2D::new(
            pose.x + r * (yaw1.sin() - pose.yaw.sin()),
            pose.y - r * (yaw1.cos() - pose.yaw.cos()),
            yaw1,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arcs_match_the_closed_form_circle() {
        // v = 1, w = 0.5: a circle of radius 2 about (0, 2) from the origin heading +x
        let mut p = Pose2D::default();
        for _ in 0..100 {
            p = arc(p, 1.0, 0.5, 0.1);
        }
        let t: f64 = 10.0;
        let (x, y) = (2.0 * (0.5 * t).sin(), 2.0 - 2.0 * (0.5 * t).cos());
        assert!(
            (p.x - x).abs() < 1e-9 && (p.y - y).abs() < 1e-9,
            "{p:?} vs ({x}, {y})"
        );
        let s = arc(
            Pose2D::new(1.0, 1.0, std::f64::consts::FRAC_PI_2),
            2.0,
            0.0,
            0.5,
        );
        assert!((s.x - 1.0).abs() < 1e-12 && (s.y - 2.0).abs() < 1e-12);
    }

    #[test]
    fn acceleration_limits_are_enforced() {
        let c = BaseConfig::default();
        let mut b = Base::default();
        b.step(
            &c,
            Some(Twist2D {
                v_x: 1.0,
                v_y: 0.0,
                w: 1.0,
            }),
            0.1,
        );
        assert!((b.twist.v_x - 0.02).abs() < 1e-12);
        assert!((b.twist.w - 5f64.to_radians()).abs() < 1e-12);
        for _ in 0..200 {
            b.step(
                &c,
                Some(Twist2D {
                    v_x: 5.0,
                    v_y: 0.0,
                    w: 5.0,
                }),
                0.1,
            );
        }
        assert!((b.twist.v_x - 1.0).abs() < 1e-12, "clamped to max_v");
        assert!((b.twist.w - c.max_w).abs() < 1e-12);
    }

    #[test]
    fn stale_command_brakes_at_the_emergency_deceleration() {
        let c = BaseConfig::default();
        let mut b = Base {
            pose: Pose2D::default(),
            twist: Twist2D {
                v_x: 1.0,
                v_y: 0.0,
                w: 0.0,
            },
        };
        let mut ticks = 0;
        let x0 = b.pose.x;
        while b.twist.v_x > 1e-12 {
            b.step(&c, None, 0.1);
            ticks += 1;
        }
        // 1 m/s at 2 m/s^2: 0.5 s; 0.2 m in 0.1 s steps of constant velocity (0.8 .. 0)
        assert_eq!(ticks, 5);
        let dist = b.pose.x - x0;
        assert!((dist - 0.2).abs() < 1e-9, "{dist}");
    }
}
