//! sim-base as a process: what it publishes, at what rate, and what it refuses.

use shared_types::ipc::Node;
use shared_types::messages::{CmdVel, Twist2D};
use shared_types::topics::{CmdVelTopic, OdomTopic, ScanTopic, TruthTopic};
use sim_base::{BaseConfig, LaserConfig, Sim, World};
use std::collections::HashMap;
use std::time::{Duration, Instant};
use zeronav::{namespace, run, Proc};

/// sim-base on `paper`, standing at (3, 3) facing +x, at 20 Hz, with `extra` arguments.
fn sim_base_at_3_3(ns: &str, extra: &[&str]) -> Proc {
    let mut args = vec![
        "--namespace",
        ns,
        "--world",
        "paper",
        "--start",
        "3,3,0",
        "--rate",
        "20",
    ];
    args.extend_from_slice(extra);
    Proc::start("sim-base", &args)
}

#[test]
fn odom_and_scan_arrive_at_the_configured_rate_with_the_expected_ranges() {
    let ns = namespace("sim-rate");
    let node = Node::new(&ns, "test-sim-rate").unwrap();
    let odom = node.subscriber::<OdomTopic>().unwrap();
    let scan = node.slice_subscriber::<ScanTopic>().unwrap();
    let _sim = sim_base_at_3_3(&ns, &[]);
    let first = odom
        .wait(Duration::from_secs(30))
        .unwrap()
        .expect("odometry within 30 s");
    let mut last = (first.seq, first.sim_time_ns);
    drop(first);
    let mut seen = 1;
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(2) {
        while let Some(o) = odom.receive().unwrap() {
            assert_eq!(o.seq, last.0 + 1, "consecutive ticks");
            assert_eq!(
                o.sim_time_ns - last.1,
                50_000_000,
                "20 Hz: 50 ms of simulated time per tick"
            );
            assert_eq!(
                (o.pose.x, o.pose.y),
                (3.0, 3.0),
                "no command: the robot stands"
            );
            last = (o.seq, o.sim_time_ns);
            seen += 1;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    // at least half the nominal 40 in 2 s, whatever the load of the machine
    assert!(seen >= 20, "only {seen} odometry messages in 2 s at 20 Hz");
    let s = scan.wait(Duration::from_secs(5)).unwrap().expect("a scan");
    let h = *s.user_header();
    let r = s.payload();
    assert_eq!((h.count as usize, r.len()), (360, 360));
    // issue 5: beams at 0, 90, 180 and 270 deg from (3, 3) on `paper`: 5.5, 11.5, 2.5, 2.5 m
    for (beam, expected) in [(0, 5.5), (90, 11.5), (180, 2.5), (270, 2.5)] {
        assert!(
            (r[beam] as f64 - expected).abs() < 1e-4,
            "beam {beam}: {}",
            r[beam]
        );
    }
}

#[test]
fn each_tick_scan_is_taken_where_that_tick_odometry_puts_the_robot() {
    // the base senses a tick's scan right after the step that reaches it, and publishes both
    // at the tick: they must still describe one state
    let ns = namespace("sim-scan-pose");
    let node = Node::new(&ns, "test-sim-scan-pose").unwrap();
    let odom = node.subscriber::<OdomTopic>().unwrap();
    let scan = node.slice_subscriber::<ScanTopic>().unwrap();
    let cmd = node.publisher::<CmdVelTopic>().unwrap();
    let _sim = sim_base_at_3_3(&ns, &["--clock", "lockstep"]);
    let world = World {
        grid: map_server::load("paper").unwrap(),
        obstacles: Vec::new(),
    };
    let laser = LaserConfig::default();
    let mut scans = HashMap::new();
    let mut checked = 0;
    let mut last = None;
    let start = Instant::now();
    while checked < 30 && start.elapsed() < Duration::from_secs(60) {
        let Some(o) = odom.wait(Duration::from_millis(200)).unwrap() else {
            continue;
        };
        let o = *o;
        while let Some(s) = scan.receive().unwrap() {
            scans.insert(
                s.user_header().seq,
                (s.user_header().pose, s.payload().to_vec()),
            );
        }
        let (p, ranges) = scans
            .get(&o.seq)
            .unwrap_or_else(|| panic!("tick {}: no scan before its odometry", o.seq));
        assert_eq!(
            (p.x, p.y, p.yaw),
            (o.pose.x, o.pose.y, o.pose.yaw),
            "tick {}",
            o.seq
        );
        // the ranges too: what the laser sees from the odometry's pose
        let mut sensed = Sim::new(world.clone(), o.pose, BaseConfig::default(), laser.clone());
        let mut expected = Vec::new();
        sensed.scan(&mut expected);
        let differs = ranges.iter().zip(&expected).position(|(a, b)| a != b);
        assert!(
            ranges.len() == expected.len() && differs.is_none(),
            "tick {}: beam {differs:?} is not what the laser sees from the odometry's pose",
            o.seq
        );
        cmd.send(CmdVel {
            twist: Twist2D {
                v_x: 0.3,
                v_y: 0.0,
                w: 0.2,
            },
            odom_seq: o.seq,
            odom_stamp_ns: o.stamp_ns,
            ..CmdVel::default()
        })
        .unwrap();
        last = Some(o.pose);
        checked += 1;
    }
    assert!(checked >= 30, "only {checked} ticks answered");
    let last = last.expect("odometry");
    assert!(
        (last.x - 3.0).hypot(last.y - 3.0) > 0.1 && last.yaw > 0.1,
        "the robot moved and turned: {last:?}"
    );
}

#[test]
fn bad_commands_are_refused_counted_and_never_applied() {
    let ns = namespace("sim-bad-cmd");
    let node = Node::new(&ns, "test-sim-bad").unwrap();
    let truth = node.subscriber::<TruthTopic>().unwrap();
    let _sim = sim_base_at_3_3(&ns, &[]);
    truth
        .wait(Duration::from_secs(30))
        .unwrap()
        .expect("truth within 30 s");
    for bad in [
        "nan,0,0",
        "inf,0,0",
        "0,0,-inf",
        "5,0,0",
        "0.5,0,3",
        "0.5,0.2,0",
    ] {
        let (code, _, err) = run(
            "topic",
            &[
                "pub",
                "cmd_vel",
                "--namespace",
                &ns,
                "--count",
                "3",
                "--rate",
                "50",
                "--",
                bad,
            ],
            Duration::from_secs(30),
        );
        assert_eq!(code, 0, "{err}");
    }
    // let the base take them in
    std::thread::sleep(Duration::from_millis(500));
    let mut t = None;
    while let Some(s) = truth.receive().unwrap() {
        t = Some(*s);
    }
    let t = t
        .or_else(|| truth.wait(Duration::from_secs(5)).unwrap().map(|s| *s))
        .expect("truth");
    assert_eq!(t.rejected_commands, 18, "6 kinds x 3 messages refused");
    assert_eq!(
        (t.pose.x, t.pose.y, t.twist.v_x),
        (3.0, 3.0, 0.0),
        "nothing was applied"
    );
}

#[test]
fn the_world_is_the_served_map_or_the_built_in_one_and_a_map_file_is_refused_naming_map_server() {
    let ns = namespace("sim-world");
    let file = "tests/data/ros-maps/depot/depot.yaml";
    let (code, _, err) = run(
        "sim-base",
        &["--namespace", &ns, "--world", file],
        Duration::from_secs(30),
    );
    assert_eq!(code, 1, "{err}");
    assert!(err.contains(&format!("map-server --map {file}")), "{err}");
    // no map-server on the namespace: said, not waited for forever
    let (code, _, err) = run(
        "sim-base",
        &[
            "--namespace",
            &ns,
            "--world",
            "map",
            "--world-timeout",
            "0.5",
        ],
        Duration::from_secs(30),
    );
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains(&format!("no map on zeronav/{ns}/map within 0.5 s")),
        "{err}"
    );
    // with map-server serving a ROS map, sim-base takes it as its world and runs
    let _server = Proc::start("map-server", &["--namespace", &ns, "--map", file]);
    let node = Node::new(&ns, "test-sim-world").unwrap();
    let odom = node.subscriber::<OdomTopic>().unwrap();
    let _sim = Proc::start(
        "sim-base",
        &[
            "--namespace",
            &ns,
            "--world",
            "map",
            "--start",
            "3.8,3.0,0",
            "--max-ticks",
            "50",
        ],
    );
    let first = odom
        .wait(Duration::from_secs(30))
        .unwrap()
        .expect("odometry once the served map is the world");
    assert_eq!((first.pose.x, first.pose.y), (3.8, 3.0));
}
