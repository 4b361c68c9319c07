//! The Zenoh side of `launch bench latency`, run inside a loopback-only network namespace:
//! the `zenoh` and `zenoh_tls` transport cases. A base-like process publishes odometry-sized
//! messages and waits for the cmd_vel-sized answer (carrying its sequence number) from a
//! planner-like process that answers at once, over Zenoh pub/sub with the `zenoh` crate's
//! defaults (peer mode, TCP) on a loopback endpoint, scouting off: the round trip `adaptive`,
//! `block`, `spin` and `uds` measure over shared memory and a socket. `zenoh_tls` is the same
//! over mutual TLS, with certificates made for the run as the tunnels' are.

use crate::endpoints::Security;
use crate::tls::TlsFiles;
use shared_types::ipc::{Endpoints, Node};
use shared_types::messages::{CmdVel, Odometry};
use shared_types::ping::PingLink;
use shared_types::ping::PingResult;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// The case's key expressions: apart from any tunnel's.
const ODOM_KEY: &str = "zeronav_bench/odom";
const CMD_KEY: &str = "zeronav_bench/cmd_vel";
/// Where the base-like side listens and the planner-like side connects (plain, and TLS).
const ENDPOINT: &str = "tcp/127.0.0.1:7451";
const TLS_ENDPOINT: &str = "tls/127.0.0.1:7453";
/// How long the planner-like side waits for odometry before it decides the run is over.
const ECHO_IDLE: Duration = Duration::from_secs(3);

/// The credentials of host `host` in a folder `certs::make` wrote.
pub fn host_files(dir: &Path, host: &str) -> TlsFiles {
    TlsFiles {
        ca: dir.join("ca.pem"),
        cert: dir.join(format!("{host}.pem")),
        key: dir.join(format!("{host}.key")),
    }
}

/// A session that listens (the base-like side) or connects, plain or over mutual TLS with
/// `host`'s credentials from `tls`.
fn open_zenoh(listen: bool, tls: Option<(&Path, &str)>) -> anyhow::Result<zenoh::Session> {
    let endpoint = vec![if tls.is_some() {
        TLS_ENDPOINT
    } else {
        ENDPOINT
    }
    .to_string()];
    let endpoints = if listen {
        Endpoints {
            listen: endpoint,
            connect: Vec::new(),
        }
    } else {
        Endpoints {
            listen: Vec::new(),
            connect: endpoint,
        }
    };
    let security = Security {
        tls: tls.map(|(dir, host)| host_files(dir, host)),
        insecure_tcp: false,
    };
    let config =
        crate::endpoints::zenoh_config(&endpoints, &security, 100).map_err(anyhow::Error::msg)?;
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
/// carrying its sequence number, until SIGTERM or [`ECHO_IDLE`] without one. With `tls`
/// (the folder the base-like side made), over mutual TLS as host `echo`.
pub fn echo(tls: Option<&Path>) -> anyhow::Result<()> {
    let _ = Node::termination_requested();
    let session = open_zenoh(false, tls.map(|d| (d, "echo")))?;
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
/// trips at `rate`, the last `ticks` counted. With `tls`, a CA and certificates for both
/// sides are made first into a folder of the run's own, and both links are mutual TLS.
pub fn ping(
    echo_exe: &Path,
    ticks: u64,
    rate: f64,
    warmup: u64,
    tls: bool,
) -> anyhow::Result<PingResult> {
    let certs = tls.then(bench_certs).transpose()?;
    let echo_args: Vec<String> = match &certs {
        Some(dir) => vec!["--tls-dir".into(), dir.to_string_lossy().into_owned()],
        None => Vec::new(),
    };
    let result = shared_types::ping::ping(echo_exe, &echo_args, ticks, rate, warmup, || {
        let session = open_zenoh(true, certs.as_deref().map(|d| (d, "ping")))?;
        let odom = session.declare_publisher(ODOM_KEY).wait().map_err(zerr)?;
        let cmd = session.declare_subscriber(CMD_KEY).wait().map_err(zerr)?;
        Ok(ZenohPing {
            _session: session,
            odom,
            cmd,
        })
    });
    if let Some(dir) = certs {
        let _ = std::fs::remove_dir_all(dir);
    }
    result
}

/// A CA and the certificates of `ping` and `echo`, in a fresh folder under the temporary one.
fn bench_certs() -> anyhow::Result<PathBuf> {
    let dir = std::env::temp_dir().join(format!("zeronav-bench-tls-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let hosts = ["ping", "echo"].map(|name| crate::certs::Host {
        name: name.into(),
        addresses: Vec::new(),
    });
    crate::certs::make(&dir, &hosts, 1)?;
    Ok(dir)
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
