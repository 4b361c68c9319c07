//! The simulated base of zeronav, pure (no IPC, no clock).
//!
//! - [`world`]: the static map plus a scenario's static and moving obstacles.
//! - [`laser`]: exact ray casting against cells and shapes.
//! - [`base`]: unicycle kinematics with acceleration limits and emergency braking.
//! - [`odometry`]: what the base reports of its motion, with a real wheel base's errors.
//! - [`Sim`]: one tick at a time: apply the command, move the obstacles, detect collisions,
//!   keep the ground truth (trajectory, clearance, closest approach to moving obstacles).
//!
//! Design decision: the simulation is stepped by its caller with a fixed tick, so the same
//! code runs in real time (the process's clock) and in lockstep (as fast as the loop allows,
//! deterministic), and in tests with no clock at all.
#![deny(missing_docs)]

pub mod base;
pub mod laser;
pub mod odometry;
pub mod world;

pub use base::{Base, BaseConfig};
pub use laser::LaserConfig;
pub use odometry::{OdometryError, WheelOdometry};
pub use world::{ObstacleSpec, Shape, ShapeKind, World};

use serde::{Deserialize, Serialize};
use shared_types::config::{ConfigError, Configuration};
use shared_types::footprint::Footprint;
use shared_types::messages::{CollisionBlame, CollisionWith, Pose2D, Twist2D};

/// A scenario file: extra obstacles the planner's map does not have.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Static and moving obstacles.
    pub obstacles: Vec<ObstacleSpec>,
}

impl Scenario {
    /// Parses and checks a scenario's TOML; `path` names it in errors.
    pub fn parse(
        text: &str,
        path: &std::path::Path,
    ) -> Result<Self, shared_types::config::LoadError> {
        shared_types::config::parse(text, path)
    }
}

impl Configuration for Scenario {
    fn validate(&self) -> Result<(), ConfigError> {
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate()
                .map_err(|e| e.within(&format!("obstacles[{i}]")))?;
        }
        Ok(())
    }
}

/// sim-base's configuration file: the `[base]` and `[laser]` tables.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// The base's limits and timeouts.
    pub base: BaseConfig,
    /// The laser.
    pub laser: LaserConfig,
}

impl Configuration for SimConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        self.base.validate().map_err(|e| e.within("base"))?;
        self.laser.validate().map_err(|e| e.within("laser"))
    }
}

/// A collision: when and where.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// Simulated time \[s\].
    pub t: f64,
    /// The robot's pose.
    pub pose: Pose2D,
    /// What it hit.
    pub with: CollisionWith,
    /// The robot's speed toward what it hit (negative: away) \[m/s\].
    pub robot_speed_toward: f64,
    /// The speed of what it hit \[m/s\].
    pub obstacle_speed: f64,
}

impl Collision {
    /// What the robot was doing: moving toward what it hit, standing, or moving away.
    pub fn blame(&self) -> CollisionBlame {
        CollisionBlame::of(self.robot_speed_toward)
    }
}

/// The simulation: world, base, laser and ground truth.
#[derive(Debug, Clone)]
pub struct Sim {
    /// The world.
    pub world: World,
    /// The base's state.
    pub base: Base,
    /// Base parameters.
    pub config: BaseConfig,
    /// Laser parameters.
    pub laser: LaserConfig,
    noise: shared_types::random::Noise,
    /// The odometry the base reports (the true pose unless `config.odometry_error`).
    pub odometry: WheelOdometry,
    /// Simulated time \[s\].
    pub t: f64,
    /// The driven trajectory, one pose per tick (the start included).
    pub trajectory: Vec<(f64, Pose2D, f64)>,
    /// Collisions (the robot stops at the first).
    pub collisions: Vec<Collision>,
    /// Distance driven \[m\].
    pub driven_m: f64,
    /// Integral of |w| dt \[rad\].
    pub turning_rad: f64,
    /// Smallest surface distance to anything so far \[m\].
    pub min_clearance: f64,
    /// Smallest surface-to-surface distance to each moving obstacle \[m\].
    pub closest_approach: Vec<f64>,
    /// The robot's footprint (from `config`).
    pub footprint: Footprint,
}

impl Sim {
    /// A simulation starting at `start`.
    pub fn new(world: World, start: Pose2D, config: BaseConfig, laser: LaserConfig) -> Self {
        let n = world.obstacles.len();
        let noise = shared_types::random::Noise::new(laser.seed);
        let odometry = WheelOdometry::new(config.odometry_error.clone(), start);
        // a config that failed its validation falls back to the circle
        let footprint = config
            .footprint()
            .or_else(|_| Footprint::circle(config.robot_radius.max(0.0)))
            .expect("a circle of a radius >= 0 is a footprint");
        let mut sim = Sim {
            footprint,
            world,
            base: Base {
                pose: start,
                twist: Twist2D::ZERO,
            },
            config,
            laser,
            noise,
            odometry,
            t: 0.0,
            trajectory: vec![(0.0, start, 0.0)],
            collisions: Vec::new(),
            driven_m: 0.0,
            turning_rad: 0.0,
            min_clearance: f64::INFINITY,
            closest_approach: vec![f64::INFINITY; n],
        };
        sim.update_truth();
        sim
    }

    /// Surface distance from the robot to the nearest thing (grid or obstacle) \[m\]; negative
    /// when overlapping.
    pub fn clearance(&self) -> f64 {
        let p = self.base.pose;
        let reach = 5.0;
        let mut d = self.world.footprint_gap(&self.footprint, p, reach).0;
        for o in self.world.obstacles.iter().filter(|o| o.present(self.t)) {
            d = d.min(
                self.world
                    .footprint_obstacle_gap(o, self.t, &self.footprint, p),
            );
        }
        d
    }

    fn update_truth(&mut self) {
        let c = self.clearance();
        self.min_clearance = self.min_clearance.min(c);
        let p = self.base.pose;
        for (i, o) in self.world.obstacles.iter().enumerate() {
            if o.moves() && o.present(self.t) {
                let gap = self
                    .world
                    .footprint_obstacle_gap(o, self.t, &self.footprint, p);
                self.closest_approach[i] = self.closest_approach[i].min(gap);
            }
        }
        if c < 0.0 && self.collisions.is_empty() {
            let collision = self.collision_at(p);
            self.collisions.push(collision);
        }
    }

    /// The collision of the robot at `p` now: the nearest of the map and the obstacles is
    /// what it hit, and the robot's velocity along the line to it says what it was doing.
    fn collision_at(&self, p: Pose2D) -> Collision {
        const REACH: f64 = 5.0;
        let (map_d, map_toward) = self.world.footprint_gap(&self.footprint, p, REACH);
        let mut hit = (map_d, map_toward, CollisionWith::Map, (0.0, 0.0));
        for o in self.world.obstacles.iter().filter(|o| o.present(self.t)) {
            let d = self
                .world
                .footprint_obstacle_gap(o, self.t, &self.footprint, p);
            if d < hit.0 {
                let (with, velocity) = if o.moves() {
                    (CollisionWith::MovingObstacle, o.velocity(self.t))
                } else {
                    (CollisionWith::ParkedObstacle, (0.0, 0.0))
                };
                hit = (
                    d,
                    self.world
                        .toward_obstacle_from(o, self.t, &self.footprint, p),
                    with,
                    velocity,
                );
            }
        }
        let (_, (tx, ty), with, (ovx, ovy)) = hit;
        // the robot's velocity in the map frame, along the unit line to what it hit
        let tw = self.base.twist;
        let (s, co) = p.yaw.sin_cos();
        let (vx, vy) = (tw.v_x * co - tw.v_y * s, tw.v_x * s + tw.v_y * co);
        let len = tx.hypot(ty);
        let robot_speed_toward = if len > 0.0 {
            (vx * tx + vy * ty) / len
        } else {
            tw.v_x
        };
        Collision {
            t: self.t,
            pose: p,
            with,
            robot_speed_toward,
            obstacle_speed: ovx.hypot(ovy),
        }
    }

    /// One tick of `dt`: the base follows `cmd` (`None`: stale, brake), obstacles move, the
    /// truth is updated. After a collision the robot stays where it is.
    pub fn step(&mut self, cmd: Option<Twist2D>, dt: f64) {
        let before = self.base.pose;
        if self.collisions.is_empty() {
            self.base.step(&self.config, cmd, dt);
        } else {
            self.base.twist = Twist2D::ZERO;
        }
        self.t += dt;
        let after = self.base.pose;
        self.odometry.follow(before, after, self.base.twist, dt);
        self.driven_m += (after.x - before.x).hypot(after.y - before.y);
        self.turning_rad += (self.base.twist.w * dt).abs();
        self.trajectory.push((self.t, after, self.base.twist.v_x));
        self.update_truth();
        if !self.collisions.is_empty() {
            self.base.twist = Twist2D::ZERO;
        }
    }

    /// Carries the robot to `to` (a kidnapping): the truth moves, the odometry does not know.
    /// The robot stands where it is set down.
    pub fn kidnap(&mut self, to: Pose2D) {
        self.odometry.carried_to(to);
        self.base.pose = to;
        self.base.twist = Twist2D::ZERO;
        self.trajectory.push((self.t, to, 0.0));
        self.update_truth();
    }

    /// The current scan into `out`.
    pub fn scan(&mut self, out: &mut Vec<f32>) {
        let p = self.base.pose;
        laser::scan(
            &self.world,
            &self.laser,
            &mut self.noise,
            self.t,
            (p.x, p.y, p.yaw),
            out,
        );
    }

    /// Smallest closest approach over the moving obstacles (+inf without any).
    pub fn min_obstacle_gap(&self) -> f64 {
        self.closest_approach
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_kidnapping_moves_the_truth_and_not_the_odometry() {
        let world = World {
            grid: shared_types::grid::paper(),
            obstacles: vec![],
        };
        let mut sim = Sim::new(
            world,
            Pose2D::new(3.0, 3.0, 0.0),
            BaseConfig::default(),
            LaserConfig::default(),
        );
        let drive = Twist2D {
            v_x: 0.3,
            v_y: 0.0,
            w: 0.0,
        };
        for _ in 0..10 {
            sim.step(Some(drive), 0.1);
        }
        let (before, driven) = (sim.odometry.pose(), sim.driven_m);
        sim.kidnap(Pose2D::new(3.0, 5.0, 1.0));
        assert_eq!(sim.base.pose, Pose2D::new(3.0, 5.0, 1.0));
        assert_eq!(sim.odometry.pose(), before);
        // the next step moves the odometry by the motion from where the robot was set down
        sim.step(Some(drive), 0.1);
        let moved = sim.odometry.pose();
        assert!(
            ((moved.x - before.x).hypot(moved.y - before.y) - (sim.driven_m - driven)).abs() < 1e-9
        );
        assert!(sim.collisions.is_empty());
    }

    /// A run of the robot at `start` with `twist` for ten seconds, among `obstacles` on the
    /// paper's map: its first collision.
    fn first_collision(start: Pose2D, twist: Twist2D, obstacles: Vec<ObstacleSpec>) -> Collision {
        let world = World {
            grid: shared_types::grid::paper(),
            obstacles,
        };
        let mut sim = Sim::new(world, start, BaseConfig::default(), LaserConfig::default());
        for _ in 0..100 {
            sim.step(Some(twist), 0.1);
        }
        *sim.collisions.first().expect("a collision")
    }

    #[test]
    fn a_collision_says_whether_the_robot_moved_toward_stood_or_moved_away() {
        let still = Twist2D::ZERO;
        // a walker at 0.5 m/s runs into a robot standing in its way
        let walker = ObstacleSpec::circle(0.25, [8.0, 3.0], Some([-0.5, 0.0]));
        let c = first_collision(Pose2D::new(5.0, 3.0, 0.0), still, vec![walker.clone()]);
        assert_eq!(
            (c.with, c.blame()),
            (CollisionWith::MovingObstacle, CollisionBlame::Standing)
        );
        assert!((c.obstacle_speed - 0.5).abs() < 1e-6, "{c:?}");
        // ... into one driving away from it, slower than it walks
        let away = Twist2D { v_x: -0.2, ..still };
        let c = first_collision(Pose2D::new(5.0, 3.0, 0.0), away, vec![walker.clone()]);
        assert_eq!(c.blame(), CollisionBlame::MovingAway, "{c:?}");
        assert!((c.robot_speed_toward + 0.2).abs() < 0.05, "{c:?}");
        // ... and a robot driving at it meets it head-on
        let toward = Twist2D { v_x: 0.3, ..still };
        let c = first_collision(Pose2D::new(5.0, 3.0, 0.0), toward, vec![walker]);
        assert_eq!(c.blame(), CollisionBlame::MovingToward, "{c:?}");
        // a parked box driven into
        let parked = ObstacleSpec {
            shape: world::ShapeKind::Box,
            size: [0.5, 0.5],
            ..ObstacleSpec::circle(0.25, [7.0, 3.0], None)
        };
        let c = first_collision(Pose2D::new(5.0, 3.0, 0.0), toward, vec![parked]);
        assert_eq!(
            (c.with, c.blame()),
            (CollisionWith::ParkedObstacle, CollisionBlame::MovingToward)
        );
        assert_eq!(c.obstacle_speed, 0.0);
    }

    #[test]
    fn a_rectangle_collides_where_its_polygon_touches_not_its_circle() {
        // 0.42 x 0.33 m, driven -y from (3, 2) toward the wall surface at y = 0.5: its front
        // edge, 0.21 m ahead of the centre, touches first (the circle around it, 0.267 m)
        let config = BaseConfig {
            footprint: vec![
                [0.21, 0.165],
                [-0.21, 0.165],
                [-0.21, -0.165],
                [0.21, -0.165],
            ],
            ..BaseConfig::default()
        };
        let world = World {
            grid: shared_types::grid::paper(),
            obstacles: vec![],
        };
        let mut facing = Sim::new(
            world.clone(),
            Pose2D::new(3.0, 2.0, -std::f64::consts::FRAC_PI_2),
            config.clone(),
            LaserConfig::default(),
        );
        for _ in 0..400 {
            let forward = Twist2D {
                v_x: 0.1,
                v_y: 0.0,
                w: 0.0,
            };
            facing.step(Some(forward), 0.1);
        }
        let c = facing.collisions.first().copied().expect("no collision");
        assert!(
            c.pose.y < 0.5 + 0.21 + 1e-6 && c.pose.y > 0.5 + 0.21 - 0.011,
            "touched at y = {} (the circle would at {})",
            c.pose.y,
            0.5 + 0.21f64.hypot(0.165)
        );
        assert!(facing.clearance() < 0.0);
        // beside the wall, its long side 0.035 m from it (inside the circle's reach)
        let side = Sim::new(
            world.clone(),
            Pose2D::new(3.0, 0.5 + 0.2, 0.0),
            config.clone(),
            LaserConfig::default(),
        );
        assert!(side.collisions.is_empty());
        assert!(
            (side.clearance() - (0.2 - 0.165)).abs() < 1e-5,
            "{}",
            side.clearance()
        );
        // a disc obstacle beside the long side, nearer than the circle's reach
        let obstacles = vec![ObstacleSpec::circle(
            0.1,
            [5.0, 5.0 + 0.165 + 0.05 + 0.1],
            None,
        )];
        let beside = Sim::new(
            World {
                grid: shared_types::grid::paper(),
                obstacles,
            },
            Pose2D::new(5.0, 5.0, 0.0),
            config,
            LaserConfig::default(),
        );
        assert!(beside.collisions.is_empty());
        assert!(
            (beside.clearance() - 0.05).abs() < 1e-5,
            "{}",
            beside.clearance()
        );
    }

    #[test]
    fn driving_into_a_wall_is_a_collision_and_the_robot_stops() {
        let world = World {
            grid: shared_types::grid::paper(),
            obstacles: vec![],
        };
        // heading -y from (3, 2): the wall row y = 0 has its surface at y = 0.5
        let mut sim = Sim::new(
            world,
            Pose2D::new(3.0, 2.0, -std::f64::consts::FRAC_PI_2),
            BaseConfig::default(),
            LaserConfig::default(),
        );
        sim.base.twist.v_x = 1.0;
        for _ in 0..50 {
            sim.step(
                Some(Twist2D {
                    v_x: 1.0,
                    v_y: 0.0,
                    w: 0.0,
                }),
                0.1,
            );
        }
        assert_eq!(sim.collisions.len(), 1);
        let c = sim.collisions[0];
        assert!(c.pose.y < 0.7 + 1e-9 && c.pose.y > 0.5, "{c:?}");
        // driven into the wall: the robot's fault, at its full speed
        assert_eq!(
            (c.with, c.blame()),
            (CollisionWith::Map, CollisionBlame::MovingToward)
        );
        assert!((c.robot_speed_toward - 1.0).abs() < 1e-6, "{c:?}");
        let stopped = sim.base.pose;
        sim.step(
            Some(Twist2D {
                v_x: 1.0,
                v_y: 0.0,
                w: 0.0,
            }),
            0.1,
        );
        assert_eq!(sim.base.pose, stopped);
    }

    #[test]
    fn an_obstacle_taken_away_is_neither_seen_nor_touched() {
        let grid = shared_types::grid::paper();
        let mut parked = ObstacleSpec::circle(0.3, [5.0, 3.0], None);
        parked.until = Some(1.0);
        let world = World {
            grid,
            obstacles: vec![parked],
        };
        let mut sim = Sim::new(
            world,
            Pose2D::new(3.0, 3.0, 0.0),
            BaseConfig::default(),
            LaserConfig::default(),
        );
        let mut ranges = Vec::new();
        sim.scan(&mut ranges);
        assert!(
            (ranges[0] - 1.7).abs() < 1e-4,
            "beam 0 hits it: {}",
            ranges[0]
        );
        for _ in 0..11 {
            sim.step(None, 0.1);
        }
        sim.scan(&mut ranges);
        assert!(ranges[0] > 5.0, "gone after 1 s: {}", ranges[0]);
        assert!(sim.clearance() > 0.5);
    }

    #[test]
    fn scenario_parses_and_names_bad_fields() {
        let parse = |text: &str| {
            shared_types::config::parse::<Scenario>(text, std::path::Path::new("s.toml"))
                .map_err(|e| e.to_string())
        };
        let s = parse("[[obstacles]]\nshape = \"circle\"\nradius = 0.3\nstart = [20.0, 18.0]\nvelocity = [-0.5, 0.0]\n").unwrap();
        assert!(s.obstacles[0].moves());
        let e = parse("[[obstacles]]\nshape = \"circle\"\nradius = -1\nstart = [0.0, 0.0]\n")
            .unwrap_err();
        assert!(e.contains("s.toml: obstacles[0].radius"), "{e}");
        let e = parse(
            "[[obstacles]]\nshape = \"circle\"\nradius = 1\nstart = [0.0, 0.0]\nspeeed = 1\n",
        )
        .unwrap_err();
        assert!(e.contains("speeed"), "{e}");
        let e = parse("[[obstacles]]\nshape = \"box\"\nsize = [1.0, 1.0]\nstart = [0.0, 0.0]\nwaypoints = [[1.0, nan]]\nspeed = 1.0\n")
            .unwrap_err();
        assert!(e.contains("obstacles[0].waypoints must be finite"), "{e}");
    }

    #[test]
    fn base_and_laser_values_are_checked() {
        let parse = |text: &str| {
            shared_types::config::parse::<SimConfig>(text, std::path::Path::new("b.toml"))
                .map_err(|e| e.to_string())
        };
        assert!(parse("").is_ok());
        let e = parse("[base]\ncmd_timeout = 0.0\n").unwrap_err();
        assert!(
            e.contains("base.cmd_timeout must be a finite number > 0"),
            "{e}"
        );
        let e = parse("[laser]\nbeams = 0\n").unwrap_err();
        assert!(e.contains("laser.beams"), "{e}");
        let e = parse("[laser]\nrange_min = 5.0\nrange_max = 2.0\n").unwrap_err();
        assert!(e.contains("laser.range_min"), "{e}");
    }
}
