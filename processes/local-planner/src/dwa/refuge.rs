//! Where a robot in a moving obstacle's way can go: the nearest place out of every moving
//! obstacle's swept region that it reaches, straight, within its limits and without coming
//! near anything on the way ([`crate::yielding`] takes it there).

use super::{LocalPlanner, RobotState};
use crate::tracks::Sweep;
use crate::yielding::YieldConfig;
use shared_types::geometry::angle_diff;
use std::f64::consts::{PI, TAU};

/// Steps along the way to a place when checking it \[m\].
const WAY_STEP: f64 = 0.05;
/// Off the heading to its place by more than this, the robot stops and turns in place first
/// \[rad\].
pub(crate) const TURN_FIRST: f64 = 0.35;
/// A tracked object slower than the sweep speed for this long is parked \[s\].
pub const SETTLED_S: f64 = 1.0;

/// A place out of the way, and how the robot gets there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refuge {
    /// Where (map frame) \[m\].
    pub point: (f64, f64),
    /// Backing up to it (it lies behind the robot).
    pub reverse: bool,
    /// When the robot is there, from now \[s\].
    pub eta_s: f64,
}

impl LocalPlanner {
    /// The place out of every moving obstacle's way (their swept regions, from when the robot
    /// is there, pass it `refuge_clearance_m` off at least) that the robot at `robot` reaches
    /// soonest: on circles `ring_step_m` apart out to `reach_m` in `directions` directions,
    /// with the full safety margin from everything there and the crawl margin on the way,
    /// against moving obstacles where they are when the robot passes. The robot goes as
    /// [`crate::yielding`] takes it, each part at its acceleration limits: straight on when
    /// the place lies within [`TURN_FIRST`] of the way it moves; else it brakes to a stop,
    /// turns in place toward the place (or away from it, to back up, whichever turns less) and
    /// drives straight there at up to `speed`. `None` when there is no such place.
    pub fn refuge(&self, robot: RobotState, y: &YieldConfig) -> Option<Refuge> {
        let c = &self.config;
        let moving = robot.v.abs() > 1e-3;
        let brake_s = robot.v.abs() / c.acc_v;
        let brake_d = robot.v * robot.v.abs() / (2.0 * c.acc_v);
        let (sin, cos) = robot.yaw.sin_cos();
        let stop_at = (robot.x + brake_d * cos, robot.y + brake_d * sin);
        let rings = (y.reach_m / y.ring_step_m).floor() as usize;
        let mut candidates = Vec::with_capacity(rings * y.directions);
        for ring in 1..=rings {
            let r = ring as f64 * y.ring_step_m;
            for k in 0..y.directions {
                let a = robot.yaw + TAU * k as f64 / y.directions as f64;
                let p = (robot.x + r * a.cos(), robot.y + r * a.sin());
                let (reverse, turn) = heading_to(robot.yaw, a);
                let keeps_going = moving && (robot.v < 0.0) == reverse && turn <= TURN_FIRST;
                let brakes = moving && !keeps_going;
                let (origin, stop_s) = if brakes {
                    (stop_at, brake_s)
                } else {
                    ((robot.x, robot.y), 0.0)
                };
                let (dx, dy) = (p.0 - origin.0, p.1 - origin.1);
                let (reverse, turn) = heading_to(robot.yaw, dy.atan2(dx));
                let turn_s = if keeps_going {
                    0.0
                } else {
                    travel_time(turn, c.max_w, c.acc_w)
                };
                let start_s = stop_s + turn_s;
                let eta = start_s + travel_time(dx.hypot(dy), y.speed, c.acc_v);
                candidates.push((eta, stop_s, start_s, brakes, origin, p, reverse));
            }
        }
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
        let braking_clear = !moving || self.braking_is_clear(robot, stop_at, 0.0, brake_s);
        candidates
            .into_iter()
            .find(|&(eta, stop_s, start_s, brakes, origin, p, _)| {
                (!brakes || braking_clear)
                    && self.clearance_at(p.0, p.1, eta) >= self.body.circumscribed + c.safety_margin
                    && self.sweep_gap(p, eta) >= y.refuge_clearance_m.max(c.safety_margin)
                    && self.turn_is_clear(origin, stop_s, start_s)
                    && self.way_is_clear_from(origin, p, start_s, y.speed)
            })
            .map(|(eta_s, _, _, _, _, point, reverse)| Refuge {
                point,
                reverse,
                eta_s,
            })
    }

    /// True when the robot braking evenly to a stop at `to` within `brake_s` \[s\] from
    /// `start_s` on keeps the robot radius plus the crawl margin from everything.
    fn braking_is_clear(
        &self,
        robot: RobotState,
        to: (f64, f64),
        start_s: f64,
        brake_s: f64,
    ) -> bool {
        let c = &self.config;
        let floor = self.body.circumscribed + c.min_safety_margin;
        let (dx, dy) = (to.0 - robot.x, to.1 - robot.y);
        let steps = (dx.hypot(dy) / WAY_STEP).ceil().max(1.0) as usize;
        (0..=steps).all(|k| {
            // braking evenly: the share f of the way is passed at t with f = 1 - (1 - t/T)^2
            let f = k as f64 / steps as f64;
            let tau = start_s + brake_s * (1.0 - (1.0 - f).sqrt());
            self.clearance_at(robot.x + f * dx, robot.y + f * dy, tau) >= floor
        })
    }

    /// True when no moving obstacle's swept region comes within the crawl margin of the robot
    /// standing at `at` from `from_s` to `until_s` \[s\] from now, turning in place there
    /// before it drives to its place (a place judged only from when the robot is there would
    /// leave it turning in the way of whoever passes meanwhile).
    fn turn_is_clear(&self, at: (f64, f64), from_s: f64, until_s: f64) -> bool {
        let c = &self.config;
        if until_s <= from_s {
            return true;
        }
        let sweep = Sweep {
            horizon: until_s - from_s,
            ..self.sweep()
        };
        self.tracker
            .standing_gap(at, self.body.circumscribed, from_s, &sweep, f64::INFINITY)
            >= c.min_safety_margin
    }

    /// True when the straight way from `from` to `p`, begun at `start_s` from now and driven
    /// from rest at up to `speed`, keeps the robot radius plus the crawl margin from
    /// everything, moving obstacles where they are when the robot passes.
    fn way_is_clear_from(&self, from: (f64, f64), p: (f64, f64), start_s: f64, speed: f64) -> bool {
        let c = &self.config;
        let floor = self.body.circumscribed + c.min_safety_margin;
        let (dx, dy) = (p.0 - from.0, p.1 - from.1);
        let len = dx.hypot(dy);
        let steps = (len / WAY_STEP).ceil().max(1.0) as usize;
        (0..=steps).all(|k| {
            let f = k as f64 / steps as f64;
            let tau = start_s + travel_time(f * len, speed, c.acc_v);
            self.clearance_at(from.0 + f * dx, from.1 + f * dy, tau) >= floor
        })
    }

    /// The distance from `p` to the nearest tracked object the map does not have that has
    /// stood still for [`SETTLED_S`] (a parked cart; not a person who paused) \[m\]; +inf
    /// without one.
    pub fn parked_clearance(&self, p: (f64, f64)) -> f64 {
        self.tracker
            .still_clearance(p.0, p.1, &self.sweep(), SETTLED_S, f64::INFINITY)
    }

    /// True when a moving obstacle comes at `p` (it moves toward it) and its swept region over
    /// the obstacle horizon passes nearer than `clearance` to a robot standing there.
    pub fn comes_at(&self, p: (f64, f64), clearance: f64) -> bool {
        self.tracker
            .approaching_gap(p, self.body.circumscribed, &self.sweep())
            < clearance
    }

    /// The moving obstacle whose swept region comes nearest to the robot standing at `p`:
    /// its centroid \[m\] and speed \[m/s\]; `None` when nothing sweeps.
    pub fn nearest_sweep(&self, p: (f64, f64)) -> Option<((f64, f64), f64)> {
        self.tracker
            .nearest_sweep(p, self.body.circumscribed, &self.sweep())
            .map(|(t, _)| (t.centroid, t.velocity.0.hypot(t.velocity.1)))
    }
}

/// The time to move `d` from rest at up to `top` with acceleration `acc` (accelerating, then
/// at the top speed): the speed profile of the robot going to its place, and of its turn.
fn travel_time(d: f64, top: f64, acc: f64) -> f64 {
    let ramp = top * top / (2.0 * acc);
    if d <= ramp {
        (2.0 * d / acc).sqrt()
    } else {
        top / acc + (d - ramp) / top
    }
}

/// Whether a robot heading `yaw` backs up toward bearing `bearing` (it lies behind), and how
/// far it turns to face the way it drives \[rad\].
fn heading_to(yaw: f64, bearing: f64) -> (bool, f64) {
    let ahead = angle_diff(bearing, yaw).abs();
    if ahead > PI / 2.0 {
        (true, PI - ahead)
    } else {
        (false, ahead)
    }
}
