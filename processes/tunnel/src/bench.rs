//! The Zenoh side of `launch bench latency`, run inside a loopback-only network namespace:
//! the `zenoh` transport case. A base-like process publishes odometry-sized messages and waits
//! for the cmd_vel-sized answer (carrying its sequence number) from a planner-like process
//! that answers at once, over Zenoh pub/sub with the `zenoh` crate's defaults (peer mode, TCP)
//! on a loopback endpoint, scouting off: the round trip `adaptive`, `block`, `spin` and `uds`
//! measure over shared memory and a socket.

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use shared_types::clock::{monotonic_ns, process_cpu_seconds};
use shared_types::ipc::{Endpoints, Node};
use shared_types::messages::{CmdVel, Odometry};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// The case's key expressions: apart from any tunnel's.
const ODOM_KEY: &str = "zeronav_bench/odom";
const CMD_KEY: &str = "zeronav_bench/cmd_vel";
/// Where the base-like side listens and the planner-like side connects.
const ENDPOINT: &str = "tcp/127.0.0.1:7451";
/// How long the planner-like side waits for odometry before it decides the run is over.
const ECHO_IDLE: Duration = Duration::from_secs(3);
/// How long the base-like side waits for the first answer (connection and declarations).
const MATCH_TIMEOUT: Duration = Duration::from_secs(20);

/// What the base-like side measured: every counted round trip, and the CPU both processes
/// used over the wall time that counted them.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PingResult {
    /// Round trips \[ns\], in order.
    pub round_trips_ns: Vec<u64>,
    /// CPU time of both processes while counting \[s\].
    pub cpu_s: f64,
    /// Wall time while counting \[s\].
    pub wall_s: f64,
}

fn open_zenoh(endpoints: Endpoints) -> anyhow::Result<zenoh::Session> {
    let config = crate::endpoints::zenoh_config(&endpoints, 100).map_err(anyhow::Error::msg)?;
    zenoh::open(config)
        .wait()
        .map_err(|e| anyhow::anyhow!("opening the Zenoh session: {e}"))
}

fn zerr(e: zenoh::Error) -> anyhow::Error {
    anyhow::anyhow!("{e}")
}

/// A message of `len` bytes whose first eight are `seq`.
fn message(seq: u64, len: usize) -> Vec<u8> {
    let mut m = vec![0u8; len.max(8)];
    m[..8].copy_from_slice(&seq.to_le_bytes());
    m
}

fn seq_of(bytes: &[u8]) -> Option<u64> {
    Some(u64::from_le_bytes(bytes.get(..8)?.try_into().ok()?))
}

/// The planner-like side: answers every odometry-sized message with a cmd_vel-sized one
/// carrying its sequence number, until SIGTERM or [`ECHO_IDLE`] without one.
pub fn echo() -> anyhow::Result<()> {
    let _ = Node::termination_requested();
    let session = open_zenoh(Endpoints {
        listen: Vec::new(),
        connect: vec![ENDPOINT.into()],
    })?;
    let odom = session.declare_subscriber(ODOM_KEY).wait().map_err(zerr)?;
    let cmd = session.declare_publisher(CMD_KEY).wait().map_err(zerr)?;
    while !Node::termination_requested() {
        let Some(sample) = odom.recv_timeout(ECHO_IDLE).map_err(zerr)? else {
            break;
        };
        if let Some(seq) = seq_of(&sample.payload().to_bytes()) {
            cmd.put(message(seq, size_of::<CmdVel>()))
                .wait()
                .map_err(zerr)?;
        }
    }
    Ok(())
}

/// The base-like side: starts `echo_exe bench-echo`, then `warmup + ticks` round trips at
/// `rate`, the last `ticks` counted.
pub fn ping(
    echo_exe: &std::path::Path,
    ticks: u64,
    rate: f64,
    warmup: u64,
) -> anyhow::Result<PingResult> {
    let session = open_zenoh(Endpoints {
        listen: vec![ENDPOINT.into()],
        connect: Vec::new(),
    })?;
    let mut peer = std::process::Command::new(echo_exe)
        .arg("bench-echo")
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .spawn()
        .with_context(|| format!("starting {} bench-echo", echo_exe.display()))?;
    let result = ping_peer(&session, peer.id(), ticks, rate, warmup);
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(peer.id() as i32, libc::SIGTERM) };
    let _ = peer.wait();
    result
}

fn ping_peer(
    session: &zenoh::Session,
    peer: u32,
    ticks: u64,
    rate: f64,
    warmup: u64,
) -> anyhow::Result<PingResult> {
    let odom = session.declare_publisher(ODOM_KEY).wait().map_err(zerr)?;
    let cmd = session.declare_subscriber(CMD_KEY).wait().map_err(zerr)?;
    let period = Duration::from_secs_f64(1.0 / rate);
    let send = |seq: u64| {
        odom.put(message(seq, size_of::<Odometry>()))
            .wait()
            .map_err(zerr)
    };
    // connection and declarations: odometry until the first answer comes back
    let matched = Instant::now() + MATCH_TIMEOUT;
    let mut seq = 0u64;
    loop {
        seq += 1;
        send(seq)?;
        if cmd.recv_timeout(period).map_err(zerr)?.is_some() {
            break;
        }
        if Instant::now() > matched {
            bail!("no answer from the planner-like side within {MATCH_TIMEOUT:?}");
        }
    }
    let both_cpu = || process_cpu_seconds(std::process::id()) + process_cpu_seconds(peer);
    let mut out = PingResult {
        round_trips_ns: Vec::with_capacity(ticks as usize),
        cpu_s: 0.0,
        wall_s: 0.0,
    };
    let mut next = Instant::now();
    let (mut t0, mut cpu0) = (Instant::now(), both_cpu());
    for i in 0..warmup + ticks {
        if i == warmup {
            (t0, cpu0) = (Instant::now(), both_cpu());
        }
        next += period;
        seq += 1;
        let sent = monotonic_ns();
        send(seq)?;
        // the answer to this message (an older one's, late, is skipped)
        let round_trip = loop {
            match cmd.recv_timeout(MATCH_TIMEOUT).map_err(zerr)? {
                Some(a) if seq_of(&a.payload().to_bytes()) == Some(seq) => {
                    break monotonic_ns() - sent
                }
                Some(_) => continue,
                None => bail!("message {seq} got no answer within {MATCH_TIMEOUT:?}"),
            }
        };
        if i >= warmup {
            out.round_trips_ns.push(round_trip);
        }
        if let Some(left) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(left);
        }
    }
    out.wall_s = t0.elapsed().as_secs_f64();
    out.cpu_s = both_cpu() - cpu0;
    Ok(out)
}
