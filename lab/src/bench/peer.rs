//! The planner-like side of the benchmark cases, run as `lab bench-peer`: it answers
//! every odometry message (or grid) at once, computing nothing.

use super::exchange::{CmdWire, OdomWire};
use super::grid::BenchGridTopic;
use anyhow::Context;
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{Node, WaitStrategy, Waiter};
use shared_types::messages::*;
use shared_types::topics::*;
use std::io::{Read, Write};
use std::os::unix::net::UnixListener;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Starts `exe bench-peer ARGS` (`lab` is its own bench peer).
pub(super) fn spawn_peer(exe: &Path, args: &[&str]) -> anyhow::Result<Child> {
    Command::new(exe)
        .arg("bench-peer")
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .with_context(|| format!("starting the bench peer {}", exe.display()))
}

/// This executable: `lab` is its own bench peer.
pub(super) fn this_exe() -> anyhow::Result<std::path::PathBuf> {
    std::env::current_exe().context("finding the lab executable")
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
