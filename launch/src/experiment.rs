//! `launch experiment paper`: the paper's results reproduced through the real processes
//! (lockstep), printed beside the paper's own numbers. Where the reproduction does not
//! confirm the paper, the table says so; nothing is tuned to make a claim hold.

use crate::launch_file::{Clock, LaunchFile};
use crate::run::{self, Overrides};
use anyhow::{bail, Context};
use local_planner::Variant;
use serde_json::{json, Value};
use std::path::Path;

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

fn plan_metrics(args: &[&str]) -> anyhow::Result<Value> {
    let exe = run::resolve("global-planner");
    let out = std::process::Command::new(&exe)
        .args([
            "plan", "--map", "paper", "--start", "3,3", "--goal", "28,20", "--json",
        ])
        .args(args)
        .output()
        .with_context(|| format!("running {}", exe.display()))?;
    if !out.status.success() {
        bail!(
            "global-planner plan {args:?} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let mut v: Value = serde_json::from_slice(&out.stdout)?;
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
    let dir = out.join(name);
    std::fs::create_dir_all(&dir)?;
    let file = dir.join("launch.toml");
    std::fs::write(&file, toml::to_string(&lf)?)?;
    let result = run::run(
        &file,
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
    let base = LaunchFile::load(&launch_dir.join("paper.toml"))?;
    let dynamic = LaunchFile::load(&launch_dir.join("paper-dynamic.toml"))?;
    let traditional = plan_metrics(&["--planner", "traditional"])?;
    let improved_raw = plan_metrics(&["--no-optimize"])?;
    let improved = plan_metrics(&[])?;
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
