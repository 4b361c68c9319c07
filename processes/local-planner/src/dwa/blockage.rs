//! What a blocked robot needs to know: what blocks it, whether it can back up, and which way
//! there is more room to turn.

use super::{LocalPlanner, RobotState};
use shared_types::messages::Pose2D;

/// Steps along a straight line when checking it \[m\].
const LINE_STEP: f64 = 0.05;

impl LocalPlanner {
    /// True when something the laser sees moves.
    pub fn sees_moving(&self) -> bool {
        self.tracker.any_moving()
    }

    /// True when the robot can drive straight back `distance` \[m\] without coming closer to
    /// anything than the robot radius plus the safety margin, or than it already is, when it
    /// is inside the margin (the laser sees behind: the scan covers the full circle).
    pub fn clear_behind(&self, robot: RobotState, distance: f64) -> bool {
        let c = &self.config;
        let radius = self.body.radius;
        let floor = (radius + c.safety_margin)
            .min(self.body_clearance_at(robot.pose(), 0.0))
            .max(radius);
        let (s, co) = robot.yaw.sin_cos();
        let steps = (distance.max(0.0) / LINE_STEP).ceil() as usize;
        (1..=steps).all(|k| {
            let d = (k as f64 * LINE_STEP).min(distance);
            let back = Pose2D::new(robot.x - d * co, robot.y - d * s, robot.yaw);
            self.body_clearance_at(back, 0.0) > floor - 1e-9
        })
    }

    /// +1 when turning left (counter-clockwise) leads toward more room than turning right,
    /// else -1: the clearance a robot length ahead, a quarter turn either way.
    pub fn freer_side(&self, robot: RobotState) -> f64 {
        let reach = 2.0 * self.body.circumscribed + 0.3;
        let room = |turn: f64| {
            let a = robot.yaw + turn;
            self.clearance(robot.x + reach * a.cos(), robot.y + reach * a.sin())
        };
        if room(std::f64::consts::FRAC_PI_2) >= room(-std::f64::consts::FRAC_PI_2) {
            1.0
        } else {
            -1.0
        }
    }

    /// What hems the robot in, in words, nearest first: the nearest obstacle not on the map
    /// (and where) and the map's, each when it is within `dist_safe` of the robot's body, the
    /// distance at which the adaptive rule starts to care; when neither is, the nearer.
    pub fn what_blocks(&self, robot: RobotState) -> String {
        let radius = self.body.circumscribed;
        let map = match &self.field {
            Some(f) => {
                let body = self.body.centres((robot.x, robot.y), robot.yaw.sin_cos());
                body.map(|(x, y, offset)| f.clearance(x, y) + offset)
                    .fold(f64::INFINITY, f64::min)
                    - self.body.radius
            }
            None => f64::INFINITY,
        };
        let unmapped = self
            .tracker
            .tracks()
            .iter()
            .flat_map(|t| t.points.iter())
            .map(|&(px, py)| ((px - robot.x).hypot(py - robot.y) - radius, (px, py)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let mut near: Vec<(f64, String)> = Vec::new();
        if let Some((d, p)) = unmapped {
            near.push((
                d,
                format!(
                    "an obstacle not on the map {:.2} m away at ({:.2}, {:.2})",
                    d.max(0.0),
                    p.0,
                    p.1
                ),
            ));
        }
        if map.is_finite() {
            near.push((
                map,
                format!("the map's obstacles {:.2} m away", map.max(0.0)),
            ));
        }
        if near.is_empty() {
            return "nothing the robot sees".to_string();
        }
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        let within = near
            .iter()
            .filter(|(d, _)| *d <= self.config.dist_safe)
            .count()
            .max(1);
        near.truncate(within);
        near.into_iter()
            .map(|(_, s)| s)
            .collect::<Vec<_>>()
            .join(" and ")
    }
}
