//! `local-planner`: the stack's local planner process. On each odometry message it runs one
//! DWA cycle and answers with cmd_vel.

mod node;

use clap::Parser;
use local_planner::LocalPlannerConfig;
use shared_types::ipc::WaitStrategy;
use std::path::PathBuf;

/// The local planner: adaptive DWA fused with the global plan.
///
/// Subscribes to map, plan, odom and scan on zeronav/<namespace>/...; on each odom runs one
/// cycle and publishes cmd_vel carrying the odom seq and stamp it answers. Publishes zero
/// velocity when the goal is reached, without a plan, and when odom or scan are stale.
#[derive(Parser, Debug)]
#[command(name = "local-planner", version)]
struct Args {
    #[command(subcommand)]
    command: Option<Cmd>,
    /// Namespace of the topics.
    #[arg(long, default_value = "default", global = true)]
    namespace: String,
    /// TOML file with the planner's parameters (the `[local_planner]` table of a launch file).
    #[arg(long)]
    config: Option<PathBuf>,
    /// How to wait for odometry: block (sleep until notified), spin (poll; experiments
    /// only) or adaptive (sleep until shortly before the next tick, then poll briefly).
    #[arg(long, default_value = "adaptive")]
    wait: WaitStrategy,
    /// The lockstep clock: what a tick announces (events, tracked obstacles) goes out before
    /// its command, so the command ends the tick for the global planner too, and the
    /// odometry's age when received is not judged. The launcher passes it in lockstep.
    #[arg(long)]
    lockstep: bool,
}

#[derive(clap::Subcommand, Debug)]
enum Cmd {
    /// Time the local planner's tick (scan ingest, DWA cycle, recoveries) at three sizes
    /// (Table IV; Nav2 DWB's 20 x 20 over 1.7 s; MPPI's 2000 x 56), replaying 250 ticks
    /// recorded along the paper's dynamic scenario; the cycle and the scan ingest apart.
    /// The recording is replayed on the built-in map `paper`, where it was recorded.
    Bench {
        /// One JSON line.
        #[arg(long)]
        json: bool,
    },
    /// Record what a local planner receives in a running stack (the plan, and each tick's
    /// odometry and scan) into a file the tick benchmark replays.
    Record {
        /// Ticks to record.
        #[arg(long, default_value_t = 250)]
        ticks: usize,
        /// The file to write.
        #[arg(long)]
        out: PathBuf,
    },
}

fn main() {
    shared_types::cli::init_logging();
    let args = Args::parse();
    shared_types::cli::exit("local-planner", run(args));
}

fn bench(json: bool) -> anyhow::Result<i32> {
    use local_planner::bench::{replay, setup, Size};
    use shared_types::stats::{quantile, sorted};
    use shared_types::ticks::Recording;
    let grid = shared_types::grid::paper();
    let recording = Recording::paper_dynamic();
    let mut out = serde_json::Map::new();
    for size in Size::ALL {
        let (mut planner, robot) = setup(&grid, size);
        let first = planner.step(robot, 0.0);
        let passes = match size {
            Size::Paper => 8,
            Size::Dwb => 2,
            Size::Mppi => 1,
        };
        let times = replay(&grid, size, &recording, passes);
        let quantiles = |part: fn(&local_planner::TickTimes) -> f64| {
            let us = sorted(times.iter().map(|t| part(t) * 1e6).collect());
            serde_json::json!({"p50_us": quantile(&us, 0.5), "p99_us": quantile(&us, 0.99)})
        };
        let cycle = quantiles(|t| t.cycle);
        out.insert(
            size.name().into(),
            serde_json::json!({
                "trajectories": first.samples,
                "steps": size.config().sizes().1,
                "admissible": first.admissible,
                "ticks": times.len(),
                "p50_us": cycle["p50_us"],
                "p99_us": cycle["p99_us"],
                "cycle": cycle,
                "tick": quantiles(|t| t.tick),
                "scan_ingest": quantiles(|t| t.scan_ingest),
            }),
        );
    }
    // the cycle with people tracked around the robot, against the same cycle without
    let cycle_us = |walkers: usize| {
        let (mut planner, robot) =
            local_planner::bench::setup_with_walkers(&grid, Size::Paper, walkers);
        let us = sorted(
            (0..2000)
                .map(|_| {
                    let t = std::time::Instant::now();
                    std::hint::black_box(planner.step(robot, 1.0));
                    t.elapsed().as_secs_f64() * 1e6
                })
                .collect(),
        );
        quantile(&us, 0.5)
    };
    let (none, five) = (cycle_us(0), cycle_us(5));
    out.insert(
        "tracked_obstacles".into(),
        serde_json::json!({"size": "paper", "none_p50_us": none, "five_p50_us": five,
            "ratio": five / none}),
    );
    let v = serde_json::Value::Object(out);
    if json {
        println!("{v}");
    } else {
        println!(
            "{} recorded ticks of the paper's dynamic scenario, each as the process runs it",
            recording.ticks.len()
        );
        for size in Size::ALL {
            let r = &v[size.name()];
            let f = |part: &str, q: &str| r[part][q].as_f64().unwrap_or(0.0);
            println!(
                "{:<6} {:>5} trajectories x {:>3} steps   tick p50 {:>8.1} p99 {:>8.1} us   \
                 cycle p50 {:>8.1} p99 {:>8.1} us   scan ingest p50 {:>6.1} p99 {:>6.1} us",
                size.name(),
                r["trajectories"],
                r["steps"],
                f("tick", "p50_us"),
                f("tick", "p99_us"),
                f("cycle", "p50_us"),
                f("cycle", "p99_us"),
                f("scan_ingest", "p50_us"),
                f("scan_ingest", "p99_us"),
            );
        }
        let t = &v["tracked_obstacles"];
        println!(
            "paper  cycle with 5 people tracked around the robot p50 {:.1} us, with none {:.1} us \
             ({:.2}x)",
            t["five_p50_us"].as_f64().unwrap_or(0.0),
            t["none_p50_us"].as_f64().unwrap_or(0.0),
            t["ratio"].as_f64().unwrap_or(0.0)
        );
    }
    Ok(0)
}

fn record(namespace: &str, ticks: usize, out: &std::path::Path) -> anyhow::Result<i32> {
    use shared_types::geometry::ScanGeometry;
    use shared_types::ipc::Node;
    use shared_types::ticks::{RecordedTick, Recording};
    use shared_types::topics::{OdomTopic, PlanTopic, ScanTopic};
    use std::time::Duration;
    let node = Node::new(namespace, "local-planner-record")?;
    let odom = node.subscriber::<OdomTopic>()?;
    let scan = node.slice_subscriber::<ScanTopic>()?;
    let plan = node.slice_subscriber::<PlanTopic>()?;
    scan.never_notify();
    plan.never_notify();
    let mut rec = Recording::default();
    while rec.ticks.len() < ticks && !Node::termination_requested() {
        if let Some(p) = plan.latest()? {
            if rec.ticks.is_empty() {
                rec.plan = p.payload().iter().map(|q| (q.x, q.y)).collect();
            }
        }
        let Some(o) = odom.wait(Duration::from_secs(5))? else {
            anyhow::bail!("no odometry on zeronav/{namespace}/odom for 5 s");
        };
        // the base publishes a tick's scan just before its odometry
        let Some(s) = scan.latest()?.filter(|s| s.user_header().seq == o.seq) else {
            continue;
        };
        if rec.plan.is_empty() {
            continue;
        }
        rec.ticks.push(RecordedTick {
            now: o.sim_time_ns as f64 * 1e-9,
            pose: o.pose,
            v: o.twist.v_x,
            w: o.twist.w,
            geometry: ScanGeometry::from_header(s.user_header()),
            ranges: s.payload().to_vec(),
        });
    }
    std::fs::write(out, rec.encode()).map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    eprintln!(
        "recorded {} ticks and a plan of {} points into {}",
        rec.ticks.len(),
        rec.plan.len(),
        out.display()
    );
    Ok(0)
}

fn run(args: Args) -> anyhow::Result<i32> {
    match &args.command {
        Some(Cmd::Bench { json }) => return bench(*json),
        Some(Cmd::Record { ticks, out }) => return record(&args.namespace, *ticks, out),
        None => {}
    }
    let config = match &args.config {
        Some(p) => shared_types::config::load(p)?,
        None => LocalPlannerConfig::default(),
    };
    node::run(&args.namespace, args.wait, args.lockstep, config)?;
    Ok(0)
}
