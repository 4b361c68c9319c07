//! A 2D laser at the robot centre: exact ray casting against the grid's cells (a DDA walk that
//! stops at the first solid cell's boundary) and the scenario's shapes (analytic ray-circle
//! and ray-box intersection). Beams that hit nothing within range_max read +inf.

use crate::world::{Shape, World};
use serde::{Deserialize, Serialize};
use shared_types::config::{self, ConfigError};
use shared_types::random::Noise;

/// The laser's parameters (defaults as a common 360-degree lidar).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LaserConfig {
    /// Beams over the full circle. Default 360.
    pub beams: usize,
    /// Angle of the first beam in the robot frame \[rad\]. Default 0.
    pub angle_min: f64,
    /// Shortest valid reading \[m\]. Default 0.05.
    pub range_min: f64,
    /// Longest reading \[m\]; beyond it, +inf. Default 30.
    pub range_max: f64,
    /// Standard deviation of Gaussian range noise \[m\]; 0 turns it off. Default 0.
    pub noise_std: f64,
    /// Share of beams that read no return (+inf) although something is in range, as a
    /// dark or specular surface gives. Default 0.
    pub dropout_rate: f64,
    /// Share of beams that read a spurious short return (dust, rain, the robot's own
    /// cables), uniform between range_min and what the beam would have read. Default 0.
    pub spurious_rate: f64,
    /// Seed of the noise. Default 1.
    pub seed: u64,
}

impl Default for LaserConfig {
    fn default() -> Self {
        Self {
            beams: 360,
            angle_min: 0.0,
            range_min: 0.05,
            range_max: 30.0,
            noise_std: 0.0,
            dropout_rate: 0.0,
            spurious_rate: 0.0,
            seed: 1,
        }
    }
}

impl LaserConfig {
    /// Checks every value; the error names the field and the value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.beams == 0 || self.beams > shared_types::validate::limits::MAX_SCAN_BEAMS {
            return Err(ConfigError::out_of_range(
                "beams",
                &format!(
                    "within 1..={}",
                    shared_types::validate::limits::MAX_SCAN_BEAMS
                ),
                self.beams,
            ));
        }
        if !self.angle_min.is_finite() {
            return Err(ConfigError::out_of_range(
                "angle_min",
                "finite",
                self.angle_min,
            ));
        }
        config::non_negative(&[("range_min", self.range_min), ("noise_std", self.noise_std)])?;
        for (field, rate) in [
            ("dropout_rate", self.dropout_rate),
            ("spurious_rate", self.spurious_rate),
        ] {
            if !(0.0..=1.0).contains(&rate) {
                return Err(ConfigError::out_of_range(field, "within [0, 1]", rate));
            }
        }
        config::positive(&[("range_max", self.range_max)])?;
        if self.range_min >= self.range_max {
            return Err(ConfigError::invalid(
                "range_min",
                format!(
                    "{} must be below range_max {}",
                    self.range_min, self.range_max
                ),
            ));
        }
        Ok(())
    }

    /// Angle between beams \[rad\].
    pub fn angle_increment(&self) -> f64 {
        std::f64::consts::TAU / self.beams as f64
    }
}

/// Distance along the ray from (x, y) in direction `angle` to the first solid cell of the
/// grid, or `None` within `max` \[m\].
pub fn cast_grid(world: &World, x: f64, y: f64, angle: f64, max: f64) -> Option<f64> {
    let info = &world.grid.info;
    let res = info.resolution;
    let (gx, gy) = info.world_to_grid(x, y);
    let a = angle - info.origin.yaw;
    let (dx, dy) = (a.cos(), a.sin());
    // in cell units
    let (px, py) = (gx / res, gy / res);
    let (mut c, mut r) = (px.floor() as i64, py.floor() as i64);
    if world.solid(c, r) {
        return Some(0.0);
    }
    let step_c = if dx > 0.0 { 1 } else { -1 };
    let step_r = if dy > 0.0 { 1 } else { -1 };
    let t_delta_x = if dx != 0.0 {
        (1.0 / dx).abs()
    } else {
        f64::INFINITY
    };
    let t_delta_y = if dy != 0.0 {
        (1.0 / dy).abs()
    } else {
        f64::INFINITY
    };
    let mut t_max_x = if dx > 0.0 {
        (c as f64 + 1.0 - px) / dx
    } else if dx < 0.0 {
        (px - c as f64) / -dx
    } else {
        f64::INFINITY
    };
    let mut t_max_y = if dy > 0.0 {
        (r as f64 + 1.0 - py) / dy
    } else if dy < 0.0 {
        (py - r as f64) / -dy
    } else {
        f64::INFINITY
    };
    let max_cells = max / res;
    loop {
        let t = if t_max_x < t_max_y {
            c += step_c;
            let t = t_max_x;
            t_max_x += t_delta_x;
            t
        } else {
            r += step_r;
            let t = t_max_y;
            t_max_y += t_delta_y;
            t
        };
        if t > max_cells {
            return None;
        }
        if world.solid(c, r) {
            return Some(t * res);
        }
    }
}

/// Distance along the ray to a shape centred at (cx, cy), or `None`.
pub fn cast_shape(shape: &Shape, cx: f64, cy: f64, x: f64, y: f64, angle: f64) -> Option<f64> {
    let (dx, dy) = (angle.cos(), angle.sin());
    match *shape {
        Shape::Circle { radius } => {
            let (ox, oy) = (x - cx, y - cy);
            let b = ox * dx + oy * dy;
            let c = ox * ox + oy * oy - radius * radius;
            if c <= 0.0 {
                return Some(0.0); // inside
            }
            let disc = b * b - c;
            if disc < 0.0 {
                return None;
            }
            let t = -b - disc.sqrt();
            (t >= 0.0).then_some(t)
        }
        Shape::Box { size } => {
            let (hx, hy) = (size[0] / 2.0, size[1] / 2.0);
            let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
            for (o, d, lo, hi) in [(x, dx, cx - hx, cx + hx), (y, dy, cy - hy, cy + hy)] {
                if d == 0.0 {
                    if o < lo || o > hi {
                        return None;
                    }
                } else {
                    let (a, b) = ((lo - o) / d, (hi - o) / d);
                    t0 = t0.max(a.min(b));
                    t1 = t1.min(a.max(b));
                }
            }
            (t0 <= t1).then_some(t0)
        }
    }
}

/// A beam's reading as an imperfect laser gives it: now and then no return, now and then a
/// spurious short one (each drawn only when its rate is set, so a perfect laser's noise
/// sequence is unchanged).
fn imperfect(laser: &LaserConfig, noise: &mut Noise, range: f64) -> f64 {
    if laser.dropout_rate > 0.0 && noise.uniform() < laser.dropout_rate {
        return f64::INFINITY;
    }
    if laser.spurious_rate > 0.0 && noise.uniform() < laser.spurious_rate {
        let far = range.min(laser.range_max);
        return laser.range_min + noise.uniform() * (far - laser.range_min).max(0.0);
    }
    range
}

/// One full scan from pose (x, y, yaw) at simulated time `t`, into `out` (resized).
pub fn scan(
    world: &World,
    laser: &LaserConfig,
    noise: &mut Noise,
    t: f64,
    pose: (f64, f64, f64),
    out: &mut Vec<f32>,
) {
    out.clear();
    let inc = laser.angle_increment();
    let positions: Vec<(f64, f64)> = world.obstacles.iter().map(|o| o.position(t)).collect();
    for i in 0..laser.beams {
        let a = pose.2 + laser.angle_min + i as f64 * inc;
        let mut best =
            cast_grid(world, pose.0, pose.1, a, laser.range_max).unwrap_or(f64::INFINITY);
        for (o, &(cx, cy)) in world.obstacles.iter().zip(&positions) {
            if !o.present(t) {
                continue;
            }
            if let Some(d) = cast_shape(&o.geometry(), cx, cy, pose.0, pose.1, a) {
                best = best.min(d);
            }
        }
        if best.is_finite() && laser.noise_std > 0.0 {
            best = (best + laser.noise_std * noise.gaussian()).max(0.0);
        }
        best = imperfect(laser, noise, best);
        out.push(if best <= laser.range_max {
            best as f32
        } else {
            f32::INFINITY
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::ObstacleSpec;

    fn paper() -> World {
        World {
            grid: shared_types::grid::paper(),
            obstacles: Vec::new(),
        }
    }

    #[test]
    fn paper_map_from_3_3_reads_the_cell_surfaces() {
        // issue 5: beams at 0, 90, 180, 270 deg from (3, 3) read 5.5, 11.5, 2.5, 2.5 m
        let w = paper();
        let laser = LaserConfig::default();
        let mut out = Vec::new();
        scan(
            &w,
            &laser,
            &mut Noise::new(1),
            0.0,
            (3.0, 3.0, 0.0),
            &mut out,
        );
        for (beam, expected) in [(0, 5.5), (90, 11.5), (180, 2.5), (270, 2.5)] {
            assert!(
                (out[beam] as f64 - expected).abs() < 1e-5,
                "beam {beam}: {} vs {expected}",
                out[beam]
            );
        }
    }

    #[test]
    fn grid_rays_in_every_quadrant_and_grazing() {
        let w = paper();
        // from (3, 3) diagonal up-right: cells (9..10, 2..4) are walls; the ray y - 3 = x - 3
        // meets the square of cell (9, 9)? compute against brute-force marching instead
        for k in 0..72 {
            let a = (k as f64 * 5.0 + 0.37).to_radians();
            let exact = cast_grid(&w, 3.2, 3.1, a, 100.0).unwrap();
            // march in tiny steps until inside a solid cell
            let mut t = 0.0;
            loop {
                let (x, y) = (3.2 + t * a.cos(), 3.1 + t * a.sin());
                let (c, r) = ((x + 0.5).floor() as i64, (y + 0.5).floor() as i64);
                if w.solid(c, r) {
                    break;
                }
                t += 1e-4;
            }
            assert!(
                (exact - t).abs() < 2e-4,
                "angle {a}: {exact} vs marched {t}"
            );
        }
        // grazing: along a row boundary y = 0.5 (between row 0 walls and row 1), from inside
        let d = cast_grid(&w, 3.0, 0.5 + 1e-9, 0.0, 100.0).unwrap();
        assert!(d > 0.0);
    }

    #[test]
    fn shapes_hand_computed() {
        let circle = Shape::Circle { radius: 1.0 };
        assert!((cast_shape(&circle, 5.0, 0.0, 0.0, 0.0, 0.0).unwrap() - 4.0).abs() < 1e-12);
        assert!(cast_shape(&circle, 5.0, 0.0, 0.0, 0.0, std::f64::consts::PI).is_none());
        // tangent-ish miss
        assert!(cast_shape(&circle, 5.0, 1.01, 0.0, 0.0, 0.0).is_none());
        let boxed = Shape::Box { size: [2.0, 2.0] };
        assert!(
            (cast_shape(&boxed, -5.0, 0.0, 0.0, 0.0, std::f64::consts::PI).unwrap() - 4.0).abs()
                < 1e-12
        );
        assert!(
            (cast_shape(&boxed, 0.0, 5.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2).unwrap() - 4.0)
                .abs()
                < 1e-12
        );
        // 45 deg into a box corner region
        let d = cast_shape(&boxed, 3.0, 3.0, 0.0, 0.0, std::f64::consts::FRAC_PI_4).unwrap();
        assert!((d - 2f64.sqrt() * 2.0).abs() < 1e-12);
        let o = ObstacleSpec::circle(1.0, [0.0, 0.0], Some([1.0, 0.0]));
        assert_eq!(o.position(2.0), (2.0, 0.0));
    }

    #[test]
    fn an_imperfect_laser_drops_and_invents_returns_at_its_rates() {
        let w = paper();
        let laser = LaserConfig {
            dropout_rate: 0.1,
            spurious_rate: 0.05,
            ..LaserConfig::default()
        };
        let mut perfect = Vec::new();
        scan(
            &w,
            &LaserConfig::default(),
            &mut Noise::new(1),
            0.0,
            (3.0, 3.0, 0.0),
            &mut perfect,
        );
        let (mut dropped, mut spurious, mut total) = (0, 0, 0);
        let mut noise = Noise::new(3);
        let mut out = Vec::new();
        for _ in 0..100 {
            scan(&w, &laser, &mut noise, 0.0, (3.0, 3.0, 0.0), &mut out);
            for (&r, &truth) in out.iter().zip(&perfect) {
                total += 1;
                if r.is_infinite() {
                    dropped += 1;
                } else if r < truth - 1e-4 {
                    spurious += 1;
                    assert!(r as f64 >= laser.range_min, "{r} below range_min");
                }
            }
        }
        // every beam of the paper map from (3, 3) hits a wall
        assert!(perfect.iter().all(|r| r.is_finite()));
        let (dropped, spurious) = (
            dropped as f64 / total as f64,
            spurious as f64 / total as f64,
        );
        assert!((dropped - 0.1).abs() < 0.01, "dropped {dropped}");
        // a spurious return is drawn only for beams that were not dropped
        assert!((spurious - 0.9 * 0.05).abs() < 0.01, "spurious {spurious}");
    }

    #[test]
    fn rates_outside_zero_to_one_are_refused_naming_the_field() {
        let bad = LaserConfig {
            dropout_rate: 1.5,
            ..LaserConfig::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("dropout_rate"));
    }

    #[test]
    fn noise_is_seeded() {
        let (mut a, mut b) = (Noise::new(7), Noise::new(7));
        for _ in 0..10 {
            assert_eq!(a.gaussian(), b.gaussian());
        }
    }
}
