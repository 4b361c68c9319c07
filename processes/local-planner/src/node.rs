//! The local planner process: on each odometry message, one DWA cycle, answered with a
//! command carrying the odometry's seq and stamp.

use anyhow::Context;
use local_planner::{LocalPlanner, LocalPlannerConfig, RobotState};
use map_server::OccupancyGrid;
use shared_types::cli::RejectionReport;
use shared_types::clock::monotonic_ns;
use shared_types::geometry::ScanGeometry;
use shared_types::ipc::{Node, WaitStrategy, Waiter};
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

/// Runs until SIGINT/SIGTERM.
pub fn run(namespace: &str, wait: WaitStrategy, config: LocalPlannerConfig) -> anyhow::Result<()> {
    let stale_ns = (config.stale_timeout * 1e9) as u64;
    let mut planner = LocalPlanner::new(config)?;
    let node = Node::new(namespace, "local-planner").context("starting local-planner")?;
    let map_sub = node.slice_subscriber::<MapTopic>()?;
    let plan_sub = node.slice_subscriber::<PlanTopic>()?;
    let scan_sub = node.slice_subscriber::<ScanTopic>()?;
    let odom_sub = node.subscriber::<OdomTopic>()?;
    // map, plan and scan are taken as they are when the odometry comes, never waited for: their
    // publishers need not notify (the scan's notification would be a syscall in the base's tick)
    map_sub.never_notify();
    plan_sub.never_notify();
    scan_sub.never_notify();
    let cmd_pub = node.publisher::<CmdVelTopic>()?;
    let status_pub = node.publisher::<StatusTopic>()?;
    let mut rejections = RejectionReport::new(ProcessKind::LocalPlanner);
    status_pub.send(Status::new(
        ProcessKind::LocalPlanner,
        StatusEvent::Ready,
        "waiting for map, plan and odom",
    ))?;
    tracing::info!("ready on zeronav/{namespace}");

    let mut map_id = None;
    let mut scan_stamp: Option<u64> = None;
    let mut last_state = PlannerState::Idle;
    let mut last_blocked_report_s: Option<f64> = None;
    let mut plan_goal_seq = None;
    let mut waiter = Waiter::new(wait);
    let mut last_sim_s = 0.0;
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
            if map_id != Some(h.map_id) {
                planner.set_map(&OccupancyGrid::from_wire(h, m.payload()));
                map_id = Some(h.map_id);
                tracing::info!("map {:016x}: distance field ready", h.map_id);
            }
        }
        if let Some(p) = plan_sub.latest()? {
            let h = p.user_header();
            if h.status == PlanStatus::Valid as u32 {
                let points: Vec<(f64, f64)> = p.payload().iter().map(|q| (q.x, q.y)).collect();
                planner.set_path(&points);
                tracing::info!(
                    "plan {}: {} points, {:.2} m",
                    h.seq,
                    points.len(),
                    h.length_m
                );
            } else {
                planner.set_path(&[]);
                tracing::warn!(
                    "plan {} has no path ({}): standing still",
                    h.seq,
                    PlanStatus::from_wire(h.status).map_or("?", |s| s.name())
                );
            }
            plan_goal_seq = Some(h.goal_seq);
            last_state = PlannerState::Idle;
        }
        if let Some(s) = scan_sub.latest()? {
            let h = *s.user_header();
            planner.set_scan(
                &ScanGeometry::from_header(&h),
                s.payload(),
                // the scan of a tick is taken with its odometry: the base's clock, which the
                // obstacle velocity estimate needs (the wall clock runs faster when time-scaled)
                odom_sample
                    .as_ref()
                    .map_or(last_sim_s, |o| o.sim_time_ns as f64 * 1e-9),
            );
            scan_stamp = Some(h.stamp_ns);
        }
        rejections.check("map", &map_sub, &status_pub);
        rejections.check("plan", &plan_sub, &status_pub);
        rejections.check("scan", &scan_sub, &status_pub);
        rejections.check("odom", &odom_sub, &status_pub);
        let Some(odom) = odom_sample else {
            continue;
        };
        let o = *odom;
        drop(odom);
        last_sim_s = o.sim_time_ns as f64 * 1e-9;
        let stale = received.saturating_sub(o.stamp_ns) > stale_ns
            || scan_stamp.is_none_or(|s| o.stamp_ns.saturating_sub(s) > stale_ns);
        let robot = RobotState {
            x: o.pose.x,
            y: o.pose.y,
            yaw: o.pose.yaw,
            v: o.twist.v_x,
            vy: o.twist.v_y,
            w: o.twist.w,
        };
        let decision = planner.step(robot, o.sim_time_ns as f64 * 1e-9);
        let (twist, state) = if stale {
            (Twist2D::ZERO, PlannerState::Stale)
        } else {
            (decision.twist, decision.state)
        };
        cmd_pub.send(CmdVel {
            twist,
            odom_seq: o.seq,
            odom_stamp_ns: o.stamp_ns,
            receive_stamp_ns: received,
            send_stamp_ns: monotonic_ns(),
            weights: decision.weights,
            state: state as u32,
            sub_target: decision.sub_target as u32,
        })?;
        // announce state changes the rest of the stack acts on
        match state {
            PlannerState::GoalReached if last_state != PlannerState::GoalReached => {
                tracing::info!("goal reached (plan for goal {:?})", plan_goal_seq);
                status_pub.send(Status::new(
                    ProcessKind::LocalPlanner,
                    StatusEvent::GoalReached,
                    "",
                ))?;
            }
            PlannerState::Blocked
                if blocked_report_due(last_state, last_blocked_report_s, last_sim_s) =>
            {
                tracing::warn!(
                    "blocked at ({:.2}, {:.2}): asking for a new plan",
                    o.pose.x,
                    o.pose.y
                );
                status_pub.send(Status::new(
                    ProcessKind::LocalPlanner,
                    StatusEvent::Blocked,
                    "no admissible velocity or no progress",
                ))?;
                last_blocked_report_s = Some(last_sim_s);
            }
            _ => {}
        }
        last_state = state;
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
