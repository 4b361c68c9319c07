//! One DWA cycle at the three sizes of `local-planner bench`: the paper's Table IV, Nav2 DWB's
//! default, and an MPPI-sized batch. Run: `cargo bench -p local-planner --bench dwa`.

use criterion::{criterion_group, criterion_main, Criterion};
use local_planner::bench::{setup, Size};

fn cycles(c: &mut Criterion) {
    let grid = map_server::load("paper").unwrap();
    let mut group = c.benchmark_group("dwa_cycle");
    for size in Size::ALL {
        let (mut planner, robot) = setup(&grid, size);
        let d = planner.step(robot, 0.0);
        assert!(d.admissible > 0, "{}: nothing admissible", size.name());
        group.bench_function(
            format!("{}_{}x{}", size.name(), d.samples, size.config().sizes().1),
            |b| b.iter(|| planner.step(robot, 0.0)),
        );
    }
    group.finish();
}

criterion_group!(benches, cycles);
criterion_main!(benches);
