//! A map with no structure to tell places apart is reported as ambiguous, not as a confident
//! estimate: in an empty square room every quarter turn of the truth fits the scans as well,
//! and in a hall wider than the laser reaches nothing fits at all.

mod support;

use localizer::{Localizer, LocalizerConfig};
use shared_types::grid::OccupancyGrid;
use shared_types::messages::{LocalizationState, Pose2D};
use sim_base::base::arc;
use support::Laser;

/// An empty room of `side` cells of 0.25 m, walled all round.
fn room(side: usize) -> OccupancyGrid {
    let wall = "#".repeat(side);
    let inside = format!("#{}#", ".".repeat(side - 2));
    let mut text = vec![wall.clone()];
    text.extend(std::iter::repeat_n(inside, side - 2));
    text.push(wall);
    OccupancyGrid::from_text(&text.join("\n"), 0.25, Pose2D::new(0.0, 0.0, 0.0)).unwrap()
}

/// Drives a slow circle for 40 s from `start` (exact odometry: the ambiguity is the map's),
/// the localizer started with no idea where the robot is; the states after each update.
fn drive(grid: &OccupancyGrid, start: Pose2D) -> (Vec<LocalizationState>, Localizer) {
    let mut laser = Laser::on(grid);
    let mut localizer = Localizer::new(grid, LocalizerConfig::default(), None);
    let mut states = Vec::new();
    let mut pose = start;
    for tick in 1..=400 {
        pose = arc(pose, 0.3, 0.15, 0.1);
        let (geometry, ranges) = laser.scan(pose, pose);
        if localizer.step(pose, tick as f64 * 0.1, &geometry, ranges) == localizer::Step::Updated {
            states.push(localizer.state());
        }
    }
    (states, localizer)
}

#[test]
fn an_empty_square_room_stays_ambiguous() {
    // 10 m square; the circle (radius 2 m) stays inside it
    let grid = room(40);
    let (states, localizer) = drive(&grid, Pose2D::new(5.0, 3.0, 0.0));
    assert!(states.len() > 30, "{} updates", states.len());
    assert!(
        states.iter().all(|&s| s == LocalizationState::Initializing),
        "{states:?}"
    );
    // the estimate says how little it knows: metres, not centimetres
    let (std_m, _) = localizer.spread();
    assert!(std_m > 1.0, "a spread of {std_m:.3} m");
}

#[test]
fn a_hall_wider_than_the_laser_reaches_stays_ambiguous() {
    // 75 m square: from its middle no beam reaches a wall (range_max 30 m)
    let grid = room(300);
    let (states, localizer) = drive(&grid, Pose2D::new(37.0, 35.0, 0.0));
    assert!(
        states.iter().all(|&s| s == LocalizationState::Initializing),
        "{states:?}"
    );
    let (std_m, _) = localizer.spread();
    assert!(std_m > 5.0, "a spread of {std_m:.3} m");
}
