//! The base-like side of the transport cases: an odometry-sized message out, a
//! command-sized answer back, through the IPC layer or over a Unix socket with JSON.

use super::peer::spawn_peer;
use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{Node, Ticker, WaitStrategy, Waiter};
use shared_types::messages::*;
use shared_types::topics::*;
use std::io::{Read, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::Child;
use std::time::{Duration, Instant};

/// Odometry as a user would serialise it for a socket.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub(super) struct OdomWire {
    pub(super) seq: u64,
    pub(super) stamp_ns: u64,
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) yaw: f64,
    pub(super) v: f64,
    pub(super) w: f64,
}

/// A command as a user would serialise it for a socket.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub(super) struct CmdWire {
    pub(super) odom_seq: u64,
    pub(super) odom_stamp_ns: u64,
    pub(super) v: f64,
    pub(super) w: f64,
}

/// Waits for `child` to exit (its CPU is measured while it runs).
pub(super) fn reap(mut child: Child) {
    let _ = child.wait();
}

/// The base-like side of one transport case, connected to its planner-like peer process.
/// `lab bench latency` drives it at a rate; the criterion benchmark `transport` drives the
/// same code, so the two measure one thing.
pub trait Exchange {
    /// Sends one odometry-sized message and waits for the command that answers it; returns
    /// the round trip \[ns\].
    fn round_trip(&mut self) -> anyhow::Result<u64>;
    /// Sleeps until the next tick as this kind of base would: the IPC layer's on a
    /// [`Ticker`] (as sim-base does), the socket's with a plain timed sleep (as a loop written
    /// against a socket would, and which suits the socket better than the ticker).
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
        let ns = launch::run::unique_namespace("bench");
        let node = Node::new(&ns, "bench-base")?;
        let odom = node.publisher::<OdomTopic>()?;
        let cmd = node.subscriber::<CmdVelTopic>()?;
        let status = node.subscriber::<StatusTopic>()?;
        let name = strategy.name();
        let peer = spawn_peer(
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
        let peer = spawn_peer(peer_exe, &["--uds", path.to_str().unwrap_or_default()])?;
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

pub(super) fn uds_path() -> PathBuf {
    std::env::temp_dir().join(format!(
        "zeronav-bench-{}-{}.sock",
        std::process::id(),
        monotonic_ns() % 1_000_000
    ))
}

pub(super) fn connect(path: &Path) -> anyhow::Result<UnixStream> {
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

pub(super) fn uds_exchange(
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
