//! The localizer of zeronav: where the robot is on the map when its odometry drifts, by
//! adaptive Monte Carlo localization on the occupancy grid, pure (no IPC, no clock).
//!
//! - [`config`]: [`LocalizerConfig`], with Nav2's nav2_amcl names and defaults.
//! - [`field`]: the map's likelihood field, computed once per map.
//! - [`filter`]: the particle filter: the odometry motion model, the likelihood field
//!   sensor model, KLD-sampling, low-variance resampling, recovery by random particles.
//! - [`refine`]: the published pose sharpened by matching the scan against the map.
//! - [`bench`]: the workload `localizer bench` times.
//! - [`Localizer`]: the filter behind its update gates, and the map -> odom transform it
//!   gives (REP-105).
//!
//! Design decision: the filter is stepped with the odometry and the scan of each tick by its
//! caller, so the same code runs in the process, in tests and in benchmarks.
#![deny(missing_docs)]

pub mod bench;
pub mod config;
pub mod field;
pub mod filter;
pub mod refine;

pub use config::LocalizerConfig;
pub use field::LikelihoodField;
pub use filter::{Estimate, Particle, ParticleFilter};

use shared_types::geometry::{angle_diff, compose, invert, ScanGeometry};
use shared_types::grid::OccupancyGrid;
use shared_types::messages::{LocalizationState, Pose2D};

/// Scans in a row whose returns mostly miss the map that make a tracking estimate lost: one
/// can be a crowd passing in front of the laser, half a second of them a robot not where it
/// is thought to be.
const MISMATCHES_LOST: usize = 5;

/// What a [`Localizer::step`] did with a scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// The filter updated (and the pose was refined, while tracking).
    Updated,
    /// Between updates, the pose was refined against the scan.
    Refined,
    /// Nothing: no update was due, and no refinement.
    Unchanged,
}

/// The filter behind its update gates.
#[derive(Debug, Clone)]
pub struct Localizer {
    config: LocalizerConfig,
    field: LikelihoodField,
    filter: ParticleFilter,
    /// The odometry pose and time \[s\] of the last update; `None` before the first.
    last_update: Option<(Pose2D, f64)>,
    /// The estimate of the last update, from the weighed particles (before resampling mixes
    /// in random ones), its pose refined by the latest scan match.
    estimate: Estimate,
    /// The odometry pose the estimate's pose holds at (the last update's, or the last scan
    /// match's).
    fixed_at: Option<Pose2D>,
    /// The particles' mean pose at the last update, before any scan match: carried by the
    /// odometry, what every scan match is held to (within `refine_max_shift_m`, outside
    /// obstacles). Each match starts where the one before ended, so the pose does not flicker
    /// between look-alike fits; held to nothing but the one before, a robot standing still
    /// while its odometry's heading drifts would slide, a scan at a time, until a box's face
    /// sat on a wall's.
    filtered: Pose2D,
    state: LocalizationState,
    /// The share of the last update's returns that ended on the map from the estimate
    /// ([`refine::match_ratio`]), and how many updates in a row it was below
    /// `lost_match_ratio`.
    matched: Option<f64>,
    mismatches: usize,
    /// The next scan updates the filter whatever the odometry did (the search just widened).
    update_now: bool,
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
            filtered: estimate.pose,
            estimate,
            fixed_at: None,
            state: LocalizationState::Initializing,
            matched: None,
            mismatches: 0,
            update_now: false,
        }
    }

    /// Starts over around `pose`, with the configured initial spread (an initial pose given
    /// by hand); the next step updates at once.
    pub fn start_over_at(&mut self, pose: Pose2D) {
        let c = &self.config;
        let std = [c.initial_std_xy, c.initial_std_xy, c.initial_std_yaw];
        self.filter = ParticleFilter::around(c.clone(), pose, std);
        self.estimate = self.filter.estimate();
        self.filtered = self.estimate.pose;
        self.last_update = None;
        self.fixed_at = None;
        self.state = LocalizationState::Initializing;
        self.mismatches = 0;
    }

    /// Tabulates the sensor model for scans of `range_max` now, rather than at the first
    /// scan's update (a benchmark times the updates apart from it).
    pub fn prepare(&mut self, range_max: f64) {
        self.field.prepare(range_max);
    }

    /// Where `pose` falls on the map: `Ok` in a free cell, else the centre of the nearest
    /// free cell (`None` when the map has none, or `pose` is off it and nothing is near).
    pub fn check_pose(&self, pose: Pose2D) -> Result<(), Option<(f64, f64)>> {
        self.field.check_free(pose.x, pose.y)
    }

    /// Takes one tick: the odometry pose, its time \[s\], and the scan taken there. The
    /// filter updates on the first scan and then whenever the odometry has moved
    /// `update_min_d` or turned `update_min_a` since the last update (or
    /// `update_max_interval_s` passed, when set). Between updates, while tracking, the pose is
    /// refined against every scan (`refine_every_scan`): a wheel odometry's heading wanders
    /// within the update distance far enough to put a return 5 m away 0.1 m off.
    pub fn step(
        &mut self,
        odom: Pose2D,
        time_s: f64,
        geometry: &ScanGeometry,
        ranges: &[f32],
    ) -> Step {
        let c = &self.config;
        if let Some((last, last_s)) = self.last_update {
            let moved = (odom.x - last.x).hypot(odom.y - last.y);
            let turned = angle_diff(odom.yaw, last.yaw).abs();
            let overdue =
                c.update_max_interval_s > 0.0 && time_s - last_s >= c.update_max_interval_s;
            if moved < c.update_min_d && turned < c.update_min_a && !overdue && !self.update_now {
                return self.refine_between_updates(odom, geometry, ranges);
            }
            self.filter.predict(last, odom);
        }
        self.field.prepare(geometry.range_max);
        let w_avg = self.filter.weigh(&self.field, geometry, ranges);
        self.estimate = self.filter.estimate();
        self.filtered = self.estimate.pose;
        self.filter.resample(&self.field, w_avg);
        self.last_update = Some((odom, time_s));
        self.update_now = false;
        self.fixed_at = Some(odom);
        if self.config.refine && self.state == LocalizationState::Tracking {
            let filtered = self.estimate.pose;
            self.estimate.pose = self.refined(filtered, filtered, geometry, ranges);
        }
        self.note_match(geometry, ranges);
        match self.next_state() {
            LocalizationState::Lost if self.state != LocalizationState::Lost => self.become_lost(),
            LocalizationState::Tracking => {
                self.state = LocalizationState::Tracking;
                self.filter.settle();
            }
            next => self.state = next,
        }
        Step::Updated
    }

    /// Between filter updates: the pose the odometry now gives, matched against the scan.
    fn refine_between_updates(
        &mut self,
        odom: Pose2D,
        geometry: &ScanGeometry,
        ranges: &[f32],
    ) -> Step {
        let c = &self.config;
        if !(c.refine && c.refine_every_scan && self.state == LocalizationState::Tracking) {
            return Step::Unchanged;
        }
        let (Some(map_to_odom), Some((updated_at, _))) = (self.map_to_odom(), self.last_update)
        else {
            return Step::Unchanged;
        };
        let filtered = compose(compose(self.filtered, invert(updated_at)), odom);
        self.field.prepare(geometry.range_max);
        self.estimate.pose = self.refined(compose(map_to_odom, odom), filtered, geometry, ranges);
        self.fixed_at = Some(odom);
        self.note_match(geometry, ranges);
        if self.mismatches >= MISMATCHES_LOST {
            // carried off between updates: no need to wait for the odometry to move
            self.become_lost();
        }
        Step::Refined
    }

    /// Counts the scans in a row whose returns mostly miss the map from the estimate.
    fn note_match(&mut self, geometry: &ScanGeometry, ranges: &[f32]) {
        let from = ScanGeometry {
            pose: self.estimate.pose,
            ..*geometry
        };
        self.matched =
            refine::match_ratio(&self.field, self.estimate.pose, &from, ranges, &self.config);
        let mismatched = self
            .matched
            .is_some_and(|m| m < self.config.lost_match_ratio);
        self.mismatches = if mismatched { self.mismatches + 1 } else { 0 };
    }

    /// Lost: the search widens to the whole map (as Nav2's global relocalization).
    fn become_lost(&mut self) {
        self.state = LocalizationState::Lost;
        self.filter.search_anywhere(&self.field);
        self.update_now = true;
    }

    /// The scan matched to the map ([`refine::refine`]) from `start`, taken only within
    /// `refine_max_shift_m` of the filter's estimate `filtered` and outside obstacles; else
    /// matched from `filtered` itself, or `filtered` when that match is not taken either.
    fn refined(
        &self,
        start: Pose2D,
        filtered: Pose2D,
        geometry: &ScanGeometry,
        ranges: &[f32],
    ) -> Pose2D {
        let taken = |p: &Pose2D| {
            (p.x - filtered.x).hypot(p.y - filtered.y) <= self.config.refine_max_shift_m
                && !self.field.is_occupied(p.x, p.y)
        };
        let matched = |from: Pose2D| {
            // the scan's own pose is the odometry's; it is matched from `from`
            let scan = ScanGeometry {
                pose: from,
                ..*geometry
            };
            refine::refine(&self.field, from, &scan, ranges, &self.config)
        };
        let from_start = matched(start);
        if taken(&from_start) {
            return from_start;
        }
        if start != filtered {
            let from_filtered = matched(filtered);
            if taken(&from_filtered) {
                return from_filtered;
            }
        }
        filtered
    }

    /// The state after an update: confident once the spread is small, lost when a confident
    /// estimate spreads out or its scans stop fitting the map, confident again when it is
    /// small and fits.
    fn next_state(&self) -> LocalizationState {
        let c = &self.config;
        let (std_m, std_rad) = self.spread();
        let fits = self.filter.fit() >= c.lost_fit_ratio && self.mismatches < MISMATCHES_LOST;
        let confident = std_m < c.tracking_std_m && std_rad < c.tracking_std_rad && fits;
        match self.state {
            LocalizationState::Tracking if std_m > c.lost_std_m || !fits => LocalizationState::Lost,
            LocalizationState::Tracking => LocalizationState::Tracking,
            _ if confident => LocalizationState::Tracking,
            other => other,
        }
    }

    /// The estimate's spread: the position's standard deviation (the root of the larger
    /// eigenvalue of its covariance) \[m\] and the heading's \[rad\].
    pub fn spread(&self) -> (f64, f64) {
        let cov = &self.estimate.covariance;
        let position = cov.fixed_view::<2, 2>(0, 0).symmetric_eigenvalues();
        (position.max().max(0.0).sqrt(), cov[(2, 2)].max(0.0).sqrt())
    }

    /// The share of the last update's returns that ended on the map from the estimate
    /// (`None` before the first update, or for a scan without returns).
    pub fn matched(&self) -> Option<f64> {
        self.matched
    }

    /// The localization's state.
    pub fn state(&self) -> LocalizationState {
        self.state
    }

    /// The odometry pose and time \[s\] of the last update.
    pub fn last_update(&self) -> Option<(Pose2D, f64)> {
        self.last_update
    }

    /// The estimate of the robot's pose: the weighted mean of the particles the last update
    /// weighed and their covariance, the pose refined by the latest scan match.
    pub fn estimate(&self) -> Estimate {
        self.estimate
    }

    /// The map -> odom transform: the estimate composed with the inverse of the odometry pose
    /// it was made at; `None` before the first update. A consumer corrects each odometry pose
    /// with it at once (`shared_types::geometry::compose(map_to_odom, odom)`).
    pub fn map_to_odom(&self) -> Option<Pose2D> {
        let odom = self.fixed_at?;
        Some(compose(self.estimate.pose, invert(odom)))
    }

    /// The particles, for viewers.
    pub fn particles(&self) -> &[Particle] {
        self.filter.particles()
    }
}
