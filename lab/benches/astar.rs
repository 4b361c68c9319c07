//! Traditional and improved A* against the `pathfinding` crate's generic `astar` on the same
//! 8-connected problems (no corner cutting, Euclidean heuristic), measured side by side.
//!
//! Problems: every 10th problem of the MovingAI scenario files of Berlin_0_512 and den602d.
//! Run: `cargo bench -p lab --bench astar`. After each map's criterion group, the
//! three are also run in turn for a few rounds and the two ratios printed.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use global_planner::{GlobalPlannerConfig, Planner};
use map_server::movingai::{load_map, load_scen, ScenProblem};
use shared_types::grid::OccupancyGrid;
use std::path::PathBuf;
use std::time::Instant;

fn data(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data/movingai")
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
            for (dc, dr) in shared_types::grid::NEIGHBOURS_8.map(|(c, r)| (c as i32, r as i32)) {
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
        // the improved search as the stack runs it (safety cost), without and with an
        // inflation cost band three cells wide
        let stack_cfg = GlobalPlannerConfig {
            optimize: false,
            ..GlobalPlannerConfig::default()
        };
        let mut safety_only = Planner::new(&grid, stack_cfg.clone()).unwrap();
        let inflated_cfg = GlobalPlannerConfig {
            inflation_radius_m: 3.0 * grid.info.resolution,
            cost_scaling_factor: 1.0 / grid.info.resolution,
            ..stack_cfg
        };
        let mut inflated = Planner::new(&grid, inflated_cfg).unwrap();
        for (label, planner) in [
            ("improved_safety", &mut safety_only),
            ("improved_safety_inflation", &mut inflated),
        ] {
            group.bench_function(BenchmarkId::new(label, probs.len()), |b| {
                b.iter(|| {
                    for p in &probs {
                        planner
                            .plan_cells((p.start_x, p.start_y), (p.goal_x, p.goal_y))
                            .unwrap();
                    }
                })
            });
        }
        group.finish();
        if selected(&format!("astar_{name}")) {
            side_by_side(name, &probs, &mut traditional, &mut improved, &grid);
            inflation_side_by_side(name, &probs, &mut safety_only, &mut inflated);
        }
    }
}

/// True unless the command line names benchmarks (criterion's filter) and none of them is in
/// `group`. Every bare word counts as a filter, so an option's value written apart from it
/// (`--sample-size 20`) skips the summaries; `--sample-size=20` does not.
fn selected(group: &str) -> bool {
    let filters: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    filters.is_empty() || filters.iter().any(|f| group.contains(f.as_str()))
}

/// The two ratios, from rounds of the three searches taken in turn, so that a slow
/// stretch of a shared machine falls on all three alike: medians of `ROUNDS` rounds.
fn side_by_side(
    name: &str,
    probs: &[ScenProblem],
    traditional: &mut Planner,
    improved: &mut Planner,
    grid: &OccupancyGrid,
) {
    const ROUNDS: usize = 5;
    fn ms(run: impl FnOnce()) -> f64 {
        let start = Instant::now();
        run();
        start.elapsed().as_secs_f64() * 1e3
    }
    let mut times: [Vec<f64>; 3] = Default::default();
    for _ in 0..ROUNDS {
        times[0].push(ms(|| {
            for p in probs {
                traditional
                    .plan_cells((p.start_x, p.start_y), (p.goal_x, p.goal_y))
                    .unwrap();
            }
        }));
        times[1].push(ms(|| {
            for p in probs {
                improved
                    .plan_cells((p.start_x, p.start_y), (p.goal_x, p.goal_y))
                    .unwrap();
            }
        }));
        times[2].push(ms(|| {
            for p in probs {
                pathfinding_length(grid, p).unwrap();
            }
        }));
    }
    let [traditional_ms, improved_ms, pathfinding_ms] = times.map(|mut t| {
        t.sort_by(f64::total_cmp);
        t[ROUNDS / 2]
    });
    println!(
        "{name}, {ROUNDS} rounds in turn (median ms): traditional {traditional_ms:.1}, \
         improved {improved_ms:.1}, pathfinding {pathfinding_ms:.1}: traditional is {:.2}x \
         faster than pathfinding (goal: at least 5x), improved costs {:.2}x traditional \
         (goal: at most 3x)",
        pathfinding_ms / traditional_ms,
        improved_ms / traditional_ms,
    );
}

/// The inflation cost's price: the stack's improved search with and without it, in turn,
/// medians of rounds (goal: at most 1.2x).
fn inflation_side_by_side(
    name: &str,
    probs: &[ScenProblem],
    safety_only: &mut Planner,
    inflated: &mut Planner,
) {
    const ROUNDS: usize = 5;
    let mut times: [Vec<f64>; 2] = Default::default();
    let mut expansions = [0u64; 2];
    for _ in 0..ROUNDS {
        for (k, planner) in [&mut *safety_only, &mut *inflated].into_iter().enumerate() {
            let start = Instant::now();
            expansions[k] = 0;
            for p in probs {
                let plan = planner
                    .plan_cells((p.start_x, p.start_y), (p.goal_x, p.goal_y))
                    .unwrap();
                expansions[k] += plan.expansions;
            }
            times[k].push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    let [safety_ms, inflated_ms] = times.map(|mut t| {
        t.sort_by(f64::total_cmp);
        t[ROUNDS / 2]
    });
    println!(
        "{name}, {ROUNDS} rounds in turn (median ms): improved with the safety cost \
         {safety_ms:.1}, with the inflation cost too {inflated_ms:.1}: {:.2}x (goal: at most \
         1.2x); expansions {} -> {} ({:.2}x)",
        inflated_ms / safety_ms,
        expansions[0],
        expansions[1],
        expansions[1] as f64 / expansions[0] as f64,
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
