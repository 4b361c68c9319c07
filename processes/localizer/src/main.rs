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
#[command(name = "localizer", version, args_conflicts_with_subcommands = true)]
struct Args {
    #[command(subcommand)]
    command: Option<Cmd>,
    /// Namespace of the topics.
    #[arg(long, default_value = "default")]
    namespace: String,
    /// TOML file with the filter's parameters (the `[localizer]` table of a launch file).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Where the robot starts: x,y,yaw [m, m, rad] on the map; the particles are drawn around
    /// it with the configured initial spread.
    #[arg(long, value_parser = parse_pose, conflicts_with = "global", allow_hyphen_values = true)]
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

#[derive(clap::Subcommand, Debug)]
enum Cmd {
    /// Time the localizer's steps (filter updates alone and with their scan matching, and
    /// the scan matching between updates), replaying the 250 ticks recorded along the paper's dynamic
    /// scenario on the built-in map `paper`: Nav2's particle counts (KLD-sampling, 500 to
    /// 2000), and 500, 2000 and 20,000 particles held; 60 beams a particle.
    Bench {
        /// One JSON line.
        #[arg(long)]
        json: bool,
    },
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

fn bench(json: bool) -> anyhow::Result<i32> {
    use localizer::bench::{replay, Size};
    use shared_types::stats::{quantile, sorted};
    let grid = shared_types::grid::paper();
    let recording = shared_types::ticks::Recording::paper_dynamic();
    let summary = |v: &[f64]| {
        if v.is_empty() {
            return serde_json::Value::Null;
        }
        let us = sorted(v.iter().map(|s| s * 1e6).collect());
        serde_json::json!({"p50_us": quantile(&us, 0.5), "p99_us": quantile(&us, 0.99), "count": us.len()})
    };
    let mut out = serde_json::Map::new();
    for size in Size::ALL {
        let passes = match size {
            Size::Fixed(n) if n > 2000 => 1,
            _ => 4,
        };
        let t = replay(&grid, size, &recording, passes);
        out.insert(
            size.name(),
            serde_json::json!({
                "particles": {"min": t.particles.0, "max": t.particles.1},
                "beams": size.config().max_beams,
                "filter": summary(&t.filter),
                "update": summary(&t.updates),
                "refine": summary(&t.refinements),
                "cpu_share_at_10_hz": t.cpu_share(passes),
            }),
        );
    }
    let v = serde_json::Value::Object(out);
    if json {
        println!("{v}");
        return Ok(0);
    }
    println!(
        "{} recorded ticks of the paper's dynamic scenario, each step as the process runs it",
        recording.ticks.len()
    );
    for size in Size::ALL {
        let r = &v[size.name()];
        let f = |part: &str, q: &str| r[part][q].as_f64().unwrap_or(f64::NAN);
        println!(
            "{:<13} {:>5}-{:<5} particles   filter p50 {:>7.1} p99 {:>7.1} us   \
             update p50 {:>7.1} p99 {:>7.1} us   refine p50 {:>6.1} p99 {:>6.1} us   \
             cpu {:>5.2} % of a core",
            size.name(),
            r["particles"]["min"],
            r["particles"]["max"],
            f("filter", "p50_us"),
            f("filter", "p99_us"),
            f("update", "p50_us"),
            f("update", "p99_us"),
            f("refine", "p50_us"),
            f("refine", "p99_us"),
            r["cpu_share_at_10_hz"].as_f64().unwrap_or(f64::NAN) * 100.0,
        );
    }
    Ok(0)
}

fn run(args: Args) -> anyhow::Result<i32> {
    if let Some(Cmd::Bench { json }) = args.command {
        return bench(json);
    }
    let config: LocalizerConfig = match &args.config {
        Some(path) => shared_types::config::load(path)?,
        None => LocalizerConfig::default(),
    };
    let start = match (args.start, args.global) {
        (Some(pose), _) => Start::At(pose),
        (None, true) => Start::Anywhere,
        (None, false) => anyhow::bail!(
            "where does the robot start? --start X,Y,YAW on the map, or --global to search the \
             whole free map"
        ),
    };
    node::run(&args.namespace, config, start, args.every_tick)?;
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_start_west_and_south_of_the_origin_is_a_pose_not_a_flag() {
        let args = Args::try_parse_from(["localizer", "--start", "-0.5,-2.25,-3.1"]).unwrap();
        assert_eq!(args.start, Some(Pose2D::new(-0.5, -2.25, -3.1)));
        assert!(Args::try_parse_from(["localizer", "--start", "1,2"]).is_err());
    }
}
