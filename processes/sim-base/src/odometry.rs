//! Odometry as a real wheel base reports it: the true motion of each tick with the scale
//! errors and the heading drift of real wheels, and the per-tick noise of the odometry motion
//! model (Thrun, Burgard and Fox, *Probabilistic Robotics*, 5.4, `sample_motion_model_odometry`,
//! with Nav2 AMCL's reading of alpha1..4 as variances). Off by default: the published
//! odometry is then the true pose, the ideal a simulator alone can promise.

use serde::{Deserialize, Serialize};
use shared_types::config::{self, ConfigError};
use shared_types::geometry::{angle_diff, compose, invert, odometry_motion};
use shared_types::messages::{Pose2D, Twist2D};
use shared_types::random::Noise;

/// How a base's odometry errs (the `[base.odometry_error]` table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OdometryError {
    /// Relative error of the reported linear motion: 0.02 reports 2 % more than was driven
    /// (a wheel radius 2 % off). Default 0.
    pub v_scale: f64,
    /// Relative error of the reported rotation (a wheel base off). Default 0.
    pub w_scale: f64,
    /// Heading drift of a base without a gyro \[rad/s\], added to the reported rotation.
    /// Default 0.
    pub yaw_rate_bias: f64,
    /// Per-tick Gaussian noise, the odometry motion model's alpha1..4: rotation from
    /// rotation, rotation from translation, translation from translation, translation from
    /// rotation (variances per squared motion). Default 0.
    pub alpha: [f64; 4],
    /// Seed of the noise. Default 1.
    pub seed: u64,
}

impl Default for OdometryError {
    fn default() -> Self {
        OdometryError {
            v_scale: 0.0,
            w_scale: 0.0,
            yaw_rate_bias: 0.0,
            alpha: [0.0; 4],
            seed: 1,
        }
    }
}

impl OdometryError {
    /// The odometry of an ordinary wheel base without a gyro: the wheels' travel 2 % off,
    /// their rotation 5 %, a heading drift of 0.005 rad/s (0.29 deg/s), per-tick noise of
    /// alpha 0.02 (issue #38's figures).
    pub fn real_wheels() -> Self {
        OdometryError {
            v_scale: 0.02,
            w_scale: 0.05,
            yaw_rate_bias: 0.005,
            alpha: [0.02; 4],
            seed: 1,
        }
    }
}

/// Scale errors beyond this are a broken base, not odometry error.
const MAX_SCALE_ERROR: f64 = 0.5;
/// A heading drift beyond this \[rad/s\] (about 29 deg/s) is a broken base.
const MAX_YAW_RATE_BIAS: f64 = 0.5;

impl OdometryError {
    /// Checks every value; the error names the field and the value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (field, value, bound) in [
            ("v_scale", self.v_scale, MAX_SCALE_ERROR),
            ("w_scale", self.w_scale, MAX_SCALE_ERROR),
            ("yaw_rate_bias", self.yaw_rate_bias, MAX_YAW_RATE_BIAS),
        ] {
            if !(value.is_finite() && value.abs() < bound) {
                return Err(ConfigError::out_of_range(
                    field,
                    &format!("finite and within (-{bound}, {bound})"),
                    value,
                ));
            }
        }
        let names = ["alpha[0]", "alpha[1]", "alpha[2]", "alpha[3]"];
        let alphas: Vec<(&str, f64)> = names.into_iter().zip(self.alpha).collect();
        config::non_negative(&alphas)
    }
}

/// The odometry a base publishes: integrated from the true motion of each tick through its
/// errors, starting where the base starts.
#[derive(Debug, Clone)]
pub struct WheelOdometry {
    error: Option<OdometryError>,
    noise: Noise,
    pose: Pose2D,
    twist: Twist2D,
    /// Exact odometry of a robot that was carried: the odometry pose of the true pose (the
    /// truth moved, the odometry did not).
    carried: Option<Pose2D>,
}

impl WheelOdometry {
    /// Odometry starting at `start`; `error` `None` reports the true motion.
    pub fn new(error: Option<OdometryError>, start: Pose2D) -> Self {
        let seed = error.as_ref().map_or(1, |e| e.seed);
        WheelOdometry {
            error,
            noise: Noise::new(seed),
            pose: start,
            twist: Twist2D::ZERO,
            carried: None,
        }
    }

    /// The pose the odometry reports.
    pub fn pose(&self) -> Pose2D {
        self.pose
    }

    /// The velocity the odometry reports.
    pub fn twist(&self) -> Twist2D {
        self.twist
    }

    /// The robot was carried to `to` without its wheels turning: the odometry stays where it
    /// is and goes on from there.
    pub fn carried_to(&mut self, to: Pose2D) {
        // an erring odometry integrates the motion already; an exact one copies the truth,
        // and now copies it through the offset the carrying made
        if self.error.is_none() {
            self.carried = Some(compose(self.pose, invert(to)));
        }
    }

    /// Follows the base from `before` to `after` over `dt` at `twist` (the true motion).
    pub fn follow(&mut self, before: Pose2D, after: Pose2D, twist: Twist2D, dt: f64) {
        let Some(e) = &self.error else {
            self.pose = self.carried.map_or(after, |c| compose(c, after));
            self.twist = twist;
            return;
        };
        let (rot1, trans, rot2) = odometry_motion(before, after);
        let alpha = e.alpha;
        let mut sample = |variance: f64| variance.max(0.0).sqrt() * self.noise.gaussian();
        // the wheels' systematic errors, then the tick's noise (Probabilistic Robotics,
        // Table 5.6)
        let rot1_r =
            rot1 * (1.0 + e.w_scale) - sample(alpha[0] * rot1 * rot1 + alpha[1] * trans * trans);
        let trans_r = trans * (1.0 + e.v_scale)
            - sample(alpha[2] * trans * trans + alpha[3] * (rot1 * rot1 + rot2 * rot2));
        let rot2_r = rot2 * (1.0 + e.w_scale) + e.yaw_rate_bias * dt
            - sample(alpha[0] * rot2 * rot2 + alpha[1] * trans * trans);
        let heading = self.pose.yaw + rot1_r;
        self.pose = Pose2D::new(
            self.pose.x + trans_r * heading.cos(),
            self.pose.y + trans_r * heading.sin(),
            angle_diff(heading + rot2_r, 0.0),
        );
        self.twist = Twist2D {
            v_x: twist.v_x * (1.0 + e.v_scale),
            v_y: 0.0,
            w: twist.w * (1.0 + e.w_scale) + e.yaw_rate_bias,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base::arc;

    /// Drives `ticks` of 0.1 s at (v, w) and returns (true pose, odometry pose).
    fn drive(error: Option<OdometryError>, v: f64, w: f64, ticks: usize) -> (Pose2D, Pose2D) {
        let start = Pose2D::new(1.0, 2.0, 0.3);
        let mut odom = WheelOdometry::new(error, start);
        let mut truth = start;
        let twist = Twist2D {
            v_x: v,
            v_y: 0.0,
            w,
        };
        for _ in 0..ticks {
            let next = arc(truth, v, w, 0.1);
            odom.follow(truth, next, twist, 0.1);
            truth = next;
        }
        (truth, odom.pose())
    }

    #[test]
    fn without_error_the_odometry_is_the_true_pose() {
        let (truth, odom) = drive(None, 0.8, 0.2, 300);
        assert_eq!(truth, odom);
    }

    #[test]
    fn a_scale_error_stretches_a_straight_run_by_its_factor() {
        let error = OdometryError {
            v_scale: 0.02,
            ..OdometryError::default()
        };
        let start = Pose2D::new(1.0, 2.0, 0.3);
        let (truth, odom) = drive(Some(error), 1.0, 0.0, 100);
        let driven = (truth.x - start.x).hypot(truth.y - start.y);
        let reported = (odom.x - start.x).hypot(odom.y - start.y);
        assert!(
            (reported / driven - 1.02).abs() < 1e-9,
            "{reported} / {driven}"
        );
        assert!((odom.yaw - truth.yaw).abs() < 1e-12);
    }

    #[test]
    fn a_yaw_rate_bias_turns_the_reported_heading_at_its_rate() {
        let error = OdometryError {
            yaw_rate_bias: 0.005,
            ..OdometryError::default()
        };
        // 60 s standing still: 0.3 rad of heading the base never turned
        let (truth, odom) = drive(Some(error), 0.0, 0.0, 600);
        let drift = angle_diff(odom.yaw, truth.yaw);
        assert!((drift - 0.3).abs() < 1e-9, "{drift}");
        assert_eq!((odom.x, odom.y), (truth.x, truth.y));
    }

    #[test]
    fn the_noise_is_as_wide_as_alpha_says_and_repeats_with_its_seed() {
        let error = OdometryError {
            alpha: [0.0, 0.0, 0.01, 0.0],
            ..OdometryError::default()
        };
        // one tick of 0.1 m, many times: the translation's spread is sqrt(alpha3) * 0.1 m
        let before = Pose2D::new(0.0, 0.0, 0.0);
        let after = Pose2D::new(0.1, 0.0, 0.0);
        let twist = Twist2D::ZERO;
        let mut odom = WheelOdometry::new(Some(error.clone()), before);
        let n = 20_000;
        let mut reported = Vec::with_capacity(n);
        for _ in 0..n {
            odom.pose = before;
            odom.follow(before, after, twist, 0.1);
            reported.push(odom.pose().x);
        }
        let mean = reported.iter().sum::<f64>() / n as f64;
        let var = reported.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!((mean - 0.1).abs() < 3e-4, "mean {mean}");
        assert!((var.sqrt() / 0.01 - 1.0).abs() < 0.05, "std {}", var.sqrt());
        let again = drive(Some(error.clone()), 0.7, 0.1, 200);
        assert_eq!(again, drive(Some(error), 0.7, 0.1, 200));
    }

    #[test]
    fn values_out_of_range_are_refused_naming_the_field() {
        let bad = OdometryError {
            w_scale: 0.7,
            ..OdometryError::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("w_scale"));
        let bad = OdometryError {
            alpha: [0.0, -0.1, 0.0, 0.0],
            ..OdometryError::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("alpha[1]"));
    }
}
