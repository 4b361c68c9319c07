//! The transport cases of `lab bench latency` as criterion benchmarks, so a regression
//! shows in `cargo bench`: an odometry-sized message answered by a command-sized one between
//! two processes, through the IPC layer with each waiting strategy and over a blocking Unix
//! socket with serde. The same `lab::bench` code as the latency benchmark drives them.
//!
//! Round trips are paced at 200 Hz, as the control loop is (back to back, every strategy would
//! look like spinning); only the round trips are timed. `spin` keeps a core busy while it runs.
//!
//! Run: `cargo bench --bench transport`.

use criterion::{criterion_group, Criterion};
use lab::bench::{Exchange, IpcExchange, UdsExchange};
use shared_types::ipc::WaitStrategy;
use std::time::{Duration, Instant};

const PERIOD: Duration = Duration::from_millis(5);
/// More answers than criterion asks for: the peer stops after 3 s without a request anyway.
const PEER_TICKS: u64 = u64::MAX;

/// Times `iters` round trips, one per period.
fn paced(ex: &mut impl Exchange, iters: u64) -> Duration {
    let mut total = Duration::ZERO;
    let mut next = Instant::now();
    for _ in 0..iters {
        next += PERIOD;
        total += Duration::from_nanos(ex.round_trip().expect("round trip"));
        ex.sleep_until(next);
    }
    total
}

fn transports(c: &mut Criterion) {
    let lab = zeronav::bin("lab");
    let mut group = c.benchmark_group("transport_200hz");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    for strategy in [
        WaitStrategy::Block,
        WaitStrategy::Adaptive,
        WaitStrategy::Spin,
    ] {
        let mut ex = IpcExchange::start(&lab, strategy, PEER_TICKS).expect("ipc peer");
        group.bench_function(format!("iceoryx2_{strategy:?}").to_lowercase(), |b| {
            b.iter_custom(|iters| paced(&mut ex, iters))
        });
        ex.finish();
    }
    let mut ex = UdsExchange::start(&lab).expect("uds peer");
    group.bench_function("uds_serde", |b| {
        b.iter_custom(|iters| paced(&mut ex, iters))
    });
    ex.finish();
    group.finish();
}

criterion_group!(benches, transports);

fn main() {
    benches();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
}
