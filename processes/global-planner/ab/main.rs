//! Two versions of the A* engine (modules `va` and `vb`: `astar/` or, for older revisions,
//! `astar.rs`) in one process, run in turn on chunks of 8 problems of a MovingAI scenario, so
//! that the host's slow stretches fall on both alike. Built and run by `ab.sh`; not part of
//! the workspace.
#![allow(dead_code)]
mod va;
mod vb;

use global_planner::{config::Algorithm, costmap::Costmap, GlobalPlannerConfig};
use std::path::Path;
use std::time::Instant;

/// Runs `problems` through one version, adding its expansions to `expansions`; seconds taken.
macro_rules! timed {
    ($v:ident, $search:expr, $costmap:expr, $problems:expr, $expansions:expr) => {{
        let start = Instant::now();
        for &(from, to) in $problems {
            let weights = $v::Weights {
                length: 1.0,
                heuristic: 1.0,
                safety: 0.0,
            };
            if let Ok(found) = $search.run($costmap, from, to, weights, u64::MAX) {
                $expansions += found.expansions;
            }
        }
        start.elapsed().as_secs_f64()
    }};
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, map, planner, rounds] = &args[..] else {
        eprintln!("usage: abx MAP(without .map) traditional|improved ROUNDS");
        std::process::exit(1);
    };
    let algorithm = match planner.as_str() {
        "traditional" => Algorithm::Traditional,
        "improved" => Algorithm::Improved,
        other => panic!("planner {other:?}: traditional or improved"),
    };
    let rounds: usize = rounds.parse().expect("ROUNDS: a count");
    let grid = map_server::movingai::load_map(Path::new(&format!("{map}.map"))).unwrap();
    let scen = map_server::movingai::load_scen(Path::new(&format!("{map}.map.scen"))).unwrap();
    let config = GlobalPlannerConfig {
        algorithm,
        safety_weight: 0.0,
        optimize: false,
        ..GlobalPlannerConfig::default()
    };
    let costmap = Costmap::new(&grid, &config);
    let mut a = va::Search::new(algorithm, &costmap, 0.0);
    let mut b = vb::Search::new(algorithm, &costmap, 0.0);
    let problems: Vec<(usize, usize)> = scen
        .iter()
        .map(|p| {
            (
                costmap.index(p.start_x, p.start_y),
                costmap.index(p.goal_x, p.goal_y),
            )
        })
        .collect();
    let (mut expansions_a, mut expansions_b) = (0u64, 0u64);
    let mut ratios = Vec::new();
    for round in 0..rounds {
        let (mut ta, mut tb) = (0.0, 0.0);
        for (k, chunk) in problems.chunks(8).enumerate() {
            // alternate which goes first
            if (k + round) % 2 == 0 {
                ta += timed!(va, a, &costmap, chunk, expansions_a);
                tb += timed!(vb, b, &costmap, chunk, expansions_b);
            } else {
                tb += timed!(vb, b, &costmap, chunk, expansions_b);
                ta += timed!(va, a, &costmap, chunk, expansions_a);
            }
        }
        println!(
            "round {round}: a {:.1} ms, b {:.1} ms, b/a {:.4}",
            ta * 1e3,
            tb * 1e3,
            tb / ta
        );
        ratios.push(tb / ta);
    }
    ratios.sort_by(f64::total_cmp);
    println!(
        "expansions a {expansions_a} b {expansions_b}; b/a median of {rounds} rounds {:.4}",
        ratios[rounds / 2]
    );
}
