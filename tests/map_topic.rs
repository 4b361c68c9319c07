//! The map topic across processes: map-server serves, this test process subscribes.

use shared_types::ipc::Node;
use shared_types::topics::MapTopic;
use std::path::Path;
use std::time::{Duration, Instant};
use zeronav::{live_services, namespace, Proc};

/// A 1000 x 1000 PGM whose pixel values follow a pattern, so every cell can be checked.
fn write_big_map(dir: &Path) -> std::path::PathBuf {
    let (w, h) = (1000usize, 1000usize);
    let mut pgm = format!("P5\n# zeronav test pattern\n{w} {h}\n255\n").into_bytes();
    for y in 0..h {
        for x in 0..w {
            pgm.push(pixel(x, y));
        }
    }
    std::fs::write(dir.join("big.pgm"), pgm).unwrap();
    let yaml = dir.join("big.yaml");
    std::fs::write(&yaml, "image: big.pgm\nresolution: 0.03\norigin: [-1.5, 2.25, 0.1]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n").unwrap();
    yaml
}

/// Image pixel (x, y), y from the top: 0 occupied, 254 free, 205 unknown.
fn pixel(x: usize, y: usize) -> u8 {
    match (x * 7 + y * 13) % 5 {
        0 => 0,
        1 | 2 => 254,
        _ => 205,
    }
}

/// The cell value the pixel must become (Nav2's trinary rule, thresholds 0.65 / 0.196).
fn cell_of_pixel(p: u8) -> i8 {
    match p {
        0 => 100,
        254 => 0,
        _ => -1,
    }
}

fn wait_for_map(node: &Node, timeout: Duration) -> shared_types::ipc::SliceSample<MapTopic> {
    let sub = node.slice_subscriber::<MapTopic>().unwrap();
    sub.wait(timeout).unwrap().expect("no map received in time")
}

#[test]
fn a_1000x1000_grid_arrives_intact_in_another_process() {
    let dir = std::env::temp_dir().join(format!("zeronav-big-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let yaml = write_big_map(&dir);
    let ns = namespace("big-grid");
    // Subscribe first: the map must arrive as it is published.
    let node = Node::new(&ns, "test-subscriber").unwrap();
    let sub = node.slice_subscriber::<MapTopic>().unwrap();
    let mut server = Proc::start(
        "map-server",
        &["--map", yaml.to_str().unwrap(), "--namespace", &ns],
    );
    let sample = sub
        .wait(Duration::from_secs(30))
        .unwrap()
        .expect("map within 30 s");
    let h = sample.user_header();
    assert_eq!((h.width, h.height), (1000, 1000));
    assert_eq!(h.resolution, 0.03);
    assert_eq!((h.origin.x, h.origin.y, h.origin.yaw), (-1.5, 2.25, 0.1));
    assert_eq!(h.seq, 1);
    let cells = sample.payload();
    assert_eq!(cells.len(), 1_000_000);
    let mut wrong = 0;
    for row in 0..1000 {
        for col in 0..1000 {
            // grid row 0 is the image's bottom row
            let expected = cell_of_pixel(pixel(col, 999 - row));
            if cells[row * 1000 + col] != expected {
                wrong += 1;
            }
        }
    }
    assert_eq!(wrong, 0, "cells differing from the image");
    drop(sample);
    let status = server.interrupt(Duration::from_secs(10));
    assert!(status.success(), "map-server exit: {status:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_late_subscriber_still_gets_the_map_and_shutdown_leaves_nothing() {
    let ns = namespace("late-joiner");
    let mut server = Proc::start("map-server", &["--map", "paper", "--namespace", &ns]);
    // Wait until the service exists, then a little longer: the map was published long before
    // this subscriber exists.
    let start = Instant::now();
    while !live_services(&ns).iter().any(|s| s.ends_with("/map")) {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "map-server never came up"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
    {
        let node = Node::new(&ns, "late-subscriber").unwrap();
        let sample = wait_for_map(&node, Duration::from_secs(10));
        assert_eq!(
            (sample.user_header().width, sample.user_header().height),
            (32, 24)
        );
        assert_eq!(sample.payload().iter().filter(|&&c| c == 100).count(), 236);
    }
    let status = server.interrupt(Duration::from_secs(10));
    assert!(status.success(), "map-server exit: {status:?}");
    assert_eq!(
        live_services(&ns),
        Vec::<String>::new(),
        "services left behind"
    );
}
