//! What a run leaves behind: `report.json`, `run.svg`, and the summary printed at the end.

use super::process::Managed;
use super::supervise::Supervised;
use super::{Outcome, RunResult};
use crate::launch_file::{Clock, LaunchFile, Localization};
use crate::stats::latency_summary_us;
use crate::svg;
use global_planner::Plan;
use serde_json::{json, Value};
use shared_types::grid::OccupancyGrid;
use shared_types::messages::{CollisionBlame, CollisionWith};
use std::collections::BTreeMap;

/// The picture draws the odometry alone beside the truth once it ends this far off \[m\].
const DRIFT_SHOWN_M: f64 = 0.1;
use std::path::Path;

/// What the report is written from.
pub(super) struct Finished<'a> {
    pub(super) lf: &'a LaunchFile,
    pub(super) namespace: &'a str,
    pub(super) grid: &'a OccupancyGrid,
    /// The launcher's own plan from the start, for the raw path (and the path when the
    /// planner published none).
    pub(super) reference: Option<&'a Plan>,
    pub(super) procs: &'a [Managed],
    /// A split run's tunnels: what crossed each, by domain.
    pub(super) crossed: Option<Value>,
    pub(super) sup: Supervised,
    pub(super) wall_time: f64,
}

/// Writes `out/report.json` and `out/run.svg`.
pub(super) fn write(run: Finished, out: &Path) -> anyhow::Result<RunResult> {
    let Finished {
        lf,
        namespace,
        grid,
        reference,
        procs,
        crossed,
        sup,
        wall_time,
    } = run;
    let (start, goal) = (lf.scenario.start, lf.scenario.goal);
    let raw_path: Vec<(f64, f64)> = reference
        .as_ref()
        .map(|p| p.raw.iter().map(|q| (q.x, q.y)).collect())
        .unwrap_or_default();
    let opt_path: Vec<(f64, f64)> = match &sup.plan {
        Some(p) => p.clone(),
        None => reference
            .as_ref()
            .map(|p| p.path.iter().map(|q| (q.x, q.y)).collect())
            .unwrap_or_default(),
    };
    let global_len: f64 = opt_path
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .fold(0.0, |a, b| a + b); // (an empty sum would print as -0)
    let processes = processes_report(procs);
    let finite = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
    let truth = sup.truth;
    let odometry = &sup.odometry;
    let latency = sup.latency();
    let has_latency = latency.count() > 0;
    let moving = lf.scenario.obstacles.iter().any(|o| o.moves());
    // the simulator's truth where there is one; else what the odometry says
    let (ticks, sim_time_s, driven_m, turning_rad) = match truth {
        Some(t) => (
            t.seq,
            t.sim_time_ns as f64 * 1e-9,
            t.driven_m,
            t.turning_rad,
        ),
        None => (
            odometry.ticks(),
            odometry.time_s(),
            odometry.driven_m,
            odometry.turning_rad,
        ),
    };
    let kinematics = if truth.is_some() { "truth" } else { "odometry" };
    let only_truth = |v: Value| if truth.is_some() { v } else { Value::Null };
    // In lockstep the simulation can outrun the launcher, which then sees only some of the
    // receipts; sim-base's own histograms of the same stamps (its ground truth) count them all.
    let complete_truth = truth.filter(|t| t.latency.count > latency.count());
    let latency_source = match complete_truth {
        Some(_) => Some("truth"),
        None => has_latency.then(|| latency.source().name()),
    };
    let (latency_us, breakdown_us) = match complete_truth {
        Some(t) => (
            latency_summary_us(&t.latency),
            json!({
                "odom_delivery": latency_summary_us(&t.odom_delivery),
                "compute": latency_summary_us(&t.compute),
                "cmd_delivery": latency_summary_us(&t.cmd_delivery),
            }),
        ),
        None => (latency.summary_us(), latency.breakdown_us()),
    };
    // what a lockstep run computed, to compare runs by (under the realtime clock the machine's
    // timing is part of it: not reported)
    let run_digest = truth
        .filter(|_| lf.clock == Clock::Lockstep)
        .map_or(Value::Null, |t| json!(format!("{:016x}", t.run_digest)));
    // the first collision: what with, and who moved
    let collision = truth.filter(|t| t.collisions > 0).map_or(Value::Null, |t| {
        let name = |w: Option<&'static str>| w.unwrap_or("?");
        json!({
            "at": [t.collision_pose.x, t.collision_pose.y],
            "with": name(CollisionWith::from_wire(t.collision_with).map(CollisionWith::name)),
            "blame": name(CollisionBlame::from_wire(t.collision_blame).map(CollisionBlame::name)),
            "robot_speed_toward_mps": t.collision_robot_speed,
            "obstacle_speed_mps": t.collision_obstacle_speed,
            "what_happened": super::watch::collision_words(&t),
        })
    });
    let mut report = json!({
        "name": lf.name,
        "namespace": namespace,
        "outcome": sup.outcome.name(),
        "reason": sup.reason.as_ref().map_or(Value::Null, |r| json!(r)),
        "replans": {"count": sup.replans.len(), "reasons": sup.replans},
        "recoveries": sup.recoveries,
        "reached_goal": sup.outcome == Outcome::Reached,
        "truth": truth.is_some(),
        "collisions": truth.map_or(Value::Null, |t| json!(t.collisions)),
        "min_clearance_m": truth.map_or(Value::Null, |t| finite(t.min_clearance_m)),
        "driven_length_m": driven_m,
        "global_path_length_m": global_len,
        "global_path": opt_path.iter().map(|&(x, y)| [x, y]).collect::<Vec<_>>(),
        "final_pose": truth.map_or(Value::Null, |t| json!([t.pose.x, t.pose.y, t.pose.yaw])),
        "total_turning_deg": turning_rad.to_degrees(),
        "sim_time_s": sim_time_s,
        "wall_time_s": wall_time,
        "ticks": ticks,
        "clock": lf.clock.name(),
        "time_scale": lf.time_scale,
        "rate_hz": lf.rate,
        "rejected_messages": sup.refusals.values().map(|r| r.count).sum::<u64>(),
        "missed_deadlines": truth.map_or(Value::Null, |t| json!(t.missed_deadlines)),
        "lost_odometry": odometry.lost,
        "late_commands": if has_latency { json!(latency.late(odometry)) } else { Value::Null },
        "latency_us": latency_us,
        "latency_breakdown_us": breakdown_us,
        "latency_source": latency_source,
        "observer_lag_us": sup.observed.as_ref().and_then(|seen| seen.lag_behind(&sup.reported)),
        "sources": {
            "ticks": kinematics, "sim_time_s": kinematics, "driven_length_m": kinematics,
            "total_turning_deg": kinematics, "trajectory": kinematics,
            "latency_us": latency_source,
            "collisions": only_truth(json!("truth")),
            "min_clearance_m": only_truth(json!("truth")),
            "min_obstacle_gap_m": only_truth(json!("truth")),
            "missed_deadlines": only_truth(json!("truth")),
        },
        "processes": processes,
        "faults": sup.faults.iter().cloned()
            .chain(super::tunnels::refused_peer_faults(crossed.as_ref()))
            .collect::<Vec<_>>(),
        "domains": domains_report(lf, crossed),
        "min_obstacle_gap_m": match truth {
            Some(t) if moving => finite(t.min_obstacle_gap_m),
            _ => Value::Null,
        },
    });
    report["collision"] = collision;
    report["yields"] = json!({"count": sup.yields.len(), "events": sup.yields});
    report["run_digest"] = run_digest;
    // which robot drove: its footprint and hardware limits
    report["robot"] = json!(lf.robot);
    report["refusals"] = sup
        .refusals
        .values()
        .map(|r| json!({"process": r.process, "count": r.count, "first_reason": r.first}))
        .collect();
    // where the base's odometry ends, and how far that is from where the robot truly is
    let odometry_end = odometry.last_pose();
    report["final_odometry_pose"] = odometry_end.map_or(Value::Null, |p| json!([p.x, p.y, p.yaw]));
    let odometry_error_m = match (truth, odometry_end) {
        (Some(t), Some(p)) => Some((t.pose.x - p.x).hypot(t.pose.y - p.y)),
        _ => None,
    };
    report["odometry_error_m"] = json!(odometry_error_m);
    report["localization"] = sup.localization.report(odometry_error_m);
    std::fs::write(
        out.join("report.json"),
        serde_json::to_string_pretty(&report)? + "\n",
    )?;
    let max_speed = sup
        .trajectory
        .iter()
        .map(|p| p.2)
        .fold(lf.local_planner.max_v.min(1e9), f64::max);
    // the robot's body along the way and where it ended
    let footprint = lf.robot.footprint().ok();
    let last = truth.map(|t| t.pose);
    let footprints: Vec<Vec<(f64, f64)>> = footprint.as_ref().map_or(Vec::new(), |f| {
        sup.footprint_poses
            .iter()
            .chain(last.iter())
            .map(|&p| f.outline(p))
            .collect()
    });
    let picture = svg::Picture {
        footprints: &footprints,
        title: format!(
            "{} — {} after {:.1} s, driven {:.2} m",
            if lf.name.is_empty() { "run" } else { &lf.name },
            sup.outcome.name(),
            sim_time_s,
            driven_m
        ),
        raw_path: &raw_path,
        path: &opt_path,
        trajectory: &sup.trajectory,
        // beside the truth: the estimate where the stack localized the odometry, the
        // odometry alone where it drifted
        estimated: if lf.localization == Localization::Odometry {
            &[]
        } else {
            &sup.estimated
        },
        odometry_alone: if odometry_error_m.is_some_and(|e| e > DRIFT_SHOWN_M) {
            &sup.odometry_alone
        } else {
            &[]
        },
        obstacle_tracks: &sup.obstacle_tracks,
        scenario_obstacles: &lf.scenario.obstacles,
        start: (start[0], start[1]),
        goal: (goal[0], goal[1]),
        max_speed,
    };
    let svg_path = out.join("run.svg");
    std::fs::write(&svg_path, svg::render(grid, &picture))?;
    Ok(RunResult {
        outcome: sup.outcome,
        report,
        svg: svg_path,
    })
}

/// The short table printed at the end of a run.
pub fn summary(report: &Value, svg: &Path) -> String {
    let g = |k: &str| report.get(k).cloned().unwrap_or(Value::Null);
    let f = |v: Value| v.as_f64().map_or("-".to_string(), |x| format!("{x:.2}"));
    let l = &report["latency_us"];
    let outcome = match report["reason"].as_str() {
        Some(why) => format!("{} ({why})", g("outcome").as_str().unwrap_or("?")),
        None => g("outcome").as_str().unwrap_or("?").to_string(),
    };
    let recoveries = report["recoveries"].as_array().map_or(0, Vec::len);
    let truth = if report["truth"] == true {
        format!(
            "min clearance     {} m\ncollisions        {}{}\n",
            f(g("min_clearance_m")),
            g("collisions"),
            report["collision"]["what_happened"]
                .as_str()
                .map_or(String::new(), |w| format!(" ({w})"))
        )
    } else {
        "ground truth      none (not a simulated base): no collisions or clearance\n".into()
    };
    let time = if report["truth"] == true {
        "simulated time"
    } else {
        "base time     "
    };
    // who refused what, first: a base that refuses the planner's commands is the story
    let refused: Vec<String> = report["refusals"]
        .as_array()
        .map(|all| {
            all.iter()
                .map(|r| {
                    format!(
                        "{} {}, first: {}",
                        r["process"].as_str().unwrap_or("?"),
                        r["count"],
                        r["first_reason"].as_str().unwrap_or("")
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let refused = if refused.is_empty() {
        String::new()
    } else {
        format!(" ({})", refused.join("; "))
    };
    let tunnels = tunnels_line(&report["domains"]);
    // what two lockstep runs compare by
    let digest = report["run_digest"]
        .as_str()
        .map_or(String::new(), |d| format!(", run digest {d}"));
    let measured_by = match report["latency_source"].as_str() {
        Some("base") => ", reported by the base",
        Some("launcher") => ", observed by the launcher on cmd_vel",
        Some("truth") => ", the simulated base's own count",
        _ => "",
    };
    format!(
        "outcome           {}\n\
         replans           {} ({} recoveries, {} yields)\n\
         driven length     {} m (global path {} m)\n\
         total turning     {} deg\n\
         {truth}\
         {time}    {} s (wall {} s, {} ticks, {} clock{digest})\n\
         rejected messages {}{refused}\n\
         {tunnels}\
         loop latency      p50 {} us  p90 {} us  p99 {} us  p99.9 {} us  max {} us  (n = {}{measured_by})\n\
         picture           {}\n",
        outcome,
        report["replans"]["count"],
        recoveries,
        report["yields"]["count"],
        f(g("driven_length_m")),
        f(g("global_path_length_m")),
        f(g("total_turning_deg")),
        f(g("sim_time_s")),
        f(g("wall_time_s")),
        g("ticks"),
        g("clock").as_str().unwrap_or("?"),
        g("rejected_messages"),
        f(l["p50"].clone()),
        f(l["p90"].clone()),
        f(l["p99"].clone()),
        f(l["p999"].clone()),
        f(l["max"].clone()),
        l["count"],
        svg.display()
    )
}

/// The summary's line on a split run's tunnels: per domain, whether its links are
/// authenticated, the peers linked (by certificate name), the peers refused and the messages
/// not let in; empty for a run in one domain.
fn tunnels_line(domains: &Value) -> String {
    let Some(domains) = domains.as_object() else {
        return String::new();
    };
    let count = |v: &Value| v.as_array().map_or(0, Vec::len);
    let parts: Vec<String> =
        domains
            .iter()
            .filter(|(_, d)| d["tunnel"].is_object())
            .map(|(name, d)| {
                let t = &d["tunnel"];
                let peers: Vec<String> = t["peers"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .map(|p| match p["identity"].as_str() {
                        Some(id) => id.to_string(),
                        None => {
                            format!("{} (unauthenticated)", p["address"].as_str().unwrap_or("?"))
                        }
                    })
                    .collect();
                let refused_messages: u64 = t["refused"]
                    .as_object()
                    .into_iter()
                    .flatten()
                    .filter_map(|(_, r)| r["messages"].as_u64())
                    .sum();
                format!(
                "{name}: {}, peers [{}], {} refused peers, {} offers and {} messages not let in",
                if t["authenticated"] == true { "mutual TLS" } else { "plain TCP" },
                peers.join(", "),
                count(&t["refused_peers"]),
                count(&t["refused_offers"]),
                refused_messages
            )
            })
            .collect();
    if parts.is_empty() {
        return String::new();
    }
    format!("tunnels           {}\n", parts.join("; "))
}

/// A split run's domains: each one's processes and what crossed its tunnel (messages and
/// bytes per topic both ways, the plan's delivery across it); `null` for a run in one domain.
/// The loop latency of the report is the base's domain's (the robot side).
fn domains_report(lf: &LaunchFile, crossed: Option<Value>) -> Value {
    let Some(mut crossed) = crossed else {
        return Value::Null;
    };
    let mut out = serde_json::Map::new();
    for name in lf.domains.keys() {
        let processes: Vec<&str> = lf
            .processes
            .iter()
            .filter(|(_, p)| p.domain.as_deref() == Some(name.as_str()))
            .map(|(role, _)| role.as_str())
            .collect();
        out.insert(
            name.clone(),
            json!({
                "processes": processes,
                "holds_the_base": lf.base_domain() == Some(name.as_str()),
                "tunnel": crossed.get_mut(name).map(Value::take).unwrap_or(Value::Null),
            }),
        );
    }
    Value::Object(out)
}

/// Each process's exits, restarts, scheduling and share of a core, by role.
fn processes_report(procs: &[Managed]) -> BTreeMap<&str, Value> {
    procs
        .iter()
        .map(|p| {
            let sched = p.scheduling.to_string();
            (
                p.role,
                json!({"exits": p.exits, "restarts": p.restarts, "scheduling": sched,
                       "cpu_percent": p.cpu.percent()}),
            )
        })
        .collect()
}

/// Writes `out/report.json` of a launcher that served one domain without the base
/// (`--only`): the outcome the base's launcher announced (`null` when interrupted first), its
/// processes, and what crossed its tunnel. Returns the report.
pub(super) fn write_served(
    lf: &LaunchFile,
    domain: &str,
    namespace: &str,
    procs: &[Managed],
    outcome: Option<&str>,
    crossed: Value,
    out: &Path,
) -> anyhow::Result<Value> {
    let faults = super::tunnels::refused_peer_faults(Some(&crossed));
    let mut domains = domains_report(lf, Some(crossed));
    if let Value::Object(all) = &mut domains {
        all.retain(|name, _| name == domain);
    }
    let report = json!({
        "name": lf.name,
        "namespace": namespace,
        "served_domain": domain,
        "outcome": outcome,
        "processes": processes_report(procs),
        "faults": faults,
        "domains": domains,
    });
    std::fs::write(
        out.join("report.json"),
        serde_json::to_string_pretty(&report)? + "\n",
    )?;
    Ok(report)
}
