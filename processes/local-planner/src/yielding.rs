//! Yielding to what does not yield. When the robot stands in a moving obstacle's way (its swept
//! region over the obstacle horizon reaches where the robot is) beside a parked object, and no
//! command of the DWA takes it out ([`Decision::threatened`]: in an aisle beside a parked cart,
//! with a person walking at it), it goes to the nearest place out of every moving obstacle's
//! way that it reaches within its limits, forward or backing up ([`LocalPlanner::refuge`]),
//! waits there until nothing comes at it, then the DWA drives on.
//!
//! The DWA cannot do this itself: its window holds the paper's forward speeds only, and it
//! scores progress toward the sub-target, not getting out of someone's way.

use crate::dwa::refuge::TURN_FIRST;
use crate::dwa::{Decision, LocalPlanner, Refuge, RobotState};
use serde::{Deserialize, Serialize};
use shared_types::config::{self, ConfigError};
use shared_types::geometry::angle_diff;
use shared_types::messages::{PlannerState, Twist2D};
use std::f64::consts::PI;

/// How much the robot turns, per radian it is off the heading to its place, while it goes
/// there [rad/s per rad].
const HEADING_GAIN: f64 = 2.0;
/// Within this of its place, the robot is there \[m\].
const ARRIVED_M: f64 = 0.05;

/// The parameters of yielding.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct YieldConfig {
    /// Yielding on; off, a robot in a moving obstacle's way does what the DWA does (it
    /// brakes). Default true.
    pub enabled: bool,
    /// How fast the robot goes to its place out of the way, forward or backing up [m/s].
    /// Default 0.3.
    pub speed: f64,
    /// The farthest place out of the way it considers \[m\]. Default 2.
    pub reach_m: f64,
    /// The places it considers lie on circles this far apart around it \[m\]. Default 0.1.
    pub ring_step_m: f64,
    /// ... in this many directions. Default 32.
    pub directions: usize,
    /// The place it goes to is one that what comes at it passes no nearer than this (where
    /// its swept region only grazes the robot, the next estimate of its heading may put the
    /// place in its way) \[m\]. Default 0.3.
    pub refuge_clearance_m: f64,
    /// There, it waits until nothing that comes at it would pass nearer than this \[m\].
    /// Default 1.
    pub wait_clearance_m: f64,
    /// The longest it goes or waits before the DWA drives again \[s\]. Default 20.
    pub max_s: f64,
}

impl Default for YieldConfig {
    fn default() -> Self {
        YieldConfig {
            enabled: true,
            speed: 0.3,
            reach_m: 2.0,
            ring_step_m: 0.1,
            directions: 32,
            refuge_clearance_m: 0.3,
            wait_clearance_m: 1.0,
            max_s: 20.0,
        }
    }
}

impl YieldConfig {
    /// Checks every value; the error names the field and the value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        config::positive(&[
            ("speed", self.speed),
            ("reach_m", self.reach_m),
            ("ring_step_m", self.ring_step_m),
            ("max_s", self.max_s),
        ])?;
        config::non_negative(&[
            ("refuge_clearance_m", self.refuge_clearance_m),
            ("wait_clearance_m", self.wait_clearance_m),
        ])?;
        if self.directions < 4 {
            return Err(ConfigError::invalid(
                "directions",
                format!("{} is fewer than 4", self.directions),
            ));
        }
        Ok(())
    }
}

/// Where yielding stands.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    /// Going to `refuge` since `since` \[s\].
    Going { refuge: Refuge, since: f64 },
    /// Waiting where it went since `since` \[s\].
    Waiting { since: f64 },
}

/// A yield that began this cycle, for its announcement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YieldStart {
    /// Where the robot goes (map frame) \[m\].
    pub refuge: (f64, f64),
    /// Whether it backs up to get there.
    pub reverse: bool,
    /// The obstacle it gets out of the way of: its centroid \[m\].
    pub obstacle: (f64, f64),
    /// Its speed \[m/s\].
    pub obstacle_speed: f64,
}

/// What yielding does this cycle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct YieldUpdate {
    /// The command instead of the DWA's while the robot yields; `None`: the DWA's stands.
    pub twist: Option<Twist2D>,
    /// A yield began this cycle.
    pub started: Option<YieldStart>,
}

/// The yielding state machine of one local planner.
#[derive(Debug, Clone, Default)]
pub struct Yielding {
    config: YieldConfig,
    stage: Option<Stage>,
}

impl Yielding {
    /// Yielding with `config` (validated by [`crate::LocalPlannerConfig::validate`]).
    pub fn new(config: YieldConfig) -> Self {
        Yielding {
            config,
            stage: None,
        }
    }

    /// After the cycle `decision` of `planner` at `robot` and time `now` \[s\].
    pub fn update(
        &mut self,
        planner: &LocalPlanner,
        decision: &Decision,
        robot: RobotState,
        now: f64,
    ) -> YieldUpdate {
        if !self.config.enabled || decision.state == PlannerState::GoalReached {
            self.stage = None;
            return YieldUpdate::default();
        }
        let here = (robot.x, robot.y);
        match self.stage {
            None => {
                // Only a robot whose way is blocked by something the map does not have (a
                // parked cart within dist_safe, where the adaptive rule starts to care) yields,
                // once it stops within a ring step: where only what moves blocks it, the DWA's
                // blocked cycle steers along the arc that keeps the most clearance from where
                // things will be, and in the open a turn aside is quicker than a retreat; a
                // robot that still moves would be carried on toward what comes.
                let c = planner.config();
                let stopping_m = robot.v * robot.v / (2.0 * c.acc_v);
                let parked_near = planner.parked_clearance((robot.x, robot.y))
                    - planner.body().circumscribed
                    < c.dist_safe;
                if decision.threatened && stopping_m <= self.config.ring_step_m && parked_near {
                    return self.start(planner, robot, now);
                }
                YieldUpdate::default()
            }
            Some(Stage::Going { refuge, since }) => {
                if now - since > self.config.max_s {
                    self.stage = None;
                    return YieldUpdate::default();
                }
                let (dx, dy) = (refuge.point.0 - robot.x, refuge.point.1 - robot.y);
                if dx.hypot(dy) < ARRIVED_M {
                    tracing::debug!("yielding: there, waiting");
                    self.stage = Some(Stage::Waiting { since: now });
                    return stand();
                }
                // what comes at the robot changed its way so that it would reach the place:
                // another place (a place only nearer than the margin is kept, or the robot
                // would turn back and forth between two places as the estimates waver)
                let left_s = (refuge.eta_s - (now - since)).max(0.0);
                if planner.sweep_gap(refuge.point, left_s) < 0.0 {
                    tracing::debug!("yielding: the place is in the way now");
                    return self.start(planner, robot, now);
                }
                YieldUpdate {
                    twist: Some(go_to(planner, robot, &refuge, self.config.speed)),
                    started: None,
                }
            }
            Some(Stage::Waiting { since }) => {
                if now - since > self.config.max_s {
                    self.stage = None;
                    return YieldUpdate::default();
                }
                if planner.sweep_gap(here, 0.0) < 0.0 {
                    // it turned toward where the robot waits
                    return self.start(planner, robot, now);
                }
                if planner.comes_at(here, self.config.wait_clearance_m) {
                    return stand();
                }
                self.stage = None;
                YieldUpdate::default()
            }
        }
    }

    /// Starts going to the nearest place out of the way; without one, leaves the robot to
    /// the DWA (which brakes).
    fn start(&mut self, planner: &LocalPlanner, robot: RobotState, now: f64) -> YieldUpdate {
        let Some(refuge) = planner.refuge(robot, &self.config) else {
            tracing::debug!("yielding: no place out of the way");
            self.stage = None;
            return YieldUpdate::default();
        };
        let (obstacle, obstacle_speed) = planner
            .nearest_sweep((robot.x, robot.y))
            .unwrap_or(((robot.x, robot.y), 0.0));
        self.stage = Some(Stage::Going { refuge, since: now });
        YieldUpdate {
            twist: Some(go_to(planner, robot, &refuge, self.config.speed)),
            started: Some(YieldStart {
                refuge: refuge.point,
                reverse: refuge.reverse,
                obstacle,
                obstacle_speed,
            }),
        }
    }
}

/// Standing still, yielding.
fn stand() -> YieldUpdate {
    YieldUpdate {
        twist: Some(Twist2D::ZERO),
        started: None,
    }
}

/// The command that takes the robot at `robot` toward `refuge` at up to `speed`, within one
/// control period's acceleration of its velocity: it turns in place first when far off the
/// heading, then drives (backing up when the refuge says so), slowing to stop there.
fn go_to(planner: &LocalPlanner, robot: RobotState, refuge: &Refuge, speed: f64) -> Twist2D {
    let c = planner.config();
    let (dx, dy) = (refuge.point.0 - robot.x, refuge.point.1 - robot.y);
    let d = dx.hypot(dy);
    let bearing = dy.atan2(dx);
    let (facing, direction) = if refuge.reverse {
        (bearing + PI, -1.0)
    } else {
        (bearing, 1.0)
    };
    let err = angle_diff(facing, robot.yaw);
    let v_want = if err.abs() > TURN_FIRST {
        0.0
    } else {
        direction * speed.min((2.0 * c.acc_v * d).sqrt())
    };
    let w_want = (HEADING_GAIN * err).clamp(-c.max_w, c.max_w);
    let t = c.control_period;
    Twist2D {
        v_x: v_want
            .clamp(robot.v - c.acc_v * t, robot.v + c.acc_v * t)
            .clamp(-c.max_v, c.max_v),
        v_y: 0.0,
        w: w_want
            .clamp(robot.w - c.acc_w * t, robot.w + c.acc_w * t)
            .clamp(-c.max_w, c.max_w),
    }
}
