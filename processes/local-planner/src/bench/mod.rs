//! The workloads `local-planner bench` and the criterion benchmarks time, at three sizes (the
//! paper's Table IV sampling, Nav2 DWB's default size, an MPPI-sized batch): the whole tick as
//! the process runs it, replayed over ticks recorded along the paper's dynamic scenario
//! (`shared_types::ticks`), with its scan ingest and its DWA cycle timed apart; and one cycle on the
//! paper map's start area with a 360-beam scan synthesised from the map.

use crate::config::LocalPlannerConfig;
use crate::dwa::{LocalPlanner, RobotState};
use crate::obstacles::DistanceField;
use crate::tick::Behaviours;
use crate::tick::{tick, TickInput, TickScan, TickTimes};
use shared_types::geometry::ScanGeometry;
use shared_types::grid::OccupancyGrid;
use shared_types::ticks::Recording;

/// A workload size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Size {
    /// Table IV: 0.02 m/s and 2 deg/s over the dynamic window, 2.0 s at 0.1 s.
    Paper,
    /// Nav2 DWB's default: 20 x 20 velocity samples over 1.7 s (0.1 s steps).
    Dwb,
    /// MPPI-sized: 2000 trajectories (40 x 50) of 56 steps of 0.05 s.
    Mppi,
}

impl Size {
    /// All three, in order.
    pub const ALL: [Size; 3] = [Size::Paper, Size::Dwb, Size::Mppi];

    /// The name in the bench's JSON.
    pub fn name(self) -> &'static str {
        match self {
            Size::Paper => "paper",
            Size::Dwb => "dwb",
            Size::Mppi => "mppi",
        }
    }

    /// The configuration that produces this size.
    pub fn config(self) -> LocalPlannerConfig {
        let base = LocalPlannerConfig::default();
        // a window as wide as the limits, sampled n_v x n_w times
        let wide = |n_v: usize, n_w: usize, predict: f64, step: f64| LocalPlannerConfig {
            control_period: 10.0, // the window then spans the whole velocity range
            v_resolution: (base.max_v - base.min_v) / (n_v - 1) as f64,
            w_resolution: 2.0 * base.max_w / (n_w - 1) as f64,
            predict_time: predict,
            sim_step: step,
            ..base.clone()
        };
        match self {
            Size::Paper => base,
            Size::Dwb => wide(20, 20, 1.7, 0.1),
            Size::Mppi => wide(40, 50, 56.0 * 0.05, 0.05),
        }
    }
}

/// 360 beams from `pose`, marched through the distance field (sphere tracing: each step is the
/// clearance, so it never passes through an obstacle).
pub fn synthesise_scan(
    field: &DistanceField,
    pose: (f64, f64, f64),
    beams: usize,
    range_max: f64,
) -> Vec<f32> {
    (0..beams)
        .map(|i| {
            let a = pose.2 + i as f64 * std::f64::consts::TAU / beams as f64;
            let (dx, dy) = (a.cos(), a.sin());
            let mut t = 0.0;
            while t < range_max {
                let d = field.clearance(pose.0 + t * dx, pose.1 + t * dy);
                if d < 1e-3 {
                    return t as f32;
                }
                t += d;
            }
            f32::INFINITY
        })
        .collect()
}

/// The bench scans' geometry: 360 beams 1 deg apart from the robot, 0.05 to 30 m.
fn scan_geometry(robot: RobotState) -> ScanGeometry {
    ScanGeometry {
        pose: robot.pose(),
        angle_min: 0.0,
        angle_increment: 1f64.to_radians(),
        range_min: 0.05,
        range_max: 30.0,
    }
}

/// A planner set up for `size` on `grid` (the paper map: start area, path toward the first
/// sub-target), and the robot state it is timed at.
pub fn setup(grid: &OccupancyGrid, size: Size) -> (LocalPlanner, RobotState) {
    let mut planner = LocalPlanner::new(size.config()).expect("bench configurations are valid");
    planner.set_map(grid);
    planner.set_path(&[(3.0, 3.0), (9.0, 6.0), (12.0, 10.0), (16.0, 12.0)]);
    let robot = RobotState {
        x: 3.5,
        y: 3.25,
        yaw: 0.46,
        v: 0.5,
        vy: 0.0,
        w: 0.0,
    };
    let field = DistanceField::new(grid, 65);
    let ranges = synthesise_scan(&field, (robot.x, robot.y, robot.yaw), 360, 30.0);
    planner.set_scan(&scan_geometry(robot), &ranges, 0.0);
    (planner, robot)
}

/// [`setup`]'s planner and robot with `walkers` people of radius 0.3 m ahead of the robot (3 to
/// 4.5 m away, spread over 90 deg), each walking at 0.5 m/s across the line to it, tracked
/// over a second of scans (the map's ranges cut short where a beam meets a person): the cycle
/// the tracked-obstacles benchmark times, at `now` 1 s.
pub fn setup_with_walkers(
    grid: &OccupancyGrid,
    size: Size,
    walkers: usize,
) -> (LocalPlanner, RobotState) {
    const RADIUS: f64 = 0.3;
    const SPEED: f64 = 0.5;
    let (mut planner, robot) = setup(grid, size);
    let field = DistanceField::new(grid, 65);
    let map_ranges = synthesise_scan(&field, (robot.x, robot.y, robot.yaw), 360, 30.0);
    let people: Vec<((f64, f64), (f64, f64))> = (0..walkers)
        .map(|i| {
            let f = (i as f64 + 0.5) / walkers.max(1) as f64;
            let bearing = robot.yaw + (f - 0.5) * 0.5 * std::f64::consts::PI;
            let d = 3.0 + 1.5 * f;
            let heading = bearing + std::f64::consts::FRAC_PI_2;
            (
                (robot.x + d * bearing.cos(), robot.y + d * bearing.sin()),
                (SPEED * heading.cos(), SPEED * heading.sin()),
            )
        })
        .collect();
    for k in 0..=10 {
        let t = k as f64 * 0.1;
        let ranges: Vec<f32> = map_ranges
            .iter()
            .enumerate()
            .map(|(i, &r)| {
                let a = robot.yaw + i as f64 * std::f64::consts::TAU / 360.0;
                let (dx, dy) = (a.cos(), a.sin());
                people.iter().fold(r, |r, &((x, y), (vx, vy))| {
                    // the beam's first meeting with the person's circle
                    let (cx, cy) = (x + vx * t - robot.x, y + vy * t - robot.y);
                    let along = cx * dx + cy * dy;
                    let off2 = cx * cx + cy * cy - along * along;
                    if along <= 0.0 || off2 > RADIUS * RADIUS {
                        return r;
                    }
                    r.min((along - (RADIUS * RADIUS - off2).sqrt()) as f32)
                })
            })
            .collect();
        planner.set_scan(&scan_geometry(robot), &ranges, t);
    }
    (planner, robot)
}

/// A planner of `size` on `grid`, following `recording`'s plan, as a process has it when the
/// recorded ticks begin.
pub fn replay_planner(
    grid: &OccupancyGrid,
    size: Size,
    recording: &Recording,
) -> (LocalPlanner, Behaviours) {
    let config = size.config();
    let behaviours = Behaviours::new(&config);
    let mut planner = LocalPlanner::new(config).expect("bench configurations are valid");
    planner.set_map(grid);
    planner.set_path(&recording.plan);
    (planner, behaviours)
}

/// Runs recorded tick `i` on `planner` as the process would, timing its parts.
pub fn replay_tick(
    planner: &mut LocalPlanner,
    behaviours: &mut Behaviours,
    recording: &Recording,
    i: usize,
) -> TickTimes {
    let t = &recording.ticks[i];
    let input = TickInput {
        robot: RobotState {
            x: t.pose.x,
            y: t.pose.y,
            yaw: t.pose.yaw,
            v: t.v,
            vy: 0.0,
            w: t.w,
        },
        now: t.now,
        scan: Some(TickScan {
            geometry: &t.geometry,
            ranges: &t.ranges,
        }),
        stale: false,
        plans: 1,
    };
    let mut times = TickTimes::default();
    std::hint::black_box(tick(planner, behaviours, input, Some(&mut times)));
    times
}

/// Every tick of `recording`, `passes` times over (each pass from a fresh planner), with
/// `size`'s configuration on `grid`: where each tick's time went.
pub fn replay(
    grid: &OccupancyGrid,
    size: Size,
    recording: &Recording,
    passes: usize,
) -> Vec<TickTimes> {
    let mut times = Vec::with_capacity(passes * recording.ticks.len());
    for _ in 0..passes {
        let (mut planner, mut behaviours) = replay_planner(grid, size, recording);
        for i in 0..recording.ticks.len() {
            times.push(replay_tick(&mut planner, &mut behaviours, recording, i));
        }
    }
    times
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_walkers_of_the_tracked_obstacles_workload_are_tracked_moving() {
        let grid = shared_types::grid::paper();
        let (mut planner, robot) = setup_with_walkers(&grid, Size::Paper, 5);
        let moving = planner
            .tracks()
            .iter()
            .filter(|t| (t.velocity.0.hypot(t.velocity.1) - 0.5).abs() < 0.15)
            .count();
        assert_eq!(moving, 5, "{:?}", planner.tracks());
        // people around it, none in its way: it drives on
        let d = planner.step(robot, 1.0);
        assert!(d.admissible > 0 && !d.threatened, "{d:?}");
    }

    #[test]
    fn the_shipped_recording_sees_the_moving_obstacle_for_part_of_the_way() {
        let rec = Recording::paper_dynamic();
        assert!(
            rec.ticks.len() >= 200 && rec.plan.len() >= 2,
            "{}",
            rec.ticks.len()
        );
        assert!(rec.ticks.windows(2).all(|w| w[1].now > w[0].now));
        let grid = shared_types::grid::paper();
        let (mut planner, mut behaviours) = replay_planner(&grid, Size::Paper, &rec);
        let seen: Vec<bool> = (0..rec.ticks.len())
            .map(|i| {
                replay_tick(&mut planner, &mut behaviours, &rec, i);
                planner
                    .tracks()
                    .iter()
                    .any(|t| t.velocity.0.hypot(t.velocity.1) > 0.2)
            })
            .collect();
        let moving = seen.iter().filter(|&&s| s).count();
        assert!(
            moving >= 10 && moving < seen.len(),
            "a moving object in {moving} of {} ticks",
            seen.len()
        );
    }
}
