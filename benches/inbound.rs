//! What a tunnel's check of an inbound message costs (`shared_types::topics::check_frame`,
//! every frame that crosses into a domain): the 1,000,000-cell map, a 300-point plan and a
//! goal, from bytes as Zenoh hands them over. A plan whose poses lie off their alignment in
//! the buffer is copied before it is checked (`plan_300_unaligned`).
//!
//! Run: `cargo bench --bench inbound`.

use criterion::{criterion_group, criterion_main, Criterion};
use shared_types::messages::{Goal, GridHeader, PlanHeader, Pose2D};
use shared_types::topics::{bytes_of, bytes_of_slice, check_frame};
use std::hint::black_box;

fn inbound(c: &mut Criterion) {
    let mut group = c.benchmark_group("inbound_check");
    let header = GridHeader {
        resolution: 0.05,
        width: 1000,
        height: 1000,
        ..Default::default()
    };
    let cells: Vec<i8> = (0..1_000_000).map(|i| [0, 100, -1][i % 3]).collect();
    let map = [bytes_of(&header), bytes_of_slice(&cells)].concat();
    group.bench_function("map_1m", |b| {
        b.iter(|| check_frame("map", &map[..64], black_box(&map[64..])).unwrap())
    });
    let poses: Vec<Pose2D> = (0..300)
        .map(|i| Pose2D::new(i as f64 * 0.1, 1.0, 0.0))
        .collect();
    let plan_header = PlanHeader {
        count: 300,
        raw_count: 300,
        ..Default::default()
    };
    let plan = [bytes_of(&plan_header), bytes_of_slice(&poses)].concat();
    let h = size_of::<PlanHeader>();
    group.bench_function("plan_300", |b| {
        b.iter(|| check_frame("plan", &plan[..h], black_box(&plan[h..])).unwrap())
    });
    let mut shifted = vec![0u8];
    shifted.extend_from_slice(&plan);
    let off = &shifted[1..];
    group.bench_function("plan_300_unaligned", |b| {
        b.iter(|| check_frame("plan", &off[..h], black_box(&off[h..])).unwrap())
    });
    let mut goal = Goal::default();
    goal.pose.x = 28.0;
    group.bench_function("goal", |b| {
        b.iter(|| check_frame("goal", &[], black_box(bytes_of(&goal))).unwrap())
    });
    group.finish();
}

criterion_group!(benches, inbound);
criterion_main!(benches);
