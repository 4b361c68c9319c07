//! The map server process: the grid on the `map` topic (history 1: late joiners get it),
//! republished when its file changes.

use anyhow::Context;
use map_server::OccupancyGrid;
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{wait_any, Fd, Node, SlicePublisher};
use shared_types::messages::{ProcessKind, Status, StatusEvent};
use shared_types::topics::{MapTopic, StatusTopic};
use std::path::Path;
use std::time::{Duration, Instant, SystemTime};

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

/// Serves `grid`, loaded from `map`, on `namespace` until SIGINT/SIGTERM, looking for a
/// changed file every `watch_period`.
pub fn serve(
    namespace: &str,
    map: &str,
    watch_period: Duration,
    mut grid: OccupancyGrid,
) -> anyhow::Result<()> {
    let node = Node::new(namespace, "map-server").context("starting map-server")?;
    let publisher = node.slice_publisher::<MapTopic>(grid.cells.len())?;
    let status = node.publisher::<StatusTopic>()?;
    let mut seq = 1;
    publish(&publisher, &grid, seq)?;
    tracing::info!(
        "serving {} ({} x {} cells, map_id {:016x}) on zeronav/{}/map",
        map,
        grid.info.width,
        grid.info.height,
        grid.map_id(),
        namespace
    );
    status.send(Status::new(ProcessKind::MapServer, StatusEvent::Ready, map))?;

    let joins = Fd(publisher.joins_fd().expect("map is a history topic"));
    let watch = watch_period.max(Duration::from_millis(50));
    let mut last_mtime = modified(map);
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
        let mtime = modified(map);
        if mtime == last_mtime {
            continue;
        }
        last_mtime = mtime;
        match map_server::load(map) {
            Ok(new) if new.map_id() != grid.map_id() => {
                seq += 1;
                grid = new;
                publish(&publisher, &grid, seq)?;
                tracing::info!("{} changed: published seq {seq}", map);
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
