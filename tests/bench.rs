//! `launch bench latency` runs from a clean checkout and reports every case it promises: a
//! short run (few ticks), checked for shape and sense, not for speed (a shared machine's
//! timings are benchmarked, never asserted).

use serde_json::Value;
use std::time::Duration;
use zeronav::{root, run};

/// `{p50, p99, max}`-style figures of `v`: present, finite, positive and in order.
fn ordered(v: &Value, what: &str, keys: &[&str]) {
    let mut last = 0.0;
    for k in keys {
        let x = v[k]
            .as_f64()
            .unwrap_or_else(|| panic!("{what}.{k} missing in {v}"));
        assert!(x.is_finite() && x > 0.0, "{what}.{k} = {x}");
        assert!(
            x >= last,
            "{what}: {k} = {x} below the quantile before it ({last})"
        );
        last = x;
    }
}

#[test]
fn the_latency_benchmark_reports_every_case_and_the_machine() {
    let launch_dir = root().join("launch");
    let (code, out, err) = run(
        "launch",
        &[
            "bench",
            "latency",
            "--ticks",
            "60",
            "--json",
            "--launch-dir",
            launch_dir.to_str().unwrap(),
        ],
        Duration::from_secs(240),
    );
    assert_eq!(code, 0, "bench latency failed: {err}");
    let v: Value = serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("{e}: {out}"));
    assert_eq!(v["ticks"], 60);
    for case in [
        "adaptive",
        "block",
        "spin",
        "uds",
        "ros2_dds",
        "zenoh",
        "zenoh_tls",
    ] {
        let t = &v["transport"][case];
        ordered(t, case, &["p50", "p90", "p99", "p999", "max"]);
        // every counted round trip, the ticks shared out over the rounds
        assert_eq!(t["count"], 60, "{case}");
        assert!(t["cpu_percent"].as_f64().unwrap() > 0.0, "{case}");
    }
    for side in ["iceoryx2", "uds", "tunnel", "tunnel_tls"] {
        ordered(&v["grid_1m"][side], side, &["p50", "p99"]);
    }
    for stack in ["stack", "stack_viewer", "stack_observed", "stack_rt"] {
        let s = &v[stack];
        ordered(s, stack, &["p50", "p99", "p999", "max"]);
        assert!(
            s["count"].as_u64().unwrap() > 0,
            "{stack}: no tick measured"
        );
        let b = &s["breakdown"];
        for leg in ["odom_delivery", "compute", "cmd_delivery"] {
            ordered(&b[leg], leg, &["p50", "p90", "p99", "p999", "max"]);
        }
        assert!(s["scheduling"]["base"].is_string(), "{stack}: {s}");
        // only the observed case compares the launcher's arrival times with the base's
        assert_eq!(
            s["observer_lag"].is_object(),
            stack == "stack_observed",
            "{s}"
        );
    }
    // a ROS 2 robot behind the bridge: its own round trips, and zeronav's part of them
    let r = &v["stack_ros2"];
    ordered(
        &r["ros_side"],
        "stack_ros2.ros_side",
        &["p50", "p90", "p99", "p999", "max"],
    );
    ordered(
        &r["zeronav_side"],
        "stack_ros2.zeronav_side",
        &["p50", "p99", "p999", "max"],
    );
    assert_eq!(r["ticks"], 60, "{r}");
    let answered = r["ros_side"]["count"].as_u64().unwrap();
    assert_eq!(answered + r["unanswered"].as_u64().unwrap(), 60, "{r}");
    assert!(
        answered >= 30,
        "most odometry answered before the next: {r}"
    );
    let lag = &v["stack_observed"]["observer_lag"];
    assert!(lag["count"].as_u64().unwrap() > 0, "{lag}");
    assert!(lag["p99"].as_f64().unwrap() >= lag["p50"].as_f64().unwrap());
    for when in ["before_stack", "after_stack_rt"] {
        let h = &v["host_stalls"][when];
        let cpus = h["cpus"].as_u64().unwrap();
        assert!(cpus >= 1, "{when}: {h}");
        let lost = h["lost_percent"].as_f64().unwrap();
        assert!((0.0..=100.0).contains(&lost), "{when}: {h}");
        assert!(
            h["per_cpu_second"]["20"].as_f64().unwrap()
                >= h["per_cpu_second"]["100"].as_f64().unwrap()
        );
        // one wake-up per tick of the rate over the probe, on each CPU
        let wakes = h["wake_late_us"]["count"].as_u64().unwrap();
        let per_cpu = (h["seconds"].as_f64().unwrap() * v["rate_hz"].as_f64().unwrap()).round();
        assert_eq!(wakes, per_cpu as u64 * cpus, "{when}: {h}");
    }
    // the human-readable table shows every case, the host line included
    let table = lab::bench::table(&v);
    for line in [
        "adaptive",
        "uds",
        "1,000,000-cell grid delivery",
        "stack_rt (4",
        "stack_observed (4",
        "stack_viewer (4",
        "the launcher had each command later than the base",
        "host, a thread on each",
        "timer wakes late",
    ] {
        assert!(table.contains(line), "{line:?} missing from\n{table}");
    }
}

#[test]
fn the_local_planner_bench_reports_tick_cycle_and_scan_ingest_at_each_size() {
    let (code, out, err) = run(
        "local-planner",
        &["bench", "--json"],
        Duration::from_secs(300),
    );
    assert_eq!(code, 0, "local-planner bench failed: {err}");
    let v: Value = serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("{e}: {out}"));
    for size in ["paper", "dwb", "mppi"] {
        let s = &v[size];
        for part in ["tick", "cycle", "scan_ingest"] {
            ordered(&s[part], &format!("{size}.{part}"), &["p50_us", "p99_us"]);
        }
        // the fields scripts read stay the cycle's
        assert_eq!(s["p50_us"], s["cycle"]["p50_us"], "{s}");
        assert_eq!(s["p99_us"], s["cycle"]["p99_us"], "{s}");
        // a tick is its scan ingest and its cycle, and more
        let p50 = |part: &str| s[part]["p50_us"].as_f64().unwrap();
        assert!(
            p50("tick") >= p50("cycle") && p50("tick") >= p50("scan_ingest"),
            "{s}"
        );
        assert!(s["ticks"].as_u64().unwrap() >= 250, "{s}");
        assert!(s["trajectories"].as_u64().unwrap() > 0, "{s}");
    }
    let trajectories = |size: &str| v[size]["trajectories"].as_u64().unwrap();
    assert!(
        trajectories("paper") < trajectories("dwb") && trajectories("dwb") < trajectories("mppi")
    );
}
