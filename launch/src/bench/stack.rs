//! The real stack at the benchmark's rate: four processes on the paper map, scheduled
//! normally, and with the control loop's two ends at a real-time priority on CPUs of their
//! own.

use crate::run::{self, Overrides};
use serde_json::{json, Value};
use std::path::Path;

/// The real-time priority of the control loop's two ends in `stack_rt`: above every ordinary
/// process, below the kernel's own real-time threads.
pub const STACK_RT_PRIORITY: u8 = 10;

/// The stack on the paper map; with `realtime`, the base on CPU 0 and the local planner on
/// CPU 1 (on a machine with two or more) at [`STACK_RT_PRIORITY`]; with `observe`, the
/// launcher observing `cmd_vel` beside the base's receipts (what it costs the loop, and how
/// much later than the base it has each command: `observer_lag`); with `viewer`, the viewer
/// beside it recording the run (what watching and recording cost the loop).
pub(super) fn stack(
    launch_dir: &Path,
    ticks: u64,
    rate: f64,
    realtime: bool,
    observe: bool,
    viewer: bool,
) -> anyhow::Result<Value> {
    let out = std::env::temp_dir().join(format!("zeronav-bench-stack-{}", std::process::id()));
    let recording = out.join("stack.mcap");
    let _ = std::fs::remove_file(&recording);
    let o = Overrides {
        clock: Some(crate::launch_file::Clock::Realtime),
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
    let mut lf = crate::launch_file::LaunchFile::load(&launch_dir.join("paper.toml"))?;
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
    std::fs::create_dir_all(&out)?;
    let file = out.join("launch.toml");
    std::fs::write(&file, toml::to_string(&lf)?)?;
    let r = run::run(&file, &o, &out)?.report;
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
    }))
}
