//! `local-planner`: the stack's local planner process. On each odometry message it runs one
//! DWA cycle and answers with cmd_vel.

mod node;

use clap::Parser;
use local_planner::LocalPlannerConfig;
use shared_types::ipc::WaitStrategy;
use std::path::PathBuf;
use std::time::Instant;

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
    #[arg(long, default_value = "default")]
    namespace: String,
    /// TOML file with the planner's parameters (the `[local_planner]` table of a launch file).
    #[arg(long)]
    config: Option<PathBuf>,
    /// How to wait for odometry: block (sleep until notified), spin (poll; experiments
    /// only) or adaptive (sleep until shortly before the next tick, then poll briefly).
    #[arg(long, default_value = "adaptive")]
    wait: WaitStrategy,
}

#[derive(clap::Subcommand, Debug)]
enum Cmd {
    /// Time DWA cycles at three sizes (Table IV; Nav2 DWB's 20 x 20 over 1.7 s; MPPI's 2000 x
    /// 56) on the paper map's start area with a 360-beam scan synthesised from the map.
    Bench {
        /// Map (the robot stands at (3.5, 3.25) heading along the paper's first path segment).
        #[arg(long, default_value = "paper")]
        map: String,
        /// One JSON line.
        #[arg(long)]
        json: bool,
    },
}

fn main() {
    shared_types::cli::init_logging();
    let args = Args::parse();
    shared_types::cli::exit("local-planner", run(args));
}

fn bench(map: &str, json: bool) -> anyhow::Result<i32> {
    use local_planner::bench::{setup, Size};
    let grid = map_server::load(map)?;
    let mut out = serde_json::Map::new();
    for size in Size::ALL {
        let (mut planner, robot) = setup(&grid, size);
        let first = planner.step(robot, 0.0);
        let cycles = match size {
            Size::Paper => 5000,
            Size::Dwb => 1000,
            Size::Mppi => 100,
        };
        let mut times: Vec<f64> = (0..cycles)
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(planner.step(robot, 0.0));
                t.elapsed().as_secs_f64() * 1e6
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let q = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
        out.insert(
            size.name().into(),
            serde_json::json!({
                "trajectories": first.samples,
                "steps": size.config().sizes().1,
                "admissible": first.admissible,
                "p50_us": q(0.5),
                "p99_us": q(0.99),
            }),
        );
    }
    let v = serde_json::Value::Object(out);
    if json {
        println!("{v}");
    } else {
        for size in Size::ALL {
            let r = &v[size.name()];
            println!(
                "{:<6} {:>5} trajectories x {:>3} steps   p50 {:>9.1} us   p99 {:>9.1} us",
                size.name(),
                r["trajectories"],
                r["steps"],
                r["p50_us"].as_f64().unwrap_or(0.0),
                r["p99_us"].as_f64().unwrap_or(0.0)
            );
        }
    }
    Ok(0)
}

fn run(args: Args) -> anyhow::Result<i32> {
    if let Some(Cmd::Bench { map, json }) = &args.command {
        return bench(map, *json);
    }
    let config = match &args.config {
        Some(p) => shared_types::config::load(p)?,
        None => LocalPlannerConfig::default(),
    };
    node::run(&args.namespace, args.wait, config)?;
    Ok(0)
}
