//! People who do not yield (issue 40): in a warehouse aisle 2.5 m wide a cart is parked on the
//! robot's path and a person walks down the aisle at the robot at 0.5 m/s, beside the cart,
//! never giving way. Without yielding the robot, blocked beside the cart, creeps on in the
//! person's line until they meet; with it, the robot gets out of the person's way, waits, and
//! drives on. A collision's report says what was hit and who moved.

use serde_json::Value;
use std::path::PathBuf;
use zeronav::{data, launch_run, namespace, out_dir, report};

/// The aisle's centre line \[m\] (`tests/data/zeronav/aisle.yaml`: walls 0.2 m thick).
const CENTRE_Y: f64 = 1.45;

/// A lockstep run in the aisle from x = 1 m to x = 22 m with a 0.8 x 0.6 m cart on the centre
/// line at x = 11 m and a person of radius 0.25 m walking from x = 21 m to x = 1 m at
/// `walker_speed`, `walker_offset` off the centre line; its report.
fn aisle_run(tag: &str, walker_offset: f64, walker_speed: f64) -> Value {
    run_file(tag, &aisle_launch_text(tag, walker_offset, walker_speed))
}

/// The launch file of [`aisle_run`].
fn aisle_launch_text(tag: &str, walker_offset: f64, walker_speed: f64) -> String {
    let y = CENTRE_Y + walker_offset;
    format!(
        "name = \"{tag}\"\nmap = \"{}\"\nclock = \"lockstep\"\nrate = 10.0\n\
         time_limit_s = 200.0\n\n[scenario]\nstart = [1.0, {CENTRE_Y}, 0.0]\n\
         goal = [22.0, {CENTRE_Y}]\n\n[[scenario.obstacles]]\nshape = \"box\"\n\
         size = [0.8, 0.6]\nstart = [11.0, {CENTRE_Y}]\n\n[[scenario.obstacles]]\n\
         shape = \"circle\"\nradius = 0.25\nstart = [21.0, {y}]\n\
         waypoints = [[1.0, {y}]]\nspeed = {walker_speed}\n",
        data("zeronav/aisle.yaml").display()
    )
}

/// Runs launch file `text` as `tag`: its report, and what the launcher printed.
fn run_file_printing(tag: &str, text: &str) -> (Value, String) {
    let dir: PathBuf = out_dir(&format!("{tag}-file"));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{tag}.toml"));
    std::fs::write(&file, text).unwrap();
    let (ns, out) = (namespace(tag), out_dir(tag));
    let (code, stdout, stderr) = launch_run(&file.to_string_lossy(), &ns, &out, &[]);
    let r = report(&out);
    assert!(r["outcome"].is_string(), "exit {code}\n{stdout}\n{stderr}");
    (r, stdout)
}

fn run_file(tag: &str, text: &str) -> Value {
    run_file_printing(tag, text).0
}

#[test]
fn a_person_walking_at_the_robot_beside_a_parked_cart_is_let_by_and_the_robot_arrives() {
    // the person's line is the one the robot takes around the cart
    let r = aisle_run("aisle-head-on", -0.7, 0.5);
    assert_eq!(r["outcome"], "reached", "{r}");
    assert_eq!(r["collisions"], 0, "{r}");
    assert!(r["collision"].is_null(), "{r}");
    // it got out of the way, and the report says when and of what
    let yields = r["yields"]["events"].as_array().unwrap();
    assert!(!yields.is_empty(), "{r}");
    for y in yields {
        assert!(y["at_s"].as_f64().unwrap() > 0.0, "{y}");
        assert!(y["obstacle_speed_mps"].as_f64().unwrap() > 0.25, "{y}");
        assert!(y["to"].as_str().unwrap().contains("coming at"), "{y}");
    }
    assert!(r["min_obstacle_gap_m"].as_f64().unwrap() > 0.0, "{r}");
}

#[test]
fn a_person_walking_past_the_cart_on_the_other_side_is_passed_too() {
    let r = aisle_run("aisle-other-side", 0.7, 0.5);
    assert_eq!(r["outcome"], "reached", "{r}");
    assert_eq!(r["collisions"], 0, "{r}");
}

#[test]
fn with_yielding_off_the_person_runs_into_the_robot_and_the_report_says_who_moved() {
    // the behaviour the issue found, kept as the case the report's blame is checked on
    let text = format!(
        "{}\n[local_planner.yielding]\nenabled = false\n",
        aisle_launch_text("aisle-no-yield", -0.7, 0.5)
    );
    let (r, stdout) = run_file_printing("aisle-no-yield", &text);
    assert_eq!(r["outcome"], "collision", "{r}");
    let c = &r["collision"];
    assert_eq!(c["with"], "moving_obstacle", "{r}");
    assert!(
        (c["obstacle_speed_mps"].as_f64().unwrap() - 0.5).abs() < 0.01,
        "{r}"
    );
    // it crept on toward the person beside the cart: its share of the blame
    assert_eq!(c["blame"], "moving_toward", "{r}");
    let toward = c["robot_speed_toward_mps"].as_f64().unwrap();
    assert!(toward > 0.05 && toward < 0.5, "{r}");
    let words = c["what_happened"].as_str().unwrap();
    assert!(words.starts_with("the robot, moving toward it at"), "{r}");
    assert!(words.ends_with("met a moving obstacle (0.50 m/s)"), "{r}");
    assert!(r["reason"].as_str().unwrap().contains(words), "{r}");
    assert!(stdout.contains(words), "{stdout}");
    assert_eq!(r["yields"]["count"], 0, "{r}");
}
