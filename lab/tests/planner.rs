//! The global planner on map files (`lab plan`, `scen`, `compare`): outputs, exit codes and
//! errors.

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_lab"))
        .args(args)
        .output()
        .expect("run lab");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn data(rel: &str) -> String {
    format!("{}/../tests/data/{rel}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn plan_prints_one_json_line() {
    let (code, out, err) = run(&[
        "plan", "--map", "paper", "--start", "3,3", "--goal", "28,20", "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().count(), 1);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in [
        "found",
        "length_m",
        "points",
        "turning_points",
        "turning_angle_deg",
        "expansions",
        "time_us",
        "path",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {out}");
    }
    assert_eq!(v["found"], true);
    let path = v["path"].as_array().unwrap();
    assert_eq!(path.len() as u64, v["points"].as_u64().unwrap());
    assert_eq!(path[0], serde_json::json!([3.0, 3.0]));
    assert_eq!(path[path.len() - 1], serde_json::json!([28.0, 20.0]));
}

#[test]
fn unreachable_goal_exits_2_with_a_reason() {
    let dir = std::env::temp_dir().join(format!("zeronav-gp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let map = dir.join("walled.map");
    // the right half is sealed off
    std::fs::write(
        &map,
        "type octile\nheight 3\nwidth 5\nmap\n..@..\n..@..\n..@..\n",
    )
    .unwrap();
    let (code, out, _) = run(&[
        "plan",
        "--map",
        map.to_str().unwrap(),
        "--start",
        "0.5,0.5",
        "--goal",
        "4.5,2.5",
        "--json",
    ]);
    assert_eq!(code, 2);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["found"], false);
    assert!(v["reason"].as_str().unwrap().contains("no path"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn invalid_inputs_exit_1_with_a_clear_message() {
    for (args, expected) in [
        (
            vec!["--start", "-5,3", "--goal", "28,20"],
            "start (-5, 3) is outside the map",
        ),
        (
            vec!["--start", "3,3", "--goal", "28,40"],
            "goal (28, 40) is outside the map",
        ),
        (
            vec!["--start", "0,0", "--goal", "28,20"],
            "start (0, 0) is in an obstacle",
        ),
        (
            vec!["--start", "3,3", "--goal", "14,5"],
            "goal (14, 5) is in an obstacle",
        ),
        (
            vec!["--start", "3;3", "--goal", "28,20"],
            "--start must be X,Y",
        ),
    ] {
        let mut all = vec!["plan", "--map", "paper"];
        all.extend(args);
        let (code, out, err) = run(&all);
        assert_eq!(code, 1, "{all:?}: {out} {err}");
        assert!(
            err.contains(expected),
            "{all:?}: expected {expected:?} in {err:?}"
        );
        assert!(!err.contains("panicked"));
    }
    let (code, _, err) = run(&[
        "plan",
        "--map",
        "/nonexistent.yaml",
        "--start",
        "1,1",
        "--goal",
        "2,2",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("/nonexistent.yaml"), "{err}");
}

#[test]
fn scen_summarises_a_scenario_file() {
    let (code, out, err) = run(&[
        "scen",
        "--map",
        &data("movingai/dao/den201d.map"),
        "--scen",
        &data("movingai/dao/den201d.map.scen"),
        "--planner",
        "traditional",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in [
        "problems",
        "solved",
        "max_abs_error",
        "max_excess",
        "mean_length_ratio",
        "total_ms",
        "mean_us",
        "mean_expansions",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["problems"], 100);
    assert_eq!(v["solved"], 100);
    assert!(v["max_abs_error"].as_f64().unwrap() < 1e-4);
    // old-style file, space separated, CRLF-free; and a bucket filter
    let (code, out, err) = run(&[
        "scen",
        "--map",
        &data("movingai/bg512/AR0011SR.map"),
        "--scen",
        &data("movingai/bg512/AR0011SR.map.scen"),
        "--planner",
        "traditional",
        "--min-bucket",
        "40",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["problems"].as_u64().unwrap() > 0);
    assert!(v["max_abs_error"].as_f64().unwrap() < 0.01);
}

#[test]
fn compare_prints_tables_1_and_2() {
    let (code, out, err) = run(&[
        "compare", "--map", "paper", "--start", "3,3", "--goal", "28,20",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("Table I") && out.contains("Table II"), "{out}");
    assert!(out.contains("traditional A*") && out.contains("after optimisation"));
}
