//! The local planner at the three sizes of `local-planner bench` (the paper's Table IV, Nav2
//! DWB's default, an MPPI-sized batch): one DWA cycle at a fixed state, and the whole tick as
//! the process runs it over the ticks recorded along the paper's dynamic scenario; the paper-size
//! cycle of a round robot beside a rectangle's.
//! Run: `cargo bench -p local-planner --bench dwa`.

use criterion::{criterion_group, criterion_main, Criterion};
use local_planner::bench::{replay_planner, replay_tick, setup, Size};
use local_planner::{LocalPlannerConfig, TickTimes};
use shared_types::ticks::Recording;
use std::time::Duration;

fn cycles(c: &mut Criterion) {
    let grid = shared_types::grid::paper();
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

/// The paper-size cycle of [`cycles`] for a round robot and for a rectangle of about its size
/// (0.4 x 0.3 m, its covering discs queried at every rollout step), side by side.
fn footprints(c: &mut Criterion) {
    let grid = shared_types::grid::paper();
    let mut group = c.benchmark_group("dwa_cycle_footprint");
    let rectangle = vec![[0.2, 0.15], [-0.2, 0.15], [-0.2, -0.15], [0.2, -0.15]];
    for (name, footprint) in [("circle", Vec::new()), ("rectangle", rectangle)] {
        let (mut planner, robot) = setup(&grid, Size::Paper);
        let config = LocalPlannerConfig {
            footprint,
            ..planner.config().clone()
        };
        planner.reconfigure(config).expect("a valid footprint");
        planner.set_map(&grid);
        let d = planner.step(robot, 0.0);
        assert!(d.admissible > 0, "{name}: nothing admissible");
        let discs = planner.body().disc_count();
        group.bench_function(format!("paper_{name}_{discs}_discs"), |b| {
            b.iter(|| planner.step(robot, 0.0))
        });
    }
    group.finish();
}

/// One part of a tick's time \[s\].
type TickPart = fn(&TickTimes) -> f64;

/// Each iteration is the next recorded tick; at the end of the recording a fresh planner
/// starts it again (set up outside the timing). `{size}` times the whole tick, `{size}_cycle`
/// and `{size}_scan_ingest` its parts within the same ticks.
fn ticks(c: &mut Criterion) {
    let grid = shared_types::grid::paper();
    let recording = Recording::paper_dynamic();
    let mut group = c.benchmark_group("local_planner_tick");
    let parts: [(&str, TickPart); 3] = [
        ("", |t| t.tick),
        ("_cycle", |t| t.cycle),
        ("_scan_ingest", |t| t.scan_ingest),
    ];
    for size in Size::ALL {
        for (suffix, part) in parts {
            group.bench_function(format!("{}{suffix}", size.name()), |b| {
                b.iter_custom(|iters| {
                    let (mut planner, mut recoveries) = replay_planner(&grid, size, &recording);
                    let mut total = 0.0;
                    for n in 0..iters as usize {
                        let i = n % recording.ticks.len();
                        if i == 0 && n > 0 {
                            (planner, recoveries) = replay_planner(&grid, size, &recording);
                        }
                        total += part(&replay_tick(&mut planner, &mut recoveries, &recording, i));
                    }
                    Duration::from_secs_f64(total)
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, cycles, footprints, ticks);
criterion_main!(benches);
