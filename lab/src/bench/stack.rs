//! The real stack at the benchmark's rate: four processes on the paper map, scheduled
//! normally, and with the control loop's two ends at a real-time priority on CPUs of their
//! own.

use anyhow::Context;
use launch::run::{self, Overrides};
use serde_json::{json, Value};
use std::path::Path;

/// The real-time priority of the control loop's two ends in `stack_rt`: above every ordinary
/// process, below the kernel's own real-time threads.
pub const STACK_RT_PRIORITY: u8 = 10;

/// What runs beside the stack, and how it is scheduled.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct StackCase {
    /// The base on CPU 0 and the local planner on CPU 1 (on a machine with two or more) at
    /// [`STACK_RT_PRIORITY`].
    pub realtime: bool,
    /// The launcher observing `cmd_vel` beside the base's receipts (what it costs the loop,
    /// and how much later than the base it has each command: `observer_lag`).
    pub observe: bool,
    /// The viewer beside it recording the run (what watching and recording cost the loop).
    pub viewer: bool,
    /// The localizer running, the planners putting each odometry on the map by its estimate
    /// (what localizing costs the loop); without it the odometry is taken as the map.
    pub localizer: bool,
}

/// The stack on the paper map, as `case` says.
pub(super) fn stack(
    launch_dir: &Path,
    ticks: u64,
    rate: f64,
    case: StackCase,
) -> anyhow::Result<Value> {
    let StackCase {
        realtime,
        observe,
        viewer,
        localizer,
    } = case;
    let out = std::env::temp_dir().join(format!("zeronav-bench-stack-{}", std::process::id()));
    let recording = out.join("stack.mcap");
    let _ = std::fs::remove_file(&recording);
    let o = Overrides {
        clock: Some(launch::launch_file::Clock::Realtime),
        time_scale: Some(1.0),
        timeout: Some(ticks as f64 / rate),
        quiet: true,
        observe_commands: observe,
        viewer: run::ViewerOptions {
            foxglove: None,
            record: viewer.then(|| recording.clone()),
        },
        ..Overrides::default()
    };
    let mut lf = launch::launch_file::LaunchFile::load(&launch_dir.join("paper.toml"))?;
    if !localizer {
        lf = lf.with_odometry_as_map();
    }
    lf.rate = rate;
    if realtime {
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        for (role, cpu) in [("base", 0), ("local-planner", 1)] {
            let p = lf
                .processes
                .get_mut(role)
                .expect("a launch file has every role");
            p.realtime_priority = STACK_RT_PRIORITY;
            p.cpus = if cpus >= 2 { vec![cpu] } else { Vec::new() };
        }
    }
    let r = run::run_launch_file(&lf, &o, &out)?.report;
    let _ = std::fs::remove_file(&recording);
    let l = &r["latency_us"];
    Ok(json!({
        "p50": l["p50"], "p99": l["p99"], "p999": l["p999"], "max": l["max"], "count": l["count"],
        "breakdown": r["latency_breakdown_us"],
        "observer_lag": r["observer_lag_us"],
        "scheduling": {
            "base": r["processes"]["base"]["scheduling"],
            "local_planner": r["processes"]["local-planner"]["scheduling"],
        },
        "localizer_cpu_percent": r["processes"]["localizer"]["cpu_percent"],
    }))
}

/// How long the stack may take from the bridge's first odometry to its first answer \[s\]
/// (the run's clock is the robot's, from the first odometry the bridge forwards; the global
/// planner plans meanwhile).
const ROS2_STARTUP_S: f64 = 2.0;

/// `stack_ros2`: the stack with `launch/ros2-base.toml`, a ROS 2 robot (`ros2-bridge
/// bench-robot`) behind the bridge, all inside a network namespace of their own; this
/// process's own copy inside runs [`stack_ros2_inside`].
pub(super) fn stack_ros2(launch_dir: &Path, ticks: u64, rate: f64) -> anyhow::Result<Value> {
    let exe = super::peer::this_exe()?;
    let out = launch::netns::isolated(
        &exe,
        &[
            "bench-stack-ros2",
            "--ticks",
            &ticks.to_string(),
            "--rate",
            &rate.to_string(),
            "--launch-dir",
            &launch_dir.to_string_lossy(),
        ],
    )
    .stderr(std::process::Stdio::inherit())
    .output()
    .context("starting the stack_ros2 case in a network namespace")?;
    if !out.status.success() {
        anyhow::bail!("the stack_ros2 case failed ({})", out.status);
    }
    serde_json::from_slice(&out.stdout).context("reading the stack_ros2 case's JSON")
}

/// Inside the namespace: the robot, the stack until `ticks` ticks of the robot's have been
/// answered, then what both sides measured.
pub fn stack_ros2_inside(launch_dir: &Path, ticks: u64, rate: f64) -> anyhow::Result<Value> {
    let out = std::env::temp_dir().join(format!("zeronav-bench-ros2-{}", std::process::id()));
    std::fs::create_dir_all(&out)?;
    // the bench robot's scans are empty: the loop is measured as `stack`'s, on the odometry
    let mut lf = launch::launch_file::LaunchFile::load(&launch_dir.join("ros2-base.toml"))?
        .with_odometry_as_map();
    lf.rate = rate;
    let [x, y, yaw] = lf.scenario.start;
    let robot = std::process::Command::new(run::resolve("ros2-bridge"))
        .args(["bench-robot", "--rate", &rate.to_string()])
        .arg(format!("--start={x},{y},{yaw}"))
        .args(["--warmup", &super::WARMUP_TICKS.to_string()])
        .args(["--ticks", &ticks.to_string()])
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .context("starting ros2-bridge bench-robot")?;
    let o = Overrides {
        clock: Some(launch::launch_file::Clock::Realtime),
        time_scale: Some(1.0),
        timeout: Some((ticks + super::WARMUP_TICKS) as f64 / rate + ROS2_STARTUP_S),
        quiet: true,
        ..Overrides::default()
    };
    let report = run::run_launch_file(&lf, &o, &out).map(|r| r.report);
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(robot.id() as i32, libc::SIGTERM) };
    let robot = robot
        .wait_with_output()
        .context("waiting for the bench robot")?;
    let r = report?;
    let measured: super::peer_result::Robot = serde_json::from_slice(&robot.stdout)
        .with_context(|| format!("reading the bench robot's JSON ({})", robot.status))?;
    let mut h = launch::stats::histogram();
    for ns in &measured.round_trips_ns {
        let _ = h.record(*ns);
    }
    let l = &r["latency_us"];
    Ok(json!({
        "ros_side": launch::stats::summary_us(&h),
        "ticks": measured.ticks,
        "unanswered": measured.unanswered,
        "zeronav_side": {"p50": l["p50"], "p99": l["p99"], "p999": l["p999"], "max": l["max"], "count": l["count"]},
        "breakdown": r["latency_breakdown_us"],
    }))
}
