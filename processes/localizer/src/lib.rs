//! The localizer of zeronav: where the robot is on the map when its odometry drifts, by
//! adaptive Monte Carlo localization on the occupancy grid, pure (no IPC, no clock).
//!
//! - [`config`]: [`LocalizerConfig`], with Nav2's nav2_amcl names and defaults.
//! - [`field`]: the map's likelihood field, computed once per map.
//! - [`filter`]: the particle filter: the odometry motion model, the likelihood field
//!   sensor model, KLD-sampling, low-variance resampling, recovery by random particles.
//! - [`Localizer`]: the filter behind its update gates, and the map -> odom transform it
//!   gives (REP-105).
//!
//! Design decision: the filter is stepped with the odometry and the scan of each tick by its
//! caller, so the same code runs in the process, in tests and in benchmarks.
#![deny(missing_docs)]

pub mod config;
pub mod field;
pub mod filter;

pub use config::LocalizerConfig;
pub use field::LikelihoodField;
pub use filter::{Estimate, Particle, ParticleFilter};

use shared_types::geometry::{angle_diff, compose, invert, ScanGeometry};
use shared_types::grid::OccupancyGrid;
use shared_types::messages::Pose2D;

/// The filter behind its update gates.
#[derive(Debug, Clone)]
pub struct Localizer {
    config: LocalizerConfig,
    field: LikelihoodField,
    filter: ParticleFilter,
    /// The odometry pose of the last update; `None` before the first.
    last_update: Option<Pose2D>,
    /// The estimate of the last update, from the weighed particles (before resampling mixes
    /// in random ones).
    estimate: Estimate,
}

impl Localizer {
    /// A localizer on `grid`: around `start` with standard deviations (x, y, yaw), or
    /// anywhere on the free map when `start` is `None` (global localization).
    pub fn new(
        grid: &OccupancyGrid,
        config: LocalizerConfig,
        start: Option<(Pose2D, [f64; 3])>,
    ) -> Self {
        let field = LikelihoodField::new(grid, &config);
        let filter = match start {
            Some((pose, std)) => ParticleFilter::around(config.clone(), pose, std),
            None => ParticleFilter::anywhere(config.clone(), &field),
        };
        let estimate = filter.estimate();
        Localizer {
            config,
            field,
            filter,
            last_update: None,
            estimate,
        }
    }

    /// Takes one tick: the odometry pose and the scan taken there. The filter updates on the
    /// first scan and then whenever the odometry has moved `update_min_d` or turned
    /// `update_min_a` since the last update; true when it updated.
    pub fn step(&mut self, odom: Pose2D, geometry: &ScanGeometry, ranges: &[f32]) -> bool {
        if let Some(last) = self.last_update {
            let moved = (odom.x - last.x).hypot(odom.y - last.y);
            let turned = angle_diff(odom.yaw, last.yaw).abs();
            if moved < self.config.update_min_d && turned < self.config.update_min_a {
                return false;
            }
            self.filter.predict(last, odom);
        }
        self.field.prepare(geometry.range_max);
        let w_avg = self.filter.weigh(&self.field, geometry, ranges);
        self.estimate = self.filter.estimate();
        self.filter.resample(&self.field, w_avg);
        self.last_update = Some(odom);
        true
    }

    /// The estimate of the robot's pose when the odometry was at its last update: the
    /// weighted mean of the particles the last scan weighed, and their covariance.
    pub fn estimate(&self) -> Estimate {
        self.estimate
    }

    /// The map -> odom transform: the estimate composed with the inverse of the odometry pose
    /// it was made at; `None` before the first update. A consumer corrects each odometry pose
    /// with it at once (`shared_types::geometry::compose(map_to_odom, odom)`).
    pub fn map_to_odom(&self) -> Option<Pose2D> {
        let odom = self.last_update?;
        let map = self.estimate.pose;
        Some(compose(map, invert(odom)))
    }

    /// The particles, for viewers.
    pub fn particles(&self) -> &[Particle] {
        self.filter.particles()
    }
}
