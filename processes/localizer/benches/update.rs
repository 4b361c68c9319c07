//! One update of the particle filter (motion, the likelihood field over the scan's beams,
//! KLD-sampled low-variance resampling) on the paper map, with a scan of sim-base's laser, at
//! Nav2's sizes: 500 and 2000 particles, 60 beams.
//!
//! Run: `cargo bench -p localizer --bench update`.

use criterion::{criterion_group, criterion_main, Criterion};
use localizer::{LikelihoodField, LocalizerConfig, ParticleFilter};
use shared_types::geometry::ScanGeometry;
use shared_types::messages::Pose2D;
use shared_types::random::Noise;
use sim_base::laser::{self, LaserConfig};
use sim_base::World;
use std::hint::black_box;
use std::time::{Duration, Instant};

fn update(c: &mut Criterion) {
    let grid = shared_types::grid::paper();
    let world = World {
        grid: grid.clone(),
        obstacles: Vec::new(),
    };
    let laser = LaserConfig::default();
    let mut ranges = Vec::new();
    // the odometry moves 0.25 m (one update's gate); the scan is taken where it ends
    let (before, truth) = (Pose2D::new(3.0, 3.0, 0.0), Pose2D::new(3.25, 3.0, 0.0));
    laser::scan(
        &world,
        &laser,
        &mut Noise::new(1),
        0.0,
        (truth.x, truth.y, truth.yaw),
        &mut ranges,
    );
    let geometry = ScanGeometry {
        pose: truth,
        angle_min: laser.angle_min,
        angle_increment: laser.angle_increment(),
        range_min: laser.range_min,
        range_max: laser.range_max,
    };
    let mut group = c.benchmark_group("localizer_update");
    for particles in [500, 2000] {
        // every particle kept: the bound KLD-sampling would lower is held at the size
        let config = LocalizerConfig {
            min_particles: particles,
            max_particles: particles,
            ..LocalizerConfig::default()
        };
        let mut field = LikelihoodField::new(&grid, &config);
        field.prepare(geometry.range_max);
        // a cloud as the filter keeps it while tracking; every iteration updates the same one
        let mut filter = ParticleFilter::around(config, before, [0.05, 0.05, 0.03]);
        // one update first, so that the filter's buffers exist as in a running process
        let w = filter.weigh(&field, &geometry, &ranges);
        filter.resample(&field, w);
        // each iteration updates the same cloud, reset (untimed) into the buffers of the one
        // before, as a running filter updates without allocating
        group.bench_function(format!("{particles}_particles_60_beams"), |b| {
            b.iter_custom(|iterations| {
                let mut work = filter.clone();
                let mut timed = Duration::ZERO;
                for _ in 0..iterations {
                    work.clone_from(&filter);
                    let start = Instant::now();
                    work.predict(before, truth);
                    let w = work.weigh(&field, &geometry, black_box(&ranges));
                    work.resample(&field, w);
                    black_box(work.estimate());
                    timed += start.elapsed();
                }
                timed
            })
        });
    }
    group.finish();
}

criterion_group!(benches, update);
criterion_main!(benches);
