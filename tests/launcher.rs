//! `launch run` end to end: real processes, real shared memory.

use serde_json::Value;

use std::time::{Duration, Instant};
use zeronav::{
    assert_clean, bin, launch_file, launch_run, live_services, namespace, out_dir, report, root,
    run,
};

const T: Duration = Duration::from_secs(240);

/// A copy of launch/paper.toml in `out` with `line` added to the base's section.
fn paper_with_base_line(out: &std::path::Path, line: &str) -> String {
    let paper = std::fs::read_to_string(launch_file("paper.toml")).unwrap();
    let section = "[processes.base]\n";
    assert!(paper.contains(section), "paper.toml has no {section}");
    std::fs::create_dir_all(out).unwrap();
    let file = out.join("paper-base.toml");
    std::fs::write(&file, paper.replace(section, &format!("{section}{line}\n"))).unwrap();
    file.to_string_lossy().into_owned()
}

#[test]
fn paper_scenario_reaches_the_goal_in_lockstep() {
    let (ns, out) = (namespace("paper-lockstep"), out_dir("paper-lockstep"));
    // a lockstep loop never sleeps: a real-time priority asked for is ignored, and said so
    let file = paper_with_base_line(&out, "realtime_priority = 10");
    let (code, stdout, stderr) = launch_run(&file, &ns, &out, &["--clock", "lockstep"]);
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    assert!(
        stderr.contains("base: realtime_priority ignored"),
        "{stderr}"
    );
    let r = report(&out);
    assert_eq!(r["processes"]["base"]["scheduling"], "normal, any CPU");
    assert_eq!(r["outcome"], "reached");
    assert_eq!(r["reached_goal"], true);
    assert_eq!(r["collisions"], 0);
    assert!(r["min_clearance_m"].as_f64().unwrap() > 0.0);
    // sim-base's odometry is perfect unless told otherwise: it ends where the robot is
    let odometry_error = r["odometry_error_m"].as_f64().expect("odometry_error_m");
    assert!(odometry_error < 1e-9, "{odometry_error}");
    let driven = r["driven_length_m"].as_f64().unwrap();
    let global = r["global_path_length_m"].as_f64().unwrap();
    assert!(
        driven >= global * 0.95 && driven < global * 1.5,
        "driven {driven} vs path {global}"
    );
    for key in [
        "total_turning_deg",
        "sim_time_s",
        "wall_time_s",
        "ticks",
        "rejected_messages",
        "latency_us",
        "latency_breakdown_us",
        "processes",
        "faults",
    ] {
        assert!(r.get(key).is_some(), "report lacks {key}");
    }
    let svg = std::fs::read_to_string(out.join("run.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("global path (optimised)"));
    assert!(stdout.contains("outcome           reached"), "{stdout}");
    assert_clean(&ns);
}

/// Runs a launch file with moving obstacles in lockstep: the goal is reached, nothing is hit,
/// and the moving obstacles' tracks are drawn.
fn assert_moving_obstacles_avoided(file: &str) {
    let (ns, out) = (namespace(file), out_dir(file));
    let (code, stdout, stderr) =
        launch_run(&launch_file(file), &ns, &out, &["--clock", "lockstep"]);
    assert_eq!(code, 0, "{file}: stdout {stdout}\nstderr {stderr}");
    let r = report(&out);
    assert_eq!(r["outcome"], "reached", "{file}");
    assert_eq!(r["collisions"], 0, "{file}");
    let gap = r["min_obstacle_gap_m"]
        .as_f64()
        .expect("min_obstacle_gap_m");
    assert!(gap > 0.0, "{file}: touched a moving obstacle: gap {gap}");
    assert!(r["min_clearance_m"].as_f64().unwrap() > 0.0);
    let svg = std::fs::read_to_string(out.join("run.svg")).unwrap();
    assert!(
        svg.contains("moving obstacle"),
        "{file}: no obstacle track drawn"
    );
    assert_clean(&ns);
}

#[test]
fn fig10_an_obstacle_driving_at_the_robot_is_avoided_and_the_goal_reached() {
    // a disc drives down the path at the robot; the local planner sees it only through
    // sim-base's laser
    assert_moving_obstacles_avoided("paper-dynamic.toml");
}

#[test]
fn a_crowd_of_obstacles_not_on_the_map_is_avoided_each_tracked_on_its_own() {
    // the Fig. 10 obstacle, a parked box beside the path and one pacing across the robot's
    // way beyond the passage, all seen only by the laser
    assert_moving_obstacles_avoided("crowd.toml");
}

#[test]
fn realtime_run_reports_a_complete_latency_histogram() {
    let (ns, out) = (namespace("paper-realtime"), out_dir("paper-realtime"));
    // the base asks for CPU 0 (a real-time priority is left to the unit tests: at FIFO, a
    // poller that yields would keep the other tests' processes off that CPU)
    let file = paper_with_base_line(&out, "cpus = [0]");
    let (code, stdout, stderr) = launch_run(&file, &ns, &out, &["--time-scale", "10"]);
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    let r = report(&out);
    assert_eq!(r["processes"]["base"]["scheduling"], "normal, CPUs 0");
    assert_eq!(
        r["processes"]["local-planner"]["scheduling"],
        "normal, any CPU"
    );
    let l = &r["latency_us"];
    let count = l["count"].as_u64().unwrap();
    let ticks = r["ticks"].as_u64().unwrap();
    // every tick answered, give or take the ones whose answer was late
    assert!(
        count + r["missed_deadlines"].as_u64().unwrap() + 1 >= ticks,
        "{l} for {ticks} ticks"
    );
    let (p50, p90, p99, p999, max) = (
        l["p50"].as_f64().unwrap(),
        l["p90"].as_f64().unwrap(),
        l["p99"].as_f64().unwrap(),
        l["p999"].as_f64().unwrap(),
        l["max"].as_f64().unwrap(),
    );
    assert!(
        p50 > 0.0 && p50 <= p90 && p90 <= p99 && p99 <= p999 && p999 <= max,
        "{l}"
    );
    let b = &r["latency_breakdown_us"];
    for part in ["odom_delivery", "compute", "cmd_delivery"] {
        let q = |k: &str| b[part][k].as_f64().unwrap();
        assert!(
            q("p50") <= q("p90") && q("p90") <= q("p99") && q("p99") <= q("max"),
            "{b}"
        );
        assert_eq!(b[part]["count"], l["count"], "{b}");
    }
    assert_eq!(r["clock"], "realtime");
    assert_clean(&ns);
}

/// Starts `paper.toml` in realtime (x1) in the background and returns once the run is under
/// way (its truth topic exists).
fn start_realtime_run(ns: &str, out: &std::path::Path) -> std::process::Child {
    let child = std::process::Command::new(bin("launch"))
        .args([
            "run",
            &launch_file("paper.toml"),
            "--time-scale",
            "1",
            "--namespace",
            ns,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !live_services(ns).iter().any(|s| s.ends_with("/truth")) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    child
}

#[test]
fn sigint_stops_everything_and_leaves_nothing_behind() {
    let (ns, out) = (namespace("sigint"), out_dir("sigint"));
    let mut child = start_realtime_run(&ns, &out);
    std::thread::sleep(Duration::from_millis(500));
    zeronav::signal(child.id(), 2);
    let deadline = Instant::now() + Duration::from_secs(30);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < deadline, "launch did not stop on SIGINT");
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(status.code(), Some(3), "not reached: exit 3");
    assert_eq!(report(&out)["outcome"], "aborted");
    assert_clean(&ns);
}

#[test]
fn two_launches_in_parallel_do_not_interfere() {
    let runs: Vec<_> = (0..2)
        .map(|i| {
            let ns = namespace(&format!("parallel-{i}"));
            let out = out_dir(&format!("parallel-{i}"));
            let goal = if i == 0 { "28,20" } else { "20,5" };
            let file = launch_file("paper.toml");
            let (ns2, out2) = (ns.clone(), out.clone());
            let h = std::thread::spawn(move || {
                run(
                    "launch",
                    &[
                        "run",
                        &file,
                        "--clock",
                        "lockstep",
                        "--goal",
                        goal,
                        "--namespace",
                        &ns2,
                        "--out",
                        out2.to_str().unwrap(),
                        "--quiet",
                    ],
                    T,
                )
            });
            (ns, out, h)
        })
        .collect();
    let mut ends = Vec::new();
    for (ns, out, h) in runs {
        let (code, stdout, stderr) = h.join().unwrap();
        assert_eq!(code, 0, "{ns}: {stdout} {stderr}");
        let r = report(&out);
        assert_eq!(r["namespace"], ns.as_str());
        ends.push(r["global_path_length_m"].as_f64().unwrap());
        assert_clean(&ns);
    }
    // each planned for its own goal
    assert!((ends[0] - ends[1]).abs() > 1.0, "{ends:?}");
}

#[test]
fn a_bad_launch_file_gets_a_clear_error() {
    let dir = out_dir("bad-file");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    std::fs::write(
        &file,
        "map = \"paper\"\nspeed = 3\n[scenario]\nstart = [3.0, 3.0, 0.0]\ngoal = [28.0, 20.0]\n",
    )
    .unwrap();
    let (code, _, stderr) = run(
        "launch",
        &[
            "run",
            file.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ],
        T,
    );
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("bad.toml") && stderr.contains("speed"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"));
    let (code, _, stderr) = run("launch", &["run", "/nonexistent/launch.toml"], T);
    assert_eq!(code, 1);
    assert!(stderr.contains("/nonexistent/launch.toml"), "{stderr}");
}

#[test]
fn each_killed_process_is_restarted_and_the_robot_still_arrives() {
    for role in ["local-planner", "global-planner", "map-server", "base"] {
        let (ns, out) = (
            namespace(&format!("kill-{role}")),
            out_dir(&format!("kill-{role}")),
        );
        let kill = format!("{role}@20");
        let (code, stdout, stderr) = launch_run(
            &launch_file("paper.toml"),
            &ns,
            &out,
            &["--clock", "lockstep", "--kill", &kill],
        );
        assert_eq!(code, 0, "{role}: {stdout} {stderr}");
        let r = report(&out);
        assert_eq!(r["processes"][role]["restarts"], 1, "{role}");
        let f = &r["faults"][0];
        assert_eq!(f["process"], role);
        assert_eq!(f["restarted"], true);
        assert_eq!(f["recovered"], true);
        assert!(f["detected_after_s"].as_f64().unwrap() >= 0.0);
        assert_eq!(r["collisions"], 0, "{role}");
        // the run's totals span both instances of a restarted base: nothing is driven twice
        // or lost (a reset at the kill, 20 s in, would lose about a third of the path)
        let driven = r["driven_length_m"].as_f64().unwrap();
        let path = r["global_path_length_m"].as_f64().unwrap();
        assert!(
            driven > 0.9 * path && driven < 1.5 * path,
            "{role}: driven {driven} for a {path} m path"
        );
        assert_clean(&ns);
    }
}

#[test]
fn the_paper_experiment_writes_its_tables_and_results() {
    let out = out_dir("experiment");
    let (code, stdout, stderr) = run(
        "launch",
        &[
            "experiment",
            "paper",
            "--out",
            out.to_str().unwrap(),
            "--launch-dir",
            root().join("launch").to_str().unwrap(),
        ],
        T,
    );
    assert_eq!(code, 0, "{stdout} {stderr}");
    for table in ["Table I", "Table II", "Fig. 8", "Table V", "Fig. 10"] {
        assert!(stdout.contains(table), "missing {table}: {stdout}");
    }
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    for (k, sub) in [
        ("table1", ["traditional", "improved"]),
        ("table2", ["before", "after"]),
        ("fig8", ["classic", "adaptive"]),
        ("table5", ["fusion", "smoothed"]),
    ] {
        for s in sub {
            assert!(r[k][s].is_object(), "results.json lacks {k}.{s}");
        }
    }
    assert_eq!(r["fig10"]["outcome"], "reached", "Fig. 10: {}", r["fig10"]);
    assert_eq!(r["fig10"]["collisions"], 0);
    // Table I and II are computed by the real global-planner: their direction must hold
    // (a count that is missing fails here: None would compare below every number)
    let count = |table: &str, row: &str, field: &str| {
        r[table][row][field]
            .as_u64()
            .unwrap_or_else(|| panic!("results.json {table}.{row}.{field} is not a count: {r}"))
    };
    let (improved, traditional) = (
        count("table1", "improved", "turning_points"),
        count("table1", "traditional", "turning_points"),
    );
    assert!(
        improved < traditional,
        "Table I: improved {improved} turning points, traditional {traditional}"
    );
    let (after, before) = (
        count("table2", "after", "points"),
        count("table2", "before", "points"),
    );
    assert!(
        after < before,
        "Table II: {after} points after, {before} before"
    );
    for svg in [
        "fig8-classic.svg",
        "fig8-adaptive.svg",
        "table5-fusion.svg",
        "table5-smoothed.svg",
        "fig10-dynamic.svg",
    ] {
        assert!(out.join(svg).exists(), "{svg}");
    }
}

/// `launch run launch/paper.toml` with `extra`, expected to be refused before anything
/// starts: exit 1, the one line on stderr, nothing in `out`, nothing in the namespace.
fn refused(name: &str, extra: &[&str]) -> String {
    let (ns, out) = (namespace(name), out_dir(name));
    let (code, stdout, stderr) = launch_run(&launch_file("paper.toml"), &ns, &out, extra);
    assert_eq!(code, 1, "{stdout} {stderr}");
    assert!(
        !out.join("report.json").exists(),
        "a refused run left a report"
    );
    assert!(
        !out.join("logs").exists(),
        "a refused run started processes"
    );
    assert_clean(&ns);
    let line = stderr.trim().to_string();
    assert_eq!(line.lines().count(), 1, "{line}");
    line
}

#[test]
fn a_start_or_goal_off_the_map_or_in_a_wall_is_refused_before_anything_starts() {
    assert_eq!(
        refused("goal-off-map", &["--goal", "100,100"]),
        "launch: error: --goal 100,100: outside the map; nearest free cell (30.00, 22.00)"
    );
    assert_eq!(
        refused("goal-in-wall", &["--goal", "0,0"]),
        "launch: error: --goal 0,0: in an obstacle; nearest free cell (1.00, 1.00)"
    );
    assert_eq!(
        refused("start-in-wall", &["--start", "0,0,0"]),
        "launch: error: --start 0,0,0: in an obstacle; nearest free cell (1.00, 1.00)"
    );
}

#[test]
fn a_free_goal_in_an_enclosed_room_is_refused_as_unreachable() {
    let out = out_dir("enclosed");
    std::fs::create_dir_all(&out).unwrap();
    // 10 m x 10 m of 0.1 m cells, a room of 2 m walled all round in the middle
    let (w, h) = (100usize, 100usize);
    let mut pgm = format!("P5\n{w} {h}\n255\n").into_bytes();
    for row in 0..h {
        for col in 0..w {
            let wall = (40..=60).contains(&row) && (col == 40 || col == 60)
                || (40..=60).contains(&col) && (row == 40 || row == 60);
            pgm.push(if wall { 0 } else { 254 });
        }
    }
    std::fs::write(out.join("room.pgm"), pgm).unwrap();
    std::fs::write(
        out.join("room.yaml"),
        "image: room.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.25\n",
    )
    .unwrap();
    let file = out.join("room.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"room\"\nmap = \"{}\"\n\n[scenario]\nstart = [1.0, 1.0, 0.0]\n\
             goal = [5.0, 5.0]\n",
            out.join("room.yaml").display()
        ),
    )
    .unwrap();
    let ns = namespace("enclosed");
    let run_out = out.join("run");
    let (code, stdout, stderr) = launch_run(file.to_str().unwrap(), &ns, &run_out, &[]);
    assert_eq!(code, 1, "{stdout} {stderr}");
    let expected = format!(
        "launch: error: scenario.goal (5, 5) in {}: not reachable from the start (1.00, 1.00): \
         no path from start to goal",
        file.display()
    );
    assert!(stderr.trim().starts_with(&expected), "{stderr}");
    assert!(!run_out.join("logs").exists());
    assert_clean(&ns);
}

#[test]
fn a_goal_made_unreachable_during_a_run_ends_it_promptly_as_no_path_with_the_reason() {
    let (ns, out) = (namespace("no-path"), out_dir("no-path"));
    let mut child = start_realtime_run(&ns, &out);
    std::thread::sleep(Duration::from_secs(1));
    // a new goal inside the wall at x = 13..15, which the global planner refuses
    let (code, stdout, stderr) = run(
        "topic",
        &["pub", "goal", "--namespace", &ns, "--", "14,5"],
        Duration::from_secs(30),
    );
    assert_eq!(code, 0, "{stdout} {stderr}");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the run went on after the planner found no path"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert_eq!(status.code(), Some(3));
    let r = report(&out);
    assert_eq!(r["outcome"], "no_path", "{r}");
    let reason = r["reason"].as_str().unwrap();
    assert!(
        reason.contains("goal (14, 5) is in an obstacle"),
        "{reason}"
    );
    assert_clean(&ns);
}

#[test]
fn another_robot_drives_the_paper_scenario_from_its_profile_and_its_saved_file_runs_it_again() {
    let (ns, out) = (namespace("robot-jackal"), out_dir("robot-jackal"));
    let (code, stdout, stderr) = launch_run(
        &launch_file("paper.toml"),
        &ns,
        &out,
        &["--clock", "lockstep", "--robot", "jackal"],
    );
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    let r = report(&out);
    assert_eq!(r["outcome"], "reached", "{r}");
    assert_eq!(r["collisions"], 0);
    // the Jackal's body and limits drove, the paper's local planner at its own 1 m/s
    assert_eq!(
        r["robot"]["footprint"][0],
        serde_json::json!([0.254, 0.215])
    );
    assert_eq!(r["robot"]["max_v"], 2.0);
    assert!(r["min_clearance_m"].as_f64().unwrap() > 0.0);
    assert_eq!(r["localization"]["source"], "localizer");
    // the launch file in its config/ (the profile's limits copied into sim-base's table)
    // runs it again as it ran
    let saved = out.join("config/launch.toml");
    let (ns_again, again) = (
        namespace("robot-jackal-again"),
        out_dir("robot-jackal-again"),
    );
    let (code, stdout, stderr) = launch_run(saved.to_str().unwrap(), &ns_again, &again, &[]);
    assert_eq!(code, 0, "{}: {stdout}\n{stderr}", saved.display());
    let second = report(&again);
    assert_eq!(
        second["clock"], "lockstep",
        "the saved file keeps its clock"
    );
    assert_eq!(second["robot"], r["robot"]);
    assert_eq!(second["run_digest"], r["run_digest"]);
    let (code, _, stderr) = launch_run(
        &launch_file("paper.toml"),
        &ns,
        &out_dir("robot-unknown"),
        &["--robot", "r2d2"],
    );
    assert_eq!(code, 1);
    assert!(stderr.contains("--robot r2d2: no such profile"), "{stderr}");
}

#[test]
fn after_kill_9_of_the_launcher_and_its_children_a_new_launch_in_the_same_namespace_works() {
    let (ns, out) = (namespace("kill-9"), out_dir("kill-9"));
    let mut child = start_realtime_run(&ns, &out);
    // SIGKILL the launcher and every process of the run: nothing gets to clean up
    zeronav::signal(child.id(), 9);
    let _ = child.wait();
    let ps = std::process::Command::new("ps")
        .args(["-eo", "pid,args"])
        .output()
        .unwrap();
    for line in String::from_utf8_lossy(&ps.stdout).lines() {
        if line.contains(&format!("--namespace {ns}")) {
            if let Some(pid) = line
                .split_whitespace()
                .next()
                .and_then(|p| p.parse::<u32>().ok())
            {
                zeronav::signal(pid, 9);
            }
        }
    }
    std::thread::sleep(Duration::from_millis(300));
    let out2 = out_dir("kill-9-again");
    let (code, stdout, stderr) = launch_run(
        &launch_file("paper.toml"),
        &ns,
        &out2,
        &["--clock", "lockstep"],
    );
    assert_eq!(
        code, 0,
        "a relaunch after kill -9 failed: {stdout} {stderr}"
    );
    assert_eq!(report(&out2)["outcome"], "reached");
    assert_clean(&ns);
}

#[test]
fn a_base_that_dies_before_it_is_ready_has_its_last_error_line_shown() {
    let out = out_dir("dead-base");
    std::fs::create_dir_all(&out).unwrap();
    let base = out.join("my-base.sh");
    std::fs::write(
        &base,
        "#!/bin/sh\necho 'my-base: opening /dev/ttyUSB0'\n\
         echo 'my-base: error: no serial port /dev/ttyUSB0' >&2\nexit 2\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&base, std::fs::Permissions::from_mode(0o755)).unwrap();
    let file = out.join("dead-base.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"dead-base\"\nmap = \"paper\"\n\n[scenario]\nstart = [3.0, 3.0, 0.0]\n\
             goal = [28.0, 20.0]\n\n[processes.base]\ncommand = \"{}\"\nrespawn = false\n\
             simulated = false\n",
            base.display()
        ),
    )
    .unwrap();
    let ns = namespace("dead-base");
    let run_out = out.join("run");
    let (code, stdout, stderr) = launch_run(file.to_str().unwrap(), &ns, &run_out, &[]);
    assert_eq!(code, 1, "{stdout} {stderr}");
    let log = run_out.join("logs").join("base.log");
    let line = stderr.trim().lines().last().unwrap_or_default().to_string();
    assert!(
        line.starts_with("launch: error: base exited with exit status: 2 before it was ready: ")
            && line.contains("my-base: error: no serial port /dev/ttyUSB0")
            && line.ends_with(&format!("(see {})", log.display())),
        "{stderr}"
    );
    assert_clean(&ns);
}

#[test]
fn a_lockstep_base_that_refuses_the_commands_ends_the_run_saying_why() {
    // a base of its own, slower than the robot the launch file describes (sim-base with a
    // configuration of its own, not the launcher's): it refuses nearly every command
    let out = out_dir("refusing-base");
    std::fs::create_dir_all(&out).unwrap();
    let slow = out.join("slow-base.toml");
    std::fs::write(&slow, "[base]\nmax_v = 0.01\n").unwrap();
    let file = out.join("refusing-base.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"refusing-base\"\nmap = \"paper\"\nclock = \"lockstep\"\n\n[scenario]\n\
             start = [3.0, 3.0, 0.0]\ngoal = [28.0, 20.0]\n\n[processes.base]\n\
             command = \"sim-base\"\nsimulated = false\nargs = [\"--world\", \"map\", \
             \"--start\", \"{{start}}\", \"--clock\", \"lockstep\", \"--hold-until-plan\", \
             \"--config\", \"{}\"]\n",
            slow.display()
        ),
    )
    .unwrap();
    let ns = namespace("refusing-base");
    let run_out = out.join("run");
    let (code, stdout, stderr) = launch_run(file.to_str().unwrap(), &ns, &run_out, &[]);
    assert_eq!(code, 3, "{stdout} {stderr}");
    let r = report(&run_out);
    assert_eq!(r["outcome"], "refused", "{r}");
    let reason = r["reason"].as_str().unwrap();
    assert!(
        reason.contains("while it refused commands") && reason.contains("twist.v_x"),
        "{reason}"
    );
    let base = r["refusals"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["process"] == "base")
        .unwrap_or_else(|| panic!("the base's refusals: {r}"));
    assert!(base["count"].as_u64().unwrap() > 0, "{r}");
    assert!(
        stdout.contains("rejected messages") && stdout.contains("base "),
        "{stdout}"
    );
    assert_clean(&ns);
}

#[test]
fn a_faster_turning_robot_is_driven_by_base_and_planner_alike() {
    // the robot's limits are written once, in [robot]: the base turns as fast as the local
    // planner is allowed to ask (before, the base kept Table III's and refused the commands)
    let out = out_dir("fast-turning");
    std::fs::create_dir_all(&out).unwrap();
    let paper = std::fs::read_to_string(launch_file("paper.toml")).unwrap();
    let faster = paper
        .replace(
            "max_w = 0.3490658503988659  # [rad/s] 20 deg/s   and",
            "max_w = 0.7  # [rad/s] and",
        )
        .replace(
            "max_w = 0.3490658503988659  # [rad/s] 20 deg/s, Table III",
            "max_w = 0.7",
        );
    assert_eq!(faster.matches("max_w = 0.7").count(), 2, "{faster}");
    let file = out.join("fast-turning.toml");
    std::fs::write(&file, faster).unwrap();
    let ns = namespace("fast-turning");
    let run_out = out.join("run");
    let (code, stdout, stderr) = launch_run(
        file.to_str().unwrap(),
        &ns,
        &run_out,
        &["--clock", "lockstep"],
    );
    assert_eq!(code, 0, "{stdout} {stderr}");
    let r = report(&run_out);
    assert_eq!(r["outcome"], "reached", "{r}");
    assert_eq!(r["rejected_messages"], 0, "{r}");
    assert_eq!(r["collisions"], 0, "{r}");
}
