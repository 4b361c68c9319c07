//! The global-planner process: it plans on a new goal, replans from the current pose when the
//! local planner reports `blocked`, replans when the map changes (and not when the same map is
//! served again), and publishes "no path" as a status, never a bogus plan.
//!
//! map-server serves a MovingAI map file that the test rewrites; the test plays the launcher
//! (goal), the base (odom) and the local planner (status).

use map_server::OccupancyGrid;
use shared_types::ipc::{Node, SliceSubscriber};
use shared_types::messages::*;
use shared_types::topics::*;
use std::path::Path;
use std::time::{Duration, Instant};
use zeronav::{namespace, Proc};

const T: Duration = Duration::from_secs(20);

/// A 20 x 11 room (1 m cells) with walls around and, when `wall` names rows, a wall across
/// column 10 on those rows (file rows, 0 at the top).
fn room(wall: impl Fn(usize) -> bool) -> String {
    let (w, h) = (20, 11);
    let mut text = format!("type octile\nheight {h}\nwidth {w}\nmap\n");
    for r in 0..h {
        for c in 0..w {
            let border = r == 0 || c == 0 || r == h - 1 || c == w - 1;
            text.push(if border || (c == 10 && wall(r)) {
                '@'
            } else {
                '.'
            });
        }
        text.push('\n');
    }
    text
}

fn write(path: &Path, text: &str) {
    // write-then-rename: map-server never reads half a file
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

/// The next plan (skipping none), or a panic after `T`.
fn next_plan(sub: &SliceSubscriber<PlanTopic>, after_seq: u64) -> (PlanHeader, Vec<Pose2D>) {
    let deadline = Instant::now() + T;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        assert!(
            !left.is_zero(),
            "no plan after seq {after_seq} within {T:?}"
        );
        if let Some(p) = sub.wait(left).unwrap() {
            let h = *p.user_header();
            if h.seq > after_seq {
                return (h, p.payload().to_vec());
            }
        }
    }
}

/// Every point of the plan and the segments between them lie in free cells of `grid`.
fn assert_collision_free(grid: &OccupancyGrid, poses: &[Pose2D]) {
    for pair in poses.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let n = ((b.x - a.x).hypot(b.y - a.y) / 0.05).ceil().max(1.0) as usize;
        for i in 0..=n {
            let f = i as f64 / n as f64;
            let (x, y) = (a.x + (b.x - a.x) * f, a.y + (b.y - a.y) * f);
            let (c, r) = grid.info.world_to_cell(x, y).expect("plan leaves the map");
            assert_eq!(
                grid.get(c, r),
                0,
                "plan crosses an occupied cell at ({x:.2}, {y:.2})"
            );
        }
    }
}

#[test]
fn the_process_plans_replans_when_blocked_and_when_the_map_changes_and_reports_no_path() {
    let dir = std::env::temp_dir().join(format!("zeronav-gp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let map = dir.join("room.map");
    write(&map, &room(|_| false));
    let ns = namespace("global-planner-process");
    let node = Node::new(&ns, "test").unwrap();
    let plans = node.slice_subscriber::<PlanTopic>().unwrap();
    let goal_pub = node.publisher::<GoalTopic>().unwrap();
    let odom_pub = node.publisher::<OdomTopic>().unwrap();
    let status_pub = node.publisher::<StatusTopic>().unwrap();
    let statuses = node.subscriber::<StatusTopic>().unwrap();
    let map_arg = map.to_str().unwrap();
    let _server = Proc::start(
        "map-server",
        &[
            "--map",
            map_arg,
            "--namespace",
            &ns,
            "--watch-period",
            "0.1",
        ],
    );
    let _planner = Proc::start("global-planner", &["--namespace", &ns]);
    // the robot's time advances 2 s per message: replans are rate-limited in it
    let odom = |x: f64, y: f64, seq: u64| Odometry {
        seq,
        stamp_ns: shared_types::clock::monotonic_ns(),
        sim_time_ns: seq * 2_000_000_000,
        pose: Pose2D::new(x, y, 0.0),
        ..Odometry::default()
    };

    // 1. a goal: a plan from the robot's pose to it, straight along the room
    let (start, goal) = ((2.5, 5.5), (17.5, 5.5));
    let deadline = Instant::now() + T;
    let (h, poses) = loop {
        // the planner may start after the first messages: repeat until it answers
        odom_pub.send(odom(start.0, start.1, 1)).unwrap();
        goal_pub
            .send(Goal {
                seq: 1,
                pose: Pose2D::new(goal.0, goal.1, 0.0),
                ..Goal::default()
            })
            .unwrap();
        if let Some(p) = plans.wait(Duration::from_millis(500)).unwrap() {
            break (*p.user_header(), p.payload().to_vec());
        }
        assert!(Instant::now() < deadline, "no first plan");
    };
    assert_eq!(PlanStatus::from_wire(h.status), Some(PlanStatus::Valid));
    let first = poses[0];
    let last = *poses.last().unwrap();
    assert!(
        (first.x - start.0).hypot(first.y - start.1) < 0.75,
        "{first:?}"
    );
    assert!((last.x - goal.0).hypot(last.y - goal.1) < 0.75, "{last:?}");
    let open_room = map_server::load(map_arg).unwrap();
    assert_collision_free(&open_room, &poses);

    // 2. the local planner is blocked somewhere else: replan from there
    let here = (6.5, 2.5);
    odom_pub.send(odom(here.0, here.1, 2)).unwrap();
    std::thread::sleep(Duration::from_millis(200));
    status_pub
        .send(Status::new(
            ProcessKind::LocalPlanner,
            StatusEvent::Blocked,
            "test: blocked",
        ))
        .unwrap();
    let (h2, poses) = next_plan(&plans, h.seq);
    assert_eq!(PlanStatus::from_wire(h2.status), Some(PlanStatus::Valid));
    assert!(
        (poses[0].x - here.0).hypot(poses[0].y - here.1) < 0.75,
        "replanned from {:?}, not from the current pose",
        poses[0]
    );

    // 3. the map changes: a wall across the room with a gap at the top; the new plan goes
    // through the gap
    let walled = room(|r| r >= 3);
    write(&map, &walled);
    let (h3, poses) = next_plan(&plans, h2.seq);
    assert_eq!(PlanStatus::from_wire(h3.status), Some(PlanStatus::Valid));
    let grid = map_server::movingai::parse_map(&walled, &map).unwrap();
    assert_collision_free(&grid, &poses);
    assert!(
        h3.length_m > h2.length_m,
        "the detour is not longer: {} vs {}",
        h3.length_m,
        h2.length_m
    );

    // the file rewritten unchanged is not a change, and a broken file is not served (map-server
    // keeps the previous map): no new plan either way
    write(&map, &walled);
    std::thread::sleep(Duration::from_millis(500));
    write(&map, "type octile\nheight 11\nwidth 20\nmap\n@@@\n");
    std::thread::sleep(Duration::from_millis(500));
    while let Some(p) = plans.receive().unwrap() {
        assert!(
            p.user_header().seq <= h3.seq,
            "replanned for an unchanged map"
        );
    }

    // 4. the wall closes: "no path", with no points, and a NoPath status
    while statuses.receive().unwrap().is_some() {}
    write(&map, &room(|_| true));
    let (h4, poses) = next_plan(&plans, h3.seq);
    assert_eq!(PlanStatus::from_wire(h4.status), Some(PlanStatus::NoPath));
    assert!(poses.is_empty() && h4.count == 0, "a bogus plan: {poses:?}");
    // every status in arrival order (`wait` would keep only the newest of a burst)
    let is_no_path = |s: &Status| {
        s.process == ProcessKind::GlobalPlanner as u32 && s.event == StatusEvent::NoPath as u32
    };
    let deadline = Instant::now() + T;
    loop {
        while let Some(s) = statuses.receive().unwrap() {
            if is_no_path(&s) {
                return;
            }
        }
        assert!(Instant::now() < deadline, "no NoPath status");
        std::thread::sleep(Duration::from_millis(50));
    }
}
