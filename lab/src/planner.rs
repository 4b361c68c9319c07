//! The global planner's offline commands, on map files: `lab plan` one path, `lab scen` a
//! MovingAI scenario file against its optimal lengths, `lab compare` the paper's Tables I and
//! II for one problem. The planner library is the process's; only the map comes from a file.

use anyhow::bail;
use global_planner::{
    Algorithm, GlobalPlannerConfig, PathMetrics, Plan, PlanError, Planner, Point,
};
use serde_json::json;
use std::time::Instant;

/// Options shared by the subcommands that search.
#[derive(clap::Args, Debug, Clone)]
pub struct SearchOptions {
    /// traditional (8 directions, eq. 1) or improved (24 directions, safety cost, eq. 3).
    #[arg(long, default_value = "improved")]
    pub planner: Algorithm,
    /// Weight c of the safety cost (improved only) [default: the config's 0.5].
    #[arg(long)]
    pub safety_weight: Option<f64>,
    /// Skip the path-point optimisation (improved only; traditional never optimises).
    #[arg(long)]
    pub no_optimize: bool,
    /// Inflation radius: cells closer than this to an obstacle are not traversable [m].
    #[arg(long, default_value_t = 0.0)]
    pub inflation: f64,
}

impl Default for SearchOptions {
    /// The improved planner with the configuration's weights, optimised, no inflation: what
    /// `lab plan` does without options.
    fn default() -> Self {
        SearchOptions {
            planner: Algorithm::Improved,
            safety_weight: None,
            no_optimize: false,
            inflation: 0.0,
        }
    }
}

impl SearchOptions {
    fn config(&self) -> GlobalPlannerConfig {
        let mut config = match self.planner {
            Algorithm::Traditional => GlobalPlannerConfig::traditional(),
            Algorithm::Improved => GlobalPlannerConfig::default(),
        };
        if let Some(c) = self.safety_weight {
            config.safety_weight = c;
        }
        if self.no_optimize {
            config.optimize = false;
        }
        config.lethal_radius_m = self.inflation;
        config
    }
}

fn point(text: &str, what: &str) -> anyhow::Result<Point> {
    let parts: Vec<&str> = text.split(',').collect();
    let parse = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    match parts[..] {
        [x, y] => match (parse(x), parse(y)) {
            (Some(x), Some(y)) => Ok(Point::new(x, y)),
            _ => bail!("--{what} must be X,Y in metres, got {text:?}"),
        },
        _ => bail!("--{what} must be X,Y in metres, got {text:?}"),
    }
}

fn plan_json(found: Option<(&Plan, u128)>, reason: Option<&str>) -> serde_json::Value {
    match found {
        Some((plan, time_us)) => {
            let m = plan.metrics();
            let path: Vec<[f64; 2]> = plan.path.iter().map(|p| [p.x, p.y]).collect();
            json!({
                "found": true,
                "length_m": m.length_m,
                "points": m.points,
                "turning_points": m.turning_points,
                "turning_angle_deg": m.turning_angle_deg,
                "expansions": plan.expansions,
                "time_us": time_us,
                "path": path,
            })
        }
        None => json!({ "found": false, "reason": reason.unwrap_or("") }),
    }
}

/// `lab plan`: one path, printed as JSON (pretty unless `one_line`); exit 0 found, 2 when the
/// goal is unreachable.
pub fn plan(
    map: &str,
    start: &str,
    goal: &str,
    search: &SearchOptions,
    one_line: bool,
) -> anyhow::Result<i32> {
    let (start, goal) = (point(start, "start")?, point(goal, "goal")?);
    let (v, found) = plan_value(map, start, goal, search)?;
    if one_line {
        println!("{v}");
    } else {
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    }
    Ok(if found { 0 } else { 2 })
}

/// One path on `map` as `lab plan` prints it, and whether one was found.
pub fn plan_value(
    map: &str,
    start: Point,
    goal: Point,
    search: &SearchOptions,
) -> anyhow::Result<(serde_json::Value, bool)> {
    let grid = map_server::load(map)?;
    let mut planner = Planner::new(&grid, search.config())?;
    let t = Instant::now();
    let result = planner.plan(start, goal);
    let time_us = t.elapsed().as_micros();
    match result {
        Ok(plan) => Ok((plan_json(Some((&plan, time_us)), None), true)),
        Err(e) if e.is_unreachable() => Ok((plan_json(None, Some(&e.to_string())), false)),
        Err(e) => Err(e.into()),
    }
}

/// `lab scen`: every problem of a MovingAI scenario file (a bucket range, every K-th), with
/// the found length against the file's optimal one; exit 0.
pub fn run_scen(
    map: &std::path::Path,
    scen: &std::path::Path,
    search: &SearchOptions,
    min_bucket: u32,
    max_bucket: Option<u32>,
    every: usize,
    one_line: bool,
) -> anyhow::Result<i32> {
    if every == 0 {
        bail!("--every must be at least 1");
    }
    let grid = map_server::movingai::load_map(map)?;
    let problems = map_server::movingai::load_scen(scen)?;
    let mut planner = Planner::new(&grid, search.config())?;
    let (w, h) = (grid.info.width, grid.info.height);
    let selected: Vec<_> = problems
        .iter()
        .filter(|p| p.bucket >= min_bucket && max_bucket.is_none_or(|m| p.bucket <= m))
        .step_by(every)
        .collect();
    let mut solved = 0usize;
    let mut max_abs_error = 0.0f64;
    let mut max_excess = f64::NEG_INFINITY;
    let mut ratio_sum = 0.0;
    let mut ratio_n = 0usize;
    let mut expansions = 0u64;
    let mut search_time = std::time::Duration::ZERO;
    for p in &selected {
        if (p.map_width, p.map_height) != (w, h) {
            bail!(
                "{}: problem says the map is {} x {}, but {} is {w} x {h}",
                scen.display(),
                p.map_width,
                p.map_height,
                map.display()
            );
        }
        if p.start_x >= w || p.start_y >= h || p.goal_x >= w || p.goal_y >= h {
            bail!(
                "{}: a problem lies outside the {w} x {h} map",
                scen.display()
            );
        }
        let t = Instant::now();
        let result = planner.plan_cells((p.start_x, p.start_y), (p.goal_x, p.goal_y));
        search_time += t.elapsed();
        match result {
            Ok(plan) => {
                solved += 1;
                expansions += plan.expansions;
                let found = plan.metrics().length_m;
                max_abs_error = max_abs_error.max((found - p.optimal_length).abs());
                max_excess = max_excess.max(found - p.optimal_length);
                if p.optimal_length > 0.0 {
                    ratio_sum += found / p.optimal_length;
                    ratio_n += 1;
                }
            }
            Err(PlanError::NoPath { .. }) | Err(PlanError::IterationLimit { .. }) => {}
            Err(e) => bail!("{}: {e}", scen.display()),
        }
    }
    let n = selected.len();
    let v = json!({
        "problems": n,
        "solved": solved,
        "max_abs_error": max_abs_error,
        "max_excess": if solved > 0 { max_excess } else { 0.0 },
        "mean_length_ratio": if ratio_n > 0 { ratio_sum / ratio_n as f64 } else { 1.0 },
        "total_ms": search_time.as_secs_f64() * 1e3,
        "mean_us": if n > 0 { search_time.as_secs_f64() * 1e6 / n as f64 } else { 0.0 },
        "mean_expansions": if solved > 0 { expansions as f64 / solved as f64 } else { 0.0 },
    });
    if one_line {
        println!("{v}");
    } else {
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    }
    Ok(if solved == n { 0 } else { 2 })
}

fn decline(before: f64, after: f64) -> String {
    if before == 0.0 {
        "-".into()
    } else {
        format!("{:.2}%", (before - after) / before * 100.0)
    }
}

/// `lab compare`: the paper's Table I (traditional vs improved A*) and Table II (before vs
/// after path optimisation) for one problem; exit 0.
pub fn compare(map: &str, start: &str, goal: &str, inflation: f64) -> anyhow::Result<i32> {
    let (start, goal) = (point(start, "start")?, point(goal, "goal")?);
    let grid = map_server::load(map)?;
    let run = |config: GlobalPlannerConfig| -> anyhow::Result<Plan> {
        let config = GlobalPlannerConfig {
            lethal_radius_m: inflation,
            ..config
        };
        Ok(Planner::new(&grid, config)?.plan(start, goal)?)
    };
    let traditional = run(GlobalPlannerConfig::traditional())?.metrics();
    let improved_plan = run(GlobalPlannerConfig::default())?;
    let improved = improved_plan.raw_metrics();
    let optimised = improved_plan.metrics();
    print!("{}", tables(&traditional, &improved, &optimised));
    Ok(0)
}

fn tables(traditional: &PathMetrics, improved: &PathMetrics, optimised: &PathMetrics) -> String {
    let mut s = String::new();
    s += "Table I: traditional vs improved A* (before path optimisation)\n";
    s += &format!(
        "{:<24} {:>9} {:>9} {:>11} {:>9} {:>10}\n",
        "algorithm", "turning", "decline", "angle(deg)", "decline", "length(m)"
    );
    s += &format!(
        "{:<24} {:>9} {:>9} {:>11.1} {:>9} {:>10.2}\n",
        "traditional A*",
        traditional.turning_points,
        "",
        traditional.turning_angle_deg,
        "",
        traditional.length_m
    );
    s += &format!(
        "{:<24} {:>9} {:>9} {:>11.1} {:>9} {:>10.2}\n\n",
        "improved A*",
        improved.turning_points,
        decline(
            traditional.turning_points as f64,
            improved.turning_points as f64
        ),
        improved.turning_angle_deg,
        decline(traditional.turning_angle_deg, improved.turning_angle_deg),
        improved.length_m
    );
    s += "Table II: improved A* before vs after path-point optimisation\n";
    s += &format!(
        "{:<24} {:>9} {:>9} {:>9} {:>9} {:>10}\n",
        "path", "points", "decline", "turning", "decline", "length(m)"
    );
    s += &format!(
        "{:<24} {:>9} {:>9} {:>9} {:>9} {:>10.2}\n",
        "before optimisation", improved.points, "", improved.turning_points, "", improved.length_m
    );
    s += &format!(
        "{:<24} {:>9} {:>9} {:>9} {:>9} {:>10.2}\n",
        "after optimisation",
        optimised.points,
        decline(improved.points as f64, optimised.points as f64),
        optimised.turning_points,
        decline(
            improved.turning_points as f64,
            optimised.turning_points as f64
        ),
        optimised.length_m
    );
    s
}
