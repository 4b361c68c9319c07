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
}

fn main() {
    // RustDDS logs discovery and every match at info, and ros2-client warns that ROS_DISTRO
    // is unset (it needs no ROS installation): neither is news to a zeronav user
    shared_types::cli::init_logging_filtered("info,rustdds=warn,ros2_client=error");
    let args = Args::parse();
    shared_types::cli::exit("ros2-bridge", run(args));
}

fn run(args: Args) -> anyhow::Result<i32> {
    let config = match &args.config {
        Some(path) => Ros2BridgeConfig::load(path)?,
        None => Ros2BridgeConfig::default(),
    };
    let bridge = Bridge::new(&args.namespace, config).context("starting the bridge")?;
    bridge.run()?;
    Ok(0)
}
