//! ros2-bridge with a fake ROS 2 robot on another DDS implementation (Cyclone DDS, from its
//! Python package): the paper scenario driven over DDS, conversions through the bridge,
//! odometry that stops and returns, a ROS node that joins late. Every DDS participant runs
//! inside `launch netns` (a network namespace with only loopback).

use serde_json::Value;
use std::path::Path;
use std::process::Command;
use zeronav::*;

/// Runs `peer.py scenario` inside a network namespace of its own with `launch run FILE`;
/// returns the fake robot's summary and the run's report.
fn drive(name: &str, launch_file: &Path, robot_args: &[&str]) -> (Value, Value) {
    let python = python_env("ros2", &root().join("tests/ros2/requirements.txt"));
    let (ns, out) = (namespace(name), out_dir(name));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    let summary = out.join("robot.json");
    let status = Command::new(bin("launch"))
        .args(["netns", "--"])
        .arg(python.join("python"))
        .arg(root().join("tests/ros2/peer.py"))
        .arg("scenario")
        .arg("--launch")
        .arg(bin("launch"))
        .arg("--launch-file")
        .arg(launch_file)
        .args(["--namespace", &ns])
        .arg("--out")
        .arg(out.join("run"))
        .arg("--summary")
        .arg(&summary)
        .args(robot_args)
        .status()
        .expect("launch netns");
    assert!(status.success(), "peer.py scenario: {status}");
    let robot: Value = serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert!(robot["error"].is_null(), "{robot:#}");
    let r = report(&out.join("run"));
    assert_clean(&ns);
    (robot, r)
}

/// The goal is reached, the robot never touched an obstacle (it checks), and the launcher
/// measured the loop from the bridge's receipts.
fn assert_reached(robot: &Value, r: &Value) {
    assert_eq!(robot["launch_exit"], 0, "{robot:#}");
    assert_eq!(r["outcome"], "reached", "{r:#}");
    assert!(
        robot["distance_to_goal_m"].as_f64().unwrap() < 0.5,
        "{robot:#}"
    );
    assert_eq!(robot["collisions"], 0, "{robot:#}");
    assert!(
        robot["min_clearance_m"].as_f64().unwrap() > 0.2,
        "{robot:#}"
    );
    assert_eq!(r["latency_source"], "base");
    assert!(
        r["latency_us"]["count"].as_u64().unwrap() > 300,
        "{}",
        r["latency_us"]
    );
    // the robot saw an answer to (nearly) every odometry message before its next tick
    let answered = robot["latency_ms"]["count"].as_u64().unwrap();
    assert!(
        answered * 10 >= robot["ticks"].as_u64().unwrap() * 9,
        "{robot:#}"
    );
}

/// The run's pose on the map came from `source`, and it had to: on the robot's odometry alone
/// the stack would have driven this far off its true pose by the end.
fn assert_localized_by(robot: &Value, r: &Value, source: &str) {
    assert_eq!(
        r["localization"]["source"], source,
        "{:#}",
        r["localization"]
    );
    let drift = robot["odometry_error_m"].as_f64().unwrap();
    assert!(
        drift > 0.5,
        "the odometry was only {drift} m off: {robot:#}"
    );
}

#[test]
fn a_ros2_robot_whose_odometry_drifts_is_localized_to_the_paper_goal_and_a_late_node_gets_the_map()
{
    // the shipped file: the stack's localizer on the robot's /scan; the robot's odometry
    // drifts as a real wheel base's (v 2 % long, w 5 %, a yaw-rate bias of 0.005 rad/s)
    let (robot, r) = drive(
        "ros2-paper",
        Path::new(&launch_file("ros2-base.toml")),
        &["--odometry-error", "1.02", "1.05", "0.005"],
    );
    assert_reached(&robot, &r);
    assert_localized_by(&robot, &r, "localizer");
    // the map -> odom the bridge put on /tf (the localizer's) puts the robot where it is
    let seen = robot["tf_pose_error_m"]
        .as_f64()
        .unwrap_or_else(|| panic!("no map -> odom from the bridge: {robot:#}"));
    assert!(seen < 0.15, "/tf puts the robot {seen} m off: {robot:#}");
    // the map went out as ROS has it: 1 m cells of the paper's 32 x 24 m, some occupied
    let late = &robot["late_map"];
    assert_eq!(late["frame_id"], "map", "{late:#}");
    assert_eq!(
        (late["width"].as_u64(), late["height"].as_u64()),
        (Some(32), Some(24))
    );
    assert_eq!(late["cells"], 32 * 24);
    assert!(late["occupied"].as_u64().unwrap() > 100, "{late:#}");
    assert_eq!(late["unknown"], 0);
    assert_eq!(r["rejected_messages"], 0, "every ROS message was valid");
}

#[test]
fn an_offset_odom_frame_a_forward_laser_twist_stamped_bad_messages_and_stopped_odometry() {
    // the robot's odometry starts at odom's origin, (1, -2) turned 0.3 rad on the map; its
    // laser is 0.1 m forward; it takes TwistStamped (Jazzy's diff_drive_controller); before
    // tick 60 it sends a NaN pose and a scan of half its beams; at tick 150 its odometry stops
    // for 1.5 s
    let text = std::fs::read_to_string(launch_file("ros2-base.toml")).unwrap();
    let text = text
        .replace(
            "map_to_odom = [0.0, 0.0, 0.0]",
            "map_to_odom = [1.0, -2.0, 0.3]",
        )
        .replace(
            "laser_pose = [0.0, 0.0, 0.0]",
            "laser_pose = [0.1, 0.0, 0.0]",
        )
        .replace("twist_stamped = false", "twist_stamped = true");
    assert!(text.contains("[1.0, -2.0, 0.3]") && text.contains("[0.1, 0.0, 0.0]"));
    assert!(text.contains("twist_stamped = true"));
    let file = out_dir("ros2-offset").with_extension("toml");
    std::fs::create_dir_all(file.parent().unwrap()).unwrap();
    std::fs::write(&file, text).unwrap();
    let (robot, r) = drive(
        "ros2-offset",
        &file,
        &[
            "--map-to-odom",
            "1.0",
            "-2.0",
            "0.3",
            "--laser-x",
            "0.1",
            "--twist-stamped",
            "--bad-at-tick",
            "60",
            "--pause-at-tick",
            "150",
            "--pause-for",
            "1.5",
        ],
    );
    // wrong frames would have planned from the wrong start or driven into a wall
    assert_reached(&robot, &r);
    // both bad messages refused, none forwarded
    assert_eq!(robot["bad_sent"], 2);
    assert_eq!(r["rejected_messages"], 2, "{r:#}");
    // stopped odometry: a zero twist within the command timeout (0.5 s) plus a tick of the
    // robot (25 ms of wall time at 10 Hz, 4x), nothing else after it until odometry returned
    let pause = &robot["pause"];
    let zero = pause["first_zero_s"]
        .as_f64()
        .expect("a zero twist in the pause");
    assert!(zero <= 0.5 + 0.025 + 0.05, "zero after {zero} s: {pause:#}");
    assert!(
        zero >= 0.4,
        "zero after {zero} s, before the timeout: {pause:#}"
    );
    assert_eq!(pause["nonzero_after_zero"], 0, "{pause:#}");
}

#[test]
fn a_ros2_robot_that_localizes_itself_is_driven_on_its_own_map_to_odom_and_stopped_without_it() {
    // the robot's odometry drifts as a real wheel base's (v 2 % long, w 5 %, a yaw-rate bias
    // of 0.005 rad/s); its own localization publishes map -> odom on /tf at 5 Hz, beside its
    // odom -> base_link; at tick 150 it falls silent for 1.5 s of wall time (6 s of the
    // robot's, whose clock runs 4x)
    let text = std::fs::read_to_string(launch_file("ros2-base.toml")).unwrap();
    let text = text
        .replace("localization = \"localizer\"", "localization = \"base\"")
        .replace("map_to_odom = [0.0, 0.0, 0.0]", "map_to_odom = \"tf\"");
    assert!(text.contains("localization = \"base\"") && text.contains("map_to_odom = \"tf\""));
    let file = out_dir("ros2-own-tf").with_extension("toml");
    std::fs::create_dir_all(file.parent().unwrap()).unwrap();
    std::fs::write(&file, text).unwrap();
    let (robot, r) = drive(
        "ros2-own-tf",
        &file,
        &[
            "--odometry-error",
            "1.02",
            "1.05",
            "0.005",
            "--tf-rate",
            "5",
            "--tf-pause-at-tick",
            "150",
            "--tf-pause-for",
            "1.5",
        ],
    );
    assert_reached(&robot, &r);
    assert_localized_by(&robot, &r, "base");
    // the silent localization: a zero twist once the newest transform is tf_timeout (1 s,
    // 10 ticks) older than the odometry, nothing but zeros after it until map -> odom returns
    let pause = &robot["tf_pause"];
    let after = pause["first_zero_after_ticks"]
        .as_u64()
        .unwrap_or_else(|| panic!("no zero twist while the transform was missing: {pause:#}"));
    assert!((8..=12).contains(&after), "{pause:#}");
    assert_eq!(pause["nonzero_after_zero"], 0, "{pause:#}");
    assert!(
        robot["transforms_sent"].as_u64().unwrap() > 100,
        "{robot:#}"
    );
}
