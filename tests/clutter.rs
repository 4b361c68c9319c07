//! `launch experiment clutter`: BARN-style cluttered fields, driven by a round robot the size
//! of a small AMR at 2 m/s through gaps the old lethal inflation (radius plus every margin)
//! closed; each world's map, run and BARN metric written.

use serde_json::Value;
use std::time::Duration;
use zeronav::{out_dir, root, run};

#[test]
fn the_round_robot_crosses_cluttered_fields_without_touching_anything() {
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
    assert!(stdout.contains("circle-0.27: 4 worlds"), "{stdout}");
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("clutter.json")).unwrap()).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 4);
    for r in runs {
        assert_eq!(r["outcome"], "reached", "{r}");
        assert_eq!(r["collisions"], 0, "{r}");
        // a 10 m crossing at up to 2 m/s in 100 s: BARN's metric lies in (1/8, 1/2]
        let metric = r["metric"].as_f64().unwrap();
        assert!(metric > 0.125 && metric <= 0.5, "{r}");
        let world = format!("world{:03}", r["world"].as_u64().unwrap());
        assert!(out.join(format!("circle-0.27/{world}.yaml")).exists());
        assert!(out
            .join(format!("circle-0.27/{world}/report.json"))
            .exists());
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
