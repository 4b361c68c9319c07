//! The dynamic window approach (Sec. III), its adaptive weights (Sec. III.A) and its fusion
//! with the global path (Sec. IV), one cycle at a time.
//!
//! A cycle: the dynamic window V = V1 ∩ V2 from the limits and what the accelerations reach
//! in one control period ([`window`]); every sampled (v, w) is rolled out with the motion
//! model (eq. 4) and kept when admissible ([`rollout`]): it never comes within the robot
//! radius plus the safety margin of an obstacle ([`clearance`]), and the robot, braking at
//! acc_v, can still stop within the clearance it keeps; admissible rollouts are scored with
//! eq. 5 (eq. 6 for the smoothed variant), each term normalised by its sum over the
//! admissible set ([`score`]). A robot that does not move on is reported blocked
//! ([`progress`]).

pub mod blockage;
pub mod body;
pub mod clearance;
pub mod progress;
pub mod refuge;
pub mod rollout;
pub mod score;
pub mod window;

pub use refuge::Refuge;
pub use score::{heading_score, Weights};
pub use window::{motion_step, turning_reach_speed, window_samples, VelocityWindow};

use crate::config::{LocalPlannerConfig, Variant};
use crate::obstacles::{DistanceField, ScanObstacles};
use crate::tracks::{Track, Tracker, MAX_OBSTACLE_SPEED};
use body::Body;
use clearance::ClearanceMemo;
use progress::ProgressChecker;
use rollout::Targets;
use score::{best_sample, Sample};
use shared_types::geometry::ScanGeometry;
use shared_types::messages::{DwaWeights, PlannerState, Pose2D, Twist2D};

/// A point in the map frame \[m\].
type Point = (f64, f64);

/// Scan points farther than this from every mapped obstacle are not on the map \[m\].
pub const UNMAPPED_CLEARANCE: f64 = 0.1;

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

impl RobotState {
    /// The pose part.
    pub fn pose(&self) -> Pose2D {
        Pose2D::new(self.x, self.y, self.yaw)
    }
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
    /// The robot stands in a moving obstacle's way (its swept region over the obstacle
    /// horizon reaches where the robot is) and the command does not take it out: every
    /// admissible rollout ends in some obstacle's way too, or none is admissible.
    pub threatened: bool,
}

/// The local planner: DWA over a distance field and the latest scan, tracking sub-targets.
#[derive(Debug, Clone)]
pub struct LocalPlanner {
    config: LocalPlannerConfig,
    /// The footprint as the clearance queries see it.
    body: Body,
    field: Option<DistanceField>,
    scan: ScanObstacles,
    /// Scan points the map does not explain (something not on the map), as tracked objects
    /// that may move.
    tracker: Tracker,
    /// Scratch: this scan's points the map explains, those it does not, and all of them.
    split: (Vec<Point>, Vec<Point>, Vec<Point>),
    path: Vec<Point>,
    sub_target: usize,
    progress: ProgressChecker,
    samples: Vec<Sample>,
    /// The last cycle that rolled out, for [`LocalPlanner::rollouts`].
    last_cycle: Option<Cycle>,
    memo: std::cell::RefCell<ClearanceMemo>,
    /// This cycle the margin shrinks with the speed ([`LocalPlanner::margin`]): the global
    /// path ahead is tight, or the robot is inside the full margin of the map's obstacles,
    /// and nothing the map does not have is near.
    tight: bool,
}

/// What a cycle that rolled out decided with: enough to list its rollouts afterwards.
#[derive(Debug, Clone, Copy)]
struct Cycle {
    robot: RobotState,
    window: VelocityWindow,
    weights: Weights,
    chosen: Option<(f64, f64)>,
}

/// One rollout of the last cycle, for viewers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RolloutView {
    /// Forward velocity \[m/s\].
    pub v: f64,
    /// Yaw rate \[rad/s\].
    pub w: f64,
    /// Its score by eq. 5 / 6, `None` when it was not admissible.
    pub score: Option<f64>,
}

/// The last cycle's rollouts: where they start, each one in the order sampled, and which one
/// the command is (`None`: the command was not a rollout's, as when turning in place).
#[derive(Debug, Clone, PartialEq)]
pub struct Rollouts {
    /// The robot at the cycle.
    pub robot: RobotState,
    /// Every sampled velocity pair.
    pub rollouts: Vec<RolloutView>,
    /// Index of the chosen one.
    pub chosen: Option<usize>,
}

impl LocalPlanner {
    /// A planner with `config` (validated) and no map, scan or path yet.
    pub fn new(config: LocalPlannerConfig) -> Result<Self, shared_types::config::ConfigError> {
        config.validate()?;
        let (n, _) = config.sizes();
        Ok(LocalPlanner {
            body: Body::of(&config)?,
            config,
            field: None,
            scan: ScanObstacles::default(),
            tracker: Tracker::default(),
            split: (Vec::new(), Vec::new(), Vec::new()),
            path: Vec::new(),
            sub_target: 0,
            progress: ProgressChecker::default(),
            samples: Vec::with_capacity(n),
            last_cycle: None,
            memo: Default::default(),
            tight: false,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LocalPlannerConfig {
        &self.config
    }

    /// The footprint as the clearance queries see it.
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// Runs the next cycles with `config` (validated), keeping the map, path, scan and tracks.
    /// The distance field stays as the map was built with
    /// ([`LocalPlannerConfig::MAP_PARAMETERS`] take effect with the next map).
    pub fn reconfigure(
        &mut self,
        config: LocalPlannerConfig,
    ) -> Result<(), shared_types::config::ConfigError> {
        config.validate()?;
        let (n, _) = config.sizes();
        self.samples.reserve(n.saturating_sub(self.samples.len()));
        self.body = Body::of(&config)?;
        self.config = config;
        Ok(())
    }

    /// Sets the static map (builds its distance field).
    pub fn set_map(&mut self, grid: &shared_types::grid::OccupancyGrid) {
        let mut field = DistanceField::new(grid, self.config.occupied_threshold);
        // exact wherever admissibility is decided: within the radius plus a cell
        field.set_exact_within(self.body.radius + grid.info.resolution);
        self.field = Some(field);
    }

    /// True once a map was set.
    pub fn has_map(&self) -> bool {
        self.field.is_some()
    }

    /// Sets the global path (start first, goal last); tracking starts at its second point.
    /// An empty path clears it (no plan: stand still).
    pub fn set_path(&mut self, points: &[Point]) {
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
    pub fn path(&self) -> &[Point] {
        &self.path
    }

    /// Replaces the scan obstacles with the returns of `ranges` (beams as `geometry` says),
    /// taken at time `stamp_s` [s, the clock of [`LocalPlanner::step`]].
    ///
    /// Points the map explains (within [`UNMAPPED_CLEARANCE`] of a mapped obstacle) are kept
    /// as they are. The others belong to something not on the map: they are cut into objects
    /// tracked from scan to scan ([`Tracker`]), and rollouts see each moved by its estimated
    /// velocity times the look-ahead time, so an obstacle coming at the robot is avoided where
    /// it will be, not where it was.
    pub fn set_scan(&mut self, geometry: &ScanGeometry, ranges: &[f32], stamp_s: f64) {
        let c = &self.config;
        let reach = c.max_v * c.predict_time + c.dist_cap + self.body.circumscribed;
        // what may move matters from farther away: as far as the robot and an obstacle can
        // close within the obstacle horizon
        let unmapped_reach = reach + (c.max_v + MAX_OBSTACLE_SPEED) * c.obstacle_horizon;
        let bucket = (c.dist_cap / 2.0).max(0.25);
        let (mut mapped, mut unmapped, mut returns) = std::mem::take(&mut self.split);
        ScanObstacles::returns(geometry, ranges, unmapped_reach, bucket, &mut returns);
        mapped.clear();
        unmapped.clear();
        for &p in &returns {
            let explained = self
                .field
                .as_ref()
                .is_some_and(|f| f.is_within(p.0, p.1, UNMAPPED_CLEARANCE));
            if explained || self.field.is_none() {
                mapped.push(p);
            } else {
                unmapped.push(p);
            }
        }
        let robot = (geometry.pose.x, geometry.pose.y);
        self.scan.set_points(robot, &mapped, reach, bucket);
        self.tracker.update(robot, &unmapped, stamp_s);
        self.split = (mapped, unmapped, returns);
    }

    /// How far the robot is from the goal along the path (0 without one) \[m\]: the length
    /// left from the point of the path nearest it, from the segment it tracks on.
    pub fn distance_to_go(&self, robot: RobotState) -> f64 {
        progress::remaining_along(
            &self.path,
            self.sub_target.saturating_sub(1),
            (robot.x, robot.y),
        )
    }

    /// True when the global path ahead, as far as a rollout reaches from the robot's place
    /// on it, takes the robot's body (facing along the path) closer to the map's obstacles than
    /// the robot radius plus the full safety margin and `tight_path_slack` (the robot strays
    /// that far from a path it tracks): the global planner took a gap that narrow on purpose
    /// (its lethal radius is the crawl margin's), and the robot must slow down to follow it.
    fn path_is_tight(&self, robot: RobotState) -> bool {
        const STEP: f64 = 0.05;
        let c = &self.config;
        let room = self.body.radius + c.safety_margin + c.tight_path_slack;
        let mut left = c.max_v * c.predict_time + self.body.circumscribed;
        let from = self.sub_target.saturating_sub(1);
        let mut start = progress::nearest_on_segment(&self.path, from, (robot.x, robot.y));
        for &next in &self.path[from + 1..] {
            let len = (next.0 - start.0).hypot(next.1 - start.1);
            // the body along the path, facing the way it goes
            let heading = (next.1 - start.1).atan2(next.0 - start.0);
            let n = (len.min(left) / STEP).ceil() as usize;
            for k in 0..=n {
                let f = if len > 0.0 {
                    (k as f64 * STEP).min(len.min(left)) / len
                } else {
                    0.0
                };
                let (x, y) = (
                    start.0 + f * (next.0 - start.0),
                    start.1 + f * (next.1 - start.1),
                );
                if self.body_static_within(Pose2D::new(x, y, heading), room) {
                    return true;
                }
            }
            left -= len;
            if left <= 0.0 {
                break;
            }
            start = next;
        }
        false
    }

    /// The margin a rollout at forward speed `v` keeps beyond the robot radius this cycle:
    /// the full safety margin, or when this cycle is tight (see `tight`) the speed-dependent
    /// one ([`LocalPlannerConfig::margin_at`]).
    pub(super) fn margin(&self, v: f64) -> f64 {
        if self.tight {
            self.config.margin_at(v)
        } else {
            self.config.safety_margin
        }
    }

    /// What the scan sees that is not on the map, as tracked objects.
    pub fn tracks(&self) -> &[Track] {
        self.tracker.tracks()
    }

    fn goal(&self) -> Option<Point> {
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

    /// The last cycle's rollouts with their scores (recomputed from what the cycle kept: a
    /// viewer's question, asked after the command went out); `None` before any cycle rolled
    /// out.
    pub fn rollouts(&self) -> Option<Rollouts> {
        let cycle = self.last_cycle?;
        let c = &self.config;
        let scores: Vec<f64> = score::sample_scores(&self.samples, &cycle.weights).collect();
        let mut admissible = self.samples.iter().zip(scores).peekable();
        let mut rollouts = Vec::new();
        let mut chosen = None;
        for v in cycle.window.v_samples(c.v_resolution) {
            for w in cycle.window.w_samples(c.w_resolution) {
                // the admissible samples are a subsequence of the window's, in its order
                let score = admissible
                    .next_if(|(s, _)| s.v == v && s.w == w)
                    .map(|(_, g)| g);
                if cycle.chosen == Some((v, w)) && score.is_some() {
                    chosen = Some(rollouts.len());
                }
                rollouts.push(RolloutView { v, w, score });
            }
        }
        Some(Rollouts {
            robot: cycle.robot,
            rollouts,
            chosen,
        })
    }

    /// One cycle at time `now` \[s\] (any monotonic clock: it only feeds the progress checker).
    pub fn step(&mut self, robot: RobotState, now: f64) -> Decision {
        let c = self.config.clone();
        let stand = |state, weights, sub_target| Decision {
            twist: Twist2D::ZERO,
            weights,
            state,
            sub_target,
            admissible: 0,
            samples: 0,
            threatened: false,
        };
        let fixed = wire_weights(&Weights::fixed(&c));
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
        // The margin shrinks with the speed where the path ahead is tight, and while the
        // robot is still within the full margin of the map's obstacles (it went in on a tight
        // path, or was pushed there): with the full margin back, every way out of where it
        // stands would be inadmissible. Never near what the map does not have (a box, a
        // person): that keeps the full margin.
        let room = self.body.radius + c.safety_margin;
        let inside = self.body_static_clearance(robot.pose()) < room;
        let unmapped_near = self.unmapped_clearance(robot.x, robot.y)
            < self.body.circumscribed + c.safety_margin + c.tight_path_slack;
        self.tight = !unmapped_near && (inside || self.path_is_tight(robot));
        let targets = Targets {
            sub_target: self.path[self.sub_target],
            smooth_point: if c.variant == Variant::Smoothed {
                self.path.get(self.sub_target + 1).copied()
            } else {
                None
            },
        };
        // weights: fixed for classic, adapted to the current clearance otherwise
        let mut weights = match c.variant {
            Variant::Classic => Weights::fixed(&c),
            _ => Weights::adaptive(&c, self.body_clearance_at(robot.pose(), 0.0)),
        };
        if targets.smooth_point.is_some() {
            weights.smooth = c.smooth_weight;
        }

        // no faster than the robot can turn onto the sub-target from
        let tolerance = if self.sub_target + 1 == self.path.len() {
            c.goal_tolerance
        } else {
            c.sub_target_radius
        };
        let v_cap = turning_reach_speed(robot.pose(), targets.sub_target, tolerance, c.max_w);
        let window = VelocityWindow::new(&c, robot.v, robot.w).capped(v_cap);
        let steps = (c.predict_time / c.sim_step).round() as usize;
        if c.clearance_memo_cell > 0.0 {
            // as far as a rollout reaches, plus a cell
            let reach = c.max_v.max(c.max_vy) * c.predict_time
                + (self.body.circumscribed - self.body.radius)
                + c.clearance_memo_cell;
            let starts = self.body.centres((robot.x, robot.y), robot.yaw.sin_cos());
            self.memo.get_mut().begin(
                (robot.x, robot.y),
                starts.map(|(x, y, _)| (x, y)),
                reach,
                c.clearance_memo_cell,
            );
        }
        self.samples.clear();
        let mut rolled = 0;
        for v in window.v_samples(c.v_resolution) {
            for w in window.w_samples(c.w_resolution) {
                rolled += 1;
                if let Some(s) = self.rollout(&c, robot, (v, w), steps, targets) {
                    self.samples.push(s);
                }
            }
        }
        // A rollout that leaves the robot in a moving obstacle's way is inadmissible whenever
        // another one is not: back off, step aside, or drive on out of its way. When every
        // one does, only the one that leaves it least deep in the way is admissible: scored
        // toward the sub-target, the robot would drive on at what comes (head-on, that is
        // into it), and standing, it waits for it.
        let in_way = |s: &Sample| rollout::in_way_at(s.way_gap, c.safety_margin);
        let out_of_way = self.samples.iter().filter(|s| !in_way(s)).count();
        if out_of_way > 0 && out_of_way < self.samples.len() {
            self.samples.retain(|s| !in_way(s));
        } else if out_of_way == 0 {
            let least_deep = self
                .samples
                .iter()
                .map(|s| s.way_gap)
                .fold(f64::NEG_INFINITY, f64::max);
            self.samples.retain(|s| s.way_gap >= least_deep);
        }
        let threatened = out_of_way == 0 && self.in_way((robot.x, robot.y), 0.0);
        let admissible = self.samples.len();
        self.last_cycle = Some(Cycle {
            robot,
            window,
            weights,
            chosen: None,
        });
        let decision = |twist, state| Decision {
            twist,
            weights: wire_weights(&weights),
            state,
            sub_target: self.sub_target,
            admissible,
            samples: rolled,
            threatened,
        };
        if admissible == 0 {
            let twist = self.braking_command(&c, robot, &window, steps);
            return decision(twist, PlannerState::Blocked);
        }
        let to_go = self.distance_to_go(robot);
        let stuck = self
            .progress
            .stuck(to_go, now, c.progress_distance, c.progress_time);
        let (v, w) = match self.turn_to_drive_off(&c, robot, steps, targets.sub_target) {
            Some(w) => (0.0, w),
            None => {
                let best = best_sample(&self.samples, &weights).map(|s| (s.v, s.w));
                if let Some(cycle) = self.last_cycle.as_mut() {
                    cycle.chosen = best;
                }
                best.unwrap_or((0.0, 0.0))
            }
        };
        let twist = Twist2D {
            v_x: v,
            v_y: 0.0,
            w,
        };
        let state = if stuck {
            PlannerState::Blocked
        } else {
            PlannerState::Tracking
        };
        decision(twist, state)
    }
}

/// The weights as `cmd_vel` carries them.
fn wire_weights(w: &Weights) -> DwaWeights {
    DwaWeights {
        alpha: w.alpha as f32,
        beta: w.beta as f32,
        gamma: w.gamma as f32,
        smooth: w.smooth as f32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The test scans' geometry: 360 beams 1 deg apart from `pose`, 0.05-30 m.
    fn scan_geometry(pose: (f64, f64, f64)) -> ScanGeometry {
        ScanGeometry {
            pose: Pose2D::new(pose.0, pose.1, pose.2),
            angle_min: 0.0,
            angle_increment: 1f64.to_radians(),
            range_min: 0.05,
            range_max: 30.0,
        }
    }

    /// Where `twist` takes `robot` in one 0.1 s control period, by the planner's own motion
    /// model, and its velocity then.
    fn driven(robot: RobotState, twist: Twist2D) -> RobotState {
        let pose = motion_step(robot.pose(), twist, 0.1);
        RobotState {
            x: pose.x,
            y: pose.y,
            yaw: pose.yaw,
            v: twist.v_x,
            vy: 0.0,
            w: twist.w,
        }
    }

    /// A planner on an empty 20 m x 10 m room (0.1 m cells, walls around) with a straight
    /// path along y = 5 from x = 2 to x = 18.
    fn planner_in_a_room() -> LocalPlanner {
        let (w, h) = (200, 100);
        let mut cells = vec![shared_types::grid::FREE; w * h];
        for r in 0..h {
            for c in 0..w {
                if r == 0 || c == 0 || r == h - 1 || c == w - 1 {
                    cells[r * w + c] = shared_types::grid::OCCUPIED;
                }
            }
        }
        let grid = shared_types::grid::OccupancyGrid {
            info: shared_types::grid::GridInfo {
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

    /// A second of scans (10 Hz) from `robot` of a disc of 0.3 m whose centre at time t is
    /// `centre(t)`: enough for the tracker to know its velocity.
    fn see_disc_moving(
        lp: &mut LocalPlanner,
        robot: (f64, f64, f64),
        centre: impl Fn(f64) -> (f64, f64),
    ) {
        for k in 0..10 {
            let t = k as f64 * 0.1;
            let ranges = scan_of_disc(robot, centre(t), 0.3);
            lp.set_scan(&scan_geometry(robot), &ranges, t);
        }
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
        see_disc_moving(&mut lp, pose, |t| (10.0 - 0.5 * t, 5.0));
        assert_eq!(lp.tracks().len(), 1, "{:?}", lp.tracks());
        let (vx, vy) = lp.tracks()[0].velocity;
        assert!(
            (vx + 0.5).abs() < 0.1 && vy.abs() < 0.05,
            "velocity {vx}, {vy}"
        );
        let straight = lp.closest_approach(Pose2D::new(5.6, 5.0, 0.0), 0.8, 2.0, 2.0);
        let aside = lp.closest_approach(Pose2D::new(5.6, 5.3, 0.3), 0.8, 2.0, 2.0);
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
        see_disc_moving(&mut blind, pose, |t| (10.0 - 0.5 * t, 5.0));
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
    fn when_every_command_ends_in_a_walker_s_way_the_one_least_deep_in_it_is_taken() {
        // a disc 4.5 m away, ahead and to the left, coming at 0.6 m/s at where the robot will
        // be: every command of the window is admissible for its 2 s, and every one leaves the
        // robot in the disc's way then
        let mut lp = planner_in_a_room();
        let robot = RobotState {
            x: 4.0,
            y: 5.0,
            v: 0.4,
            ..RobotState::default()
        };
        let pose = (robot.x, robot.y, robot.yaw);
        let (sin, cos) = 40f64.to_radians().sin_cos();
        see_disc_moving(&mut lp, pose, |t| {
            let along = 4.5 - 0.6 * t;
            (4.8 + along * cos, 5.0 + along * sin)
        });
        let d = lp.step(robot, 1.0);
        assert_eq!(d.state, PlannerState::Tracking, "{d:?}");
        // where each of the window's commands leaves the robot, and the room the disc's swept
        // region leaves it there
        let c = lp.config.clone();
        let steps = (c.predict_time / c.sim_step).round() as usize;
        let t_end = steps as f64 * c.sim_step;
        let room = |twist: Twist2D| {
            let mut p = robot.pose();
            for _ in 0..steps {
                p = motion_step(p, twist, c.sim_step);
            }
            lp.sweep_gap((p.x, p.y), t_end)
        };
        let window = lp.last_cycle.unwrap().window;
        let most = window
            .v_samples(c.v_resolution)
            .flat_map(|v| window.w_samples(c.w_resolution).map(move |w| (v, w)))
            .map(|(v, w)| {
                room(Twist2D {
                    v_x: v,
                    v_y: 0.0,
                    w,
                })
            })
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            most < c.safety_margin,
            "some command leaves the way: {most}"
        );
        // (within what the rollouts' own stepping leaves)
        assert!(room(d.twist) > most - 0.005, "{} of {most}", room(d.twist));
    }

    #[test]
    fn a_new_path_from_where_the_robot_is_is_taken_without_a_stop() {
        // driving at 0.8 m/s along y = 5, a replan bends the way up past x = 10
        let mut lp = planner_in_a_room();
        let mut robot = RobotState {
            x: 6.0,
            y: 5.0,
            v: 0.8,
            ..RobotState::default()
        };
        let mut slowest = f64::INFINITY;
        for k in 0..30 {
            if k == 5 {
                lp.set_path(&[(robot.x, robot.y), (10.0, 5.0), (12.0, 7.0), (18.0, 7.0)]);
            }
            let d = lp.step(robot, k as f64 * 0.1);
            assert_eq!(d.state, PlannerState::Tracking, "{d:?}");
            slowest = slowest.min(d.twist.v_x);
            robot = driven(robot, d.twist);
        }
        // never below what two cycles of braking leave
        let c = LocalPlannerConfig::default();
        assert!(
            slowest >= 0.8 - 2.0 * c.acc_v * c.control_period - 1e-9,
            "{slowest}"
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
    fn a_blocked_robot_backed_against_a_wall_by_a_walker_does_not_drive_into_the_wall() {
        // heading down toward the bottom wall (its cells end at y = 0.1) at 0.1 m/s, 0.1 m
        // from its face, a disc coming at it at 1 m/s from behind and to the left: every
        // rollout meets the disc, and the arcs that keep the most room from it lead into the
        // wall
        let mut lp = planner_in_a_room();
        let robot = RobotState {
            x: 6.0,
            y: 0.4,
            yaw: -0.6,
            v: 0.1,
            ..RobotState::default()
        };
        let pose = (robot.x, robot.y, robot.yaw);
        let (sin, cos) = (0.6f64.sin(), 0.6f64.cos());
        see_disc_moving(&mut lp, pose, |t| {
            let along = 1.4 - t;
            (6.0 - along * cos, robot.y + along * sin)
        });
        let d = lp.step(robot, 1.0);
        assert_eq!(d.state, PlannerState::Blocked, "{d:?}");
        let c = lp.config.clone();
        let mut p = robot.pose();
        for _ in 0..(c.predict_time / c.sim_step).round() as usize {
            p = motion_step(p, d.twist, c.sim_step);
            let clear = lp.body_static_clearance(p);
            assert!(
                clear >= lp.body.radius,
                "{:?} meets the wall at {p:?}: {clear}",
                d.twist
            );
        }
    }

    #[test]
    fn the_clearance_memo_never_overestimates_and_is_within_a_cell_diagonal() {
        let mut lp = planner_in_a_room();
        let pose = (1.2, 1.0, 0.3);
        // a disc the map does not have, seen by the scan, near the robot
        let ranges = scan_of_disc(pose, (2.0, 1.6), 0.3);
        lp.set_scan(&scan_geometry(pose), &ranges, 0.0);
        let cell = lp.config.clearance_memo_cell;
        let start = std::iter::once((pose.0, pose.1));
        lp.memo.get_mut().begin((pose.0, pose.1), start, 2.5, cell);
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
            let memo = lp.body_rollout_clearance((x, y), (0.0, 1.0), 0.0, f64::INFINITY);
            assert!(memo <= exact + 1e-6, "over at ({x}, {y}): {memo} > {exact}");
            assert!(
                memo >= exact - cell * std::f64::consts::SQRT_2 - 1e-6,
                "too low at ({x}, {y}): {memo} vs {exact}"
            );
        }
    }

    /// A 10 m x 4 m room (5 cm cells) split at x = 5 m by a wall with a `gap` \[m\] wide
    /// opening centred on y = 2, the path straight through it; the planner under `config`.
    fn planner_before_a_gap(gap: f64, config: LocalPlannerConfig) -> LocalPlanner {
        let (w, h, res) = (200, 80, 0.05);
        let mut cells = vec![shared_types::grid::FREE; w * h];
        for r in 0..h {
            let y = (r as f64 + 0.5) * res;
            for c in 0..w {
                let border = r == 0 || c == 0 || r == h - 1 || c == w - 1;
                let wall = (100..102).contains(&c) && (y - 2.0).abs() > gap / 2.0;
                if border || wall {
                    cells[r * w + c] = shared_types::grid::OCCUPIED;
                }
            }
        }
        let grid = shared_types::grid::OccupancyGrid {
            info: shared_types::grid::GridInfo {
                width: w,
                height: h,
                resolution: res,
                origin: Default::default(),
            },
            cells,
        };
        let mut lp = LocalPlanner::new(config).unwrap();
        lp.set_map(&grid);
        lp.set_path(&[(1.0, 2.0), (9.0, 2.0)]);
        lp
    }

    /// Drives `lp` from (1, 2) with its own motion model for up to 60 s; the furthest x, the
    /// least clearance and the fastest speed within 0.3 m of the wall.
    fn drive_through(lp: &mut LocalPlanner) -> (f64, f64, f64) {
        let mut robot = RobotState {
            x: 1.0,
            y: 2.0,
            ..RobotState::default()
        };
        let (mut furthest, mut least, mut in_gap) = (robot.x, f64::INFINITY, 0.0f64);
        for k in 0..600 {
            let d = lp.step(robot, k as f64 * 0.1);
            robot = driven(robot, d.twist);
            furthest = furthest.max(robot.x);
            least = least.min(lp.clearance_at(robot.x, robot.y, 0.0));
            if (robot.x - 5.05).abs() < 0.3 {
                in_gap = in_gap.max(robot.v);
            }
            if d.state == PlannerState::GoalReached {
                break;
            }
        }
        (furthest, least, in_gap)
    }

    #[test]
    fn a_gap_narrower_than_the_full_margin_is_driven_through_slowly() {
        // 0.5 m: 0.05 m either side of the 0.4 m robot, half the full margin of 0.1 m
        let c = LocalPlannerConfig::default();
        let (furthest, least, in_gap) = drive_through(&mut planner_before_a_gap(0.5, c.clone()));
        assert!(furthest > 8.5, "stopped at x = {furthest}");
        assert!(least > c.robot_radius, "touched the wall: {least}");
        // the margin it keeps there (0.05 m at most) allows no more than
        let allowed =
            c.max_v * (0.05 - c.min_safety_margin) / (c.safety_margin - c.min_safety_margin);
        assert!(in_gap <= allowed + 1e-9, "{in_gap} m/s in the gap");
        // with the full margin at every speed, the same gap is refused
        let fixed = LocalPlannerConfig {
            min_safety_margin: c.safety_margin,
            ..c
        };
        let (furthest, _, _) = drive_through(&mut planner_before_a_gap(0.5, fixed));
        assert!(
            furthest < 5.0,
            "drove through with the full margin: x = {furthest}"
        );
    }

    #[test]
    fn a_rectangle_drives_lengthwise_through_a_gap_its_circumscribed_circle_does_not_fit() {
        // 0.42 x 0.33 m: the circle around it is 0.53 m wide, the gap 0.5 m
        let rectangle = body::rectangle();
        let mut lp = planner_before_a_gap(0.5, rectangle.clone());
        let body = lp.body().clone();
        let mut robot = RobotState {
            x: 1.0,
            y: 2.0,
            ..RobotState::default()
        };
        let (mut furthest, mut least) = (robot.x, f64::INFINITY);
        for k in 0..600 {
            let d = lp.step(robot, k as f64 * 0.1);
            robot = driven(robot, d.twist);
            furthest = furthest.max(robot.x);
            // each covering disc's own gap to the walls
            least = least.min(lp.body_clearance_at(robot.pose(), 0.0) - body.radius);
            if d.state == PlannerState::GoalReached {
                break;
            }
        }
        assert!(furthest > 8.5, "stopped at x = {furthest}");
        assert!(least > 0.0, "a disc of the body touched the wall: {least}");
        // the round robot around the same footprint cannot pass
        let round = LocalPlannerConfig {
            robot_radius: body.circumscribed,
            ..LocalPlannerConfig::default()
        };
        let (furthest, _, _) = drive_through(&mut planner_before_a_gap(0.5, round));
        assert!(furthest < 5.0, "the circle drove through: x = {furthest}");
    }

    #[test]
    fn a_rectangle_turns_in_place_only_where_its_corners_sweep_free_space() {
        // facing through a 0.5 m wide gap: its corners reach 0.27 m from the centre
        let rectangle = body::rectangle();
        let lp = planner_before_a_gap(0.5, rectangle);
        let in_gap = Pose2D::new(5.05, 2.0, 0.0);
        assert!(!lp.turn_is_free(in_gap));
        assert!(lp.turn_is_free(Pose2D::new(3.0, 2.0, 0.0)));
        // the body's clearance there is the walls' beside it: positive facing along the gap,
        // none across it (the rectangle's length would be in the wall)
        let radius = lp.body().radius;
        assert!(lp.body_clearance_at(in_gap, 0.0) - radius > 0.0);
        let across = Pose2D::new(5.05, 2.0, std::f64::consts::FRAC_PI_2);
        assert!(lp.body_clearance_at(across, 0.0) - radius < 0.0);
    }

    #[test]
    fn inside_the_full_margin_of_a_wall_the_margin_shrinks_but_never_beside_a_box() {
        let c = LocalPlannerConfig::default();
        // 0.25 m from the bottom wall's face, the path along the room's middle far away
        let pose = (6.0, 0.1 + 0.25, 0.0);
        let robot = RobotState {
            x: pose.0,
            y: pose.1,
            ..RobotState::default()
        };
        let mut lp = planner_in_a_room();
        lp.step(robot, 0.0);
        assert_eq!(lp.margin(0.0), c.min_safety_margin);
        assert_eq!(lp.margin(c.max_v), c.safety_margin);
        // the same place with a box 0.1 m beside the robot's body: the full margin at any speed
        let mut lp = planner_in_a_room();
        let ranges = scan_of_disc(pose, (6.0, pose.1 + 0.5), 0.2);
        lp.set_scan(&scan_geometry(pose), &ranges, 0.0);
        lp.step(robot, 0.1);
        assert_eq!(lp.margin(0.0), c.safety_margin);
        // in the open, on a path with room: the full margin too
        let mut lp = planner_in_a_room();
        lp.step(RobotState { y: 5.0, ..robot }, 0.0);
        assert_eq!(lp.margin(0.0), c.safety_margin);
    }
}
