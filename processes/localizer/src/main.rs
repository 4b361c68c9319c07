//! `localizer`: the stack's localizer process. Adaptive Monte Carlo localization of the
//! robot on the map from the base's odometry and laser scan.

mod node;

use clap::Parser;
use localizer::LocalizerConfig;
use node::Start;
use shared_types::messages::Pose2D;
use std::path::PathBuf;

/// The localizer: where the robot is on the map when its odometry drifts.
///
/// Subscribes to map, odom, scan and initial_pose on zeronav/<namespace>/...; after each
/// filter update (every 0.25 m or 0.2 rad of odometry by default) publishes `localization`
/// (the pose on the map, its covariance, the map -> odom transform, the state: initializing,
/// tracking or lost) and, while anyone subscribes, `particles`. A pose on `initial_pose`
/// starts it over there.
#[derive(Parser, Debug)]
#[command(name = "localizer", version)]
struct Args {
    /// Namespace of the topics.
    #[arg(long, default_value = "default")]
    namespace: String,
    /// TOML file with the filter's parameters (the `[localizer]` table of a launch file).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Where the robot starts: x,y,yaw [m, m, rad] on the map; the particles are drawn around
    /// it with the configured initial spread.
    #[arg(long, value_parser = parse_pose, conflicts_with = "global", required_unless_present = "global")]
    start: Option<Pose2D>,
    /// Start with the particles spread over the whole free map (global localization).
    #[arg(long)]
    global: bool,
    /// Answer every scan on `localization`, also when the filter did not update (the
    /// estimate as it stands): a lockstep base waits for the answer before its next tick, so
    /// every process sees the same estimate at the same tick. The launcher passes it in
    /// lockstep.
    #[arg(long)]
    every_tick: bool,
}

fn parse_pose(text: &str) -> Result<Pose2D, String> {
    let v: Vec<f64> = text
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("{text:?}: {e}"))?;
    match v[..] {
        [x, y, yaw] if v.iter().all(|c| c.is_finite()) => Ok(Pose2D::new(x, y, yaw)),
        _ => Err(format!("{text:?}: expected three finite numbers x,y,yaw")),
    }
}

fn main() {
    shared_types::cli::init_logging();
    let args = Args::parse();
    shared_types::cli::exit("localizer", run(args));
}

fn run(args: Args) -> anyhow::Result<i32> {
    let config: LocalizerConfig = match &args.config {
        Some(path) => shared_types::config::load(path)?,
        None => LocalizerConfig::default(),
    };
    let start = match args.start {
        Some(pose) => Start::At(pose),
        None => Start::Anywhere,
    };
    node::run(&args.namespace, config, start, args.every_tick)?;
    Ok(0)
}
