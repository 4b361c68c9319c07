//! The viewer: a run recorded as MCAP reads back whole with an independent reader (the `mcap`
//! Python package), replays byte for byte, and reruns to the same commands.

use serde_json::Value;
use shared_types::ipc::Node;
use shared_types::topics::{bytes_of, OdomTopic, OBSERVER_BUFFER};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use zeronav::{
    assert_clean, bin, launch_file, launch_run, live_services, namespace, out_dir, python_env,
    report, root, run, signal,
};

/// Records `launch/FILE` in lockstep into DIR/run.mcap; the report and the recording's path.
fn record(file: &str, name: &str) -> (Value, PathBuf) {
    let (ns, out) = (namespace(name), out_dir(name));
    std::fs::create_dir_all(&out).unwrap();
    let mcap = out.join("run.mcap");
    let (code, stdout, stderr) = launch_run(
        &launch_file(file),
        &ns,
        &out,
        &["--clock", "lockstep", "--record", mcap.to_str().unwrap()],
    );
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    assert!(stdout.contains("recording"), "{stdout}");
    assert_clean(&ns);
    (report(&out), mcap)
}

/// How many ticks the base of the run recorded in `mcap` ran (its log's last line says).
fn ticked(mcap: &Path) -> u64 {
    let log = std::fs::read_to_string(mcap.with_file_name("logs/base.log")).unwrap();
    log.lines()
        .find_map(|l| {
            l.split("stopped after ")
                .nth(1)?
                .split(' ')
                .next()?
                .parse()
                .ok()
        })
        .unwrap_or_else(|| panic!("no tick count in base.log:\n{log}"))
}

/// What the independent reader makes of a recording (tests/viewer/read_mcap.py).
fn read_back(mcap: &Path) -> Value {
    let python = python_env("mcap", &root().join("tests/viewer/requirements.txt"));
    let out = Command::new(python.join("python"))
        .arg(root().join("tests/viewer/read_mcap.py"))
        .arg(mcap)
        .output()
        .expect("running read_mcap.py");
    assert!(
        out.status.success(),
        "read_mcap.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("read_mcap.py prints JSON")
}

#[test]
fn a_recorded_lockstep_run_reads_back_whole_with_an_independent_reader() {
    let (r, mcap) = record("paper-dynamic.toml", "record-dynamic");
    let v = read_back(&mcap);
    let ch = &v["channels"];
    for (topic, schema) in [
        ("/map", "foxglove.Grid"),
        ("/scan", "foxglove.LaserScan"),
        ("/odom", "foxglove.PoseInFrame"),
        ("/tf", "foxglove.FrameTransforms"),
        ("/goal", "foxglove.PoseInFrame"),
        ("/plan", "foxglove.PosesInFrame"),
        ("/plan/raw", "foxglove.PosesInFrame"),
        ("/obstacles", "foxglove.SceneUpdate"),
        ("/local_planner/trajectories", "foxglove.SceneUpdate"),
        ("/log", "foxglove.Log"),
        ("/particles", "foxglove.PosesInFrame"),
        ("/footprint", "foxglove.SceneUpdate"),
    ] {
        assert_eq!(ch[topic]["schema"], schema, "{topic}: {}", ch[topic]);
        assert_eq!(ch[topic]["message_encoding"], "protobuf", "{topic}");
    }
    for topic in ["/cmd_vel", "/latency"] {
        assert_eq!(ch[topic]["message_encoding"], "json", "{topic}");
        assert_eq!(ch[topic]["schema_encoding"], "jsonschema", "{topic}");
    }
    // every topic of the run (nobody changed a parameter or gave an initial pose in it)
    for topic in shared_types::topics::ALL
        .into_iter()
        .filter(|t| !["parameter", "initial_pose"].contains(t))
    {
        let c = &ch[format!("/zeronav/{topic}")];
        assert_eq!(c["message_encoding"], "zeronav.repr_c", "{topic}: {c}");
        assert!(
            c["schema"].as_str().unwrap().starts_with("zeronav::"),
            "{c}"
        );
        assert!(
            c["count"].as_u64().unwrap() > 0,
            "{topic}: nothing recorded"
        );
    }
    // one message per tick, none missing: as many as the base ticked before it was stopped
    // (a few more than the launcher counted when it ended the run)
    let ticked = ticked(&mcap);
    let ticks = r["ticks"].as_u64().unwrap();
    assert!(ticks > 500 && ticked >= ticks, "{ticked} ticked, {r}");
    let odom: Vec<u64> = serde_json::from_value(v["seqs"]["/zeronav/odom"].clone()).unwrap();
    let n = odom.len() as u64;
    assert_eq!(n, ticked, "odometry messages recorded");
    assert_eq!(odom, (0..n).collect::<Vec<_>>(), "odometry");
    let scans: Vec<u64> = serde_json::from_value(v["seqs"]["/zeronav/scan"].clone()).unwrap();
    assert_eq!(scans, odom, "a scan per odometry, with its seq");
    for topic in ["/odom", "/scan"] {
        assert_eq!(ch[topic]["count"], n, "{topic}");
    }
    // the robot's outline with every tenth odometry message, from the first
    assert_eq!(
        ch["/footprint"]["count"],
        n.div_ceil(10),
        "footprints for {n} ticks"
    );
    // odom -> base_link each tick, map -> odom with each estimate (the localizer answers
    // every tick in lockstep), and the identity once, with the first odometry, when it came
    // before the first estimate
    let estimates = ch["/zeronav/localization"]["count"].as_u64().unwrap();
    assert!(estimates + 2 >= n, "{estimates} estimates for {n} ticks");
    let tf = ch["/tf"]["count"].as_u64().unwrap();
    assert!(
        tf == n + estimates || tf == n + estimates + 1,
        "/tf: {tf} for {n} ticks and {estimates} estimates"
    );
    for topic in ["/cmd_vel", "/latency"] {
        let count = ch[topic]["count"].as_u64().unwrap();
        assert!(
            count == n || count + 1 == n,
            "{topic}: {count} for {n} ticks"
        );
    }
    // the grid's cells are map-server's
    let grid = map_server::load("paper").unwrap();
    let mut cells = std::collections::BTreeMap::<String, u64>::new();
    for &c in &grid.cells {
        *cells.entry(c.to_string()).or_default() += 1;
    }
    assert_eq!(v["grid"]["cells"], serde_json::json!(cells));
    assert_eq!(v["grid"]["columns"], grid.info.width);
    assert_eq!(v["grid"]["rows"], grid.info.height);
    assert_eq!(v["grid"]["field"], serde_json::json!(["occupancy", 2]));
    // the first plan is the report's global path; the search's path has more points
    let plans = v["plans"].as_array().unwrap();
    assert_eq!(plans[0], r["global_path"]);
    let planner_log =
        std::fs::read_to_string(mcap.with_file_name("logs/global-planner.log")).unwrap();
    let published = planner_log
        .lines()
        .filter(|l| l.contains(" INFO plan "))
        .count();
    assert_eq!(
        plans.len(),
        published,
        "every plan recorded:\n{planner_log}"
    );
    assert_eq!(
        plans.len() as u64,
        ch["/plan/raw"]["count"].as_u64().unwrap()
    );
    assert!(
        v["raw_plan"].as_array().unwrap().len() >= plans.last().unwrap().as_array().unwrap().len()
    );
    // the frames of REP-105: the odometry and the scan in odom, the robot as odom ->
    // base_link, the localization's map -> odom, everything else on the map
    for (topic, frame) in v["frames"].as_object().unwrap() {
        let expected = match topic.as_str() {
            "/tf" => serde_json::json!([["map", "odom"], ["odom", "base_link"]]),
            "/odom" | "/scan" => serde_json::json!("odom"),
            "/obstacles" => serde_json::json!(["map"]),
            _ => serde_json::json!("map"),
        };
        assert_eq!(frame, &expected, "{topic}");
    }
    assert!(v["frames"]["/particles"].is_string(), "no particles: {v}");
    assert!(
        v["frames"]["/obstacles"].is_array(),
        "no obstacle was tracked: {v}"
    );
    assert!(v["json"]["/latency"]["loop_us"].as_f64().unwrap() > 0.0);
    assert!(v["json"]["/cmd_vel"]["alpha"].is_number());
    assert!(
        v["attachments"]
            .as_array()
            .unwrap()
            .contains(&serde_json::json!("local_planner.toml")),
        "{}",
        v["attachments"]
    );
}

/// The three counts of `launch replay --check`'s first line: "T ticks, C commands compared,
/// D differ".
fn check_counts(stdout: &str) -> [u64; 3] {
    let numbers: Vec<u64> = stdout
        .lines()
        .next()
        .unwrap_or_default()
        .split(", ")
        .filter_map(|part| part.split(' ').next()?.parse().ok())
        .collect();
    numbers
        .try_into()
        .unwrap_or_else(|_| panic!("not a check report: {stdout}"))
}

#[test]
fn a_lockstep_recording_reruns_to_identical_commands_and_a_changed_parameter_shows() {
    let (r, mcap) = record("paper.toml", "record-check");
    let file = mcap.to_str().unwrap();
    let (code, stdout, stderr) = run(
        "launch",
        &["replay", file, "--check"],
        Duration::from_secs(120),
    );
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    // every command the run sent is compared (the base's last odometry may go unanswered)
    let ticks = r["ticks"].as_u64().unwrap();
    let [odometry, compared, differ] = check_counts(&stdout);
    assert_eq!(differ, 0, "{stdout}");
    assert!(
        compared >= ticks && odometry - compared <= 1,
        "{ticks} ticks: {stdout}"
    );
    // and the whole run again, every process, from the launch file and map the recording
    // carries: the same digest at the same tick
    let whole = format!(
        "whole run: rerun identical to the recording (run digest {} at tick {ticks})",
        r["run_digest"].as_str().unwrap()
    );
    assert!(stdout.contains(&whole), "{stdout}");
    // the same inputs with a lower top speed: the commands that went faster now differ
    let config = mcap.with_file_name("config/local_planner.toml");
    let slower = std::fs::read_to_string(&config)
        .unwrap()
        .replace("max_v = 1.0\n", "max_v = 0.8\n");
    assert!(slower.contains("max_v = 0.8"), "{slower}");
    let slower_file = mcap.with_file_name("slower.toml");
    std::fs::write(&slower_file, slower).unwrap();
    let (code, stdout, _) = run(
        "launch",
        &[
            "replay",
            file,
            "--check",
            "--config",
            slower_file.to_str().unwrap(),
        ],
        Duration::from_secs(120),
    );
    assert_eq!(code, 3, "{stdout}");
    assert!(check_counts(&stdout)[2] > 0, "{stdout}");
    assert!(stdout.contains("recorded v 0.8"), "{stdout}");
}

#[test]
fn a_corrupt_recording_is_refused_with_what_is_wrong_and_where() {
    let (_, mcap) = record("paper.toml", "record-corrupt");
    let file = mcap.to_str().unwrap();
    // one odometry message with a NaN position, the file otherwise intact
    let nan = mcap.with_file_name("nan-odom.mcap");
    let python = python_env("mcap", &root().join("tests/viewer/requirements.txt"));
    let rewrite = Command::new(python.join("python"))
        .arg(root().join("tests/viewer/corrupt_odom.py"))
        .args([file, nan.to_str().unwrap(), "100"])
        .output()
        .unwrap();
    assert!(
        rewrite.status.success(),
        "{}",
        String::from_utf8_lossy(&rewrite.stderr)
    );
    let (code, stdout, stderr) = run(
        "launch",
        &["replay", nan.to_str().unwrap(), "--check"],
        Duration::from_secs(120),
    );
    assert_eq!(code, 1, "stdout {stdout}\nstderr {stderr}");
    assert!(
        stderr.contains("refused: /zeronav/odom message 100 (logged at")
            && stderr.contains("pose.x"),
        "{stderr}"
    );
    // bytes flipped in ten places across the file, so inside compressed chunks (most of it;
    // the rest is indexes the reader does not need): refused, naming the file, no panic
    let mut bytes = std::fs::read(&mcap).unwrap();
    let len = bytes.len();
    for k in 1..=10 {
        let at = len * k / 12;
        for b in &mut bytes[at..at + 64] {
            *b ^= 0xa5;
        }
    }
    let flipped = mcap.with_file_name("flipped.mcap");
    std::fs::write(&flipped, &bytes).unwrap();
    for args in [vec!["--check"], vec!["--time-scale", "0"]] {
        let mut all = vec!["replay", flipped.to_str().unwrap()];
        all.extend(args);
        let (code, stdout, stderr) = run("launch", &all, Duration::from_secs(120));
        assert_eq!(code, 1, "{all:?}: stdout {stdout}\nstderr {stderr}");
        // a chunk that no longer decompresses, or a message that decodes to nonsense
        assert!(
            stderr.contains("viewer: error: ")
                && (stderr.contains("flipped.mcap: corrupt")
                    || stderr.contains("flipped.mcap: refused: /zeronav/")),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
fn a_replay_republishes_the_recorded_odometry_byte_for_byte_at_its_pace() {
    let (r, mcap) = record("paper.toml", "record-replay");
    let recorded = viewer::replay::Recording::read(&mcap).unwrap();
    let odom: Vec<&[u8]> = recorded.of("odom").map(|m| m.bytes.as_slice()).collect();
    assert_eq!(odom.len() as u64, ticked(&mcap));
    let ns = namespace("replay");
    let node = Node::new(&ns, "replay-test").unwrap();
    let sub = node
        .subscriber_keeping::<OdomTopic>(OBSERVER_BUFFER)
        .unwrap();
    let mut replay = Command::new(bin("launch"))
        .args(["replay", mcap.to_str().unwrap(), "--namespace", &ns])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let mut got: Vec<Vec<u8>> = Vec::new();
    let status = loop {
        while let Some(s) = sub.receive().unwrap() {
            got.push(bytes_of(s.payload()).to_vec());
        }
        if let Some(status) = replay.try_wait().unwrap() {
            break status;
        }
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the replay never ended"
        );
        // (not `wait`: it hands over only the newest message)
        std::thread::sleep(Duration::from_millis(5));
    };
    while let Some(s) = sub.receive().unwrap() {
        got.push(bytes_of(s.payload()).to_vec());
    }
    assert!(status.success(), "{status}");
    let seqs: Vec<u64> = got
        .iter()
        .map(|b| u64::from_le_bytes(b[..8].try_into().unwrap()))
        .collect();
    assert_eq!(
        got.len(),
        odom.len(),
        "{:?}",
        seqs.windows(2)
            .filter(|w| w[1] != w[0] + 1)
            .collect::<Vec<_>>()
    );
    assert!(
        got.iter().zip(&odom).all(|(a, b)| a.as_slice() == *b),
        "bytes differ"
    );
    // at the recorded pace: as long as the run took on the wall clock, give or take
    assert!(
        started.elapsed().as_secs_f64() >= 0.5 * r["wall_time_s"].as_f64().unwrap(),
        "replayed in {:?}, the run took {} s",
        started.elapsed(),
        r["wall_time_s"]
    );
}

#[test]
fn a_recording_never_overwrites_a_file_and_an_interrupted_run_or_a_killed_viewer_leaves_a_readable_one(
) {
    let (ns, out) = (namespace("record-refused"), out_dir("record-refused"));
    std::fs::create_dir_all(&out).unwrap();
    let existing = out.join("kept.mcap");
    std::fs::write(&existing, b"not mine to overwrite").unwrap();
    let (code, _, stderr) = launch_run(
        &launch_file("paper.toml"),
        &ns,
        &out.join("run"),
        &["--record", existing.to_str().unwrap()],
    );
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("kept.mcap: the file exists; not overwritten"),
        "{stderr}"
    );
    assert_eq!(std::fs::read(&existing).unwrap(), b"not mine to overwrite");
    assert_clean(&ns);
    let (code, _, stderr) = launch_run(
        &launch_file("paper.toml"),
        &ns,
        &out.join("run"),
        &["--foxglove", "localhost"],
    );
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("--foxglove localhost: not HOST:PORT"),
        "{stderr}"
    );
    assert_clean(&ns);

    // SIGINT to a realtime run: the launcher stops the stack, the viewer finishes the file
    let (ns, out) = (namespace("record-sigint"), out_dir("record-sigint"));
    std::fs::create_dir_all(&out).unwrap();
    let mcap = out.join("run.mcap");
    let mut child = Command::new(bin("launch"))
        .args([
            "run",
            &launch_file("paper.toml"),
            "--namespace",
            &ns,
            "--quiet",
        ])
        .arg("--out")
        .arg(out.join("run"))
        .arg("--record")
        .arg(&mcap)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while !live_services(&ns).iter().any(|s| s.ends_with("/truth")) {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    // the base ticks (on a loaded machine its first odometry can take a while), then a
    // second of the run
    let probe = Node::new(&ns, "test-probe").unwrap();
    let odom = probe.subscriber::<OdomTopic>().unwrap();
    assert!(
        odom.wait(Duration::from_secs(60)).unwrap().is_some(),
        "no odometry within 60 s"
    );
    drop((odom, probe));
    std::thread::sleep(Duration::from_secs(1));
    signal(child.id(), 2);
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(3), "aborted: exit 3");
    let v = read_back(&mcap);
    let odom = v["channels"]["/zeronav/odom"]["count"].as_u64().unwrap();
    assert!(odom > 5, "{}", v["channels"]);
    assert_eq!(
        v["seqs"]["/zeronav/odom"].as_array().unwrap().len() as u64,
        odom
    );
    assert_clean(&ns);

    // the viewer itself killed mid-run: the file is readable up to its last flush
    let ns = namespace("record-killed");
    let mcap = out.join("killed.mcap");
    let mut viewer = Command::new(bin("viewer"))
        .args(["--namespace", &ns, "--record", mcap.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut base = Command::new(bin("sim-base"))
        .args(["--namespace", &ns, "--rate", "50", "--max-ticks", "1000"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // past one flush (every 2 s), then SIGKILL: no chance to finish the file
    std::thread::sleep(Duration::from_millis(3500));
    signal(viewer.id(), 9);
    viewer.wait().unwrap();
    signal(base.id(), 15);
    base.wait().unwrap();
    let recording = viewer::replay::Recording::read(&mcap).expect("a killed viewer's file reads");
    let odom = recording.of("odom").count();
    assert!(
        odom >= 50,
        "{odom} odometry messages in the first 2 s at 50 Hz"
    );
    let (code, _, stderr) = run(
        "launch",
        &[
            "replay",
            mcap.to_str().unwrap(),
            "--namespace",
            &ns,
            "--time-scale",
            "0",
        ],
        Duration::from_secs(60),
    );
    assert_eq!(code, 0, "{stderr}");
}

/// A port nothing listens on now, on loopback.
fn free_port() -> u16 {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("binding a loopback port");
    listener.local_addr().unwrap().port()
}

#[test]
fn foxglove_watches_a_run_live_and_its_goal_and_parameter_changes_are_checked_and_applied() {
    let (ns, out) = (namespace("foxglove-live"), out_dir("foxglove-live"));
    // the client's venv first: made on a fresh machine it takes longer than the run would wait
    let python = python_env(
        "foxglove",
        &root().join("tests/viewer/live-requirements.txt"),
    );
    let port = free_port();
    let address = format!("127.0.0.1:{port}");
    let mut launch = Command::new(bin("launch"))
        .args([
            "run",
            &launch_file("paper.toml"),
            "--namespace",
            &ns,
            "--quiet",
        ])
        .args(["--time-scale", "2", "--foxglove", &address])
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // a goal outside the map first (refused), then one behind the robot, off the paper's path
    let client = Command::new(python.join("python"))
        .arg(root().join("tests/viewer/foxglove_client.py"))
        .args([&port.to_string(), "8", "100,100", "2,8"])
        .output()
        .expect("running foxglove_client.py");
    let status = launch.wait().unwrap();
    let mut stderr = String::new();
    std::io::Read::read_to_string(launch.stderr.as_mut().unwrap(), &mut stderr).unwrap();
    assert!(
        client.status.success(),
        "foxglove_client.py: {}",
        String::from_utf8_lossy(&client.stderr)
    );
    let v: Value = serde_json::from_slice(&client.stdout).expect("the client prints JSON");
    assert_eq!(v["name"], format!("zeronav {ns}"));
    assert!(
        v["capabilities"]
            .as_array()
            .unwrap()
            .contains(&"clientPublish".into()),
        "{v}"
    );
    for (topic, schema) in [
        ("/map", "foxglove.Grid"),
        ("/scan", "foxglove.LaserScan"),
        ("/odom", "foxglove.PoseInFrame"),
        ("/tf", "foxglove.FrameTransforms"),
        ("/plan", "foxglove.PosesInFrame"),
        ("/log", "foxglove.Log"),
    ] {
        assert_eq!(v["channels"][topic], schema, "{topic}: {}", v["channels"]);
    }
    assert!(
        v["channels"]
            .as_object()
            .unwrap()
            .keys()
            .all(|t| !t.starts_with("/zeronav/")),
        "zeronav's own bytes are for recordings: {}",
        v["channels"]
    );
    for topic in ["/odom", "/map", "/scan", "/tf", "/cmd_vel", "/latency"] {
        assert!(
            v["received"][topic].as_u64().unwrap_or(0) > 0,
            "{topic}: {v}"
        );
    }
    let logs = v["logs"].to_string();
    assert!(
        logs.contains("refused: (100.00, 100.00) is outside the map"),
        "{logs}"
    );
    // parameters: listed, a bad value refused with its reason, a good one applied live
    let all = &v["parameters"]["get"];
    assert_eq!(all["local_planner.max_v"], 1.0, "{all}");
    assert!(all["local_planner.alpha"].is_number(), "{all}");
    assert_eq!(v["parameters"]["set"]["local_planner.max_v"], 0.4, "{v}");
    assert!(
        logs.contains("local_planner.max_v = -1 refused: max_v must be a finite number > 0"),
        "{logs}"
    );
    assert!(
        logs.contains("max_v = 0.4"),
        "the local planner's answer: {logs}"
    );
    let after: Vec<f64> = serde_json::from_value(v["v_after_set"].clone()).unwrap();
    assert!(after.len() > 10, "{v}");
    assert!(
        after.iter().all(|&v_x| v_x <= 0.4 + 1e-9),
        "faster than 0.4 m/s: {after:?}"
    );
    // the weights the commands carry follow alpha: 0.4 adapted by at most a half before,
    // 2.0 adapted by at most a half after
    let alpha = |k: &str| -> Vec<f64> { serde_json::from_value(v[k].clone()).unwrap() };
    assert!(
        alpha("alpha_before_set").iter().all(|&a| a <= 0.6 + 1e-6),
        "{v}"
    );
    let after = alpha("alpha_after_set");
    assert!(
        !after.is_empty() && after.iter().all(|&a| a >= 1.0 - 1e-6),
        "{after:?}"
    );
    // the robot went to the clicked goal, not to the launch file's (28, 20), 33 m away
    assert_eq!(status.code(), Some(0), "{stderr}");
    let r = report(&out);
    assert_eq!(r["outcome"], "reached", "{r}");
    let at: Vec<f64> = serde_json::from_value(r["final_pose"].clone()).unwrap();
    assert!(
        (at[0] - 2.0).hypot(at[1] - 8.0) < 0.5,
        "ended at ({:.2}, {:.2}), not at (2, 8)",
        at[0],
        at[1]
    );
    let log = std::fs::read_to_string(out.join("logs/viewer.log")).unwrap();
    assert!(log.contains("from Foxglove: (2.00, 8.00)"), "{log}");
    assert_clean(&ns);
}
