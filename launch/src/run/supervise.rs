//! Supervising a run: the processes started in order and each awaited until ready, the goal
//! sent, and then the run watched until it ends.

use super::measure::{CommandArrival, LatencySource, LoopLatency, OdometryTrack};
use super::observer::CommandObserver;
use super::process::{process_kind_role, Managed};
use super::tunnels::{Tunnels, KILL_PREFIX};
use super::{Outcome, Overrides};
use crate::launch_file::{Clock, LaunchFile};
use anyhow::{bail, Context};
use serde_json::{json, Value};
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{
    wait_any, Domain, Fd, Node, Publisher, SliceSubscriber, Subscriber, Wakeable,
};
use shared_types::messages::*;
use shared_types::topics::*;
use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::Path;
use std::process::Child;
use std::time::{Duration, Instant};

/// The simulated time without 0.5 m of progress after which a run is `stuck` \[s\].
const STUCK_AFTER_S: f64 = 60.0;
/// A stop of the robot counts as caused by a fault only this soon after it [simulated s]
/// (command timeout 0.5 s + a tick + emergency braking from full speed 0.5 s, with margin).
const STOP_WINDOW_S: f64 = 3.0;
/// After the goal is reached, how long the base may take to come to rest [simulated s].
const REST_WAIT_S: f64 = 10.0;
/// How long each process has to report ready.
const READY_TIMEOUT: Duration = Duration::from_secs(20);

/// The launcher's own ports on the run's topics, in the base's domain, and in a split run
/// the status of every other domain it starts (its processes' `ready`).
pub(super) struct Ports {
    _node: Node,
    domain: Domain,
    others: Vec<(Node, Subscriber<StatusTopic>)>,
    status_sub: Subscriber<StatusTopic>,
    truth_sub: Subscriber<TruthTopic>,
    odom_sub: Subscriber<OdomTopic>,
    receipt_sub: Subscriber<CmdReceiptTopic>,
    plan_sub: SliceSubscriber<PlanTopic>,
    goal_pub: Publisher<GoalTopic>,
    status_pub: Publisher<StatusTopic>,
}

impl Ports {
    /// Opens them in `namespace`: in the base's domain of `lf`, and the status in each of
    /// `domains` besides.
    pub(super) fn open(lf: &LaunchFile, namespace: &str, domains: &[&str]) -> anyhow::Result<Self> {
        let domain = match lf.base_domain() {
            Some(d) => Domain::named(d)?,
            None => Domain::default(),
        };
        let node = Node::in_domain(&domain, namespace, "launcher")
            .context("starting the launcher's node")?;
        let mut others = Vec::new();
        for name in domains.iter().filter(|d| Some(**d) != lf.base_domain()) {
            let other = Node::in_domain(&Domain::named(name)?, namespace, "launcher")
                .with_context(|| format!("starting the launcher's node in domain {name}"))?;
            let status = other.subscriber::<StatusTopic>()?;
            others.push((other, status));
        }
        Ok(Ports {
            domain,
            others,
            status_sub: node.subscriber::<StatusTopic>()?,
            truth_sub: node.subscriber::<TruthTopic>()?,
            odom_sub: node.subscriber_keeping::<OdomTopic>(OBSERVER_BUFFER)?,
            receipt_sub: node.subscriber_keeping::<CmdReceiptTopic>(OBSERVER_BUFFER)?,
            plan_sub: node.slice_subscriber::<PlanTopic>()?,
            goal_pub: node.publisher::<GoalTopic>()?,
            status_pub: node.publisher::<StatusTopic>()?,
            _node: node,
        })
    }
}

impl Ports {
    /// Tells every domain's launcher that the run ended and how (`stopping`, the outcome's
    /// name as its text): the ones of a split run without the base end with it.
    pub(super) fn announce_end(&self, outcome: Outcome) {
        let end = Status::new(ProcessKind::Launcher, StatusEvent::Stopping, outcome.name());
        if let Err(e) = self.status_pub.send(end) {
            eprintln!("launch: cannot announce the end of the run: {e}");
        }
    }
}

pub(super) struct Supervised {
    pub(super) outcome: Outcome,
    /// The simulator's ground truth, from a simulated base.
    pub(super) truth: Option<SimTruth>,
    /// What the base's odometry tells.
    pub(super) odometry: OdometryTrack,
    /// The loop's latency from the base's receipts.
    pub(super) reported: LoopLatency,
    /// The loop's latency from the launcher's own observation of `cmd_vel`, when it observed.
    pub(super) observed: Option<LoopLatency>,
    /// The observer's thread, asked to stop; joined once the run's processes are stopped.
    pub(super) observer: Option<CommandObserver>,
    pub(super) trajectory: Vec<(f64, f64, f64)>,
    pub(super) obstacle_tracks: Vec<Vec<(f64, f64)>>,
    pub(super) plan: Option<Vec<(f64, f64)>>,
    pub(super) rejected: BTreeMap<u32, f64>,
    pub(super) faults: Vec<Value>,
    /// Why the run ended as it did, when it did not reach the goal.
    pub(super) reason: Option<String>,
    /// The global planner's replans after the first plan: `{at_s, reason}`.
    pub(super) replans: Vec<Value>,
    /// The local planner's recoveries: `{kind, at_s, blocked_by}`.
    pub(super) recoveries: Vec<Value>,
}

/// One tick of the robot: the base's time, pose and velocity.
#[derive(Debug, Clone, Copy)]
struct Tick {
    sim_s: f64,
    pose: Pose2D,
    twist: Twist2D,
}

impl Supervised {
    /// The loop's latency: the base's receipts when it sent any, else the launcher's own
    /// observation.
    pub(super) fn latency(&self) -> &LoopLatency {
        match &self.observed {
            Some(seen) if self.reported.count() == 0 => seen,
            _ => &self.reported,
        }
    }

    fn end(&mut self, outcome: Outcome, reason: impl Into<String>) {
        self.outcome = outcome;
        self.reason = Some(reason.into());
    }
}

/// Starts `procs` in order, each ready before the next; sends the goal; then watches the run
/// until it ends (goal, collision, time limit, Ctrl-C), restarting what dies when asked (and
/// any tunnel that ends), carrying out the overrides' kills.
pub(super) fn supervise(
    lf: &LaunchFile,
    namespace: &str,
    procs: &mut [Managed],
    tunnels: &mut Tunnels,
    overrides: &Overrides,
    ports: &Ports,
) -> anyhow::Result<Supervised> {
    let (quiet, observe_commands) = (overrides.quiet, overrides.observe_commands);
    let Ports {
        domain,
        others,
        status_sub,
        truth_sub,
        odom_sub,
        receipt_sub,
        plan_sub,
        goal_pub,
        status_pub: _,
        _node,
    } = ports;
    let mut sup = Supervised {
        outcome: Outcome::Aborted,
        truth: None,
        odometry: OdometryTrack::default(),
        reported: LoopLatency::new(LatencySource::Base),
        observed: None,
        observer: None,
        trajectory: Vec::new(),
        obstacle_tracks: Vec::new(),
        plan: None,
        rejected: BTreeMap::new(),
        faults: Vec::new(),
        reason: None,
        replans: Vec::new(),
        recoveries: Vec::new(),
    };
    // start in order, each one ready before the next
    let mut statuses: Vec<&Subscriber<StatusTopic>> = vec![status_sub];
    statuses.extend(others.iter().map(|(_, s)| s));
    if !start_in_order(procs, &statuses, Some((odom_sub, &mut sup.odometry)))? {
        sup.reason = Some("interrupted before the stack was ready".into());
        return Ok(sup);
    }
    // Odometry only told when the base was ready: from here on the launcher must not cost
    // every control tick a notification, and takes the messages every few ticks.
    odom_sub.never_notify();
    receipt_sub.never_notify();
    // Until the base shows it reports receipts, the launcher observes the commands itself.
    sup.observer = Some(CommandObserver::start(namespace, domain, lf.wait)?);
    let mut observing = true;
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
    let mut pending_kills: Vec<(String, f64)> = overrides.kills.clone();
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
    // a process that died and was not restarted, for the reason of what follows
    let mut dead: Option<String> = None;
    let simulated = lf.processes["base"].is_simulated();
    let mut ticks: Vec<Tick> = Vec::new();
    let mut robot: Option<Tick> = None;
    loop {
        if Node::termination_requested() {
            sup.end(Outcome::Aborted, "interrupted (SIGINT or SIGTERM)");
            break;
        }
        wait_any(
            &[status_sub, truth_sub, plan_sub, &joins],
            Duration::from_millis(50),
        )?;
        goal_pub.serve_late_joiners()?;
        let mut reached = false;
        let mut no_path = None;
        let mut gave_up = None;
        let sim_then = robot.map_or(0.0, |t| t.sim_s);
        while let Some(s) = status_sub.receive()? {
            match StatusEvent::from_wire(s.event) {
                Some(StatusEvent::GoalReached) => reached = true,
                Some(StatusEvent::NoPath) => no_path = Some(s.text()),
                Some(StatusEvent::GaveUp) => gave_up = Some(s.text()),
                Some(StatusEvent::Rejected) => {
                    sup.rejected.insert(s.pid, s.value);
                }
                Some(StatusEvent::Replanning) => sup
                    .replans
                    .push(json!({"at_s": sim_then, "reason": s.text()})),
                Some(StatusEvent::Recovery) => sup.recoveries.push(json!({
                    "kind": RecoveryKind::from_wire(s.code).map_or("?", RecoveryKind::name),
                    "at_s": sim_then,
                    "blocked_by": s.text(),
                })),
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
        while let Some(o) = odom_sub.receive()? {
            sup.odometry.push(&o);
            if !simulated {
                ticks.push(Tick {
                    sim_s: sup.odometry.time_s(),
                    pose: o.pose,
                    twist: o.twist,
                });
            }
        }
        while let Some(r) = receipt_sub.receive()? {
            sup.reported.push(CommandArrival::reported(&r));
        }
        if observing {
            if let Some(o) = &sup.observer {
                let seen = sup
                    .observed
                    .get_or_insert_with(|| LoopLatency::new(LatencySource::Launcher));
                for c in o.arrivals() {
                    seen.push(c);
                }
                // the base reports: the launcher's own look is not needed (unless asked for)
                if sup.reported.count() > 0 && !observe_commands {
                    o.request_stop();
                    observing = false;
                    sup.observed = None;
                }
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
            for (track, o) in sup
                .obstacle_tracks
                .iter_mut()
                .zip(&t.obstacles[..t.obstacle_count as usize])
            {
                track.push((o.x, o.y));
            }
            ticks.push(Tick {
                sim_s: t.sim_time_ns as f64 * 1e-9,
                pose: t.pose,
                twist: t.twist,
            });
            sup.truth = Some(t);
        }
        // each tick of the robot, from the simulator's truth or else from the odometry
        for tick in ticks.drain(..) {
            let (sim_s, pose) = (tick.sim_s, tick.pose);
            sup.trajectory.push((pose.x, pose.y, tick.twist.v_x.abs()));
            last_pose_for_restart = Some(pose);
            // faults: did the robot have to stop after a kill? (only a stop soon after it
            // counts; the stop at the goal is not one)
            for f in sup.faults.iter_mut() {
                if f["_waiting_stop"] != true {
                    continue;
                }
                let at = f["at_s"].as_f64().unwrap_or(0.0);
                if sim_s - at > STOP_WINDOW_S {
                    f["_waiting_stop"] = json!(false);
                } else if tick.twist.v_x.abs() < 1e-9 {
                    f["robot_stopped_after_s"] = json!(sim_s - at);
                    f["_waiting_stop"] = json!(false);
                }
            }
            if (pose.x - progress_anchor.0).hypot(pose.y - progress_anchor.1) >= 0.5 {
                progress_anchor = (pose.x, pose.y, sim_s);
            }
            robot = Some(tick);
        }
        let sim_now = robot.map_or(0.0, |t| t.sim_s);
        // fault injection
        pending_kills.retain(|(role, at)| {
            if sim_now < *at {
                return true;
            }
            if let Some(domain) = role.strip_prefix(KILL_PREFIX) {
                if !tunnels.kill(domain, sim_now) {
                    eprintln!("launch: --kill {role}: that tunnel does not run here");
                }
            } else if let Some(p) = procs.iter_mut().find(|p| p.role == role) {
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
            let killed = p.killed_at.take().map(|(at, wall)| (at, wall.elapsed()));
            let mut fault = fault_record(p.role, sim_now, killed);
            if !p.spec.respawn {
                dead = Some(format!("{} exited ({status}) and is not restarted", p.role));
            } else {
                if p.role == "base" && (p.spec.is_simulated() || p.spec.takes_start()) {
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
        for exit in tunnels.restart_exited() {
            let mut fault = fault_record(&exit.process, sim_now, exit.killed);
            fault["restarted"] = json!(exit.restarted);
            if !exit.restarted {
                dead = Some(format!(
                    "{} exited ({}) and could not be restarted",
                    exit.process, exit.status
                ));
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
            let resting = robot.is_none_or(|t| t.twist.v_x.abs() < 1e-9 && t.twist.w.abs() < 1e-9);
            if resting || sim_now - at > REST_WAIT_S {
                break;
            }
            continue;
        }
        let because = |what: String| match &dead {
            Some(d) => format!("{what}; {d}"),
            None => what,
        };
        if let Some(t) = sup.truth.filter(|t| t.collisions > 0) {
            let c = t.collision_pose;
            sup.end(
                Outcome::Collision,
                format!("collided at ({:.2}, {:.2}) after {sim_now:.1} s", c.x, c.y),
            );
            break;
        }
        if let Some(t) = robot {
            if sim_now >= lf.time_limit_s {
                let why = format!("the time limit of {} s passed", lf.time_limit_s);
                sup.end(Outcome::Timeout, because(why));
                break;
            }
            if sim_now - progress_anchor.2 > STUCK_AFTER_S {
                let why = format!(
                    "no progress of 0.5 m for {STUCK_AFTER_S} s (at ({:.2}, {:.2}))",
                    t.pose.x, t.pose.y
                );
                sup.end(Outcome::Stuck, because(why));
                break;
            }
        }
        if let Some(why) = gave_up {
            sup.end(Outcome::Blocked, why);
            break;
        }
        if let Some(why) = no_path {
            sup.end(Outcome::NoPath, why);
            break;
        }
        if wall_start.elapsed() > wall_limit {
            let why = format!(
                "the wall-clock limit of {:.0} s passed (the base's time did not advance)",
                wall_limit.as_secs_f64()
            );
            sup.end(Outcome::Timeout, because(why));
            break;
        }
        if last_progress.elapsed() >= Duration::from_millis(if tty { 250 } else { 5000 }) && !quiet
        {
            last_progress = Instant::now();
            if let Some(t) = robot {
                let d = (goal_xy.0 - t.pose.x).hypot(goal_xy.1 - t.pose.y);
                let latency = sup.latency().summary_us();
                let line = format!(
                    "[{namespace}] t {:6.1} s  to goal {:5.2} m  v {:4.2} m/s  loop p50 {:.0} us  p99 {:.0} us",
                    sim_now, d, t.twist.v_x, latency["p50"].as_f64().unwrap_or(0.0), latency["p99"].as_f64().unwrap_or(0.0)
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
    if let Some(o) = sup.observer.as_ref().filter(|_| observing) {
        let seen = sup
            .observed
            .get_or_insert_with(|| LoopLatency::new(LatencySource::Launcher));
        for c in o.arrivals() {
            seen.push(c);
        }
        o.request_stop();
    }
    while let Some(r) = receipt_sub.receive()? {
        sup.reported.push(CommandArrival::reported(&r));
    }
    while let Some(o) = odom_sub.receive()? {
        sup.odometry.push(&o);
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

/// A fault's record in the report: `process` ended at simulated time `now_s` (or was killed
/// at simulated time `at`, its end seen `detected` later), not yet restarted; the robot's
/// stop after it is filled in as it comes.
fn fault_record(process: &str, now_s: f64, killed: Option<(f64, Duration)>) -> Value {
    let mut fault = json!({"process": process, "at_s": now_s, "detected_after_s": Value::Null,
        "robot_stopped_after_s": Value::Null, "restarted": false, "recovered": false,
        "_waiting_stop": true});
    if let Some((at, detected)) = killed {
        fault["at_s"] = json!(at);
        fault["detected_after_s"] = json!(detected.as_secs_f64());
    }
    fault
}

/// A launcher of a domain without the base: starts `procs` (in `domain`) in order, then
/// keeps them running, restarting what dies when its spec asks (and its tunnel, whenever it
/// ends), until the base's launcher announces the end of the run (its outcome's name is
/// returned) or SIGINT/SIGTERM (`None`).
pub(super) fn serve(
    domain: &str,
    namespace: &str,
    procs: &mut [Managed],
    tunnels: &mut Tunnels,
) -> anyhow::Result<Option<String>> {
    let node = Node::in_domain(&Domain::named(domain)?, namespace, "launcher")
        .with_context(|| format!("starting the launcher's node in domain {domain}"))?;
    let status = node.subscriber::<StatusTopic>()?;
    if !start_in_order(procs, &[&status], None)? {
        return Ok(None);
    }
    eprintln!("launch: domain {domain} ready; serving until the base's launcher ends the run");
    while !Node::termination_requested() {
        wait_any(&[&status], Duration::from_millis(200))?;
        while let Some(s) = status.receive()? {
            if s.event == StatusEvent::Stopping as u32 && s.process == ProcessKind::Launcher as u32
            {
                return Ok(Some(s.text()));
            }
        }
        for p in procs.iter_mut() {
            let Some(Ok(Some(exit))) = p.child.as_mut().map(Child::try_wait) else {
                continue;
            };
            p.child = None;
            p.exits += 1;
            eprintln!("launch: {} exited with {exit}", p.role);
            if p.spec.respawn {
                match p.spawn() {
                    Ok(()) => p.restarts += 1,
                    Err(e) => eprintln!("launch: cannot restart {}: {e:#}", p.role),
                }
            }
        }
        tunnels.restart_exited();
    }
    Ok(None)
}

/// Starts `procs` in order, each one ready (its `ready` on one of `statuses`; a base that
/// does not announce itself, its first odometry on `base_odometry`, which it is pushed to)
/// before the next. False when interrupted first.
pub(super) fn start_in_order(
    procs: &mut [Managed],
    statuses: &[&Subscriber<StatusTopic>],
    mut base_odometry: Option<(&Subscriber<OdomTopic>, &mut OdometryTrack)>,
) -> anyhow::Result<bool> {
    for p in procs.iter_mut() {
        p.spawn()?;
        let role = p.role;
        let deadline = Instant::now() + READY_TIMEOUT;
        let mut ready = false;
        while !ready {
            if Node::termination_requested() {
                return Ok(false);
            }
            if Instant::now() > deadline {
                bail!(
                    "{role} did not report ready within {} s (see {})",
                    READY_TIMEOUT.as_secs(),
                    p.log.display()
                );
            }
            if let Some(Ok(Some(status))) = p.child.as_mut().map(Child::try_wait) {
                let why = last_error_line(&p.log)
                    .map(|line| format!(": {line}"))
                    .unwrap_or_default();
                bail!(
                    "{role} exited with {status} before it was ready{why} (see {})",
                    p.log.display()
                );
            }
            let mut sources: Vec<&dyn Wakeable> =
                statuses.iter().map(|s| *s as &dyn Wakeable).collect();
            if let Some((odom, _)) = &base_odometry {
                sources.push(*odom);
            }
            wait_any(&sources, Duration::from_millis(50))?;
            for sub in statuses {
                while let Some(s) = sub.receive()? {
                    if s.event == StatusEvent::Ready as u32
                        && process_kind_role(s.process) == Some(role)
                    {
                        ready = true;
                    }
                }
            }
            // a real base that does not announce itself is ready once it publishes odometry
            if let (Some((odom, track)), "base") = (&mut base_odometry, role) {
                while let Some(o) = odom.receive()? {
                    track.push(&o);
                    ready = true;
                }
            }
        }
    }
    Ok(true)
}

/// The last line of a process's log that reports an error (an `ERROR` record, or the
/// `program: error: ...` line every binary of the stack exits with), else its last line;
/// `None` for an empty or unreadable log.
pub(super) fn last_error_line(log: &Path) -> Option<String> {
    let text = std::fs::read_to_string(log).ok()?;
    let lines: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let error = lines
        .iter()
        .rev()
        .find(|l| l.contains(" ERROR ") || l.contains("error:") || l.starts_with("ERROR"));
    error.or(lines.last()).map(|l| l.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_error_line_of_a_log_is_found() {
        let dir = std::env::temp_dir().join(format!("zeronav-log-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let log = dir.join("base.log");
        std::fs::write(
            &log,
            "2026-12-18T05:00:00Z  INFO ready soon\n\
             sim-base: error: start (0, 0) puts the robot inside an obstacle\n\n",
        )
        .unwrap();
        assert_eq!(
            last_error_line(&log).as_deref(),
            Some("sim-base: error: start (0, 0) puts the robot inside an obstacle")
        );
        std::fs::write(&log, "2026-12-18T05:00:00Z ERROR map: no such file\nbye\n").unwrap();
        assert_eq!(
            last_error_line(&log).as_deref(),
            Some("2026-12-18T05:00:00Z ERROR map: no such file")
        );
        // no error line: the last line says most
        std::fs::write(&log, "one\ntwo\n").unwrap();
        assert_eq!(last_error_line(&log).as_deref(), Some("two"));
        std::fs::write(&log, "").unwrap();
        assert_eq!(last_error_line(&log), None);
        assert_eq!(last_error_line(&dir.join("missing.log")), None);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
