//! `sim-base`: the simulated base process. It owns the control loop's clock: each tick it
//! publishes scan and odometry, waits for the command answering them, and steps the world.

mod node;

use anyhow::{bail, Context};
use clap::Parser;
use node::Clock;
use shared_types::ipc::WaitStrategy;
use shared_types::messages::Pose2D;
use shared_types::TwistLimits;
use sim_base::{Scenario, Sim, SimConfig, World};
use std::path::PathBuf;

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
    /// The world's static map: `map`, the one map-server serves on the namespace's `map`
    /// topic (awaited up to --world-timeout), or the built-in `paper`. Map files are
    /// map-server's to read (`map-server --map FILE`); the launcher passes `map`.
    #[arg(long, default_value = "paper")]
    world: String,
    /// How long to wait for the served map with `--world map` [s].
    #[arg(long, default_value_t = 30.0)]
    world_timeout: f64,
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
    /// Lockstep only: simulated time stands still until the first plan is published, so a
    /// run starts the same however long the global planner takes on this machine.
    #[arg(long)]
    hold_until_plan: bool,
    /// Lockstep only: each step also waits for the localizer's answer to the tick (a
    /// `localization` message for its odometry; the launcher passes it when it runs the
    /// localizer), so every process sees the same estimate at the same tick.
    #[arg(long)]
    wait_for_localization: bool,
    /// Lockstep only: publish each tick only once the global planner has taken the one before
    /// in (its `planned_tick`; the launcher passes it when that planner runs with
    /// `--lockstep`), so its plans land at the same tick in every run.
    #[arg(long)]
    wait_for_planner: bool,
    /// Lockstep only: how long a tick waits for the global planner [s] (a plan on a large map
    /// takes seconds); after a wait runs out, the base steps on without it until it answers
    /// again.
    #[arg(long, default_value_t = 10.0)]
    planner_timeout: f64,
    /// Kidnap the robot: at simulated time T [s] carry it to X,Y,YAW [m, m, rad] without its
    /// odometry knowing (a test of localization: the stack must notice, and relocalize or
    /// stop).
    #[arg(long, value_name = "T,X,Y,YAW", allow_hyphen_values = true)]
    kidnap: Option<String>,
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

/// `--kidnap T,X,Y,YAW`: a time not negative, a pose where the robot fits in the static map.
fn parse_kidnap(text: &str, sim: &Sim) -> anyhow::Result<(f64, Pose2D)> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--kidnap must be T,X,Y,YAW, got {text:?}"))?;
    let [t, x, y, yaw] = v[..] else {
        bail!("--kidnap must be T,X,Y,YAW (four numbers), got {text:?}");
    };
    if !v.iter().all(|f| f.is_finite()) || t < 0.0 {
        bail!("--kidnap {text:?}: T must be >= 0 s and every value finite");
    }
    let clearance = sim
        .world
        .footprint_gap(&sim.footprint, Pose2D::new(x, y, yaw), 5.0)
        .0;
    if clearance < 0.0 {
        bail!("--kidnap {text:?}: ({x}, {y}) puts the robot inside an obstacle of the map");
    }
    Ok((t, Pose2D::new(x, y, yaw)))
}

fn run(args: Args) -> anyhow::Result<i32> {
    if !(args.rate.is_finite() && args.rate > 0.0) {
        bail!("--rate must be > 0, got {}", args.rate);
    }
    if !(args.time_scale.is_finite() && args.time_scale > 0.0) {
        bail!("--time-scale must be > 0, got {}", args.time_scale);
    }
    for (flag, value) in [
        ("--lockstep-timeout", args.lockstep_timeout),
        ("--planner-timeout", args.planner_timeout),
    ] {
        if !(value.is_finite() && value > 0.0) {
            bail!("{flag} must be > 0 s, got {value}");
        }
    }
    let start = parse_pose(&args.start)?;
    let grid = match args.world.as_str() {
        "paper" => shared_types::grid::paper(),
        "map" => node::served_map(&args.namespace, args.world_timeout)?,
        other => bail!(
            "--world {other}: sim-base's world is the served map (`--world map`, what map-server \
             serves on the namespace) or the built-in `paper`; map files are map-server's to \
             read (`map-server --map {other}`)"
        ),
    };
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
    let sim = Sim::new(world, start, base, file.laser);
    if sim.clearance() < 0.0 {
        bail!(
            "start ({}, {}) puts the robot inside an obstacle",
            start.x,
            start.y
        );
    }
    let kidnap = match &args.kidnap {
        Some(text) => Some(parse_kidnap(text, &sim)?),
        None => None,
    };
    let opts = node::Options {
        namespace: args.namespace.clone(),
        rate: args.rate,
        clock: args.clock,
        time_scale: args.time_scale,
        lockstep_timeout: args.lockstep_timeout,
        wait: args.wait,
        max_ticks: args.max_ticks,
        hold_until_plan: args.hold_until_plan,
        wait_for_localization: args.wait_for_localization,
        wait_for_planner: args.wait_for_planner,
        planner_timeout: args.planner_timeout,
        kidnap,
    };
    node::run(&opts, sim, limits)?;
    Ok(0)
}
