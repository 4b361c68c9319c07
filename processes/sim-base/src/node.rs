//! The simulated base process: it owns the control loop's clock. Each tick it publishes scan
//! and odometry, waits for the command answering them (a receipt for each command it
//! applies), steps the world, and publishes the ground truth.

use anyhow::Context;
use clap::ValueEnum;
use hdrhistogram::Histogram;
use shared_types::cli::RejectionReport;
use shared_types::clock::monotonic_ns;
use shared_types::digest::Digest;
use shared_types::grid::OccupancyGrid;
use shared_types::ipc::{Node, WaitStrategy, Waiter};
use shared_types::messages::*;
use shared_types::topics::*;
use shared_types::TwistLimits;
use sim_base::Sim;
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Clock {
    /// Ticks on the wall clock at --rate (times --time-scale).
    Realtime,
    /// Steps as soon as the command answering the current tick arrives: deterministic.
    Lockstep,
}

/// How often a base holding simulated time (lockstep, until the first plan) looks for it.
const HOLD_LOOK: Duration = Duration::from_millis(100);
/// How often it publishes the start pose again while holding.
const HOLD_REPEAT: Duration = Duration::from_secs(1);

/// How the loop runs.
#[derive(Debug, Clone)]
pub struct Options {
    /// Namespace of the topics.
    pub namespace: String,
    /// Ticks per simulated second \[Hz\].
    pub rate: f64,
    /// The clock.
    pub clock: Clock,
    /// Realtime only: how many times faster than the wall clock.
    pub time_scale: f64,
    /// Lockstep only: step anyway when no answer came within this wall time \[s\].
    pub lockstep_timeout: f64,
    /// How to wait for the command.
    pub wait: WaitStrategy,
    /// Stop after this many ticks (0: run until signalled).
    pub max_ticks: u64,
    /// Lockstep only: the first step waits for the first plan (any status).
    pub hold_until_plan: bool,
    /// Lockstep only: each step also waits for the localizer's answer to the tick (a
    /// `localization` message for its odometry), so every process sees the same estimate at
    /// the same tick.
    pub wait_for_localization: bool,
    /// Lockstep only: each tick is published only once the global planner has taken the one
    /// before in (`planned_tick`), so its plans land at the ticks the run's inputs decide.
    pub wait_for_planner: bool,
    /// Lockstep only: how long a tick waits for the global planner \[s\] (a plan on a large map
    /// takes seconds); after one wait runs out the base stops waiting until it answers again.
    pub planner_timeout: f64,
    /// At this simulated time \[s\] the robot is carried to this pose, its odometry unaware
    /// (a kidnapping, to test the localizer).
    pub kidnap: Option<(f64, Pose2D)>,
}

/// Runs `sim` until SIGINT/SIGTERM (or `max_ticks`), with `limits` on the commands it takes.
/// The map the namespace's map-server serves (the `map` topic keeps it for late joiners),
/// awaited up to `timeout_s`: the simulated world's static part.
pub fn served_map(namespace: &str, timeout_s: f64) -> anyhow::Result<OccupancyGrid> {
    if !(timeout_s.is_finite() && timeout_s > 0.0) {
        anyhow::bail!("--world-timeout must be > 0, got {timeout_s}");
    }
    let node = Node::new(namespace, "sim-base-world").context("starting sim-base")?;
    let maps = node.slice_subscriber::<MapTopic>()?;
    match maps.wait(Duration::from_secs_f64(timeout_s))? {
        Some(m) => Ok(OccupancyGrid::from_wire(m.user_header(), m.payload())),
        None => anyhow::bail!(
            "--world map: no map on zeronav/{namespace}/map within {timeout_s} s (is map-server \
             running on that namespace?)"
        ),
    }
}

pub fn run(opts: &Options, mut sim: Sim, limits: TwistLimits) -> anyhow::Result<()> {
    let start = sim.base.pose;
    let node = Node::new(&opts.namespace, "sim-base").context("starting sim-base")?;
    let beams = sim.laser.beams;
    let odom_pub = node.publisher::<OdomTopic>()?;
    let scan_pub = node.slice_publisher::<ScanTopic>(beams)?;
    let truth_pub = node.publisher::<TruthTopic>()?;
    let receipt_pub = node.publisher::<CmdReceiptTopic>()?;
    let status_pub = node.publisher::<StatusTopic>()?;
    let cmd_sub = node.subscriber::<CmdVelTopic>()?;
    let localization_sub = (opts.wait_for_localization && opts.clock == Clock::Lockstep)
        .then(|| node.subscriber::<LocalizationTopic>())
        .transpose()?;
    // in lockstep, the global planner's first plan takes wall time the simulation must not
    // spend: a loaded machine otherwise starts the robot seconds of simulated time late
    let lockstep = opts.clock == Clock::Lockstep;
    // the plans, folded into the run's digest at the tick they reach the local planner
    let plans = lockstep
        .then(|| node.slice_subscriber::<PlanTopic>())
        .transpose()?;
    let hold = opts.hold_until_plan && lockstep;
    let planned_sub = (opts.wait_for_planner && lockstep)
        .then(|| node.subscriber::<PlannedTickTopic>())
        .transpose()?;
    let mut planner = PlannerWait::default();
    let mut rejections = RejectionReport::new(ProcessKind::Base);
    status_pub.send(Status::new(
        ProcessKind::Base,
        StatusEvent::Ready,
        &format!("{:?} at {} Hz", opts.clock, opts.rate),
    ))?;
    tracing::info!(
        "ready: {:?} clock at {} Hz (x{}), start ({}, {}, {})",
        opts.clock,
        opts.rate,
        opts.time_scale,
        start.x,
        start.y,
        start.yaw
    );

    let dt = 1.0 / opts.rate;
    let period = Duration::from_secs_f64(dt / opts.time_scale);
    let mut hist = [(); 4].map(|_| {
        Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3).expect("histogram bounds")
    });
    let mut last_cmd: Option<(Twist2D, f64)> = None;
    let mut ranges = Vec::with_capacity(beams);
    let mut missed = 0u32;
    let mut stale_ticks = 0u32;
    let mut rejected_commands = 0u32;
    let mut next_tick = Instant::now();
    let mut tick: u64 = 0;
    let mut kidnap = opts.kidnap;
    let mut digest = Digest::new();
    let mut waiter = Waiter::new(opts.wait);
    // the tick's odometry goes out on the tick, not up to the timer's lateness after it
    let mut ticker = shared_types::ipc::Ticker::new();
    // A tick's scan is taken right after the step that reaches its state, so at the tick only
    // publishing is left and the odometry goes out on time, when a planner waiting adaptively
    // expects it (before, the step, the truth message and the ray casting came between the
    // tick and the odometry, for a varying time).
    sim.scan(&mut ranges);
    while !Node::termination_requested() && (opts.max_ticks == 0 || tick < opts.max_ticks) {
        // scan first: the planner wakes on odometry and then uses the newest scan. Both carry
        // the odometry's pose (a real driver stamps its scan in the odometry frame); the
        // laser sees the world from the true pose.
        let pose = sim.odometry.pose();
        let laser = &sim.laser;
        scan_pub.send_with(ranges.len(), |h, out| {
            *h = ScanHeader {
                seq: tick,
                stamp_ns: monotonic_ns(),
                pose,
                angle_min: laser.angle_min as f32,
                angle_increment: laser.angle_increment() as f32,
                range_min: laser.range_min as f32,
                range_max: laser.range_max as f32,
                count: ranges.len() as u32,
                _reserved: 0,
            };
            for (o, &r) in out.iter_mut().zip(&ranges) {
                o.write(r);
            }
        })?;
        // warm the send path first, so the loop's latency counts from the measurement on
        odom_pub.prepare()?;
        let odom_stamp = monotonic_ns();
        odom_pub.send(Odometry {
            seq: tick,
            stamp_ns: odom_stamp,
            sim_time_ns: (tick as f64 * dt * 1e9).round() as u64,
            pose,
            twist: sim.odometry.twist(),
        })?;

        let odom_sent = Instant::now();
        // wait for the answer
        let deadline = match opts.clock {
            Clock::Realtime => {
                next_tick += period;
                next_tick
            }
            Clock::Lockstep => Instant::now() + Duration::from_secs_f64(opts.lockstep_timeout),
        };
        // wait for the answer (a later command, answering nothing, is taken next tick)
        let mut answer: Option<CmdVel> = None;
        while answer.is_none() && Instant::now() < deadline && !Node::termination_requested() {
            let next = cmd_sub.wait_with(&mut waiter, Some(odom_sent), deadline)?;
            let Some(first) = next else {
                continue;
            };
            let received = monotonic_ns();
            let mut handle = |c: &CmdVel| {
                if let Err(why) = limits.check(&c.twist) {
                    rejected_commands += 1;
                    rejections.note("cmd_vel", 1, &why.to_string(), &status_pub);
                    return;
                }
                last_cmd = Some((c.twist, sim.t));
                // the launcher measures the loop from these; a lost one costs only a sample
                let _ = receipt_pub.send(CmdReceipt::of(c, received));
                if c.odom_seq == tick && c.odom_stamp_ns == odom_stamp {
                    answer = Some(*c);
                    let total = received.saturating_sub(odom_stamp).max(1);
                    let _ = hist[0].record(total);
                    let _ = hist[1].record(c.receive_stamp_ns.saturating_sub(odom_stamp).max(1));
                    let _ =
                        hist[2].record(c.send_stamp_ns.saturating_sub(c.receive_stamp_ns).max(1));
                    let _ = hist[3].record(received.saturating_sub(c.send_stamp_ns).max(1));
                }
            };
            handle(&first);
            drop(first);
            while let Some(c) = cmd_sub.receive()? {
                handle(&c);
            }
        }
        if let Some(sub) = &localization_sub {
            wait_for_answer(sub, tick, deadline, |e| e.odom_seq)?;
            rejections.check("localization", sub, &status_pub);
        }
        rejections.check("cmd_vel", &cmd_sub, &status_pub);
        if opts.clock == Clock::Realtime && answer.is_none() {
            missed += 1;
        }
        fold_tick(
            &mut digest,
            tick,
            &pose,
            &sim.odometry.twist(),
            answer.as_ref(),
        );
        if opts.clock == Clock::Realtime && Instant::now() > next_tick + period {
            // far behind (the machine stalled): do not try to catch up in a burst
            next_tick = Instant::now();
        }
        let fresh = last_cmd
            .filter(|(_, at)| sim.t - at <= sim.config.cmd_timeout + 1e-9)
            .map(|(t, _)| t);
        if fresh.is_none()
            && (sim.base.twist.v_x != 0.0 || sim.base.twist.w != 0.0 || last_cmd.is_some())
        {
            stale_ticks += 1;
        }
        if let Some(plans) = plans.as_ref().filter(|_| hold && tick == 0) {
            tracing::info!("holding simulated time until the first plan");
            // a planner beside the base heard the start pose; one on another host may not have
            // been there to hear it (its tunnel came up later): it is said again
            let repeat = (!opts.wait_for_planner).then(|| Odometry {
                seq: tick,
                stamp_ns: 0,
                sim_time_ns: 0,
                pose: sim.odometry.pose(),
                twist: sim.odometry.twist(),
            });
            if let Some(p) = hold_until_plan(plans, &odom_pub, repeat)? {
                digest.add_plan(p.user_header(), p.payload());
            }
        }
        if let Some((at_s, to)) = kidnap.filter(|k| sim.t + 1e-9 >= k.0) {
            let from = sim.base.pose;
            tracing::warn!(
                "kidnapping: the robot is carried from ({:.2}, {:.2}) to ({:.2}, {:.2}, {:.2} rad) \
                 at {at_s:.1} s, its odometry unaware",
                from.x,
                from.y,
                to.x,
                to.y,
                to.yaw
            );
            sim.kidnap(to);
            kidnap = None;
        }
        sim.step(fresh, dt);
        tick += 1;
        sim.scan(&mut ranges);
        if let Some(sub) = &planned_sub {
            if !planner.wait(sub, tick - 1, opts)? {
                digest.add_u64(u64::MAX);
            }
        }
        // every plan made up to the tick just stepped (the global planner's answer is in)
        if let Some(plans) = &plans {
            while let Some(p) = plans.receive()? {
                digest.add_plan(p.user_header(), p.payload());
            }
        }

        let mut truth = SimTruth {
            seq: tick,
            sim_time_ns: (tick as f64 * dt * 1e9).round() as u64,
            pose: sim.base.pose,
            twist: sim.base.twist,
            driven_m: sim.driven_m,
            turning_rad: sim.turning_rad,
            min_clearance_m: sim.min_clearance,
            min_obstacle_gap_m: sim.min_obstacle_gap(),
            collision_pose: sim.collisions.first().map_or(Pose2D::default(), |c| c.pose),
            latency: summary(&hist[0]),
            odom_delivery: summary(&hist[1]),
            compute: summary(&hist[2]),
            cmd_delivery: summary(&hist[3]),
            collisions: sim.collisions.len() as u32,
            rejected_commands: rejected_commands + cmd_sub.rejected() as u32,
            missed_deadlines: missed,
            stale_command_ticks: stale_ticks,
            planner_state: answer.map_or(u32::MAX, |c| c.state),
            run_digest: digest.value(),
            ..SimTruth::default()
        };
        if let Some(c) = sim.collisions.first() {
            truth.collision_with = c.with as u32;
            truth.collision_blame = c.blame() as u32;
            truth.collision_robot_speed = c.robot_speed_toward;
            truth.collision_obstacle_speed = c.obstacle_speed;
        }
        let moving: Vec<(f64, f64)> = sim
            .world
            .obstacles
            .iter()
            .filter(|o| o.moves())
            .take(TRUTH_OBSTACLES)
            .map(|o| o.position(sim.t))
            .collect();
        truth.obstacle_count = moving.len() as u32;
        for (slot, (x, y)) in truth.obstacles.iter_mut().zip(moving) {
            *slot = Pose2D::new(x, y, 0.0);
        }
        truth_pub.send(truth)?;
        if opts.clock == Clock::Realtime {
            ticker.sleep_until(next_tick);
        }
    }
    let _ = status_pub.send(Status::new(
        ProcessKind::Base,
        StatusEvent::Stopping,
        "signal",
    ));
    tracing::info!("stopped after {tick} ticks ({:.1} s simulated)", sim.t);
    Ok(())
}

/// Waits for the first plan, saying `repeat` (the start's odometry) again every
/// [`HOLD_REPEAT`]; `None` when the process is asked to stop first.
fn hold_until_plan(
    plans: &shared_types::ipc::SliceSubscriber<PlanTopic>,
    odom_pub: &shared_types::ipc::Publisher<OdomTopic>,
    repeat: Option<Odometry>,
) -> anyhow::Result<Option<shared_types::ipc::SliceSample<PlanTopic>>> {
    let mut waited = Duration::ZERO;
    while !Node::termination_requested() {
        if let Some(p) = plans.wait(HOLD_LOOK)? {
            return Ok(Some(p));
        }
        waited += HOLD_LOOK;
        if let Some(o) = repeat.filter(|_| waited >= HOLD_REPEAT) {
            waited = Duration::ZERO;
            odom_pub.send(Odometry {
                stamp_ns: monotonic_ns(),
                ..o
            })?;
        }
    }
    Ok(None)
}

/// Folds one tick into the run's digest: its odometry and the command answering it.
fn fold_tick(digest: &mut Digest, tick: u64, pose: &Pose2D, twist: &Twist2D, cmd: Option<&CmdVel>) {
    digest.add_u64(tick);
    digest.add_pose(pose);
    digest.add_twist(twist);
    match cmd {
        Some(c) => {
            digest.add_twist(&c.twist);
            digest.add_u64(c.state as u64);
            digest.add_u64(c.sub_target as u64);
            digest.add_u64(c.plan_seq);
        }
        None => digest.add_u64(u64::MAX),
    }
}

/// Lockstep: waiting for the global planner's answer to each tick.
#[derive(Debug)]
struct PlannerWait {
    /// False once a wait ran out, until the planner answers again (a restarted planner
    /// misses the tick it started in; a gone one would otherwise cost every tick the timeout).
    answering: bool,
}

impl Default for PlannerWait {
    fn default() -> Self {
        PlannerWait { answering: true }
    }
}

impl PlannerWait {
    /// Waits until the global planner has taken tick `tick` in; false when it did not answer
    /// in time.
    fn wait(
        &mut self,
        sub: &shared_types::ipc::Subscriber<PlannedTickTopic>,
        tick: u64,
        opts: &Options,
    ) -> anyhow::Result<bool> {
        let timeout = if self.answering {
            opts.planner_timeout
        } else {
            0.0
        };
        let deadline = Instant::now() + Duration::from_secs_f64(timeout);
        let answered = wait_for_answer(sub, tick, deadline, |p| p.odom_seq)?;
        if !answered && self.answering {
            tracing::warn!(
                "the global planner did not answer tick {tick} within {} s: stepping on without \
                 it until it answers again (this run does not repeat bit for bit)",
                opts.planner_timeout
            );
        }
        self.answering = answered;
        Ok(answered)
    }
}

/// Waits until `sub` brings the answer to tick `tick` (a message of that tick or a later one,
/// by `tick_of`), or `deadline` passes (what is already in is looked at even then); whether it
/// came.
fn wait_for_answer<T: FixedTopic>(
    sub: &shared_types::ipc::Subscriber<T>,
    tick: u64,
    deadline: Instant,
    tick_of: impl Fn(&T::Payload) -> u64,
) -> anyhow::Result<bool> {
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match sub.wait(left)? {
            Some(m) if tick_of(&m) >= tick => return Ok(true),
            Some(_) => {}
            None => return Ok(false),
        }
    }
}

fn summary(h: &Histogram<u64>) -> LatencySummary {
    if h.is_empty() {
        return LatencySummary::default();
    }
    LatencySummary {
        count: h.len(),
        p50: h.value_at_quantile(0.5),
        p90: h.value_at_quantile(0.9),
        p99: h.value_at_quantile(0.99),
        p999: h.value_at_quantile(0.999),
        max: h.max(),
    }
}
