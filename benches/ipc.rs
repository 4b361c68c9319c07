//! Round trips across two processes through the IPC layer (event-driven waiting, no spinning):
//! a 64-byte message answered by a 64-byte message, and a 1,000,000-cell grid answered by a
//! 64-byte acknowledgement.
//!
//! The benchmark binary starts a copy of itself as the peer (`ZERONAV_BENCH_PEER=<namespace>`),
//! which echoes every ping. The grid's cells are loaned in shared memory and sent without
//! being rewritten each iteration: what is measured is delivery, not filling a megabyte.
//!
//! Run: `cargo bench --bench ipc`.

use criterion::{criterion_group, Criterion};
use shared_types::ipc::{Node, ZeroCopySend};
use shared_types::validate::{InvalidMessage, Validate};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::bench::Ping64")]
struct Ping64 {
    seq: u64,
    filler: [u64; 7],
}

impl Validate for Ping64 {
    fn validate(&self) -> Result<(), InvalidMessage> {
        Ok(())
    }
}

shared_types::fixed_topic! {
    Ping: Ping64, name = "bench_ping", history = 0, buffer = 4
}
shared_types::fixed_topic! {
    Pong: Ping64, name = "bench_pong", history = 0, buffer = 4
}
shared_types::slice_topic! {
    GridPing: [i8] + Ping64, name = "bench_grid", history = 0, buffer = 2,
    validate = |_: &Ping64, _: &[i8]| Ok(())
}

const GRID_CELLS: usize = 1_000_000;
const TIMEOUT: Duration = Duration::from_secs(5);

/// The echo side: answers every ping and every grid with a pong carrying its seq.
fn peer(namespace: &str) {
    let node = Node::new(namespace, "bench-peer").expect("peer node");
    let ping = node.subscriber::<Ping>().unwrap();
    let grid = node.slice_subscriber::<GridPing>().unwrap();
    let pong = node.publisher::<Pong>().unwrap();
    pong.send(Ping64::default()).unwrap(); // "ready"
    let idle = Instant::now();
    let mut last = Instant::now();
    while !Node::termination_requested() && last.elapsed() < Duration::from_secs(30) {
        let ready =
            shared_types::ipc::wait_any(&[&ping, &grid], Duration::from_millis(200)).unwrap();
        if ready & 1 != 0 {
            while let Some(s) = ping.latest().unwrap() {
                pong.send(*s).unwrap();
                last = Instant::now();
            }
        }
        if ready & 2 != 0 {
            while let Some(s) = grid.latest().unwrap() {
                pong.send(*s.user_header()).unwrap();
                last = Instant::now();
            }
        }
    }
    let _ = idle;
}

struct Peer(Child);
impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn start_peer(namespace: &str) -> Peer {
    let exe = std::env::current_exe().unwrap();
    Peer(
        Command::new(exe)
            .env("ZERONAV_BENCH_PEER", namespace)
            .spawn()
            .expect("starting the peer"),
    )
}

fn round_trips(c: &mut Criterion) {
    let namespace = format!("bench-ipc-{}", std::process::id());
    let node = Node::new(&namespace, "bench-main").unwrap();
    let ping = node.publisher::<Ping>().unwrap();
    let grid = node.slice_publisher::<GridPing>(GRID_CELLS).unwrap();
    let pong = node.subscriber::<Pong>().unwrap();
    let _peer = start_peer(&namespace);
    pong.wait(Duration::from_secs(20))
        .unwrap()
        .expect("peer did not start");

    let mut seq = 0u64;
    let mut round_trip = |send: &dyn Fn(u64)| {
        seq += 1;
        send(seq);
        loop {
            let s = pong.wait(TIMEOUT).unwrap().expect("peer stopped answering");
            if s.seq == seq {
                break;
            }
        }
    };

    let mut group = c.benchmark_group("ipc_round_trip");
    group.bench_function("64B", |b| {
        b.iter_custom(|iters| {
            let start = Instant::now();
            for _ in 0..iters {
                round_trip(&|seq| {
                    ping.send(Ping64 {
                        seq,
                        filler: [0; 7],
                    })
                    .unwrap()
                });
            }
            start.elapsed()
        })
    });
    group.bench_function("grid_1M_cells", |b| {
        b.iter_custom(|iters| {
            let start = Instant::now();
            for _ in 0..iters {
                round_trip(&|seq| {
                    grid.send_with(GRID_CELLS, |h, _cells| {
                        *h = Ping64 {
                            seq,
                            filler: [0; 7],
                        }
                    })
                    .unwrap()
                });
            }
            start.elapsed()
        })
    });
    group.finish();
}

criterion_group!(benches, round_trips);

fn main() {
    if let Ok(namespace) = std::env::var("ZERONAV_BENCH_PEER") {
        peer(&namespace);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
