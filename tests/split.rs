//! A run split across two domains (`launch/split.toml`: base and local planner in `robot`,
//! map server and global planner in `server`) joined by iceoryx2's tunnel over Zenoh. Every
//! run is inside `launch netns` (a network namespace with only loopback): Zenoh's traffic
//! cannot leave the machine.

use serde_json::Value;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use zeronav::*;

/// `launch netns -- launch run launch/split.toml ...`, started.
fn start_split(ns: &str, out: &std::path::Path, extra: &[&str]) -> std::process::Child {
    let _ = std::fs::remove_dir_all(out);
    Command::new(bin("launch"))
        .args(["netns", "--"])
        .arg(bin("launch"))
        .args([
            "run",
            &launch_file("split.toml"),
            "--namespace",
            ns,
            "--quiet",
        ])
        .arg("--out")
        .arg(out)
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("launch netns")
}

/// Waits for the run (with a watchdog) and returns its report.
fn finish(child: std::process::Child, out: &std::path::Path) -> Value {
    let deadline = Instant::now() + Duration::from_secs(240);
    let mut child = child;
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("the split run did not finish within 240 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let output = child.wait_with_output().unwrap();
    assert!(
        output.status.success(),
        "launch run split.toml: {}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    report(out)
}

/// The publish-subscribe services of `ns` that `topic list` shows in `domain`.
fn topics_in(domain: &str, ns: &str) -> Vec<String> {
    let (code, out, err) = run(
        "topic",
        &["list", "--domain", domain, "--namespace", ns],
        Duration::from_secs(20),
    );
    assert_eq!(code, 0, "topic list --domain {domain}: {err}");
    let prefix = format!("zeronav/{ns}/");
    out.lines()
        .filter_map(|l| l.strip_prefix(&prefix).map(str::to_string))
        .collect()
}

/// Nothing of the run is left in any of its domains.
fn assert_clean_everywhere(ns: &str) {
    assert_clean(ns);
    for domain in ["robot", "server"] {
        assert_eq!(
            topics_in(domain, ns),
            Vec::<String>::new(),
            "left in {domain}"
        );
    }
}

/// The goal is reached, and the report says what crossed: the map and the plan to the
/// robot, the goal and the odometry to the server, the plan's delivery measured.
fn assert_split_run(r: &Value) {
    assert_eq!(r["outcome"], "reached", "{r:#}");
    let robot = &r["domains"]["robot"];
    let server = &r["domains"]["server"];
    assert_eq!(
        robot["processes"],
        serde_json::json!(["base", "local-planner", "localizer"])
    );
    assert_eq!(
        server["processes"],
        serde_json::json!(["global-planner", "map-server"])
    );
    assert_eq!(robot["holds_the_base"], true);
    let received = |d: &Value, topic: &str| d["tunnel"]["topics"][topic]["received"].clone();
    // the paper map is 32 x 24 cells of one byte
    assert!(
        received(robot, "map")["messages"].as_u64().unwrap() >= 1,
        "{robot:#}"
    );
    assert!(
        received(robot, "map")["bytes"].as_u64().unwrap() >= 32 * 24,
        "{robot:#}"
    );
    assert!(
        received(robot, "plan")["messages"].as_u64().unwrap() >= 1,
        "{robot:#}"
    );
    assert!(
        received(server, "goal")["messages"].as_u64().unwrap() >= 1,
        "{server:#}"
    );
    // split.toml lets the odometry cross ten times a second, the newest each time
    let ticks = r["ticks"].as_u64().unwrap();
    let odom = received(server, "odom")["messages"].as_u64().unwrap();
    let wall_s = r["wall_time_s"].as_f64().unwrap();
    assert!(
        odom >= 1 && (odom as f64) <= wall_s * 10.0 + 5.0 && odom < ticks,
        "{odom} odometry messages crossed in {wall_s} s ({ticks} ticks)"
    );
    let coalesced = robot["tunnel"]["topics"]["odom"]["coalesced"]
        .as_u64()
        .unwrap();
    assert!(coalesced > 0, "{robot:#}");
    let delivery = &robot["tunnel"]["plan_delivery_us"];
    assert!(delivery["count"].as_u64().unwrap() >= 1, "{delivery}");
    assert!(delivery["p50"].as_f64().unwrap() > 0.0, "{delivery}");
    // the loop itself never crossed: it is measured on the robot side, every tick
    assert!(r["latency_us"]["count"].as_u64().unwrap() > 300, "{r:#}");
    assert!(robot["tunnel"]["topics"]["cmd_vel"].is_null(), "{robot:#}");
}

#[test]
fn a_split_run_reaches_the_goal_in_lockstep_with_the_map_and_plan_across_the_tunnel() {
    let (ns, out) = (namespace("split-lockstep"), out_dir("split-lockstep"));
    let r = finish(start_split(&ns, &out, &["--clock", "lockstep"]), &out);
    assert_split_run(&r);
    assert_clean_everywhere(&ns);
    // a lockstep run keeps the CPUs busy: its tunnels run at a niceness, not SCHED_IDLE
    for domain in ["robot", "server"] {
        assert_tunnel_scheduled(&out, domain, "at niceness 10");
    }
}

/// The tunnel of `domain` said it was scheduled `how` (`at SCHED_IDLE`, `at niceness 10`).
fn assert_tunnel_scheduled(out: &std::path::Path, domain: &str, how: &str) {
    let log = out.join(format!("logs/tunnel-{domain}.log"));
    let text = std::fs::read_to_string(&log).unwrap_or_else(|e| panic!("{}: {e}", log.display()));
    assert!(
        text.contains(&format!("scheduled {how}")),
        "{}:\n{text}",
        log.display()
    );
}

#[test]
fn in_a_realtime_split_run_each_domain_sees_the_others_services_only_through_the_tunnel() {
    let (ns, out) = (namespace("split-realtime"), out_dir("split-realtime"));
    let child = start_split(&ns, &out, &[]);
    // every crossing topic in both domains (the server can plan before the robot's
    // processes have opened theirs), and then what does not cross is looked for
    let crossings = ["map", "goal", "plan", "status", "odom"];
    let deadline = Instant::now() + Duration::from_secs(60);
    let (robot, server) = loop {
        let (robot, server) = (topics_in("robot", &ns), topics_in("server", &ns));
        let both = |t: &&str| robot.contains(&t.to_string()) && server.contains(&t.to_string());
        if crossings.iter().all(both) {
            break (robot, server);
        }
        assert!(
            Instant::now() < deadline,
            "after 60 s, robot: {robot:?}, server: {server:?}"
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    // raw_plan is the global planner's and does not cross; truth, cmd_vel and cmd_receipt
    // are the robot's and nobody on the server asks for them
    assert!(!robot.contains(&"raw_plan".to_string()), "robot: {robot:?}");
    for robot_only in ["cmd_vel", "cmd_receipt", "truth"] {
        assert!(
            !server.contains(&robot_only.to_string()),
            "server: {server:?}"
        );
    }
    // and the default domain has none of it
    assert_eq!(live_services(&ns), Vec::<String>::new());
    let r = finish(child, &out);
    assert_split_run(&r);
    assert_eq!(r["clock"], "realtime");
    assert_clean_everywhere(&ns);
    // in real time the tunnels take only a CPU the loop leaves free
    for domain in ["robot", "server"] {
        assert_tunnel_scheduled(&out, domain, "at SCHED_IDLE");
    }
}

/// The end of a script that ran the server's launcher in the foreground and the robot's as
/// `$R`: both exit codes said, and the script fails unless both are 0.
const BOTH_ENDED_WELL: &str = "S=$?; wait $R; R=$?; echo server=$S robot=$R; test $S = 0 -a $R = 0";

/// Runs `script` with `sh` inside one loopback-only network namespace, `$LAUNCH` the launcher
/// and `$SPLIT` the split launch file, and checks that it succeeded; returns its stdout.
fn in_one_namespace(script: &str) -> String {
    let split = std::path::PathBuf::from(launch_file("split.toml"));
    in_netns(script, &[("LAUNCH", bin("launch")), ("SPLIT", split)])
}

#[test]
fn a_tunnel_without_a_peer_sleeps_between_its_looks_at_a_rate_limited_stream() {
    // the end that only receives a rate-limited stream, or that waits for its peer, looks for
    // the stream once a period: it must not spin (at SCHED_IDLE a spinning tunnel takes
    // whatever CPU the loop leaves, here all of it for 3 s)
    let ns = namespace("split-idle-tunnel");
    let script = format!(
        "{tunnel} --namespace {ns} --domain idle --listen tcp/127.0.0.1:7461 --topic odom \
         --topic status --max-rate odom=10 >/dev/null 2>&1 & P=$!; sleep 3; \
         getconf CLK_TCK; cat /proc/$P/stat; kill -INT $P; wait $P",
        tunnel = bin("zeronav-tunnel").display()
    );
    let out = in_one_namespace(&script);
    let mut lines = out.lines();
    let ticks_per_s: f64 = lines.next().unwrap().trim().parse().unwrap();
    let stat = lines.next().unwrap();
    // after the command's ")": state is field 3, utime 14 and stime 15
    let fields: Vec<&str> = stat.rsplit_once(") ").unwrap().1.split(' ').collect();
    let cpu_ticks: f64 = fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap();
    let cpu_s = cpu_ticks / ticks_per_s;
    assert!(
        cpu_s < 1.5,
        "the tunnel used {cpu_s} s of CPU in 3 s with nothing to do"
    );
}

#[test]
fn two_launchers_with_only_robot_and_only_server_reach_the_goal_whoever_starts_first() {
    // the robot's side first: its goal and odometry go nowhere until the server is up
    let ns = namespace("split-only");
    let (robot, server) = (out_dir("split-only-robot"), out_dir("split-only-server"));
    let script = format!(
        "$LAUNCH run $SPLIT --only robot --namespace {ns} --out {r} --quiet --clock lockstep \
         >/dev/null 2>&1 & R=$!; sleep 2; \
         timeout {SERVER_LIMIT_S} $LAUNCH run $SPLIT --only server --namespace {ns} --out {s} --quiet >/dev/null 2>&1; \
         {BOTH_ENDED_WELL}",
        r = robot.display(),
        s = server.display()
    );
    in_one_namespace(&script);
    let r = report(&robot);
    assert_eq!(r["outcome"], "reached", "{r:#}");
    assert_eq!(
        r["domains"]["robot"]["processes"],
        serde_json::json!(["base", "local-planner", "localizer"])
    );
    assert!(
        r["domains"]["server"]["tunnel"].is_null(),
        "the other host's tunnel is not ours"
    );
    let s = report(&server);
    assert_eq!(s["served_domain"], "server");
    assert_eq!(s["outcome"], "reached", "{s:#}");
    let sent = |topic: &str| {
        s["domains"]["server"]["tunnel"]["topics"][topic]["sent"]["messages"]
            .as_u64()
            .unwrap()
    };
    assert!(sent("map") >= 1 && sent("plan") >= 1, "{s:#}");
    assert_clean_everywhere(&ns);
}

#[test]
fn a_tunnel_killed_mid_run_is_restarted_and_the_run_completes() {
    let (ns, out) = (namespace("split-tunnel-kill"), out_dir("split-tunnel-kill"));
    // the robot's tunnel (which connects) and later the server's (which listens): a run
    // takes about 37 s of simulated time, here at 4x (9 s of wall time), so each tunnel has
    // written its statistics (every second) with traffic in them before it is killed, and
    // the restarted ones have seconds to carry odometry again
    let r = finish(
        start_split(
            &ns,
            &out,
            &[
                "--time-scale",
                "4",
                "--kill",
                "tunnel:robot@12",
                "--kill",
                "tunnel:server@20",
            ],
        ),
        &out,
    );
    assert_eq!(r["outcome"], "reached", "{r:#}");
    assert_eq!(r["collisions"], 0, "{r:#}");
    let faults = r["faults"].as_array().unwrap();
    for (tunnel, at) in [("tunnel:robot", 12.0), ("tunnel:server", 20.0)] {
        let f = faults
            .iter()
            .find(|f| f["process"] == tunnel)
            .unwrap_or_else(|| panic!("no fault of {tunnel}: {r:#}"));
        assert_eq!(f["restarted"], true, "{f}");
        assert!(f["at_s"].as_f64().unwrap() >= at, "{f}");
        assert!(f["detected_after_s"].as_f64().is_some(), "{f}");
    }
    for domain in ["robot", "server"] {
        let t = &r["domains"][domain]["tunnel"];
        assert_eq!(t["restarts"], 1, "{domain}: {t:#}");
        // the first instance counted what crossed before it was killed
        let first = &t["earlier"][0]["topics"];
        let sent: u64 = ["odom", "plan"]
            .iter()
            .filter_map(|topic| first[topic]["sent"]["messages"].as_u64())
            .sum();
        assert!(sent >= 1, "{domain}: {t:#}");
    }
    // odometry reached the server through the restarted tunnels too
    let server = &r["domains"]["server"]["tunnel"]["topics"]["odom"]["received"]["messages"];
    assert!(server.as_u64().unwrap() >= 1, "{r:#}");
    assert_clean_everywhere(&ns);
}

#[test]
fn the_server_killed_mid_run_and_restarted_leaves_the_robot_on_its_last_plan_and_the_run_completes()
{
    let ns = namespace("split-server-restart");
    let (robot, first, second) = (
        out_dir("split-restart-robot"),
        out_dir("split-restart-server"),
        out_dir("split-restart-server-again"),
    );
    // the server host dies (launcher, its processes and its tunnel, all SIGKILL) 4 s into a
    // run of about 9 s, and comes back 2 s later
    let script = format!(
        "$LAUNCH run $SPLIT --only server --namespace {ns} --out {s1} --quiet >/dev/null 2>&1 & \
         S=$!; sleep 1; \
         $LAUNCH run $SPLIT --only robot --namespace {ns} --out {r} --quiet >/dev/null 2>&1 & \
         R=$!; sleep 4; pkill -9 -P $S; kill -9 $S; sleep 2; \
         timeout {SERVER_LIMIT_S} $LAUNCH run $SPLIT --only server --namespace {ns} --out {s2} --quiet >/dev/null 2>&1; \
         {BOTH_ENDED_WELL}",
        s1 = first.display(),
        r = robot.display(),
        s2 = second.display()
    );
    in_one_namespace(&script);
    let r = report(&robot);
    assert_eq!(r["outcome"], "reached", "{r:#}");
    assert_eq!(r["collisions"], 0, "{r:#}");
    // plans came from both servers: the first before the kill, the second after it
    let plans = r["domains"]["robot"]["tunnel"]["topics"]["plan"]["received"]["messages"]
        .as_u64()
        .unwrap();
    assert!(plans >= 2, "{plans} plans received");
    assert_eq!(report(&second)["outcome"], "reached");
    assert_clean_everywhere(&ns);
}

#[test]
fn a_robot_s_launcher_whose_server_never_comes_says_what_its_localizer_waits_for() {
    // no server: the map never crosses, and the localizer is ready only on the map
    let (ns, out) = (namespace("split-lonely"), out_dir("split-lonely"));
    let child = start_split(&ns, &out, &["--only", "robot", "--clock", "lockstep"]);
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{stderr}");
    assert!(
        stderr.contains("localizer did not report ready within 20 s")
            && stderr.contains(&format!("waiting for the map on zeronav/{ns}/map")),
        "{stderr}"
    );
    assert_clean_everywhere(&ns);
}
