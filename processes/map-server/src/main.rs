//! `map-server`: loads a map, checks it (`--check`), or serves it on the `map` topic.

use anyhow::Context;
use clap::Parser;
use map_server::OccupancyGrid;
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{wait_any, Fd, Node, SlicePublisher};
use shared_types::messages::{ProcessKind, Status, StatusEvent};
use shared_types::topics::{MapTopic, StatusTopic};
use std::path::Path;
use std::time::{Duration, Instant, SystemTime};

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
    serve(&args, grid)?;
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

fn publish(
    publisher: &SlicePublisher<MapTopic>,
    grid: &OccupancyGrid,
    seq: u64,
) -> anyhow::Result<()> {
    publisher.send_with(grid.cells.len(), |header, cells| {
        *header = grid.header(seq, monotonic_ns());
        for (out, &c) in cells.iter_mut().zip(&grid.cells) {
            out.write(c);
        }
    })?;
    Ok(())
}

fn modified(spec: &str) -> Option<SystemTime> {
    std::fs::metadata(Path::new(spec))
        .and_then(|m| m.modified())
        .ok()
}

fn serve(args: &Args, mut grid: OccupancyGrid) -> anyhow::Result<()> {
    let node = Node::new(&args.namespace, "map-server").context("starting map-server")?;
    let publisher = node.slice_publisher::<MapTopic>(grid.cells.len())?;
    let status = node.publisher::<StatusTopic>()?;
    let mut seq = 1;
    publish(&publisher, &grid, seq)?;
    tracing::info!(
        "serving {} ({} x {} cells, map_id {:016x}) on zeronav/{}/map",
        args.map,
        grid.info.width,
        grid.info.height,
        grid.map_id(),
        args.namespace
    );
    status.send(Status::new(
        ProcessKind::MapServer,
        StatusEvent::Ready,
        &args.map,
    ))?;

    let joins = Fd(publisher.joins_fd().expect("map is a history topic"));
    let watch = Duration::from_secs_f64(args.watch_period.max(0.05));
    let mut last_mtime = modified(&args.map);
    let mut next_watch = Instant::now() + watch;
    while !Node::termination_requested() {
        let timeout = next_watch.saturating_duration_since(Instant::now());
        if wait_any(&[&joins], timeout)? != 0 {
            publisher.serve_late_joiners()?;
        }
        if Instant::now() < next_watch {
            continue;
        }
        next_watch = Instant::now() + watch;
        let mtime = modified(&args.map);
        if mtime == last_mtime {
            continue;
        }
        last_mtime = mtime;
        match map_server::load(&args.map) {
            Ok(new) if new.map_id() != grid.map_id() => {
                seq += 1;
                grid = new;
                publish(&publisher, &grid, seq)?;
                tracing::info!("{} changed: published seq {seq}", args.map);
            }
            Ok(_) => {}
            Err(e) => tracing::error!("{e}; still serving the previous map"),
        }
    }
    let _ = status.send(Status::new(
        ProcessKind::MapServer,
        StatusEvent::Stopping,
        "signal",
    ));
    tracing::info!("stopped");
    Ok(())
}
