//! Watching a run once it is going: each look at the topics, the children and the clocks is
//! a step of one job ([`Watch`]); [`super::supervise::supervise`] runs the steps until a
//! verdict ends the run.

use super::measure::{CommandArrival, LatencySource, LoopLatency};
use super::process::Managed;
use super::supervise::{Ports, Refusals, Supervised};
use super::tunnels::{Tunnels, KILL_PREFIX};
use super::{Outcome, Overrides};
use crate::launch_file::{Clock, LaunchFile};
use serde_json::{json, Value};
use shared_types::messages::*;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// The simulated time without 0.5 m of progress after which a run is `stuck` \[s\].
const STUCK_AFTER_S: f64 = 60.0;
/// A stop of the robot counts as caused by a fault only this soon after it [simulated s]
/// (command timeout 0.5 s + a tick + emergency braking from full speed 0.5 s, with margin).
const STOP_WINDOW_S: f64 = 3.0;
/// After the goal is reached, how long the base may take to come to rest [simulated s].
const REST_WAIT_S: f64 = 10.0;
/// How long a lockstep base is watched for crawling while it refuses commands (wall time).
const LOCKSTEP_STALL: Duration = Duration::from_secs(10);
/// A lockstep base whose time advances less than this over [`LOCKSTEP_STALL`] crawls
/// [simulated s] (a lockstep run advances tens of simulated seconds per wall second).
const STALLED_SIM_S: f64 = 2.0;
/// Progress is at least 0.5 m of driving \[m\].
const PROGRESS_M: f64 = 0.5;

/// One tick of the robot: the base's time, pose and velocity.
#[derive(Debug, Clone, Copy)]
struct Tick {
    sim_s: f64,
    pose: Pose2D,
    twist: Twist2D,
}

/// What the processes said on `status` since the last look.
#[derive(Debug, Default)]
pub(super) struct Said {
    /// The local planner reached the goal.
    pub(super) reached: bool,
    /// The global planner found no path, and why.
    no_path: Option<String>,
    /// The local planner gave up after its recoveries, and why.
    gave_up: Option<String>,
}

/// What the launcher keeps from look to look while a run goes.
pub(super) struct Watch<'a> {
    lf: &'a LaunchFile,
    ports: &'a Ports,
    pub(super) sup: Supervised,
    /// Whether the launcher still takes the commands' arrivals from its own observer.
    observing: bool,
    /// Observe `cmd_vel` even when the base reports receipts (`--observe-commands`).
    keep_observing: bool,
    /// The base is sim-base (its truth gives the ticks), not one measured from its odometry.
    simulated: bool,
    /// Ticks read since the last look, not yet followed.
    ticks: Vec<Tick>,
    /// The newest tick.
    robot: Option<Tick>,
    /// The totals of the simulated base's earlier instances (it counts from zero on restart).
    base_offset: SimTruth,
    /// Where and when (simulated s) the robot last made progress.
    progress_anchor: (f64, f64, f64),
    /// The same, followed through the truths as they are read (for the tick that ends a run).
    truth_anchor: (f64, f64, f64),
    /// `--kill`s still to carry out.
    pending_kills: Vec<(String, f64)>,
    /// A process that died and was not restarted, for the reason of what follows.
    dead: Option<String>,
    /// When the goal was reached [simulated s].
    pub(super) reached_at: Option<f64>,
    /// When the truth first showed the local planner's command saying "reached" [simulated
    /// s]: the tick itself, however late the launcher looks.
    pub(super) truth_reached_at: Option<f64>,
    /// The truth's tick that ends the run is in (the first at rest after the goal, of the
    /// first collision, at the time limit, or without progress for [`STUCK_AFTER_S`]): later
    /// ones are not taken, so the report is of that tick however late the launcher looks.
    truth_final: bool,
    wall_start: Instant,
    wall_limit: Duration,
    /// The last look at whether a lockstep base still advances: when (wall clock), its time
    /// then, and how many commands it had refused.
    stall_check: (Instant, f64, u64),
}

impl<'a> Watch<'a> {
    /// Watching `lf`'s run through `ports`, carrying on `sup`.
    pub(super) fn new(
        lf: &'a LaunchFile,
        ports: &'a Ports,
        mut sup: Supervised,
        overrides: &Overrides,
    ) -> Self {
        let moving = lf.scenario.obstacles.iter().filter(|o| o.moves()).count();
        sup.obstacle_tracks = vec![Vec::new(); moving.min(TRUTH_OBSTACLES)];
        // a run whose base stops advancing ends this long after it started, whatever its clock
        let wall_speed = if lf.clock == Clock::Realtime {
            lf.time_scale
        } else {
            50.0
        };
        Watch {
            lf,
            ports,
            sup,
            observing: true,
            keep_observing: overrides.observe_commands,
            simulated: lf.processes["base"].is_simulated(),
            ticks: Vec::new(),
            robot: None,
            base_offset: SimTruth::default(),
            progress_anchor: (lf.scenario.start[0], lf.scenario.start[1], 0.0),
            truth_anchor: (lf.scenario.start[0], lf.scenario.start[1], 0.0),
            pending_kills: overrides.kills.clone(),
            dead: None,
            reached_at: None,
            truth_reached_at: None,
            truth_final: false,
            wall_start: Instant::now(),
            wall_limit: Duration::from_secs_f64(lf.time_limit_s / wall_speed * 3.0 + 60.0),
            stall_check: (Instant::now(), 0.0, 0),
        }
    }

    /// The base's time of the newest tick \[s\].
    pub(super) fn sim_now(&self) -> f64 {
        self.robot.map_or(0.0, |t| t.sim_s)
    }

    /// Reads `status`: refusals, replans and recoveries into the record, and what ends a run.
    pub(super) fn read_status(&mut self) -> anyhow::Result<Said> {
        let mut said = Said::default();
        let now = self.sim_now();
        while let Some(s) = self.ports.status_sub.receive()? {
            // the tick the event happened at, where the sender says (the stack's planners
            // do), else the newest the launcher has seen
            let at_s = if s.sim_time_ns > 0 {
                s.sim_time_ns as f64 * 1e-9
            } else {
                now
            };
            match StatusEvent::from_wire(s.event) {
                Some(StatusEvent::GoalReached) => said.reached = true,
                Some(StatusEvent::NoPath) => said.no_path = Some(s.text()),
                Some(StatusEvent::GaveUp) => said.gave_up = Some(s.text()),
                Some(StatusEvent::Rejected) => {
                    let process = ProcessKind::from_wire(s.process).unwrap_or(ProcessKind::Other);
                    let r = self.sup.refusals.entry(s.pid).or_insert_with(|| Refusals {
                        process: process.name(),
                        count: 0,
                        first: s.text(),
                    });
                    r.count = s.value as u64;
                }
                Some(StatusEvent::Replanning) => {
                    self.sup
                        .replans
                        .push(json!({"at_s": at_s, "reason": s.text()}));
                }
                Some(StatusEvent::Yielding) => self.sup.yields.push(json!({
                    "at_s": at_s,
                    "to": s.text(),
                    "obstacle_speed_mps": s.value,
                })),
                Some(StatusEvent::Recovery) => self.sup.recoveries.push(json!({
                    "kind": RecoveryKind::from_wire(s.code).map_or("?", RecoveryKind::name),
                    "at_s": at_s,
                    "blocked_by": s.text(),
                })),
                _ => {}
            }
        }
        Ok(said)
    }

    /// Keeps the first valid plan: the report's global path is the one from the start
    /// (replans after a fault or a blockage start wherever the robot is).
    pub(super) fn keep_first_plan(&mut self) -> anyhow::Result<()> {
        if let Some(p) = self.ports.plan_sub.latest()? {
            if p.user_header().status == PlanStatus::Valid as u32 && self.sup.plan.is_none() {
                self.sup.plan = Some(p.payload().iter().map(|q| (q.x, q.y)).collect());
            }
        }
        Ok(())
    }

    /// Reads the base's odometry (a base that is not simulated is followed by it) and its
    /// receipts of commands.
    pub(super) fn read_odometry_and_receipts(&mut self) -> anyhow::Result<()> {
        while let Some(e) = self.ports.localization_sub.receive()? {
            self.sup.localization.take_estimate(&e);
        }
        while let Some(o) = self.ports.odom_sub.receive()? {
            self.sup.odometry.push(&o);
            let on_map = self.sup.localization.take_odometry(&o);
            if self.simulated {
                self.sup.estimated.push((on_map.x, on_map.y));
                self.sup.odometry_alone.push((o.pose.x, o.pose.y));
            } else {
                self.ticks.push(Tick {
                    sim_s: self.sup.odometry.time_s(),
                    pose: on_map,
                    twist: o.twist,
                });
            }
        }
        while let Some(r) = self.ports.receipt_sub.receive()? {
            self.sup.reported.push(CommandArrival::reported(&r));
        }
        Ok(())
    }

    /// Takes the commands' arrivals the launcher observed itself, until the base shows that
    /// it reports its receipts (unless asked to keep observing).
    pub(super) fn take_observed_commands(&mut self) {
        if !self.observing {
            return;
        }
        self.take_arrivals();
        if self.sup.reported.count() > 0 && !self.keep_observing {
            if let Some(o) = &self.sup.observer {
                o.request_stop();
            }
            self.observing = false;
            self.sup.observed = None;
        }
    }

    /// The commands' arrivals the observer saw since the last look.
    fn take_arrivals(&mut self) {
        if let Some(o) = &self.sup.observer {
            let seen = self
                .sup
                .observed
                .get_or_insert_with(|| LoopLatency::new(LatencySource::Launcher));
            for c in o.arrivals() {
                seen.push(c);
            }
        }
    }

    /// Reads the simulator's ground truth: the totals carried across a restart of the base,
    /// the moving obstacles' tracks, and the ticks.
    pub(super) fn read_truth(&mut self) -> anyhow::Result<()> {
        while let Some(t) = self.ports.truth_sub.receive()? {
            if self.truth_final {
                continue;
            }
            let mut t = *t;
            // a restarted base counts from zero again: carry the earlier instance's totals
            if let Some(prev) = self.sup.truth {
                if t.seq + self.base_offset.seq < prev.seq {
                    self.base_offset = prev;
                }
            }
            carry_totals(&mut t, &self.base_offset);
            self.sup.localization.take_truth(&t);
            for (track, o) in self
                .sup
                .obstacle_tracks
                .iter_mut()
                .zip(&t.obstacles[..t.obstacle_count as usize])
            {
                track.push((o.x, o.y));
            }
            self.ticks.push(Tick {
                sim_s: t.sim_time_ns as f64 * 1e-9,
                pose: t.pose,
                twist: t.twist,
            });
            self.sup.truth = Some(t);
            self.truth_final = self.ends_the_run(&t);
        }
        Ok(())
    }

    /// Whether the run's time limit has passed at `sim_s`.
    fn out_of_time(&self, sim_s: f64) -> bool {
        sim_s >= self.lf.time_limit_s
    }

    /// Whether the truth `t` is of the tick that ends the run: the first at rest (or
    /// [`REST_WAIT_S`] on) after the tick whose command said "reached", the first collision,
    /// the first at the time limit, or the first [`STUCK_AFTER_S`] after the last progress.
    fn ends_the_run(&mut self, t: &SimTruth) -> bool {
        let sim_s = t.sim_time_ns as f64 * 1e-9;
        advance_anchor(&mut self.truth_anchor, &t.pose, sim_s);
        let out_of_time = self.out_of_time(sim_s);
        let stuck = stuck(self.truth_anchor, sim_s);
        if t.planner_state == PlannerState::GoalReached as u32 {
            self.truth_reached_at.get_or_insert(sim_s);
        }
        let resting = t.twist.v_x.abs() < 1e-9 && t.twist.w.abs() < 1e-9;
        let at_rest = self
            .truth_reached_at
            .is_some_and(|at| resting || sim_s - at > REST_WAIT_S);
        at_rest || t.collisions > 0 || out_of_time || stuck
    }

    /// Follows the robot through the ticks read: its trajectory, whether it stopped after a
    /// fault, and its progress.
    pub(super) fn follow_ticks(&mut self) {
        for tick in std::mem::take(&mut self.ticks) {
            let (sim_s, pose) = (tick.sim_s, tick.pose);
            self.sup
                .trajectory
                .push((pose.x, pose.y, tick.twist.v_x.abs()));
            let drawn = &mut self.sup.footprint_poses;
            let far = drawn.last().is_none_or(|p| {
                (p.x - pose.x).hypot(p.y - pose.y) >= crate::svg::FOOTPRINT_EVERY_M
            });
            if far {
                drawn.push(pose);
            }
            // did the robot have to stop after a kill? (only a stop soon after it counts; the
            // stop at the goal is not one)
            for f in self.sup.faults.iter_mut() {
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
            advance_anchor(&mut self.progress_anchor, &pose, sim_s);
            self.robot = Some(tick);
        }
    }

    /// Carries out the `--kill`s that are due.
    pub(super) fn inject_faults(&mut self, procs: &mut [Managed], tunnels: &mut Tunnels) {
        let now = self.sim_now();
        self.pending_kills.retain(|(role, at)| {
            if now < *at {
                return true;
            }
            if let Some(domain) = role.strip_prefix(KILL_PREFIX) {
                if !tunnels.kill(domain, now) {
                    eprintln!("launch: --kill {role}: that tunnel does not run here");
                }
            } else if let Some(p) = procs.iter_mut().find(|p| p.role == role) {
                p.signal(libc::SIGKILL);
                p.killed_at = Some((now, Instant::now()));
            }
            false
        });
    }

    /// Restarts the children and tunnels that ended (a base where the robot is), recording
    /// each as a fault; one that is not restarted is remembered for the run's reason.
    pub(super) fn restart_exited(&mut self, procs: &mut [Managed], tunnels: &mut Tunnels) {
        let now = self.sim_now();
        for p in procs.iter_mut() {
            let Some(Ok(Some(status))) = p.child.as_mut().map(std::process::Child::try_wait) else {
                continue;
            };
            p.child = None;
            p.exits += 1;
            eprintln!("\nlaunch: {} exited with {status}", p.role);
            let killed = p.killed_at.take().map(|(at, wall)| (at, wall.elapsed()));
            let mut fault = fault_record(p.role, now, killed);
            if !p.spec.respawn {
                self.dead = Some(format!("{} exited ({status}) and is not restarted", p.role));
                self.sup.faults.push(fault);
                continue;
            }
            if p.role == "localizer" {
                // start again where the robot was believed to be
                let estimated = self.sup.localization.estimated_pose();
                if let (Some(e), Some(i)) = (estimated, p.args.iter().position(|a| a == "--start"))
                {
                    p.args[i + 1] = format!("{},{},{}", e.x, e.y, e.yaw);
                }
            }
            if p.role == "base" && (p.spec.is_simulated() || p.spec.takes_start()) {
                // resume where the robot is, not at the scenario's start
                if let (Some(t), Some(i)) = (self.robot, p.args.iter().position(|a| a == "--start"))
                {
                    p.args[i + 1] = format!("{},{},{}", t.pose.x, t.pose.y, t.pose.yaw);
                }
            }
            match p.spawn() {
                Ok(()) => {
                    p.restarts += 1;
                    fault["restarted"] = json!(true);
                }
                Err(e) => eprintln!("launch: cannot restart {}: {e:#}", p.role),
            }
            self.sup.faults.push(fault);
        }
        for exit in tunnels.restart_exited() {
            let mut fault = fault_record(&exit.process, now, exit.killed);
            fault["restarted"] = json!(exit.restarted);
            if !exit.restarted {
                self.dead = Some(format!(
                    "{} exited ({}) and could not be restarted",
                    exit.process, exit.status
                ));
            }
            self.sup.faults.push(fault);
        }
    }

    /// Once the goal is reached: whether the base has come to rest (or had long enough), so
    /// the report's final state does not depend on when the launcher happened to look.
    pub(super) fn at_rest_after_goal(&self, reached_at: f64) -> bool {
        if self.simulated {
            // the truth's own tick, not the newest the launcher happened to read
            return self.truth_final || self.sim_now() - reached_at > REST_WAIT_S;
        }
        let resting = self
            .robot
            .is_none_or(|t| t.twist.v_x.abs() < 1e-9 && t.twist.w.abs() < 1e-9);
        resting || self.sim_now() - reached_at > REST_WAIT_S
    }

    /// How the run ends now, if it does: a collision, the time limit, no progress, a robot
    /// that gave up, no path, or a base whose time stopped advancing.
    pub(super) fn verdict(&self, said: Said) -> Option<(Outcome, String)> {
        let now = self.sim_now();
        let refused = self.sup.base_refusals().map(|r| {
            format!(
                "the base refused {} of the local planner's commands, the first: {}",
                r.count, r.first
            )
        });
        let because = |what: String| match (&self.dead, &refused) {
            (Some(d), _) => format!("{what}; {d}"),
            (None, Some(r)) => format!("{what}; {r}"),
            (None, None) => what,
        };
        if let Some(t) = self.sup.truth.filter(|t| t.collisions > 0) {
            let c = t.collision_pose;
            let why = format!(
                "collided at ({:.2}, {:.2}) after {now:.1} s: {}",
                c.x,
                c.y,
                collision_words(&t)
            );
            return Some((Outcome::Collision, why));
        }
        if let Some(t) = self.robot {
            if self.out_of_time(now) {
                let why = format!("the time limit of {} s passed", self.lf.time_limit_s);
                return Some((Outcome::Timeout, because(why)));
            }
            if stuck(self.progress_anchor, now) {
                let why = format!(
                    "no progress of {PROGRESS_M} m for {STUCK_AFTER_S} s (at ({:.2}, {:.2}))",
                    t.pose.x, t.pose.y
                );
                return Some((Outcome::Stuck, because(why)));
            }
        }
        if let Some(why) = said.gave_up {
            if self.sup.localization.state() == Some(LocalizationState::Lost) {
                return Some((Outcome::Lost, why));
            }
            return Some((Outcome::Blocked, why));
        }
        if let Some(why) = said.no_path {
            return Some((Outcome::NoPath, why));
        }
        if let Some(r) = refused.as_ref().filter(|_| self.stalled_by_refusals()) {
            let why = format!(
                "the base's time all but stopped ({:.1} s in {} s of wall time) while it refused \
                 commands: {r}",
                self.sim_now() - self.stall_check.1,
                LOCKSTEP_STALL.as_secs()
            );
            return Some((Outcome::Refused, why));
        }
        if self.wall_start.elapsed() > self.wall_limit {
            let why = format!(
                "the wall-clock limit of {:.0} s passed (the base's time did not advance)",
                self.wall_limit.as_secs_f64()
            );
            return Some((Outcome::Timeout, because(why)));
        }
        None
    }

    /// A lockstep base waits for an answer it accepts and steps only when its wait runs out:
    /// one that refuses the commands crawls (a tick per wait). True when, over the last
    /// [`LOCKSTEP_STALL`] of wall time, its time advanced less than [`STALLED_SIM_S`] while
    /// it refused more commands.
    fn stalled_by_refusals(&self) -> bool {
        let (since, sim_then, refused_then) = self.stall_check;
        self.lf.clock == Clock::Lockstep
            && since.elapsed() >= LOCKSTEP_STALL
            && self.sim_now() - sim_then < STALLED_SIM_S
            && self
                .sup
                .base_refusals()
                .is_some_and(|r| r.count > refused_then)
    }

    /// Starts a new window of [`Watch::stalled_by_refusals`] once one has passed.
    pub(super) fn next_stall_window(&mut self) {
        if self.stall_check.0.elapsed() >= LOCKSTEP_STALL {
            let refused = self.sup.base_refusals().map_or(0, |r| r.count);
            self.stall_check = (Instant::now(), self.sim_now(), refused);
        }
    }

    /// The distance to the goal and the newest velocity, for the progress line.
    fn progress(&self) -> Option<(f64, f64)> {
        let [gx, gy] = self.lf.scenario.goal;
        self.robot
            .map(|t| ((gx - t.pose.x).hypot(gy - t.pose.y), t.twist.v_x))
    }

    /// After the last look: the arrivals and odometry still unread, and the faults' records
    /// closed.
    pub(super) fn finish(mut self) -> anyhow::Result<Supervised> {
        // What the stack said up to the run's last tick: the loop may have stood still between
        // its look at `status` and its look at the truth that ended the run (the machine was
        // busy), and what was said meanwhile is still queued. What was said after that tick
        // (the base steps on until it is stopped) is past the run.
        self.read_status()?;
        if let Some(end) = self.sup.truth.filter(|_| self.simulated) {
            let end_s = end.sim_time_ns as f64 * 1e-9;
            keep_until(&mut self.sup.replans, end_s);
            keep_until(&mut self.sup.recoveries, end_s);
            keep_until(&mut self.sup.yields, end_s);
        }
        if self.observing {
            self.take_arrivals();
            if let Some(o) = &self.sup.observer {
                o.request_stop();
            }
        }
        while let Some(r) = self.ports.receipt_sub.receive()? {
            self.sup.reported.push(CommandArrival::reported(&r));
        }
        while let Some(o) = self.ports.odom_sub.receive()? {
            self.sup.odometry.push(&o);
        }
        let reached = self.sup.outcome == Outcome::Reached;
        for f in self.sup.faults.iter_mut() {
            f["recovered"] = json!(reached);
            if let Some(o) = f.as_object_mut() {
                o.remove("_waiting_stop");
            }
        }
        Ok(self.sup)
    }
}

/// Who did what in the first collision of `t`, in words.
pub(super) fn collision_words(t: &SimTruth) -> String {
    let blame = CollisionBlame::from_wire(t.collision_blame).unwrap_or(CollisionBlame::None);
    let speed = t.collision_robot_speed.abs();
    let what = match CollisionWith::from_wire(t.collision_with) {
        Some(CollisionWith::MovingObstacle) => {
            let obstacle = format!("a moving obstacle ({:.2} m/s)", t.collision_obstacle_speed);
            return match blame {
                CollisionBlame::Standing => format!("{obstacle} ran into the robot standing"),
                CollisionBlame::MovingAway => {
                    format!("{obstacle} ran into the robot moving away from it at {speed:.2} m/s")
                }
                _ => format!("the robot, moving toward it at {speed:.2} m/s, met {obstacle}"),
            };
        }
        Some(CollisionWith::ParkedObstacle) => "a parked obstacle",
        Some(CollisionWith::Map) => "the map's obstacles",
        _ => return "with something the truth does not name".into(),
    };
    match blame {
        CollisionBlame::MovingToward => format!("the robot drove into {what} at {speed:.2} m/s"),
        CollisionBlame::MovingAway => {
            format!("the robot touched {what} moving away from it at {speed:.2} m/s")
        }
        _ => format!("the robot touched {what} standing"),
    }
}

/// Drops the events (`{at_s, ...}`) of `events` after `end_s`, the run's last tick \[s\].
fn keep_until(events: &mut Vec<Value>, end_s: f64) {
    events.retain(|e| e["at_s"].as_f64().is_none_or(|at| at <= end_s + 1e-9));
}

/// Moves `anchor` (where and when the robot last made progress) to `pose` at `sim_s` when the
/// robot is [`PROGRESS_M`] or more from it.
fn advance_anchor(anchor: &mut (f64, f64, f64), pose: &Pose2D, sim_s: f64) {
    if (pose.x - anchor.0).hypot(pose.y - anchor.1) >= PROGRESS_M {
        *anchor = (pose.x, pose.y, sim_s);
    }
}

/// Whether a robot whose last progress is `anchor` is stuck at `sim_s`: no progress for
/// [`STUCK_AFTER_S`].
fn stuck(anchor: (f64, f64, f64), sim_s: f64) -> bool {
    sim_s - anchor.2 > STUCK_AFTER_S
}

/// Adds the totals of a simulated base's earlier instances to its newest truth.
fn carry_totals(t: &mut SimTruth, earlier: &SimTruth) {
    if earlier.seq == 0 {
        return;
    }
    t.seq += earlier.seq;
    t.sim_time_ns += earlier.sim_time_ns;
    t.driven_m += earlier.driven_m;
    t.turning_rad += earlier.turning_rad;
    t.collisions += earlier.collisions;
    t.rejected_commands += earlier.rejected_commands;
    t.missed_deadlines += earlier.missed_deadlines;
    t.stale_command_ticks += earlier.stale_command_ticks;
    t.min_clearance_m = t.min_clearance_m.min(earlier.min_clearance_m);
    t.min_obstacle_gap_m = t.min_obstacle_gap_m.min(earlier.min_obstacle_gap_m);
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

/// The live progress line: redrawn four times a second on a terminal, every 5 s in a log,
/// never with `--quiet`.
pub(super) struct ProgressLine {
    tty: bool,
    quiet: bool,
    last: Instant,
}

impl ProgressLine {
    pub(super) fn new(quiet: bool) -> Self {
        ProgressLine {
            tty: std::io::stderr().is_terminal() && !quiet,
            quiet,
            last: Instant::now(),
        }
    }

    /// Shows where the run is, when it is time to.
    pub(super) fn show(&mut self, namespace: &str, watch: &Watch) {
        let every = Duration::from_millis(if self.tty { 250 } else { 5000 });
        if self.quiet || self.last.elapsed() < every {
            return;
        }
        self.last = Instant::now();
        let Some((to_goal, v)) = watch.progress() else {
            return;
        };
        let latency = watch.sup.latency().summary_us();
        let line = format!(
            "[{namespace}] t {:6.1} s  to goal {to_goal:5.2} m  v {v:4.2} m/s  loop p50 {:.0} us  p99 {:.0} us",
            watch.sim_now(),
            latency["p50"].as_f64().unwrap_or(0.0),
            latency["p99"].as_f64().unwrap_or(0.0)
        );
        if self.tty {
            eprint!("\r{line}   ");
        } else {
            eprintln!("{line}");
        }
    }

    /// Ends the redrawn line.
    pub(super) fn close(self) {
        if self.tty {
            eprintln!();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_was_said_after_the_run_s_last_tick_is_not_the_run_s() {
        let mut events = vec![
            json!({"at_s": 7.0, "reason": "path blocked"}),
            json!({"at_s": 50.7, "reason": "at the last tick"}),
            json!({"at_s": 52.0, "reason": "after it"}),
        ];
        keep_until(&mut events, 50.7);
        let reasons: Vec<&str> = events
            .iter()
            .map(|e| e["reason"].as_str().unwrap())
            .collect();
        assert_eq!(reasons, ["path blocked", "at the last tick"]);
    }

    #[test]
    fn progress_is_anchored_where_the_robot_got_half_a_metre_from_the_last_anchor() {
        let mut anchor = (0.0, 0.0, 0.0);
        for (i, x) in [0.2, 0.49, 0.5, 0.9, 1.0].iter().enumerate() {
            advance_anchor(&mut anchor, &Pose2D::new(*x, 0.0, 0.0), i as f64);
        }
        // moved at 0.5 (tick 2) and at 1.0 (tick 4), not in between
        assert_eq!(anchor, (1.0, 0.0, 4.0));
        advance_anchor(&mut anchor, &Pose2D::new(1.2, 0.3, 0.0), 5.0);
        assert_eq!(anchor.2, 4.0, "0.36 m is no progress");
    }

    #[test]
    fn a_collision_is_told_with_who_moved() {
        let mut t = SimTruth {
            collisions: 1,
            collision_with: CollisionWith::MovingObstacle as u32,
            collision_blame: CollisionBlame::Standing as u32,
            collision_obstacle_speed: 0.5,
            ..SimTruth::default()
        };
        assert_eq!(
            collision_words(&t),
            "a moving obstacle (0.50 m/s) ran into the robot standing"
        );
        t.collision_blame = CollisionBlame::MovingToward as u32;
        t.collision_robot_speed = 0.3;
        assert!(collision_words(&t).starts_with("the robot, moving toward it at 0.30 m/s"));
        t.collision_with = CollisionWith::Map as u32;
        assert_eq!(
            collision_words(&t),
            "the robot drove into the map's obstacles at 0.30 m/s"
        );
    }
}
