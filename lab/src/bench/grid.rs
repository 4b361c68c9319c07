//! The 1,000,000-cell grid's delivery: through the IPC layer (nothing copied: only the
//! header is rewritten), over a Unix socket (the whole grid written and read), and from one
//! domain to another through the tunnel (Zenoh over TCP).

use super::exchange::{connect, reap, uds_exchange, uds_path};
use super::peer::{spawn_peer, this_exe};
use anyhow::{bail, Context};
use hdrhistogram::Histogram;
use launch::stats::histogram;
use serde_json::{json, Value};
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{Domain, Node, WaitStrategy, Waiter};
use shared_types::messages::*;
use shared_types::topics::*;
use std::time::{Duration, Instant};

const GRID_CELLS: usize = 1_000_000;

shared_types::slice_topic! {
    /// The grid of the delivery case: the map's header and cells, with only the header
    /// checked, so what is timed is delivery (a map subscriber also checks every cell).
    pub(super) BenchGridTopic: [i8] + GridHeader, name = "bench_grid", history = 0, buffer = 2,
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

/// The header of the benchmark's grid: 1000 x 1000 cells of 5 cm.
fn grid_header(seq: u64, stamp_ns: u64) -> GridHeader {
    GridHeader {
        seq,
        stamp_ns,
        width: 1000,
        height: 1000,
        resolution: 0.05,
        ..GridHeader::default()
    }
}

/// How often the delivery case sends a grid: on a fixed schedule, as a map or costmap
/// publisher does, so a receiver can learn when the next one is due.
const GRID_PERIOD: Duration = Duration::from_millis(2);

pub(super) fn grid_ipc(count: u64) -> anyhow::Result<Value> {
    let ns = launch::run::unique_namespace("bench-grid");
    let node = Node::new(&ns, "bench-grid")?;
    let map = node.slice_publisher::<BenchGridTopic>(GRID_CELLS)?;
    let ack = node.subscriber::<CmdVelTopic>()?;
    let status = node.subscriber::<StatusTopic>()?;
    let child = spawn_peer(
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
        map.send_with(GRID_CELLS, |hdr, _cells| *hdr = grid_header(seq, stamp))?;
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

pub(super) fn grid_uds(count: u64) -> anyhow::Result<Value> {
    let path = uds_path();
    let child = spawn_peer(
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

/// How often the tunnel's delivery case sends a grid: each one is a megabyte on the network
/// side (Zenoh copies it into its frames), so at a tenth of the shared-memory case's rate.
const TUNNEL_GRID_PERIOD: Duration = Duration::from_millis(20);

/// How long one grid may take to cross once the ends have found each other.
const GRID_PATIENCE: Duration = Duration::from_secs(5);

/// The grid's delivery from one domain to another through two tunnels (`zeronav-tunnel`,
/// Zenoh over TCP on loopback, inside a network namespace of their own): the `map` topic
/// published in one domain and received in the other, as a map crosses to a robot. With
/// `tls`, over mutual TLS, with certificates `zeronav-tunnel certs` makes for the run.
pub(super) fn grid_tunnel(count: u64, tls: bool) -> anyhow::Result<Value> {
    let ns = launch::run::unique_namespace("bench-tunnel");
    let (from, to) = (Domain::named("bench-from")?, Domain::named("bench-to")?);
    let tunnel = launch::run::resolve("zeronav-tunnel");
    let t = tunnel.display();
    let certs = std::env::temp_dir().join(format!("zeronav-bench-certs-{ns}"));
    let (transport, credentials) = if tls {
        let made = std::process::Command::new(&tunnel)
            .arg("certs")
            .arg(&certs)
            .args(["--hosts", "bench-from,bench-to", "--days", "1"])
            .stdout(std::process::Stdio::null())
            .status()
            .context("zeronav-tunnel certs")?;
        if !made.success() {
            bail!("zeronav-tunnel certs {}: {made}", certs.display());
        }
        let c = certs.display();
        let files = |host: &str| {
            format!("--tls-ca {c}/ca.pem --tls-cert {c}/{host}.pem --tls-key {c}/{host}.key")
        };
        ("tls", [files("bench-from"), files("bench-to")])
    } else {
        ("tcp", [String::new(), String::new()])
    };
    let [from_tls, to_tls] = &credentials;
    // both ends in one namespace (its loopback joins them), stopped together; at the normal
    // scheduler (niceness 10), not SCHED_IDLE, which a machine busy with anything else
    // would starve: what is timed here is the tunnel itself
    let script = format!(
        "trap 'kill $A $B' TERM INT; \
         ZERONAV_DOMAIN=bench-from {t} --namespace {ns} --topic map --scheduling nice \
         --listen {transport}/127.0.0.1:7452 {from_tls} & A=$!; \
         ZERONAV_DOMAIN=bench-to {t} --namespace {ns} --topic map --scheduling nice \
         --connect {transport}/127.0.0.1:7452 {to_tls} & B=$!; \
         wait"
    );
    let mut ends = launch::netns::isolated("sh", &["-c", &script])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .context("starting the tunnels in a network namespace")?;
    let measured = (|| -> anyhow::Result<Value> {
        let stdout = ends.stdout.take().context("the tunnels' stdout")?;
        let mut lines = std::io::BufRead::lines(std::io::BufReader::new(stdout));
        for _ in 0..2 {
            match lines.next() {
                Some(Ok(l)) if l.trim() == "ready" => {}
                other => bail!("a tunnel did not start: {other:?}"),
            }
        }
        let sender = Node::in_domain(&from, &ns, "bench-grid")?;
        let receiver = Node::in_domain(&to, &ns, "bench-grid")?;
        let map = sender.slice_publisher::<MapTopic>(GRID_CELLS)?;
        let arrivals = receiver.slice_subscriber::<MapTopic>()?;
        let send = |seq: u64| -> anyhow::Result<u64> {
            map.prepare(GRID_CELLS)?;
            let stamp = monotonic_ns();
            map.send_with(GRID_CELLS, |hdr, _cells| *hdr = grid_header(seq, stamp))?;
            Ok(stamp)
        };
        // Until the two ends have found each other, a grid goes nowhere: grid 0, uncounted,
        // again every 100 ms until one arrives.
        let found = Instant::now() + Duration::from_secs(30);
        'finding: loop {
            send(0)?;
            let retry = Instant::now() + Duration::from_millis(100);
            while let Some(g) = arrivals.wait(retry.saturating_duration_since(Instant::now()))? {
                if g.user_header().seq == 0 {
                    break 'finding;
                }
            }
            if Instant::now() > found {
                bail!("no grid crossed the tunnel within 30 s");
            }
        }
        let mut delivery = histogram();
        let mut next = Instant::now();
        for seq in 1..=count {
            let stamp = send(seq)?;
            let deadline = Instant::now() + GRID_PATIENCE;
            loop {
                match arrivals.wait(deadline.saturating_duration_since(Instant::now()))? {
                    Some(g) if g.user_header().seq == seq => break,
                    Some(_) => continue,
                    None => bail!("grid {seq} did not cross the tunnel within {GRID_PATIENCE:?}"),
                }
            }
            let _ = delivery.record((monotonic_ns() - stamp).max(1));
            next += TUNNEL_GRID_PERIOD;
            shared_types::ipc::sleep_until(next);
        }
        let us = |q: f64| delivery.value_at_quantile(q) as f64 / 1e3;
        Ok(json!({"p50": us(0.5), "p99": us(0.99), "count": delivery.len()}))
    })();
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(ends.id() as i32, libc::SIGTERM) };
    let _ = ends.wait();
    let _ = std::fs::remove_dir_all(&certs);
    measured
}
