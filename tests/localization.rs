//! The robot on the map when its base's odometry drifts as a real wheel base's does
//! (`[base.odometry_error]` of sim-base): what the stack does without a localizer.

use zeronav::{launch_file, launch_run, namespace, out_dir, report};

/// The odometry error of a real wheel base without a gyro: 2 % on the wheels' travel, 5 % on
/// their rotation, a heading drift of 0.29 deg/s, and per-tick noise.
const REAL_WHEELS: &str = "
[base.odometry_error]
v_scale = 0.02
w_scale = 0.05
yaw_rate_bias = 0.005
alpha = [0.02, 0.02, 0.02, 0.02]
seed = 1
";

#[test]
fn with_odometry_that_drifts_and_no_localizer_the_robot_ends_far_from_its_goal() {
    let dir = out_dir("drifting-odometry-launch");
    std::fs::create_dir_all(&dir).unwrap();
    let paper = std::fs::read_to_string(launch_file("paper.toml")).unwrap();
    let file = dir.join("drifting.toml");
    std::fs::write(&file, format!("{paper}{REAL_WHEELS}")).unwrap();
    let (ns, out) = (namespace("drifting-odometry"), out_dir("drifting-odometry"));
    let (_, stdout, stderr) =
        launch_run(&file.to_string_lossy(), &ns, &out, &["--clock", "lockstep"]);
    let r = report(&out);
    assert!(r["outcome"].is_string(), "{stdout}\n{stderr}");
    // the base believed its odometry; the truth says where it went
    let error = r["odometry_error_m"]
        .as_f64()
        .expect("a simulated base's odometry error");
    assert!(error > 0.5, "the odometry is only {error} m off: {r}");
    // and the robot does not truly get there: the run ends without the goal (stuck, or no
    // path once scans taken from the wrong pose mark obstacles around it), or reports the
    // goal reached where the robot is not (lockstep with such obstacles does not repeat
    // itself exactly, #42, so which of them varies)
    let [x, y] = [
        r["final_pose"][0].as_f64().unwrap(),
        r["final_pose"][1].as_f64().unwrap(),
    ];
    let from_goal = (x - 28.0).hypot(y - 20.0);
    assert!(
        r["outcome"] != "reached" || from_goal > 0.5,
        "the robot reached the goal ({from_goal} m from it) on odometry {error} m off: {r}"
    );
}
