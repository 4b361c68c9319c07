//! `launch experiment sweep --quick` runs on every shipped map and writes a sweep.json whose
//! every number is finite, with a verdict for each claim, pooled and per map: Tables I and II
//! through the planner, Table V and Fig. 8 through the whole stack; a second sweep with the
//! same seed gives the same Table V and Fig. 8.

use serde_json::Value;
use std::time::Duration;
use zeronav::{out_dir, root, run};

/// Every number in `v` is finite (JSON has no NaN, but a writer could put null where a number
/// was NaN: those are counted, and only allowed where a map had no problems).
fn numbers(v: &Value, path: &str, nulls: &mut Vec<String>) {
    match v {
        Value::Number(n) => assert!(n.as_f64().is_some_and(f64::is_finite), "{path}: {n}"),
        Value::Null => nulls.push(path.to_string()),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| numbers(x, &format!("{path}[{i}]"), nulls)),
        Value::Object(o) => o
            .iter()
            .for_each(|(k, x)| numbers(x, &format!("{path}.{k}"), nulls)),
        _ => {}
    }
}

/// `launch experiment sweep --quick` into a fresh directory named after `name`: its folder,
/// its sweep.json and what it printed.
fn quick_sweep(name: &str) -> (std::path::PathBuf, Value, String) {
    let out = out_dir(name);
    let launch_dir = root().join("launch");
    let (code, stdout, stderr) = run(
        "launch",
        &[
            "experiment",
            "sweep",
            "--quick",
            "--out",
            out.to_str().unwrap(),
            "--launch-dir",
            launch_dir.to_str().unwrap(),
        ],
        Duration::from_secs(120),
    );
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    (out, v, stdout)
}

#[test]
fn the_quick_sweep_covers_every_map_with_finite_figures_a_verdict_per_claim_and_repeats() {
    let (out, v, stdout) = quick_sweep("sweep");
    let maps = v["maps"].as_array().unwrap();
    // the MovingAI maps with a scenario file and the four ROS maps of obstacles
    assert_eq!(maps.len(), 14, "{maps:?}");
    let mut nulls = Vec::new();
    numbers(&v, "sweep", &mut nulls);
    for m in maps {
        let n = m["problems"].as_u64().unwrap();
        assert!(n <= 3, "{m}");
        if n > 0 {
            for r in v["ratios"].as_array().unwrap() {
                let d = &m["ratios"][r["key"].as_str().unwrap()];
                let shares = &d["shares"];
                let total: f64 = ["better", "equal", "worse"]
                    .iter()
                    .map(|k| shares[k].as_f64().unwrap())
                    .sum();
                assert!((total - 1.0).abs() < 1e-9, "{d}");
                if d["ratios"].as_u64().unwrap() > 0 {
                    let (lo, med, hi) = (
                        d["ci95"][0].as_f64().unwrap(),
                        d["median"].as_f64().unwrap(),
                        d["ci95"][1].as_f64().unwrap(),
                    );
                    assert!(lo <= med && med <= hi, "{d}");
                }
            }
        }
    }
    // nulls only where there was nothing to measure
    let t5_maps = v["table5"]["maps"].as_array().unwrap();
    for path in &nulls {
        let empty = maps
            .iter()
            .enumerate()
            .any(|(i, m)| path.starts_with(&format!("sweep.maps[{i}]")) && m["problems"] == 0)
            || t5_maps.iter().enumerate().any(|(i, m)| {
                path.starts_with(&format!("sweep.table5.maps[{i}]")) && m["pairs"] == 0
            });
        assert!(
            empty
                || path.ends_with("median")
                || path.ends_with("q1")
                || path.ends_with("q3")
                || path.ends_with("ci95"),
            "null at {path}"
        );
    }
    // Table V: the paper map and the four ROS maps, the same pairs for both variants
    assert_eq!(t5_maps.len(), 5, "{t5_maps:?}");
    assert_eq!(t5_maps[0]["name"], "paper");
    let mut runs = 0;
    for m in t5_maps {
        let pairs = m["pairs"].as_u64().unwrap();
        assert!(pairs <= 3, "{m}");
        for variant in ["fusion", "smoothed"] {
            assert_eq!(m[variant]["runs"], pairs, "{m}");
        }
        for run in m["runs"].as_array().unwrap() {
            for variant in ["fusion", "smoothed"] {
                assert!(run[variant]["outcome"].is_string(), "{run}");
            }
            runs += 1;
        }
        for d in m["differences"].as_object().unwrap().values() {
            if let (Some(lo), Some(med), Some(hi)) = (
                d["ci95"][0].as_f64(),
                d["median"].as_f64(),
                d["ci95"][1].as_f64(),
            ) {
                assert!(lo <= med && med <= hi, "{d}");
            }
        }
    }
    assert!(runs >= 9, "Table V drove {runs} pairs");
    // Fig. 8: every trap driven by both goal-only variants
    let traps = v["fig8"]["traps"].as_array().unwrap();
    assert_eq!(traps.len(), 2);
    for t in traps {
        for variant in ["classic", "adaptive"] {
            assert!(t[variant]["escaped"].is_boolean(), "{t}");
            assert!(
                t[variant]["distance_to_goal_m"].as_f64().unwrap() >= 0.0,
                "{t}"
            );
        }
    }
    for file in [
        "table5_length_difference",
        "table5_turning_difference",
        "fig8_distance_to_goal",
    ] {
        let svg = std::fs::read_to_string(out.join(format!("{file}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{file}: {svg}");
    }
    assert!(
        v["pooled"]["problems"].as_u64().unwrap() >= 30,
        "{}",
        v["pooled"]
    );
    // a box plot per ratio, a box per map with problems and one pooled
    for r in v["ratios"].as_array().unwrap() {
        let svg = std::fs::read_to_string(out.join(format!("{}.svg", r["key"].as_str().unwrap())))
            .unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("pooled (n = "),
            "{svg}"
        );
    }
    let claims = v["claims"].as_array().unwrap();
    // Tables I and II (5), Table V (3), Fig. 8 (1)
    assert_eq!(claims.len(), 9);
    for c in claims {
        let verdict = c["verdict"].as_str().unwrap();
        assert!(
            ["holds", "does not hold", "inconclusive"].contains(&verdict),
            "{c}"
        );
        assert!(stdout.contains(c["claim"].as_str().unwrap()), "{stdout}");
    }
    // Table V and Fig. 8 drive the whole stack in lockstep: every run repeats bit for bit, so
    // a second sweep with the same seed gives the same runs and the same intervals
    let (_, again, _) = quick_sweep("sweep-again");
    assert_eq!(v["table5"], again["table5"]);
    assert_eq!(v["fig8"], again["fig8"]);
}
