//! `sim-base`: the simulated base process. It owns the control loop's clock: each tick it
//! publishes scan and odometry, waits for the command answering them, and steps the world.

use anyhow::{bail, Context};
use clap::{Parser, ValueEnum};
use hdrhistogram::Histogram;
use shared_types::cli::RejectionReport;
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{Node, WaitStrategy, Waiter};
use shared_types::messages::*;
use shared_types::topics::*;
use shared_types::TwistLimits;
use sim_base::{Scenario, Sim, SimConfig, World};
use std::path::PathBuf;
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Clock {
    /// Ticks on the wall clock at --rate (times --time-scale).
    Realtime,
    /// Steps as soon as the command answering the current tick arrives: deterministic.
    Lockstep,
}

/// A simulated differential-drive base with a 360-degree laser and moving obstacles.
///
/// Publishes odom, scan and truth on zeronav/<namespace>/..., takes cmd_vel. A command older
/// than --cmd-timeout (simulated seconds) is ignored and the base brakes at its emergency
/// deceleration. Stops on SIGINT/SIGTERM.
#[derive(Parser, Debug)]
#[command(name = "sim-base", version)]
struct Args {
    /// Namespace of the topics.
    #[arg(long, default_value = "default")]
    namespace: String,
    /// The world's static map: ROS YAML, MovingAI .map, or `paper`.
    #[arg(long, default_value = "paper")]
    world: String,
    /// Start pose X,Y,YAW [m, m, rad].
    #[arg(long, default_value = "3,3,0", allow_hyphen_values = true)]
    start: String,
    /// Scenario TOML with extra static and moving obstacles.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Ticks per simulated second [Hz] (the paper's 0.1 s: 10 Hz).
    #[arg(long, default_value_t = 10.0)]
    rate: f64,
    /// Clock.
    #[arg(long, value_enum, default_value = "realtime")]
    clock: Clock,
    /// Realtime only: run this many times faster than the wall clock.
    #[arg(long, default_value_t = 1.0)]
    time_scale: f64,
    /// Commands older than this are ignored and the base brakes [simulated s].
    #[arg(long)]
    cmd_timeout: Option<f64>,
    /// Lockstep only: step anyway when no answer came within this wall time [s].
    #[arg(long, default_value_t = 1.0)]
    lockstep_timeout: f64,
    /// TOML with `[base]` (BaseConfig) and `[laser]` (LaserConfig) tables.
    #[arg(long)]
    config: Option<PathBuf>,
    /// How to wait for the command after sending odometry: block, spin (experiments only) or
    /// adaptive (poll briefly around when the answer is due, having learned the delay).
    #[arg(long, default_value = "adaptive")]
    wait: WaitStrategy,
    /// Stop after this many ticks (0: run until signalled).
    #[arg(long, default_value_t = 0)]
    max_ticks: u64,
}

fn main() {
    shared_types::cli::init_logging();
    let args = Args::parse();
    shared_types::cli::exit("sim-base", run(args));
}

fn parse_pose(text: &str) -> anyhow::Result<Pose2D> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--start must be X,Y,YAW, got {text:?}"))?;
    match v[..] {
        [x, y, yaw] if v.iter().all(|f| f.is_finite()) => Ok(Pose2D::new(x, y, yaw)),
        [x, y] if v.iter().all(|f| f.is_finite()) => Ok(Pose2D::new(x, y, 0.0)),
        _ => bail!("--start must be X,Y,YAW with finite numbers, got {text:?}"),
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

fn run(args: Args) -> anyhow::Result<i32> {
    if !(args.rate.is_finite() && args.rate > 0.0) {
        bail!("--rate must be > 0, got {}", args.rate);
    }
    if !(args.time_scale.is_finite() && args.time_scale > 0.0) {
        bail!("--time-scale must be > 0, got {}", args.time_scale);
    }
    let start = parse_pose(&args.start)?;
    let grid = map_server::load(&args.world)?;
    let file: SimConfig = match &args.config {
        Some(p) => shared_types::config::load(p)?,
        None => SimConfig::default(),
    };
    let mut base = file.base;
    if let Some(t) = args.cmd_timeout {
        base.cmd_timeout = t;
    }
    let scenario: Scenario = match &args.scenario {
        Some(p) => shared_types::config::load(p)?,
        None => Scenario::default(),
    };
    let world = World {
        grid,
        obstacles: scenario.obstacles,
    };
    let limits = TwistLimits {
        max_v_x: base.max_v,
        max_v_y: 0.0,
        max_w: base.max_w,
    };
    let mut sim = Sim::new(world, start, base, file.laser);
    if sim.clearance() < 0.0 {
        bail!(
            "start ({}, {}) puts the robot inside an obstacle",
            start.x,
            start.y
        );
    }

    let node = Node::new(&args.namespace, "sim-base").context("starting sim-base")?;
    let beams = sim.laser.beams;
    let odom_pub = node.publisher::<OdomTopic>()?;
    let scan_pub = node.slice_publisher::<ScanTopic>(beams)?;
    let truth_pub = node.publisher::<TruthTopic>()?;
    let status_pub = node.publisher::<StatusTopic>()?;
    let cmd_sub = node.subscriber::<CmdVelTopic>()?;
    let mut rejections = RejectionReport::new(ProcessKind::Base);
    status_pub.send(Status::new(
        ProcessKind::Base,
        StatusEvent::Ready,
        &format!("{:?} at {} Hz", args.clock, args.rate),
    ))?;
    tracing::info!(
        "ready: {:?} clock at {} Hz (x{}), start ({}, {}, {})",
        args.clock,
        args.rate,
        args.time_scale,
        start.x,
        start.y,
        start.yaw
    );

    let dt = 1.0 / args.rate;
    let period = Duration::from_secs_f64(dt / args.time_scale);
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
    let mut waiter = Waiter::new(args.wait);
    // the tick's odometry goes out on the tick, not up to the timer's lateness after it
    let mut ticker = shared_types::ipc::Ticker::new();
    // A tick's scan is taken right after the step that reaches its state, so at the tick only
    // publishing is left and the odometry goes out on time, when a planner waiting adaptively
    // expects it (before, the step, the truth message and the ray casting came between the
    // tick and the odometry, for a varying time).
    sim.scan(&mut ranges);
    while !Node::termination_requested() && (args.max_ticks == 0 || tick < args.max_ticks) {
        // scan first: the planner wakes on odometry and then uses the newest scan
        let pose = sim.base.pose;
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
            twist: sim.base.twist,
        })?;

        let odom_sent = Instant::now();
        // wait for the answer
        let deadline = match args.clock {
            Clock::Realtime => {
                next_tick += period;
                next_tick
            }
            Clock::Lockstep => Instant::now() + Duration::from_secs_f64(args.lockstep_timeout),
        };
        // wait for the answer (a later command, answering nothing, is taken next tick)
        let mut answered = false;
        while !answered && Instant::now() < deadline && !Node::termination_requested() {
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
                if c.odom_seq == tick && c.odom_stamp_ns == odom_stamp {
                    answered = true;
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
        rejections.check("cmd_vel", &cmd_sub, &status_pub);
        if args.clock == Clock::Realtime && !answered {
            missed += 1;
        }
        if args.clock == Clock::Realtime && Instant::now() > next_tick + period {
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
        sim.step(fresh, dt);
        tick += 1;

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
            ..SimTruth::default()
        };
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
        sim.scan(&mut ranges);
        if args.clock == Clock::Realtime {
            ticker.sleep_until(next_tick);
        }
    }
    let _ = status_pub.send(Status::new(
        ProcessKind::Base,
        StatusEvent::Stopping,
        "signal",
    ));
    tracing::info!("stopped after {tick} ticks ({:.1} s simulated)", sim.t);
    Ok(0)
}
