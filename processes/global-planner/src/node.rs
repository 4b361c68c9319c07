//! The global planner process: map, goal and odom in; plan and status out.

use anyhow::Context;
use global_planner::{GlobalPlannerConfig, PlanError, Planner, Point};
use map_server::OccupancyGrid;
use shared_types::cli::RejectionReport;
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{wait_any, Fd, Node, Publisher, SlicePublisher};
use shared_types::messages::*;
use shared_types::topics::*;
use std::time::{Duration, Instant};

/// How far the planner looks for a free cell when the robot's own cell is blocked (e.g. it
/// stands within the inflation radius of a wall) \[m\].
const START_SEARCH_RADIUS_M: f64 = 1.0;
/// Replans asked for by a blocked local planner are at most this frequent, in the robot's time
/// (the odometry's): a lockstep run is faster than the wall clock.
const REPLAN_MIN_PERIOD_NS: u64 = 1_000_000_000;
/// The longest the process sleeps without checking for a termination request.
const POLL: Duration = Duration::from_millis(500);
/// How often it looks at the odometry while a plan waits for the robot's first pose or a
/// replan for its turn (the odometry does not wake it: see `run`).
const POSE_POLL: Duration = Duration::from_millis(20);

struct State {
    planner: Option<(u64, Planner)>,
    goal: Option<Goal>,
    pose: Option<Pose2D>,
    /// The robot's time of the latest odometry \[ns\].
    robot_time_ns: u64,
    pending: bool,
    /// The local planner reported `blocked` (its reason): replan once that is due.
    blocked: Option<String>,
    plan_seq: u64,
    /// The robot's time of the last plan \[ns\].
    last_replan: Option<u64>,
}

/// Runs until SIGINT/SIGTERM.
pub fn run(namespace: &str, config: GlobalPlannerConfig) -> anyhow::Result<()> {
    config.validate()?;
    let node = Node::new(namespace, "global-planner").context("starting global-planner")?;
    let map_sub = node.slice_subscriber::<MapTopic>()?;
    let goal_sub = node.subscriber::<GoalTopic>()?;
    let odom_sub = node.subscriber::<OdomTopic>()?;
    // The pose is sampled when a plan is made; being woken by every odometry message (200 Hz
    // in the latency benchmark) cost the control loop a notification and a context switch.
    odom_sub.never_notify();
    let status_sub = node.subscriber::<StatusTopic>()?;
    let plan_pub = node.slice_publisher::<PlanTopic>(1024)?;
    let status_pub = node.publisher::<StatusTopic>()?;
    let joins = Fd(plan_pub.joins_fd().expect("plan is a history topic"));
    let mut rejections = RejectionReport::new(ProcessKind::GlobalPlanner);
    status_pub.send(Status::new(
        ProcessKind::GlobalPlanner,
        StatusEvent::Ready,
        "waiting for map and goal",
    ))?;
    tracing::info!("ready on zeronav/{namespace}");
    let mut s = State {
        planner: None,
        goal: None,
        pose: None,
        robot_time_ns: 0,
        pending: false,
        blocked: None,
        plan_seq: 0,
        last_replan: None,
    };
    while !Node::termination_requested() {
        let timeout = if (s.pending && s.pose.is_none()) || s.blocked.is_some() {
            POSE_POLL
        } else {
            POLL
        };
        wait_any(&[&map_sub, &goal_sub, &status_sub, &joins], timeout)?;
        plan_pub.serve_late_joiners()?;
        if let Some(map) = map_sub.latest()? {
            let h = map.user_header();
            let same = s.planner.as_ref().is_some_and(|(id, _)| *id == h.map_id);
            if same {
                tracing::info!(
                    "map {:016x} received again (seq {}): keeping the planner",
                    h.map_id,
                    h.seq
                );
            } else {
                let grid = OccupancyGrid::from_wire(h, map.payload());
                let planner = Planner::new(&grid, config.clone())?;
                tracing::info!("map {:016x}: {} x {} cells", h.map_id, h.width, h.height);
                s.planner = Some((h.map_id, planner));
                s.pending = s.goal.is_some();
            }
        }
        if let Some(goal) = goal_sub.latest()? {
            s.goal = Some(*goal);
            s.pending = true;
            tracing::info!(
                "goal ({:.2}, {:.2}) seq {}",
                goal.pose.x,
                goal.pose.y,
                goal.seq
            );
        }
        if let Some(odom) = odom_sub.latest()? {
            s.pose = Some(odom.pose);
            s.robot_time_ns = odom.sim_time_ns;
        }
        while let Some(st) = status_sub.receive()? {
            if st.process == ProcessKind::LocalPlanner as u32
                && st.event == StatusEvent::Blocked as u32
                && s.goal.is_some()
            {
                s.blocked = Some(st.text());
            }
        }
        // a replan asked for too soon after the last plan waits for its turn (the loop wakes
        // at least every POLL), it is not dropped
        // (a restarted base starts its time again: that is due too)
        let due = s
            .last_replan
            .is_none_or(|t| s.robot_time_ns < t || s.robot_time_ns - t >= REPLAN_MIN_PERIOD_NS);
        if due {
            if let Some(why) = s.blocked.take() {
                tracing::info!("local planner blocked: replanning from the current pose");
                status_pub.send(Status::new(
                    ProcessKind::GlobalPlanner,
                    StatusEvent::Replanning,
                    &why,
                ))?;
                s.pending = true;
            }
        }
        rejections.check("map", &map_sub, &status_pub);
        rejections.check("goal", &goal_sub, &status_pub);
        rejections.check("odom", &odom_sub, &status_pub);
        if s.pending && s.planner.is_some() && s.pose.is_some() {
            s.pending = false;
            s.last_replan = Some(s.robot_time_ns);
            plan_and_publish(&mut s, &plan_pub, &status_pub, &mut rejections)?;
        }
    }
    let _ = status_pub.send(Status::new(
        ProcessKind::GlobalPlanner,
        StatusEvent::Stopping,
        "signal",
    ));
    Ok(())
}

fn plan_and_publish(
    s: &mut State,
    plan_pub: &SlicePublisher<PlanTopic>,
    status_pub: &Publisher<StatusTopic>,
    rejections: &mut RejectionReport,
) -> anyhow::Result<()> {
    let (Some((_, planner)), Some(goal), Some(pose)) = (s.planner.as_mut(), s.goal, s.pose) else {
        return Ok(());
    };
    let target = Point::new(goal.pose.x, goal.pose.y);
    let mut start = Point::new(pose.x, pose.y);
    if !planner.is_free(start.x, start.y) {
        if let Some(free) = planner.nearest_free(start, START_SEARCH_RADIUS_M) {
            start = free;
        }
    }
    let t = Instant::now();
    let result = planner.plan(start, target);
    s.plan_seq += 1;
    let mut header = PlanHeader {
        seq: s.plan_seq,
        goal_seq: goal.seq,
        ..PlanHeader::default()
    };
    match result {
        Ok(plan) => {
            let (m, raw) = (plan.metrics(), plan.raw_metrics());
            header.status = PlanStatus::Valid as u32;
            header.length_m = m.length_m;
            header.raw_length_m = raw.length_m;
            header.count = plan.path.len() as u32;
            header.raw_count = plan.raw.len() as u32;
            let n = plan.path.len();
            let poses: Vec<Pose2D> = (0..n)
                .map(|i| {
                    let p = plan.path[i];
                    let yaw = if i + 1 < n {
                        (plan.path[i + 1].y - p.y).atan2(plan.path[i + 1].x - p.x)
                    } else if goal.use_yaw == 1 {
                        goal.pose.yaw
                    } else if n >= 2 {
                        (p.y - plan.path[n - 2].y).atan2(p.x - plan.path[n - 2].x)
                    } else {
                        pose.yaw
                    };
                    Pose2D::new(p.x, p.y, yaw)
                })
                .collect();
            header.stamp_ns = monotonic_ns();
            plan_pub.send_slice(header, &poses)?;
            tracing::info!(
                "plan {}: {} points, {:.2} m ({} raw points, {:.2} m), {} expansions, {} us",
                s.plan_seq,
                n,
                m.length_m,
                plan.raw.len(),
                raw.length_m,
                plan.expansions,
                t.elapsed().as_micros()
            );
            let mut st = Status::new(ProcessKind::GlobalPlanner, StatusEvent::Planned, "");
            st.value = m.length_m;
            status_pub.send(st)?;
        }
        Err(e) => {
            header.status = match e {
                PlanError::GoalOutsideMap { .. } | PlanError::GoalOccupied { .. } => {
                    PlanStatus::InvalidGoal
                }
                PlanError::StartOutsideMap { .. } | PlanError::StartOccupied { .. } => {
                    PlanStatus::InvalidStart
                }
                _ => PlanStatus::NoPath,
            } as u32;
            if header.status == PlanStatus::InvalidGoal as u32 {
                rejections.note("goal", 1, &e.to_string(), status_pub);
            }
            header.stamp_ns = monotonic_ns();
            plan_pub.send_slice(header, &[])?;
            tracing::warn!("no plan: {e}");
            status_pub.send(Status::new(
                ProcessKind::GlobalPlanner,
                StatusEvent::NoPath,
                &e.to_string(),
            ))?;
        }
    }
    Ok(())
}
