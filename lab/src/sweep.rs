//! `lab experiment sweep`: the paper's claims on many maps instead of one problem. Table I
//! (improved vs traditional A*) and Table II (before vs after the path-point optimisation) on
//! sampled problems of every MovingAI scenario file and on random start/goal pairs of every ROS
//! map: per map and pooled, the distribution of improved/traditional (after/before) ratios,
//! with median, interquartile range, a 95 % bootstrap confidence interval of the median, the
//! shares better / equal / worse, and each claim marked holds / does not hold / inconclusive;
//! `sweep.json`, and a box plot of each ratio over the maps (`<ratio>.svg`). Then Table V
//! and Fig. 8 through the whole stack ([`crate::sweep_stack`]), with their own box plots.
//!
//! The searches run the global planner's library, the code its process runs (the process adds
//! only the topics). Nothing is tuned: the planners have the paper's defaults.

use crate::trials::{random_pairs, Clearances, SplitMix64};
use anyhow::Context;
use global_planner::{GlobalPlannerConfig, PathMetrics, Planner, Point};
use launch::launch_file::LaunchFile;
use launch::stats::quantile;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// Bootstrap resamples for a confidence interval of a median.
const BOOTSTRAP: usize = 1000;
/// Ratios within this of 1 count as equal.
const EQUAL: f64 = 1e-9;
/// The least distance between a random start and goal on a ROS map \[m\].
const MIN_PAIR_DISTANCE: f64 = 3.0;

/// What to sweep.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Maps: MovingAI `.map` files (with their `.map.scen` beside them) and ROS `.yaml` maps.
    pub maps: Vec<PathBuf>,
    /// Problems per map: random pairs on a ROS map, an even sample of a scenario file.
    pub pairs: usize,
    /// The seed of the random pairs and of the bootstrap.
    pub seed: u64,
    /// Two traps instead of the family, for a check that it runs.
    pub quick: bool,
}

/// The ROS maps of `tests/data/ros-maps` a robot navigates (`depot_speed` is a speed-filter
/// mask of `depot`, not a map of obstacles).
const ROS_MAPS: [&str; 4] = [
    "depot/depot.yaml",
    "nav2_map_server_testmap/testmap.yaml",
    "tb3_sandbox/tb3_sandbox.yaml",
    "turtlebot3_world_robotis/map.yaml",
];

/// Every map of `data` (a `tests/data` folder): the MovingAI maps that have a scenario file,
/// and the ROS maps of obstacles.
pub fn default_maps(data: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut maps = Vec::new();
    let mut stack = vec![data.join("movingai")];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).with_context(|| d.display().to_string())? {
            let p = entry?.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "map") && scen_of(&p).exists() {
                maps.push(p);
            }
        }
    }
    maps.sort();
    maps.extend(ROS_MAPS.iter().map(|m| data.join("ros-maps").join(m)));
    Ok(maps)
}

fn scen_of(map: &Path) -> PathBuf {
    let mut s = map.as_os_str().to_owned();
    s.push(".scen");
    PathBuf::from(s)
}

/// One problem's metrics: traditional, improved before and after optimisation.
struct Problem {
    traditional: PathMetrics,
    improved: PathMetrics,
    optimised: PathMetrics,
}

/// The ratios a claim compares, with what "better" means for each.
const RATIOS: [(&str, &str); 5] = [
    (
        "table1_turning_points",
        "improved / traditional turning points",
    ),
    (
        "table1_turning_angle",
        "improved / traditional total turning",
    ),
    ("table1_length", "improved / traditional length"),
    ("table2_points", "after / before optimisation, path points"),
    ("table2_length", "after / before optimisation, length"),
];

fn ratios(p: &Problem) -> [(f64, f64); 5] {
    let (t, i, o) = (&p.traditional, &p.improved, &p.optimised);
    [
        (i.turning_points as f64, t.turning_points as f64),
        (i.turning_angle_deg, t.turning_angle_deg),
        (i.length_m, t.length_m),
        (o.points as f64, i.points as f64),
        (o.length_m, i.length_m),
    ]
}

/// The problems of one map: `n` evenly sampled problems of a MovingAI scenario file (no
/// inflation: a grid benchmark), or `n` random pairs on a ROS map (inflated as the stack
/// inflates, endpoints clear of it).
fn problems(
    map: &Path,
    base: &LaunchFile,
    n: usize,
    seed: u64,
) -> anyhow::Result<(Vec<Problem>, usize)> {
    let grid = map_server::load(&map.to_string_lossy())?;
    let movingai = map.extension().is_some_and(|e| e == "map");
    // the paper's comparison of the searches, on obstacles inflated as lethal by the clearance
    // the stack's paths keep where they can (no inflation cost: not part of either search)
    let inflation = if movingai {
        0.0
    } else {
        base.global_planner.keep_off_m()
    };
    let config = |c: GlobalPlannerConfig| GlobalPlannerConfig {
        lethal_radius_m: inflation,
        ..c
    };
    let mut traditional = Planner::new(&grid, config(GlobalPlannerConfig::traditional()))?;
    let mut improved = Planner::new(&grid, config(base.global_planner.clone()))?;
    let mut out = Vec::new();
    let mut unreachable = 0;
    let mut solve = |plan: &mut dyn FnMut(&mut Planner) -> Option<global_planner::Plan>| match (
        plan(&mut traditional),
        plan(&mut improved),
    ) {
        (Some(t), Some(i)) => out.push(Problem {
            traditional: t.metrics(),
            improved: i.raw_metrics(),
            optimised: i.metrics(),
        }),
        _ => unreachable += 1,
    };
    if movingai {
        let scen = map_server::movingai::load_scen(&scen_of(map))?;
        let every = (scen.len() / n.max(1)).max(1);
        for p in scen.iter().step_by(every).take(n) {
            solve(&mut |pl: &mut Planner| {
                pl.plan_cells((p.start_x, p.start_y), (p.goal_x, p.goal_y))
                    .ok()
            });
        }
    } else {
        let mut lf = base.clone();
        lf.map = map.to_string_lossy().into_owned();
        let clear = Clearances::for_robot(inflation, 0.0);
        for pair in random_pairs(&lf, &grid, n, seed, &clear, MIN_PAIR_DISTANCE) {
            let (s, g) = (
                Point::new(pair.start[0], pair.start[1]),
                Point::new(pair.goal[0], pair.goal[1]),
            );
            solve(&mut |pl: &mut Planner| pl.plan(s, g).ok());
        }
    }
    Ok((out, unreachable))
}

fn map_name(m: &Value) -> String {
    m["name"].as_str().unwrap_or("?").to_string()
}

/// The median of sorted `v`.
fn median(v: &[f64]) -> f64 {
    quantile(v, 0.5)
}

/// A 95 % percentile-bootstrap confidence interval of the median of sorted `v`.
pub(crate) fn median_ci(v: &[f64], rng: &mut SplitMix64) -> (f64, f64) {
    let mut medians: Vec<f64> = (0..BOOTSTRAP)
        .map(|_| {
            let mut s: Vec<f64> = (0..v.len())
                .map(|_| v[(rng.next_u64() % v.len() as u64) as usize])
                .collect();
            s.sort_by(f64::total_cmp);
            median(&s)
        })
        .collect();
    medians.sort_by(f64::total_cmp);
    (quantile(&medians, 0.025), quantile(&medians, 0.975))
}

/// A 95 % percentile-bootstrap confidence interval of the mean of `v`; `(0, 0)` when empty.
pub(crate) fn mean_ci(v: &[f64], rng: &mut SplitMix64) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let mut means: Vec<f64> = (0..BOOTSTRAP)
        .map(|_| {
            (0..v.len())
                .map(|_| v[(rng.next_u64() % v.len() as u64) as usize])
                .sum::<f64>()
                / v.len() as f64
        })
        .collect();
    means.sort_by(f64::total_cmp);
    (quantile(&means, 0.025), quantile(&means, 0.975))
}

/// The distribution of one ratio over `problems` (lower is better): median, quartiles, the
/// median's confidence interval, and the shares better / equal / worse. A ratio with a zero
/// denominator counts as equal when the numerator is zero too, else as worse, and stays out
/// of the quantiles.
fn distribution(values: &[(f64, f64)], rng: &mut SplitMix64) -> Value {
    let (mut better, mut equal, mut worse) = (0usize, 0usize, 0usize);
    let mut r = Vec::new();
    for &(num, den) in values {
        if den.abs() < EQUAL {
            if num.abs() < EQUAL {
                equal += 1;
            } else {
                worse += 1;
            }
            continue;
        }
        let x = num / den;
        if x < 1.0 - EQUAL {
            better += 1;
        } else if x > 1.0 + EQUAL {
            worse += 1;
        } else {
            equal += 1;
        }
        r.push(x);
    }
    let n = values.len().max(1) as f64;
    let shares =
        json!({"better": better as f64 / n, "equal": equal as f64 / n, "worse": worse as f64 / n});
    if r.is_empty() {
        return json!({"n": values.len(), "ratios": 0, "median": null, "q1": null, "q3": null, "ci95": null, "shares": shares});
    }
    r.sort_by(f64::total_cmp);
    let (lo, hi) = median_ci(&r, rng);
    json!({
        "n": values.len(), "ratios": r.len(),
        "median": median(&r), "q1": quantile(&r, 0.25), "q3": quantile(&r, 0.75),
        "ci95": [lo, hi], "shares": shares,
    })
}

/// The ratios of `values` that have a denominator (what the quantiles and the box plots use).
fn defined_ratios(values: &[(f64, f64)]) -> Vec<f64> {
    values
        .iter()
        .filter(|(_, den)| den.abs() >= EQUAL)
        .map(|(num, den)| num / den)
        .collect()
}

/// Whether "lower" (`strict`: below 1; else not above 1) holds at 95 % for `d`.
fn verdict(d: &Value, strict: bool) -> &'static str {
    verdict_at(d, 1.0, strict)
}

/// Whether "below `reference`" (`strict`; else "not above it") holds at 95 % for `d`, whose
/// `ci95` is the interval of its median: holds when the interval is below, does not hold
/// when it is at or above, inconclusive when it straddles (or there is none).
pub(crate) fn verdict_at(d: &Value, reference: f64, strict: bool) -> &'static str {
    let (Some(lo), Some(hi)) = (d["ci95"][0].as_f64(), d["ci95"][1].as_f64()) else {
        return "inconclusive";
    };
    let holds = if strict {
        hi < reference - EQUAL
    } else {
        hi <= reference + EQUAL
    };
    let fails = if strict {
        lo >= reference - EQUAL
    } else {
        lo > reference + EQUAL
    };
    if holds {
        "holds"
    } else if fails {
        "does not hold"
    } else {
        "inconclusive"
    }
}

/// Runs the sweep; writes `out/sweep.json` and returns the table to print.
pub fn sweep(launch_dir: &Path, opts: &SweepOptions, out: &Path) -> anyhow::Result<String> {
    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    let base = LaunchFile::load(&launch_dir.join("paper.toml"))?.with_odometry_as_map();
    let mut rng = SplitMix64::new(opts.seed);
    let mut pooled: Vec<Problem> = Vec::new();
    let mut per_map = Vec::new();
    let mut s = format!(
        "Tables I and II at scale: up to {} problems per map, seed {} (median ratio [95 % CI], \
         lower is better)\n{:<28} {:>5} {:>22} {:>22} {:>22} {:>22} {:>22}\n",
        opts.pairs,
        opts.seed,
        "map",
        "n",
        "I turning points",
        "I total turning",
        "I length",
        "II points",
        "II length"
    );
    let cell = |d: &Value| match (
        d["median"].as_f64(),
        d["ci95"][0].as_f64(),
        d["ci95"][1].as_f64(),
    ) {
        (Some(m), Some(lo), Some(hi)) => format!("{m:.3} [{lo:.3}, {hi:.3}]"),
        _ => "-".into(),
    };
    let summarise = |problems: &[Problem], rng: &mut SplitMix64| -> Value {
        let mut v = serde_json::Map::new();
        for (k, (key, _)) in RATIOS.iter().enumerate() {
            let values: Vec<(f64, f64)> = problems.iter().map(|p| ratios(p)[k]).collect();
            v.insert((*key).into(), distribution(&values, rng));
        }
        Value::Object(v)
    };
    // per ratio, each map's defined ratios (and the pooled ones last), for the box plots
    let mut plotted: Vec<Vec<(String, Vec<f64>)>> = vec![Vec::new(); RATIOS.len()];
    for map in &opts.maps {
        let (problems, unreachable) = problems(map, &base, opts.pairs, opts.seed)
            .with_context(|| map.display().to_string())?;
        let d = summarise(&problems, &mut rng);
        // a ROS map by its folder (its file is often just map.yaml), a MovingAI map by its file
        let named = if map.extension().is_some_and(|e| e == "yaml") {
            map.parent().and_then(Path::file_name)
        } else {
            map.file_stem()
        };
        let name = named.map_or_else(
            || map.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        for (k, plot) in plotted.iter_mut().enumerate() {
            let values: Vec<(f64, f64)> = problems.iter().map(|p| ratios(p)[k]).collect();
            plot.push((name.clone(), defined_ratios(&values)));
        }
        s += &format!("{name:<28} {:>5}", problems.len());
        for (key, _) in RATIOS {
            s += &format!(" {:>22}", cell(&d[key]));
        }
        s += "\n";
        per_map.push(json!({"name": name, "map": map.display().to_string(), "problems": problems.len(), "unreachable": unreachable, "ratios": d}));
        pooled.extend(problems);
    }
    let all = summarise(&pooled, &mut rng);
    for (k, (key, what)) in RATIOS.iter().enumerate() {
        let values: Vec<(f64, f64)> = pooled.iter().map(|p| ratios(p)[k]).collect();
        plotted[k].push(("pooled".into(), defined_ratios(&values)));
        let svg = crate::boxplot::render(&format!("{what} (below 1: better)"), &plotted[k], 1.0);
        std::fs::write(out.join(format!("{key}.svg")), svg)?;
    }
    s += &format!("{:<28} {:>5}", "pooled", pooled.len());
    for (key, _) in RATIOS {
        s += &format!(" {:>22}", cell(&all[key]));
    }
    s += "\n\n";
    // each claim: its ratio, and whether it says "below 1" (fewer) or "not above 1" (no more)
    let claim_keys = [
        (
            "Table I: improved A* has fewer turning points",
            "table1_turning_points",
            true,
        ),
        (
            "Table I: improved A* turns less",
            "table1_turning_angle",
            true,
        ),
        ("Table I: improved A* is no longer", "table1_length", false),
        (
            "Table II: the optimisation leaves fewer points",
            "table2_points",
            true,
        ),
        (
            "Table II: the optimisation makes no path longer",
            "table2_length",
            false,
        ),
    ];
    s += "  claim (pooled at 95 %; per map: where it does not hold)\n";
    let mut claims = Vec::new();
    for (claim, key, strict) in claim_keys {
        let pooled_verdict = verdict(&all[key], strict);
        let per: Vec<(String, &str)> = per_map
            .iter()
            .filter(|m| m["problems"].as_u64().unwrap_or(0) > 0)
            .map(|m| (map_name(m), verdict(&m["ratios"][key], strict)))
            .collect();
        let holds = per.iter().filter(|(_, v)| *v == "holds").count();
        let against: Vec<&str> = per
            .iter()
            .filter(|(_, v)| *v == "does not hold")
            .map(|(n, _)| n.as_str())
            .collect();
        s += &format!(
            "  {claim:<50} {pooled_verdict:<14} holds on {holds} of {} maps{}\n",
            per.len(),
            if against.is_empty() {
                String::new()
            } else {
                format!("; does not hold on {}", against.join(", "))
            }
        );
        claims.push(json!({
            "claim": claim, "ratio": key, "verdict": pooled_verdict,
            "per_map": per.iter().map(|(n, v)| json!({"map": n, "verdict": v})).collect::<Vec<_>>(),
        }));
    }
    let b = &all["table1_length"]["shares"];
    s += &format!(
        "  improved A* shorter / as long / longer than traditional: {:.0} % / {:.0} % / {:.0} %\n",
        b["better"].as_f64().unwrap_or(0.0) * 100.0,
        b["equal"].as_f64().unwrap_or(0.0) * 100.0,
        b["worse"].as_f64().unwrap_or(0.0) * 100.0
    );
    // the whole stack: Table V on the ROS maps and the paper map, Fig. 8 on the traps
    let ros_maps: Vec<PathBuf> = opts
        .maps
        .iter()
        .filter(|m| m.extension().is_some_and(|e| e == "yaml"))
        .cloned()
        .collect();
    let (table5, t5) =
        crate::sweep_stack::table5(&base, &ros_maps, opts.pairs, opts.seed, out, &mut rng)?;
    let (fig8, f8) = crate::sweep_stack::fig8(&base, opts.quick, out, &mut rng)?;
    s += "\n";
    s += &t5;
    s += &f8;
    s += "  claim (pooled at 95 %; per map: where it does not hold)\n";
    for c in table5["claims"]
        .as_array()
        .into_iter()
        .flatten()
        .chain(fig8["claims"].as_array().into_iter().flatten())
    {
        let per = c["per_map"]
            .as_array()
            .map(Vec::as_slice)
            .unwrap_or_default();
        let holds = per.iter().filter(|m| m["verdict"] == "holds").count();
        let against: Vec<&str> = per
            .iter()
            .filter(|m| m["verdict"] == "does not hold")
            .filter_map(|m| m["map"].as_str())
            .collect();
        let on_maps = if per.is_empty() {
            String::new()
        } else {
            format!(
                " holds on {holds} of {} maps{}",
                per.len(),
                if against.is_empty() {
                    String::new()
                } else {
                    format!("; does not hold on {}", against.join(", "))
                }
            )
        };
        s += &format!(
            "  {:<50} {:<14}{on_maps}\n",
            c["claim"].as_str().unwrap_or("?"),
            c["verdict"].as_str().unwrap_or("?")
        );
        claims.push(c.clone());
    }
    let result = json!({
        "seed": opts.seed,
        "pairs": opts.pairs,
        "ratios": RATIOS.iter().map(|(k, what)| json!({"key": k, "what": what})).collect::<Vec<_>>(),
        "maps": per_map,
        "pooled": {"problems": pooled.len(), "ratios": all},
        "table5": table5,
        "fig8": fig8,
        "claims": claims,
    });
    std::fs::write(
        out.join("sweep.json"),
        serde_json::to_string_pretty(&result)? + "\n",
    )?;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_quantiles_and_their_interval() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(median(&v), 2.5);
        assert_eq!(quantile(&v, 0.25), 1.75);
        assert_eq!(median(&[5.0, 1.0, 3.0][..1]), 5.0);
        let mut rng = SplitMix64::new(1);
        let same = vec![0.8; 50];
        assert_eq!(median_ci(&same, &mut rng), (0.8, 0.8));
        let spread: Vec<f64> = (0..101).map(|i| 0.5 + i as f64 * 0.01).collect();
        let (lo, hi) = median_ci(&spread, &mut rng);
        assert!(
            lo < 1.0 && hi > 1.0 && lo > 0.85 && hi < 1.15,
            "({lo}, {hi})"
        );
    }

    #[test]
    fn shares_and_verdicts() {
        let mut rng = SplitMix64::new(2);
        // all better: holds; zero over zero counts as equal
        let d = distribution(&[(1.0, 2.0), (2.0, 4.0), (0.0, 0.0), (3.0, 4.0)], &mut rng);
        assert_eq!(d["shares"]["better"], 0.75);
        assert_eq!(d["shares"]["equal"], 0.25);
        assert_eq!(d["ratios"], 3);
        assert_eq!(verdict(&d, true), "holds");
        // all equal: "no longer" holds, "fewer" does not
        let e = distribution(&[(2.0, 2.0); 10], &mut rng);
        assert_eq!(verdict(&e, false), "holds");
        assert_eq!(verdict(&e, true), "does not hold");
        // half better, half worse by as much: inconclusive
        let mixed: Vec<(f64, f64)> = (0..40)
            .map(|i| if i % 2 == 0 { (0.9, 1.0) } else { (1.1, 1.0) })
            .collect();
        assert_eq!(
            verdict(&distribution(&mixed, &mut rng), true),
            "inconclusive"
        );
        // something from nothing is worse, and stays out of the ratios
        let w = distribution(&[(1.0, 0.0)], &mut rng);
        assert_eq!(w["shares"]["worse"], 1.0);
        assert!(w["median"].is_null());
        assert_eq!(verdict(&w, true), "inconclusive");
    }
}
