//! What the scan sees that the map does not explain, cut into objects and tracked from scan to
//! scan, each with its own velocity: two people walking different ways, or a parked cart beside
//! a moving one, are not averaged into one motion.
//!
//! Segmentation: the points sorted by bearing from the robot (beam order) split wherever two
//! neighbours lie more than [`CLUSTER_GAP`] apart. Association: each object goes to the track
//! whose predicted centroid is nearest, within what [`MAX_OBSTACLE_SPEED`] allows since the
//! last scan; its velocity is an exponentially weighted mean of the centroid's motion.

/// A point in the map frame \[m\].
pub type Point = (f64, f64);

/// Scan points farther apart than this belong to different objects \[m\].
pub const CLUSTER_GAP: f64 = 0.3;
/// Faster apparent motion is a jump (another object, or one coming into view), not a
/// velocity [m/s].
pub const MAX_OBSTACLE_SPEED: f64 = 2.0;
/// Weight of a new velocity sample in a track's estimate.
const VELOCITY_GAIN: f64 = 0.3;
/// Objects slower than this are taken as standing still [m/s].
pub const MOVING_SPEED: f64 = 0.05;

/// One object: its points in the latest scan and its estimated motion.
#[derive(Debug, Clone, Default)]
pub struct Track {
    /// Mean of its points \[m\].
    pub centroid: Point,
    /// Estimated velocity [m/s] (zero until it was seen twice).
    pub velocity: (f64, f64),
    /// Distance from the centroid to its farthest point \[m\].
    pub radius: f64,
    /// Its points in the latest scan (map frame).
    pub points: Vec<Point>,
    /// When it was seen last \[s\].
    stamp: f64,
    /// When it was seen first \[s\].
    since: f64,
}

impl Track {
    /// True when it moves faster than [`MOVING_SPEED`].
    pub fn moves(&self) -> bool {
        self.velocity.0.hypot(self.velocity.1) > MOVING_SPEED
    }

    /// How long it has been tracked \[s\]: 0 in the scan it first appeared in.
    pub fn tracked_s(&self) -> f64 {
        self.stamp - self.since
    }
}

/// How far ahead a moving track's swept region reaches, and how it widens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sweep {
    /// Over this long \[s\].
    pub horizon: f64,
    /// Widened by this share of the track's speed for every second ahead.
    pub uncertainty: f64,
    /// Tracks slower than this sweep nothing \[m/s\].
    pub min_speed: f64,
}

/// The tracks of the latest scan, with buffers reused from scan to scan.
#[derive(Debug, Clone, Default)]
pub struct Tracker {
    tracks: Vec<Track>,
    previous: Vec<Track>,
    /// Tracks of older scans, kept for their point buffers: no allocation once warm.
    spare: Vec<Track>,
    order: Vec<(f64, Point)>,
}

impl Tracker {
    /// The tracks of the latest scan.
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// True when any track moves.
    pub fn any_moving(&self) -> bool {
        self.tracks.iter().any(Track::moves)
    }

    /// Replaces the tracks with the objects among `points` (seen from `robot` at `stamp_s`),
    /// each carrying on the velocity of the previous track it continues.
    pub fn update(&mut self, robot: Point, points: &[Point], stamp_s: f64) {
        // last scan's tracks become the previous ones; the ones before go to the spares
        std::mem::swap(&mut self.tracks, &mut self.previous);
        self.spare.append(&mut self.tracks);
        // beam order
        self.order.clear();
        self.order.extend(
            points
                .iter()
                .map(|&p| ((p.1 - robot.1).atan2(p.0 - robot.0), p)),
        );
        self.order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut current: Option<Track> = None;
        let mut last: Option<Point> = None;
        for &(_, p) in &self.order {
            let split = last.is_none_or(|q| (p.0 - q.0).hypot(p.1 - q.1) > CLUSTER_GAP);
            if split {
                if let Some(t) = current.take() {
                    self.tracks.push(t);
                }
                let mut t = self.spare.pop().unwrap_or_default();
                t.points.clear();
                current = Some(t);
            }
            current.as_mut().expect("a track is open").points.push(p);
            last = Some(p);
        }
        if let Some(t) = current.take() {
            self.tracks.push(t);
        }
        // the first and last objects meet across the bearing's wrap-around
        if self.tracks.len() > 1 {
            let (first, last) = (
                self.tracks[0].points[0],
                *self.tracks.last().unwrap().points.last().unwrap(),
            );
            if (first.0 - last.0).hypot(first.1 - last.1) <= CLUSTER_GAP {
                let tail = self.tracks.pop().unwrap();
                self.tracks[0].points.extend_from_slice(&tail.points);
                self.spare.push(tail);
            }
        }
        for t in &mut self.tracks {
            let n = t.points.len() as f64;
            t.centroid = (
                t.points.iter().map(|p| p.0).sum::<f64>() / n,
                t.points.iter().map(|p| p.1).sum::<f64>() / n,
            );
            let c = t.centroid;
            t.radius = t
                .points
                .iter()
                .map(|p| (p.0 - c.0).hypot(p.1 - c.1))
                .fold(0.0, f64::max);
            t.stamp = stamp_s;
            t.since = stamp_s;
            t.velocity = (0.0, 0.0);
            // continue the nearest previous track that could have come here
            let mut best: Option<(f64, &Track)> = None;
            for prev in &self.previous {
                let dt = stamp_s - prev.stamp;
                if dt <= 0.0 {
                    continue;
                }
                let predicted = (
                    prev.centroid.0 + prev.velocity.0 * dt,
                    prev.centroid.1 + prev.velocity.1 * dt,
                );
                let d = (c.0 - predicted.0).hypot(c.1 - predicted.1);
                if d <= MAX_OBSTACLE_SPEED * dt + CLUSTER_GAP && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, prev));
                }
            }
            if let Some((_, prev)) = best {
                t.since = prev.since;
                let dt = stamp_s - prev.stamp;
                let v = ((c.0 - prev.centroid.0) / dt, (c.1 - prev.centroid.1) / dt);
                if v.0.hypot(v.1) <= MAX_OBSTACLE_SPEED {
                    t.velocity = (
                        prev.velocity.0 + VELOCITY_GAIN * (v.0 - prev.velocity.0),
                        prev.velocity.1 + VELOCITY_GAIN * (v.1 - prev.velocity.1),
                    );
                }
            }
        }
    }

    /// The distance from (x, y) to the nearest tracked point, each track moved by its velocity
    /// for `tau` \[s\]; `cap` when none is nearer.
    pub fn clearance(&self, x: f64, y: f64, tau: f64, cap: f64) -> f64 {
        let mut best = cap;
        for t in &self.tracks {
            let (dx, dy) = (t.velocity.0 * tau, t.velocity.1 * tau);
            let (qx, qy) = (x - dx, y - dy);
            // the whole object is farther than the best so far (compared squared: no root)
            let (cx, cy) = (qx - t.centroid.0, qy - t.centroid.1);
            let reach = best + t.radius;
            if cx * cx + cy * cy >= reach * reach {
                continue;
            }
            let mut best2 = best * best;
            for &(px, py) in &t.points {
                best2 = best2.min((px - qx) * (px - qx) + (py - qy) * (py - qy));
            }
            best = best2.sqrt();
        }
        best
    }

    /// The tracks that sweep a region: moving at least at `sweep.min_speed`.
    fn sweeping(&self, sweep: &Sweep) -> impl Iterator<Item = &Track> + '_ {
        let min_speed = sweep.min_speed.max(MOVING_SPEED);
        self.tracks
            .iter()
            .filter(move |t| t.velocity.0.hypot(t.velocity.1) >= min_speed)
    }

    /// The least gap between a robot of `radius` standing at `p` from time `t0` to `t0 +
    /// sweep.horizon` \[s\] and the sweeping tracks, each a disc about its centroid moving at
    /// its estimated velocity and widened by `sweep.uncertainty` times its speed for every
    /// second ahead (what its swept region leaves of the robot's place); `cap` when nothing
    /// sweeps or nothing comes nearer. Negative: the robot standing there is hit.
    pub fn standing_gap(&self, p: Point, radius: f64, t0: f64, sweep: &Sweep, cap: f64) -> f64 {
        self.sweeping(sweep)
            .map(|t| swept_gap(t, p, t0, sweep) - radius)
            .fold(cap, f64::min)
    }

    /// As [`Tracker::standing_gap`] from now, over the tracks that move toward `p` only
    /// (+inf when none does).
    pub fn approaching_gap(&self, p: Point, radius: f64, sweep: &Sweep) -> f64 {
        self.sweeping(sweep)
            .filter(|t| {
                let (dx, dy) = (p.0 - t.centroid.0, p.1 - t.centroid.1);
                dx * t.velocity.0 + dy * t.velocity.1 > 0.0
            })
            .map(|t| swept_gap(t, p, 0.0, sweep) - radius)
            .fold(f64::INFINITY, f64::min)
    }

    /// The sweeping track whose swept region (as [`Tracker::standing_gap`]) comes nearest to
    /// a robot of `radius` standing at `p` from now, and that gap; `None` when nothing sweeps.
    pub fn nearest_sweep(&self, p: Point, radius: f64, sweep: &Sweep) -> Option<(&Track, f64)> {
        self.sweeping(sweep)
            .map(|t| (t, swept_gap(t, p, 0.0, sweep) - radius))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The distance from (x, y) to the nearest point of a track that has stood still for
    /// `settled_s` \[s\] (slower than `sweep.min_speed`: parked); `cap` when none is nearer.
    pub fn still_clearance(&self, x: f64, y: f64, sweep: &Sweep, settled_s: f64, cap: f64) -> f64 {
        let min_speed = sweep.min_speed.max(MOVING_SPEED);
        self.tracks
            .iter()
            .filter(|t| t.velocity.0.hypot(t.velocity.1) < min_speed && t.tracked_s() >= settled_s)
            .flat_map(|t| t.points.iter())
            .map(|&(px, py)| (px - x).hypot(py - y))
            .fold(cap, f64::min)
    }

    /// The closest the robot comes to a moving track after a rollout that ends at `end` (x, y,
    /// heading) at time `t_end` with speed `v`, when both go on straight for `horizon` \[s\];
    /// `cap` when nothing moves or nothing comes nearer.
    pub fn closest_approach(
        &self,
        end: (f64, f64, f64),
        v: f64,
        t_end: f64,
        horizon: f64,
        cap: f64,
    ) -> f64 {
        let mut best2 = cap * cap;
        for t in self.tracks.iter().filter(|t| t.moves()) {
            let (ox, oy) = t.velocity;
            // the track's points relative to the robot, and their relative velocity
            let (qx, qy) = (ox - v * end.2.cos(), oy - v * end.2.sin());
            let q2 = qx * qx + qy * qy;
            for &(px, py) in &t.points {
                let (dx, dy) = (px + ox * t_end - end.0, py + oy * t_end - end.1);
                let s = if q2 > 0.0 {
                    (-(dx * qx + dy * qy) / q2).clamp(0.0, horizon)
                } else {
                    0.0
                };
                let (mx, my) = (dx + qx * s, dy + qy * s);
                best2 = best2.min(mx * mx + my * my);
            }
        }
        best2.sqrt()
    }
}

/// The least distance from `p` to the surface of track `t`'s disc (about its centroid, its
/// radius widened by `sweep.uncertainty` times its speed per second) while it moves at its
/// velocity from time `t0` to `t0 + sweep.horizon` \[m\].
///
/// With the track's motion along unit vector u at speed s, and `p` at `a` along u and `b`
/// across it from the centroid, the distance at time t is sqrt((a - s t)^2 + b^2) - r - k s t
/// (k = `uncertainty`): convex in t, least where (a - s t) = -k b / sqrt(1 - k^2) (just past
/// the closest approach, as the widening grows), clamped to the interval; for k >= 1 the
/// widening outruns the motion and the least is at the interval's end.
fn swept_gap(t: &Track, p: Point, t0: f64, sweep: &Sweep) -> f64 {
    let (horizon, uncertainty) = (sweep.horizon, sweep.uncertainty);
    let (vx, vy) = t.velocity;
    let s = vx.hypot(vy);
    let (dx, dy) = (p.0 - t.centroid.0, p.1 - t.centroid.1);
    let at = |time: f64| (dx - vx * time).hypot(dy - vy * time) - t.radius - uncertainty * s * time;
    if s <= 0.0 {
        return at(t0);
    }
    let (ux, uy) = (vx / s, vy / s);
    let (a, b) = (dx * ux + dy * uy, (dx * uy - dy * ux).abs());
    let k = uncertainty.max(0.0);
    let time = if k >= 1.0 {
        t0 + horizon
    } else {
        ((a + k * b / (1.0 - k * k).sqrt()) / s).clamp(t0, t0 + horizon)
    };
    at(time)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on a circle's near half, as a scan from `robot` sees it.
    fn disc(centre: Point, radius: f64, robot: Point) -> Vec<Point> {
        let facing = (robot.1 - centre.1).atan2(robot.0 - centre.0);
        (0..15)
            .map(|i| {
                let a = facing + (i as f64 - 7.0) * 0.2;
                (centre.0 + radius * a.cos(), centre.1 + radius * a.sin())
            })
            .collect()
    }

    #[test]
    fn two_objects_moving_apart_get_their_own_velocities() {
        let mut tr = Tracker::default();
        let robot = (0.0, 0.0);
        for k in 0..12 {
            let t = k as f64 * 0.1;
            let mut pts = disc((4.0, 1.5 + 0.5 * t), 0.3, robot);
            pts.extend(disc((4.0 - 0.4 * t, -1.5), 0.3, robot));
            pts.extend(disc((-3.0, 0.0), 0.5, robot)); // a parked cart
            tr.update(robot, &pts, t);
        }
        assert_eq!(tr.tracks().len(), 3, "{:?}", tr.tracks());
        let v_of = |y_sign: f64| {
            tr.tracks()
                .iter()
                .find(|t| t.centroid.0 > 0.0 && t.centroid.1 * y_sign > 0.5)
                .unwrap()
                .velocity
        };
        let (up, left) = (v_of(1.0), v_of(-1.0));
        assert!((up.0).abs() < 0.05 && (up.1 - 0.5).abs() < 0.1, "{up:?}");
        assert!(
            (left.0 + 0.4).abs() < 0.1 && left.1.abs() < 0.05,
            "{left:?}"
        );
        let cart = tr.tracks().iter().find(|t| t.centroid.0 < 0.0).unwrap();
        assert!(!cart.moves(), "{:?}", cart.velocity);
        // each has been followed since the first scan
        assert!(tr
            .tracks()
            .iter()
            .all(|t| (t.tracked_s() - 1.1).abs() < 1e-9));
        // a rollout's clearance sees each object moved by its own velocity: where the upward
        // one's top point will be in 1 s, it is there then, and about half a metre away now
        let upward = tr.tracks().iter().find(|t| t.centroid.1 > 0.5).unwrap();
        let p = *upward
            .points
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        let (x, y) = (p.0 + upward.velocity.0, p.1 + upward.velocity.1);
        assert!(tr.clearance(x, y, 1.0, 5.0) < 1e-9);
        let now = tr.clearance(x, y, 0.0, 5.0);
        assert!(now > 0.4, "{now}");
    }

    /// Four seconds ahead, widened by `uncertainty`, for anything faster than 0.15 m/s.
    fn sweep(uncertainty: f64) -> Sweep {
        Sweep {
            horizon: 4.0,
            uncertainty,
            min_speed: 0.15,
        }
    }

    /// A walker of radius 0.3 seen from the origin, coming down the x axis at 0.5 m/s from
    /// x = 4 m: its track after a second of scans.
    fn walker_coming() -> Tracker {
        let mut tr = Tracker::default();
        for k in 0..11 {
            let t = k as f64 * 0.1;
            tr.update((0.0, 0.0), &disc((4.0 - 0.5 * t, 0.0), 0.3, (0.0, 0.0)), t);
        }
        tr
    }

    #[test]
    fn standing_in_a_walker_s_way_is_hit_and_beside_it_is_not() {
        let tr = walker_coming();
        // on its line, 2 m ahead of it: reached within 4 s
        assert!(tr.standing_gap((1.5, 0.0), 0.2, 0.0, &sweep(0.2), 5.0) < 0.0);
        // beside its line: it passes 1 m off, less the widening of its uncertain heading
        let beside = tr.standing_gap((1.5, 1.0), 0.2, 0.0, &sweep(0.2), 5.0);
        assert!(beside > 0.05 && beside < 0.5, "{beside}");
        // far ahead on its line, out of the horizon's reach
        assert!(tr.standing_gap((-6.0, 0.0), 0.2, 0.0, &sweep(0.2), 5.0) > 1.0);
        // behind it: it moves away
        let behind = tr.standing_gap((4.5, 0.0), 0.2, 0.0, &sweep(0.0), 5.0);
        assert!(behind > 0.5, "{behind}");
        let (track, gap) = tr.nearest_sweep((1.5, 0.0), 0.2, &sweep(0.2)).unwrap();
        assert!(track.moves() && gap < 0.0);
    }

    #[test]
    fn the_swept_gap_is_the_least_over_the_interval() {
        let tr = walker_coming();
        let t = &tr.tracks()[0];
        for (p, t0, k) in [
            ((1.5, 0.7), 0.0, 0.2),
            ((0.0, -1.2), 1.0, 0.5),
            ((3.0, 0.3), 0.5, 0.0),
        ] {
            let sampled = (0..=4000)
                .map(|i| t0 + 4.0 * i as f64 / 4000.0)
                .map(|time| {
                    let c = (
                        t.centroid.0 + t.velocity.0 * time,
                        t.centroid.1 + t.velocity.1 * time,
                    );
                    let s = t.velocity.0.hypot(t.velocity.1);
                    (p.0 - c.0).hypot(p.1 - c.1) - t.radius - k * s * time
                })
                .fold(f64::INFINITY, f64::min);
            let exact = swept_gap(t, p, t0, &sweep(k));
            assert!(
                (exact - sampled).abs() < 1e-3,
                "{p:?}: {exact} vs {sampled}"
            );
        }
    }

    #[test]
    fn a_jump_is_not_a_velocity() {
        let mut tr = Tracker::default();
        tr.update((0.0, 0.0), &disc((3.0, 0.0), 0.3, (0.0, 0.0)), 0.0);
        tr.update((0.0, 0.0), &disc((3.0, 2.0), 0.3, (0.0, 0.0)), 0.1);
        assert!(!tr.any_moving(), "{:?}", tr.tracks());
    }
}
