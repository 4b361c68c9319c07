//! The robot on the map when its base's odometry drifts as a real wheel base's does
//! (`[base.odometry_error]` of sim-base): with the localizer it reaches its goals; with the
//! odometry taken as the map it does not.

use zeronav::{launch_file, launch_run, namespace, out_dir, report, robustness};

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

/// Runs shipped launch file `name` in lockstep with [`REAL_WHEELS`] and `localization`
/// (the shipped files say `localizer`); the report.
fn run_drifting(name: &str, localization: &str) -> serde_json::Value {
    run_drifting_with(name, localization, &[])
}

/// [`run_drifting`], sim-base given `base_args` too.
fn run_drifting_with(name: &str, localization: &str, base_args: &[&str]) -> serde_json::Value {
    let tag = format!(
        "drifting-{}-{localization}{}",
        name.trim_end_matches(".toml"),
        if base_args.is_empty() { "" } else { "-args" }
    );
    let dir = out_dir(&format!("{tag}-launch"));
    std::fs::create_dir_all(&dir).unwrap();
    let shipped = std::fs::read_to_string(launch_file(name)).unwrap();
    let line = "localization = \"localizer\"";
    assert!(shipped.contains(line), "{name} does not say {line}");
    let mut text = shipped.replace(line, &format!("localization = \"{localization}\""));
    if !base_args.is_empty() {
        let base = "command = \"sim-base\"";
        assert!(text.contains(base), "{name} does not run sim-base");
        text = text.replacen(base, &format!("{base}\nargs = {base_args:?}"), 1);
    }
    let file = dir.join(name);
    std::fs::write(&file, format!("{text}{REAL_WHEELS}")).unwrap();
    let (ns, out) = (namespace(&tag), out_dir(&tag));
    let (_, stdout, stderr) =
        launch_run(&file.to_string_lossy(), &ns, &out, &["--clock", "lockstep"]);
    let r = report(&out);
    assert!(r["outcome"].is_string(), "{stdout}\n{stderr}");
    r
}

/// Checks that the robot truly reached the goal `(gx, gy)` on odometry that drifted, with no
/// collision and the localization within issue #38's bounds (p95 <= 0.05 m, max <= 0.15 m).
fn assert_localized_to_the_goal(r: &serde_json::Value, (gx, gy): (f64, f64)) {
    assert_eq!(r["outcome"], "reached", "{r}");
    assert_eq!(r["collisions"], 0, "{r}");
    let [x, y] = [
        r["final_pose"][0].as_f64().unwrap(),
        r["final_pose"][1].as_f64().unwrap(),
    ];
    // the truth, within the goal tolerance (0.25 m) and the robot's braking
    let from_goal = (x - gx).hypot(y - gy);
    assert!(from_goal < 0.5, "truly {from_goal} m from the goal: {r}");
    let l = &r["localization"];
    assert_eq!(l["source"], "localizer");
    let drift = l["odometry_error_m"].as_f64().unwrap();
    assert!(drift > 0.5, "the odometry drifted only {drift} m: {l}");
    let (p95, max) = (
        l["error_m"]["p95"].as_f64().unwrap(),
        l["error_m"]["max"].as_f64().unwrap(),
    );
    eprintln!("localization error p95 {p95:.3} m, max {max:.3} m; odometry {drift:.2} m off");
    assert!(p95 <= 0.05 && max <= 0.15, "{l}");
    assert_eq!(l["final_state"], "tracking", "{l}");
}

#[test]
fn with_odometry_that_drifts_the_localizer_brings_the_robot_to_the_paper_goal() {
    let r = run_drifting("paper.toml", "localizer");
    assert_localized_to_the_goal(&r, (28.0, 20.0));
}

#[test]
fn with_odometry_that_drifts_the_localizer_brings_the_robot_through_the_moving_obstacles() {
    let r = run_drifting("paper-dynamic.toml", "localizer");
    assert_localized_to_the_goal(&r, (28.0, 20.0));
}

#[test]
fn with_odometry_that_drifts_the_localizer_brings_the_robot_through_the_crowd() {
    // a walker, a parked box and one pacing across the way: the box is marked and planned
    // around on the map the estimate puts the scans on
    let r = run_drifting("crowd.toml", "localizer");
    assert_localized_to_the_goal(&r, (28.0, 20.0));
    assert!(r["replans"]["count"].as_u64().unwrap() > 0, "{r}");
}

#[test]
fn with_odometry_that_drifts_taken_as_the_map_the_robot_ends_far_from_its_goal() {
    let r = run_drifting("paper.toml", "odometry");
    assert_eq!(r["localization"]["source"], "odometry");
    assert_eq!(
        r["localization"]["error_m"]["p95"]
            .as_f64()
            .map(|e| e > 0.5),
        Some(true),
        "{r}"
    );
    // the base believed its odometry; the truth says where it went
    let error = r["odometry_error_m"]
        .as_f64()
        .expect("a simulated base's odometry error");
    assert!(error > 0.5, "the odometry is only {error} m off: {r}");
    // and the robot does not truly get there: the run ends without the goal (stuck, or no
    // path once scans taken from the wrong pose mark obstacles around it), or reports the
    // goal reached where the robot is not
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

#[test]
fn a_robot_carried_off_mid_run_is_noticed_found_again_and_brought_to_the_goal() {
    // 20 s into the paper run the robot (near (11, 8.6)) is set down 2.9 m away, at
    // (10.4, 5.8), its odometry unaware
    let kidnap_s = 20.0;
    let r = run_drifting_with("paper.toml", "localizer", &["--kidnap", "20,10.4,5.8,0.9"]);
    let l = &r["localization"];
    let lost_at = l["lost_at_s"][0]
        .as_f64()
        .unwrap_or_else(|| panic!("never lost: {l}"));
    eprintln!(
        "kidnapped at {kidnap_s} s: lost at {lost_at:.1} s; {}",
        r["outcome"]
    );
    // issue #38: detected within 2 s
    assert!(
        lost_at > kidnap_s && lost_at - kidnap_s <= 2.0,
        "lost at {lost_at} s: {l}"
    );
    // never driven into a wall; relocalized and on to the goal, which it truly reaches
    assert_eq!(r["collisions"], 0, "{r}");
    assert_eq!(r["outcome"], "reached", "{r}");
    let [x, y] = [
        r["final_pose"][0].as_f64().unwrap(),
        r["final_pose"][1].as_f64().unwrap(),
    ];
    assert!((x - 28.0).hypot(y - 20.0) < 0.5, "truly at ({x}, {y}): {r}");
    assert_eq!(l["final_state"], "tracking", "{l}");
}

#[test]
fn with_odometry_that_drifts_parked_boxes_and_random_pairs_on_two_ros_maps_are_reached() {
    // `launch experiment robustness --drifting-odometry`: the paper path with a box every
    // 1.5 m in turn, and on depot and tb3_sandbox random pairs with and without a box on the
    // path, every run with a real wheel base's odometry and the localizer
    let v = robustness("robustness-drifting", 4, 1, &["--drifting-odometry"]);
    let sets = v["sets"].as_array().unwrap();
    assert_eq!(sets.len(), 5, "{v}");
    for set in sets {
        let (name, runs) = (&set["name"], set["runs"].as_array().unwrap());
        assert!(runs.len() >= 4, "{name}: {} runs", runs.len());
        assert_eq!(set["collisions"], 0, "{name}: {set}");
        for r in runs {
            assert_eq!(r["outcome"], "reached", "{name}: {r}");
            let e = &r["localization_error_m"];
            let (p95, max) = (e["p95"].as_f64().unwrap(), e["max"].as_f64().unwrap());
            // issue #38's bounds
            assert!(p95 <= 0.05 && max <= 0.15, "{name}: {r}");
            assert!(r["odometry_error_m"].as_f64().unwrap() > 0.0, "{name}: {r}");
        }
    }
}
