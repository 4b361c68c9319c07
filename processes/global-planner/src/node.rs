//! The global planner process: map, goal, odometry, scan and tracked obstacles in; plan and
//! status out.
//!
//! It plans on every new goal and map, and replans from the robot's pose when the local
//! planner reports `blocked`, when a recovery asks it to clear its obstacle layer, when what
//! the laser sees (the layer) blocks the current path, and when cells the layer had marked
//! clear and a way at least `shorter_by` shorter opens.
//!
//! Under the lockstep clock it takes the inputs in tick by tick instead: when the local
//! planner's command for a tick is out (everything the local planner announces for a tick goes
//! out before its command), it takes that tick's odometry, events and tracked obstacles,
//! decides and plans, and answers on `planned_tick`; the base publishes its next tick only
//! after that answer, so a plan lands at the tick the run's inputs decide, whatever the
//! machine's load.

use anyhow::Context;
use global_planner::obstacle_layer::LayerChange;
use global_planner::{
    Exclusion, GlobalPlannerConfig, ObstacleLayer, Plan, PlanError, Planner, Point,
};
use shared_types::cli::RejectionReport;
use shared_types::clock::monotonic_ns;
use shared_types::frames::FrameHistory;
use shared_types::geometry::ScanGeometry;
use shared_types::grid::OccupancyGrid;
use shared_types::ipc::{
    wait_any, Fd, Node, Publisher, SlicePublisher, SliceSubscriber, Subscriber, Wakeable,
};
use shared_types::messages::*;
use shared_types::topics::*;
use std::collections::VecDeque;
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

/// Why a plan is made.
#[derive(Debug, Clone, PartialEq)]
enum Reason {
    /// A new goal, or a new map.
    Goal,
    /// The local planner is blocked (its words).
    Blocked(String),
    /// A recovery asked to forget the layer within this radius around the robot \[m\].
    Recovery(f64),
    /// A marked cell lies on the current path.
    PathBlocked((f64, f64)),
    /// Marked cells cleared: maybe a shorter way.
    Cleared,
}

impl Reason {
    /// What the `replanning` status says.
    fn text(&self) -> String {
        match self {
            Reason::Goal => "new goal or map".into(),
            Reason::Blocked(why) => format!("local planner blocked: {why}"),
            Reason::Recovery(r) => format!("recovery: obstacles within {r:.1} m forgotten"),
            Reason::PathBlocked((x, y)) => {
                format!("path blocked by an obstacle at ({x:.2}, {y:.2})")
            }
            Reason::Cleared => "obstacles cleared: a shorter way is free".into(),
        }
    }

    /// How urgent a plan for this reason is: a pending one is replaced only by a more urgent
    /// one (a blocked robot's request must not give way to a maybe-shorter way, which may be
    /// dropped when it is not shorter).
    fn urgency(&self) -> u8 {
        match self {
            Reason::Goal => 4,
            Reason::Recovery(_) => 3,
            Reason::Blocked(_) => 2,
            Reason::PathBlocked(_) => 1,
            Reason::Cleared => 0,
        }
    }

    /// True when the replan waits for the rate limit.
    fn rate_limited(&self) -> bool {
        matches!(
            self,
            Reason::Blocked(_) | Reason::PathBlocked(_) | Reason::Cleared
        )
    }
}

/// What the current plan knows of the obstacle layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Basis {
    /// Nothing was marked: the static map alone.
    Map,
    /// Around the marked cells.
    AroundMarks,
    /// Through them: they left no way around, so the path is the map's, and the local planner
    /// and its recoveries meet what blocks it.
    ThroughMarks,
}

/// One map and what is planned on it.
struct MapState {
    id: u64,
    /// On the static map alone.
    planner: Planner,
    /// What the laser sees that the map does not have (`None` when the layer is off).
    layer: Option<ObstacleLayer>,
    /// The planner on the map with the layer's marked cells, made from `planner` when a plan
    /// needs it after they changed.
    overlay: Option<Planner>,
}

struct State {
    config: GlobalPlannerConfig,
    map: Option<MapState>,
    goal: Option<Goal>,
    pose: Option<Pose2D>,
    /// The robot's time of the latest odometry \[ns\].
    robot_time_ns: u64,
    /// The map frame from the odometry's, by the recent localizations (a scan is put on the
    /// map by the estimate of its own tick).
    frames: FrameHistory,
    /// The newest odometry's estimate is lost.
    lost: bool,
    /// A plan to make, and why.
    pending: Option<Reason>,
    plan_seq: u64,
    /// The robot's time of the last plan \[ns\].
    last_plan_ns: Option<u64>,
    /// The path last published, and what it knew of the layer.
    path: Vec<Point>,
    basis: Basis,
}

impl State {
    /// Nothing received, nothing planned.
    fn new(config: GlobalPlannerConfig) -> Self {
        State {
            config,
            map: None,
            goal: None,
            pose: None,
            robot_time_ns: 0,
            frames: FrameHistory::new(),
            lost: false,
            pending: None,
            plan_seq: 0,
            last_plan_ns: None,
            path: Vec::new(),
            basis: Basis::Map,
        }
    }

    /// True when a rate-limited replan may happen now (a restarted base starts its time
    /// again: that is due too).
    fn replan_due(&self, period_ns: u64) -> bool {
        self.last_plan_ns
            .is_none_or(|t| self.robot_time_ns < t || self.robot_time_ns - t >= period_ns)
    }

    /// Asks for a plan for `reason`, unless a more urgent one is pending.
    fn ask(&mut self, reason: Reason) {
        if self
            .pending
            .as_ref()
            .is_none_or(|p| reason.urgency() >= p.urgency())
        {
            self.pending = Some(reason);
        }
    }
}

/// The ports of the process.
struct Ports {
    map: SliceSubscriber<MapTopic>,
    goal: Subscriber<GoalTopic>,
    odom: Subscriber<OdomTopic>,
    status: Subscriber<StatusTopic>,
    scan: SliceSubscriber<ScanTopic>,
    localization: Subscriber<LocalizationTopic>,
    obstacles: SliceSubscriber<ObstaclesTopic>,
    plan_pub: SlicePublisher<PlanTopic>,
    raw_plan_pub: SlicePublisher<RawPlanTopic>,
    status_pub: Publisher<StatusTopic>,
}

/// Lockstep only: answering every tick.
struct Ticks {
    /// The local planner's commands: one marks the end of what it announced for its tick.
    cmd: Subscriber<CmdVelTopic>,
    planned_pub: Publisher<PlannedTickTopic>,
}

/// Lockstep only: where the taking in of ticks stands.
#[derive(Debug, Default)]
struct TickBook {
    /// Estimates of ticks not taken in yet: a tick applies those of earlier ticks only (as the
    /// local planner does), whichever of the localizer and this process is quicker.
    early: VecDeque<PoseEstimate>,
    /// The last tick taken in.
    taken: Option<u64>,
}

/// How the process runs.
#[derive(Debug, Clone, Copy, Default)]
pub struct Options {
    /// Take the inputs in tick by tick and answer each on `planned_tick` (the lockstep clock).
    pub lockstep: bool,
}

/// Runs until SIGINT/SIGTERM.
pub fn run(namespace: &str, config: GlobalPlannerConfig, opts: Options) -> anyhow::Result<()> {
    config.validate()?;
    let node = Node::new(namespace, "global-planner").context("starting global-planner")?;
    let ports = Ports {
        map: node.slice_subscriber::<MapTopic>()?,
        goal: node.subscriber::<GoalTopic>()?,
        odom: node.subscriber::<OdomTopic>()?,
        status: node.subscriber::<StatusTopic>()?,
        scan: node.slice_subscriber::<ScanTopic>()?,
        localization: node.subscriber_keeping::<LocalizationTopic>(FrameHistory::KEPT)?,
        obstacles: node.slice_subscriber::<ObstaclesTopic>()?,
        plan_pub: node.slice_publisher::<PlanTopic>(1024)?,
        raw_plan_pub: node.slice_publisher::<RawPlanTopic>(1024)?,
        status_pub: node.publisher::<StatusTopic>()?,
    };
    let ticks = opts
        .lockstep
        .then(|| -> anyhow::Result<Ticks> {
            Ok(Ticks {
                cmd: node.subscriber::<CmdVelTopic>()?,
                planned_pub: node.publisher::<PlannedTickTopic>()?,
            })
        })
        .transpose()?;
    let mut book = TickBook::default();
    // The pose and the scan are sampled when they are needed; being woken by every odometry
    // message (200 Hz in the latency benchmark) cost the control loop a notification and a
    // context switch. The tracked obstacles, published when they change, wake it; in
    // lockstep the command ending each tick does, and the tick's events and obstacles are
    // taken then.
    ports.odom.never_notify();
    ports.scan.never_notify();
    ports.localization.never_notify();
    if ticks.is_some() {
        ports.status.never_notify();
        ports.obstacles.never_notify();
    }
    let joins = Fd(ports.plan_pub.joins_fd().expect("plan is a history topic"));
    let mut wakers: Vec<&dyn Wakeable> = vec![&ports.map, &ports.goal, &joins];
    match &ticks {
        Some(t) => wakers.push(&t.cmd),
        None => wakers.extend([&ports.status as &dyn Wakeable, &ports.obstacles]),
    }
    let mut rejections = RejectionReport::new(ProcessKind::GlobalPlanner);
    ports.status_pub.send(Status::new(
        ProcessKind::GlobalPlanner,
        StatusEvent::Ready,
        "waiting for map and goal",
    ))?;
    tracing::info!(
        "ready on zeronav/{namespace}{}",
        if opts.lockstep {
            ", answering every tick (lockstep)"
        } else {
            ""
        }
    );
    let mut s = State::new(config);
    while !Node::termination_requested() {
        let timeout = if s.pending.is_some() && ticks.is_none() {
            POSE_POLL
        } else {
            POLL
        };
        wait_any(&wakers, timeout)?;
        ports.plan_pub.serve_late_joiners()?;
        take_map(&mut s, &ports)?;
        take_goal(&mut s, &ports)?;
        let Some(t) = &ticks else {
            while let Some(e) = ports.localization.receive()? {
                s.frames.push(&e);
            }
            if let Some(odom) = ports.odom.latest()? {
                take_odometry(&mut s, &odom);
            }
            take_events(&mut s, &ports)?;
            report_rejections(&mut rejections, &ports);
            consider(&mut s, &ports, &mut rejections)?;
            continue;
        };
        while let Some(cmd) = t.cmd.receive()? {
            let tick = cmd.odom_seq;
            drop(cmd);
            take_tick(&mut s, &ports, (t, &mut book), tick, &mut rejections)?;
        }
        // a goal (or map) that came between ticks is planned from the last tick taken in, as
        // if it had come with it: at the start of a run the base holds its time until then
        if book.taken.is_some() && s.pending == Some(Reason::Goal) {
            consider(&mut s, &ports, &mut rejections)?;
        }
    }
    let _ = ports.status_pub.send(Status::new(
        ProcessKind::GlobalPlanner,
        StatusEvent::Stopping,
        "signal",
    ));
    Ok(())
}

/// Takes a goal not yet planned for: the same goal message again (a tunnel's answer to a peer
/// that joined late) is nothing new.
fn take_goal(s: &mut State, ports: &Ports) -> anyhow::Result<()> {
    let fresh_goal = ports.goal.latest()?.filter(|g| {
        s.goal
            .is_none_or(|known| (known.seq, known.stamp_ns) != (g.seq, g.stamp_ns))
    });
    if let Some(goal) = fresh_goal {
        s.goal = Some(*goal);
        s.pending = Some(Reason::Goal);
        tracing::info!(
            "goal ({:.2}, {:.2}) seq {}",
            goal.pose.x,
            goal.pose.y,
            goal.seq
        );
    }
    Ok(())
}

/// The robot's pose on the map and its time, from an odometry message.
fn take_odometry(s: &mut State, odom: &Odometry) {
    let frame = s.frames.at(odom.seq);
    s.pose = Some(frame.to_map(odom.pose));
    s.lost = !frame.may_drive();
    s.robot_time_ns = odom.sim_time_ns;
}

/// Takes the local planner's requests (blocked, a recovery clearing the layer) and the newest
/// tracked obstacles (the obstacle layer's update).
fn take_events(s: &mut State, ports: &Ports) -> anyhow::Result<()> {
    while let Some(st) = ports.status.receive()? {
        if st.process != ProcessKind::LocalPlanner as u32 || s.goal.is_none() {
            continue;
        }
        match StatusEvent::from_wire(st.event) {
            Some(StatusEvent::Blocked) => s.ask(Reason::Blocked(st.text())),
            Some(StatusEvent::Recovery) if st.code == RecoveryKind::ClearAndReplan as u32 => {
                s.ask(Reason::Recovery(st.value.max(0.0)));
            }
            _ => {}
        }
    }
    // a lost robot's pose is not where it is: its scans would mark the map wrong, and a
    // plan from it would lead nowhere (a request waits until it is found again)
    if let Some(obstacles) = ports.obstacles.latest()?.filter(|_| !s.lost) {
        see(s, ports, obstacles.user_header(), obstacles.payload())?;
    }
    Ok(())
}

fn report_rejections(rejections: &mut RejectionReport, ports: &Ports) {
    rejections.check("map", &ports.map, &ports.status_pub);
    rejections.check("goal", &ports.goal, &ports.status_pub);
    rejections.check("odom", &ports.odom, &ports.status_pub);
    rejections.check("scan", &ports.scan, &ports.status_pub);
    rejections.check("localization", &ports.localization, &ports.status_pub);
    rejections.check("obstacles", &ports.obstacles, &ports.status_pub);
}

/// Lockstep: takes in the tick `tick`, whose command is out, plans if anything asks for it,
/// and answers on `planned_tick`.
fn take_tick(
    s: &mut State,
    ports: &Ports,
    (t, book): (&Ticks, &mut TickBook),
    tick: u64,
    rejections: &mut RejectionReport,
) -> anyhow::Result<()> {
    while let Some(e) = ports.localization.receive()? {
        book.early.push_back(*e);
    }
    // a restarted base counts its ticks from 0 again: what came before is all older
    let restarted = book.taken.is_some_and(|last| tick <= last);
    while let Some(e) = book
        .early
        .front()
        .filter(|e| restarted || e.odom_seq < tick)
    {
        s.frames.push(e);
        book.early.pop_front();
    }
    if let Some(odom) = ports.odom.latest()? {
        if odom.seq != tick {
            tracing::warn!(
                "tick {tick}: the newest odometry is of tick {} (was one lost?)",
                odom.seq
            );
        }
        take_odometry(s, &odom);
    }
    take_events(s, ports)?;
    report_rejections(rejections, ports);
    consider(s, ports, rejections)?;
    book.taken = Some(tick);
    t.planned_pub.send(PlannedTick {
        odom_seq: tick,
        stamp_ns: monotonic_ns(),
        plan_seq: s.plan_seq,
    })?;
    Ok(())
}

/// Plans when a plan is pending and due (a rate-limited replan waits for its turn, it is not
/// dropped), and map, pose and goal are known.
fn consider(s: &mut State, ports: &Ports, rejections: &mut RejectionReport) -> anyhow::Result<()> {
    let Some(reason) = s.pending.clone().filter(|_| !s.lost) else {
        return Ok(());
    };
    let period = if matches!(reason, Reason::Blocked(_)) {
        REPLAN_MIN_PERIOD_NS
    } else {
        (s.config.obstacle_layer.replan_period_s * 1e9) as u64
    };
    if reason.rate_limited() && !s.replan_due(period) {
        return Ok(());
    }
    if s.map.is_some() && s.pose.is_some() && s.goal.is_some() {
        s.pending = None;
        if let Reason::Recovery(radius) = reason {
            forget_around(s, ports, radius)?;
        }
        plan_and_publish(s, ports, &reason, rejections)?;
    }
    Ok(())
}

/// Takes a new map (a republished same map keeps the planner and the layer).
fn take_map(s: &mut State, ports: &Ports) -> anyhow::Result<()> {
    let Some(map) = ports.map.latest()? else {
        return Ok(());
    };
    let h = map.user_header();
    if s.map.as_ref().is_some_and(|m| m.id == h.map_id) {
        tracing::info!(
            "map {:016x} received again (seq {}): keeping the planner",
            h.map_id,
            h.seq
        );
        return Ok(());
    }
    let grid = OccupancyGrid::from_wire(h, map.payload());
    let planner = Planner::new(&grid, s.config.clone())?;
    let c = &s.config;
    let layer = c.obstacle_layer.enabled.then(|| {
        ObstacleLayer::new(
            &grid,
            c.occupied_threshold,
            c.unknown_is_occupied,
            c.obstacle_layer.clone(),
        )
    });
    tracing::info!("map {:016x}: {} x {} cells", h.map_id, h.width, h.height);
    s.map = Some(MapState {
        id: h.map_id,
        planner,
        layer,
        overlay: None,
    });
    if s.goal.is_some() {
        s.pending = Some(Reason::Goal);
    }
    Ok(())
}

/// The newest scan, preferring the one of `seq` (the scan the tracked obstacles were seen in)
/// while it is still queued, with its pose on the map.
fn scan_of(
    ports: &Ports,
    frames: &FrameHistory,
    seq: u64,
) -> anyhow::Result<Option<(ScanGeometry, Vec<f32>)>> {
    let mut chosen = None;
    while let Some(scan) = ports.scan.receive()? {
        let h = scan.user_header();
        let h = frames.at(h.seq).scan(h);
        let matches = h.seq == seq;
        if chosen.is_none() || matches || h.seq > seq {
            chosen = Some((ScanGeometry::from_header(&h), scan.payload().to_vec()));
        }
        if matches {
            break;
        }
    }
    Ok(chosen)
}

/// The discs whose returns are not marked: the obstacles that move, or have not been tracked
/// long enough to tell.
fn exclusions(
    c: &global_planner::ObstacleLayerConfig,
    obstacles: &[TrackedObstacle],
) -> Vec<Exclusion> {
    obstacles
        .iter()
        .filter(|o| o.v_x.hypot(o.v_y) > c.moving_speed || o.tracked_s < c.settle_s)
        .map(|o| Exclusion {
            x: o.x,
            y: o.y,
            radius: o.radius + c.track_margin_m,
        })
        .collect()
}

/// Updates the layer with the newest scan and the tracked obstacles, and asks for a replan
/// when what it marked blocks the path, or what cleared may open a shorter one.
fn see(
    s: &mut State,
    ports: &Ports,
    header: &ObstaclesHeader,
    obstacles: &[TrackedObstacle],
) -> anyhow::Result<()> {
    let Some(map) = s.map.as_mut() else {
        return Ok(());
    };
    let Some(layer) = map.layer.as_mut() else {
        return Ok(());
    };
    let Some((geometry, ranges)) = scan_of(ports, &s.frames, header.scan_seq)? else {
        return Ok(());
    };
    let change = layer.update(&geometry, &ranges, &exclusions(layer.config(), obstacles));
    note_change(map, change);
    if s.goal.is_none() || s.path.is_empty() {
        return Ok(());
    }
    let layer = map.layer.as_ref().expect("checked above");
    let ahead = remaining(&s.path, s.pose);
    // a path through the marks was made knowing they block every way: only what clears can
    // change that
    let through = s.basis == Basis::ThroughMarks;
    match layer.blocks(&ahead) {
        Some(at) if !through => s.ask(Reason::PathBlocked(at)),
        _ if change.cleared > 0 && s.basis != Basis::Map => s.ask(Reason::Cleared),
        _ => {}
    }
    Ok(())
}

/// A changed layer makes the overlay planner stale.
fn note_change(map: &mut MapState, change: LayerChange) {
    if !change.is_empty() {
        map.overlay = None;
        tracing::debug!(
            "obstacle layer: {} marked, {} cleared",
            change.marked,
            change.cleared
        );
    }
}

/// Forgets the layer's cells within `radius` of the robot, then takes the newest scan again
/// (what is still there is marked again at once).
fn forget_around(s: &mut State, ports: &Ports, radius: f64) -> anyhow::Result<()> {
    let (Some(map), Some(pose)) = (s.map.as_mut(), s.pose) else {
        return Ok(());
    };
    let Some(layer) = map.layer.as_mut() else {
        return Ok(());
    };
    let cleared = layer.clear_around(pose.x, pose.y, radius);
    note_change(map, cleared);
    tracing::info!(
        "recovery: forgot {} marked cells within {radius:.1} m",
        cleared.cleared
    );
    if let Some(obstacles) = ports.obstacles.latest()? {
        let (h, o) = (*obstacles.user_header(), obstacles.payload().to_vec());
        drop(obstacles);
        if let Some((geometry, ranges)) = scan_of(ports, &s.frames, h.scan_seq)? {
            let layer = map.layer.as_mut().expect("checked above");
            let change = layer.update(&geometry, &ranges, &exclusions(layer.config(), &o));
            note_change(map, change);
        }
    }
    Ok(())
}

/// The part of `path` ahead of the robot at `pose`: from the point of the path nearest to it.
fn remaining(path: &[Point], pose: Option<Pose2D>) -> Vec<Point> {
    let Some(pose) = pose else {
        return path.to_vec();
    };
    let here = Point::new(pose.x, pose.y);
    let nearest = path
        .windows(2)
        .enumerate()
        .map(|(i, w)| {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (b.x - a.x, b.y - a.y);
            let len2 = dx * dx + dy * dy;
            let t = if len2 > 0.0 {
                (((here.x - a.x) * dx + (here.y - a.y) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let p = Point::new(a.x + t * dx, a.y + t * dy);
            (p.distance(&here), i, p)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    match nearest {
        Some((_, i, p)) => std::iter::once(p)
            .chain(path[i + 1..].iter().copied())
            .collect(),
        None => path.to_vec(),
    }
}

fn length(path: &[Point]) -> f64 {
    path.windows(2).map(|w| w[0].distance(&w[1])).sum()
}

/// Plans from the robot's pose to the goal: around what the layer marked when it has marked
/// anything; on the static map when the marked cells leave no way (the local planner and its
/// recoveries then meet what blocks).
fn plan_from(s: &mut State, start: Point, target: Point) -> (Result<Plan, PlanError>, Basis) {
    let map = s.map.as_mut().expect("planned with a map");
    let marks = map.layer.as_ref().is_some_and(|l| l.count() > 0);
    if marks {
        let overlay = map.overlay.get_or_insert_with(|| {
            let marked = map.layer.as_ref().expect("marks").marked_cells();
            map.planner.with_obstacles(&marked)
        });
        let mut start = start;
        if !overlay.is_free(start.x, start.y) {
            start = overlay
                .nearest_free(start, START_SEARCH_RADIUS_M)
                .unwrap_or(start);
        }
        match overlay.plan(start, target) {
            Ok(plan) => return (Ok(plan), Basis::AroundMarks),
            Err(e) if e.is_unreachable() || matches!(e, PlanError::StartOccupied { .. }) => {
                tracing::warn!(
                    "no way around the obstacles the laser sees ({e}): planning on the map"
                );
            }
            Err(e) => return (Err(e), Basis::AroundMarks),
        }
    }
    let basis = if marks {
        Basis::ThroughMarks
    } else {
        Basis::Map
    };
    let planner = &mut map.planner;
    let mut start = start;
    if !planner.is_free(start.x, start.y) {
        if let Some(free) = planner.nearest_free(start, START_SEARCH_RADIUS_M) {
            start = free;
        }
    }
    (planner.plan(start, target), basis)
}

fn plan_and_publish(
    s: &mut State,
    ports: &Ports,
    reason: &Reason,
    rejections: &mut RejectionReport,
) -> anyhow::Result<()> {
    let (Some(goal), Some(pose)) = (s.goal, s.pose) else {
        return Ok(());
    };
    let target = Point::new(goal.pose.x, goal.pose.y);
    let t = Instant::now();
    let (result, basis) = plan_from(s, Point::new(pose.x, pose.y), target);
    // once marks cleared, a plan is taken when it opens a way where there was none, or is
    // shorter by enough: the same path again, or one barely shorter, would only jolt the robot
    if let (Reason::Cleared, Ok(plan)) = (reason, &result) {
        let rest = length(&remaining(&s.path, s.pose));
        let shorter_by = s.config.obstacle_layer.shorter_by;
        let opens = s.basis == Basis::ThroughMarks && basis != Basis::ThroughMarks;
        let shorter = plan.metrics().length_m <= rest * (1.0 - shorter_by);
        if !(opens || shorter) {
            if basis != Basis::ThroughMarks {
                s.basis = basis;
            }
            s.last_plan_ns = Some(s.robot_time_ns);
            return Ok(());
        }
    }
    s.plan_seq += 1;
    s.last_plan_ns = Some(s.robot_time_ns);
    if *reason != Reason::Goal {
        tracing::info!("replanning: {}", reason.text());
        ports.status_pub.send(
            Status::new(
                ProcessKind::GlobalPlanner,
                StatusEvent::Replanning,
                &reason.text(),
            )
            .at(s.robot_time_ns),
        )?;
    }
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
            let end_yaw = (goal.use_yaw == 1).then_some(goal.pose.yaw);
            let poses = path_poses(&plan.path, end_yaw, pose.yaw);
            header.stamp_ns = monotonic_ns();
            ports
                .raw_plan_pub
                .send_slice(header, &path_poses(&plan.raw, end_yaw, pose.yaw))?;
            ports.plan_pub.send_slice(header, &poses)?;
            tracing::info!(
                "plan {}: {} points, {:.2} m ({} raw points, {:.2} m), {} expansions, {} us{}",
                s.plan_seq,
                n,
                m.length_m,
                plan.raw.len(),
                raw.length_m,
                plan.expansions,
                t.elapsed().as_micros(),
                match basis {
                    Basis::Map => "",
                    Basis::AroundMarks => " around what the laser sees",
                    Basis::ThroughMarks => " through what the laser sees (no way around)",
                }
            );
            s.path = plan.path;
            s.basis = basis;
            let mut st = Status::new(ProcessKind::GlobalPlanner, StatusEvent::Planned, "")
                .at(s.robot_time_ns);
            st.value = m.length_m;
            ports.status_pub.send(st)?;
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
                rejections.note("goal", 1, &e.to_string(), &ports.status_pub);
            }
            header.stamp_ns = monotonic_ns();
            ports.raw_plan_pub.send_slice(header, &[])?;
            ports.plan_pub.send_slice(header, &[])?;
            s.path.clear();
            tracing::warn!("no plan: {e}");
            ports.status_pub.send(
                Status::new(
                    ProcessKind::GlobalPlanner,
                    StatusEvent::NoPath,
                    &e.to_string(),
                )
                .at(s.robot_time_ns),
            )?;
        }
    }
    Ok(())
}

/// The poses of a path: each point heading to the next; the last one at `end_yaw` when the
/// goal asks for a heading, else along the last segment (`start_yaw` for a single point).
fn path_poses(path: &[Point], end_yaw: Option<f64>, start_yaw: f64) -> Vec<Pose2D> {
    let n = path.len();
    (0..n)
        .map(|i| {
            let p = path[i];
            let yaw = if i + 1 < n {
                (path[i + 1].y - p.y).atan2(path[i + 1].x - p.x)
            } else if let Some(yaw) = end_yaw {
                yaw
            } else if n >= 2 {
                (p.y - path[n - 2].y).atan2(p.x - path[n - 2].x)
            } else {
                start_yaw
            };
            Pose2D::new(p.x, p.y, yaw)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_path_ahead_starts_where_the_robot_is_nearest_to_it() {
        let path = [
            Point::new(0.0, 0.0),
            Point::new(4.0, 0.0),
            Point::new(4.0, 4.0),
        ];
        let ahead = remaining(&path, Some(Pose2D::new(4.5, 1.0, 0.0)));
        assert_eq!(ahead, vec![Point::new(4.0, 1.0), Point::new(4.0, 4.0)]);
        assert!((length(&ahead) - 3.0).abs() < 1e-12);
        assert_eq!(remaining(&path, None), path.to_vec());
    }

    #[test]
    fn a_pending_plan_gives_way_only_to_a_more_urgent_one() {
        let mut s = State::new(GlobalPlannerConfig::default());
        s.ask(Reason::Blocked("no progress".into()));
        // what cleared may open a shorter way, but the blocked robot asked first
        s.ask(Reason::Cleared);
        assert_eq!(s.pending, Some(Reason::Blocked("no progress".into())));
        s.ask(Reason::PathBlocked((1.0, 2.0)));
        assert!(matches!(s.pending, Some(Reason::Blocked(_))));
        s.ask(Reason::Recovery(2.0));
        s.ask(Reason::Blocked("again".into()));
        assert_eq!(s.pending, Some(Reason::Recovery(2.0)));
        s.ask(Reason::Goal);
        s.ask(Reason::Recovery(2.0));
        assert_eq!(s.pending, Some(Reason::Goal));
    }

    #[test]
    fn only_what_moves_or_is_new_is_left_out_of_the_layer() {
        let c = global_planner::ObstacleLayerConfig::default();
        let parked = TrackedObstacle {
            x: 1.0,
            radius: 0.3,
            tracked_s: 5.0,
            ..TrackedObstacle::default()
        };
        let walking = TrackedObstacle { v_x: 0.5, ..parked };
        let new = TrackedObstacle {
            tracked_s: 0.2,
            ..parked
        };
        let e = exclusions(&c, &[parked, walking, new]);
        assert_eq!(e.len(), 2);
        assert!(e
            .iter()
            .all(|e| (e.radius - 0.3 - c.track_margin_m).abs() < 1e-12));
    }
}
