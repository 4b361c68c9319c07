//! The robot's body as the clearance queries see it: the discs that cover its footprint
//! ([`Footprint::discs`]). A round robot is one disc at its centre, and every query is the
//! point query it always was.
//!
//! A body clearance is given as the clearance a round robot of the largest disc's radius
//! (`radius`) would have at the centre: the least, over the discs, of the clearance at the
//! disc's centre plus how much smaller than the largest the disc is. So the rules written for
//! a round robot ("keep `radius` plus the margin") hold for the polygon unchanged.

use super::LocalPlanner;
use crate::config::LocalPlannerConfig;
use shared_types::config::ConfigError;
use shared_types::footprint::Footprint;
use shared_types::messages::Pose2D;

/// The discs covering the footprint and the radii the heading-free rules use.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Each disc's centre in base_link and how much smaller than `radius` it is \[m\].
    discs: Vec<(f64, f64, f64)>,
    /// The largest disc's radius \[m\]: the robot radius of the oriented checks.
    pub radius: f64,
    /// The most the body's clearance can be below the clearance at its centre \[m\]: the
    /// largest of a disc's distance from the centre less its offset (a clearance changes by
    /// no more than the distance moved). 0 for a round robot.
    pub spread: f64,
    /// The farthest point of the footprint from its centre \[m\]: the robot radius of the
    /// checks that do not know the heading (a place to stand, a turn in place, a person's
    /// swept region).
    pub circumscribed: f64,
}

impl Body {
    /// The body of `config`'s footprint (its `robot_radius` circle when it has none).
    pub fn of(config: &LocalPlannerConfig) -> Result<Self, ConfigError> {
        let footprint = Footprint::from_spec("footprint", config.robot_radius, &config.footprint)?;
        let discs = footprint.discs(config.footprint_tolerance);
        let radius = discs.iter().map(|d| d.radius).fold(0.0, f64::max);
        Ok(Body {
            discs: discs
                .iter()
                .map(|d| (d.x, d.y, radius - d.radius))
                .collect(),
            radius,
            spread: discs
                .iter()
                .map(|d| d.x.hypot(d.y) - (radius - d.radius))
                .fold(0.0, f64::max),
            circumscribed: footprint.circumscribed_radius().max(radius),
        })
    }

    /// True for one disc at the centre: a round robot.
    pub fn is_round(&self) -> bool {
        matches!(self.discs[..], [(x, y, _)] if x == 0.0 && y == 0.0)
    }

    /// How many discs cover the footprint.
    pub fn disc_count(&self) -> usize {
        self.discs.len()
    }

    /// The discs' centres at a pose given by its position and heading's sine and cosine, each
    /// with its offset (see the module's comment).
    #[inline]
    pub fn centres(
        &self,
        (x, y): (f64, f64),
        (sin, cos): (f64, f64),
    ) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        self.discs.iter().map(move |&(dx, dy, offset)| {
            (x + cos * dx - sin * dy, y + sin * dx + cos * dy, offset)
        })
    }
}

impl LocalPlanner {
    /// The body's clearance at `pose` from everything, moving obstacles moved for `tau` \[s\]
    /// (exact, no memo).
    pub fn body_clearance_at(&self, pose: Pose2D, tau: f64) -> f64 {
        self.body
            .centres((pose.x, pose.y), pose.yaw.sin_cos())
            .map(|(x, y, offset)| self.clearance_at(x, y, tau) + offset)
            .fold(f64::INFINITY, f64::min)
    }

    /// The body's clearance at `pose` from the static map and the mapped scan points.
    pub(super) fn body_static_clearance(&self, pose: Pose2D) -> f64 {
        self.body
            .centres((pose.x, pose.y), pose.yaw.sin_cos())
            .map(|(x, y, offset)| self.static_clearance(x, y) + offset)
            .fold(f64::INFINITY, f64::min)
    }

    /// True when the body at `pose` is nearer than `room` to the static map and the mapped
    /// scan points: [`Self::body_static_clearance`] `< room`, the discs looked at only where
    /// the centre's clearance leaves less than the body's spread to spare.
    pub(super) fn body_static_within(&self, pose: Pose2D, room: f64) -> bool {
        let centre = self.static_clearance(pose.x, pose.y);
        if self.body.is_round() {
            return centre < room;
        }
        centre - self.body.spread < room && self.body_static_clearance(pose) < room
    }

    /// The body's clearance at (x, y) heading (sin, cos) for rollouts, `tau` \[s\] ahead
    /// ([`Self::disc_clearance_in`] at each disc, the memo borrowed once; without the memo,
    /// exact): only a value below `below` matters.
    #[inline]
    pub(super) fn body_rollout_clearance(
        &self,
        at: (f64, f64),
        heading: (f64, f64),
        tau: f64,
        below: f64,
    ) -> f64 {
        let mut least = below;
        if self.config.clearance_memo_cell <= 0.0 {
            for (x, y, offset) in self.body.centres(at, heading) {
                let static_ = self.static_clearance(x, y).min(least - offset);
                least = least.min(self.moving_clearance(x, y, tau, static_) + offset);
            }
            return least;
        }
        let mut memo = self.memo.borrow_mut();
        for (disc, (x, y, offset)) in self.body.centres(at, heading).enumerate() {
            let d = self.disc_clearance_in(&mut memo, disc, x, y, tau, least - offset);
            least = least.min(d + offset);
        }
        least
    }

    /// True when the robot may turn in place at `pose`: the disc its footprint sweeps is
    /// clear of the map and what the laser sees.
    pub fn turn_is_free(&self, pose: Pose2D) -> bool {
        self.body.is_round() || self.clearance(pose.x, pose.y) > self.body.circumscribed
    }
}

/// The defaults with a Jackal-sized rectangle, 0.42 x 0.33 m about its centre, for tests.
#[cfg(test)]
pub(crate) fn rectangle() -> LocalPlannerConfig {
    LocalPlannerConfig {
        footprint: vec![
            [0.21, 0.165],
            [-0.21, 0.165],
            [-0.21, -0.165],
            [0.21, -0.165],
        ],
        ..LocalPlannerConfig::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_round_robot_is_one_disc_of_its_radius() {
        let body = Body::of(&LocalPlannerConfig::default()).unwrap();
        assert!(body.is_round());
        assert_eq!((body.radius, body.circumscribed), (0.2, 0.2));
    }

    #[test]
    fn a_rectangle_is_covered_by_discs_that_turn_with_it() {
        let body = Body::of(&rectangle()).unwrap();
        assert!(!body.is_round() && body.disc_count() > 1);
        assert!(
            body.radius > 0.165
                && body.radius <= 0.165 + LocalPlannerConfig::default().footprint_tolerance,
            "{}",
            body.radius
        );
        let turned: Vec<_> = body
            .centres((1.0, 2.0), (1.0, 0.0)) // heading +y
            .collect();
        // the discs lie along the heading, within the half length
        assert!(turned
            .iter()
            .all(|&(x, y, _)| (x - 1.0).abs() < 1e-12 && (y - 2.0).abs() <= 0.21));
    }

    #[test]
    fn a_bad_footprint_is_refused_naming_it() {
        let c = LocalPlannerConfig {
            footprint: vec![[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]],
            ..LocalPlannerConfig::default()
        };
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains("footprint") && err.contains("origin"), "{err}");
    }
}
