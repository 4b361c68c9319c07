//! The workload `localizer bench` times: the ticks recorded along the paper's dynamic scenario
//! (`shared_types::ticks`) replayed through a [`Localizer`] on the paper map, each step timed
//! as the process runs it, at the particle counts of Nav2's nav2_amcl (KLD-sampling between
//! 500 and 2000) and with the count held at 500, 2000 and 20,000 (the last, where nav2_amcl
//! saturates a core).

use crate::{Localizer, LocalizerConfig, Step};
use shared_types::grid::OccupancyGrid;
use shared_types::ticks::Recording;
use std::time::Instant;

/// A particle count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Size {
    /// KLD-sampling between Nav2's min and max (500 and 2000), as configured by default.
    Nav2,
    /// Held at this many particles.
    Fixed(usize),
}

impl Size {
    /// Every size the benchmark times.
    pub const ALL: [Size; 4] = [
        Size::Nav2,
        Size::Fixed(500),
        Size::Fixed(2000),
        Size::Fixed(20_000),
    ];

    /// The row's name.
    pub fn name(self) -> String {
        match self {
            Size::Nav2 => "kld_500_2000".into(),
            Size::Fixed(n) => format!("fixed_{n}"),
        }
    }

    /// The configuration of this size.
    pub fn config(self) -> LocalizerConfig {
        let default = LocalizerConfig::default();
        match self {
            Size::Nav2 => default,
            Size::Fixed(n) => LocalizerConfig {
                min_particles: n,
                max_particles: n,
                ..default
            },
        }
    }
}

/// Where a replay's time went \[s\].
#[derive(Debug, Clone, Default)]
pub struct Timing {
    /// Each filter update (with its refinement, while tracking).
    pub updates: Vec<f64>,
    /// Each filter update alone (timed in passes with the refinement off, which leaves the
    /// particles as they are with it).
    pub filter: Vec<f64>,
    /// Each refinement between updates.
    pub refinements: Vec<f64>,
    /// Every step, updates and refinements included.
    pub steps: Vec<f64>,
    /// The fewest and the most particles after an update.
    pub particles: (usize, usize),
    /// The recording's simulated duration \[s\], per pass.
    pub simulated_s: f64,
}

impl Timing {
    /// The share of one core the localizer takes at the recording's rate: its time over the
    /// simulated time it covered.
    pub fn cpu_share(&self, passes: usize) -> f64 {
        self.steps.iter().sum::<f64>() / (self.simulated_s * passes as f64)
    }
}

/// Every tick of `recording`, `passes` times over with the refinement and as many without
/// (each pass from a fresh localizer started at the first tick's pose with the configured
/// initial spread, its sensor model tabulated before the first tick), at `size` on `grid`.
pub fn replay(grid: &OccupancyGrid, size: Size, recording: &Recording, passes: usize) -> Timing {
    let mut timing = Timing {
        particles: (usize::MAX, 0),
        ..Timing::default()
    };
    let (Some(first), Some(last)) = (recording.ticks.first(), recording.ticks.last()) else {
        return timing;
    };
    timing.simulated_s = last.now - first.now;
    for refine in [true, false] {
        let config = LocalizerConfig {
            refine,
            ..size.config()
        };
        let spread = [
            config.initial_std_xy,
            config.initial_std_xy,
            config.initial_std_yaw,
        ];
        for _ in 0..passes {
            let mut localizer = Localizer::new(grid, config.clone(), Some((first.pose, spread)));
            localizer.prepare(first.geometry.range_max);
            for t in &recording.ticks {
                let started = Instant::now();
                let step = localizer.step(t.pose, t.now, &t.geometry, &t.ranges);
                let took = started.elapsed().as_secs_f64();
                if !refine {
                    if step == Step::Updated {
                        timing.filter.push(took);
                    }
                    continue;
                }
                timing.steps.push(took);
                match step {
                    Step::Updated => {
                        timing.updates.push(took);
                        let n = localizer.particles().len();
                        timing.particles = (timing.particles.0.min(n), timing.particles.1.max(n));
                    }
                    Step::Refined => timing.refinements.push(took),
                    Step::Unchanged => {}
                }
            }
        }
    }
    timing
}
