//! `lab experiment paper`: the paper's results reproduced through the real processes
//! (lockstep), printed beside the paper's own numbers. Where the reproduction does not
//! confirm the paper, the table says so; nothing is tuned to make a claim hold.

use crate::planner::SearchOptions;
use anyhow::{bail, Context};
use global_planner::{Algorithm, Point};
use launch::launch_file::{Clock, LaunchFile};
use launch::run::{self, Overrides};
use local_planner::Variant;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// The paper's own figures, for the tables.
mod paper {
    /// Table I: (turning points, turning angle deg, length m).
    pub const TABLE1_TRADITIONAL: (f64, f64, f64) = (9.0, 405.0, 32.63);
    pub const TABLE1_IMPROVED: (f64, f64, f64) = (6.0, 189.0, 32.27);
    /// Table II: (points, turning points, length m).
    pub const TABLE2_BEFORE: (f64, f64, f64) = (17.0, 9.0, 32.7);
    pub const TABLE2_AFTER: (f64, f64, f64) = (6.0, 4.0, 32.0);
    /// Table V: driven length \[m\].
    pub const TABLE5_FUSION: f64 = 32.68;
    pub const TABLE5_SMOOTHED: f64 = 31.89;
}

/// Tables I and II's path on the paper map, from the global planner's library with the
/// process's defaults and the given search options, without the path itself.
fn plan_metrics(search: SearchOptions) -> anyhow::Result<Value> {
    let (start, goal) = (Point::new(3.0, 3.0), Point::new(28.0, 20.0));
    let (mut v, found) = crate::planner::plan_value("paper", start, goal, &search)?;
    if !found {
        bail!("the paper's problem has no path with {search:?}: {v}");
    }
    if let Some(o) = v.as_object_mut() {
        o.remove("path");
    }
    Ok(v)
}

fn drive(base: &LaunchFile, variant: Variant, name: &str, out: &Path) -> anyhow::Result<Value> {
    let mut lf = base.clone();
    lf.name = name.to_string();
    lf.local_planner.variant = variant;
    lf.clock = Clock::Lockstep;
    // Fig. 8 is the DWA alone in the trap, as in the paper: no recoveries to end the run
    if !variant.uses_path() {
        lf.local_planner.recovery.enabled = false;
    }
    lf.origin = format!("{} ({name})", base.origin);
    let dir = out.join(name);
    let result = run::run_launch_file(
        &lf,
        &Overrides {
            quiet: true,
            ..Overrides::default()
        },
        &dir,
    )?;
    std::fs::copy(&result.svg, out.join(format!("{name}.svg")))?;
    Ok(result.report)
}

fn pct(before: f64, after: f64) -> String {
    if before == 0.0 {
        "-".into()
    } else {
        format!("{:+.1}%", (after - before) / before * 100.0)
    }
}

fn verdict(holds: bool) -> &'static str {
    if holds {
        "confirmed"
    } else {
        "NOT confirmed"
    }
}

/// Runs the experiment, writes `out/results.json` and one SVG per run, returns the tables.
pub fn paper(launch_dir: &Path, out: &Path) -> anyhow::Result<String> {
    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    let base = LaunchFile::load(&launch_dir.join("paper.toml"))?.with_odometry_as_map();
    let dynamic = LaunchFile::load(&launch_dir.join("paper-dynamic.toml"))?.with_odometry_as_map();
    let improved_search = SearchOptions::default();
    let traditional = plan_metrics(SearchOptions {
        planner: Algorithm::Traditional,
        ..improved_search.clone()
    })?;
    let improved_raw = plan_metrics(SearchOptions {
        no_optimize: true,
        ..improved_search.clone()
    })?;
    let improved = plan_metrics(improved_search)?;
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);

    let classic = drive(&base, Variant::Classic, "fig8-classic", out)?;
    let adaptive = drive(&base, Variant::Adaptive, "fig8-adaptive", out)?;
    let fusion = drive(&base, Variant::Fusion, "table5-fusion", out)?;
    let smoothed = drive(&base, Variant::Smoothed, "table5-smoothed", out)?;
    let fig10 = drive(&dynamic, Variant::Smoothed, "fig10-dynamic", out)?;

    let results = json!({
        "table1": {"traditional": traditional, "improved": improved_raw},
        "table2": {"before": improved_raw, "after": improved},
        "fig8": {"classic": classic, "adaptive": adaptive},
        "table5": {"fusion": fusion, "smoothed": smoothed},
        "fig10": fig10,
    });
    std::fs::write(
        out.join("results.json"),
        serde_json::to_string_pretty(&results)? + "\n",
    )?;

    let mut s = String::new();
    let (pt, pi) = (paper::TABLE1_TRADITIONAL, paper::TABLE1_IMPROVED);
    s += "Table I: traditional vs improved A* (before optimisation)      ours (change)        paper (change)\n";
    for (label, key, p0, p1) in [
        ("turning points", "turning_points", pt.0, pi.0),
        ("turning angle [deg]", "turning_angle_deg", pt.1, pi.1),
        ("length [m]", "length_m", pt.2, pi.2),
    ] {
        let (a, b) = (f(&traditional, key), f(&improved_raw, key));
        s += &format!(
            "  {label:<22} {a:>8.2} -> {b:>8.2} ({:>7})   {p0:>7.2} -> {p1:>7.2} ({:>7})\n",
            pct(a, b),
            pct(p0, p1)
        );
    }
    let t1 = f(&improved_raw, "turning_points") < f(&traditional, "turning_points")
        && f(&improved_raw, "turning_angle_deg") < f(&traditional, "turning_angle_deg")
        && f(&improved_raw, "length_m") <= f(&traditional, "length_m");
    s += &format!(
        "  fewer turns, less turning, no longer: {}\n\n",
        verdict(t1)
    );
    let (b0, a0) = (paper::TABLE2_BEFORE, paper::TABLE2_AFTER);
    s += "Table II: improved A* before vs after path-point optimisation  ours (change)        paper (change)\n";
    for (label, key, p0, p1) in [
        ("path points", "points", b0.0, a0.0),
        ("turning points", "turning_points", b0.1, a0.1),
        ("length [m]", "length_m", b0.2, a0.2),
    ] {
        let (a, b) = (f(&improved_raw, key), f(&improved, key));
        s += &format!(
            "  {label:<22} {a:>8.2} -> {b:>8.2} ({:>7})   {p0:>7.2} -> {p1:>7.2} ({:>7})\n",
            pct(a, b),
            pct(p0, p1)
        );
    }
    let t2 = f(&improved, "points") < f(&improved_raw, "points")
        && f(&improved, "length_m") <= f(&improved_raw, "length_m");
    s += &format!("  fewer points, not longer: {}\n\n", verdict(t2));
    let run_line = |name: &str, r: &Value| {
        format!(
            "  {name:<10} {:<9} driven {:>6.2} m  turning {:>6.1} deg  time {:>6.1} s  min clearance {:>5.2} m  collisions {}\n",
            r["outcome"].as_str().unwrap_or("?"),
            f(r, "driven_length_m"),
            f(r, "total_turning_deg"),
            f(r, "sim_time_s"),
            f(r, "min_clearance_m"),
            r["collisions"]
        )
    };
    s += "Fig. 8: DWA toward the goal without a global path (the concave trap)\n";
    s += &run_line("classic", &classic);
    s += &run_line("adaptive", &adaptive);
    let reached = |r: &Value| r["outcome"] == "reached";
    s += &format!(
        "  paper: classic falls into the trap, adaptive avoids it: {}\n\n",
        verdict(!reached(&classic) && reached(&adaptive))
    );
    s +=
        "Table V: fusion vs smoothed fusion (driven length)           ours                 paper\n";
    s += &run_line("fusion", &fusion);
    s += &run_line("smoothed", &smoothed);
    let (lf_, ls_) = (
        f(&fusion, "driven_length_m"),
        f(&smoothed, "driven_length_m"),
    );
    s += &format!(
        "  length fusion -> smoothed: {lf_:.2} -> {ls_:.2} m ({})   paper {:.2} -> {:.2} m ({})\n",
        pct(lf_, ls_),
        paper::TABLE5_FUSION,
        paper::TABLE5_SMOOTHED,
        pct(paper::TABLE5_FUSION, paper::TABLE5_SMOOTHED)
    );
    s += &format!(
        "  smoothed is shorter: {}\n",
        verdict(reached(&fusion) && reached(&smoothed) && ls_ < lf_)
    );
    s += &format!(
        "  smoothed turns less: {}\n\n",
        verdict(f(&smoothed, "total_turning_deg") < f(&fusion, "total_turning_deg"))
    );
    s += "Fig. 10: an obstacle driving straight at the robot from the front\n";
    s += &run_line("smoothed", &fig10);
    s += &format!(
        "  closest surface gap to the moving obstacle: {}\n  paper: avoided, back on the path, goal reached: {}\n",
        fig10["min_obstacle_gap_m"].as_f64().map_or("-".into(), |g| format!("{g:.2} m")),
        verdict(reached(&fig10) && fig10["collisions"] == 0)
    );
    s += &format!("\nresults: {}\n", out.join("results.json").display());
    Ok(s)
}

/// The sets of `lab experiment robustness`: what was run, and how each run ended.
pub struct RobustnessSet {
    /// What the set is ("paper path, a box every 1.5 m", "depot, random pairs", ...).
    pub name: String,
    /// Its runs.
    pub results: Vec<crate::trials::TrialResult>,
}

impl RobustnessSet {
    /// How many runs reached the goal.
    pub fn reached(&self) -> usize {
        self.results
            .iter()
            .filter(|r| r.outcome() == "reached")
            .count()
    }

    /// The largest localization error p95 and max over the runs \[m\]; `None` when the
    /// odometry was taken as the map.
    pub fn localization_error_m(&self) -> Option<(f64, f64)> {
        let errors: Vec<(f64, f64)> = self
            .results
            .iter()
            .filter(|r| r.report["localization"]["source"] != "odometry")
            .filter_map(|r| {
                let e = &r.report["localization"]["error_m"];
                Some((e["p95"].as_f64()?, e["max"].as_f64()?))
            })
            .collect();
        (!errors.is_empty()).then(|| {
            errors.iter().fold((0.0, 0.0), |(p, m), &(a, b)| {
                (f64::max(p, a), f64::max(m, b))
            })
        })
    }

    /// How many runs collided.
    pub fn collisions(&self) -> usize {
        self.results
            .iter()
            .filter(|r| r.report["collisions"].as_u64().unwrap_or(0) > 0)
            .count()
    }
}

/// Side of the parked boxes \[m\].
pub const BOX_SIZE: f64 = 0.6;
/// Spacing of the boxes along the paper's path \[m\].
pub const BOX_SPACING: f64 = 1.5;

/// `lab experiment robustness`: the paper scenario with a box parked every 1.5 m along its
/// path in turn, then on each of `maps` `pairs` random start/goal pairs, with no added
/// obstacle and with a box parked on each path. Lockstep, real processes. The odometry is
/// taken as the map; with `drifting`, it drifts as a real wheel base's
/// (`OdometryError::real_wheels`) and the localizer puts the robot on the map.
pub fn robustness(
    launch_dir: &Path,
    maps: &[PathBuf],
    pairs: usize,
    seed: u64,
    drifting: bool,
    out: &Path,
) -> anyhow::Result<Vec<RobustnessSet>> {
    use crate::trials::{self, Clearances, Trial};
    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    let mut base = LaunchFile::load(&launch_dir.join("paper.toml"))?;
    if drifting {
        base.localization = launch::launch_file::Localization::Localizer;
        base.base.odometry_error = Some(sim_base::OdometryError::real_wheels());
    } else {
        base = base.with_odometry_as_map();
    }
    let parallel = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(2);
    let inflation = base.global_planner.keep_off_m();
    let clear = Clearances::for_robot(inflation, BOX_SIZE);
    let mut sets = Vec::new();

    let grid = map_server::load(&base.map)?;
    let (s, g) = (base.scenario.start, base.scenario.goal);
    let path = trials::global_path(&base, &grid, [s[0], s[1]], g)
        .context("the paper scenario has no global path")?;
    let paper = Trial {
        name: "paper".into(),
        start: s,
        goal: g,
        obstacles: Vec::new(),
    };
    let paper_trials: Vec<Trial> =
        trials::placements_along(&base, &grid, &paper, &path, BOX_SPACING, BOX_SIZE, &clear)
            .into_iter()
            .enumerate()
            .map(|(i, p)| Trial {
                name: format!("paper-box{i:02}"),
                start: s,
                goal: g,
                obstacles: vec![trials::parked_box(p, BOX_SIZE)],
            })
            .collect();
    sets.push(RobustnessSet {
        name: format!("paper path, a {BOX_SIZE} m box every {BOX_SPACING} m"),
        results: trials::run_all(&base, &paper_trials, &out.join("paper"), parallel)?,
    });

    for map in maps {
        let mut lf = base.clone();
        lf.map = std::fs::canonicalize(map)
            .with_context(|| map.display().to_string())?
            .to_string_lossy()
            .into_owned();
        let grid = map_server::load(&lf.map)?;
        let stem = map
            .file_stem()
            .map_or("map".into(), |s| s.to_string_lossy().into_owned());
        let free = trials::random_pairs(&lf, &grid, pairs, seed, &clear, 3.0);
        // as many pairs again, each with a box that leaves a way around on its path (a
        // small map has few: more pairs are drawn until there are enough)
        let mut boxed: Vec<Trial> = Vec::new();
        let mut draw = seed.wrapping_add(1 << 32);
        while boxed.len() < pairs && draw < seed.wrapping_add(1 << 32) + 20 {
            let more = trials::random_pairs(&lf, &grid, pairs, draw, &clear, 3.0);
            boxed.extend(
                more.iter()
                    .filter_map(|t| trials::with_box_on_path(&lf, &grid, t, BOX_SIZE, &clear))
                    .take(pairs - boxed.len()),
            );
            draw += 1;
        }
        for (i, t) in boxed.iter_mut().enumerate() {
            t.name = format!("box{i:02}");
        }
        let dir = out.join(&stem);
        sets.push(RobustnessSet {
            name: format!("{stem}, random pairs"),
            results: trials::run_all(&lf, &free, &dir, parallel)?,
        });
        sets.push(RobustnessSet {
            name: format!("{stem}, random pairs, a box on each path"),
            results: trials::run_all(&lf, &boxed, &dir, parallel)?,
        });
    }
    std::fs::write(
        out.join("robustness.json"),
        serde_json::to_string_pretty(&robustness_json(&sets))? + "\n",
    )?;
    Ok(sets)
}

/// `robustness.json`: each set with its runs' scenarios and how they ended.
pub fn robustness_json(sets: &[RobustnessSet]) -> Value {
    let runs = |set: &RobustnessSet| -> Vec<Value> {
        set.results
            .iter()
            .map(|r| {
                let t = &r.trial;
                json!({
                    "name": t.name,
                    "start": t.start,
                    "goal": t.goal,
                    "box": t.obstacles.first().map(|o| o.start),
                    "outcome": r.outcome(),
                    "reason": r.report["reason"],
                    "collisions": r.report["collisions"],
                    "driven_length_m": r.report["driven_length_m"],
                    "sim_time_s": r.report["sim_time_s"],
                    "replans": r.report["replans"]["count"],
                    "recoveries": r.report["recoveries"],
                    "localization_error_m": r.report["localization"]["error_m"],
                    "odometry_error_m": r.report["odometry_error_m"],
                })
            })
            .collect()
    };
    let sets: Vec<Value> = sets
        .iter()
        .map(|set| {
            json!({
                "name": set.name,
                "runs": runs(set),
                "reached": set.reached(),
                "collisions": set.collisions(),
            })
        })
        .collect();
    json!({ "sets": sets })
}

/// The table `lab experiment robustness` prints.
pub fn robustness_table(sets: &[RobustnessSet]) -> String {
    let mut s = String::new();
    for set in sets {
        s += &format!(
            "{:<48} reached {:>3}/{:<3} ({:>5.1} %)  collisions {}\n",
            set.name,
            set.reached(),
            set.results.len(),
            100.0 * set.reached() as f64 / set.results.len().max(1) as f64,
            set.collisions()
        );
        if let Some((p95, max)) = set.localization_error_m() {
            s += &format!(
                "    localized: error p95 at most {p95:.3} m, max at most {max:.3} m over the runs\n"
            );
        }
        for r in set.results.iter().filter(|r| r.outcome() != "reached") {
            let t = &r.trial;
            s += &format!(
                "    {:<14} {:<9} start ({:.2}, {:.2}, {:.2}) goal ({:.2}, {:.2}){}  {}\n",
                t.name,
                r.outcome(),
                t.start[0],
                t.start[1],
                t.start[2],
                t.goal[0],
                t.goal[1],
                t.obstacles.first().map_or(String::new(), |o| format!(
                    " box ({:.2}, {:.2})",
                    o.start[0], o.start[1]
                )),
                r.report["reason"].as_str().unwrap_or(""),
            );
        }
    }
    s
}
