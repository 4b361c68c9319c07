//! What the localizer's tests share: sim-base's laser in a world of the map alone, its scans
//! stamped, as a real driver stamps them, with the odometry's pose.

use shared_types::geometry::ScanGeometry;
use shared_types::grid::OccupancyGrid;
use shared_types::messages::Pose2D;
use shared_types::random::Noise;
use sim_base::laser::{self, LaserConfig};
use sim_base::World;

/// sim-base's laser (2 cm range noise) on a map.
pub struct Laser {
    world: World,
    config: LaserConfig,
    noise: Noise,
    ranges: Vec<f32>,
}

impl Laser {
    /// The laser in a world of `grid` alone.
    pub fn on(grid: &OccupancyGrid) -> Self {
        Laser {
            world: World {
                grid: grid.clone(),
                obstacles: Vec::new(),
            },
            config: LaserConfig {
                noise_std: 0.02,
                ..LaserConfig::default()
            },
            noise: Noise::new(5),
            ranges: Vec::new(),
        }
    }

    /// The laser in a world of `grid` and `obstacles` the map does not hold.
    #[allow(dead_code)] // each test file compiles this module; not every one uses this
    pub fn among(grid: &OccupancyGrid, obstacles: Vec<sim_base::ObstacleSpec>) -> Self {
        let mut laser = Laser::on(grid);
        laser.world.obstacles = obstacles;
        laser
    }

    /// A scan taken from `truth`, stamped with the odometry pose `odom`: its geometry and
    /// ranges.
    pub fn scan(&mut self, truth: Pose2D, odom: Pose2D) -> (ScanGeometry, &[f32]) {
        let c = &self.config;
        let from = (truth.x, truth.y, truth.yaw);
        laser::scan(&self.world, c, &mut self.noise, 0.0, from, &mut self.ranges);
        let geometry = ScanGeometry {
            pose: odom,
            angle_min: c.angle_min,
            angle_increment: c.angle_increment(),
            range_min: c.range_min,
            range_max: c.range_max,
        };
        (geometry, &self.ranges)
    }
}
