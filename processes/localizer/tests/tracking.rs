//! The localizer on the paper map with sim-base's laser and a drifting odometry: from a rough
//! start it tracks the robot while the odometry alone drifts away; from nowhere it finds it;
//! a robot carried away is found again.

use localizer::{Localizer, LocalizerConfig, Step};
mod support;

use shared_types::geometry::compose;
use shared_types::grid::OccupancyGrid;
use shared_types::messages::{LocalizationState, Pose2D, Twist2D};
use shared_types::stats::{quantile, sorted};
use sim_base::base::arc;
use sim_base::{OdometryError, WheelOdometry};
use support::Laser;

/// A drive through the paper map's free space from (3, 3) heading east: (v [m/s], w
/// [rad/s], seconds) legs: east to x 4.5, north along it to y 14, east to x 11.7, a turn
/// about and back west.
const LEGS: [(f64, f64, f64); 7] = [
    (0.5, 0.0, 3.0),
    (0.0, 0.35, 4.5),
    (0.8, 0.0, 13.7),
    (0.0, -0.35, 4.5),
    (0.8, 0.0, 9.0),
    (0.0, 0.35, 9.0),
    (0.8, 0.0, 6.0),
];

/// Each update's error (the corrected odometry against the truth) and its tick.
struct Drive {
    errors: Vec<(usize, f64)>,
    /// The state after each update, and its tick.
    states: Vec<(usize, LocalizationState)>,
    /// The odometry's own error at the end \[m\].
    odometry_error: f64,
}

/// Drives `LEGS` on the paper map from (3, 3) at 10 Hz, feeding the localizer each tick's
/// odometry and scan; `kidnap` carries the robot by (dx, dy) at that tick without its
/// odometry knowing.
fn drive(mut localizer: Localizer, kidnap: Option<(usize, f64, f64)>) -> Drive {
    let grid: OccupancyGrid = shared_types::grid::paper();
    let start = Pose2D::new(3.0, 3.0, 0.0);
    let mut laser = Laser::on(&grid);
    let mut odometry = WheelOdometry::new(Some(OdometryError::real_wheels()), start);
    let (mut truth, dt) = (start, 0.1);
    let mut errors = Vec::new();
    let mut states = Vec::new();
    let mut tick = 0;
    for &(v, w, seconds) in &LEGS {
        for _ in 0..(seconds / dt).round() as usize {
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
            if let Some((_, dx, dy)) = kidnap.filter(|k| k.0 == tick) {
                truth = Pose2D::new(truth.x + dx, truth.y + dy, truth.yaw);
            }
            tick += 1;
            let (geometry, ranges) = laser.scan(truth, odometry.pose());
            let step = localizer.step(odometry.pose(), tick as f64 * dt, &geometry, ranges);
            if step == Step::Updated {
                let corrected = compose(localizer.map_to_odom().unwrap(), odometry.pose());
                errors.push((tick, (corrected.x - truth.x).hypot(corrected.y - truth.y)));
                states.push((tick, localizer.state()));
            }
        }
    }
    let o = odometry.pose();
    Drive {
        errors,
        states,
        odometry_error: (o.x - truth.x).hypot(o.y - truth.y),
    }
}

fn percentile(values: &[f64], q: f64) -> f64 {
    quantile(&sorted(values.to_vec()), q)
}

#[test]
fn from_a_rough_start_it_tracks_the_robot_while_the_odometry_drifts_away() {
    let grid = shared_types::grid::paper();
    // told the start 0.29 m and 0.1 rad off, with that uncertainty
    let told = Pose2D::new(3.25, 2.85, 0.1);
    let config = LocalizerConfig::default();
    let d = drive(
        Localizer::new(&grid, config, Some((told, [0.3, 0.3, 0.15]))),
        None,
    );
    assert!(d.errors.len() > 50, "{} updates", d.errors.len());
    let settled: Vec<f64> = d.errors[3..].iter().map(|e| e.1).collect();
    let (p95, max) = (percentile(&settled, 0.95), percentile(&settled, 1.0));
    eprintln!(
        "tracking: p95 {p95:.3} m, max {max:.3} m; odometry {:.3} m off",
        d.odometry_error
    );
    // issue #38's bound on the estimate: p95 <= 0.05 m, max <= 0.15 m
    assert!(
        p95 <= 0.05 && max <= 0.15,
        "p95 {p95:.3} m, max {max:.3} m: {:?}",
        d.errors
    );
    assert!(
        d.odometry_error > 0.5,
        "the odometry alone is only {} m off",
        d.odometry_error
    );
    // confident after the first updates, and never lost
    let first_tracking = d
        .states
        .iter()
        .position(|s| s.1 == LocalizationState::Tracking);
    assert!(first_tracking.is_some_and(|i| i < 5), "{:?}", d.states);
    assert!(
        d.states[first_tracking.unwrap()..]
            .iter()
            .all(|s| s.1 == LocalizationState::Tracking),
        "{:?}",
        d.states
    );
}

#[test]
fn from_nowhere_it_finds_the_robot_on_the_paper_map() {
    let grid = shared_types::grid::paper();
    for seed in 1..=4 {
        // global_max_particles spread over the free map
        let config = LocalizerConfig {
            seed,
            ..LocalizerConfig::default()
        };
        let d = drive(Localizer::new(&grid, config, None), None);
        let found = d.errors.iter().position(|e| e.1 < 0.1).expect("found");
        let after: Vec<f64> = d.errors[found..].iter().map(|e| e.1).collect();
        eprintln!(
            "global, seed {seed}: under 0.1 m after {:.1} s of driving, then max {:.3} m",
            d.errors[found].0 as f64 * 0.1,
            percentile(&after, 1.0)
        );
        // within 30 s of motion, and then it stays found
        assert!(d.errors[found].0 as f64 * 0.1 < 30.0, "{:?}", d.errors);
        assert!(percentile(&after, 1.0) < 0.2, "{:?}", d.errors);
        // not confident while spread over the map, confident at the end
        assert_eq!(d.states[0].1, LocalizationState::Initializing);
        assert_eq!(d.states.last().unwrap().1, LocalizationState::Tracking);
    }
}

#[test]
fn a_robot_carried_two_metres_away_is_found_again() {
    for seed in 1..=4 {
        carried_away(seed);
    }
}

/// The kidnapping, with the filter's `seed`.
fn carried_away(seed: u64) {
    let grid = shared_types::grid::paper();
    let start = (Pose2D::new(3.0, 3.0, 0.0), [0.1, 0.1, 0.05]);
    // on the way north along x = 4.5, at y = 10: set down at x = 2.5
    let kidnap_tick = 30 + 45 + 70;
    let config = LocalizerConfig {
        seed,
        ..LocalizerConfig::default()
    };
    let d = drive(
        Localizer::new(&grid, config, Some(start)),
        Some((kidnap_tick, -2.0, 0.0)),
    );
    // on the robot until it was carried, 2 m off after it
    let before = d.errors.iter().rfind(|e| e.0 <= kidnap_tick).unwrap();
    assert!(before.1 < 0.05, "{:?}", d.errors);
    let after: Vec<&(usize, f64)> = d.errors.iter().filter(|e| e.0 > kidnap_tick).collect();
    let state_at = |tick: usize| d.states.iter().find(|s| s.0 == tick).unwrap().1;
    // the first update after it does not pass a stale estimate off as the robot's pose
    assert!(
        after[0].1 > 1.5 || state_at(after[0].0) == LocalizationState::Lost,
        "the kidnapping did not show: {:?}",
        d.errors
    );
    let found = after
        .iter()
        .position(|e| e.1 < 0.15 && state_at(e.0) == LocalizationState::Tracking)
        .expect("found again");
    eprintln!(
        "kidnapped, seed {seed}: found again after {:.1} s, {found} updates",
        (after[found].0 - kidnap_tick) as f64 * 0.1
    );
    let last = &after[after.len() - 5..];
    assert!(last.iter().all(|e| e.1 < 0.15), "{:?}", d.errors);
    // it knew: lost soon after the kidnapping, confident again at the end
    let lost = d
        .states
        .iter()
        .find(|s| s.0 > kidnap_tick && s.1 == LocalizationState::Lost)
        .expect("never lost after the kidnapping");
    eprintln!(
        "kidnapped, seed {seed}: lost after {:.1} s",
        (lost.0 - kidnap_tick) as f64 * 0.1
    );
    assert!((lost.0 - kidnap_tick) as f64 * 0.1 <= 2.0, "{:?}", d.states);
    assert!(
        d.states
            .iter()
            .all(|s| s.0 > kidnap_tick || s.1 != LocalizationState::Lost),
        "lost before the kidnapping: {:?}",
        d.states
    );
    assert_eq!(d.states.last().unwrap().1, LocalizationState::Tracking);
}

/// The worst error of the estimate over a minute and a half standing still at `stop` after
/// driving north up to it at 0.5 m/s from y 4.9 past the paper run's box at (9.48, 6.63),
/// the odometry a real wheel base's (its heading drifting while it stands, below the update
/// gates at first, then past them), the filter seeded with `seed`.
fn standing_beside_a_box(stop: (f64, f64), seed: u64) -> f64 {
    let grid = shared_types::grid::paper();
    let parked = sim_base::ObstacleSpec {
        shape: sim_base::ShapeKind::Box,
        size: [0.6, 0.6],
        ..sim_base::ObstacleSpec::circle(0.3, [9.48, 6.63], None)
    };
    let mut laser = Laser::among(&grid, vec![parked]);
    let start = Pose2D::new(stop.0, 4.9, std::f64::consts::FRAC_PI_2);
    let mut odometry = WheelOdometry::new(Some(OdometryError::real_wheels()), start);
    let config = LocalizerConfig {
        seed,
        ..LocalizerConfig::default()
    };
    let mut localizer = Localizer::new(&grid, config, Some((start, [0.05, 0.05, 0.03])));
    let (mut truth, dt) = (start, 0.1);
    let driving = ((stop.1 - start.y) / 0.5 / dt).round() as usize;
    let mut worst = 0.0f64;
    for tick in 1..=driving + 900 {
        let v = if tick <= driving { 0.5 } else { 0.0 };
        let next = arc(truth, v, 0.0, dt);
        let twist = Twist2D {
            v_x: v,
            v_y: 0.0,
            w: 0.0,
        };
        odometry.follow(truth, next, twist, dt);
        truth = next;
        let (geometry, ranges) = laser.scan(truth, odometry.pose());
        localizer.step(odometry.pose(), tick as f64 * dt, &geometry, ranges);
        assert_eq!(
            localizer.state(),
            LocalizationState::Tracking,
            "tick {tick}"
        );
        let believed = compose(localizer.map_to_odom().unwrap(), odometry.pose());
        worst = worst.max((believed.x - truth.x).hypot(believed.y - truth.y));
    }
    worst
}

#[test]
fn a_robot_standing_still_beside_a_box_stays_where_it_is() {
    // between the box and the block west of it (its face at x 8.5): seen from 0.35 m too
    // far west, inside the block, the scan fits the map about as well
    for stop in [(8.94, 6.16), (8.86, 6.7)] {
        for seed in 1..=6 {
            let worst = standing_beside_a_box(stop, seed);
            assert!(worst < 0.08, "at {stop:?}, seed {seed}: {worst:.3} m off");
        }
    }
}
