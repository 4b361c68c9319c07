//! Progress along the path: how much of it is left, and a progress checker on that (the
//! robot must come some distance closer to the goal within some time, or the local planner
//! reports `blocked`).
//!
//! Nav2's checker measures how far the robot moved; this one measures how much path it
//! covered, so a robot that slides back and forth along the face of what blocks the path,
//! moving but getting nowhere, counts as stuck.

use super::Point;

/// The length of `path` left from the point nearest `p` on its segments from `from` on: the
/// robot's distance to go along the path (its offset from the path does not count).
pub fn remaining_along(path: &[Point], from: usize, p: Point) -> f64 {
    if path.len() < 2 {
        return path.first().map_or(0.0, |q| (q.0 - p.0).hypot(q.1 - p.1));
    }
    // (squared offset, length left) of the nearest point on each segment
    let mut best = (f64::INFINITY, 0.0);
    let mut left: f64 = path.windows(2).skip(from).map(|s| length(s[0], s[1])).sum();
    for s in path.windows(2).skip(from) {
        let (a, b) = (s[0], s[1]);
        let len = length(a, b);
        let (q, t) = project(a, b, p);
        let offset = (q.0 - p.0).powi(2) + (q.1 - p.1).powi(2);
        if offset < best.0 {
            best = (offset, left - t * len);
        }
        left -= len;
    }
    best.1.max(0.0)
}

/// The point of segment `from` of `path` (from point `from` to the next) nearest `p`; the
/// path's only point when it has one.
pub fn nearest_on_segment(path: &[Point], from: usize, p: Point) -> Point {
    let (Some(&a), Some(&b)) = (path.get(from), path.get(from + 1)) else {
        return path.first().copied().unwrap_or(p);
    };
    project(a, b, p).0
}

/// The point of segment a-b nearest `p`, and how far along the segment it lies (0..1).
fn project(a: Point, b: Point, p: Point) -> (Point, f64) {
    let len = length(a, b);
    let t = if len > 0.0 {
        (((p.0 - a.0) * (b.0 - a.0) + (p.1 - a.1) * (b.1 - a.1)) / (len * len)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)), t)
}

fn length(a: Point, b: Point) -> f64 {
    (b.0 - a.0).hypot(b.1 - a.1)
}

/// The least distance to go and when it was reached.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ProgressChecker {
    /// (distance to go, time) of the last progress.
    anchor: Option<(f64, f64)>,
}

impl ProgressChecker {
    /// True when the robot, `to_go` \[m\] from the goal along the path at time `now` \[s\],
    /// has not come `distance` \[m\] closer than at the anchor for `time` \[s\] (the anchor
    /// then moves to here).
    pub(crate) fn stuck(&mut self, to_go: f64, now: f64, distance: f64, time: f64) -> bool {
        match self.anchor {
            Some((anchor, _)) if to_go <= anchor - distance => {
                self.anchor = Some((to_go, now));
                false
            }
            Some((_, at)) if now - at >= time => {
                self.anchor = Some((to_go, now));
                true
            }
            Some(_) => false,
            None => {
                self.anchor = Some((to_go, now));
                false
            }
        }
    }

    /// Forgets the anchor (a new path).
    pub(crate) fn reset(&mut self) {
        self.anchor = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distance_to_go_is_measured_along_the_path_from_the_nearest_point() {
        let path = [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0)];
        // beside the first segment: its offset does not count
        assert!((remaining_along(&path, 0, (1.0, 0.5)) - 6.0).abs() < 1e-12);
        // beside the second
        assert!((remaining_along(&path, 0, (4.5, 1.0)) - 2.0).abs() < 1e-12);
        // before the start, at the end, past the end
        assert!((remaining_along(&path, 0, (-1.0, 0.0)) - 7.0).abs() < 1e-12);
        assert!(remaining_along(&path, 0, (4.0, 3.0)).abs() < 1e-12);
        assert!(remaining_along(&path, 0, (4.0, 5.0)).abs() < 1e-12);
        // from the second segment on, the first is not considered
        assert!((remaining_along(&path, 1, (1.0, 0.0)) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn progress_checker_fires_after_the_time_without_coming_the_distance_closer() {
        let mut p = ProgressChecker::default();
        assert!(!p.stuck(10.0, 0.0, 0.5, 10.0));
        assert!(!p.stuck(9.9, 5.0, 0.5, 10.0));
        // moving, but no closer: stuck once the time is up
        assert!(!p.stuck(10.2, 8.0, 0.5, 10.0));
        assert!(p.stuck(9.8, 10.0, 0.5, 10.0));
        // 0.5 m closer than at the new anchor: progress
        assert!(!p.stuck(9.3, 12.0, 0.5, 10.0));
        assert!(!p.stuck(9.3, 21.0, 0.5, 10.0));
        assert!(p.stuck(9.3, 22.0, 0.5, 10.0));
    }
}
