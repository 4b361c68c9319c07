//! The local planner process: on each odometry message, one DWA cycle, answered with a
//! command carrying the odometry's seq and stamp.

use anyhow::Context;
use local_planner::{LocalPlanner, LocalPlannerConfig, PlannerLoop, RobotState, TickOutcome};
use shared_types::cli::RejectionReport;
use shared_types::clock::monotonic_ns;
use shared_types::frames::{FrameHistory, LARGE_CORRECTION_M};
use shared_types::ipc::{Node, SlicePublisher, WaitStrategy, Waiter};
use shared_types::messages::*;
use shared_types::topics::*;
use std::time::{Duration, Instant};

/// Without odometry, how often the loop still looks at map and plan.
const IDLE_WAKE: Duration = Duration::from_millis(200);

/// How often a persisting `blocked` is announced again (the global planner replans on it)
/// \[s of the base's clock\]. Not wall time: in lockstep the simulation runs far faster than
/// the wall clock, and a wall-clock repeat left a robot blocked for minutes of simulated time
/// (the launcher then reported it stuck) when the first replan did not free it.
const BLOCKED_REPEAT_S: f64 = 2.0;

/// Whether a `blocked` decision at `now_s` (the base's clock) is announced: on entering the
/// state, and again every [`BLOCKED_REPEAT_S`] while it persists.
fn blocked_report_due(last_state: PlannerState, last_report_s: Option<f64>, now_s: f64) -> bool {
    last_state != PlannerState::Blocked
        || last_report_s.is_none_or(|t| now_s - t >= BLOCKED_REPEAT_S)
}

/// While anything is tracked, the `obstacles` topic goes out at least this often
/// \[s of the base's clock\], besides whenever the number of tracked obstacles changes: the
/// global planner sleeps on it and updates its obstacle layer when it comes.
const OBSTACLES_PERIOD_S: f64 = 0.5;

/// Whether the tracked obstacles are due to be published: their count changed since the last
/// time, or they have not gone out for [`OBSTACLES_PERIOD_S`] while any are tracked.
fn obstacles_due(last: Option<(usize, f64)>, count: usize, now_s: f64) -> bool {
    match last {
        None => count > 0,
        Some((n, t)) => n != count || (count > 0 && now_s - t >= OBSTACLES_PERIOD_S),
    }
}

/// Publishes the tracked obstacles of the scan `scan_seq` taken at `sim_time_ns`.
fn publish_obstacles(
    publisher: &SlicePublisher<ObstaclesTopic>,
    planner: &LocalPlanner,
    scan_seq: u64,
    sim_time_ns: u64,
) -> anyhow::Result<()> {
    let tracks = planner.tracks();
    publisher.send_with(tracks.len(), |h, out| {
        *h = ObstaclesHeader {
            scan_seq,
            stamp_ns: monotonic_ns(),
            sim_time_ns,
            count: tracks.len() as u32,
            _reserved: 0,
        };
        for (o, t) in out.iter_mut().zip(tracks) {
            o.write(TrackedObstacle {
                x: t.centroid.0,
                y: t.centroid.1,
                v_x: t.velocity.0,
                v_y: t.velocity.1,
                radius: t.radius,
                tracked_s: t.tracked_s(),
            });
        }
    })?;
    Ok(())
}

/// Publishes the rollouts of the cycle for `odom_seq`, for a viewer.
fn publish_rollouts(
    publisher: &SlicePublisher<TrajectoriesTopic>,
    planner: &LocalPlanner,
    odom_seq: u64,
) -> anyhow::Result<()> {
    let Some(r) = planner.rollouts() else {
        return Ok(());
    };
    let c = planner.config();
    publisher.send_with(r.rollouts.len(), |h, out| {
        *h = TrajectoriesHeader {
            odom_seq,
            stamp_ns: monotonic_ns(),
            pose: r.robot.pose(),
            predict_time: c.predict_time,
            sim_step: c.sim_step,
            count: r.rollouts.len() as u32,
            chosen: r.chosen.map_or(u32::MAX, |i| i as u32),
        };
        for (o, v) in out.iter_mut().zip(&r.rollouts) {
            o.write(Rollout {
                v: v.v,
                w: v.w,
                score: v.score.unwrap_or(0.0),
                admissible: v.score.is_some() as u32,
                _reserved: 0,
            });
        }
    })?;
    Ok(())
}

/// Runs until SIGINT/SIGTERM. With `lockstep`, each tick's command is its last word: what the
/// tick announces goes out first (the global planner takes a tick in when its command is out).
pub fn run(
    namespace: &str,
    wait: WaitStrategy,
    lockstep: bool,
    config: LocalPlannerConfig,
) -> anyhow::Result<()> {
    let mut planner_loop = PlannerLoop::new(config)?;
    if lockstep {
        planner_loop.lockstep();
    }
    let node = Node::new(namespace, "local-planner").context("starting local-planner")?;
    let map_sub = node.slice_subscriber::<MapTopic>()?;
    let plan_sub = node.slice_subscriber::<PlanTopic>()?;
    let scan_sub = node.slice_subscriber::<ScanTopic>()?;
    let odom_sub = node.subscriber::<OdomTopic>()?;
    // the newest map -> odom, taken at each tick
    let localization_sub = node.subscriber_keeping::<LocalizationTopic>(FrameHistory::KEPT)?;
    localization_sub.never_notify();
    // live parameter changes, taken between ticks
    let parameter_sub = node.subscriber::<ParameterTopic>()?;
    parameter_sub.never_notify();
    // map, plan and scan are taken as they are when the odometry comes, never waited for: their
    // publishers need not notify (the scan's notification would be a syscall in the base's tick)
    map_sub.never_notify();
    plan_sub.never_notify();
    scan_sub.never_notify();
    let cmd_pub = node.publisher::<CmdVelTopic>()?;
    let status_pub = node.publisher::<StatusTopic>()?;
    let obstacles_pub = node.slice_publisher::<ObstaclesTopic>(64)?;
    let trajectories_pub = node.slice_publisher::<TrajectoriesTopic>(256)?;
    let mut rejections = RejectionReport::new(ProcessKind::LocalPlanner);
    // what each subscription refused since the last look
    let mut report_rejections = || {
        rejections.check("map", &map_sub, &status_pub);
        rejections.check("plan", &plan_sub, &status_pub);
        rejections.check("scan", &scan_sub, &status_pub);
        rejections.check("odom", &odom_sub, &status_pub);
        rejections.check("localization", &localization_sub, &status_pub);
        rejections.check("parameter", &parameter_sub, &status_pub);
    };
    status_pub.send(Status::new(
        ProcessKind::LocalPlanner,
        StatusEvent::Ready,
        "waiting for map, plan and odom",
    ))?;
    tracing::info!("ready on zeronav/{namespace}");

    let mut last_state = PlannerState::Idle;
    let mut last_blocked_report_s: Option<f64> = None;
    let mut waiter = Waiter::new(wait);
    let mut scan_seq = None;
    let mut obstacles_sent: Option<(usize, f64)> = None;
    // the estimates received, and the one applied (seq, stamp)
    let mut estimates = FrameHistory::new();
    let mut applied: Option<(u64, u64)> = None;
    while !Node::termination_requested() {
        // The loop is paced by odometry; map, plan and scan are taken as they are when it
        // arrives (the base publishes the scan just before the odometry of the same tick).
        // the command's send path is warmed while polling for the odometry it answers
        let odom_sample =
            odom_sub.wait_preparing(&mut waiter, None, Instant::now() + IDLE_WAKE, || {
                let _ = cmd_pub.prepare();
            })?;
        let received = monotonic_ns();
        if let Some(m) = map_sub.latest()? {
            let h = m.user_header();
            if planner_loop.take_map(h, m.payload()) {
                tracing::info!("map {:016x}: distance field ready", h.map_id);
            }
        }
        if let Some(p) = plan_sub.latest()? {
            let h = p.user_header();
            if !planner_loop.take_plan(h, p.payload()) {
                tracing::debug!("plan {} again: already followed", h.seq);
            } else {
                if h.status == PlanStatus::Valid as u32 {
                    tracing::info!("plan {}: {} points, {:.2} m", h.seq, h.count, h.length_m);
                } else {
                    tracing::warn!(
                        "plan {} has no path ({}): standing still",
                        h.seq,
                        PlanStatus::from_wire(h.status).map_or("?", |s| s.name())
                    );
                }
                last_state = PlannerState::Idle;
            }
        }
        let scan = scan_sub.latest()?;
        let Some(odom) = odom_sample else {
            // no tick: the scan is kept for when the odometry comes
            if let Some(s) = &scan {
                planner_loop.take_scan_between_ticks(s.user_header(), s.payload());
                scan_seq = Some(s.user_header().seq);
            }
            report_rejections();
            continue;
        };
        let o = *odom;
        drop(odom);
        while let Some(e) = localization_sub.receive()? {
            estimates.push(&e);
        }
        let due = estimates
            .before(o.seq)
            .filter(|e| applied != Some((e.seq, e.stamp_ns)))
            .copied();
        if let Some(e) = due {
            applied = Some((e.seq, e.stamp_ns));
            let c = planner_loop.take_localization(&e, o.pose);
            if c.jump_m > LARGE_CORRECTION_M {
                tracing::warn!(
                    "localization {}: the robot's pose on the map moved {:.2} m",
                    e.seq,
                    c.jump_m
                );
            }
            if c.was != Some(c.now) {
                tracing::info!("localization {}", c.now.name());
            }
        }
        if let Some(s) = &scan {
            scan_seq = Some(s.user_header().seq);
        }
        let TickOutcome {
            decision,
            recovery,
            yielding,
            twist,
            state,
        } = planner_loop.tick(
            &o,
            received,
            scan.as_ref().map(|s| (s.user_header(), s.payload())),
        );
        drop(scan);
        let command = CmdVel {
            twist,
            odom_seq: o.seq,
            odom_stamp_ns: o.stamp_ns,
            receive_stamp_ns: received,
            send_stamp_ns: 0,
            weights: decision.weights,
            state: state as u32,
            sub_target: decision.sub_target as u32,
            plan_seq: planner_loop.plan_seq(),
        };
        let send = |mut c: CmdVel| {
            c.send_stamp_ns = monotonic_ns();
            cmd_pub.send(c)
        };
        if !lockstep {
            send(command)?;
        }
        // off the loop's critical path: after the command (in lockstep, before it)
        report_rejections();
        if decision.samples > 0 && trajectories_pub.has_subscribers() {
            publish_rollouts(&trajectories_pub, &planner_loop.planner, o.seq)?;
        }
        // applied for the next tick
        while let Some(p) = parameter_sub.receive()? {
            let (name, value) = (p.name().unwrap_or_default().to_string(), p.value);
            drop(p);
            let mut st = match planner_loop.set_parameter(&name, value) {
                Ok(()) => {
                    tracing::info!("parameter {name} = {value}: applied");
                    let mut st = Status::new(
                        ProcessKind::LocalPlanner,
                        StatusEvent::Parameter,
                        &format!("{name} = {value}"),
                    );
                    st.value = value;
                    st
                }
                Err(why) => {
                    tracing::warn!("parameter {name} = {value} refused: {why}");
                    let mut st = Status::new(
                        ProcessKind::LocalPlanner,
                        StatusEvent::Parameter,
                        &format!("{name} = {value} refused: {why}"),
                    );
                    st.code = 1;
                    st
                }
            };
            st.value = value;
            status_pub.send(st)?;
        }
        let last_sim_s = planner_loop.last_sim_s();
        // the robot on the map, for what is announced
        let o = planner_loop.map_frame().odometry(&o);
        let planner = &planner_loop.planner;
        let robot = RobotState {
            x: o.pose.x,
            y: o.pose.y,
            yaw: o.pose.yaw,
            v: o.twist.v_x,
            vy: o.twist.v_y,
            w: o.twist.w,
        };
        let tracked = planner.tracks().len();
        if let Some(seq) = scan_seq.filter(|_| obstacles_due(obstacles_sent, tracked, last_sim_s)) {
            publish_obstacles(&obstacles_pub, planner, seq, o.sim_time_ns)?;
            obstacles_sent = Some((tracked, last_sim_s));
        }
        // announce state changes the rest of the stack acts on
        if let Some(kind) = recovery.started {
            let what = planner.what_blocks(robot);
            tracing::warn!(
                "blocked at ({:.2}, {:.2}) by {what}: recovery {}",
                o.pose.x,
                o.pose.y,
                kind.name()
            );
            let mut st = Status::new(ProcessKind::LocalPlanner, StatusEvent::Recovery, &what)
                .at(o.sim_time_ns);
            st.code = kind as u32;
            st.value = planner.config().recovery.clear_radius_m;
            status_pub.send(st)?;
        }
        if let Some(y) = yielding.started {
            let what = format!(
                "an obstacle at ({:.2}, {:.2}) coming at {:.2} m/s: {} to ({:.2}, {:.2})",
                y.obstacle.0,
                y.obstacle.1,
                y.obstacle_speed,
                if y.reverse { "backing up" } else { "going" },
                y.refuge.0,
                y.refuge.1
            );
            tracing::warn!("yielding at ({:.2}, {:.2}) to {what}", o.pose.x, o.pose.y);
            let mut st = Status::new(ProcessKind::LocalPlanner, StatusEvent::Yielding, &what)
                .at(o.sim_time_ns);
            st.value = y.obstacle_speed;
            status_pub.send(st)?;
        }
        if let Some(reason) = &recovery.gave_up {
            tracing::error!("gave up: {reason}");
            status_pub.send(
                Status::new(ProcessKind::LocalPlanner, StatusEvent::GaveUp, reason)
                    .at(o.sim_time_ns),
            )?;
        }
        match state {
            PlannerState::Stale if last_state != PlannerState::Stale => {
                let odom_age = received.saturating_sub(o.stamp_ns) as f64 * 1e-9;
                match planner_loop.scan_stamp_ns() {
                    None => tracing::warn!("stale: no scan yet; standing still"),
                    Some(s) => tracing::warn!(
                        "stale: odometry {odom_age:.3} s old when received, scan {:.3} s older \
                         than it; standing still",
                        o.stamp_ns.saturating_sub(s) as f64 * 1e-9
                    ),
                }
            }
            PlannerState::Tracking if last_state == PlannerState::Yielding => {
                tracing::info!("the way is clear again: driving on");
            }
            PlannerState::Lost if last_state != PlannerState::Lost => {
                tracing::warn!("localization lost: turning in place to relocalize");
            }
            PlannerState::GoalReached if last_state != PlannerState::GoalReached => {
                tracing::info!(
                    "goal reached (plan for goal {:?})",
                    planner_loop.plan_goal_seq()
                );
                status_pub.send(
                    Status::new(ProcessKind::LocalPlanner, StatusEvent::GoalReached, "")
                        .at(o.sim_time_ns),
                )?;
            }
            PlannerState::Blocked
                if blocked_report_due(last_state, last_blocked_report_s, last_sim_s) =>
            {
                tracing::warn!(
                    "blocked at ({:.2}, {:.2}): asking for a new plan",
                    o.pose.x,
                    o.pose.y
                );
                status_pub.send(
                    Status::new(
                        ProcessKind::LocalPlanner,
                        StatusEvent::Blocked,
                        "no admissible velocity or no progress",
                    )
                    .at(o.sim_time_ns),
                )?;
                last_blocked_report_s = Some(last_sim_s);
            }
            _ => {}
        }
        last_state = state;
        if lockstep {
            send(command)?;
        }
    }
    let _ = status_pub.send(Status::new(
        ProcessKind::LocalPlanner,
        StatusEvent::Stopping,
        "signal",
    ));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obstacles_go_out_when_their_number_changes_and_every_period_while_any_are_tracked() {
        assert!(!obstacles_due(None, 0, 0.0), "nothing seen, nothing to say");
        assert!(obstacles_due(None, 1, 0.0));
        assert!(!obstacles_due(Some((1, 1.0)), 1, 1.2));
        assert!(obstacles_due(Some((1, 1.0)), 1, 1.0 + OBSTACLES_PERIOD_S));
        assert!(obstacles_due(Some((1, 1.0)), 2, 1.1));
        // the last one gone is said once, then nothing while nothing is tracked
        assert!(obstacles_due(Some((1, 1.0)), 0, 1.1));
        assert!(!obstacles_due(Some((0, 1.1)), 0, 9.0));
    }

    #[test]
    fn a_persisting_block_is_announced_again_by_the_base_s_clock() {
        // entering the state is announced at once
        assert!(blocked_report_due(PlannerState::Tracking, Some(10.0), 10.1));
        // while it persists, again after BLOCKED_REPEAT_S of simulated time, however little
        // wall time passed (lockstep runs thousands of ticks per wall second)
        assert!(!blocked_report_due(PlannerState::Blocked, Some(10.0), 11.9));
        assert!(blocked_report_due(PlannerState::Blocked, Some(10.0), 12.0));
        assert!(blocked_report_due(PlannerState::Blocked, None, 0.0));
    }
}
