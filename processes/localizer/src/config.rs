//! The localizer's parameters, named as Nav2's nav2_amcl names them, with its defaults.

use serde::{Deserialize, Serialize};
use shared_types::config::{self, ConfigError};

/// Adaptive Monte Carlo localization's parameters (the `[localizer]` table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LocalizerConfig {
    /// Fewest particles KLD-sampling keeps. Nav2: 500.
    pub min_particles: usize,
    /// Most particles. Nav2: 2000.
    pub max_particles: usize,
    /// Particles drawn over the free map for global localization (`--global`), and the
    /// most KLD-sampling keeps until the estimate is confident: the first scans then weigh
    /// enough hypotheses to hold one near the truth on a map whose places look alike, after
    /// which the set shrinks to `max_particles`. Default 20,000 (nav2_amcl has one size for
    /// both).
    pub global_max_particles: usize,
    /// The odometry motion model's noise, alpha1..4 (Probabilistic Robotics, Table 5.6):
    /// rotation from rotation, rotation from translation, translation from translation,
    /// translation from rotation. Nav2: 0.2 each.
    pub alpha: [f64; 4],
    /// Beams of a scan the sensor model weighs, evenly spread. Nav2: 60.
    pub max_beams: usize,
    /// Distance beyond which a beam's end point is as unlikely as anywhere far from an
    /// obstacle \[m\]. Nav2: 2.0.
    pub laser_likelihood_max_dist: f64,
    /// Standard deviation of a beam end point's distance to the nearest obstacle \[m\].
    /// Nav2: 0.2.
    pub sigma_hit: f64,
    /// Weight of the Gaussian around obstacles in the likelihood field. Nav2: 0.5.
    pub z_hit: f64,
    /// Weight of the uniform part (readings that fit nothing). Nav2: 0.5.
    pub z_rand: f64,
    /// How much of an independent measurement each beam counts as: the exponent of each
    /// beam's likelihood. Neighbouring beams share their errors (the map's, the laser's), so
    /// taking them as independent makes the filter overconfident and a first scan collapses
    /// the particles onto a wrong place (Probabilistic Robotics, 6.3). Default 0.2.
    pub beam_weight: f64,
    /// `beam_weight` while a global start has not settled (`global_max_particles` kept): the
    /// softer weighing keeps the particles of places that look alike to a first scan (a
    /// rectangular hall looks the same turned about) until the drive tells them apart.
    /// Default 0.05.
    pub global_beam_weight: f64,
    /// Update after this much translation \[m\]. Nav2: 0.25.
    pub update_min_d: f64,
    /// Update after this much rotation \[rad\]. Nav2: 0.2.
    pub update_min_a: f64,
    /// KLD-sampling's bound on the error of the particle approximation. Nav2: 0.05.
    pub pf_err: f64,
    /// KLD-sampling's upper standard normal quantile (0.99: 2.326). Nav2: 0.99.
    pub pf_z: f64,
    /// KLD histogram cell size in x and y \[m\]. AMCL: 0.5.
    pub kld_cell_m: f64,
    /// KLD histogram cell size in yaw \[rad\]. AMCL: 10 deg.
    pub kld_cell_rad: f64,
    /// Decay of the slow average of the measurement likelihood (recovery). Nav2: 0.001.
    pub recovery_alpha_slow: f64,
    /// Decay of the fast average; random particles are added while the fast average falls
    /// below the slow one. Nav2: 0.1.
    pub recovery_alpha_fast: f64,
    /// Standard deviations of the particles around a given start or initial pose: x and y
    /// \[m\]. Default 0.25 (RViz's "2D Pose Estimate" sends a variance of 0.25 m², so 0.5;
    /// a launch file's start is known better).
    pub initial_std_xy: f64,
    /// ... and yaw \[rad\]. Default 0.15.
    pub initial_std_yaw: f64,
    /// The estimate is confident (tracking) once the position's standard deviation is below
    /// this \[m\]. Default 0.15.
    pub tracking_std_m: f64,
    /// ... and the heading's below this \[rad\]. Default 0.2.
    pub tracking_std_rad: f64,
    /// A confident estimate is lost when the position's standard deviation grows past this
    /// \[m\]. Default 0.5.
    pub lost_std_m: f64,
    /// ... or when the scans stop fitting the map: the fast average of the measurement
    /// likelihood falls below this share of the slow one. Default 0.3.
    pub lost_fit_ratio: f64,
    /// ... or when, in five scans in a row, fewer than this share of the returns end within
    /// `lost_match_m` of the map's obstacles from the estimate (the robot was carried off:
    /// the averages above take many updates to see it). Default 0.5.
    pub lost_match_ratio: f64,
    /// A return ends on the map when it is this close to an obstacle \[m\]. Default 0.1.
    pub lost_match_m: f64,
    /// Update at least this often while the odometry stands still \[s\]; 0 never (Nav2's
    /// behaviour: a still robot's repeated scans make the particles overconfident). Default 0.
    pub update_max_interval_s: f64,
    /// Refine the published pose by matching the scan against the map
    /// ([`crate::refine`]) while tracking. Default true.
    pub refine: bool,
    /// Refine the pose against every scan between filter updates too (while tracking), and
    /// publish it. Default true.
    pub refine_every_scan: bool,
    /// The refinement's beams, evenly spread. Default 180.
    pub refine_max_beams: usize,
    /// The refinement's standard deviation of an end point's distance to an obstacle
    /// \[m\]. Default 0.05.
    pub refine_sigma_m: f64,
    /// The hill climb's first step in x and y \[m\]. Default 0.04.
    pub refine_step_m: f64,
    /// ... and in yaw \[rad\]. Default 0.02.
    pub refine_step_rad: f64,
    /// ... and its last (the refinement's resolution) \[m\]; the yaw step shrinks with it.
    /// Default 0.0025.
    pub refine_min_step_m: f64,
    /// A refined pose farther than this from the filter's estimate (carried by the odometry
    /// between updates) is not taken \[m\]. Default 0.3.
    pub refine_max_shift_m: f64,
    /// Seed of the filter's random numbers. Default 1.
    pub seed: u64,
}

impl Default for LocalizerConfig {
    fn default() -> Self {
        LocalizerConfig {
            min_particles: 500,
            max_particles: 2000,
            global_max_particles: 20_000,
            alpha: [0.2; 4],
            max_beams: 60,
            laser_likelihood_max_dist: 2.0,
            sigma_hit: 0.2,
            z_hit: 0.5,
            z_rand: 0.5,
            beam_weight: 0.2,
            global_beam_weight: 0.05,
            update_min_d: 0.25,
            update_min_a: 0.2,
            pf_err: 0.05,
            pf_z: 0.99,
            kld_cell_m: 0.5,
            kld_cell_rad: 10f64.to_radians(),
            recovery_alpha_slow: 0.001,
            recovery_alpha_fast: 0.1,
            initial_std_xy: 0.25,
            initial_std_yaw: 0.15,
            tracking_std_m: 0.15,
            tracking_std_rad: 0.2,
            lost_std_m: 0.5,
            lost_fit_ratio: 0.3,
            lost_match_ratio: 0.5,
            lost_match_m: 0.1,
            update_max_interval_s: 0.0,
            refine: true,
            refine_every_scan: true,
            refine_max_beams: 180,
            refine_sigma_m: 0.05,
            refine_step_m: 0.04,
            refine_step_rad: 0.02,
            refine_min_step_m: 0.0025,
            refine_max_shift_m: 0.3,
            seed: 1,
        }
    }
}

impl LocalizerConfig {
    /// Checks every value; the error names the field and the value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.min_particles == 0 || self.min_particles > self.max_particles {
            return Err(ConfigError::invalid(
                "min_particles",
                format!(
                    "{} must be at least 1 and at most max_particles {}",
                    self.min_particles, self.max_particles
                ),
            ));
        }
        if self.global_max_particles < self.max_particles {
            return Err(ConfigError::invalid(
                "global_max_particles",
                format!(
                    "{} must be at least max_particles {}",
                    self.global_max_particles, self.max_particles
                ),
            ));
        }
        if self.max_beams == 0 {
            return Err(ConfigError::out_of_range("max_beams", "at least 1", 0));
        }
        config::positive(&[
            ("laser_likelihood_max_dist", self.laser_likelihood_max_dist),
            ("sigma_hit", self.sigma_hit),
            ("beam_weight", self.beam_weight),
            ("global_beam_weight", self.global_beam_weight),
            ("pf_err", self.pf_err),
            ("kld_cell_m", self.kld_cell_m),
            ("kld_cell_rad", self.kld_cell_rad),
            ("initial_std_xy", self.initial_std_xy),
            ("initial_std_yaw", self.initial_std_yaw),
            ("tracking_std_m", self.tracking_std_m),
            ("tracking_std_rad", self.tracking_std_rad),
            ("refine_sigma_m", self.refine_sigma_m),
            ("lost_match_m", self.lost_match_m),
            ("refine_step_m", self.refine_step_m),
            ("refine_step_rad", self.refine_step_rad),
            ("refine_min_step_m", self.refine_min_step_m),
        ])?;
        if self.refine_max_beams == 0 {
            return Err(ConfigError::out_of_range(
                "refine_max_beams",
                "at least 1",
                0,
            ));
        }
        if self.lost_std_m <= self.tracking_std_m {
            return Err(ConfigError::invalid(
                "lost_std_m",
                format!(
                    "{} must be above tracking_std_m {}",
                    self.lost_std_m, self.tracking_std_m
                ),
            ));
        }
        if !(0.0..1.0).contains(&self.lost_match_ratio) {
            return Err(ConfigError::out_of_range(
                "lost_match_ratio",
                "within [0, 1)",
                self.lost_match_ratio,
            ));
        }
        if !(0.0..1.0).contains(&self.lost_fit_ratio) {
            return Err(ConfigError::out_of_range(
                "lost_fit_ratio",
                "within [0, 1)",
                self.lost_fit_ratio,
            ));
        }
        config::non_negative(&[
            ("alpha[0]", self.alpha[0]),
            ("alpha[1]", self.alpha[1]),
            ("alpha[2]", self.alpha[2]),
            ("alpha[3]", self.alpha[3]),
            ("z_hit", self.z_hit),
            ("z_rand", self.z_rand),
            ("update_min_d", self.update_min_d),
            ("update_min_a", self.update_min_a),
            ("recovery_alpha_slow", self.recovery_alpha_slow),
            ("recovery_alpha_fast", self.recovery_alpha_fast),
            ("update_max_interval_s", self.update_max_interval_s),
            ("refine_max_shift_m", self.refine_max_shift_m),
        ])?;
        if !(self.pf_z > 0.5 && self.pf_z < 1.0) {
            return Err(ConfigError::out_of_range(
                "pf_z",
                "within (0.5, 1)",
                self.pf_z,
            ));
        }
        if self.z_hit + self.z_rand <= 0.0 {
            return Err(ConfigError::invalid("z_hit", "z_hit + z_rand must be > 0"));
        }
        Ok(())
    }
}

impl config::Configuration for LocalizerConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        LocalizerConfig::validate(self)
    }
}
