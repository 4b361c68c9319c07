//! Supervising a run: the processes started in order and each awaited until ready, the goal
//! sent, and then the run watched until it ends.

use super::localization::LocalizationRecord;
use super::measure::{LatencySource, LoopLatency, OdometryTrack};
use super::observer::CommandObserver;
use super::process::{process_kind_role, Managed};
use super::tunnels::Tunnels;
use super::watch::{ProgressLine, Watch};
use super::{Outcome, Overrides};
use crate::launch_file::LaunchFile;
use anyhow::{bail, Context};
use serde_json::Value;
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{
    wait_any, Domain, Fd, Node, Publisher, SliceSubscriber, Subscriber, Wakeable,
};
use shared_types::messages::*;
use shared_types::topics::*;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Child;
use std::time::{Duration, Instant};

/// How long each process has to report ready.
const READY_TIMEOUT: Duration = Duration::from_secs(20);

/// The launcher's own ports on the run's topics, in the base's domain, and in a split run
/// the status of every other domain it starts (its processes' `ready`).
pub(super) struct Ports {
    _node: Node,
    pub(super) domain: Domain,
    pub(super) others: Vec<(Node, Subscriber<StatusTopic>)>,
    pub(super) status_sub: Subscriber<StatusTopic>,
    pub(super) truth_sub: Subscriber<TruthTopic>,
    pub(super) odom_sub: Subscriber<OdomTopic>,
    pub(super) localization_sub: Subscriber<LocalizationTopic>,
    pub(super) receipt_sub: Subscriber<CmdReceiptTopic>,
    pub(super) plan_sub: SliceSubscriber<PlanTopic>,
    pub(super) goal_pub: Publisher<GoalTopic>,
    pub(super) status_pub: Publisher<StatusTopic>,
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
            truth_sub: node.subscriber_keeping::<TruthTopic>(OBSERVER_BUFFER)?,
            odom_sub: node.subscriber_keeping::<OdomTopic>(OBSERVER_BUFFER)?,
            localization_sub: node.subscriber_keeping::<LocalizationTopic>(OBSERVER_BUFFER)?,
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
    /// What the localization did.
    pub(super) localization: LocalizationRecord,
    /// The loop's latency from the base's receipts.
    pub(super) reported: LoopLatency,
    /// The loop's latency from the launcher's own observation of `cmd_vel`, when it observed.
    pub(super) observed: Option<LoopLatency>,
    /// The observer's thread, asked to stop; joined once the run's processes are stopped.
    pub(super) observer: Option<CommandObserver>,
    pub(super) trajectory: Vec<(f64, f64, f64)>,
    /// The true pose every [`crate::svg::FOOTPRINT_EVERY_M`] driven and the last one, where the
    /// picture draws the robot's footprint.
    pub(super) footprint_poses: Vec<Pose2D>,
    /// A simulated base's odometry as the stack put it on the map (the estimate), and as it
    /// came (the odometry alone), each tick, beside the true trajectory.
    pub(super) estimated: Vec<(f64, f64)>,
    pub(super) odometry_alone: Vec<(f64, f64)>,
    pub(super) obstacle_tracks: Vec<Vec<(f64, f64)>>,
    pub(super) plan: Option<Vec<(f64, f64)>>,
    /// What each process (by pid) refused: how many messages, and why the first was.
    pub(super) refusals: BTreeMap<u32, Refusals>,
    pub(super) faults: Vec<Value>,
    /// Why the run ended as it did, when it did not reach the goal.
    pub(super) reason: Option<String>,
    /// The global planner's replans after the first plan: `{at_s, reason}`.
    pub(super) replans: Vec<Value>,
    /// The local planner's yields to moving obstacles: `{at_s, to, obstacle_speed_mps}`.
    pub(super) yields: Vec<Value>,
    /// The local planner's recoveries: `{kind, at_s, blocked_by}`.
    pub(super) recoveries: Vec<Value>,
}

/// The messages one process refused.
#[derive(Debug, Clone)]
pub(super) struct Refusals {
    /// The process's role, as its status says (`base`, `local-planner`, ...).
    pub(super) process: &'static str,
    /// How many, so far.
    pub(super) count: u64,
    /// What its first refusal said (`cmd_vel: twist.w must be within ...`).
    pub(super) first: String,
}

impl Supervised {
    /// What the base refused, if it refused anything.
    pub(super) fn base_refusals(&self) -> Option<&Refusals> {
        self.refusals
            .values()
            .find(|r| r.process == ProcessKind::Base.name())
    }

    /// Nothing yet: a run that ends before it started is `aborted`.
    fn new(lf: &LaunchFile) -> Self {
        Supervised {
            outcome: Outcome::Aborted,
            truth: None,
            odometry: OdometryTrack::default(),
            localization: LocalizationRecord::new(lf.localization),
            reported: LoopLatency::new(LatencySource::Base),
            observed: None,
            observer: None,
            trajectory: Vec::new(),
            footprint_poses: Vec::new(),
            estimated: Vec::new(),
            odometry_alone: Vec::new(),
            obstacle_tracks: Vec::new(),
            plan: None,
            refusals: BTreeMap::new(),
            faults: Vec::new(),
            reason: None,
            replans: Vec::new(),
            yields: Vec::new(),
            recoveries: Vec::new(),
        }
    }

    /// The loop's latency: the base's receipts when it sent any, else the launcher's own
    /// observation.
    pub(super) fn latency(&self) -> &LoopLatency {
        match &self.observed {
            Some(seen) if self.reported.count() == 0 => seen,
            _ => &self.reported,
        }
    }

    pub(super) fn end(&mut self, outcome: Outcome, reason: impl Into<String>) {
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
    let mut sup = Supervised::new(lf);
    let mut statuses: Vec<&Subscriber<StatusTopic>> = vec![&ports.status_sub];
    statuses.extend(ports.others.iter().map(|(_, s)| s));
    if !start_in_order(procs, &statuses, Some((&ports.odom_sub, &mut sup.odometry)))? {
        sup.reason = Some("interrupted before the stack was ready".into());
        return Ok(sup);
    }
    // Odometry only told when the base was ready: from here on the launcher must not cost
    // every control tick a notification, and takes the messages every few ticks.
    ports.odom_sub.never_notify();
    ports.localization_sub.never_notify();
    ports.receipt_sub.never_notify();
    // Until the base shows it reports receipts, the launcher observes the commands itself.
    sup.observer = Some(CommandObserver::start(namespace, &ports.domain, lf.wait)?);
    send_goal(lf, &ports.goal_pub)?;
    let joins = Fd(ports.goal_pub.joins_fd().expect("goal is a history topic"));
    let mut watch = Watch::new(lf, ports, sup, overrides);
    let mut progress = ProgressLine::new(overrides.quiet);
    loop {
        if Node::termination_requested() {
            watch
                .sup
                .end(Outcome::Aborted, "interrupted (SIGINT or SIGTERM)");
            break;
        }
        wait_any(
            &[&ports.status_sub, &ports.truth_sub, &ports.plan_sub, &joins],
            Duration::from_millis(50),
        )?;
        ports.goal_pub.serve_late_joiners()?;
        let said = watch.read_status()?;
        watch.keep_first_plan()?;
        watch.read_odometry_and_receipts()?;
        watch.take_observed_commands();
        watch.read_truth()?;
        watch.follow_ticks();
        watch.inject_faults(procs, tunnels);
        watch.restart_exited(procs, tunnels);
        if said.reached || watch.truth_reached_at.is_some() {
            watch.sup.outcome = Outcome::Reached;
            let at = watch.truth_reached_at.unwrap_or(watch.sim_now());
            watch.reached_at.get_or_insert(at);
        }
        if let Some(at) = watch.reached_at {
            if watch.at_rest_after_goal(at) {
                break;
            }
            continue;
        }
        if let Some((outcome, why)) = watch.verdict(said) {
            watch.sup.end(outcome, why);
            break;
        }
        watch.next_stall_window();
        progress.show(namespace, &watch);
    }
    progress.close();
    watch.finish()
}

/// Sends the scenario's goal (the goal topic keeps it for late joiners).
fn send_goal(lf: &LaunchFile, goal_pub: &Publisher<GoalTopic>) -> anyhow::Result<()> {
    goal_pub.send(Goal {
        seq: 1,
        stamp_ns: monotonic_ns(),
        pose: Pose2D::new(lf.scenario.goal[0], lf.scenario.goal[1], 0.0),
        use_yaw: 0,
        _reserved: 0,
    })?;
    Ok(())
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
                // what it was doing: the last thing it said (waiting for the map, say)
                bail!(
                    "{role} did not report ready within {} s{} (see {})",
                    READY_TIMEOUT.as_secs(),
                    last_said(&p.log),
                    p.log.display()
                );
            }
            if let Some(Ok(Some(status))) = p.child.as_mut().map(Child::try_wait) {
                bail!(
                    "{role} exited with {status} before it was ready{} (see {})",
                    last_said(&p.log),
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

/// The last thing a process's log said, as ": LINE" to follow a message, or nothing.
fn last_said(log: &Path) -> String {
    last_error_line(log)
        .map(|line| format!(": {line}"))
        .unwrap_or_default()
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
