//! The Zenoh side of `launch bench latency`, run inside a loopback-only network namespace:
//! the `zenoh` transport case. A base-like process publishes odometry-sized messages and waits
//! for the cmd_vel-sized answer (carrying its sequence number) from a planner-like process
//! that answers at once, over Zenoh pub/sub with the `zenoh` crate's defaults (peer mode, TCP)
//! on a loopback endpoint, scouting off: the round trip `adaptive`, `block`, `spin` and `uds`
//! measure over shared memory and a socket.

use shared_types::ipc::{Endpoints, Node};
use shared_types::messages::{CmdVel, Odometry};
use shared_types::ping::PingLink;
use shared_types::ping::PingResult;
use std::time::{Duration, Instant};
use zenoh::Wait;

/// The case's key expressions: apart from any tunnel's.
const ODOM_KEY: &str = "zeronav_bench/odom";
const CMD_KEY: &str = "zeronav_bench/cmd_vel";
/// Where the base-like side listens and the planner-like side connects.
const ENDPOINT: &str = "tcp/127.0.0.1:7451";
/// How long the planner-like side waits for odometry before it decides the run is over.
const ECHO_IDLE: Duration = Duration::from_secs(3);

fn open_zenoh(endpoints: Endpoints) -> anyhow::Result<zenoh::Session> {
    let config = crate::endpoints::zenoh_config(&endpoints, &Default::default(), 100)
        .map_err(anyhow::Error::msg)?;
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

/// The base-like side: listens, starts `echo_exe bench-echo`, then `warmup + ticks` round
/// trips at `rate`, the last `ticks` counted.
pub fn ping(
    echo_exe: &std::path::Path,
    ticks: u64,
    rate: f64,
    warmup: u64,
) -> anyhow::Result<PingResult> {
    shared_types::ping::ping(echo_exe, ticks, rate, warmup, || {
        let session = open_zenoh(Endpoints {
            listen: vec![ENDPOINT.into()],
            connect: Vec::new(),
        })?;
        let odom = session.declare_publisher(ODOM_KEY).wait().map_err(zerr)?;
        let cmd = session.declare_subscriber(CMD_KEY).wait().map_err(zerr)?;
        Ok(ZenohPing {
            _session: session,
            odom,
            cmd,
        })
    })
}

/// The base-like side's Zenoh publisher and subscriber.
struct ZenohPing {
    _session: zenoh::Session,
    odom: zenoh::pubsub::Publisher<'static>,
    cmd: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
}

impl PingLink for ZenohPing {
    fn send(&mut self, seq: u64) -> anyhow::Result<()> {
        self.odom
            .put(message(seq, size_of::<Odometry>()))
            .wait()
            .map_err(zerr)
    }

    fn answer_until(&mut self, deadline: Instant) -> anyhow::Result<Option<u64>> {
        let left = deadline.saturating_duration_since(Instant::now());
        loop {
            let Some(answer) = self.cmd.recv_timeout(left).map_err(zerr)? else {
                return Ok(None);
            };
            // a malformed answer is not one
            if let Some(seq) = seq_of(&answer.payload().to_bytes()) {
                return Ok(Some(seq));
            }
        }
    }
}
