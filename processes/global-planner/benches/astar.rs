//! Traditional and improved A* against the `pathfinding` crate's generic `astar` on the same
//! 8-connected problems (no corner cutting, Euclidean heuristic), measured side by side.
//!
//! Problems: every 10th problem of the MovingAI scenario files of Berlin_0_512 and den602d.
//! Run: `cargo bench -p global-planner --bench astar`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use global_planner::{GlobalPlannerConfig, Planner};
use map_server::movingai::{load_map, load_scen, ScenProblem};
use map_server::OccupancyGrid;
use std::path::PathBuf;

fn data(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/movingai")
        .join(rel)
}

fn problems(map: &str) -> (OccupancyGrid, Vec<ScenProblem>) {
    let grid = load_map(&data(&format!("{map}.map"))).unwrap();
    let scen = load_scen(&data(&format!("{map}.map.scen"))).unwrap();
    (grid, scen.into_iter().step_by(10).collect())
}

/// The same problem through `pathfinding::astar`: integer micro-metre costs (the crate needs
/// `Ord`), sqrt 2 diagonals, no corner cutting, Euclidean heuristic rounded down.
fn pathfinding_length(grid: &OccupancyGrid, p: &ScenProblem) -> Option<u64> {
    let (w, h) = (grid.info.width as i32, grid.info.height as i32);
    let free = |c: i32, r: i32| {
        c >= 0 && r >= 0 && c < w && r < h && grid.cells[(r * w + c) as usize] < 65
    };
    let goal = (p.goal_x as i32, p.goal_y as i32);
    const ORTHO: u64 = 1_000_000;
    const DIAG: u64 = 1_414_214;
    pathfinding::directed::astar::astar(
        &(p.start_x as i32, p.start_y as i32),
        |&(c, r)| {
            let mut out = Vec::with_capacity(8);
            for (dc, dr) in [
                (1, 0),
                (-1, 0),
                (0, 1),
                (0, -1),
                (1, 1),
                (1, -1),
                (-1, 1),
                (-1, -1),
            ] {
                let (nc, nr) = (c + dc, r + dr);
                if !free(nc, nr) {
                    continue;
                }
                let diagonal = dc != 0 && dr != 0;
                if diagonal && !(free(c + dc, r) && free(c, r + dr)) {
                    continue;
                }
                out.push(((nc, nr), if diagonal { DIAG } else { ORTHO }));
            }
            out
        },
        |&(c, r)| {
            let (dx, dy) = ((goal.0 - c) as f64, (goal.1 - r) as f64);
            ((dx * dx + dy * dy).sqrt() * 1e6) as u64
        },
        |&n| n == goal,
    )
    .map(|(_, cost)| cost)
}

fn bench(c: &mut Criterion) {
    for map in ["street/Berlin_0_512", "dao/den602d"] {
        let (grid, probs) = problems(map);
        let name = map.rsplit('/').next().unwrap();
        let mut group = c.benchmark_group(format!("astar_{name}"));
        group.sample_size(10);
        let mut traditional = Planner::new(&grid, GlobalPlannerConfig::traditional()).unwrap();
        let improved_cfg = GlobalPlannerConfig {
            safety_weight: 0.0,
            optimize: false,
            ..GlobalPlannerConfig::default()
        };
        let mut improved = Planner::new(&grid, improved_cfg).unwrap();
        // Sanity: all three agree on solvability and traditional matches pathfinding's length.
        for p in probs.iter().take(20) {
            let ours = traditional
                .plan_cells((p.start_x, p.start_y), (p.goal_x, p.goal_y))
                .unwrap();
            let theirs = pathfinding_length(&grid, p).unwrap() as f64 / 1e6;
            assert!((ours.metrics().length_m - theirs).abs() < 1e-3);
        }
        group.bench_function(BenchmarkId::new("traditional", probs.len()), |b| {
            b.iter(|| {
                for p in &probs {
                    traditional
                        .plan_cells((p.start_x, p.start_y), (p.goal_x, p.goal_y))
                        .unwrap();
                }
            })
        });
        group.bench_function(BenchmarkId::new("improved_24dir", probs.len()), |b| {
            b.iter(|| {
                for p in &probs {
                    improved
                        .plan_cells((p.start_x, p.start_y), (p.goal_x, p.goal_y))
                        .unwrap();
                }
            })
        });
        group.bench_function(BenchmarkId::new("pathfinding_astar", probs.len()), |b| {
            b.iter(|| {
                for p in &probs {
                    pathfinding_length(&grid, p).unwrap();
                }
            })
        });
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
