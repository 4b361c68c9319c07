//! The examples of `examples/` do what their headers say.

use std::process::{Command, Stdio};
use std::time::Duration;
use zeronav::{
    assert_clean, example, launch_run, namespace, out_dir, python_env, report, root, run,
    run_with_path, Proc,
};

#[test]
fn the_minimal_base_example_drives_the_stack_to_a_goal() {
    let (ns, out) = (namespace("minimal-base"), out_dir("minimal-base"));
    let file = root().join("examples/minimal-base.toml");
    // a goal on the paper path's first leg: the example ticks in real time, 10 Hz
    let (code, stdout, stderr) = launch_run(&file.to_string_lossy(), &ns, &out, &["--goal", "9,6"]);
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    let r = report(&out);
    assert_eq!(r["outcome"], "reached", "{r}");
    assert_eq!(r["processes"]["base"]["exits"], 0, "{r}");
    assert_clean(&ns);
}

#[test]
fn the_echo_example_prints_the_odometry_of_a_running_stack() {
    let ns = namespace("echo-example");
    let _base = Proc::start(
        "sim-base",
        &["--namespace", &ns, "--rate", "50", "--max-ticks", "2000"],
    );
    let out = Command::new(example("echo_odom"))
        .args(["--namespace", &ns, "--count", "5"])
        .stdin(Stdio::null())
        .output()
        .expect("running echo_odom");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let seqs: Vec<u64> = text
        .lines()
        .map(|l| {
            let seq = l.strip_prefix("seq ").and_then(|r| r.split(' ').next());
            seq.and_then(|s| s.parse().ok())
                .unwrap_or_else(|| panic!("not an odometry line: {l:?}"))
        })
        .collect();
    assert_eq!(seqs.len(), 5, "{text}");
    assert!(seqs.windows(2).all(|w| w[1] > w[0]), "{text}");
    // the base starts at the paper's start, standing still
    assert!(
        text.lines().all(|l| l.contains("x 3.000 y 3.000")),
        "{text}"
    );
    drop(_base);
    std::thread::sleep(Duration::from_millis(100));
}

#[test]
fn the_python_base_drives_the_paper_scenario_and_is_measured_from_its_topics() {
    let python = python_env(
        "base",
        &root().join("examples/python-base/requirements.txt"),
    );
    let (ns, out) = (namespace("python-base"), out_dir("python-base"));
    let file = root().join("examples/python-base/python-base.toml");
    let args: Vec<String> = [
        "run",
        file.to_str().unwrap(),
        "--namespace",
        &ns,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]
    .map(String::from)
    .into();
    let launcher = std::thread::spawn(move || {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        run_with_path("launch", &args, Some(&python), Duration::from_secs(240))
    });
    // a command the base must refuse, sent beside the local planner's once the run is going
    let report_file = out.join("report.json");
    let log = out.join("logs").join("base.log");
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    while !std::fs::read_to_string(&log).is_ok_and(|l| l.contains("ready:")) {
        assert!(
            std::time::Instant::now() < deadline,
            "the Python base never got ready"
        );
        assert!(
            !report_file.exists(),
            "the run ended before the base was ready"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let (code, _, err) = run(
        "topic",
        &["pub", "cmd_vel", "--namespace", &ns, "--", "nan,0,0"],
        Duration::from_secs(30),
    );
    assert_eq!(code, 0, "{err}");
    let (code, stdout, stderr) = launcher.join().unwrap();
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    let r = report(&out);
    assert_eq!(r["outcome"], "reached", "{r}");
    // measured from its own topics: no ground truth, nothing made up for it
    assert_eq!(r["truth"], false, "{r}");
    assert!(
        r["collisions"].is_null() && r["min_clearance_m"].is_null(),
        "{r}"
    );
    assert_eq!(r["sources"]["driven_length_m"], "odometry", "{r}");
    assert_eq!(r["latency_source"], "base", "{r}");
    let ticks = r["ticks"].as_f64().unwrap();
    let latency_count = r["latency_us"]["count"].as_f64().unwrap();
    assert!(
        ticks > 500.0 && (latency_count - ticks).abs() <= 0.02 * ticks,
        "{latency_count} latency samples for {ticks} ticks: {r}"
    );
    let p50 = r["latency_us"]["p50"].as_f64().unwrap();
    assert!(
        p50 > 0.0 && p50 <= r["latency_us"]["p99"].as_f64().unwrap(),
        "{r}"
    );
    assert!(r["rejected_messages"].as_u64().unwrap() >= 1, "{r}");
    // the driven length the launcher integrates from odometry is the one the base integrated
    let log = std::fs::read_to_string(&log).unwrap();
    let own: f64 = log
        .lines()
        .find_map(|l| l.split("driven ").nth(1)?.split(' ').next()?.parse().ok())
        .unwrap_or_else(|| panic!("no driven length in the base's log:\n{log}"));
    let driven = r["driven_length_m"].as_f64().unwrap();
    assert!(
        (driven - own).abs() <= 0.03 * own && own > 30.0,
        "launcher {driven} m, base {own} m"
    );
    // the trajectory is in the picture, one segment per tick
    let svg = std::fs::read_to_string(out.join("run.svg")).unwrap();
    let segments = svg.matches("stroke-linecap=\"round\"").count() as f64;
    assert!(
        segments >= 0.9 * ticks,
        "{segments} segments for {ticks} ticks"
    );
    assert_clean(&ns);
}

#[test]
fn a_base_without_receipts_is_measured_by_the_launcher_observing_cmd_vel() {
    let (ns, out) = (namespace("minimal-observed"), out_dir("minimal-observed"));
    let file = root().join("examples/minimal-base.toml");
    let (code, stdout, stderr) = launch_run(&file.to_string_lossy(), &ns, &out, &["--goal", "9,6"]);
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    let r = report(&out);
    assert_eq!(r["truth"], false, "{r}");
    assert_eq!(r["latency_source"], "launcher", "{r}");
    let ticks = r["ticks"].as_f64().unwrap();
    let count = r["latency_us"]["count"].as_f64().unwrap();
    assert!(
        ticks > 50.0 && (count - ticks).abs() <= 0.02 * ticks,
        "{count} observed commands for {ticks} ticks: {r}"
    );
    assert!(r["driven_length_m"].as_f64().unwrap() > 5.0, "{r}");
    assert!(r["sim_time_s"].as_f64().unwrap() > 5.0, "{r}");
    assert!(
        stdout.contains("observed by the launcher on cmd_vel")
            && stdout.contains("ground truth      none"),
        "{stdout}"
    );
    assert_clean(&ns);
}

#[test]
fn the_python_base_refuses_a_stack_of_another_contract_version_naming_both() {
    let python = python_env(
        "base",
        &root().join("examples/python-base/requirements.txt"),
    );
    let ns = namespace("python-base-contract");
    // a stack of contract v4 as the base finds it: `scan`'s event service, made first and
    // marked with its version, held until the base has looked
    let holder = format!(
        "import iceoryx2 as iox2, sys, time\n\
         iox2.set_log_level_from_env_or(iox2.LogLevel.Error)\n\
         node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)\n\
         v4 = iox2.AttributeSpecifier.new().define(iox2.AttributeKey.new('zeronav.contract'), \
         iox2.AttributeValue.new('4'))\n\
         e = node.service_builder(iox2.ServiceName.new('zeronav/{ns}/scan')).event()\
         .max_listeners(17).max_notifiers(24).max_nodes(32).create_with_attributes(v4)\n\
         print('held', flush=True)\n\
         sys.stdin.read()\n"
    );
    let mut stack = Command::new(python.join("python"))
        .args(["-c", &holder])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("starting the Python holder");
    let mut line = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(stack.stdout.take().unwrap()),
        &mut line,
    )
    .unwrap();
    assert_eq!(line.trim(), "held");
    let base = Command::new(python.join("python"))
        .arg(root().join("examples/python-base/base.py"))
        .args(["--namespace", &ns, "--start", "3,3,0", "--map"])
        .arg(root().join("tests/data/paper/paper.yaml"))
        .stdin(Stdio::null())
        .output()
        .expect("running base.py");
    drop(stack.stdin.take()); // the holder ends
    let _ = stack.wait();
    let err = String::from_utf8_lossy(&base.stderr);
    assert_eq!(base.status.code(), Some(1), "stderr {err}");
    for part in [
        &format!("zeronav/{ns}/scan speaks contract v4"),
        "this base speaks contract v10",
        "shared-types/CHANGELOG.md",
    ] {
        assert!(err.contains(part), "{err:?} does not say {part:?}");
    }
}
