//! Closed-loop runs on the paper map: the planner's commands integrated with its own motion
//! model (eq. 4), global paths from the global-planner library.

use global_planner::{GlobalPlannerConfig, Planner, Point};
use local_planner::{LocalPlanner, LocalPlannerConfig, RobotState, Variant};
use shared_types::geometry::ScanGeometry;
use shared_types::grid::OccupancyGrid;
use shared_types::messages::{PlannerState, Pose2D};

const DT: f64 = 0.1;

struct Run {
    reached: bool,
    blocked: bool,
    collided: bool,
    driven_m: f64,
    turning_deg: f64,
    min_clearance: f64,
    min_gap_to_mover: f64,
    time_s: f64,
    /// Where the robot was when the run ended.
    end: (f64, f64),
}

/// A circle moving from `start` with `velocity` (not on the map: seen only by the scan).
#[derive(Clone, Copy)]
struct Mover {
    start: (f64, f64),
    velocity: (f64, f64),
    radius: f64,
}

impl Mover {
    fn at(&self, t: f64) -> (f64, f64) {
        (
            self.start.0 + self.velocity.0 * t,
            self.start.1 + self.velocity.1 * t,
        )
    }
}

/// 360 beams from the robot; only the movers and the extra obstacles are hit (the planner
/// knows the static map from its distance field).
fn scan(robot: &RobotState, circles: &[((f64, f64), f64)]) -> Vec<f32> {
    (0..360)
        .map(|i| {
            let a = robot.yaw + (i as f64).to_radians();
            let (dx, dy) = (a.cos(), a.sin());
            let mut best = f64::INFINITY;
            for &((cx, cy), r) in circles {
                let (ox, oy) = (robot.x - cx, robot.y - cy);
                let b = ox * dx + oy * dy;
                let disc = b * b - (ox * ox + oy * oy - r * r);
                if disc >= 0.0 {
                    let t = -b - disc.sqrt();
                    if t > 0.0 {
                        best = best.min(t);
                    }
                }
            }
            best as f32
        })
        .collect()
}

/// The global planner's lethal radius in the stack: the robot's radius and the local
/// planner's crawl margin (`LaunchFile::apply_robot`) \[m\].
const STACK_LETHAL: f64 = 0.23;
/// Its inflation cost's reach: the radius, the full margin and the path margin \[m\].
const STACK_INFLATION: f64 = 0.35;

/// The paper scenario from (3, 3), its path inflated as the stack inflates it.
fn run(variant: Variant, movers: &[Mover], blocks: &[((f64, f64), f64)], max_time: f64) -> Run {
    run_from(
        (3.0, 3.0, 0.0),
        STACK_LETHAL,
        variant,
        movers,
        blocks,
        max_time,
    )
}

/// A run to the paper's goal from `start` (x, y, yaw), on a path planned lethal within
/// `lethal` \[m\] of obstacles with the stack's inflation cost beyond.
fn run_from(
    start: (f64, f64, f64),
    lethal: f64,
    variant: Variant,
    movers: &[Mover],
    blocks: &[((f64, f64), f64)],
    max_time: f64,
) -> Run {
    let grid: OccupancyGrid = shared_types::grid::paper();
    let plan = Planner::new(
        &grid,
        GlobalPlannerConfig {
            lethal_radius_m: lethal,
            inflation_radius_m: STACK_INFLATION,
            ..GlobalPlannerConfig::default()
        },
    )
    .unwrap()
    .plan(Point::new(start.0, start.1), Point::new(28.0, 20.0))
    .unwrap();
    let config = LocalPlannerConfig {
        variant,
        ..LocalPlannerConfig::default()
    };
    let mut lp = LocalPlanner::new(config).unwrap();
    lp.set_map(&grid);
    let path: Vec<(f64, f64)> = plan.path.iter().map(|p| (p.x, p.y)).collect();
    lp.set_path(&path);
    let field = local_planner::obstacles::DistanceField::new(&grid, 65);
    let mut robot = RobotState {
        x: start.0,
        y: start.1,
        yaw: start.2,
        ..RobotState::default()
    };
    let mut r = Run {
        end: (start.0, start.1),
        reached: false,
        blocked: false,
        collided: false,
        driven_m: 0.0,
        turning_deg: 0.0,
        min_clearance: f64::INFINITY,
        min_gap_to_mover: f64::INFINITY,
        time_s: 0.0,
    };
    let mut t = 0.0;
    while t < max_time {
        let mut circles: Vec<((f64, f64), f64)> =
            movers.iter().map(|m| (m.at(t), m.radius)).collect();
        circles.extend_from_slice(blocks);
        let ranges = scan(&robot, &circles);
        let geometry = ScanGeometry {
            pose: robot.pose(),
            angle_min: 0.0,
            angle_increment: 1f64.to_radians(),
            range_min: 0.05,
            range_max: 30.0,
        };
        lp.set_scan(&geometry, &ranges, t);
        let d = lp.step(robot, t);
        match d.state {
            PlannerState::GoalReached => {
                r.reached = true;
                break;
            }
            PlannerState::Blocked => r.blocked = true,
            _ => {}
        }
        let Pose2D { x, y, yaw } = local_planner::dwa::motion_step(robot.pose(), d.twist, DT);
        r.driven_m += (x - robot.x).hypot(y - robot.y);
        r.turning_deg += (d.twist.w * DT).abs().to_degrees();
        robot = RobotState {
            x,
            y,
            yaw,
            v: d.twist.v_x,
            vy: 0.0,
            w: d.twist.w,
        };
        t += DT;
        let mut clearance = field.clearance(x, y);
        for &((cx, cy), rad) in &circles {
            clearance = clearance.min((x - cx).hypot(y - cy) - rad);
        }
        for m in movers {
            let (cx, cy) = m.at(t);
            r.min_gap_to_mover = r
                .min_gap_to_mover
                .min((x - cx).hypot(y - cy) - m.radius - 0.2);
        }
        r.min_clearance = r.min_clearance.min(clearance);
        if clearance < 0.2 {
            r.collided = true;
            break;
        }
    }
    r.time_s = t;
    r.end = (robot.x, robot.y);
    r
}

#[test]
fn fusion_and_smoothed_reach_the_goal_and_smoothed_turns_less() {
    let fusion = run(Variant::Fusion, &[], &[], 200.0);
    let smoothed = run(Variant::Smoothed, &[], &[], 200.0);
    eprintln!(
        "fusion: reached {} in {:.1} s, {:.2} m, {:.0} deg, clearance {:.2}; smoothed: reached {} in {:.1} s, {:.2} m, {:.0} deg, clearance {:.2}",
        fusion.reached, fusion.time_s, fusion.driven_m, fusion.turning_deg, fusion.min_clearance,
        smoothed.reached, smoothed.time_s, smoothed.driven_m, smoothed.turning_deg, smoothed.min_clearance
    );
    assert!(fusion.reached && !fusion.collided);
    assert!(smoothed.reached && !smoothed.collided);
    assert!(smoothed.turning_deg < fusion.turning_deg);
}

#[test]
fn a_corridor_blocked_by_an_unknown_obstacle_leads_to_blocked() {
    // the 3-cell passage through the wall at x = 13..15 (y = 10..12) is plugged by a disc the
    // map does not show; the planner only sees it in the scan
    let plug = ((14.0, 11.0), 1.6);
    let r = run(Variant::Smoothed, &[], &[plug], 120.0);
    eprintln!(
        "blocked corridor: blocked {} collided {} reached {} after {:.1} s",
        r.blocked, r.collided, r.reached, r.time_s
    );
    assert!(r.blocked, "never reported blocked");
    assert!(!r.collided && !r.reached);
}

#[test]
fn an_obstacle_coming_from_the_front_is_avoided_and_the_robot_returns_to_its_path() {
    // A 0.3 m disc drives at 0.3 m/s against the first path segment (3, 3) -> (9, 6), its
    // track 0.3 m beside the path: a robot that held its path would be hit (0.3 m < 0.2 m
    // body + 0.3 m disc). Seen only in the scan; its velocity is estimated from scan to scan.
    let (dir, normal) = ((-0.894, -0.447), (0.447, -0.894));
    let mover = Mover {
        start: (12.0 + 0.3 * normal.0, 7.5 + 0.3 * normal.1),
        velocity: (0.3 * dir.0, 0.3 * dir.1),
        radius: 0.3,
    };
    let r = run(Variant::Smoothed, &[mover], &[], 200.0);
    assert_avoided("moving obstacle", &r);
}

#[test]
fn an_obstacle_driving_head_on_along_the_path_is_avoided() {
    // Fig. 10: a 0.3 m disc drives at 0.4 m/s straight down the first path segment,
    // (3, 3) -> (9, 6), at the robot. Holding the path means a collision; stopping does too.
    let dir = (-0.894, -0.447);
    let mover = Mover {
        start: (13.0, 8.0),
        velocity: (0.4 * dir.0, 0.4 * dir.1),
        radius: 0.3,
    };
    let r = run(Variant::Smoothed, &[mover], &[], 200.0);
    assert_avoided("head-on obstacle", &r);
}

#[test]
fn a_head_on_obstacle_is_avoided_beside_a_parked_one_each_tracked_on_its_own() {
    // The head-on disc of the test above, and a parked disc (not on the map) 1 m to the right
    // of the path ahead. One velocity for everything unmapped would average the two.
    let dir = (-0.894, -0.447);
    let mover = Mover {
        start: (13.0, 8.0),
        velocity: (0.4 * dir.0, 0.4 * dir.1),
        radius: 0.3,
    };
    let parked = ((7.02, 3.9), 0.3);
    let r = run(Variant::Smoothed, &[mover], &[parked], 200.0);
    assert_avoided("head-on beside a parked obstacle", &r);
}

/// Reports a run with a moving obstacle and asserts it was avoided and the goal reached.
fn assert_avoided(what: &str, r: &Run) {
    eprintln!(
        "{what}: reached {} in {:.1} s, {:.2} m, closest surface gap {:.2} m, clearance {:.2} m, collided {}",
        r.reached, r.time_s, r.driven_m, r.min_gap_to_mover, r.min_clearance, r.collided
    );
    assert!(!r.collided, "collided");
    assert!(r.min_gap_to_mover > 0.0);
    assert!(r.reached, "did not get back to its path and to the goal");
}

#[test]
fn a_robot_left_facing_a_corner_it_cannot_drive_past_turns_away_and_goes_on() {
    // Where a lockstep run of launch/crowd.toml stopped for good: an oncoming obstacle had
    // pushed the robot to the corner (5.5, 6.5) of the block above it, facing east along its
    // lower face. Every forward sample ran inside the margin; the turns in place left it
    // facing its sub-target, so it turned a hair either way for minutes. The path is inflated
    // as the launcher does it (radius plus the DWA's margin).
    let start = (5.33, 6.25, -0.04);
    let r = run_from(start, STACK_LETHAL, Variant::Smoothed, &[], &[], 60.0);
    assert!(!r.collided);
    let moved = (r.end.0 - start.0).hypot(r.end.1 - start.1);
    assert!(
        r.reached || moved > 3.0,
        "after {:.0} s the robot is {moved:.2} m from where it was left, at ({:.2}, {:.2})",
        r.time_s,
        r.end.0,
        r.end.1
    );
}
