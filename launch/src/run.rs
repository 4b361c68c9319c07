//! `launch run`: start the four processes, wait until each is ready, send the goal, supervise
//! (restart what dies when asked), stop on goal, collision, time limit or Ctrl-C, and write
//! the report and the picture.

use crate::launch_file::{Clock, LaunchFile, ProcessSpec, ROLES};
use crate::sched::Scheduling;
use crate::svg;
use anyhow::{bail, Context};
use global_planner::{Planner, Point};
use serde_json::{json, Value};
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{wait_any, Fd, Node};
use shared_types::messages::*;
use shared_types::topics::*;
use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Overrides from the command line.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// Clock.
    pub clock: Option<Clock>,
    /// Time scale.
    pub time_scale: Option<f64>,
    /// Map.
    pub map: Option<String>,
    /// Start pose.
    pub start: Option<[f64; 3]>,
    /// Goal.
    pub goal: Option<[f64; 2]>,
    /// Namespace.
    pub namespace: Option<String>,
    /// Time limit [simulated s].
    pub timeout: Option<f64>,
    /// Processes to SIGKILL at simulated times.
    pub kills: Vec<(String, f64)>,
    /// No live progress line.
    pub quiet: bool,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The local planner reached the goal.
    Reached,
    /// The time limit passed.
    Timeout,
    /// The robot touched an obstacle.
    Collision,
    /// Ctrl-C, or the stack could not start.
    Aborted,
    /// No path, or no progress for a long time.
    Stuck,
}

impl Outcome {
    /// The name in report.json.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Reached => "reached",
            Outcome::Timeout => "timeout",
            Outcome::Collision => "collision",
            Outcome::Aborted => "aborted",
            Outcome::Stuck => "stuck",
        }
    }
}

/// The simulated time without 0.5 m of progress after which a run is `stuck` \[s\].
const STUCK_AFTER_S: f64 = 60.0;
/// A stop of the robot counts as caused by a fault only this soon after it [simulated s]
/// (command timeout 0.5 s + a tick + emergency braking from full speed 0.5 s, with margin).
const STOP_WINDOW_S: f64 = 3.0;
/// After the goal is reached, how long the base may take to come to rest [simulated s].
const REST_WAIT_S: f64 = 10.0;
/// How long each process has to report ready.
const READY_TIMEOUT: Duration = Duration::from_secs(20);

struct Managed {
    role: &'static str,
    spec: ProcessSpec,
    /// The scheduling the launch file asks for, and the one it runs with.
    wanted: Scheduling,
    scheduling: Scheduling,
    args: Vec<String>,
    child: Option<Child>,
    exits: u32,
    restarts: u32,
    log: PathBuf,
    killed_at: Option<(f64, Instant)>,
}

/// Finds a program: a path as given, else beside the running `launch` binary (the build's
/// target directory), else on PATH.
pub fn resolve(command: &str) -> PathBuf {
    if command.contains('/') {
        return PathBuf::from(command);
    }
    if let Some(dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf))
    {
        let beside = dir.join(command);
        if beside.exists() {
            return beside;
        }
    }
    PathBuf::from(command)
}

impl Managed {
    /// Starts the process with the scheduling it asks for; when the kernel refuses that, with
    /// the same CPUs at the normal priority, then with neither, saying so.
    fn spawn(&mut self) -> anyhow::Result<()> {
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.log)
            .with_context(|| self.log.display().to_string())?;
        let program = resolve(&self.spec.command);
        let wanted = &self.wanted;
        let mut attempts = vec![wanted.clone()];
        for fallback in [wanted.without_priority(), Scheduling::default()] {
            if !attempts.contains(&fallback) {
                attempts.push(fallback);
            }
        }
        let mut refused = None;
        for sched in attempts {
            let mut command = Command::new(&program);
            command
                .args(&self.args)
                .stdin(Stdio::null())
                .stdout(log.try_clone()?)
                .stderr(log.try_clone()?);
            sched.apply_in_child(&mut command);
            match command.spawn() {
                Ok(child) => {
                    if let Some(e) = refused {
                        let hint = if wanted.fifo_priority > 0 {
                            "; a real-time priority needs CAP_SYS_NICE or `ulimit -r`"
                        } else {
                            ""
                        };
                        eprintln!(
                            "launch: {}: {wanted} refused ({e}{hint}): running with {sched}",
                            self.role
                        );
                    }
                    self.scheduling = sched;
                    self.child = Some(child);
                    return Ok(());
                }
                Err(e) if !sched.is_default() => refused = refused.or(Some(e)),
                Err(e) => {
                    return Err(e)
                        .with_context(|| format!("starting {} ({})", self.role, program.display()))
                }
            }
        }
        unreachable!("the last attempt uses the default scheduling")
    }

    fn pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    fn signal(&self, sig: i32) {
        if let Some(pid) = self.pid() {
            // SAFETY: plain kill(2) on our own child's pid.
            unsafe { libc::kill(pid as i32, sig) };
        }
    }

    /// Stops the child: SIGTERM, then SIGKILL after `grace`; always reaped.
    fn stop(&mut self, grace: Duration) {
        let Some(mut child) = self.child.take() else {
            return;
        };
        if let Ok(None) = child.try_wait() {
            // SAFETY: as above.
            unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
            let deadline = Instant::now() + grace;
            while Instant::now() < deadline {
                if let Ok(Some(_)) = child.try_wait() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
            let _ = child.kill();
        }
        let _ = child.wait();
    }
}

fn process_kind_role(kind: u32) -> Option<&'static str> {
    match ProcessKind::from_wire(kind)? {
        ProcessKind::MapServer => Some("map-server"),
        ProcessKind::GlobalPlanner => Some("global-planner"),
        ProcessKind::LocalPlanner => Some("local-planner"),
        ProcessKind::Base => Some("base"),
        _ => None,
    }
}

fn us(l: &LatencySummary) -> Value {
    json!({"count": l.count, "p50": l.p50 as f64 / 1e3, "p90": l.p90 as f64 / 1e3, "p99": l.p99 as f64 / 1e3, "p999": l.p999 as f64 / 1e3, "max": l.max as f64 / 1e3})
}

/// A finished run: the report and where it was written.
pub struct RunResult {
    /// How it ended.
    pub outcome: Outcome,
    /// report.json's content.
    pub report: Value,
    /// The picture's path.
    pub svg: PathBuf,
}

/// Runs a launch file to its end.
pub fn run(file: &Path, overrides: &Overrides, out: &Path) -> anyhow::Result<RunResult> {
    let mut lf = LaunchFile::load(file)?;
    if let Some(c) = overrides.clock {
        lf.clock = c;
    }
    if let Some(k) = overrides.time_scale {
        lf.time_scale = k;
    }
    if let Some(m) = &overrides.map {
        lf.map = m.clone();
    }
    if let Some(s) = overrides.start {
        lf.scenario.start = s;
    }
    if let Some(g) = overrides.goal {
        lf.scenario.goal = g;
    }
    if let Some(t) = overrides.timeout {
        lf.time_limit_s = t;
    }
    if let Some(ns) = &overrides.namespace {
        lf.namespace = ns.clone();
    }
    lf.validate().with_context(|| file.display().to_string())?;
    for (p, _) in &overrides.kills {
        if !ROLES.contains(&p.as_str()) {
            bail!(
                "--kill {p}: unknown process (the roles are {})",
                ROLES.join(", ")
            );
        }
    }
    let namespace = if lf.namespace.is_empty() {
        format!("run-{}-{}", std::process::id(), monotonic_ns() % 1_000_000)
    } else {
        lf.namespace.clone()
    };
    // The map and the global path of the report come from the same libraries the processes use.
    let grid = map_server::load(&lf.map)?;
    let (start, goal) = (lf.scenario.start, lf.scenario.goal);
    let reference = Planner::new(&grid, lf.global_planner.clone())?
        .plan(Point::new(start[0], start[1]), Point::new(goal[0], goal[1]));

    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    let config_dir = out.join("config");
    let [gp_cfg, lp_cfg, base_cfg, scen_cfg] = lf.write_component_configs(&config_dir)?;
    let logs = out.join("logs");
    std::fs::create_dir_all(&logs)?;

    let node = Node::new(&namespace, "launcher").context("starting the launcher's node")?;
    let status_sub = node.subscriber::<StatusTopic>()?;
    let truth_sub = node.subscriber::<TruthTopic>()?;
    let odom_sub = node.subscriber::<OdomTopic>()?;
    let plan_sub = node.slice_subscriber::<PlanTopic>()?;
    let goal_pub = node.publisher::<GoalTopic>()?;

    let path = |p: &Path| p.to_string_lossy().into_owned();
    let wait = lf.wait.name().to_string();
    let mut procs: Vec<Managed> = ROLES
        .iter()
        .map(|&role| {
            let spec = lf.processes[role].clone();
            let mut args = vec!["--namespace".to_string(), namespace.clone()];
            match role {
                "map-server" => args.extend(["--map".into(), lf.map.clone()]),
                "global-planner" => args.extend(["--config".into(), path(&gp_cfg)]),
                "local-planner" => args.extend([
                    "--config".into(),
                    path(&lp_cfg),
                    "--wait".into(),
                    wait.clone(),
                ]),
                _ if spec.is_simulated() => args.extend([
                    "--world".into(),
                    lf.map.clone(),
                    "--start".into(),
                    format!("{},{},{}", start[0], start[1], start[2]),
                    "--scenario".into(),
                    path(&scen_cfg),
                    "--config".into(),
                    path(&base_cfg),
                    "--rate".into(),
                    lf.rate.to_string(),
                    "--clock".into(),
                    lf.clock.name().into(),
                    "--time-scale".into(),
                    lf.time_scale.to_string(),
                    "--wait".into(),
                    wait.clone(),
                ]),
                _ => {}
            }
            args.extend(spec.args.iter().cloned());
            Managed {
                role,
                wanted: spec.scheduling(lf.clock),
                scheduling: Scheduling::default(),
                spec,
                args,
                child: None,
                exits: 0,
                restarts: 0,
                log: logs.join(format!("{role}.log")),
                killed_at: None,
            }
        })
        .collect();

    for p in &procs {
        // `ProcessSpec::scheduling` drops the priority under the lockstep clock
        if p.spec.realtime_priority != p.wanted.fifo_priority {
            eprintln!(
                "launch: {}: realtime_priority ignored: a lockstep loop never sleeps, and at a \
                 real-time priority it would starve the machine",
                p.role
            );
        }
    }
    let wall_start = Instant::now();
    let result = supervise(
        &lf,
        &namespace,
        &mut procs,
        &overrides.kills,
        overrides.quiet,
        &status_sub,
        &truth_sub,
        &odom_sub,
        &plan_sub,
        &goal_pub,
    );
    for p in procs.iter_mut().rev() {
        p.stop(Duration::from_secs(3));
    }
    let sup = result?;
    let wall_time = wall_start.elapsed().as_secs_f64();

    // report
    let t = sup.truth;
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
    let processes: BTreeMap<&str, Value> = procs
        .iter()
        .map(|p| {
            let sched = p.scheduling.to_string();
            (
                p.role,
                json!({"exits": p.exits, "restarts": p.restarts, "scheduling": sched}),
            )
        })
        .collect();
    let finite = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
    let has_truth = t.is_some();
    let t = t.unwrap_or_default();
    let report = json!({
        "name": lf.name,
        "namespace": namespace,
        "outcome": sup.outcome.name(),
        "reached_goal": sup.outcome == Outcome::Reached,
        "collisions": t.collisions,
        "min_clearance_m": if has_truth { finite(t.min_clearance_m) } else { Value::Null },
        "driven_length_m": t.driven_m,
        "global_path_length_m": global_len,
        "total_turning_deg": t.turning_rad.to_degrees(),
        "sim_time_s": t.sim_time_ns as f64 * 1e-9,
        "wall_time_s": wall_time,
        "ticks": t.seq,
        "clock": lf.clock.name(),
        "time_scale": lf.time_scale,
        "rate_hz": lf.rate,
        "rejected_messages": sup.rejected.values().sum::<f64>() as u64,
        "missed_deadlines": t.missed_deadlines,
        "latency_us": us(&t.latency),
        "latency_breakdown_us": {
            "odom_delivery": us(&t.odom_delivery),
            "compute": us(&t.compute),
            "cmd_delivery": us(&t.cmd_delivery),
        },
        "processes": processes,
        "faults": sup.faults,
        "min_obstacle_gap_m": if lf.scenario.obstacles.iter().any(|o| o.moves()) { finite(t.min_obstacle_gap_m) } else { Value::Null },
    });
    std::fs::write(
        out.join("report.json"),
        serde_json::to_string_pretty(&report)? + "\n",
    )?;
    let max_speed = sup
        .trajectory
        .iter()
        .map(|p| p.2)
        .fold(lf.local_planner.max_v.min(1e9), f64::max);
    let picture = svg::Picture {
        title: format!(
            "{} — {} after {:.1} s, driven {:.2} m",
            if lf.name.is_empty() { "run" } else { &lf.name },
            sup.outcome.name(),
            t.sim_time_ns as f64 * 1e-9,
            t.driven_m
        ),
        raw_path: &raw_path,
        path: &opt_path,
        trajectory: &sup.trajectory,
        obstacle_tracks: &sup.obstacle_tracks,
        scenario_obstacles: &lf.scenario.obstacles,
        start: (start[0], start[1]),
        goal: (goal[0], goal[1]),
        max_speed,
    };
    let svg_path = out.join("run.svg");
    std::fs::write(&svg_path, svg::render(&grid, &picture))?;
    Ok(RunResult {
        outcome: sup.outcome,
        report,
        svg: svg_path,
    })
}

struct Supervised {
    outcome: Outcome,
    truth: Option<SimTruth>,
    trajectory: Vec<(f64, f64, f64)>,
    obstacle_tracks: Vec<Vec<(f64, f64)>>,
    plan: Option<Vec<(f64, f64)>>,
    rejected: BTreeMap<u32, f64>,
    faults: Vec<Value>,
}

#[allow(clippy::too_many_arguments)]
fn supervise(
    lf: &LaunchFile,
    namespace: &str,
    procs: &mut [Managed],
    kills: &[(String, f64)],
    quiet: bool,
    status_sub: &shared_types::ipc::Subscriber<StatusTopic>,
    truth_sub: &shared_types::ipc::Subscriber<TruthTopic>,
    odom_sub: &shared_types::ipc::Subscriber<OdomTopic>,
    plan_sub: &shared_types::ipc::SliceSubscriber<PlanTopic>,
    goal_pub: &shared_types::ipc::Publisher<GoalTopic>,
) -> anyhow::Result<Supervised> {
    let mut sup = Supervised {
        outcome: Outcome::Aborted,
        truth: None,
        trajectory: Vec::new(),
        obstacle_tracks: Vec::new(),
        plan: None,
        rejected: BTreeMap::new(),
        faults: Vec::new(),
    };
    // start in order, each one ready before the next
    for p in procs.iter_mut() {
        p.spawn()?;
        let role = p.role;
        let deadline = Instant::now() + READY_TIMEOUT;
        let mut ready = false;
        while !ready {
            if Node::termination_requested() {
                return Ok(sup);
            }
            if Instant::now() > deadline {
                bail!(
                    "{role} did not report ready within {} s (see {})",
                    READY_TIMEOUT.as_secs(),
                    p.log.display()
                );
            }
            if let Some(Ok(Some(status))) = p.child.as_mut().map(Child::try_wait) {
                bail!(
                    "{role} exited with {status} before it was ready (see {})",
                    p.log.display()
                );
            }
            wait_any(&[status_sub, odom_sub], Duration::from_millis(50))?;
            while let Some(s) = status_sub.receive()? {
                if s.event == StatusEvent::Ready as u32
                    && process_kind_role(s.process) == Some(role)
                {
                    ready = true;
                }
            }
            // a real base that does not announce itself is ready once it publishes odometry
            if role == "base" && odom_sub.latest()?.is_some() {
                ready = true;
            }
        }
    }
    // Odometry only told when the base was ready: from here on the launcher must not cost
    // every control tick a notification.
    odom_sub.never_notify();
    let goal = Goal {
        seq: 1,
        stamp_ns: monotonic_ns(),
        pose: Pose2D::new(lf.scenario.goal[0], lf.scenario.goal[1], 0.0),
        use_yaw: 0,
        _reserved: 0,
    };
    goal_pub.send(goal)?;
    let joins = Fd(goal_pub.joins_fd().expect("goal is a history topic"));
    let tty = std::io::stderr().is_terminal() && !quiet;
    let mut last_progress = Instant::now();
    let mut progress_anchor = (lf.scenario.start[0], lf.scenario.start[1], 0.0);
    let mut pending_kills: Vec<(String, f64)> = kills.to_vec();
    let wall_limit = Duration::from_secs_f64(
        lf.time_limit_s
            / if lf.clock == Clock::Realtime {
                lf.time_scale
            } else {
                50.0
            }
            * 3.0
            + 60.0,
    );
    let wall_start = Instant::now();
    let n_moving = lf
        .scenario
        .obstacles
        .iter()
        .filter(|o| o.moves())
        .count()
        .min(TRUTH_OBSTACLES);
    sup.obstacle_tracks = vec![Vec::new(); n_moving];
    let goal_xy = (lf.scenario.goal[0], lf.scenario.goal[1]);
    let mut last_pose_for_restart: Option<Pose2D> = None;
    let mut reached_at: Option<f64> = None;
    let mut base_offset = SimTruth::default();
    loop {
        if Node::termination_requested() {
            sup.outcome = Outcome::Aborted;
            break;
        }
        wait_any(
            &[status_sub, truth_sub, plan_sub, &joins],
            Duration::from_millis(50),
        )?;
        goal_pub.serve_late_joiners()?;
        let mut reached = false;
        let mut no_path = false;
        while let Some(s) = status_sub.receive()? {
            match StatusEvent::from_wire(s.event) {
                Some(StatusEvent::GoalReached) => reached = true,
                Some(StatusEvent::NoPath) => no_path = true,
                Some(StatusEvent::Rejected) => {
                    sup.rejected.insert(s.pid, s.value);
                }
                _ => {}
            }
        }
        // the report's global path is the first plan, from the start (replans after a fault
        // or a blockage start wherever the robot is)
        if let Some(p) = plan_sub.latest()? {
            if p.user_header().status == PlanStatus::Valid as u32 && sup.plan.is_none() {
                sup.plan = Some(p.payload().iter().map(|q| (q.x, q.y)).collect());
            }
        }
        while let Some(t) = truth_sub.receive()? {
            let mut t = *t;
            // A restarted base counts from zero again: carry the earlier instance's totals.
            if let Some(prev) = sup.truth {
                if t.seq + base_offset.seq < prev.seq {
                    base_offset = prev;
                }
            }
            if base_offset.seq > 0 {
                let o = &base_offset;
                t.seq += o.seq;
                t.sim_time_ns += o.sim_time_ns;
                t.driven_m += o.driven_m;
                t.turning_rad += o.turning_rad;
                t.collisions += o.collisions;
                t.rejected_commands += o.rejected_commands;
                t.missed_deadlines += o.missed_deadlines;
                t.stale_command_ticks += o.stale_command_ticks;
                t.min_clearance_m = t.min_clearance_m.min(o.min_clearance_m);
                t.min_obstacle_gap_m = t.min_obstacle_gap_m.min(o.min_obstacle_gap_m);
            }
            let sim_s = t.sim_time_ns as f64 * 1e-9;
            sup.trajectory.push((t.pose.x, t.pose.y, t.twist.v_x.abs()));
            for (track, o) in sup
                .obstacle_tracks
                .iter_mut()
                .zip(&t.obstacles[..t.obstacle_count as usize])
            {
                track.push((o.x, o.y));
            }
            last_pose_for_restart = Some(t.pose);
            // faults: did the robot have to stop after a kill? (only a stop soon after it
            // counts; the stop at the goal is not one)
            for f in sup.faults.iter_mut() {
                if f["_waiting_stop"] != true {
                    continue;
                }
                let at = f["at_s"].as_f64().unwrap_or(0.0);
                if sim_s - at > STOP_WINDOW_S {
                    f["_waiting_stop"] = json!(false);
                } else if t.twist.v_x.abs() < 1e-9 {
                    f["robot_stopped_after_s"] = json!(sim_s - at);
                    f["_waiting_stop"] = json!(false);
                }
            }
            if (t.pose.x - progress_anchor.0).hypot(t.pose.y - progress_anchor.1) >= 0.5 {
                progress_anchor = (t.pose.x, t.pose.y, sim_s);
            }
            sup.truth = Some(t);
        }
        let sim_now = sup.truth.map_or(0.0, |t| t.sim_time_ns as f64 * 1e-9);
        // fault injection
        pending_kills.retain(|(role, at)| {
            if sim_now < *at {
                return true;
            }
            if let Some(p) = procs.iter_mut().find(|p| p.role == role) {
                p.signal(libc::SIGKILL);
                p.killed_at = Some((sim_now, Instant::now()));
            }
            false
        });
        // children that died
        for p in procs.iter_mut() {
            let Some(child) = p.child.as_mut() else {
                continue;
            };
            let Ok(Some(status)) = child.try_wait() else {
                continue;
            };
            p.child = None;
            p.exits += 1;
            eprintln!("\nlaunch: {} exited with {status}", p.role);
            let mut fault = json!({"process": p.role, "at_s": sim_now, "detected_after_s": Value::Null, "robot_stopped_after_s": Value::Null, "restarted": false, "recovered": false, "_waiting_stop": true});
            if let Some((at, wall)) = p.killed_at.take() {
                fault["at_s"] = json!(at);
                fault["detected_after_s"] = json!(wall.elapsed().as_secs_f64());
            }
            if p.spec.respawn {
                if p.role == "base" && p.spec.is_simulated() {
                    // resume where the robot is, not at the scenario's start
                    if let (Some(pose), Some(i)) = (
                        last_pose_for_restart,
                        p.args.iter().position(|a| a == "--start"),
                    ) {
                        p.args[i + 1] = format!("{},{},{}", pose.x, pose.y, pose.yaw);
                    }
                }
                match p.spawn() {
                    Ok(()) => {
                        p.restarts += 1;
                        fault["restarted"] = json!(true);
                    }
                    Err(e) => eprintln!("launch: cannot restart {}: {e:#}", p.role),
                }
            }
            sup.faults.push(fault);
        }
        if reached {
            sup.outcome = Outcome::Reached;
            reached_at.get_or_insert(sim_now);
        }
        // once reached, let the base come to rest so the report's final state (driven length,
        // pose) does not depend on when the launcher happened to look
        if let Some(at) = reached_at {
            let resting = sup
                .truth
                .is_none_or(|t| t.twist.v_x.abs() < 1e-9 && t.twist.w.abs() < 1e-9);
            if resting || sim_now - at > REST_WAIT_S {
                break;
            }
            continue;
        }
        if let Some(t) = sup.truth {
            if t.collisions > 0 {
                sup.outcome = Outcome::Collision;
                break;
            }
            if sim_now >= lf.time_limit_s {
                sup.outcome = Outcome::Timeout;
                break;
            }
            if sim_now - progress_anchor.2 > STUCK_AFTER_S {
                sup.outcome = Outcome::Stuck;
                break;
            }
        }
        if no_path && sup.plan.is_none() {
            sup.outcome = Outcome::Stuck;
            break;
        }
        if wall_start.elapsed() > wall_limit {
            sup.outcome = Outcome::Timeout;
            break;
        }
        if last_progress.elapsed() >= Duration::from_millis(if tty { 250 } else { 5000 }) && !quiet
        {
            last_progress = Instant::now();
            if let Some(t) = sup.truth {
                let d = (goal_xy.0 - t.pose.x).hypot(goal_xy.1 - t.pose.y);
                let line = format!(
                    "[{namespace}] t {:6.1} s  to goal {:5.2} m  v {:4.2} m/s  loop p50 {:.0} us  p99 {:.0} us",
                    sim_now, d, t.twist.v_x, t.latency.p50 as f64 / 1e3, t.latency.p99 as f64 / 1e3
                );
                if tty {
                    eprint!("\r{line}   ");
                } else {
                    eprintln!("{line}");
                }
            }
        }
    }
    if tty {
        eprintln!();
    }
    let reached = sup.outcome == Outcome::Reached;
    for f in sup.faults.iter_mut() {
        f["recovered"] = json!(reached);
        if let Some(o) = f.as_object_mut() {
            o.remove("_waiting_stop");
        }
    }
    Ok(sup)
}

/// The short table printed at the end of a run.
pub fn summary(report: &Value, svg: &Path) -> String {
    let g = |k: &str| report.get(k).cloned().unwrap_or(Value::Null);
    let f = |v: Value| v.as_f64().map_or("-".to_string(), |x| format!("{x:.2}"));
    let l = &report["latency_us"];
    format!(
        "outcome           {}\n\
         driven length     {} m (global path {} m)\n\
         total turning     {} deg\n\
         min clearance     {} m\n\
         simulated time    {} s (wall {} s, {} ticks, {} clock)\n\
         collisions        {}\n\
         rejected messages {}\n\
         loop latency      p50 {} us  p90 {} us  p99 {} us  p99.9 {} us  max {} us  (n = {})\n\
         picture           {}\n",
        g("outcome").as_str().unwrap_or("?"),
        f(g("driven_length_m")),
        f(g("global_path_length_m")),
        f(g("total_turning_deg")),
        f(g("min_clearance_m")),
        f(g("sim_time_s")),
        f(g("wall_time_s")),
        g("ticks"),
        g("clock").as_str().unwrap_or("?"),
        g("collisions"),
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
