//! `launch bench latency`: the control loop's round trip measured side by side in one run.
//!
//! - `transport`: a base-like process (this one) sends odometry-sized messages at the rate and
//!   waits for a cmd_vel-sized answer from a planner-like process that computes nothing:
//!   through the IPC layer with each waiting strategy, and over a blocking Unix domain socket
//!   with serde (JSON) serialisation, what a user would otherwise write. The four cases run
//!   in interleaved rounds, each with a fresh peer whose first ticks are not counted.
//! - `grid_1m`: a 1,000,000-cell grid every 2 ms (on a fixed schedule), through the IPC layer
//!   with its default waiting strategy on both sides and over the blocking Unix socket.
//!   `p50`/`p99` are its delivery (from the sender's stamp until the receiver holds the grid,
//!   one way, as the stack's "odom delivery"); `round_trip` adds the small acknowledgement
//!   that answers it.
//! - `stack`: the real four processes on the paper map at the rate, scheduled as
//!   `launch/paper.toml` leaves them (normally); `stack_rt`: the same with the base and the
//!   local planner at SCHED_FIFO priority [`STACK_RT_PRIORITY`] on CPUs of their own (see
//!   [`crate::sched`]), where the machine allows it. Each reports the scheduling it got.
//! - `host_stalls`: what the machine itself does to a thread on each CPU, just before `stack`
//!   and just after `stack_rt` ([`crate::host`]): the time a spinning thread lost to stalls,
//!   how many stalls of 20/50/100 us and more, and how late a thread sleeping to each tick of
//!   the rate is woken. A loop's p99 can be no better than that.
//!
//! CPU is the run time of both processes over the counted ticks, as a percent of one core.

use crate::host;
use crate::run::{self, Overrides};
use anyhow::{bail, Context};
use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{Node, Ticker, WaitStrategy, Waiter};
use shared_types::messages::*;
use shared_types::topics::*;
use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Odometry as a user would serialise it for a socket.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct OdomWire {
    seq: u64,
    stamp_ns: u64,
    x: f64,
    y: f64,
    yaw: f64,
    v: f64,
    w: f64,
}

/// A command as a user would serialise it for a socket.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct CmdWire {
    odom_seq: u64,
    odom_stamp_ns: u64,
    v: f64,
    w: f64,
}

/// Waits for `child` to exit (its CPU is measured while it runs: [`process_cpu_seconds`]).
fn reap(mut child: Child) {
    let _ = child.wait();
}

/// A histogram of nanoseconds from 1 ns to 10 s, to 3 significant digits.
pub(crate) fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 10_000_000_000, 3).expect("histogram bounds")
}

fn stats(h: &Histogram<u64>) -> Value {
    let q = |p: f64| h.value_at_quantile(p) as f64 / 1e3;
    json!({"p50": q(0.5), "p90": q(0.9), "p99": q(0.99), "p999": q(0.999), "max": h.max() as f64 / 1e3, "count": h.len()})
}

fn peer(exe: &Path, args: &[&str]) -> anyhow::Result<Child> {
    Command::new(exe)
        .arg("bench-peer")
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .with_context(|| format!("starting the bench peer {}", exe.display()))
}

/// This executable: `launch` is its own bench peer.
fn this_exe() -> anyhow::Result<std::path::PathBuf> {
    std::env::current_exe().context("finding the launch executable")
}

/// The base-like side of one transport case, connected to its planner-like peer process.
/// `launch bench latency` drives it at a rate; the criterion benchmark `transport` drives the
/// same code, so the two measure one thing.
pub trait Exchange {
    /// Sends one odometry-sized message and waits for the command that answers it; returns
    /// the round trip \[ns\].
    fn round_trip(&mut self) -> anyhow::Result<u64>;
    /// Sleeps until the next tick as this kind of base would: the IPC layer's on a
    /// [`Ticker`] (as sim-base does), the socket's with a plain timed sleep (as a loop written
    /// against a socket would; with the ticker its p50 measured 15 % higher, 36 against 31 us,
    /// four alternating runs).
    fn sleep_until(&mut self, tick: Instant);
    /// The peer process.
    fn peer_pid(&self) -> u32;
    /// Stops the peer and waits for it to exit.
    fn finish(self);
}

/// The exchange through the IPC layer with one waiting strategy on both sides.
pub struct IpcExchange {
    _node: Node,
    odom: shared_types::ipc::Publisher<OdomTopic>,
    cmd: shared_types::ipc::Subscriber<CmdVelTopic>,
    waiter: Waiter,
    ticker: Ticker,
    peer: Child,
    seq: u64,
}

impl IpcExchange {
    /// Starts `peer_exe bench-peer` with `strategy` for up to `ticks` answers and waits until
    /// it is ready.
    pub fn start(peer_exe: &Path, strategy: WaitStrategy, ticks: u64) -> anyhow::Result<Self> {
        let ns = format!(
            "bench-{}-{}",
            std::process::id(),
            monotonic_ns() % 1_000_000
        );
        let node = Node::new(&ns, "bench-base")?;
        let odom = node.publisher::<OdomTopic>()?;
        let cmd = node.subscriber::<CmdVelTopic>()?;
        let status = node.subscriber::<StatusTopic>()?;
        let name = strategy.name();
        let peer = peer(
            peer_exe,
            &[
                "--namespace",
                &ns,
                "--strategy",
                name,
                "--ticks",
                &ticks.to_string(),
            ],
        )?;
        if status.wait(Duration::from_secs(20))?.is_none() {
            bail!("the bench peer did not start");
        }
        std::thread::sleep(Duration::from_millis(100));
        Ok(IpcExchange {
            _node: node,
            odom,
            cmd,
            waiter: Waiter::new(strategy),
            ticker: Ticker::new(),
            peer,
            seq: 0,
        })
    }
}

impl Exchange for IpcExchange {
    fn round_trip(&mut self) -> anyhow::Result<u64> {
        self.seq += 1;
        let seq = self.seq;
        // the odometry is stamped after the send path is warm, as the base does
        self.odom.prepare()?;
        let stamp = monotonic_ns();
        let sent = Instant::now();
        self.odom.send(Odometry {
            seq,
            stamp_ns: stamp,
            ..Odometry::default()
        })?;
        loop {
            let answer =
                self.cmd
                    .wait_with(&mut self.waiter, Some(sent), sent + Duration::from_secs(1))?;
            match answer {
                Some(c) if c.odom_seq == seq => return Ok((monotonic_ns() - stamp).max(1)),
                Some(_) => continue,
                None => bail!("no answer to tick {seq} within 1 s"),
            }
        }
    }

    fn sleep_until(&mut self, tick: Instant) {
        self.ticker.sleep_until(tick);
    }

    fn peer_pid(&self) -> u32 {
        self.peer.id()
    }

    fn finish(self) {
        reap(self.peer)
    }
}

/// The same exchange over a blocking Unix domain socket with serde (JSON) messages.
pub struct UdsExchange {
    stream: UnixStream,
    reply: Vec<u8>,
    peer: Child,
    seq: u64,
}

impl UdsExchange {
    /// Starts `peer_exe bench-peer --uds` and connects to it.
    pub fn start(peer_exe: &Path) -> anyhow::Result<Self> {
        let path = uds_path();
        let peer = peer(peer_exe, &["--uds", path.to_str().unwrap_or_default()])?;
        let stream = connect(&path)?;
        Ok(UdsExchange {
            stream,
            reply: Vec::new(),
            peer,
            seq: 0,
        })
    }
}

impl Exchange for UdsExchange {
    fn round_trip(&mut self) -> anyhow::Result<u64> {
        self.seq += 1;
        let stamp = monotonic_ns();
        let msg = serde_json::to_vec(&OdomWire {
            seq: self.seq,
            stamp_ns: stamp,
            x: 3.0,
            y: 3.0,
            yaw: 0.0,
            v: 0.5,
            w: 0.0,
        })?;
        uds_exchange(&mut self.stream, &msg, &mut self.reply)?;
        let c: CmdWire = serde_json::from_slice(&self.reply)?;
        if c.odom_seq != self.seq {
            bail!("uds answer out of order");
        }
        Ok((monotonic_ns() - stamp).max(1))
    }

    fn sleep_until(&mut self, tick: Instant) {
        shared_types::ipc::sleep_until(tick);
    }

    fn peer_pid(&self) -> u32 {
        self.peer.id()
    }

    fn finish(self) {
        drop(self.stream);
        reap(self.peer)
    }
}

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
        let mut v = stats(&self.round_trips);
        v["cpu_percent"] = json!(self.cpu_s / self.wall_s.max(1e-9) * 100.0);
        v
    }
}

/// CPU time \[s\] of every thread of process `pid` so far, to the nanosecond
/// (`/proc/<pid>/task/*/schedstat`); 0 when it cannot be read.
fn process_cpu_seconds(pid: u32) -> f64 {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return 0.0;
    };
    let ns: u64 = tasks
        .flatten()
        .filter_map(|t| std::fs::read_to_string(t.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .sum();
    ns as f64 * 1e-9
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
    }
    let mut out = serde_json::Map::new();
    for (s, tally) in STRATEGIES.iter().zip(&ipc) {
        out.insert(s.name().into(), tally.stats());
    }
    out.insert("uds".into(), uds.stats());
    Ok(Value::Object(out))
}

/// The planner-like side over the IPC layer: answers every odometry message at once.
pub fn peer_ipc(
    namespace: &str,
    strategy: WaitStrategy,
    ticks: u64,
    grid_mode: bool,
) -> anyhow::Result<()> {
    let node = Node::new(namespace, "bench-planner")?;
    let odom = node.subscriber::<OdomTopic>()?;
    let cmd = node.publisher::<CmdVelTopic>()?;
    let status = node.publisher::<StatusTopic>()?;
    let grid = node.slice_subscriber::<BenchGridTopic>()?;
    status.send(Status::new(
        ProcessKind::LocalPlanner,
        StatusEvent::Ready,
        "bench",
    ))?;
    let mut waiter = Waiter::new(strategy);
    let mut answered = 0;
    let mut last = Instant::now();
    // the answer's send path is warmed while polling for what it answers
    let prepare_answer = || {
        let _ = cmd.prepare();
    };
    while answered < ticks
        && last.elapsed() < Duration::from_secs(3)
        && !Node::termination_requested()
    {
        let deadline = Instant::now() + Duration::from_millis(20);
        if grid_mode {
            let Some(g) = grid.wait_preparing(&mut waiter, None, deadline, prepare_answer)? else {
                continue;
            };
            // grid case: acknowledge with the header's seq and when the grid was in hand
            let received = monotonic_ns();
            let h = *g.user_header();
            cmd.send(CmdVel {
                odom_seq: h.seq,
                odom_stamp_ns: h.stamp_ns,
                receive_stamp_ns: received,
                ..CmdVel::default()
            })?;
            answered += 1;
            last = Instant::now();
            continue;
        }
        let Some(o) = odom.wait_preparing(&mut waiter, None, deadline, prepare_answer)? else {
            continue;
        };
        let now = monotonic_ns();
        cmd.send(CmdVel {
            odom_seq: o.seq,
            odom_stamp_ns: o.stamp_ns,
            receive_stamp_ns: now,
            send_stamp_ns: now,
            state: PlannerState::Tracking as u32,
            ..CmdVel::default()
        })?;
        answered += 1;
        last = Instant::now();
    }
    Ok(())
}

/// The planner-like side over a Unix socket.
pub fn peer_uds(path: &Path, grid: bool) -> anyhow::Result<()> {
    let listener = UnixListener::bind(path).with_context(|| path.display().to_string())?;
    let (mut stream, _) = listener.accept()?;
    let mut len = [0u8; 4];
    let mut buf = Vec::new();
    while stream.read_exact(&mut len).is_ok() {
        let n = u32::from_le_bytes(len) as usize;
        buf.resize(n, 0);
        stream.read_exact(&mut buf)?;
        let reply = if grid {
            // acknowledge with the first 8 bytes (the seq) and when the grid was in hand
            let mut ack = buf[..8].to_vec();
            ack.extend_from_slice(&monotonic_ns().to_le_bytes());
            ack
        } else {
            let o: OdomWire = serde_json::from_slice(&buf)?;
            serde_json::to_vec(&CmdWire {
                odom_seq: o.seq,
                odom_stamp_ns: o.stamp_ns,
                v: 0.0,
                w: 0.0,
            })?
        };
        stream.write_all(&(reply.len() as u32).to_le_bytes())?;
        stream.write_all(&reply)?;
    }
    let _ = std::fs::remove_file(path);
    Ok(())
}

fn uds_path() -> std::path::PathBuf {
    std::env::temp_dir().join(format!(
        "zeronav-bench-{}-{}.sock",
        std::process::id(),
        monotonic_ns() % 1_000_000
    ))
}

fn connect(path: &Path) -> anyhow::Result<UnixStream> {
    let start = Instant::now();
    loop {
        match UnixStream::connect(path) {
            Ok(s) => return Ok(s),
            Err(_) if start.elapsed() < Duration::from_secs(10) => {
                std::thread::sleep(Duration::from_millis(10))
            }
            Err(e) => return Err(e).with_context(|| path.display().to_string()),
        }
    }
}

fn uds_exchange(
    stream: &mut UnixStream,
    payload: &[u8],
    reply: &mut Vec<u8>,
) -> anyhow::Result<()> {
    stream.write_all(&(payload.len() as u32).to_le_bytes())?;
    stream.write_all(payload)?;
    let mut len = [0u8; 4];
    stream.read_exact(&mut len)?;
    reply.resize(u32::from_le_bytes(len) as usize, 0);
    stream.read_exact(reply)?;
    Ok(())
}

const GRID_CELLS: usize = 1_000_000;

shared_types::slice_topic! {
    /// The grid of the delivery case: the map's header and cells, with only the header
    /// checked, so what is timed is delivery (a map subscriber also checks every cell).
    BenchGridTopic: [i8] + GridHeader, name = "bench_grid", history = 0, buffer = 2,
    validate = check_grid_size
}

/// The delivery case's check: the header's size matches the cells.
fn check_grid_size(h: &GridHeader, cells: &[i8]) -> Result<(), shared_types::InvalidMessage> {
    if h.width as usize * h.height as usize == cells.len() {
        Ok(())
    } else {
        Err(shared_types::InvalidMessage::LengthMismatch {
            field: "width * height",
            header: h.width as usize * h.height as usize,
            slice: cells.len(),
        })
    }
}

/// How often the delivery case sends a grid: on a fixed schedule, as a map or costmap
/// publisher does, so a receiver can learn when the next one is due.
const GRID_PERIOD: Duration = Duration::from_millis(2);

fn grid_ipc(count: u64) -> anyhow::Result<Value> {
    let ns = format!(
        "bench-grid-{}-{}",
        std::process::id(),
        monotonic_ns() % 1_000_000
    );
    let node = Node::new(&ns, "bench-grid")?;
    let map = node.slice_publisher::<BenchGridTopic>(GRID_CELLS)?;
    let ack = node.subscriber::<CmdVelTopic>()?;
    let status = node.subscriber::<StatusTopic>()?;
    let child = peer(
        &this_exe()?,
        &[
            "--namespace",
            &ns,
            "--strategy",
            WaitStrategy::default().name(),
            "--ticks",
            &count.to_string(),
            "--grid",
        ],
    )?;
    if status.wait(Duration::from_secs(20))?.is_none() {
        bail!("the bench peer did not start");
    }
    std::thread::sleep(Duration::from_millis(100));
    let (mut delivery, mut round_trip) = (histogram(), histogram());
    let mut waiter = Waiter::new(WaitStrategy::default());
    let mut next = Instant::now();
    for seq in 1..=count {
        map.prepare(GRID_CELLS)?;
        let stamp = monotonic_ns();
        let sent = Instant::now();
        // the cells live in shared memory already (a planner or SLAM node writes them in
        // place): only the header is written per message, nothing is copied
        map.send_with(GRID_CELLS, |hdr, _cells| {
            *hdr = GridHeader {
                seq,
                stamp_ns: stamp,
                width: 1000,
                height: 1000,
                resolution: 0.05,
                ..GridHeader::default()
            }
        })?;
        let received = loop {
            match ack.wait_with(&mut waiter, Some(sent), sent + Duration::from_secs(2))? {
                Some(a) if a.odom_seq == seq => break a.receive_stamp_ns,
                Some(_) => continue,
                None => bail!("no acknowledgement for grid {seq}"),
            }
        };
        let _ = round_trip.record((monotonic_ns() - stamp).max(1));
        let _ = delivery.record(received.saturating_sub(stamp).max(1));
        next += GRID_PERIOD;
        shared_types::ipc::sleep_until(next);
    }
    reap(child);
    Ok(grid_stats(&delivery, &round_trip))
}

/// `{p50, p99}` of the delivery, and the same of the round trip.
fn grid_stats(delivery: &Histogram<u64>, round_trip: &Histogram<u64>) -> Value {
    let us = |h: &Histogram<u64>, q: f64| h.value_at_quantile(q) as f64 / 1e3;
    json!({
        "p50": us(delivery, 0.5),
        "p99": us(delivery, 0.99),
        "round_trip": {"p50": us(round_trip, 0.5), "p99": us(round_trip, 0.99)},
    })
}

fn grid_uds(count: u64) -> anyhow::Result<Value> {
    let path = uds_path();
    let child = peer(
        &this_exe()?,
        &["--uds", path.to_str().unwrap_or_default(), "--grid"],
    )?;
    let mut stream = connect(&path)?;
    let (mut delivery, mut round_trip) = (histogram(), histogram());
    let mut payload = vec![0u8; GRID_CELLS];
    let mut reply = Vec::new();
    let mut next = Instant::now();
    for seq in 1..=count {
        let stamp = monotonic_ns();
        payload[..8].copy_from_slice(&seq.to_le_bytes());
        uds_exchange(&mut stream, &payload, &mut reply)?;
        let _ = round_trip.record((monotonic_ns() - stamp).max(1));
        let ack: [u8; 16] = reply[..]
            .try_into()
            .context("the uds acknowledgement is not seq + stamp")?;
        if ack[..8] != seq.to_le_bytes() {
            bail!("uds acknowledgement out of order");
        }
        let received = u64::from_le_bytes(ack[8..].try_into().expect("8 bytes"));
        let _ = delivery.record(received.saturating_sub(stamp).max(1));
        next += GRID_PERIOD;
        shared_types::ipc::sleep_until(next);
    }
    drop(stream);
    reap(child);
    Ok(grid_stats(&delivery, &round_trip))
}

/// The real-time priority of the control loop's two ends in `stack_rt`: above every ordinary
/// process, below the kernel's own real-time threads.
pub const STACK_RT_PRIORITY: u8 = 10;

/// The stack on the paper map; with `realtime`, the base on CPU 0 and the local planner on
/// CPU 1 (on a machine with two or more) at [`STACK_RT_PRIORITY`].
fn stack(launch_dir: &Path, ticks: u64, rate: f64, realtime: bool) -> anyhow::Result<Value> {
    let out = std::env::temp_dir().join(format!("zeronav-bench-stack-{}", std::process::id()));
    let o = Overrides {
        clock: Some(crate::launch_file::Clock::Realtime),
        time_scale: Some(1.0),
        timeout: Some(ticks as f64 / rate),
        quiet: true,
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
    let l = &r["latency_us"];
    Ok(json!({
        "p50": l["p50"], "p99": l["p99"], "p999": l["p999"], "max": l["max"], "count": l["count"],
        "breakdown": r["latency_breakdown_us"],
        "scheduling": {
            "base": r["processes"]["base"]["scheduling"],
            "local_planner": r["processes"]["local-planner"]["scheduling"],
        },
    }))
}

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
    let grid_1m = json!({"iceoryx2": grid_ipc(grid_count)?, "uds": grid_uds(grid_count)?});
    let period = Duration::from_secs_f64(1.0 / rate);
    let host_before = host::probe(HOST_PROBE, period);
    let stack_normal = stack(launch_dir, ticks, rate, false)?;
    let stack_rt = stack(launch_dir, ticks, rate, true)?;
    let host_after = host::probe(HOST_PROBE, period);
    Ok(json!({
        "ticks": ticks,
        "rate_hz": rate,
        "transport": transport,
        "rounds": ROUNDS,
        "warmup_ticks": WARMUP_TICKS,
        "grid_1m": grid_1m,
        "stack": stack_normal,
        "stack_rt": stack_rt,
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
    for k in ["adaptive", "block", "spin", "uds"] {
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
    for key in ["stack", "stack_rt"] {
        let st = &v[key];
        let b = &st["breakdown"];
        let sched = &st["scheduling"];
        s += &format!(
            "\n{key} (4 processes, paper map, DWA)  p50 {} p99 {} p99.9 {} max {}\n  odom delivery p50 {} p90 {} p99 {} | compute p50 {} p99 {} | cmd delivery p50 {} p90 {} p99 {}\n  base {} | local planner {}\n",
            f(&st["p50"]), f(&st["p99"]), f(&st["p999"]), f(&st["max"]),
            f(&b["odom_delivery"]["p50"]), f(&b["odom_delivery"]["p90"]), f(&b["odom_delivery"]["p99"]), f(&b["compute"]["p50"]), f(&b["compute"]["p99"]), f(&b["cmd_delivery"]["p50"]), f(&b["cmd_delivery"]["p90"]), f(&b["cmd_delivery"]["p99"]),
            sched["base"].as_str().unwrap_or("-"), sched["local_planner"].as_str().unwrap_or("-"),
        );
    }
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
