//! The local planner's parameters, one struct, loadable from a launch file's
//! `[local_planner]` table. Defaults from the paper's Tables III and IV.

use serde::{Deserialize, Serialize};
use shared_types::config::{self, ConfigError, Configuration};

/// Which DWA runs (`docs/paper-notes.md`, "Fusion").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// Fixed weights, heading toward the goal only (no global path).
    Classic,
    /// Adaptive weights (Sec. III.A), goal only.
    Adaptive,
    /// Adaptive weights, the global path's points as sub-targets, no smoothing.
    Fusion,
    /// Fusion plus eq. 6's head_smooth term toward the next sub-target.
    Smoothed,
}

impl Variant {
    /// True for the variants that follow the global path.
    pub fn uses_path(self) -> bool {
        matches!(self, Variant::Fusion | Variant::Smoothed)
    }
}

/// Parameters of the local planner. Angles in radians, distances in metres, times in seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LocalPlannerConfig {
    /// DWA variant. Default `smoothed`.
    pub variant: Variant,
    /// Slowest forward speed [m/s]. Table III: 0.
    pub min_v: f64,
    /// Fastest forward speed [m/s]. Table III: 1.0.
    pub max_v: f64,
    /// Largest yaw rate [rad/s]. Table III: 20 deg/s.
    pub max_w: f64,
    /// Linear acceleration limit [m/s^2]. Table III: 0.2.
    pub acc_v: f64,
    /// Angular acceleration limit [rad/s^2]. Table III: 50 deg/s^2.
    pub acc_w: f64,
    /// Sideways speed limit of a holonomic base [m/s]; 0 for a differential drive. Default 0.
    pub max_vy: f64,
    /// Linear speed resolution [m/s]. Table IV: 0.02.
    pub v_resolution: f64,
    /// Angular speed resolution [rad/s]. Table IV: 2 deg/s.
    pub w_resolution: f64,
    /// Forward simulation time \[s\]. Table IV: 2.0.
    pub predict_time: f64,
    /// Simulation step \[s\]. Table IV: 0.1.
    pub sim_step: f64,
    /// The control period the dynamic window spans \[s\] (the paper's dt). Default 0.1.
    pub control_period: f64,
    /// alpha, heading weight. Table IV: 0.4.
    pub alpha: f64,
    /// beta, clearance weight. Table IV: 0.1.
    pub beta: f64,
    /// gamma, velocity weight. Table IV: 0.5.
    pub gamma: f64,
    /// Weight of eq. 6's head_smooth (the paper leaves it implicit). Default 0.2.
    pub smooth_weight: f64,
    /// The clearance term saturates here: farther obstacles do not matter \[m\]. Default 2.0.
    pub dist_cap: f64,
    /// dist_safe of the adaptive rule \[m\]. Default 1.0.
    pub dist_safe: f64,
    /// How strongly the adaptive rule moves the weights (0: not at all, < 1). Default 0.5.
    pub adaptive_gain: f64,
    /// Robot radius: trajectories never come closer to an obstacle \[m\]. Default 0.2.
    pub robot_radius: f64,
    /// The robot's polygon in base_link, when it is not round (a launch file's
    /// `robot.footprint`, which the launcher copies here): rollouts keep the polygon at each
    /// step's pose clear, through the discs that cover it
    /// ([`shared_types::footprint::Footprint::discs`]). Empty: the circle of `robot_radius`.
    /// Default empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub footprint: Vec<[f64; 2]>,
    /// How far the discs covering a polygon footprint may reach beyond its sides \[m\]: more
    /// discs (a clearance lookup each per rollout step) for less. Default 0.015.
    pub footprint_tolerance: f64,
    /// The robot's hardware limits (a launch file's `[robot]`, which the launcher copies
    /// here): this table's `max_v`, `max_w`, `acc_v` and `acc_w` may be lower, never higher,
    /// also when changed while the planner runs. None: unchecked. Default none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_limits: Option<RobotLimits>,
    /// Trajectories at full speed keep at least this much more than the robot radius from
    /// obstacles, so the body does not skim walls \[m\]. Default 0.1.
    pub safety_margin: f64,
    /// The margin at a crawl: where the global path ahead passes closer to the map's
    /// obstacles than the radius plus the full margin, a rollout at speed v keeps
    /// `margin_at(v)`, from this at standstill to `safety_margin` at max_v, so the robot slows
    /// through a gap narrower than the full margin instead of refusing it (the paper, Sec.
    /// III.A: "reduces the speed in advance ... when passing through narrow passages") \[m\].
    /// Default 0.03.
    pub min_safety_margin: f64,
    /// The path counts as tight where it leaves less room than the full margin plus this: how
    /// far the robot may stray from a path it tracks \[m\]. Default 0.05 (the global
    /// planner's path margin: a path with less room is one it took through its inflation
    /// band).
    pub tight_path_slack: f64,
    /// Moving obstacles: each rollout's end state is carried on, straight at its speed, for
    /// this long against the obstacle's estimated velocity, and the closest approach counts in
    /// the clearance term. A rollout only sees `predict_time` ahead, too short to turn aside in
    /// time from something coming head-on; 0 turns the extension off \[s\]. Default 4.0.
    pub obstacle_horizon: f64,
    /// A moving obstacle's swept region over the obstacle horizon widens by this share of its
    /// speed for every second ahead: its estimated velocity is uncertain, and people turn. A
    /// rollout that leaves the robot standing where an obstacle's swept region reaches it is
    /// inadmissible whenever another rollout is not. Default 0.1.
    pub obstacle_speed_uncertainty: f64,
    /// Obstacles slower than this have no swept region: seen from a robot driving past it, a
    /// parked cart's visible outline slides, and its track seems to move at up to a fifth of
    /// a metre per second; people walk at 0.3 m/s and faster [m/s]. Default 0.25.
    pub sweep_speed: f64,
    /// Cell size of the per-cycle memo of clearances along rollouts: a rollout's point takes
    /// the clearance of its memo cell's centre less half the cell's diagonal (clearance changes
    /// by at most the distance moved), so it is never overestimated. Points within three cells
    /// of the robot are computed exactly: a slow robot beside a wall decides on those, and the
    /// memo's pessimism would stop it. 0 turns the memo off \[m\]. Default 0.02.
    pub clearance_memo_cell: f64,
    /// A sub-target counts as reached within this distance \[m\]. Default 0.6.
    pub sub_target_radius: f64,
    /// The goal counts as reached within this distance \[m\]. Default 0.25.
    pub goal_tolerance: f64,
    /// Progress checker: the robot must come this much closer to the goal along the path ...
    /// \[m\]. Default 0.5 (Nav2's distance, measured along the path).
    pub progress_distance: f64,
    /// ... within this time, or the planner reports `blocked` \[s\]. Default 10 (Nav2).
    pub progress_time: f64,
    /// Odometry or scan older than this means stop \[s\]. Default 0.5.
    pub stale_timeout: f64,
    /// The dynamic window is centred on the last command while the odometry's speed and yaw
    /// rate agree with it within this share of it plus one control period's acceleration;
    /// on the odometry's otherwise (the base did not follow: refused, braked, restarted).
    /// A wheel odometry that reads 2 % fast would otherwise have every braking window end
    /// above the true speed, and the robot brake at a fraction of the rate the DWA plans
    /// with. 0: always the odometry's. Default 0.1.
    pub command_agreement: f64,
    /// Map cells with at least this occupancy (0..100) are obstacles; unknown cells (-1)
    /// are too. Default 65 (as ROS's occupied_thresh 0.65).
    pub occupied_threshold: i8,
    /// The recoveries of a blocked robot (`[local_planner.recovery]`).
    pub recovery: crate::recovery::RecoveryConfig,
    /// Getting out of the way of what does not yield (`[local_planner.yielding]`).
    pub yielding: crate::yielding::YieldConfig,
}

impl Default for LocalPlannerConfig {
    fn default() -> Self {
        Self {
            variant: Variant::Smoothed,
            min_v: 0.0,
            max_v: 1.0,
            max_w: 20f64.to_radians(),
            acc_v: 0.2,
            acc_w: 50f64.to_radians(),
            max_vy: 0.0,
            v_resolution: 0.02,
            w_resolution: 2f64.to_radians(),
            predict_time: 2.0,
            sim_step: 0.1,
            control_period: 0.1,
            alpha: 0.4,
            beta: 0.1,
            gamma: 0.5,
            smooth_weight: 0.2,
            dist_cap: 2.0,
            dist_safe: 1.0,
            adaptive_gain: 0.5,
            robot_limits: None,
            robot_radius: 0.2,
            footprint: Vec::new(),
            footprint_tolerance: 0.015,
            safety_margin: 0.1,
            min_safety_margin: 0.03,
            tight_path_slack: 0.05,
            obstacle_horizon: 4.0,
            obstacle_speed_uncertainty: 0.1,
            sweep_speed: 0.25,
            clearance_memo_cell: 0.02,
            sub_target_radius: 0.6,
            goal_tolerance: 0.25,
            progress_distance: 0.5,
            progress_time: 10.0,
            stale_timeout: 0.5,
            command_agreement: 0.1,
            occupied_threshold: 65,
            recovery: crate::recovery::RecoveryConfig::default(),
            yielding: crate::yielding::YieldConfig::default(),
        }
    }
}

/// The robot's hardware limits, as a launch file's `[robot]` has them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotLimits {
    /// Fastest forward speed \[m/s\].
    pub max_v: f64,
    /// Largest yaw rate \[rad/s\].
    pub max_w: f64,
    /// Linear acceleration limit \[m/s^2\].
    pub acc_v: f64,
    /// Angular acceleration limit \[rad/s^2\].
    pub acc_w: f64,
}

impl LocalPlannerConfig {
    /// The margin a rollout at forward speed `v` keeps beyond the robot radius: from
    /// `min_safety_margin` at standstill, linear in |v|, to `safety_margin` at `max_v`.
    pub fn margin_at(&self, v: f64) -> f64 {
        let share = (v.abs() / self.max_v).min(1.0);
        self.min_safety_margin + (self.safety_margin - self.min_safety_margin) * share
    }

    /// Checks every value; the error names the field and the value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        config::positive(&[
            ("max_v", self.max_v),
            ("max_w", self.max_w),
            ("acc_v", self.acc_v),
            ("acc_w", self.acc_w),
            ("v_resolution", self.v_resolution),
            ("w_resolution", self.w_resolution),
            ("predict_time", self.predict_time),
            ("sim_step", self.sim_step),
            ("control_period", self.control_period),
            ("dist_cap", self.dist_cap),
            ("dist_safe", self.dist_safe),
            ("sub_target_radius", self.sub_target_radius),
            ("goal_tolerance", self.goal_tolerance),
            ("progress_time", self.progress_time),
            ("stale_timeout", self.stale_timeout),
        ])?;
        config::non_negative(&[
            ("min_v", self.min_v),
            ("max_vy", self.max_vy),
            ("alpha", self.alpha),
            ("beta", self.beta),
            ("gamma", self.gamma),
            ("smooth_weight", self.smooth_weight),
            ("robot_radius", self.robot_radius),
            ("footprint_tolerance", self.footprint_tolerance),
            ("safety_margin", self.safety_margin),
            ("min_safety_margin", self.min_safety_margin),
            ("tight_path_slack", self.tight_path_slack),
            ("obstacle_horizon", self.obstacle_horizon),
            (
                "obstacle_speed_uncertainty",
                self.obstacle_speed_uncertainty,
            ),
            ("sweep_speed", self.sweep_speed),
            ("clearance_memo_cell", self.clearance_memo_cell),
            ("progress_distance", self.progress_distance),
            ("command_agreement", self.command_agreement),
        ])?;
        config::occupancy("occupied_threshold", self.occupied_threshold)?;
        crate::dwa::body::Body::of(self)?;
        self.recovery.validate().map_err(|e| e.within("recovery"))?;
        self.yielding.validate().map_err(|e| e.within("yielding"))?;
        if let Some(r) = &self.robot_limits {
            let pairs = [
                ("max_v", self.max_v, r.max_v),
                ("max_w", self.max_w, r.max_w),
                ("acc_v", self.acc_v, r.acc_v),
                ("acc_w", self.acc_w, r.acc_w),
            ];
            for (name, planned, robot) in pairs {
                if planned > robot * (1.0 + 1e-9) {
                    return Err(ConfigError::invalid(
                        name,
                        format!(
                            "{planned} is above robot.{name} {robot}: the local planner may \
                             use lower limits than the robot's, never higher"
                        ),
                    ));
                }
            }
        }
        if self.min_safety_margin > self.safety_margin {
            return Err(ConfigError::invalid(
                "min_safety_margin",
                format!(
                    "{} must not exceed safety_margin {}",
                    self.min_safety_margin, self.safety_margin
                ),
            ));
        }
        if self.min_v > self.max_v {
            return Err(ConfigError::invalid(
                "min_v",
                format!("{} must not exceed max_v {}", self.min_v, self.max_v),
            ));
        }
        if !(0.0..1.0).contains(&self.adaptive_gain) {
            return Err(ConfigError::out_of_range(
                "adaptive_gain",
                "within [0, 1)",
                self.adaptive_gain,
            ));
        }
        if self.sim_step > self.predict_time {
            return Err(ConfigError::invalid(
                "sim_step",
                format!(
                    "{} must not exceed predict_time {}",
                    self.sim_step, self.predict_time
                ),
            ));
        }
        Ok(())
    }

    /// Trajectories per cycle at most, and steps per trajectory: the work one cycle can do.
    pub fn sizes(&self) -> (usize, usize) {
        let nv = (2.0 * self.acc_v * self.control_period / self.v_resolution).floor() as usize + 2;
        let nw = (2.0 * self.acc_w * self.control_period / self.w_resolution).floor() as usize + 2;
        let steps = (self.predict_time / self.sim_step).round() as usize;
        (nv * nw, steps)
    }
}

/// What a live change of one parameter ([`LocalPlannerConfig::with_parameter`]) refuses.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParameterError {
    /// No numeric parameter has that name.
    #[error("{0}: not a numeric parameter of the local planner")]
    Unknown(String),
    /// It shapes the map's distance field, which is built when a map comes.
    #[error("{0}: shapes the map's distance field; set it in the launch file")]
    NotLive(String),
    /// The value breaks the rules a launch file's value must keep.
    #[error("{0}")]
    Invalid(#[from] ConfigError),
}

impl LocalPlannerConfig {
    /// The parameters the distance field is built with when a map comes: not changed live.
    pub const MAP_PARAMETERS: [&'static str; 2] = ["robot_radius", "occupied_threshold"];

    /// As [`LocalPlannerConfig::with_parameter`], for a change while the planner runs: the
    /// map's parameters ([`LocalPlannerConfig::MAP_PARAMETERS`]) are refused.
    pub fn with_live_parameter(&self, name: &str, value: f64) -> Result<Self, ParameterError> {
        if Self::MAP_PARAMETERS.contains(&name) {
            return Err(ParameterError::NotLive(name.to_string()));
        }
        self.with_parameter(name, value)
    }

    /// The numeric parameters (the top-level numbers of the `[local_planner]` table), by name,
    /// with their values: what a live tool may change.
    pub fn numeric_parameters(&self) -> Vec<(String, f64)> {
        let v = serde_json::to_value(self).expect("a configuration is plain data");
        v.as_object()
            .into_iter()
            .flatten()
            .filter_map(|(k, v)| Some((k.clone(), v.as_f64()?)))
            .collect()
    }

    /// This configuration with parameter `name` set to `value`, checked by the rules a launch
    /// file's values keep (its type, [`LocalPlannerConfig::validate`]); unchanged on error.
    pub fn with_parameter(&self, name: &str, value: f64) -> Result<Self, ParameterError> {
        let mut v = serde_json::to_value(self).expect("a configuration is plain data");
        let unknown = || ParameterError::Unknown(name.to_string());
        let slot = v
            .get_mut(name)
            .filter(|s| s.is_number())
            .ok_or_else(unknown)?;
        if !value.is_finite() {
            let why = format!("must be a finite number, got {value}");
            return Err(ConfigError::invalid(name, why).into());
        }
        *slot = if slot.is_f64() {
            serde_json::json!(value)
        } else if value.fract() == 0.0 && value >= 0.0 && value <= u32::MAX as f64 {
            serde_json::json!(value as u64)
        } else {
            return Err(
                ConfigError::invalid(name, format!("must be a whole number, got {value}")).into(),
            );
        };
        let changed: Self =
            serde_json::from_value(v).map_err(|e| ConfigError::invalid(name, e.to_string()))?;
        changed.validate()?;
        Ok(changed)
    }
}

impl Configuration for LocalPlannerConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        LocalPlannerConfig::validate(self)
    }
}

#[cfg(test)]
mod parameter_tests {
    use super::*;

    #[test]
    fn a_limit_above_the_robot_s_is_refused_also_live() {
        let robot = RobotLimits {
            max_v: 1.0,
            max_w: 0.5,
            acc_v: 0.2,
            acc_w: 1.0,
        };
        let c = LocalPlannerConfig {
            robot_limits: Some(robot),
            ..LocalPlannerConfig::default()
        };
        assert!(c.validate().is_ok());
        assert_eq!(c.with_live_parameter("max_v", 0.8).unwrap().max_v, 0.8);
        let e = c.with_live_parameter("max_v", 1.5).unwrap_err().to_string();
        assert!(e.contains("max_v") && e.contains("robot.max_v 1"), "{e}");
        let e = c.with_live_parameter("acc_w", 2.0).unwrap_err().to_string();
        assert!(e.contains("robot.acc_w 1"), "{e}");
        // the limits themselves are not a live parameter
        assert!(!c
            .numeric_parameters()
            .iter()
            .any(|(n, _)| n.contains("robot_limits")));
    }

    #[test]
    fn a_parameter_changes_alone_and_only_to_a_value_a_launch_file_may_hold() {
        let c = LocalPlannerConfig::default();
        let names: Vec<String> = c.numeric_parameters().into_iter().map(|(n, _)| n).collect();
        assert!(names.contains(&"alpha".to_string()) && names.contains(&"max_v".to_string()));
        let slower = c.with_parameter("max_v", 0.5).unwrap();
        assert_eq!(slower.max_v, 0.5);
        assert_eq!(
            LocalPlannerConfig {
                max_v: c.max_v,
                ..slower
            },
            c
        );
        let e = c.with_parameter("max_v", -1.0).unwrap_err();
        assert_eq!(e.to_string(), "max_v must be a finite number > 0, got -1");
        assert!(matches!(
            c.with_parameter("warp", 9.0),
            Err(ParameterError::Unknown(_))
        ));
        assert!(matches!(
            c.with_parameter("variant", 1.0),
            Err(ParameterError::Unknown(_))
        ));
        assert!(c.with_parameter("robot_radius", 0.3).is_ok());
        assert!(matches!(
            c.with_live_parameter("robot_radius", 0.3),
            Err(ParameterError::NotLive(_))
        ));
    }
}
