//! Nav2's progress checker: the robot must move some distance within some time, or the
//! local planner reports `blocked`.

/// Where and when the robot last made progress.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ProgressChecker {
    /// (x, y, time) of the last progress.
    anchor: Option<(f64, f64, f64)>,
}

impl ProgressChecker {
    /// True when the robot at (x, y) at time `now` \[s\] has not moved `distance` \[m\] from
    /// the anchor for `time` \[s\] (the anchor then moves to here).
    pub(crate) fn stuck(&mut self, x: f64, y: f64, now: f64, distance: f64, time: f64) -> bool {
        match self.anchor {
            None => {
                self.anchor = Some((x, y, now));
                false
            }
            Some((ax, ay, at)) => {
                if (x - ax).hypot(y - ay) >= distance {
                    self.anchor = Some((x, y, now));
                    false
                } else if now - at >= time {
                    self.anchor = Some((x, y, now));
                    true
                } else {
                    false
                }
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
    fn progress_checker_fires_after_the_time_without_the_distance() {
        let mut p = ProgressChecker::default();
        assert!(!p.stuck(0.0, 0.0, 0.0, 0.5, 10.0));
        assert!(!p.stuck(0.1, 0.0, 5.0, 0.5, 10.0));
        assert!(p.stuck(0.2, 0.0, 10.0, 0.5, 10.0));
        assert!(!p.stuck(0.8, 0.0, 12.0, 0.5, 10.0));
    }
}
