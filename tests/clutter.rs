//! `launch experiment clutter`: BARN-style cluttered fields, driven by a Jackal-sized rectangle
//! and its circumscribed circle at 2 m/s through gaps the old lethal inflation (radius plus
//! every margin) closed; each world's map, run and BARN metric written.

use serde_json::Value;
use std::time::Duration;
use zeronav::{out_dir, root, run};

#[test]
fn a_rectangle_and_a_circle_cross_cluttered_fields_without_touching_anything() {
    let out = out_dir("clutter");
    let launch_dir = root().join("launch");
    let (code, stdout, stderr) = run(
        "launch",
        &[
            "experiment",
            "clutter",
            "--pairs",
            "4",
            "--seed",
            "1",
            "--out",
            out.to_str().unwrap(),
            "--launch-dir",
            launch_dir.to_str().unwrap(),
        ],
        Duration::from_secs(180),
    );
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    let robots = ["rectangle-0.42x0.33", "circle-0.27"];
    for robot in robots {
        assert!(stdout.contains(&format!("{robot}: 4 worlds")), "{stdout}");
    }
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("clutter.json")).unwrap()).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 8);
    for r in runs {
        let robot = r["robot"].as_str().unwrap();
        assert!(robots.contains(&robot), "{r}");
        assert_eq!(r["outcome"], "reached", "{r}");
        assert_eq!(r["collisions"], 0, "{r}");
        // a 10 m crossing at up to 2 m/s in 100 s: BARN's metric lies in (1/8, 1/2]
        let metric = r["metric"].as_f64().unwrap();
        assert!(metric > 0.125 && metric <= 0.5, "{r}");
        let world = format!("world{:03}", r["world"].as_u64().unwrap());
        assert!(out.join(format!("{robot}/{world}.yaml")).exists());
        let report: Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(format!("{robot}/{world}/report.json"))).unwrap(),
        )
        .unwrap();
        // the base measured the body it drove: the polygon's, the circle's
        assert!(
            report["min_clearance_m"].as_f64().unwrap() > 0.0,
            "{robot} {world}"
        );
        let footprint = &report["robot"]["footprint"];
        assert_eq!(
            footprint.is_array(),
            robot.starts_with("rectangle"),
            "{report}"
        );
    }
    // tight fields: every path passes closer to an obstacle than the radius and every margin
    // (0.27 + 0.1 + 0.05 m), and some world has no way through at all for a planner that
    // inflates by them as lethal
    for r in runs {
        assert!(r["path_clearance_m"].as_f64().unwrap() < 0.42, "{r}");
    }
    assert!(
        runs.iter().any(|r| r["closed_to_full_inflation"] == true),
        "{runs:?}"
    );
    assert!(out.join("clutter_metric.svg").exists());
}
