//! `ros2-bridge`: a ROS 2 robot as zeronav's base.

use anyhow::Context;
use clap::Parser;
use ros2_bridge::bridge::Bridge;
use ros2_bridge::config::Ros2BridgeConfig;
use std::path::PathBuf;

/// A ROS 2 robot as zeronav's base, over DDS (no ROS installation needed).
///
/// Subscribes to the robot's nav_msgs/Odometry and sensor_msgs/LaserScan and publishes them as
/// zeronav odom and scan (each odometry message is a tick); publishes zeronav cmd_vel to the
/// robot as geometry_msgs/Twist (or TwistStamped); publishes the map (nav_msgs/OccupancyGrid,
/// transient local), the plan (nav_msgs/Path) and map -> odom on /tf for RViz and Foxglove.
/// Odometry missing for longer than the command timeout: the robot is commanded zero until it
/// returns. The DDS domain is ROS_DOMAIN_ID's (0 when unset); DDS uses only the addresses in
/// `networks` (loopback by default). Stops on SIGINT/SIGTERM.
#[derive(Parser, Debug)]
#[command(name = "ros2-bridge", version)]
struct Args {
    /// Namespace of the zeronav topics.
    #[arg(long, default_value = "default")]
    namespace: String,
    /// A launch file (or any TOML file) whose `[ros2_bridge]` table configures the bridge;
    /// ROS's defaults without it.
    #[arg(long)]
    config: Option<PathBuf>,
    #[command(subcommand)]
    bench: Option<Bench>,
}

/// The ROS 2 side of `launch bench latency` (internal: the launcher runs these inside a
/// network namespace with only loopback, and reads their JSON).
#[derive(clap::Subcommand, Debug)]
enum Bench {
    /// The base-like side of the `ros2_dds` case: starts the planner-like side, then prints
    /// the counted round trips as JSON.
    #[command(name = "bench-ping", hide = true)]
    Ping {
        #[arg(long)]
        ticks: u64,
        #[arg(long)]
        rate: f64,
        #[arg(long, default_value_t = 20)]
        warmup: u64,
    },
    /// The planner-like side of the `ros2_dds` case.
    #[command(name = "bench-echo", hide = true)]
    Echo,
    /// A ROS 2 robot for `stack_ros2`: prints what it measured as JSON.
    #[command(name = "bench-robot", hide = true)]
    Robot {
        #[arg(long)]
        rate: f64,
        /// Ticks not counted after the first answer.
        #[arg(long, default_value_t = 20)]
        warmup: u64,
        /// Ticks counted after the warm-up (it goes on, uncounted, until SIGTERM).
        #[arg(long)]
        ticks: u64,
        /// X,Y,YAW in its odometry frame.
        #[arg(long, default_value = "3,3,0", allow_hyphen_values = true)]
        start: String,
    },
}

fn main() {
    // RustDDS logs discovery and every match at info and warns of every datagram over 1500
    // bytes (a scan of 360 beams; loopback's MTU is 64 KiB), and ros2-client warns that
    // ROS_DISTRO is unset (it needs no ROS installation): none of it is news to a user
    shared_types::cli::init_logging_filtered(
        "info,rustdds=warn,rustdds::network::udp_sender=error,ros2_client=error",
    );
    let args = Args::parse();
    shared_types::cli::exit("ros2-bridge", run(args));
}

fn run(args: Args) -> anyhow::Result<i32> {
    match args.bench {
        Some(Bench::Ping {
            ticks,
            rate,
            warmup,
        }) => {
            let exe = std::env::current_exe().context("finding ros2-bridge")?;
            let r = ros2_bridge::bench::ping(&exe, ticks, rate, warmup)?;
            println!("{}", serde_json::to_string(&r)?);
            return Ok(0);
        }
        Some(Bench::Echo) => {
            ros2_bridge::bench::echo()?;
            return Ok(0);
        }
        Some(Bench::Robot {
            rate,
            warmup,
            ticks,
            start,
        }) => {
            let v: Vec<f64> = start
                .split(',')
                .map(|s| s.trim().parse())
                .collect::<Result<_, _>>()
                .with_context(|| format!("--start must be X,Y,YAW, got {start:?}"))?;
            let [x, y, yaw] = v[..] else {
                anyhow::bail!("--start must be X,Y,YAW, got {start:?}");
            };
            let r = ros2_bridge::bench::robot([x, y, yaw], rate, warmup, ticks)?;
            println!("{}", serde_json::to_string(&r)?);
            return Ok(0);
        }
        None => {}
    }
    let config = match &args.config {
        Some(path) => Ros2BridgeConfig::load(path)?,
        None => Ros2BridgeConfig::default(),
    };
    let bridge = Bridge::new(&args.namespace, config).context("starting the bridge")?;
    bridge.run()?;
    Ok(0)
}
