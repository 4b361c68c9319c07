//! `launch experiment encounters --quick` (issue 40): a person who never yields meets the
//! robot head-on, across a junction and walking ahead, in aisles of 1.6 and 2.5 m, with and
//! without a cart; each aisle driven alone first. The runs are lockstep, so what they show
//! is what they show every time.

use serde_json::Value;
use std::time::Duration;
use zeronav::{out_dir, root, run};

#[test]
fn people_who_never_yield_are_met_in_aisles_and_the_robot_keeps_out_of_their_way() {
    let out = out_dir("encounters");
    let launch_dir = root().join("launch");
    let (code, stdout, stderr) = run(
        "launch",
        &[
            "experiment",
            "encounters",
            "--quick",
            "--out",
            out.to_str().unwrap(),
            "--launch-dir",
            launch_dir.to_str().unwrap(),
        ],
        Duration::from_secs(300),
    );
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("encounters.json")).unwrap())
            .unwrap();
    let runs = v["runs"].as_array().unwrap();
    // ten encounters, less those whose aisle the robot does not get through alone (the cart
    // just past the junction of the 1.6 m aisle leaves it too little room)
    let left_out = v["left_out_no_way_alone"].as_array().unwrap();
    assert_eq!(runs.len() + left_out.len(), 10, "{v:#}");
    assert!(runs.len() >= 8, "{v:#}");
    for kind in ["head-on", "crossing", "overtaking"] {
        assert!(runs.iter().any(|r| r["kind"] == kind), "{kind}: {v:#}");
    }
    for r in runs {
        // the verdict is made before the run, from the aisle, and said
        assert!(r["room"].is_boolean() && r["room_why"].is_string(), "{r}");
        // issue 40's bar: no collision while the robot stood or moved toward the person
        // where the aisle left it room, and the encounter reached
        assert_eq!(r["avoidable_collision"], false, "{r}");
        assert_eq!(r["outcome"], "reached", "{r}");
        assert!(r["time_lost_s"].as_f64().unwrap() > -1.0, "{r}");
        let name = r["name"].as_str().unwrap();
        assert!(out.join(format!("{name}/report.json")).exists(), "{name}");
    }
    // the person is met, not missed: head-on and across the junction the robot passes within
    // a metre of them, and loses time to it
    for kind in ["head-on", "crossing"] {
        let mine: Vec<&Value> = runs.iter().filter(|r| r["kind"] == kind).collect();
        assert!(
            mine.iter()
                .all(|r| r["min_obstacle_gap_m"].as_f64().unwrap() < 1.0),
            "{kind}: {mine:#?}"
        );
        assert!(
            mine.iter()
                .any(|r| r["time_lost_s"].as_f64().unwrap() > 1.0),
            "{kind}: {mine:#?}"
        );
    }
    assert!(stdout.contains("avoidable collisions"), "{stdout}");
    assert!(out.join("encounters_time_lost.svg").exists());
}
