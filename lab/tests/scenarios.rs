//! The MovingAI benchmarks: traditional A* must find every optimal length; the improved search
//! with c = 0 and no optimisation must never be longer.

use global_planner::{GlobalPlannerConfig, Planner};
use map_server::movingai::{load_map, load_scen, ScenProblem};
use std::path::PathBuf;

fn data(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data/movingai")
        .join(rel)
}

fn improved_c0() -> GlobalPlannerConfig {
    GlobalPlannerConfig {
        safety_weight: 0.0,
        optimize: false,
        ..GlobalPlannerConfig::default()
    }
}

/// Runs `problems` with both planners; `tolerance` is the file's rounding of the optimum.
fn check(map: &str, problems: &[ScenProblem], tolerance: f64) {
    let grid = load_map(&data(map)).unwrap();
    let mut traditional = Planner::new(&grid, GlobalPlannerConfig::traditional()).unwrap();
    let mut improved = Planner::new(&grid, improved_c0()).unwrap();
    assert!(!problems.is_empty());
    for (n, p) in problems.iter().enumerate() {
        let (s, g) = ((p.start_x, p.start_y), (p.goal_x, p.goal_y));
        let t = traditional
            .plan_cells(s, g)
            .unwrap_or_else(|e| panic!("{map} #{n}: {e}"));
        let found = t.metrics().length_m;
        assert!(
            (found - p.optimal_length).abs() < tolerance,
            "{map} problem {n} (bucket {}): traditional {found}, optimal {}",
            p.bucket,
            p.optimal_length
        );
        let i = improved
            .plan_cells(s, g)
            .unwrap_or_else(|e| panic!("{map} #{n}: {e}"));
        let better = i.metrics().length_m;
        assert!(
            better <= found + 1e-9,
            "{map} problem {n}: improved {better} longer than traditional {found}"
        );
    }
}

fn all(map: &str) -> Vec<ScenProblem> {
    load_scen(&data(&format!("{map}.scen"))).unwrap()
}

/// A sample of a large file: every bucket, `per_bucket` problems of each.
fn sample(map: &str, per_bucket: usize) -> Vec<ScenProblem> {
    let problems = all(map);
    let mut out = Vec::new();
    let max_bucket = problems.iter().map(|p| p.bucket).max().unwrap();
    // buckets spread over the whole range, short and long problems alike
    for bucket in (0..=max_bucket).step_by(((max_bucket as usize) / 12).max(1)) {
        out.extend(
            problems
                .iter()
                .filter(|p| p.bucket == bucket)
                .take(per_bucket)
                .cloned(),
        );
    }
    out
}

#[test]
fn small_maps_every_problem() {
    for map in [
        "dao/den201d.map",
        "dao/den312d.map",
        "dao/arena2.map",
        "street/Boston_0_256.map",
    ] {
        check(map, &all(map), 1e-4);
    }
}

#[test]
fn large_maps_sampled_buckets() {
    for map in [
        "street/Berlin_0_512.map",
        "dao/den602d.map",
        "maze/maze512-4-6.map",
        "random/random512-10-0.map",
        "room/8room_000.map",
    ] {
        check(map, &sample(map, 2), 1e-4);
    }
}

#[test]
fn old_format_scenario_with_two_decimals() {
    // AR0011SR.map.scen is `version 1.0`, space-separated, lengths rounded to 0.01
    let map = "bg512/AR0011SR.map";
    let problems = all(map);
    assert!(problems.len() > 100);
    check(map, &sample(map, 2), 0.01);
}
