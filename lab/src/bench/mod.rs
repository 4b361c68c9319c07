//! `lab bench latency`: the control loop's round trip measured side by side in one run.
//!
//! - `transport`: a base-like process (this one) sends odometry-sized messages at the rate and
//!   waits for a cmd_vel-sized answer from a planner-like process that computes nothing:
//!   through the IPC layer with each waiting strategy, and over a blocking Unix domain socket
//!   with serde (JSON) serialisation, what a user would otherwise write. The four cases run
//!   in interleaved rounds, each with a fresh peer whose first ticks are not counted.
//!   `ros2_dds` is the same round trip over ROS 2 (`nav_msgs/Odometry` out, a
//!   `TwistStamped` back, reliable QoS, RustDDS through ros2-client) between two ros2-bridge
//!   processes inside a network namespace with only loopback ([`launch::netns`]); `zenoh` the
//!   same over Zenoh pub/sub (the `zenoh` crate's defaults, TCP on loopback, scouting off)
//!   between two zeronav-tunnel processes, in a namespace of its own too; `zenoh_tls` the same
//!   over mutual TLS (certificates made for the run, as `launch certs` makes the tunnels').
//! - `grid_1m`: a 1,000,000-cell grid every 2 ms (on a fixed schedule), through the IPC layer
//!   with its default waiting strategy on both sides and over the blocking Unix socket.
//!   `p50`/`p99` are its delivery (from the sender's stamp until the receiver holds the grid,
//!   one way, as the stack's "odom delivery"); `round_trip` adds the small acknowledgement
//!   that answers it. `tunnel`: the grid as the `map` topic from one domain to another through
//!   two zeronav-tunnel processes (Zenoh over TCP on loopback, in a loopback-only namespace),
//!   every 20 ms, its delivery only; `tunnel_tls` the same over mutual TLS.
//! - `stack`: the real four processes on the paper map at the rate, scheduled as
//!   `launch/paper.toml` leaves them (normally); `stack_rt`: the same with the base and the
//!   local planner at SCHED_FIFO priority [`STACK_RT_PRIORITY`] on CPUs of their own (see
//!   [`launch::sched`]), where the machine allows it. Each reports the scheduling it got.
//! - `stack_viewer`: `stack` with the viewer beside it, recording the run to MCAP (and so the
//!   local planner publishing its rollouts every cycle): what watching a run costs the loop.
//! - `stack_observed`: `stack` with the launcher also observing `cmd_vel` (as it does for a
//!   base that sends no receipts): what observing costs the loop, and how much later than
//!   the base the launcher has each command.
//! - `stack_ros2`: the stack with a ROS 2 robot (`ros2-bridge bench-robot`, on DDS) behind
//!   ros2-bridge (`launch/ros2-base.toml`), inside a loopback-only namespace: from each
//!   odometry message the robot publishes to the first twist it receives (`ros_side`), and
//!   the part of it inside zeronav, bridge to bridge (`zeronav_side`).
//! - `host_stalls`: what the machine itself does to a thread on each CPU, just before `stack`
//!   and just after `stack_rt` ([`crate::host`]): the time a spinning thread lost to stalls,
//!   how many stalls of 20/50/100 us and more, and how late a thread sleeping to each tick of
//!   the rate is woken. A loop's p99 can be no better than that.
//!
//! CPU is the run time of both processes over the counted ticks, as a percent of one core.

mod exchange;
mod grid;
mod peer;
mod stack;

pub use exchange::{Exchange, IpcExchange, UdsExchange};
pub use peer::{peer_ipc, peer_uds};
pub use stack::{stack_ros2_inside, STACK_RT_PRIORITY};

use crate::host;
use anyhow::{bail, Context};
use hdrhistogram::Histogram;
use launch::stats::{histogram, summary_us};
use peer::this_exe;
use serde_json::{json, Value};
use shared_types::clock::process_cpu_seconds;
use shared_types::ipc::WaitStrategy;
use std::path::Path;
use std::time::{Duration, Instant};

/// The transport cases run in this many rounds, interleaved: this VM's load drifts over
/// seconds, and so a slow stretch is shared by every case instead of landing on one.
const ROUNDS: u64 = 4;
/// Ticks at the start of each round that are not counted, for every transport: each round
/// starts a fresh peer, whose adaptive waiter learns the period and the answer's delay anew.
const WARMUP_TICKS: u64 = 20;

/// One transport case summed over its rounds: the counted round trips, and the CPU time of
/// both sides over the wall time that counted them.
struct Tally {
    round_trips: Histogram<u64>,
    cpu_s: f64,
    wall_s: f64,
}

impl Tally {
    fn new() -> Self {
        Tally {
            round_trips: histogram(),
            cpu_s: 0.0,
            wall_s: 0.0,
        }
    }

    /// `{p50, p90, p99, p999, max, count, cpu_percent}`.
    fn stats(&self) -> Value {
        let mut v = summary_us(&self.round_trips);
        v["cpu_percent"] = json!(self.cpu_s / self.wall_s.max(1e-9) * 100.0);
        v
    }
}

/// One round: `WARMUP_TICKS + ticks` round trips at `rate`, the last `ticks` counted into
/// `tally` with the CPU of both processes over them.
fn periodic(tally: &mut Tally, mut ex: impl Exchange, ticks: u64, rate: f64) -> anyhow::Result<()> {
    let period = Duration::from_secs_f64(1.0 / rate);
    let both_cpu = |ex: &dyn Exchange| {
        process_cpu_seconds(std::process::id()) + process_cpu_seconds(ex.peer_pid())
    };
    let mut next = Instant::now();
    let mut tick = |ex: &mut dyn Exchange| -> anyhow::Result<u64> {
        next += period;
        let round_trip = ex.round_trip()?;
        ex.sleep_until(next);
        Ok(round_trip)
    };
    for _ in 0..WARMUP_TICKS {
        tick(&mut ex)?;
    }
    let (t0, cpu0) = (Instant::now(), both_cpu(&ex));
    for _ in 0..ticks {
        let _ = tally.round_trips.record(tick(&mut ex)?);
    }
    tally.wall_s += t0.elapsed().as_secs_f64();
    tally.cpu_s += both_cpu(&ex) - cpu0;
    ex.finish();
    Ok(())
}

/// The transport cases, `ticks` counted round trips each, in [`ROUNDS`] interleaved rounds.
fn transport(ticks: u64, rate: f64) -> anyhow::Result<Value> {
    const STRATEGIES: [WaitStrategy; 3] = [
        WaitStrategy::Adaptive,
        WaitStrategy::Block,
        WaitStrategy::Spin,
    ];
    let mut ipc: Vec<Tally> = STRATEGIES.iter().map(|_| Tally::new()).collect();
    let mut uds = Tally::new();
    let mut ros2 = Tally::new();
    let mut zenoh = Tally::new();
    let mut zenoh_tls = Tally::new();
    for round in 0..ROUNDS {
        let n = ticks / ROUNDS + u64::from(round < ticks % ROUNDS);
        if n == 0 {
            continue;
        }
        for (s, tally) in STRATEGIES.iter().zip(&mut ipc) {
            let ex = IpcExchange::start(&this_exe()?, *s, WARMUP_TICKS + n)?;
            periodic(tally, ex, n, rate)?;
        }
        periodic(&mut uds, UdsExchange::start(&this_exe()?)?, n, rate)?;
        isolated_ping(&mut ros2, "ros2-bridge", "ros2_dds", n, rate, &[])?;
        isolated_ping(&mut zenoh, "zeronav-tunnel", "zenoh", n, rate, &[])?;
        isolated_ping(
            &mut zenoh_tls,
            "zeronav-tunnel",
            "zenoh_tls",
            n,
            rate,
            &["--tls"],
        )?;
    }
    let mut out = serde_json::Map::new();
    for (s, tally) in STRATEGIES.iter().zip(&ipc) {
        out.insert(s.name().into(), tally.stats());
    }
    out.insert("uds".into(), uds.stats());
    out.insert("ros2_dds".into(), ros2.stats());
    out.insert("zenoh".into(), zenoh.stats());
    out.insert("zenoh_tls".into(), zenoh_tls.stats());
    Ok(Value::Object(out))
}

/// One round of a case run by `program bench-ping` inside a network namespace of its own
/// ([`launch::netns`]), each round after [`WARMUP_TICKS`] uncounted ones: `ros2_dds` (two
/// ros2-bridge processes over DDS, RustDDS, reliable) and `zenoh` (two zeronav-tunnel
/// processes over Zenoh pub/sub, TCP; `extra` `--tls` for mutual TLS), all on loopback.
fn isolated_ping(
    tally: &mut Tally,
    program: &str,
    case: &str,
    ticks: u64,
    rate: f64,
    extra: &[&str],
) -> anyhow::Result<()> {
    let exe = launch::run::resolve(program);
    let (ticks, rate, warmup) = (
        ticks.to_string(),
        rate.to_string(),
        WARMUP_TICKS.to_string(),
    );
    let mut args = vec![
        "bench-ping",
        "--ticks",
        &ticks,
        "--rate",
        &rate,
        "--warmup",
        &warmup,
    ];
    args.extend_from_slice(extra);
    let out = launch::netns::isolated(&exe, &args)
        .stderr(std::process::Stdio::inherit())
        .output()
        .with_context(|| {
            format!(
                "starting {} bench-ping in a network namespace",
                exe.display()
            )
        })?;
    if !out.status.success() {
        bail!("the {case} case failed ({})", out.status);
    }
    let r: shared_types::ping::PingResult =
        serde_json::from_slice(&out.stdout).context("reading bench-ping's JSON")?;
    for ns in r.round_trips_ns {
        let _ = tally.round_trips.record(ns);
    }
    tally.cpu_s += r.cpu_s;
    tally.wall_s += r.wall_s;
    Ok(())
}

/// What ros2-bridge's bench robot prints (the launcher does not link the bridge).
mod peer_result {
    /// `bench-robot`'s result.
    #[derive(serde::Deserialize)]
    pub(super) struct Robot {
        pub(super) ticks: u64,
        pub(super) round_trips_ns: Vec<u64>,
        pub(super) unanswered: u64,
    }
}

/// Most grids the tunnel case sends (each a megabyte through Zenoh's TCP).
const TUNNEL_GRIDS: u64 = 100;

/// How long each of the machine's probes runs before the stack cases and after them
/// ([`host::probe`]): long enough to see the rarer long stalls, short beside the run.
const HOST_PROBE: Duration = Duration::from_secs(2);

/// Runs every case and returns the one JSON object `--json` prints.
pub fn latency(launch_dir: &Path, ticks: u64, rate: f64) -> anyhow::Result<Value> {
    if ticks == 0 || !(rate.is_finite() && rate > 0.0) {
        bail!("--ticks must be > 0 and --rate > 0");
    }
    let grid_count = (ticks / 10).clamp(20, 500);
    let transport = transport(ticks, rate)?;
    let grid_1m = json!({
        "iceoryx2": grid::grid_ipc(grid_count)?,
        "uds": grid::grid_uds(grid_count)?,
        "tunnel": grid::grid_tunnel(grid_count.min(TUNNEL_GRIDS), false)?,
        "tunnel_tls": grid::grid_tunnel(grid_count.min(TUNNEL_GRIDS), true)?,
    });
    let period = Duration::from_secs_f64(1.0 / rate);
    let host_before = host::probe(HOST_PROBE, period);
    let case = stack::StackCase::default();
    let stack_normal = stack::stack(launch_dir, ticks, rate, case)?;
    let stack_localized = stack::stack(
        launch_dir,
        ticks,
        rate,
        stack::StackCase {
            localizer: true,
            ..case
        },
    )?;
    let stack_viewer = stack::stack(
        launch_dir,
        ticks,
        rate,
        stack::StackCase {
            viewer: true,
            ..case
        },
    )?;
    let stack_observed = stack::stack(
        launch_dir,
        ticks,
        rate,
        stack::StackCase {
            observe: true,
            ..case
        },
    )?;
    let stack_rt = stack::stack(
        launch_dir,
        ticks,
        rate,
        stack::StackCase {
            realtime: true,
            ..case
        },
    )?;
    let stack_ros2 = stack::stack_ros2(launch_dir, ticks, rate)?;
    let host_after = host::probe(HOST_PROBE, period);
    Ok(json!({
        "ticks": ticks,
        "rate_hz": rate,
        "transport": transport,
        "rounds": ROUNDS,
        "warmup_ticks": WARMUP_TICKS,
        "grid_1m": grid_1m,
        "stack": stack_normal,
        "stack_localized": stack_localized,
        "stack_viewer": stack_viewer,
        "stack_observed": stack_observed,
        "stack_rt": stack_rt,
        "stack_ros2": stack_ros2,
        "host_stalls": {"before_stack": host_before, "after_stack_rt": host_after},
    }))
}

/// The human-readable table.
pub fn table(v: &Value) -> String {
    let f = |x: &Value| x.as_f64().map_or("-".into(), |x| format!("{x:.1}"));
    let mut s = format!(
        "control-loop latency, {} ticks at {} Hz in {} interleaved rounds (round trip, us)\n",
        v["ticks"], v["rate_hz"], v["rounds"]
    );
    s += &format!(
        "{:<22} {:>8} {:>8} {:>8} {:>8} {:>9} {:>8}\n",
        "transport", "p50", "p90", "p99", "p99.9", "max", "cpu %"
    );
    for k in [
        "adaptive",
        "block",
        "spin",
        "uds",
        "ros2_dds",
        "zenoh",
        "zenoh_tls",
    ] {
        let t = &v["transport"][k];
        s += &format!(
            "{:<22} {:>8} {:>8} {:>8} {:>8} {:>9} {:>8}\n",
            k,
            f(&t["p50"]),
            f(&t["p90"]),
            f(&t["p99"]),
            f(&t["p999"]),
            f(&t["max"]),
            f(&t["cpu_percent"])
        );
    }
    let g = &v["grid_1m"];
    for (what, key) in [("delivery", None), ("round trip", Some("round_trip"))] {
        let at = |t: &str, q: &str| match key {
            None => f(&g[t][q]),
            Some(k) => f(&g[t][k][q]),
        };
        s += &format!(
            "{}1,000,000-cell grid {:<11} iceoryx2 p50 {} p99 {}    uds p50 {} p99 {}\n",
            if key.is_none() { "\n" } else { "" },
            what,
            at("iceoryx2", "p50"),
            at("iceoryx2", "p99"),
            at("uds", "p50"),
            at("uds", "p99")
        );
    }
    s += &format!(
        "1,000,000-cell grid through the tunnel (Zenoh, TCP on loopback) delivery p50 {} p99 {}\n",
        f(&g["tunnel"]["p50"]),
        f(&g["tunnel"]["p99"])
    );
    s += &format!(
        "1,000,000-cell grid through the tunnel over mutual TLS          delivery p50 {} p99 {}\n",
        f(&g["tunnel_tls"]["p50"]),
        f(&g["tunnel_tls"]["p99"])
    );
    for key in [
        "stack",
        "stack_localized",
        "stack_viewer",
        "stack_observed",
        "stack_rt",
    ] {
        let st = &v[key];
        let b = &st["breakdown"];
        let sched = &st["scheduling"];
        s += &format!(
            "\n{key} ({}, paper map, DWA)  p50 {} p99 {} p99.9 {} max {}\n  odom delivery p50 {} p90 {} p99 {} | compute p50 {} p99 {} | cmd delivery p50 {} p90 {} p99 {}\n  base {} | local planner {}\n",
            if st["localizer_cpu_percent"].is_number() {
                "5 processes, the localizer too"
            } else {
                "4 processes"
            },
            f(&st["p50"]), f(&st["p99"]), f(&st["p999"]), f(&st["max"]),
            f(&b["odom_delivery"]["p50"]), f(&b["odom_delivery"]["p90"]), f(&b["odom_delivery"]["p99"]), f(&b["compute"]["p50"]), f(&b["compute"]["p99"]), f(&b["cmd_delivery"]["p50"]), f(&b["cmd_delivery"]["p90"]), f(&b["cmd_delivery"]["p99"]),
            sched["base"].as_str().unwrap_or("-"), sched["local_planner"].as_str().unwrap_or("-"),
        );
        if st["localizer_cpu_percent"].is_number() {
            s += &format!(
                "  the localizer used {} % of a core\n",
                f(&st["localizer_cpu_percent"])
            );
        }
        let lag = &st["observer_lag"];
        if lag.is_object() {
            s += &format!(
                "  the launcher had each command later than the base by p50 {} p99 {} (n = {})\n",
                f(&lag["p50"]),
                f(&lag["p99"]),
                lag["count"]
            );
        }
    }
    let r = &v["stack_ros2"];
    let (ros, zn) = (&r["ros_side"], &r["zeronav_side"]);
    s += &format!(
        "\nstack_ros2 (a ROS 2 robot behind ros2-bridge, DDS on loopback)  odometry -> twist on the robot p50 {} p90 {} p99 {} p99.9 {} max {} (n = {}, {} unanswered)\n  the same loop inside zeronav (bridge to bridge) p50 {} p99 {}\n",
        f(&ros["p50"]), f(&ros["p90"]), f(&ros["p99"]), f(&ros["p999"]), f(&ros["max"]), ros["count"], r["unanswered"],
        f(&zn["p50"]), f(&zn["p99"]),
    );
    let h = &v["host_stalls"];
    let (a, b) = (&h["before_stack"], &h["after_stack_rt"]);
    let both = |q: &dyn Fn(&Value) -> &Value| format!("{} | {}", f(q(a)), f(q(b)));
    s += &format!(
        "\nhost, a thread on each of {} CPUs for {} s spinning, then sleeping to each tick (before stack | after stack_rt)\n  time lost {} %; per CPU-second: {} stalls >= 20 us, {} >= 50 us, {} >= 100 us; longest {} us\n  timer wakes late p50 {} p99 {} max {} us\n",
        a["cpus"], a["seconds"],
        both(&|x| &x["lost_percent"]),
        both(&|x| &x["per_cpu_second"]["20"]),
        both(&|x| &x["per_cpu_second"]["50"]),
        both(&|x| &x["per_cpu_second"]["100"]),
        both(&|x| &x["longest_us"]),
        both(&|x| &x["wake_late_us"]["p50"]),
        both(&|x| &x["wake_late_us"]["p99"]),
        both(&|x| &x["wake_late_us"]["max"]),
    );
    s
}
