//! The sweep's whole-stack claims, in lockstep through the real processes:
//!
//! - **Table V at scale**: on each ROS map and the paper map, the same random start/goal pairs
//!   driven with the `fusion` and the `smoothed` local planner. Per variant the reached rate
//!   and the medians of driven length, total turning, time and least clearance; per pair that
//!   both reached, the difference smoothed - fusion, with the median difference's 95 %
//!   bootstrap interval. "Smoothed is shorter and turns less" holds where both intervals are
//!   below 0.
//! - **Fig. 8 at scale**: a family of concave traps (U shapes of several depths and widths,
//!   opening toward the robot, the goal behind them) for the goal-only `classic` and
//!   `adaptive` DWA, recoveries off as in the paper's figure: the escape rate of each, and the
//!   interval of their paired difference.
//!
//! Nothing is tuned: every parameter is the launch file's (Tables III and IV).

use crate::boxplot;
use crate::sweep::{median_ci, verdict_at};
use crate::trials::{self, Clearances, SplitMix64, Trial, TrialResult};
use anyhow::Context;
use launch::launch_file::LaunchFile;
use local_planner::Variant;
use serde_json::{json, Value};
use shared_types::grid::{GridInfo, OccupancyGrid};
use shared_types::grid::{FREE, OCCUPIED};
use shared_types::messages::Pose2D;
use std::path::{Path, PathBuf};

/// What Table V compares, from each run's report: key, name, and the unit it prints in.
const METRICS: [(&str, &str); 4] = [
    ("driven_length_m", "driven length [m]"),
    ("total_turning_deg", "total turning [deg]"),
    ("sim_time_s", "time [s]"),
    ("min_clearance_m", "least clearance [m]"),
];

/// The least distance between a random start and goal \[m\]: a pair worth driving.
const MIN_PAIR_DISTANCE: f64 = 3.0;

/// Runs of the stack side by side: two, on two cores (each run is four processes in
/// lockstep, which take turns).
fn parallel() -> usize {
    std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(2)
}

fn metric(r: &TrialResult, key: &str) -> Option<f64> {
    r.report[key].as_f64().filter(|v| v.is_finite())
}

fn reached(r: &TrialResult) -> bool {
    r.outcome() == "reached"
}

/// The median of `v` (any order), `None` when empty.
fn median_of(v: &[f64]) -> Option<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    (!s.is_empty()).then(|| launch::stats::quantile(&s, 0.5))
}

/// The paired differences `b - a` of `key` over the pairs both reached: median, its 95 %
/// interval, the share where `b` is lower, and the differences themselves (for the plots).
fn paired(
    a: &[TrialResult],
    b: &[TrialResult],
    key: &str,
    rng: &mut SplitMix64,
) -> (Value, Vec<f64>) {
    let mut d: Vec<f64> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| reached(x) && reached(y))
        .filter_map(|(x, y)| Some(metric(y, key)? - metric(x, key)?))
        .collect();
    d.sort_by(f64::total_cmp);
    if d.is_empty() {
        return (
            json!({"n": 0, "median": null, "ci95": null, "lower_share": null}),
            d,
        );
    }
    let (lo, hi) = median_ci(&d, rng);
    let lower = d.iter().filter(|x| **x < 0.0).count() as f64 / d.len() as f64;
    (
        json!({"n": d.len(), "median": launch::stats::quantile(&d, 0.5), "ci95": [lo, hi], "lower_share": lower}),
        d,
    )
}

/// Every metric's paired differences `b - a` (each computed once), and the differences of
/// driven length and total turning themselves, for the box plots.
fn differences(
    a: &[TrialResult],
    b: &[TrialResult],
    rng: &mut SplitMix64,
) -> (serde_json::Map<String, Value>, [Vec<f64>; 2]) {
    let mut json = serde_json::Map::new();
    let mut plotted = [Vec::new(), Vec::new()];
    for (key, _) in METRICS {
        let (d, values) = paired(a, b, key, rng);
        match key {
            "driven_length_m" => plotted[0] = values,
            "total_turning_deg" => plotted[1] = values,
            _ => {}
        }
        json.insert(key.into(), d);
    }
    (json, plotted)
}

/// One variant's runs: reached rate and each metric's median over the runs that reached.
fn variant_summary(runs: &[TrialResult]) -> Value {
    let reached_runs: Vec<&TrialResult> = runs.iter().filter(|r| reached(r)).collect();
    let mut v = serde_json::Map::new();
    v.insert("runs".into(), json!(runs.len()));
    v.insert("reached".into(), json!(reached_runs.len()));
    v.insert(
        "reached_rate".into(),
        json!((!runs.is_empty()).then(|| reached_runs.len() as f64 / runs.len() as f64)),
    );
    for (key, _) in METRICS {
        let values: Vec<f64> = reached_runs.iter().filter_map(|r| metric(r, key)).collect();
        v.insert(format!("median_{key}"), json!(median_of(&values)));
    }
    Value::Object(v)
}

/// A launch file of `base` on `map` (`paper`, or a path), with `variant`.
fn on_map(base: &LaunchFile, map: &str, variant: Variant) -> LaunchFile {
    let mut lf = base.clone();
    lf.map = map.to_string();
    lf.local_planner.variant = variant;
    lf
}

/// Table V at scale. Returns its JSON (per map and pooled, with the claims) and its table.
pub fn table5(
    base: &LaunchFile,
    ros_maps: &[PathBuf],
    pairs: usize,
    seed: u64,
    out: &Path,
    rng: &mut SplitMix64,
) -> anyhow::Result<(Value, String)> {
    let mut maps: Vec<(String, String)> = vec![("paper".into(), "paper".into())];
    for m in ros_maps {
        let path = std::fs::canonicalize(m).with_context(|| m.display().to_string())?;
        let name = m.parent().and_then(Path::file_name).map_or_else(
            || m.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        maps.push((name, path.to_string_lossy().into_owned()));
    }
    let clear = Clearances::for_robot(base.global_planner.keep_off_m(), 0.0);
    let mut per_map = Vec::new();
    let (mut all_fusion, mut all_smoothed) = (Vec::new(), Vec::new());
    let mut plotted: Vec<Vec<(String, Vec<f64>)>> = vec![Vec::new(); 2];
    let mut s = format!(
        "Table V at scale: smoothed - fusion, {pairs} start/goal pairs per map, whole stack in \
         lockstep (median difference [95 % CI] over the pairs both reached)\n{:<28} {:>5} {:>9} \
         {:>9} {:>24} {:>24}\n",
        "map", "pairs", "fusion", "smoothed", "driven length [m]", "total turning [deg]"
    );
    for (name, map) in &maps {
        let grid = map_server::load(map)?;
        let lf = on_map(base, map, Variant::Fusion);
        let pairs_here = trials::random_pairs(&lf, &grid, pairs, seed, &clear, MIN_PAIR_DISTANCE);
        let dir = out.join("table5").join(name);
        let fusion = trials::run_all(&lf, &pairs_here, &dir.join("fusion"), parallel())?;
        let smoothed = trials::run_all(
            &on_map(base, map, Variant::Smoothed),
            &pairs_here,
            &dir.join("smoothed"),
            parallel(),
        )?;
        let (diffs, [dl, dt]) = differences(&fusion, &smoothed, rng);
        let (length, turning) = (
            diffs["driven_length_m"].clone(),
            diffs["total_turning_deg"].clone(),
        );
        plotted[0].push((name.clone(), dl));
        plotted[1].push((name.clone(), dt));
        let (f, sm) = (variant_summary(&fusion), variant_summary(&smoothed));
        s += &format!(
            "{name:<28} {:>5} {:>9} {:>9} {:>24} {:>24}\n",
            pairs_here.len(),
            rate(&f),
            rate(&sm),
            cell(&length),
            cell(&turning)
        );
        per_map.push(json!({
            "name": name, "map": map, "pairs": pairs_here.len(),
            "fusion": f, "smoothed": sm, "differences": diffs,
            "runs": pairs_here.iter().zip(fusion.iter().zip(&smoothed)).map(|(t, (a, b))| json!({
                "start": t.start, "goal": t.goal,
                "fusion": run_json(a), "smoothed": run_json(b),
            })).collect::<Vec<_>>(),
        }));
        all_fusion.extend(fusion);
        all_smoothed.extend(smoothed);
    }
    let (pooled_diffs, [dl, dt]) = differences(&all_fusion, &all_smoothed, rng);
    plotted[0].push(("pooled".into(), dl));
    plotted[1].push(("pooled".into(), dt));
    let (pl, pt) = (
        &pooled_diffs["driven_length_m"],
        &pooled_diffs["total_turning_deg"],
    );
    s += &format!(
        "{:<28} {:>5} {:>9} {:>9} {:>24} {:>24}\n\n",
        "pooled",
        all_fusion.len(),
        rate(&variant_summary(&all_fusion)),
        rate(&variant_summary(&all_smoothed)),
        cell(pl),
        cell(pt)
    );
    for (k, (file, what)) in [
        (
            "table5_length_difference",
            "driven length, smoothed - fusion [m] (below 0: smoothed shorter)",
        ),
        (
            "table5_turning_difference",
            "total turning, smoothed - fusion [deg] (below 0: smoothed turns less)",
        ),
    ]
    .iter()
    .enumerate()
    {
        std::fs::write(
            out.join(format!("{file}.svg")),
            boxplot::render(what, &plotted[k], 0.0),
        )?;
    }
    // the claim: shorter and turns less, each a strict "below 0"
    let both = |length: &Value, turning: &Value| -> &'static str {
        match (
            verdict_at(length, 0.0, true),
            verdict_at(turning, 0.0, true),
        ) {
            ("holds", "holds") => "holds",
            (a, b) if a == "does not hold" || b == "does not hold" => "does not hold",
            _ => "inconclusive",
        }
    };
    // the maps that gave pairs
    let per_map_with_pairs: Vec<Value> = per_map
        .iter()
        .filter(|m| m["pairs"].as_u64().unwrap_or(0) > 0)
        .cloned()
        .collect();
    let per: Vec<(String, &str)> = per_map_with_pairs
        .iter()
        .map(|m| {
            let d = &m["differences"];
            (
                m["name"].as_str().unwrap_or("?").to_string(),
                both(&d["driven_length_m"], &d["total_turning_deg"]),
            )
        })
        .collect();
    let claims = vec![
        claim_json(
            "Table V: smoothed DWA drives shorter than fusion",
            "driven_length_m",
            verdict_at(pl, 0.0, true),
            &per_map_with_pairs,
            |d| verdict_at(&d["driven_length_m"], 0.0, true),
        ),
        claim_json(
            "Table V: smoothed DWA turns less than fusion",
            "total_turning_deg",
            verdict_at(pt, 0.0, true),
            &per_map_with_pairs,
            |d| verdict_at(&d["total_turning_deg"], 0.0, true),
        ),
        json!({
            "claim": "Table V: smoothed is shorter and turns less", "verdict": both(pl, pt),
            "per_map": per.iter().map(|(n, v)| json!({"map": n, "verdict": v})).collect::<Vec<_>>(),
        }),
    ];
    let result = json!({
        "pairs": pairs,
        "maps": per_map,
        "pooled": {
            "runs": all_fusion.len(),
            "fusion": variant_summary(&all_fusion),
            "smoothed": variant_summary(&all_smoothed),
            "differences": pooled_diffs,
        },
        "claims": claims,
    });
    Ok((result, s))
}

fn claim_json(
    claim: &str,
    key: &str,
    pooled: &str,
    per_map: &[Value],
    per: impl Fn(&Value) -> &'static str,
) -> Value {
    json!({
        "claim": claim, "metric": key, "verdict": pooled,
        "per_map": per_map.iter().map(|m| json!({"map": m["name"], "verdict": per(&m["differences"])})).collect::<Vec<_>>(),
    })
}

/// What the sweep keeps of one run.
fn run_json(r: &TrialResult) -> Value {
    let mut v = json!({"outcome": r.outcome()});
    for (key, _) in METRICS {
        v[key] = r.report[key].clone();
    }
    v
}

/// A variant's reached rate in percent, `-` without runs.
fn rate(summary: &Value) -> String {
    summary["reached_rate"]
        .as_f64()
        .map_or("-".into(), |r| format!("{:.0}%", r * 100.0))
}

/// `median [lo, hi]` of a paired difference, `-` without pairs.
fn cell(d: &Value) -> String {
    match (
        d["median"].as_f64(),
        d["ci95"][0].as_f64(),
        d["ci95"][1].as_f64(),
    ) {
        (Some(m), Some(lo), Some(hi)) => format!("{m:+.2} [{lo:+.2}, {hi:+.2}]"),
        _ => "-".into(),
    }
}

/// A concave trap: the U's inside depth and width \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trap {
    /// From the mouth to the back wall, inside \[m\].
    pub depth: f64,
    /// Between the side walls, inside \[m\].
    pub width: f64,
}

/// The family of traps: every depth with every width; `quick` keeps two.
pub fn traps(quick: bool) -> Vec<Trap> {
    const DEPTHS: [f64; 3] = [2.0, 3.0, 4.0];
    const WIDTHS: [f64; 3] = [2.0, 3.0, 4.0];
    let all: Vec<Trap> = DEPTHS
        .iter()
        .flat_map(|&depth| WIDTHS.iter().map(move |&width| Trap { depth, width }))
        .collect();
    if quick {
        vec![all[0], all[all.len() - 1]]
    } else {
        all
    }
}

/// The world a trap stands in: walled, [`TRAP_WORLD`] metres, cells of [`TRAP_RESOLUTION`].
const TRAP_WORLD: (f64, f64) = (24.0, 14.0);
const TRAP_RESOLUTION: f64 = 0.1;
/// The trap's walls \[m\] thick, and where its back wall stands \[m\] (x).
const TRAP_WALL: f64 = 0.3;
const TRAP_BACK_X: f64 = 14.0;
/// Start (facing the trap's opening) and goal (behind the trap), on the trap's axis.
const TRAP_START: [f64; 3] = [3.0, 7.0, 0.0];
const TRAP_GOAL: [f64; 2] = [21.0, 7.0];

/// The grid of `trap`: a walled world with a U whose opening faces the start.
pub fn trap_grid(trap: Trap) -> OccupancyGrid {
    let info = GridInfo {
        width: (TRAP_WORLD.0 / TRAP_RESOLUTION).round() as usize,
        height: (TRAP_WORLD.1 / TRAP_RESOLUTION).round() as usize,
        resolution: TRAP_RESOLUTION,
        origin: Pose2D::new(0.0, 0.0, 0.0),
    };
    let axis = TRAP_START[1];
    let half = trap.width / 2.0;
    let occupied = |x: f64, y: f64| {
        let border = x < TRAP_WALL
            || y < TRAP_WALL
            || x > TRAP_WORLD.0 - TRAP_WALL
            || y > TRAP_WORLD.1 - TRAP_WALL;
        let back = (TRAP_BACK_X..TRAP_BACK_X + TRAP_WALL).contains(&x)
            && (y - axis).abs() <= half + TRAP_WALL;
        let side = (TRAP_BACK_X - trap.depth..TRAP_BACK_X + TRAP_WALL).contains(&x)
            && ((y - axis).abs() - (half + TRAP_WALL / 2.0)).abs() <= TRAP_WALL / 2.0;
        border || back || side
    };
    let cells = (0..info.height)
        .flat_map(|row| (0..info.width).map(move |col| (col, row)))
        .map(|(col, row)| {
            let (x, y) = info.cell_center(col, row);
            if occupied(x, y) {
                OCCUPIED
            } else {
                FREE
            }
        })
        .collect();
    OccupancyGrid { info, cells }
}

/// Fig. 8 at scale. Returns its JSON (per trap, the rates, the claim) and its table.
pub fn fig8(
    base: &LaunchFile,
    quick: bool,
    out: &Path,
    rng: &mut SplitMix64,
) -> anyhow::Result<(Value, String)> {
    let dir = out.join("fig8");
    std::fs::create_dir_all(&dir)?;
    let family = traps(quick);
    let mut lfs = Vec::new();
    for variant in [Variant::Classic, Variant::Adaptive] {
        let mut lf = base.clone();
        lf.local_planner.variant = variant;
        // the DWA alone in the trap, as in the paper's figure
        lf.local_planner.recovery.enabled = false;
        lfs.push(lf);
    }
    let mut rows = Vec::new();
    let (mut classic_runs, mut adaptive_runs) = (Vec::new(), Vec::new());
    for (i, trap) in family.iter().enumerate() {
        let name = format!("trap{i:02}-depth{}-width{}", trap.depth, trap.width);
        let yaml = dir.join(format!("{name}.yaml"));
        map_server::ros::save(&trap_grid(*trap), &yaml)?;
        let trial = Trial {
            name: name.clone(),
            start: TRAP_START,
            goal: TRAP_GOAL,
            obstacles: Vec::new(),
        };
        let mut results = Vec::new();
        for (lf, sub) in lfs.iter().zip(["classic", "adaptive"]) {
            let mut lf = lf.clone();
            lf.map = yaml.to_string_lossy().into_owned();
            results.push(
                trials::run_all(&lf, std::slice::from_ref(&trial), &dir.join(sub), 1)?.remove(0),
            );
        }
        let adaptive = results.pop().expect("two variants");
        let classic = results.pop().expect("two variants");
        rows.push(json!({
            "trap": name, "depth_m": trap.depth, "width_m": trap.width,
            "classic": {"outcome": classic.outcome(), "escaped": reached(&classic), "distance_to_goal_m": distance_to_goal(&classic)},
            "adaptive": {"outcome": adaptive.outcome(), "escaped": reached(&adaptive), "distance_to_goal_m": distance_to_goal(&adaptive)},
        }));
        classic_runs.push(classic);
        adaptive_runs.push(adaptive);
    }
    let escaped = |runs: &[TrialResult]| runs.iter().filter(|r| reached(r)).count();
    let (c, a) = (escaped(&classic_runs), escaped(&adaptive_runs));
    let n = family.len();
    // per trap, adaptive's escape minus classic's: -1, 0 or 1; the interval of their mean
    let d: Vec<f64> = classic_runs
        .iter()
        .zip(&adaptive_runs)
        .map(|(c, a)| f64::from(u8::from(reached(a))) - f64::from(u8::from(reached(c))))
        .collect();
    let (lo, hi) = crate::sweep::mean_ci(&d, rng);
    let mean = d.iter().sum::<f64>() / d.len().max(1) as f64;
    let difference = json!({"mean": mean, "ci95": [lo, hi]});
    // "adaptive escapes more often": holds when the interval is above 0
    let verdict = if lo > 0.0 {
        "holds"
    } else if hi <= 0.0 {
        "does not hold"
    } else {
        "inconclusive"
    };
    let distances =
        |runs: &[TrialResult]| -> Vec<f64> { runs.iter().filter_map(distance_to_goal).collect() };
    std::fs::write(
        out.join("fig8_distance_to_goal.svg"),
        boxplot::render(
            &format!(
                "Fig. 8 at scale: distance to the goal at the end [m], {n} traps (0: escaped)"
            ),
            &[
                ("classic".into(), distances(&classic_runs)),
                ("adaptive".into(), distances(&adaptive_runs)),
            ],
            0.0,
        ),
    )?;
    let s = format!(
        "Fig. 8 at scale: goal-only DWA in {n} concave traps (depth x width 2-4 m), recoveries off\n  \
         escaped: classic {c} of {n} ({:.0} %), adaptive {a} of {n} ({:.0} %); adaptive - classic \
         {mean:+.2} [{lo:+.2}, {hi:+.2}]\n\n",
        c as f64 / n.max(1) as f64 * 100.0,
        a as f64 / n.max(1) as f64 * 100.0,
    );
    let result = json!({
        "traps": rows,
        "classic": {"escaped": c, "runs": n, "escape_rate": c as f64 / n.max(1) as f64},
        "adaptive": {"escaped": a, "runs": n, "escape_rate": a as f64 / n.max(1) as f64},
        "difference": difference,
        "claims": [{"claim": "Fig. 8: adaptive DWA escapes concave traps more often than classic", "verdict": verdict}],
    });
    Ok((result, s))
}

/// How far from the goal a run ended \[m\].
fn distance_to_goal(r: &TrialResult) -> Option<f64> {
    let p = &r.report["final_pose"];
    let (x, y) = (p[0].as_f64()?, p[1].as_f64()?);
    Some((x - r.trial.goal[0]).hypot(y - r.trial.goal[1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trap_opens_toward_the_start_and_hides_the_goal() {
        let trap = Trap {
            depth: 3.0,
            width: 2.0,
        };
        let g = trap_grid(trap);
        let at = |x: f64, y: f64| {
            let (c, r) = g.info.world_to_cell(x, y).unwrap();
            g.cells[g.info.index(c, r)]
        };
        // start, goal, the mouth and the inside are free; the back and both sides are walls
        for (x, y) in [
            (TRAP_START[0], TRAP_START[1]),
            (TRAP_GOAL[0], TRAP_GOAL[1]),
            (TRAP_BACK_X - trap.depth - 0.5, 7.0),
            (TRAP_BACK_X - 0.5, 7.0),
        ] {
            assert_eq!(at(x, y), FREE, "({x}, {y})");
        }
        for (x, y) in [
            (TRAP_BACK_X + 0.15, 7.0),
            (TRAP_BACK_X - 1.0, 7.0 + 1.0 + 0.15),
            (TRAP_BACK_X - 1.0, 7.0 - 1.0 - 0.15),
            (0.1, 5.0),
        ] {
            assert_eq!(at(x, y), OCCUPIED, "({x}, {y})");
        }
        // the goal is straight behind the back wall
        let line = (0..100).map(|i| TRAP_START[0] + i as f64 * 0.18);
        assert!(line.map(|x| at(x, 7.0)).any(|c| c == OCCUPIED));
        assert_eq!(traps(false).len(), 9);
        assert_eq!(traps(true).len(), 2);
    }
}
