//! `map-server`: loads a map, checks it (`--check`), or serves it on the `map` topic.

mod node;

use anyhow::bail;
use clap::Parser;
use map_server::OccupancyGrid;
use std::time::Duration;

/// Loads an occupancy grid (ROS map_server YAML + PGM/PNG, MovingAI .map, or the built-in
/// `paper`) and publishes it on zeronav/<namespace>/map, zero-copy, with history 1 so late
/// subscribers get it. Republishes when the file changes. Stops on SIGINT/SIGTERM.
#[derive(Parser, Debug)]
#[command(name = "map-server", version)]
struct Args {
    /// Map to load: a ROS map YAML, a MovingAI .map file, or `paper` (built in).
    #[arg(long)]
    map: String,
    /// Load and validate the map, print a summary, and exit (0 when the map is good).
    #[arg(long)]
    check: bool,
    /// With --check: print the summary as one JSON line.
    #[arg(long)]
    json: bool,
    /// Namespace of the topics (zeronav/<namespace>/...).
    #[arg(long, default_value = "default")]
    namespace: String,
    /// How often to look for a changed map file [s].
    #[arg(long, default_value_t = 1.0)]
    watch_period: f64,
}

fn main() {
    shared_types::cli::init_logging();
    let args = Args::parse();
    shared_types::cli::exit("map-server", run(args));
}

fn run(args: Args) -> anyhow::Result<i32> {
    let grid = map_server::load(&args.map)?;
    if args.check {
        print_summary(&grid, args.json);
        return Ok(0);
    }
    if !(args.watch_period.is_finite() && args.watch_period > 0.0) {
        bail!("--watch-period must be > 0, got {}", args.watch_period);
    }
    let watch = Duration::from_secs_f64(args.watch_period);
    node::serve(&args.namespace, &args.map, watch, grid)?;
    Ok(0)
}

fn print_summary(grid: &OccupancyGrid, json: bool) {
    let c = grid.counts();
    let i = &grid.info;
    if json {
        let v = serde_json::json!({
            "width": i.width,
            "height": i.height,
            "resolution": i.resolution,
            "origin": [i.origin.x, i.origin.y, i.origin.yaw],
            "occupied": c.occupied,
            "free": c.free,
            "unknown": c.unknown,
        });
        println!("{v}");
    } else {
        println!(
            "{} x {} cells of {} m, origin ({}, {}, {} rad): {} occupied, {} free, {} unknown",
            i.width,
            i.height,
            i.resolution,
            i.origin.x,
            i.origin.y,
            i.origin.yaw,
            c.occupied,
            c.free,
            c.unknown
        );
    }
}
