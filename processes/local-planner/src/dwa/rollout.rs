//! Rolling a velocity out (eq. 4) and deciding whether it is admissible: it never comes within
//! the robot radius plus the safety margin of an obstacle (where the global path is tight, the
//! margin at its speed: the full one at max_v, the minimum at a crawl), and the robot braking
//! at acc_v can still stop within the clearance it keeps. Also the two fallbacks of a cycle with nothing to
//! score: the braking arc of a blocked robot, and the turn in place of a cornered one.

use super::score::{heading_score, Sample};
use super::window::{motion_step, VelocityWindow};
use super::{LocalPlanner, RobotState};
use crate::config::LocalPlannerConfig;
use crate::tracks::Sweep;
use shared_types::geometry::angle_diff;
use shared_types::messages::{Pose2D, Twist2D};

/// What a cycle rolls out toward: the sub-target, and for eq. 6 the smooth point after it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Targets {
    pub(super) sub_target: (f64, f64),
    pub(super) smooth_point: Option<(f64, f64)>,
}

impl LocalPlanner {
    /// Rolls (v, w) out for `steps` (eq. 4) and scores it; `None` when inadmissible.
    pub(super) fn rollout(
        &self,
        c: &LocalPlannerConfig,
        robot: RobotState,
        (v, w): (f64, f64),
        steps: usize,
        targets: Targets,
    ) -> Option<Sample> {
        // eq. 4 stepped with a rotating heading vector: one sin/cos per rollout, not per step
        let (mut x, mut y, mut yaw) = (robot.x, robot.y, robot.yaw);
        let (mut sin, mut cos) = yaw.sin_cos();
        let (dsin, dcos) = (w * c.sim_step).sin_cos();
        let step = v * c.sim_step;
        let mut min_clear = self.body_rollout_clearance((x, y), (sin, cos), 0.0, f64::INFINITY);
        let margin = self.margin(v);
        let radius = self.body.radius;
        let floor = clearance_floor(radius, margin, min_clear);
        for k in 0..steps {
            x += step * cos;
            y += step * sin;
            (sin, cos) = (sin * dcos + cos * dsin, cos * dcos - sin * dsin);
            yaw += w * c.sim_step;
            // only a clearance below the least so far changes anything (it is above the floor)
            let tau = (k + 1) as f64 * c.sim_step;
            let d = self.body_rollout_clearance((x, y), (sin, cos), tau, min_clear);
            if d <= floor {
                return None;
            }
            min_clear = min_clear.min(d);
        }
        // The robot must be able to stop in the free space it has (`docs/paper-notes.md`):
        // braking at acc_v from v takes v^2 / (2 acc_v) of the clearance beyond the robot's
        // radius and margin (beyond the radius alone when it already is inside the margin).
        // It may always go as fast as it can stop within the margin itself: the rollout keeps
        // the margin for its whole horizon, so nothing is nearer on its way. Without that
        // floor, a gap that leaves just the margin (one the global path fits through) could
        // only be crawled through.
        let free = if floor < radius + margin {
            min_clear - radius
        } else {
            (min_clear - floor).max(margin)
        };
        if v * v / (2.0 * c.acc_v) > free {
            return None;
        }
        let end = Pose2D::new(x, y, yaw);
        let t_end = steps as f64 * c.sim_step;
        let ahead = self.closest_approach(end, v, t_end, min_clear);
        Some(Sample {
            v,
            w,
            head: heading_score(end, targets.sub_target),
            dist: min_clear.min(ahead).min(c.dist_cap),
            smooth: targets.smooth_point.map_or(0.0, |p| heading_score(end, p)),
            way_gap: self.sweep_gap((x, y), t_end),
        })
    }

    /// True when the robot standing at `p` from time `t0` on is in a moving obstacle's way:
    /// its swept region over the obstacle horizon (widened by its uncertainty) comes within
    /// the safety margin of the robot.
    pub fn in_way(&self, p: (f64, f64), t0: f64) -> bool {
        in_way_at(self.sweep_gap(p, t0), self.config.safety_margin)
    }

    /// How the moving obstacles' swept regions reach and widen, by the configuration.
    pub(super) fn sweep(&self) -> Sweep {
        let c = &self.config;
        Sweep {
            horizon: c.obstacle_horizon,
            uncertainty: c.obstacle_speed_uncertainty,
            min_speed: c.sweep_speed,
        }
    }

    /// The least gap between the robot standing at `p` from time `t0` on and the moving
    /// obstacles' swept regions over the obstacle horizon \[m\] (+inf: nothing moves, or the
    /// horizon is 0).
    pub fn sweep_gap(&self, p: (f64, f64), t0: f64) -> f64 {
        let c = &self.config;
        if c.obstacle_horizon <= 0.0 {
            return f64::INFINITY;
        }
        self.tracker
            .standing_gap(p, self.body.circumscribed, t0, &self.sweep(), f64::INFINITY)
    }

    /// The closest the robot comes to a moving unmapped point after a rollout that ends at
    /// `end` at time `t_end` with speed `v`, when both go on straight for the obstacle horizon
    /// (the robot along its final heading, the points at their estimated velocity); `cap` when
    /// nothing moves or nothing comes closer. A velocity-obstacle test beyond the rollout.
    pub(super) fn closest_approach(&self, end: Pose2D, v: f64, t_end: f64, cap: f64) -> f64 {
        let horizon = self.config.obstacle_horizon;
        if horizon <= 0.0 {
            return cap;
        }
        self.tracker
            .closest_approach((end.x, end.y, end.yaw), v, t_end, horizon, cap)
    }

    /// The command of a blocked cycle (no admissible sample): brake as hard as the limits
    /// allow, the yaw rate free within the window, steered to the arc that keeps the most
    /// clearance. An obstacle coming at the robot is not escaped by stopping: while
    /// something unmapped moves, every reachable speed is a candidate too, and the arc that
    /// keeps the most clearance wins (the slower one on a tie). An arc that would put the robot
    /// against the map on its way is taken only when every arc would: being run into is the
    /// mover's doing, driving into a wall the robot's.
    pub(super) fn braking_command(
        &self,
        c: &LocalPlannerConfig,
        robot: RobotState,
        window: &VelocityWindow,
        steps: usize,
    ) -> Twist2D {
        let t = c.control_period;
        let braked = if robot.v > 0.0 {
            (robot.v - c.acc_v * t).max(0.0)
        } else {
            (robot.v + c.acc_v * t).min(0.0)
        };
        let speeds = if self.tracker.any_moving() {
            *window
        } else {
            VelocityWindow {
                v_min: braked,
                v_max: braked,
                ..*window
            }
        };
        // (off the map, clearance, v, w) of the best arc so far
        let mut best: (bool, f64, f64, f64) = (false, f64::NEG_INFINITY, braked, 0.0);
        for v in speeds.v_samples(c.v_resolution) {
            for w in speeds.w_samples(c.w_resolution) {
                let (clear, meets_map) = self.arc_clearance(c, robot, v, w, steps);
                let off_map = !meets_map;
                let better = if off_map != best.0 {
                    off_map
                } else {
                    clear > best.1 + 1e-9 || (clear > best.1 - 1e-9 && v < best.2)
                };
                if better {
                    best = (off_map, clear, v, w);
                }
            }
        }
        Twist2D {
            v_x: best.2,
            v_y: 0.0,
            w: best.3,
        }
    }

    /// The smallest clearance along the arc of (v, w) over `steps` (no admissibility test),
    /// and whether the arc moves the robot into contact with the map.
    fn arc_clearance(
        &self,
        c: &LocalPlannerConfig,
        robot: RobotState,
        v: f64,
        w: f64,
        steps: usize,
    ) -> (f64, bool) {
        let mut pose = robot.pose();
        let twist = Twist2D {
            v_x: v,
            v_y: 0.0,
            w,
        };
        let heading = |pose: Pose2D| pose.yaw.sin_cos();
        let mut min_clear =
            self.body_rollout_clearance((pose.x, pose.y), heading(pose), 0.0, f64::INFINITY);
        let mut meets_map = false;
        for k in 0..steps {
            pose = motion_step(pose, twist, c.sim_step);
            meets_map = meets_map
                || (v, w) != (0.0, 0.0) && self.body_static_within(pose, self.body.radius);
            let tau = (k + 1) as f64 * c.sim_step;
            min_clear =
                self.body_rollout_clearance((pose.x, pose.y), heading(pose), tau, min_clear);
        }
        (min_clear, meets_map)
    }

    /// The turn in place to make when turning in place is all the robot may do (every
    /// admissible sample has v = 0), or `None` when some sample drives.
    ///
    /// Eq. 5 alone then keeps it facing its sub-target and turns it a hair either way, tick
    /// after tick: a robot left facing a corner it cannot drive past (pushed there by
    /// something that moved) stays there for good. Instead it turns, as fast as the window
    /// allows, toward the nearest heading from which a slow straight drive is admissible (on a
    /// tie, the side of the sub-target), until some sample drives again. Not while something
    /// unmapped moves: then the clearance term, which sees where it is going, picks the turn.
    pub(super) fn turn_to_drive_off(
        &self,
        c: &LocalPlannerConfig,
        robot: RobotState,
        steps: usize,
        target: (f64, f64),
    ) -> Option<f64> {
        if self.tracker.any_moving() || self.samples.iter().any(|s| s.v != 0.0) {
            return None;
        }
        // headings 1/32 of a turn apart, nearest first
        const HEADINGS: usize = 32;
        let step = std::f64::consts::TAU / HEADINGS as f64;
        let bearing = (target.1 - robot.y).atan2(target.0 - robot.x);
        let toward_target = if angle_diff(bearing, robot.yaw) >= 0.0 {
            1.0
        } else {
            -1.0
        };
        let straight = Targets {
            sub_target: target,
            smooth_point: None,
        };
        let drives_off = |yaw: f64| {
            let probe = RobotState {
                yaw,
                v: 0.0,
                vy: 0.0,
                w: 0.0,
                ..robot
            };
            self.rollout(c, probe, (c.v_resolution, 0.0), steps, straight)
                .is_some()
        };
        let side = (1..=HEADINGS / 2).find_map(|k| {
            [toward_target, -toward_target]
                .into_iter()
                .find(|&side| drives_off(robot.yaw + side * k as f64 * step))
        })?;
        // the fastest admissible turn that way (every sample here turns in place)
        self.samples
            .iter()
            .map(|s| s.w)
            .filter(|&w| w * side > 0.0)
            .max_by(|a, b| (a * side).total_cmp(&(b * side)))
    }
}

/// Whether a gap to the swept regions ([`LocalPlanner::sweep_gap`]) leaves the robot in their
/// way: below the safety margin.
pub(super) fn in_way_at(gap: f64, safety_margin: f64) -> bool {
    gap < safety_margin
}

/// The clearance a rollout must stay above: the robot `radius` plus its `margin`, or, when
/// the robot already is inside the margin (pushed there by something that moved), just below
/// where it is, so that rollouts that do not go deeper stay admissible and the robot can back
/// out instead of freezing. Never the radius itself: that is a collision.
fn clearance_floor(radius: f64, margin: f64, start_clearance: f64) -> f64 {
    const SLACK: f64 = 1e-6;
    (radius + margin).min(start_clearance - SLACK).max(radius)
}
