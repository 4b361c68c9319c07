//! The particle filter: adaptive Monte Carlo localization (Probabilistic Robotics, Table 8.3,
//! with KLD-sampling, Table 8.4), as Nav2's nav2_amcl does it.

use crate::config::LocalizerConfig;
use crate::field::LikelihoodField;
use nalgebra::Matrix3;
use shared_types::geometry::{angle_diff, odometry_motion, ScanGeometry};
use shared_types::messages::Pose2D;
use shared_types::random::Noise;

/// One hypothesis of the robot's pose in the map frame, and its weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle {
    /// The pose.
    pub pose: Pose2D,
    /// Its normalised weight.
    pub weight: f64,
}

/// The filter's estimate: the weighted mean pose and its covariance (x, y, yaw).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The mean pose (yaw as a circular mean).
    pub pose: Pose2D,
    /// The covariance of x \[m\], y \[m\], yaw \[rad\].
    pub covariance: Matrix3<f64>,
}

/// The particles and what the filter keeps between updates.
#[derive(Debug)]
pub struct ParticleFilter {
    config: LocalizerConfig,
    particles: Vec<Particle>,
    noise: Noise,
    /// Slow and fast averages of the measurement likelihood (the recovery's, Table 8.3).
    w_slow: f64,
    w_fast: f64,
    /// The most particles KLD-sampling may keep now: `global_max_particles` from a global
    /// start until [`ParticleFilter::settle`], `max_particles` otherwise.
    most: usize,
    /// Buffers an update reuses (it would otherwise allocate them every time).
    scratch: Scratch,
}

/// [`ParticleFilter`]'s working buffers.
#[derive(Debug, Clone, Default)]
struct Scratch {
    cloud: LatticeCloud,
    log_fit: Vec<f32>,
    next: Vec<Particle>,
}

/// The working buffers carry nothing from one update to the next: a clone starts with its
/// own, and `clone_from` keeps the ones it has (a filter reset to another's state then
/// updates without allocating, as a running one does).
impl Clone for ParticleFilter {
    fn clone(&self) -> Self {
        ParticleFilter {
            config: self.config.clone(),
            particles: self.particles.clone(),
            noise: self.noise.clone(),
            w_slow: self.w_slow,
            w_fast: self.w_fast,
            most: self.most,
            scratch: Scratch::default(),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.config.clone_from(&source.config);
        self.particles.clone_from(&source.particles);
        self.noise.clone_from(&source.noise);
        (self.w_slow, self.w_fast, self.most) = (source.w_slow, source.w_fast, source.most);
    }
}

impl ParticleFilter {
    /// `max_particles` particles drawn around `pose` with standard deviations `std` (x, y,
    /// yaw).
    pub fn around(config: LocalizerConfig, pose: Pose2D, std: [f64; 3]) -> Self {
        let mut noise = Noise::new(config.seed);
        let n = config.max_particles;
        let particles = (0..n)
            .map(|_| Particle {
                pose: Pose2D::new(
                    pose.x + std[0] * noise.gaussian(),
                    pose.y + std[1] * noise.gaussian(),
                    angle_diff(pose.yaw + std[2] * noise.gaussian(), 0.0),
                ),
                weight: 1.0 / n as f64,
            })
            .collect();
        Self::with(config, particles, noise)
    }

    /// `global_max_particles` particles spread over the free cells of `field` (global
    /// localization: the robot could be anywhere), as many kept until
    /// [`ParticleFilter::settle`].
    pub fn anywhere(config: LocalizerConfig, field: &LikelihoodField) -> Self {
        let mut noise = Noise::new(config.seed);
        let n = config.global_max_particles;
        let particles = (0..n)
            .map(|_| Particle {
                pose: random_free_pose(field, &mut noise),
                weight: 1.0 / n as f64,
            })
            .collect();
        Self::with(config, particles, noise)
    }

    /// Widens the search to the whole free map, as a global start (until
    /// [`ParticleFilter::settle`]): the current particles stay, and random ones over the free
    /// map fill the set up to `global_max_particles`, all weighed alike. Where the current
    /// set was right its particles win the next updates again; where the robot was carried
    /// off, the random ones near it do.
    pub fn search_anywhere(&mut self, field: &LikelihoodField) {
        let n = self.config.global_max_particles;
        while self.particles.len() < n {
            let pose = random_free_pose(field, &mut self.noise);
            self.particles.push(Particle { pose, weight: 0.0 });
        }
        let weight = 1.0 / self.particles.len() as f64;
        for p in &mut self.particles {
            p.weight = weight;
        }
        (self.w_slow, self.w_fast) = (0.0, 0.0);
        self.most = n;
    }

    fn with(config: LocalizerConfig, particles: Vec<Particle>, noise: Noise) -> Self {
        ParticleFilter {
            most: particles.len().max(config.max_particles),
            config,
            particles,
            noise,
            w_slow: 0.0,
            w_fast: 0.0,
            scratch: Scratch::default(),
        }
    }

    /// From now on at most `max_particles`: the estimate is confident (a global start's
    /// larger set has served).
    pub fn settle(&mut self) {
        self.most = self.config.max_particles;
    }

    /// How well the scans fit the map lately: the fast average of the measurement likelihood
    /// over the slow one (1 before the first update; below 1 while the fit falls).
    pub fn fit(&self) -> f64 {
        if self.w_slow > 0.0 {
            self.w_fast / self.w_slow
        } else {
            1.0
        }
    }

    /// The particles.
    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }

    /// Moves every particle by the odometry's motion from `before` to `after`, each with its
    /// own noise: `sample_motion_model_odometry` (Probabilistic Robotics, Table 5.6; alpha1..4
    /// as variances, as Nav2 reads them).
    pub fn predict(&mut self, before: Pose2D, after: Pose2D) {
        let (rot1, trans, rot2) = odometry_motion(before, after);
        let a = self.config.alpha;
        let std_rot1 = (a[0] * rot1 * rot1 + a[1] * trans * trans).sqrt();
        let std_trans = (a[2] * trans * trans + a[3] * (rot1 * rot1 + rot2 * rot2)).sqrt();
        let std_rot2 = (a[0] * rot2 * rot2 + a[1] * trans * trans).sqrt();
        for p in &mut self.particles {
            let (n1, n2, n3) = (
                self.noise.normal(),
                self.noise.normal(),
                self.noise.normal(),
            );
            let r1 = rot1 - std_rot1 * n1;
            let t = trans - std_trans * n2;
            let r2 = rot2 - std_rot2 * n3;
            let heading = p.pose.yaw + r1;
            // in f32: a step of at most an update's distance moves by well under a micrometre
            // less than in f64, at a third of the cost
            let (sin, cos) = (heading as f32).sin_cos();
            p.pose = Pose2D::new(
                p.pose.x + t * f64::from(cos),
                p.pose.y + t * f64::from(sin),
                angle_diff(heading + r2, 0.0),
            );
        }
    }

    /// Weighs every particle by how well the scan fits the map from its pose: the likelihood
    /// field model (Probabilistic Robotics, Table 6.3), the product over `max_beams` beams,
    /// each raised to `beam_weight`,
    /// evenly spread, of `z_hit * gaussian(distance to the nearest obstacle surface) + z_rand /
    /// range_max`, taken as a sum of logarithms (readings that are NaN or out of range carry
    /// nothing, REP-117); a particle inside an obstacle of the map weighs nothing; then
    /// normalised. Returns the measurement likelihood the recovery
    /// follows: the weighted mean of each particle's likelihood per beam (the geometric mean
    /// over its beams), which does not depend on how many beams or particles there are.
    /// `field` must be prepared for the scan's range_max ([`LikelihoodField::prepare`]).
    pub fn weigh(
        &mut self,
        field: &LikelihoodField,
        geometry: &ScanGeometry,
        ranges: &[f32],
    ) -> f64 {
        assert!(
            field.is_prepared_for(geometry.range_max),
            "the likelihood field is not prepared for the scan's range_max"
        );
        let beams = chosen_beams(geometry, ranges, self.config.max_beams);
        if beams.is_empty() {
            return 0.0;
        }
        let per_beam = 1.0 / beams.len() as f64;
        // beam by beam over all particles: the particles of a cloud put one beam's end points
        // close together, so its look-ups share the cache lines of the table
        let scale = field.lattice_per_m();
        let beams: Vec<(f64, f64)> = beams
            .iter()
            .map(|&(bc, bs, r)| (r * scale * bc, r * scale * bs))
            .collect();
        let Scratch { cloud, log_fit, .. } = &mut self.scratch;
        cloud.fill(&self.particles, field);
        log_fit.clear();
        log_fit.resize(cloud.x.len(), 0.0);
        for &(bx, by) in &beams {
            cloud.add_beam(field, bx as f32, by as f32, log_fit);
        }
        let log_fit = &mut log_fit[..self.particles.len()];
        // the map as a prior on the pose (Probabilistic Robotics, 5.6, p(x | m)): no robot
        // stands inside an obstacle, however well a scan from there fits (a box's face on a
        // wall's, seen from beyond the wall)
        for (k, log) in log_fit.iter_mut().enumerate() {
            if field.occupied_at(field.lattice_index(cloud.x[k], cloud.y[k])) {
                *log = f32::NEG_INFINITY;
            }
        }
        let log_fit = &*log_fit;
        let w_avg: f64 = self
            .particles
            .iter()
            .zip(log_fit)
            .map(|(p, &log)| p.weight * f64::from((log * per_beam as f32).exp()))
            .sum();
        // the exponentials in f32, as the sums they come from (a third of f64's cost)
        let best = log_fit.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        // a global start's set is weighed softer until it settles: a first scan that happens
        // to fit a look-alike place better leaves the true place its particles
        let beam_weight = if self.most > self.config.max_particles {
            self.config.global_beam_weight
        } else {
            self.config.beam_weight
        } as f32;
        let mut total = 0.0;
        for (p, &log) in self.particles.iter_mut().zip(log_fit) {
            // each beam counts as `beam_weight` of an independent measurement
            p.weight *= f64::from(((log - best) * beam_weight).exp());
            total += p.weight;
        }
        let n = self.particles.len() as f64;
        for p in &mut self.particles {
            p.weight = if total > 0.0 {
                p.weight / total
            } else {
                1.0 / n
            };
        }
        w_avg
    }

    /// Draws the next particle set: as many as KLD-sampling asks for the spread of the
    /// current one (between min and max particles), by low-variance resampling (Table 4.4),
    /// with random particles mixed in while the measurement likelihood `w_avg` falls short of
    /// its long-run average (the recovery of Table 8.3, alpha_slow/alpha_fast).
    pub fn resample(&mut self, field: &LikelihoodField, w_avg: f64) {
        let c = &self.config;
        if self.w_slow == 0.0 {
            (self.w_slow, self.w_fast) = (w_avg, w_avg);
        } else {
            self.w_slow += c.recovery_alpha_slow * (w_avg - self.w_slow);
            self.w_fast += c.recovery_alpha_fast * (w_avg - self.w_fast);
        }
        let random_share = (1.0 - self.fit()).max(0.0);
        // a global start keeps its whole set until it settles: a place that looks like
        // another keeps its particles until the scans tell the two apart
        let n = if self.most > c.max_particles {
            self.most
        } else {
            self.kld_count()
        };
        let step = 1.0 / n as f64;
        let mut u = self.noise.uniform() * step;
        let (mut i, mut cumulative) = (0, self.particles[0].weight);
        let mut next = std::mem::take(&mut self.scratch.next);
        next.clear();
        for _ in 0..n {
            while u > cumulative && i + 1 < self.particles.len() {
                i += 1;
                cumulative += self.particles[i].weight;
            }
            u += step;
            let pose = if random_share > 0.0 && self.noise.uniform() < random_share {
                random_free_pose(field, &mut self.noise)
            } else {
                self.particles[i].pose
            };
            next.push(Particle { pose, weight: step });
        }
        self.scratch.next = std::mem::replace(&mut self.particles, next);
    }

    /// KLD-sampling's particle count for the current set (Fox 2003): the bins of the pose
    /// histogram its weighted particles occupy give the count that keeps the approximation's
    /// error below `pf_err` with probability `pf_z`, between `min_particles` and the most
    /// allowed now.
    fn kld_count(&self) -> usize {
        let c = &self.config;
        let negligible = 0.1 / self.particles.len() as f64;
        // each particle's bin as one key (21 bits a coordinate)
        let key = |v: f64, cell: f64| ((v / cell).floor() as i64 & 0x1f_ffff) as u64;
        let keys = self
            .particles
            .iter()
            .filter(|p| p.weight > negligible)
            .map(|p| {
                key(p.pose.x, c.kld_cell_m) << 42
                    | key(p.pose.y, c.kld_cell_m) << 21
                    | key(p.pose.yaw, c.kld_cell_rad)
            });
        let k = distinct(keys, self.particles.len());
        let count = if k <= 1 {
            c.min_particles
        } else {
            // eq. of KLD-sampling: n = (k - 1) / 2e * (1 - 2/(9(k-1)) + sqrt(2/(9(k-1))) z)^3
            let k1 = (k - 1) as f64;
            let z = normal_quantile(c.pf_z);
            let a = 2.0 / (9.0 * k1);
            (k1 / (2.0 * c.pf_err) * (1.0 - a + a.sqrt() * z).powi(3)).ceil() as usize
        };
        count.clamp(c.min_particles, self.most)
    }

    /// The weighted mean pose and its covariance.
    pub fn estimate(&self) -> Estimate {
        let (mut x, mut y, mut s, mut c) = (0.0, 0.0, 0.0, 0.0);
        for p in &self.particles {
            x += p.weight * p.pose.x;
            y += p.weight * p.pose.y;
            // in f32, as the motion model's: a mean heading within 1e-7 rad
            let (sin, cos) = (p.pose.yaw as f32).sin_cos();
            s += p.weight * f64::from(sin);
            c += p.weight * f64::from(cos);
        }
        let yaw = s.atan2(c);
        let mut cov = Matrix3::zeros();
        for p in &self.particles {
            let d = nalgebra::Vector3::new(p.pose.x - x, p.pose.y - y, angle_diff(p.pose.yaw, yaw));
            cov += p.weight * d * d.transpose();
        }
        Estimate {
            pose: Pose2D::new(x, y, yaw),
            covariance: cov,
        }
    }
}

/// Particles weighed together.
const LANES: usize = 8;

/// The particles' poses in the likelihood table's lattice frame, as columns of `f32` padded
/// to whole [`LANES`]: the layout in which a beam's end points for all particles compute in
/// vector registers, and only the table look-ups are one at a time.
#[derive(Debug, Clone, Default)]
struct LatticeCloud {
    x: Vec<f32>,
    y: Vec<f32>,
    sin: Vec<f32>,
    cos: Vec<f32>,
}

impl LatticeCloud {
    /// The cloud of `particles`.
    fn fill(&mut self, particles: &[Particle], field: &LikelihoodField) {
        let n = particles.len().div_ceil(LANES) * LANES;
        for column in [&mut self.x, &mut self.y, &mut self.sin, &mut self.cos] {
            column.clear();
        }
        for p in particles {
            let q = field.to_lattice(p.pose);
            let (sin, cos) = (q.yaw as f32).sin_cos();
            self.x.push(q.x as f32);
            self.y.push(q.y as f32);
            self.sin.push(sin);
            self.cos.push(cos);
        }
        // the padding's end points fall on the border; their sums are dropped
        for column in [&mut self.x, &mut self.y, &mut self.sin, &mut self.cos] {
            column.resize(n, -1.0);
        }
    }

    /// Adds to each particle's `log` the log-likelihood of the beam that ends at (bx, by)
    /// lattice steps in the robot's frame: in 256-bit registers where the CPU has AVX2 (the
    /// same operations in the same order, so the same sums to the bit), else in 128-bit ones.
    fn add_beam(&self, field: &LikelihoodField, bx: f32, by: f32, log: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above
            return unsafe { self.add_beam_avx2(field, bx, by, log) };
        }
        self.add_beam_portable(field, bx, by, log)
    }

    /// [`Self::add_beam`] compiled for AVX2 (without FMA, which would round differently).
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn add_beam_avx2(&self, field: &LikelihoodField, bx: f32, by: f32, log: &mut [f32]) {
        self.add_beam_portable(field, bx, by, log)
    }

    #[inline(always)]
    fn add_beam_portable(&self, field: &LikelihoodField, bx: f32, by: f32, log: &mut [f32]) {
        let columns = self.x.chunks_exact(LANES).zip(self.y.chunks_exact(LANES));
        let turns = self
            .sin
            .chunks_exact(LANES)
            .zip(self.cos.chunks_exact(LANES));
        for (((x, y), (sin, cos)), log) in columns.zip(turns).zip(log.chunks_exact_mut(LANES)) {
            let mut index = [0u32; LANES];
            for k in 0..LANES {
                // the beam's end point: its offset in the robot frame, turned by the pose
                let c = x[k] + cos[k] * bx - sin[k] * by;
                let r = y[k] + sin[k] * bx + cos[k] * by;
                index[k] = field.lattice_index(c, r);
            }
            let ends = index.map(|i| field.log_at(i));
            for k in 0..LANES {
                log[k] += ends[k];
            }
        }
    }
}

/// The beams the sensor model weighs: up to `max_beams` evenly spread over the scan, each as
/// (cos, sin) of its angle in the robot frame and its range; readings that are NaN or
/// outside [range_min, range_max) carry no obstacle (REP-117) and are left out.
pub(crate) fn chosen_beams(
    geometry: &ScanGeometry,
    ranges: &[f32],
    max_beams: usize,
) -> Vec<(f64, f64, f64)> {
    let stride = ranges.len().div_ceil(max_beams).max(1);
    (0..ranges.len())
        .step_by(stride)
        .filter_map(|i| {
            let r = f64::from(ranges[i]);
            geometry.is_return(r).then(|| {
                let a = geometry.angle_min + i as f64 * geometry.angle_increment;
                (a.cos(), a.sin(), r)
            })
        })
        .collect()
}

/// How many distinct values `keys` holds (at most `n` of them, none `u64::MAX`): an open
/// addressing set, a few nanoseconds a key where sorting them takes ten times that.
fn distinct(keys: impl Iterator<Item = u64>, n: usize) -> usize {
    const EMPTY: u64 = u64::MAX;
    let bits = (2 * n).max(2).next_power_of_two().trailing_zeros();
    let mask = (1usize << bits) - 1;
    let mut slots = vec![EMPTY; mask + 1];
    let mut count = 0;
    for key in keys {
        // Fibonacci hashing: the top bits of the product spread neighbouring bins apart
        let mut i = (key.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> (64 - bits)) as usize;
        loop {
            if slots[i] == EMPTY {
                slots[i] = key;
                count += 1;
                break;
            }
            if slots[i] == key {
                break;
            }
            i = (i + 1) & mask;
        }
    }
    count
}

/// A pose in a random free cell, with a random heading.
fn random_free_pose(field: &LikelihoodField, noise: &mut Noise) -> Pose2D {
    let free = field.free_cells();
    let info = field.info();
    if free.is_empty() {
        return Pose2D::default();
    }
    let cell = free[((noise.uniform() * free.len() as f64) as usize).min(free.len() - 1)] as usize;
    let (c, r) = (cell % info.width, cell / info.width);
    let (gx, gy) = (
        (c as f64 + noise.uniform()) * info.resolution,
        (r as f64 + noise.uniform()) * info.resolution,
    );
    let (x, y) = info.grid_to_world(gx, gy);
    let yaw = (noise.uniform() * 2.0 - 1.0) * std::f64::consts::PI;
    Pose2D::new(x, y, yaw)
}

/// The upper standard normal quantile of `p` (Acklam's rational approximation, within 1e-9
/// for 0.5 < p < 1).
fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let q = (1.0 - p).min(p);
    let z = if q < 0.02425 {
        let t = (-2.0 * q.ln()).sqrt();
        (((((C[0] * t + C[1]) * t + C[2]) * t + C[3]) * t + C[4]) * t + C[5])
            / ((((D[0] * t + D[1]) * t + D[2]) * t + D[3]) * t + 1.0)
    } else {
        let t = q - 0.5;
        let r = t * t;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * t
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // z is the lower quantile of q; the upper quantile of p is its negative when q = 1 - p
    if p > 0.5 {
        -z
    } else {
        z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distinct_counts_each_value_once() {
        let keys = [5u64, 9, 5, 0, 1 << 62, 9, 5, 3];
        assert_eq!(distinct(keys.iter().copied(), keys.len()), 5);
        assert_eq!(distinct(std::iter::empty(), 0), 0);
        // a full table's worth of collisions still counts right
        assert_eq!(distinct((0..1000u64).map(|k| k << 40), 1000), 1000);
    }

    #[test]
    fn every_build_of_a_beam_s_look_ups_sums_the_same_to_the_bit() {
        let config = LocalizerConfig::default();
        let mut field = LikelihoodField::new(&shared_types::grid::paper(), &config);
        field.prepare(10.0);
        // particles over the whole map and off it (the border), and a NaN pose
        let mut particles = ParticleFilter::anywhere(config, &field)
            .particles()
            .to_vec();
        particles[0].pose = Pose2D::new(-40.0, 80.0, 1.0);
        particles[1].pose = Pose2D::new(f64::NAN, 2.0, 0.0);
        let mut cloud = LatticeCloud::default();
        cloud.fill(&particles, &field);
        let scale = field.lattice_per_m() as f32;
        let (mut dispatched, mut portable) = (vec![0.0; cloud.x.len()], vec![0.0; cloud.x.len()]);
        for beam in 0..60 {
            let angle = beam as f32 * 0.1;
            let (bx, by) = (3.0 * scale * angle.cos(), 3.0 * scale * angle.sin());
            cloud.add_beam(&field, bx, by, &mut dispatched);
            cloud.add_beam_portable(&field, bx, by, &mut portable);
        }
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&dispatched), bits(&portable));
        assert!(portable.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn the_normal_quantile_is_the_tables() {
        assert!((normal_quantile(0.99) - 2.326_347_874).abs() < 1e-6);
        assert!((normal_quantile(0.975) - 1.959_963_985).abs() < 1e-6);
        assert!((normal_quantile(0.999) - 3.090_232_306).abs() < 1e-6);
    }

    #[test]
    fn a_tight_cloud_keeps_the_fewest_particles_and_a_spread_one_the_most() {
        let config = LocalizerConfig::default();
        let tight = ParticleFilter::around(config.clone(), Pose2D::new(5.0, 5.0, 0.0), [0.01; 3]);
        assert_eq!(tight.kld_count(), config.min_particles);
        let field = LikelihoodField::new(&shared_types::grid::paper(), &config);
        let mut spread = ParticleFilter::anywhere(config.clone(), &field);
        assert_eq!(spread.particles().len(), config.global_max_particles);
        assert_eq!(spread.kld_count(), config.global_max_particles);
        spread.settle();
        assert_eq!(spread.kld_count(), config.max_particles);
    }

    #[test]
    fn the_estimate_of_a_cloud_is_its_mean_and_spread() {
        let config = LocalizerConfig {
            max_particles: 20_000,
            ..LocalizerConfig::default()
        };
        let f = ParticleFilter::around(config, Pose2D::new(2.0, -1.0, 3.1), [0.3, 0.1, 0.2]);
        let e = f.estimate();
        assert!((e.pose.x - 2.0).abs() < 0.01 && (e.pose.y + 1.0).abs() < 0.01);
        // around +-pi the circular mean holds
        assert!(angle_diff(e.pose.yaw, 3.1).abs() < 0.01, "{}", e.pose.yaw);
        let sd = |i: usize| e.covariance[(i, i)].sqrt();
        assert!(
            (sd(0) - 0.3).abs() < 0.01 && (sd(1) - 0.1).abs() < 0.005 && (sd(2) - 0.2).abs() < 0.01
        );
    }
}
