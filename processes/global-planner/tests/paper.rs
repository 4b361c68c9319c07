//! The paper's map: the effects of Sec. II (Tables I and II, Fig. 5) on our reconstruction.

use global_planner::{GlobalPlannerConfig, Planner, Point};

fn plan(config: GlobalPlannerConfig) -> global_planner::Plan {
    let grid = shared_types::grid::paper();
    Planner::new(&grid, config)
        .unwrap()
        .plan(Point::new(3.0, 3.0), Point::new(28.0, 20.0))
        .unwrap()
}

#[test]
fn improved_turns_less_than_traditional_table_1() {
    let traditional = plan(GlobalPlannerConfig::traditional()).metrics();
    let improved = plan(GlobalPlannerConfig {
        optimize: false,
        ..GlobalPlannerConfig::default()
    })
    .metrics();
    // The reconstruction's optimum, stated in tests/data/paper/README.md
    assert!(
        (traditional.length_m - 34.971).abs() < 1e-3,
        "{traditional:?}"
    );
    assert!(
        improved.turning_points < traditional.turning_points,
        "{improved:?} vs {traditional:?}"
    );
    assert!(improved.turning_angle_deg < traditional.turning_angle_deg);
    assert!(improved.length_m <= traditional.length_m);
}

#[test]
fn optimisation_reduces_points_table_2() {
    let p = plan(GlobalPlannerConfig::default());
    let (before, after) = (p.raw_metrics(), p.metrics());
    assert!(after.points < before.points, "{before:?} -> {after:?}");
    assert!(after.turning_points < before.turning_points);
    assert!(after.length_m <= before.length_m + 1e-9);
    assert_eq!(p.path.first(), p.raw.first());
    assert_eq!(p.path.last(), p.raw.last());
}

/// Distance from a point to the nearest obstacle cell square of the paper map \[m\].
fn clearance(grid: &shared_types::grid::OccupancyGrid, x: f64, y: f64) -> f64 {
    let mut best = f64::INFINITY;
    for r in 0..grid.info.height {
        for c in 0..grid.info.width {
            if grid.get(c, r) == 100 {
                let (cx, cy) = grid.info.cell_center(c, r);
                let dx = ((x - cx).abs() - 0.5).max(0.0);
                let dy = ((y - cy).abs() - 0.5).max(0.0);
                best = best.min(dx.hypot(dy));
            }
        }
    }
    best
}

#[test]
fn safety_cost_keeps_to_the_middle_of_the_narrow_passage_fig_5() {
    // The wall at x = 13..15 is open at y = 10..12: a 3-cell passage, middle row y = 11.
    let grid = shared_types::grid::paper();
    let in_passage = |p: &Point| (13.0..=15.0).contains(&p.x) && (10.0..=12.0).contains(&p.y);
    let raw = |c: f64| {
        plan(GlobalPlannerConfig {
            safety_weight: c,
            optimize: false,
            ..GlobalPlannerConfig::default()
        })
        .raw
    };
    let min_clearance = |path: &[Point]| {
        path.iter()
            .filter(|p| in_passage(p))
            .map(|p| clearance(&grid, p.x, p.y))
            .fold(f64::INFINITY, f64::min)
    };
    let without = raw(0.0);
    let with = raw(GlobalPlannerConfig::default().safety_weight);
    assert!(without.iter().any(in_passage) && with.iter().any(in_passage));
    assert!(
        (min_clearance(&without) - 0.5).abs() < 1e-9,
        "c = 0 hugs the wall"
    );
    assert!(
        (min_clearance(&with) - 1.5).abs() < 1e-9,
        "c > 0 keeps to the middle row"
    );
    assert!(with.iter().filter(|p| in_passage(p)).all(|p| p.y == 11.0));
}
