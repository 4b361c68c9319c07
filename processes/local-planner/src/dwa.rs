//! The dynamic window approach (Sec. III), its adaptive weights (Sec. III.A) and its fusion
//! with the global path (Sec. IV), one cycle at a time.
//!
//! A cycle: the dynamic window V = V1 ∩ V2 from the limits and what the accelerations reach
//! in one control period; every sampled (v, w) is rolled out with the motion model (eq. 4);
//! a rollout is admissible when it never comes within the robot radius of an obstacle and the
//! robot, braking at acc_v, can still stop within the clearance it keeps along the rollout; admissible rollouts are scored with eq. 5
//! (eq. 6 for the smoothed variant), each term normalised by its sum over the admissible set.

use crate::config::{LocalPlannerConfig, Variant};
use crate::obstacles::{DistanceField, ScanObstacles};
use crate::tracks::{Track, Tracker, MAX_OBSTACLE_SPEED};
use shared_types::messages::{DwaWeights, PlannerState, Twist2D};
use std::f64::consts::PI;

/// A point in the map frame \[m\].
type Point = (f64, f64);

/// Scan points farther than this from every mapped obstacle are not on the map \[m\].
pub const UNMAPPED_CLEARANCE: f64 = 0.1;
/// Rollout points within this many memo cells of the robot get exact clearances (see
/// `LocalPlannerConfig::clearance_memo_cell`).
const MEMO_EXACT_CELLS: f64 = 3.0;

/// The robot's state as the planner sees it: pose in the map frame and body velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotState {
    /// x \[m\].
    pub x: f64,
    /// y \[m\].
    pub y: f64,
    /// Heading \[rad\].
    pub yaw: f64,
    /// Forward speed [m/s].
    pub v: f64,
    /// Sideways speed [m/s] (holonomic bases).
    pub vy: f64,
    /// Yaw rate [rad/s].
    pub w: f64,
}

/// What one cycle decided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The command.
    pub twist: Twist2D,
    /// The weights used (after adaptation).
    pub weights: DwaWeights,
    /// The planner's state.
    pub state: PlannerState,
    /// Index of the sub-target being tracked.
    pub sub_target: usize,
    /// Admissible samples this cycle.
    pub admissible: usize,
    /// Samples rolled out this cycle.
    pub samples: usize,
}

/// eq. 4: one step of the motion model.
#[inline]
pub fn motion_step(x: f64, y: f64, yaw: f64, v: f64, vy: f64, w: f64, dt: f64) -> (f64, f64, f64) {
    let (s, c) = yaw.sin_cos();
    (
        x + (v * c - vy * s) * dt,
        y + (v * s + vy * c) * dt,
        yaw + w * dt,
    )
}

/// `a - b` wrapped to (-pi, pi].
#[inline]
pub fn angle_diff(a: f64, b: f64) -> f64 {
    let mut d = (a - b) % (2.0 * PI);
    if d > PI {
        d -= 2.0 * PI;
    } else if d <= -PI {
        d += 2.0 * PI;
    }
    d
}

/// The dynamic window V1 ∩ V2 (Sec. III b): speeds the limits allow that the accelerations
/// reach within one control period. Returns (v_lo, v_hi, w_lo, w_hi).
pub fn dynamic_window(c: &LocalPlannerConfig, v: f64, w: f64) -> (f64, f64, f64, f64) {
    let t = c.control_period;
    let v_lo = (v - c.acc_v * t).max(c.min_v);
    let v_hi = (v + c.acc_v * t).min(c.max_v);
    let w_lo = (w - c.acc_w * t).max(-c.max_w);
    let w_hi = (w + c.acc_w * t).min(c.max_w);
    // A state outside the limits (e.g. after a bad command) still gets a window: clamp it.
    (
        v_lo.min(v_hi),
        v_hi.max(v_lo),
        w_lo.min(w_hi),
        w_hi.max(w_lo),
    )
}

/// Sec. III.A, as PAPER-NOTES resolves it: far from obstacles (dist_min > dist_safe) alpha and
/// gamma grow and beta shrinks; close, beta grows and gamma (and alpha) shrink. The change is
/// `gain * tanh(dist_min / dist_safe - 1)`, continuous through dist_min = dist_safe.
pub fn adaptive_weights(c: &LocalPlannerConfig, dist_min: f64) -> (f64, f64, f64) {
    let s = c.adaptive_gain * (dist_min / c.dist_safe - 1.0).tanh();
    (c.alpha * (1.0 + s), c.beta * (1.0 - s), c.gamma * (1.0 + s))
}

/// The samples of one axis of the dynamic window: `lo`, `lo + res`, ..., and the window's
/// edge `hi` itself (unless the grid already ends there), so the extremes are always tried.
pub fn window_samples(lo: f64, hi: f64, res: f64) -> impl Iterator<Item = f64> {
    let n = ((hi - lo) / res + 1e-9).floor() as usize + 1;
    let last = lo + (n - 1) as f64 * res;
    let edge = (hi - last > 1e-9).then_some(hi);
    (0..n).map(move |i| lo + i as f64 * res).chain(edge)
}

/// The heading term: pi minus the angle between the heading at `end` and the direction from
/// `end` to `target` (eq. 5's head, and eq. 6's head_smooth toward the smooth point).
#[inline]
pub fn heading_score(end: (f64, f64, f64), target: (f64, f64)) -> f64 {
    let bearing = (target.1 - end.1).atan2(target.0 - end.0);
    PI - angle_diff(bearing, end.2).abs()
}

#[derive(Debug, Clone, Copy, Default)]
struct Sample {
    v: f64,
    w: f64,
    head: f64,
    dist: f64,
    smooth: f64,
}

/// Nav2's progress checker: the robot must move `distance` within `time`.
#[derive(Debug, Clone, Copy, Default)]
struct ProgressChecker {
    anchor: Option<(f64, f64, f64)>,
}

impl ProgressChecker {
    /// True when the robot has not moved far enough since the anchor for too long.
    fn stuck(&mut self, x: f64, y: f64, now: f64, distance: f64, time: f64) -> bool {
        match self.anchor {
            None => {
                self.anchor = Some((x, y, now));
                false
            }
            Some((ax, ay, at)) => {
                if (x - ax).hypot(y - ay) >= distance {
                    self.anchor = Some((x, y, now));
                    false
                } else if now - at >= time {
                    self.anchor = Some((x, y, now));
                    true
                } else {
                    false
                }
            }
        }
    }

    fn reset(&mut self) {
        self.anchor = None;
    }
}

/// A memo of the static clearance (map and mapped scan points: what does not move) on a fine
/// grid around the robot, valid for one cycle. Rollouts of one cycle fan out from one pose and
/// cross the same ground again and again (thousands of rollouts at MPPI sizes), so most points
/// are answered by a lookup.
#[derive(Debug, Clone, Default)]
struct ClearanceMemo {
    /// The robot's position this cycle: points near it are not memoised.
    robot: (f64, f64),
    /// The exact static clearance at the robot's position, once computed.
    at_robot: Option<f64>,
    origin: (f64, f64),
    cell: f64,
    inv_cell: f64,
    side: usize,
    generation: u32,
    /// Generation in which each cell was filled.
    stamp: Vec<u32>,
    value: Vec<f32>,
}

impl ClearanceMemo {
    /// Starts a cycle: a window of `2 * reach` around `centre` with cells of `cell` \[m\].
    fn begin(&mut self, centre: (f64, f64), reach: f64, cell: f64) {
        self.cell = cell;
        self.inv_cell = 1.0 / cell;
        self.side = ((2.0 * reach * self.inv_cell).ceil() as usize).max(1);
        self.robot = centre;
        self.at_robot = None;
        self.origin = (centre.0 - reach, centre.1 - reach);
        let n = self.side * self.side;
        if self.stamp.len() < n {
            self.stamp.resize(n, 0);
            self.value.resize(n, 0.0);
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.fill(0);
            self.generation = 1;
        }
    }

    /// The memo cell of (x, y) and its centre, when inside the window.
    #[inline]
    fn cell_of(&self, x: f64, y: f64) -> Option<(usize, (f64, f64))> {
        let cx = ((x - self.origin.0) * self.inv_cell).floor();
        let cy = ((y - self.origin.1) * self.inv_cell).floor();
        if cx < 0.0 || cy < 0.0 || cx >= self.side as f64 || cy >= self.side as f64 {
            return None;
        }
        let centre = (
            self.origin.0 + (cx + 0.5) * self.cell,
            self.origin.1 + (cy + 0.5) * self.cell,
        );
        Some((cy as usize * self.side + cx as usize, centre))
    }
}

/// The local planner: DWA over a distance field and the latest scan, tracking sub-targets.
#[derive(Debug, Clone)]
pub struct LocalPlanner {
    config: LocalPlannerConfig,
    field: Option<DistanceField>,
    scan: ScanObstacles,
    /// Scan points the map does not explain (something not on the map), as tracked objects
    /// that may move.
    tracker: Tracker,
    split: (Vec<Point>, Vec<Point>),
    path: Vec<(f64, f64)>,
    sub_target: usize,
    progress: ProgressChecker,
    samples: Vec<Sample>,
    memo: std::cell::RefCell<ClearanceMemo>,
}

impl LocalPlanner {
    /// A planner with `config` (validated) and no map, scan or path yet.
    pub fn new(config: LocalPlannerConfig) -> Result<Self, shared_types::config::ConfigError> {
        config.validate()?;
        let (n, _) = config.sizes();
        Ok(LocalPlanner {
            config,
            field: None,
            scan: ScanObstacles::default(),
            tracker: Tracker::default(),
            split: (Vec::new(), Vec::new()),
            path: Vec::new(),
            sub_target: 0,
            progress: ProgressChecker::default(),
            samples: Vec::with_capacity(n),
            memo: Default::default(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LocalPlannerConfig {
        &self.config
    }

    /// Sets the static map (builds its distance field).
    pub fn set_map(&mut self, grid: &map_server::OccupancyGrid) {
        let mut field = DistanceField::new(grid, 65);
        // exact wherever admissibility is decided: within the radius plus a cell
        field.set_exact_within(self.config.robot_radius + grid.info.resolution);
        self.field = Some(field);
    }

    /// True once a map was set.
    pub fn has_map(&self) -> bool {
        self.field.is_some()
    }

    /// Sets the global path (start first, goal last); tracking starts at its second point.
    /// An empty path clears it (no plan: stand still).
    pub fn set_path(&mut self, points: &[(f64, f64)]) {
        self.path.clear();
        self.path.extend_from_slice(points);
        self.sub_target = if points.len() > 1 { 1 } else { 0 };
        self.progress.reset();
    }

    /// True when there is a path to follow.
    pub fn has_path(&self) -> bool {
        !self.path.is_empty()
    }

    /// The path being followed.
    pub fn path(&self) -> &[(f64, f64)] {
        &self.path
    }

    /// Replaces the scan obstacles (beams from `pose`, see [`ScanObstacles::update`]) taken
    /// at time `stamp_s` [s, the clock of [`LocalPlanner::step`]].
    ///
    /// Points the map explains (within [`UNMAPPED_CLEARANCE`] of a mapped obstacle) are kept
    /// as they are. The others belong to something not on the map: they are cut into objects
    /// tracked from scan to scan ([`Tracker`]), and rollouts see each moved by its estimated
    /// velocity times the look-ahead time, so an obstacle coming at the robot is avoided where
    /// it will be, not where it was.
    #[allow(clippy::too_many_arguments)]
    pub fn set_scan(
        &mut self,
        pose: (f64, f64, f64),
        angle_min: f64,
        angle_increment: f64,
        ranges: &[f32],
        range_min: f64,
        range_max: f64,
        stamp_s: f64,
    ) {
        let c = &self.config;
        let reach = c.max_v * c.predict_time + c.dist_cap + c.robot_radius;
        // what may move matters from farther away: as far as the robot and an obstacle can
        // close within the obstacle horizon
        let unmapped_reach = reach + (c.max_v + MAX_OBSTACLE_SPEED) * c.obstacle_horizon;
        let bucket = (c.dist_cap / 2.0).max(0.25);
        self.scan.update(
            pose,
            angle_min,
            angle_increment,
            ranges,
            range_min,
            range_max,
            unmapped_reach,
            bucket,
        );
        let (mut mapped, mut unmapped) = std::mem::take(&mut self.split);
        mapped.clear();
        unmapped.clear();
        for &p in self.scan.points() {
            let explained = self
                .field
                .as_ref()
                .is_some_and(|f| f.clearance(p.0, p.1) <= UNMAPPED_CLEARANCE);
            if explained || self.field.is_none() {
                mapped.push(p);
            } else {
                unmapped.push(p);
            }
        }
        self.scan
            .set_points((pose.0, pose.1), &mapped, reach, bucket);
        self.tracker.update((pose.0, pose.1), &unmapped, stamp_s);
        self.split = (mapped, unmapped);
    }

    /// What the scan sees that is not on the map, as tracked objects.
    pub fn tracks(&self) -> &[Track] {
        self.tracker.tracks()
    }

    /// Clearance of a point: the nearer of the static map and the scan, capped at `dist_cap`.
    /// The scan is only searched within the static clearance: nothing farther can be nearer.
    pub fn clearance(&self, x: f64, y: f64) -> f64 {
        self.clearance_at(x, y, 0.0)
    }

    /// Clearance of a point `tau` seconds ahead: unmapped obstacles moved by their velocity.
    pub fn clearance_at(&self, x: f64, y: f64, tau: f64) -> f64 {
        self.moving_clearance(x, y, tau, self.static_clearance(x, y))
    }

    /// The nearer of the map and the mapped scan points, capped at `dist_cap`.
    fn static_clearance(&self, x: f64, y: f64) -> f64 {
        let cap = self.config.dist_cap;
        let map = self
            .field
            .as_ref()
            .map_or(cap, |f| f.clearance(x, y))
            .min(cap);
        self.scan.clearance(x, y, map)
    }

    /// `nearer` or the tracked objects, each moved by its velocity for `tau`, when nearer.
    fn moving_clearance(&self, x: f64, y: f64, tau: f64, nearer: f64) -> f64 {
        self.tracker.clearance(x, y, tau, nearer)
    }

    /// [`Self::clearance_at`] for rollouts: the static part through this cycle's memo (a lower
    /// bound within half a memo cell's diagonal), the moving part exact.
    fn rollout_clearance(&self, x: f64, y: f64, tau: f64) -> f64 {
        let memo_cell = self.config.clearance_memo_cell;
        if memo_cell <= 0.0 {
            return self.clearance_at(x, y, tau);
        }
        let mut memo = self.memo.borrow_mut();
        let near = MEMO_EXACT_CELLS * memo_cell;
        let (rx, ry) = memo.robot;
        let d2 = (x - rx) * (x - rx) + (y - ry) * (y - ry);
        if d2 < near * near {
            // every rollout starts at the robot (and one that stands still stays there)
            let static_ = if d2 == 0.0 {
                *memo
                    .at_robot
                    .get_or_insert_with(|| self.static_clearance(x, y))
            } else {
                self.static_clearance(x, y)
            };
            return self.moving_clearance(x, y, tau, static_);
        }
        let static_ = match memo.cell_of(x, y) {
            Some((i, centre)) => {
                if memo.stamp[i] != memo.generation {
                    memo.stamp[i] = memo.generation;
                    memo.value[i] = self.static_clearance(centre.0, centre.1) as f32;
                }
                (memo.value[i] as f64 - memo_cell * std::f64::consts::FRAC_1_SQRT_2).max(0.0)
            }
            None => self.static_clearance(x, y),
        };
        self.moving_clearance(x, y, tau, static_)
    }

    fn goal(&self) -> Option<(f64, f64)> {
        self.path.last().copied()
    }

    /// Advances the sub-target past points the robot has reached or passed.
    fn update_sub_target(&mut self, x: f64, y: f64) {
        if !self.config.variant.uses_path() {
            self.sub_target = self.path.len().saturating_sub(1);
            return;
        }
        while self.sub_target + 1 < self.path.len() {
            let (tx, ty) = self.path[self.sub_target];
            let (nx, ny) = self.path[self.sub_target + 1];
            let reached = (tx - x).hypot(ty - y) < self.config.sub_target_radius;
            // passed: the robot is nearer the next point than the current one is
            let passed = (nx - x).hypot(ny - y) < (nx - tx).hypot(ny - ty);
            if reached || passed {
                self.sub_target += 1;
            } else {
                break;
            }
        }
    }

    /// One cycle at time `now` \[s\] (any monotonic clock: it only feeds the progress checker).
    pub fn step(&mut self, robot: RobotState, now: f64) -> Decision {
        let c = self.config.clone();
        let fixed = DwaWeights {
            alpha: c.alpha as f32,
            beta: c.beta as f32,
            gamma: c.gamma as f32,
            smooth: 0.0,
        };
        let stand = |state, weights, sub_target| Decision {
            twist: Twist2D::ZERO,
            weights,
            state,
            sub_target,
            admissible: 0,
            samples: 0,
        };
        let Some(goal) = self.goal() else {
            return stand(PlannerState::Idle, fixed, 0);
        };
        if self.field.is_none() {
            return stand(PlannerState::Idle, fixed, 0);
        }
        if (goal.0 - robot.x).hypot(goal.1 - robot.y) < c.goal_tolerance {
            self.sub_target = self.path.len() - 1;
            return stand(PlannerState::GoalReached, fixed, self.sub_target);
        }
        self.update_sub_target(robot.x, robot.y);
        let target = self.path[self.sub_target];
        let smooth_point = if c.variant == Variant::Smoothed {
            self.path.get(self.sub_target + 1).copied()
        } else {
            None
        };
        // weights: fixed for classic, adapted to the current clearance otherwise
        let dist_min = self.clearance(robot.x, robot.y);
        let (alpha, beta, gamma) = match c.variant {
            Variant::Classic => (c.alpha, c.beta, c.gamma),
            _ => adaptive_weights(&c, dist_min),
        };
        let smooth_w = if smooth_point.is_some() {
            c.smooth_weight
        } else {
            0.0
        };
        let weights = DwaWeights {
            alpha: alpha as f32,
            beta: beta as f32,
            gamma: gamma as f32,
            smooth: smooth_w as f32,
        };

        let (v_lo, v_hi, w_lo, w_hi) = dynamic_window(&c, robot.v, robot.w);
        let steps = (c.predict_time / c.sim_step).round() as usize;
        if c.clearance_memo_cell > 0.0 {
            // as far as a rollout reaches, plus a cell
            let reach = c.max_v.max(c.max_vy) * c.predict_time + c.clearance_memo_cell;
            self.memo
                .get_mut()
                .begin((robot.x, robot.y), reach, c.clearance_memo_cell);
        }
        self.samples.clear();
        let mut rolled = 0;
        for v in window_samples(v_lo, v_hi, c.v_resolution) {
            for w in window_samples(w_lo, w_hi, c.w_resolution) {
                rolled += 1;
                if let Some(s) = self.rollout(&c, robot, v, w, steps, target, smooth_point) {
                    self.samples.push(s);
                }
            }
        }
        let admissible = self.samples.len();
        let blocked_now = admissible == 0;
        let stuck = !blocked_now
            && self
                .progress
                .stuck(robot.x, robot.y, now, c.progress_distance, c.progress_time);
        if blocked_now {
            // Brake as hard as the limits allow; the yaw rate stays free within the window,
            // so steer the braking arc to where it keeps the most clearance.
            let t = c.control_period;
            let v = if robot.v > 0.0 {
                (robot.v - c.acc_v * t).max(0.0)
            } else {
                (robot.v + c.acc_v * t).min(0.0)
            };
            // An obstacle that is coming at the robot is not escaped by stopping: while
            // something unmapped moves, every reachable speed is a candidate too, and the
            // arc that keeps the most clearance wins (the slower one on a tie).
            let escape = self.tracker.any_moving();
            let (s_lo, s_hi) = if escape { (v_lo, v_hi) } else { (v, v) };
            let mut best: (f64, f64, f64) = (f64::NEG_INFINITY, v, 0.0);
            for vv in window_samples(s_lo, s_hi, c.v_resolution) {
                for w in window_samples(w_lo, w_hi, c.w_resolution) {
                    let clear = self.braking_clearance(&c, robot, vv, w, steps);
                    if clear > best.0 + 1e-9 || (clear > best.0 - 1e-9 && vv < best.1) {
                        best = (clear, vv, w);
                    }
                }
            }
            let (v, best) = (best.1, (best.0, best.2));
            return Decision {
                twist: Twist2D {
                    v_x: v,
                    v_y: 0.0,
                    w: best.1,
                },
                weights,
                state: PlannerState::Blocked,
                sub_target: self.sub_target,
                admissible: 0,
                samples: rolled,
            };
        }
        let (v, w) = match self.turn_to_drive_off(&c, robot, steps, target) {
            Some(w) => (0.0, w),
            None => {
                // eq. 5 / 6: each term normalised by its sum over the admissible samples
                let (mut sh, mut sd, mut sv, mut ss) = (0.0, 0.0, 0.0, 0.0);
                for s in &self.samples {
                    sh += s.head;
                    sd += s.dist;
                    sv += s.v.abs();
                    ss += s.smooth;
                }
                let norm = |x: f64, sum: f64| if sum > 0.0 { x / sum } else { 0.0 };
                let mut best = (f64::NEG_INFINITY, 0.0, 0.0);
                for s in &self.samples {
                    let g = alpha * norm(s.head, sh)
                        + beta * norm(s.dist, sd)
                        + gamma * norm(s.v.abs(), sv)
                        + smooth_w * norm(s.smooth, ss);
                    if g > best.0 {
                        best = (g, s.v, s.w);
                    }
                }
                (best.1, best.2)
            }
        };
        Decision {
            twist: Twist2D {
                v_x: v,
                v_y: 0.0,
                w,
            },
            weights,
            state: if stuck {
                PlannerState::Blocked
            } else {
                PlannerState::Tracking
            },
            sub_target: self.sub_target,
            admissible,
            samples: rolled,
        }
    }

    /// The turn in place to make when turning in place is all the robot may do (every
    /// admissible sample has v = 0), or `None` when some sample drives.
    ///
    /// Eq. 5 alone then keeps it facing its sub-target and turns it a hair either way, tick
    /// after tick: a robot left facing a corner it cannot drive past (pushed there by
    /// something that moved) stayed there for good, and the global planner's replans gave it
    /// the same path. Instead it turns, as fast as the window allows, toward the nearest
    /// heading from which a slow straight drive is admissible (on a tie, the side of the
    /// sub-target), until some sample drives again. Not while something unmapped moves: then
    /// the clearance term, which sees where it is going, picks the turn (turning away from
    /// an oncoming obstacle's path this way let it hit the robot in a lockstep run).
    fn turn_to_drive_off(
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
        let drives_off = |yaw: f64| {
            let probe = RobotState {
                yaw,
                v: 0.0,
                vy: 0.0,
                w: 0.0,
                ..robot
            };
            self.rollout(c, probe, c.v_resolution, 0.0, steps, target, None)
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

    /// The smallest clearance along the arc of (v, w) over `steps` (no admissibility test).
    fn braking_clearance(
        &self,
        c: &LocalPlannerConfig,
        robot: RobotState,
        v: f64,
        w: f64,
        steps: usize,
    ) -> f64 {
        let (mut x, mut y, mut yaw) = (robot.x, robot.y, robot.yaw);
        let mut min_clear = self.rollout_clearance(x, y, 0.0);
        for k in 0..steps {
            (x, y, yaw) = motion_step(x, y, yaw, v, 0.0, w, c.sim_step);
            min_clear = min_clear.min(self.rollout_clearance(x, y, (k + 1) as f64 * c.sim_step));
        }
        min_clear
    }

    /// The clearance a rollout must stay above: the robot radius plus the safety margin, or,
    /// when the robot already is inside the margin (pushed there by something that moved), just
    /// below where it is, so that rollouts that do not go deeper stay admissible and the robot
    /// can back out instead of freezing. Never the radius itself: that is a collision.
    fn clearance_floor(&self, c: &LocalPlannerConfig, start_clearance: f64) -> f64 {
        const SLACK: f64 = 1e-6;
        (c.robot_radius + c.safety_margin)
            .min(start_clearance - SLACK)
            .max(c.robot_radius)
    }

    /// The closest the robot comes to a moving unmapped point after a rollout that ends at
    /// `end` at time `t_end` with speed `v`, when both go on straight for the obstacle horizon
    /// (the robot along its final heading, the points at their estimated velocity); `cap` when
    /// nothing moves or nothing comes closer. A velocity-obstacle test beyond the rollout.
    fn closest_approach(&self, end: (f64, f64, f64), v: f64, t_end: f64, cap: f64) -> f64 {
        let horizon = self.config.obstacle_horizon;
        if horizon <= 0.0 {
            return cap;
        }
        self.tracker.closest_approach(end, v, t_end, horizon, cap)
    }

    /// Rolls (v, w) out for `steps` (eq. 4) and scores it; `None` when inadmissible.
    #[allow(clippy::too_many_arguments)]
    fn rollout(
        &self,
        c: &LocalPlannerConfig,
        robot: RobotState,
        v: f64,
        w: f64,
        steps: usize,
        target: (f64, f64),
        smooth_point: Option<(f64, f64)>,
    ) -> Option<Sample> {
        // eq. 4 stepped with a rotating heading vector: one sin/cos per rollout, not per step
        let (mut x, mut y, mut yaw) = (robot.x, robot.y, robot.yaw);
        let (mut sin, mut cos) = yaw.sin_cos();
        let (dsin, dcos) = (w * c.sim_step).sin_cos();
        let step = v * c.sim_step;
        let mut min_clear = self.rollout_clearance(x, y, 0.0);
        let floor = self.clearance_floor(c, min_clear);
        for k in 0..steps {
            x += step * cos;
            y += step * sin;
            (sin, cos) = (sin * dcos + cos * dsin, cos * dcos - sin * dsin);
            yaw += w * c.sim_step;
            let d = self.rollout_clearance(x, y, (k + 1) as f64 * c.sim_step);
            if d <= floor {
                return None;
            }
            min_clear = min_clear.min(d);
        }
        // The robot must be able to stop in the free space it has (PAPER-NOTES): braking at
        // acc_v from v takes v^2 / (2 acc_v) of the clearance beyond the robot's radius and
        // margin (beyond the radius alone when it already is inside the margin).
        let free = min_clear
            - if floor < c.robot_radius + c.safety_margin {
                c.robot_radius
            } else {
                floor
            };
        if v * v / (2.0 * c.acc_v) > free {
            return None;
        }
        let end = (x, y, yaw);
        let ahead = self.closest_approach(end, v, steps as f64 * c.sim_step, min_clear);
        Some(Sample {
            v,
            w,
            head: heading_score(end, target),
            dist: min_clear.min(ahead).min(c.dist_cap),
            smooth: smooth_point.map_or(0.0, |p| heading_score(end, p)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_is_limits_intersected_with_reachable() {
        let c = LocalPlannerConfig::default();
        let (v_lo, v_hi, w_lo, w_hi) = dynamic_window(&c, 0.5, 0.0);
        assert!((v_lo - 0.48).abs() < 1e-12 && (v_hi - 0.52).abs() < 1e-12);
        assert!(
            (w_hi - 5f64.to_radians()).abs() < 1e-12 && (w_lo + 5f64.to_radians()).abs() < 1e-12
        );
        let (v_lo, v_hi, _, _) = dynamic_window(&c, 0.0, 0.0);
        assert_eq!(v_lo, 0.0);
        assert!((v_hi - 0.02).abs() < 1e-12);
        let (_, v_hi, _, w_hi) = dynamic_window(&c, 1.0, c.max_w);
        assert_eq!(v_hi, 1.0);
        assert_eq!(w_hi, c.max_w);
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
        let (x, y, yaw) = motion_step(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.5);
        assert_eq!((x, y, yaw), (0.5, 0.0, 0.0));
        let (x, y, _) = motion_step(0.0, 0.0, PI / 2.0, 1.0, 0.0, 0.0, 1.0);
        assert!(x.abs() < 1e-12 && (y - 1.0).abs() < 1e-12);
        // holonomic: v_y moves sideways
        let (x, y, _) = motion_step(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0);
        assert!(x.abs() < 1e-12 && (y - 1.0).abs() < 1e-12);
        let (_, _, yaw) = motion_step(0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 2.0);
        assert!((yaw - 0.6).abs() < 1e-12);
    }

    #[test]
    fn adaptive_rule_direction_and_continuity() {
        let c = LocalPlannerConfig::default();
        let (a_far, b_far, g_far) = adaptive_weights(&c, 3.0 * c.dist_safe);
        assert!(a_far > c.alpha && g_far > c.gamma && b_far < c.beta);
        let (a_near, b_near, g_near) = adaptive_weights(&c, 0.2 * c.dist_safe);
        assert!(b_near > c.beta && g_near < c.gamma && a_near < c.alpha);
        let at = adaptive_weights(&c, c.dist_safe);
        assert_eq!(at, (c.alpha, c.beta, c.gamma));
        let e = 1e-6;
        let below = adaptive_weights(&c, c.dist_safe - e);
        let above = adaptive_weights(&c, c.dist_safe + e);
        assert!((below.0 - above.0).abs() < 1e-5 && (below.1 - above.1).abs() < 1e-5);
    }

    #[test]
    fn heading_score_is_pi_minus_the_error() {
        assert!((heading_score((0.0, 0.0, 0.0), (1.0, 0.0)) - PI).abs() < 1e-12);
        assert!(heading_score((0.0, 0.0, 0.0), (-1.0, 0.0)).abs() < 1e-12);
        assert!((heading_score((0.0, 0.0, 0.0), (0.0, 1.0)) - PI / 2.0).abs() < 1e-12);
    }

    /// A planner on an empty 20 m x 10 m room (0.1 m cells, walls around) with a straight
    /// path along y = 5 from x = 2 to x = 18.
    fn planner_in_a_room() -> LocalPlanner {
        let (w, h) = (200, 100);
        let mut cells = vec![map_server::grid::FREE; w * h];
        for r in 0..h {
            for c in 0..w {
                if r == 0 || c == 0 || r == h - 1 || c == w - 1 {
                    cells[r * w + c] = map_server::grid::OCCUPIED;
                }
            }
        }
        let grid = map_server::OccupancyGrid {
            info: map_server::grid::GridInfo {
                width: w,
                height: h,
                resolution: 0.1,
                origin: Default::default(),
            },
            cells,
        };
        let mut lp = LocalPlanner::new(LocalPlannerConfig::default()).unwrap();
        lp.set_map(&grid);
        lp.set_path(&[(2.0, 5.0), (18.0, 5.0)]);
        lp
    }

    /// Beams (1 deg apart, from angle 0 in the robot frame) that hit only a disc.
    fn scan_of_disc(robot: (f64, f64, f64), centre: (f64, f64), radius: f64) -> Vec<f32> {
        (0..360)
            .map(|i| {
                let a = robot.2 + (i as f64).to_radians();
                let (ox, oy) = (robot.0 - centre.0, robot.1 - centre.1);
                let b = ox * a.cos() + oy * a.sin();
                let disc = b * b - (ox * ox + oy * oy - radius * radius);
                let t = -b - disc.max(0.0).sqrt();
                if disc >= 0.0 && t > 0.0 {
                    t as f32
                } else {
                    f32::INFINITY
                }
            })
            .collect()
    }

    #[test]
    fn a_head_on_obstacle_beyond_the_rollouts_is_seen_and_makes_the_robot_turn_aside() {
        // The disc is 6 m ahead on the path, coming at 0.5 m/s: no 2 s rollout reaches it,
        // but going on straight meets it, so the planner must already steer off the path.
        let mut lp = planner_in_a_room();
        let robot = RobotState {
            x: 4.0,
            y: 5.0,
            v: 0.8,
            ..RobotState::default()
        };
        let pose = (robot.x, robot.y, robot.yaw);
        for k in 0..10 {
            let t = k as f64 * 0.1;
            let centre = (10.0 - 0.5 * t, 5.0);
            let ranges = scan_of_disc(pose, centre, 0.3);
            lp.set_scan(pose, 0.0, 1f64.to_radians(), &ranges, 0.05, 30.0, t);
        }
        assert_eq!(lp.tracks().len(), 1, "{:?}", lp.tracks());
        let (vx, vy) = lp.tracks()[0].velocity;
        assert!(
            (vx + 0.5).abs() < 0.1 && vy.abs() < 0.05,
            "velocity {vx}, {vy}"
        );
        let straight = lp.closest_approach((5.6, 5.0, 0.0), 0.8, 2.0, 2.0);
        let aside = lp.closest_approach((5.6, 5.3, 0.3), 0.8, 2.0, 2.0);
        assert!(
            straight < 0.1,
            "straight on meets the disc's front: {straight}"
        );
        assert!(aside > straight + 0.5, "turned away misses it: {aside}");
        let aware = lp.step(robot, 1.0);
        assert_eq!(aware.state, PlannerState::Tracking);
        // without the obstacle horizon the same planner holds its heading along the path (as
        // near as the window's samples allow); with it, it turns harder
        let mut blind = planner_in_a_room();
        blind.config.obstacle_horizon = 0.0;
        for k in 0..10 {
            let t = k as f64 * 0.1;
            let ranges = scan_of_disc(pose, (10.0 - 0.5 * t, 5.0), 0.3);
            blind.set_scan(pose, 0.0, 1f64.to_radians(), &ranges, 0.05, 30.0, t);
        }
        let held = blind.step(robot, 1.0);
        eprintln!("aware {:?}, blind {:?}", aware.twist, held.twist);
        assert!(held.twist.w.abs() <= lp.config.w_resolution);
        assert!(
            aware.twist.w.abs() > 2.0 * lp.config.w_resolution,
            "kept straight at the disc: {:?}",
            aware.twist
        );
    }

    #[test]
    fn a_robot_pushed_inside_the_safety_margin_can_still_move_away() {
        // 0.25 m from the bottom wall's face: inside radius + margin (0.3 m), outside the radius
        let mut lp = planner_in_a_room();
        let robot = RobotState {
            x: 6.0,
            y: 0.1 + 0.25,
            yaw: 0.0,
            ..RobotState::default()
        };
        let d = lp.step(robot, 0.0);
        assert_eq!(d.state, PlannerState::Tracking, "{d:?}");
        assert!(d.twist.v_x > 0.0, "frozen at the wall: {d:?}");
    }

    #[test]
    fn the_clearance_memo_never_overestimates_and_is_within_a_cell_diagonal() {
        let mut lp = planner_in_a_room();
        let pose = (1.2, 1.0, 0.3);
        // a disc the map does not have, seen by the scan, near the robot
        let ranges = scan_of_disc(pose, (2.0, 1.6), 0.3);
        lp.set_scan(pose, 0.0, 1f64.to_radians(), &ranges, 0.05, 30.0, 0.0);
        let cell = lp.config.clearance_memo_cell;
        lp.memo.get_mut().begin((pose.0, pose.1), 2.5, cell);
        let mut seed = 12345u64;
        let mut uniform = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..20_000 {
            let (x, y) = (0.1 + 3.5 * uniform(), 0.1 + 3.0 * uniform());
            let exact = lp.clearance_at(x, y, 0.0);
            let memo = lp.rollout_clearance(x, y, 0.0);
            assert!(memo <= exact + 1e-6, "over at ({x}, {y}): {memo} > {exact}");
            assert!(
                memo >= exact - cell * std::f64::consts::SQRT_2 - 1e-6,
                "too low at ({x}, {y}): {memo} vs {exact}"
            );
        }
    }

    #[test]
    fn progress_checker_fires_after_the_time_without_the_distance() {
        let mut p = ProgressChecker::default();
        assert!(!p.stuck(0.0, 0.0, 0.0, 0.5, 10.0));
        assert!(!p.stuck(0.1, 0.0, 5.0, 0.5, 10.0));
        assert!(p.stuck(0.2, 0.0, 10.0, 0.5, 10.0));
        assert!(!p.stuck(0.8, 0.0, 12.0, 0.5, 10.0));
    }
}
