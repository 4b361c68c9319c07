//! Global localization on the shipped ROS maps (tb3_sandbox, depot): the particles spread over
//! the whole free map, the robot driven along a planned path with a drifting odometry, the
//! estimate must come within 0.1 m of the truth within 30 s of motion and stay there.

use global_planner::{GlobalPlannerConfig, Planner, Point};
use localizer::{Localizer, LocalizerConfig, Step};
mod support;

use shared_types::geometry::{angle_diff, compose};
use shared_types::grid::OccupancyGrid;
use shared_types::messages::{Pose2D, Twist2D};
use sim_base::base::arc;
use sim_base::{OdometryError, WheelOdometry};
use support::Laser;

fn ros_map(name: &str) -> OccupancyGrid {
    let yaml = format!(
        "{}/../../tests/data/ros-maps/{name}/{name}.yaml",
        env!("CARGO_MANIFEST_DIR")
    );
    map_server::load(&yaml).unwrap_or_else(|e| panic!("{yaml}: {e}"))
}

/// A path through `waypoints` on `grid`, each leg as the global planner plans it.
fn path(grid: &OccupancyGrid, waypoints: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut planner = Planner::new(grid, GlobalPlannerConfig::default()).unwrap();
    let p = |(x, y)| Point { x, y };
    let mut path = vec![waypoints[0]];
    for leg in waypoints.windows(2) {
        let plan = planner
            .plan(p(leg[0]), p(leg[1]))
            .unwrap_or_else(|e| panic!("the test's leg {leg:?} plans: {e}"));
        path.extend(plan.path.iter().skip(1).map(|q| (q.x, q.y)));
    }
    path
}

/// How the localizer did: each update's tick and error, and the ticks driven.
struct Drive {
    errors: Vec<(usize, f64)>,
    ticks: usize,
}

impl Drive {
    /// The tick from which the error is under 0.1 m at every update to the end, and the
    /// largest error after it; `None` when the last update is off.
    fn found(&self) -> Option<(usize, f64)> {
        let from = self
            .errors
            .iter()
            .rposition(|e| e.1 >= 0.1)
            .map_or(0, |i| i + 1);
        let after = &self.errors[from..];
        let max = after.iter().map(|e| e.1).fold(0.0, f64::max);
        after.first().map(|e| (e.0, max))
    }
}

/// Drives `path` at 10 Hz (0.5 m/s, steering at a point 0.8 m ahead) with a real wheel
/// base's odometry, the localizer started with no idea where the robot is.
fn drive(grid: &OccupancyGrid, path: &[(f64, f64)], config: LocalizerConfig) -> Drive {
    let heading = (path[1].1 - path[0].1).atan2(path[1].0 - path[0].0);
    let start = Pose2D::new(path[0].0, path[0].1, heading);
    let mut laser = Laser::on(grid);
    let mut localizer = Localizer::new(grid, config, None);
    let mut odometry = WheelOdometry::new(Some(OdometryError::real_wheels()), start);
    let (mut truth, dt) = (start, 0.1);
    let (mut next_point, mut errors) = (1, Vec::new());
    let mut tick = 0;
    while next_point < path.len() && tick < 1200 {
        // the next path point at least 0.8 m ahead
        while next_point + 1 < path.len()
            && (path[next_point].0 - truth.x).hypot(path[next_point].1 - truth.y) < 0.8
        {
            next_point += 1;
        }
        let (tx, ty) = path[next_point];
        if next_point + 1 == path.len() && (tx - truth.x).hypot(ty - truth.y) < 0.2 {
            break;
        }
        let error = angle_diff((ty - truth.y).atan2(tx - truth.x), truth.yaw);
        let w = (1.5 * error).clamp(-0.6, 0.6);
        let v = if error.abs() > 0.6 { 0.0 } else { 0.5 };
        let next = arc(truth, v, w, dt);
        odometry.follow(
            truth,
            next,
            Twist2D {
                v_x: v,
                v_y: 0.0,
                w,
            },
            dt,
        );
        truth = next;
        tick += 1;
        let (geometry, ranges) = laser.scan(truth, odometry.pose());
        if localizer.step(odometry.pose(), tick as f64 * dt, &geometry, ranges) != Step::Updated {
            continue;
        }
        let corrected = compose(localizer.map_to_odom().unwrap(), odometry.pose());
        errors.push((tick, (corrected.x - truth.x).hypot(corrected.y - truth.y)));
    }
    Drive {
        errors,
        ticks: tick,
    }
}

/// Three seeds of the filter on `name`, driven through `waypoints`: each finds the robot
/// within 30 s of motion and keeps it within 0.1 m to the end.
fn check(name: &str, waypoints: &[(f64, f64)]) {
    let grid = ros_map(name);
    let path = path(&grid, waypoints);
    for seed in 1..=3 {
        let config = LocalizerConfig {
            seed,
            ..LocalizerConfig::default()
        };
        let d = drive(&grid, &path, config);
        let found = d.found();
        eprintln!(
            "{name} seed {seed}: within 0.1 m from {:?} s of {:.1} s driven to the end, at most {:.3} m",
            found.map(|f| f.0 as f64 * 0.1),
            d.ticks as f64 * 0.1,
            found.map_or(f64::NAN, |f| f.1)
        );
        assert!(
            found.is_some_and(|f| f.0 as f64 * 0.1 <= 30.0),
            "{name}, seed {seed}: not found within 30 s of motion: {:?}",
            d.errors
        );
    }
}

#[test]
fn from_nowhere_it_finds_the_robot_on_tb3_sandbox() {
    // a lap between the pillars
    let lap = [
        (-2.0, -0.55),
        (1.9, -0.55),
        (1.9, 0.55),
        (-2.0, 0.55),
        (-2.0, -0.55),
    ];
    check("tb3_sandbox", &lap);
}

#[test]
fn from_nowhere_it_finds_the_robot_on_depot() {
    // from the open hall's corner to the far end of the racks
    check("depot", &[(3.0, 3.0), (25.0, 11.0)]);
}
