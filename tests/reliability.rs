//! Reliability in realtime: what the lockstep kill tests (in `launcher`) cannot show, because
//! in lockstep simulated time waits for a dead process.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use zeronav::{assert_clean, launch_file, launch_run, namespace, out_dir, report};

/// The base's command timeout, the control period and its emergency braking from full speed
/// (1.0 m/s at 2.0 m/s^2), as `paper.toml` sets them \[s\].
const CMD_TIMEOUT_S: f64 = 0.5;
const TICK_S: f64 = 0.1;
const BRAKING_S: f64 = 0.5;

/// `paper.toml` with `edit` applied, written to a fresh file.
fn paper_with(name: &str, edit: impl Fn(String) -> String) -> String {
    let text = std::fs::read_to_string(launch_file("paper.toml")).unwrap();
    let edited = edit(text.clone());
    assert_ne!(edited, text, "{name}: the edit changed nothing");
    let path = std::env::temp_dir().join(format!("zeronav-{name}-{}.toml", std::process::id()));
    std::fs::write(&path, edited).unwrap();
    path.to_string_lossy().into_owned()
}

fn launch(file: &str, ns: &str, out: &std::path::Path, extra: &[&str]) -> (i32, String) {
    let (code, stdout, stderr) = launch_run(file, ns, out, extra);
    (code, format!("stdout {stdout}\nstderr {stderr}"))
}

#[test]
fn a_dead_local_planner_stops_the_robot_within_timeout_tick_and_braking() {
    // no respawn: the robot must come to rest by itself and stay there
    let file = paper_with("no-respawn", |t| {
        t.replace(
            "[processes.local-planner]\ncommand = \"local-planner\"\nrespawn = true",
            "[processes.local-planner]\ncommand = \"local-planner\"\nrespawn = false",
        )
        .replace("time_limit_s = 300.0", "time_limit_s = 15.0")
    });
    let (ns, out) = (namespace("rt-stop"), out_dir("rt-stop"));
    let (code, log) = launch(&file, &ns, &out, &["--kill", "local-planner@10"]);
    assert_eq!(
        code, 3,
        "the goal cannot be reached without a planner: {log}"
    );
    let r = report(&out);
    assert_eq!(r["outcome"], "timeout", "{log}");
    assert_eq!(r["collisions"], 0);
    let f = &r["faults"][0];
    assert_eq!(f["process"], "local-planner");
    assert_eq!(f["restarted"], false);
    let stopped = f["robot_stopped_after_s"]
        .as_f64()
        .unwrap_or_else(|| panic!("the robot never stopped: {f}"));
    // the stop is seen on the truth topic, one tick at a time: allow that tick too
    let bound = CMD_TIMEOUT_S + TICK_S + BRAKING_S + TICK_S;
    eprintln!(
        "local-planner killed at 10 s: robot stopped after {stopped:.2} s (bound {bound:.2} s)"
    );
    assert!(
        stopped <= bound + 1e-6,
        "stopped after {stopped} s > {bound} s"
    );
    assert!(
        stopped >= CMD_TIMEOUT_S - 1e-6,
        "stopped before the command went stale: {stopped}"
    );
    assert_clean(&ns);
}

#[test]
fn a_local_planner_killed_in_realtime_is_restarted_and_the_robot_arrives() {
    let (ns, out) = (namespace("rt-kill"), out_dir("rt-kill"));
    let (code, log) = launch(
        &launch_file("paper.toml"),
        &ns,
        &out,
        &["--kill", "local-planner@20"],
    );
    assert_eq!(code, 0, "{log}");
    let r = report(&out);
    let f = &r["faults"][0];
    assert_eq!(f["process"], "local-planner");
    assert_eq!(f["restarted"], true);
    assert_eq!(f["recovered"], true);
    assert_eq!(r["processes"]["local-planner"]["restarts"], 1);
    assert_eq!(r["collisions"], 0);
    // a restart faster than the command timeout need not stop the robot at all
    if let Some(stopped) = f["robot_stopped_after_s"].as_f64() {
        assert!(
            stopped <= CMD_TIMEOUT_S + TICK_S + BRAKING_S + TICK_S + 1e-6,
            "{f}"
        );
    }
    assert_clean(&ns);
}

#[test]
fn with_both_cores_saturated_a_realtime_run_still_arrives_and_counts_missed_deadlines() {
    // busy threads, twice as many as cores, for the whole run
    let stop = Arc::new(AtomicBool::new(false));
    let spins = Arc::new(AtomicU64::new(0));
    let hogs: Vec<_> = (0..2 * std::thread::available_parallelism().map_or(2, |n| n.get()))
        .map(|_| {
            let (stop, spins) = (stop.clone(), spins.clone());
            std::thread::spawn(move || {
                let mut x = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    for _ in 0..10_000 {
                        x = std::hint::black_box(
                            x.wrapping_mul(6364136223846793005).wrapping_add(1),
                        );
                    }
                    spins.fetch_add(1, Ordering::Relaxed);
                }
            })
        })
        .collect();
    let (ns, out) = (namespace("rt-saturated"), out_dir("rt-saturated"));
    let (code, log) = launch(&launch_file("paper.toml"), &ns, &out, &[]);
    stop.store(true, Ordering::Relaxed);
    for h in hogs {
        h.join().unwrap();
    }
    assert!(spins.load(Ordering::Relaxed) > 0, "the load never ran");
    assert_eq!(code, 0, "{log}");
    let r = report(&out);
    assert_eq!(r["outcome"], "reached");
    assert_eq!(r["collisions"], 0);
    let ticks = r["ticks"].as_u64().unwrap();
    let missed = r["missed_deadlines"]
        .as_u64()
        .expect("report.json counts missed deadlines");
    eprintln!(
        "saturated: {missed} of {ticks} ticks missed their deadline, latency {}",
        r["latency_us"]
    );
    assert!(missed <= ticks);
    assert_clean(&ns);
}
