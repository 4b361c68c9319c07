//! Scoring the admissible rollouts of a cycle: the heading term, the adaptive weights
//! (Sec. III.A) and the normalised evaluation (eq. 5, and eq. 6 with the smoothing term).

use crate::config::LocalPlannerConfig;
use shared_types::geometry::angle_diff;
use shared_types::messages::Pose2D;
use std::f64::consts::PI;

/// The weights of eq. 5 (and eq. 6's head_smooth) one cycle scores with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// alpha: heading toward the sub-target.
    pub alpha: f64,
    /// beta: clearance.
    pub beta: f64,
    /// gamma: speed.
    pub gamma: f64,
    /// head_smooth toward the smooth point (eq. 6); 0 without one.
    pub smooth: f64,
}

impl Weights {
    /// Table IV's fixed weights, without the smoothing term.
    pub fn fixed(c: &LocalPlannerConfig) -> Self {
        Weights {
            alpha: c.alpha,
            beta: c.beta,
            gamma: c.gamma,
            smooth: 0.0,
        }
    }

    /// Sec. III.A, as `docs/paper-notes.md` resolves it: far from obstacles (dist_min >
    /// dist_safe) alpha and gamma grow and beta shrinks; close, beta grows and gamma (and
    /// alpha) shrink. The change is `gain * tanh(dist_min / dist_safe - 1)`, continuous
    /// through dist_min = dist_safe. No smoothing term.
    pub fn adaptive(c: &LocalPlannerConfig, dist_min: f64) -> Self {
        let s = c.adaptive_gain * (dist_min / c.dist_safe - 1.0).tanh();
        Weights {
            alpha: c.alpha * (1.0 + s),
            beta: c.beta * (1.0 - s),
            gamma: c.gamma * (1.0 + s),
            smooth: 0.0,
        }
    }
}

/// The heading term: pi minus the angle between the heading at `end` and the direction from
/// `end` to `target` (eq. 5's head, and eq. 6's head_smooth toward the smooth point).
#[inline]
pub fn heading_score(end: Pose2D, target: (f64, f64)) -> f64 {
    let bearing = (target.1 - end.y).atan2(target.0 - end.x);
    PI - angle_diff(bearing, end.yaw).abs()
}

/// One admissible rollout of a cycle: its velocity and its raw terms.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Sample {
    pub(crate) v: f64,
    pub(crate) w: f64,
    /// Heading toward the sub-target at the rollout's end \[rad\].
    pub(crate) head: f64,
    /// Clearance along the rollout (and beyond it, against moving obstacles), capped \[m\].
    pub(crate) dist: f64,
    /// Heading toward the smooth point \[rad\].
    pub(crate) smooth: f64,
    /// The gap between the robot standing where the rollout ends and the moving obstacles'
    /// swept regions over the obstacle horizon \[m\] (+inf: nothing moves); below the safety
    /// margin, it stands in their way.
    pub(crate) way_gap: f64,
}

/// eq. 5 / 6: each sample's weighted sum of its terms, each normalised by its sum over all
/// `samples` (Fox, Burgard, Thrun 1997), in the order of `samples`.
pub(crate) fn sample_scores<'a>(
    samples: &'a [Sample],
    w: &'a Weights,
) -> impl Iterator<Item = f64> + 'a {
    let (mut sh, mut sd, mut sv, mut ss) = (0.0, 0.0, 0.0, 0.0);
    for s in samples {
        sh += s.head;
        sd += s.dist;
        sv += s.v.abs();
        ss += s.smooth;
    }
    let norm = |x: f64, sum: f64| if sum > 0.0 { x / sum } else { 0.0 };
    samples.iter().map(move |s| {
        w.alpha * norm(s.head, sh)
            + w.beta * norm(s.dist, sd)
            + w.gamma * norm(s.v.abs(), sv)
            + w.smooth * norm(s.smooth, ss)
    })
}

/// The sample with the best score ([`sample_scores`]); `None` when there are none.
pub(crate) fn best_sample(samples: &[Sample], w: &Weights) -> Option<Sample> {
    let mut best = (f64::NEG_INFINITY, None);
    for (s, g) in samples.iter().zip(sample_scores(samples, w)) {
        if g > best.0 {
            best = (g, Some(*s));
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adaptive_rule_direction_and_continuity() {
        let c = LocalPlannerConfig::default();
        let far = Weights::adaptive(&c, 3.0 * c.dist_safe);
        assert!(far.alpha > c.alpha && far.gamma > c.gamma && far.beta < c.beta);
        let near = Weights::adaptive(&c, 0.2 * c.dist_safe);
        assert!(near.beta > c.beta && near.gamma < c.gamma && near.alpha < c.alpha);
        assert_eq!(Weights::adaptive(&c, c.dist_safe), Weights::fixed(&c));
        let e = 1e-6;
        let below = Weights::adaptive(&c, c.dist_safe - e);
        let above = Weights::adaptive(&c, c.dist_safe + e);
        assert!((below.alpha - above.alpha).abs() < 1e-5 && (below.beta - above.beta).abs() < 1e-5);
    }

    #[test]
    fn heading_score_is_pi_minus_the_error() {
        let origin = Pose2D::default();
        assert!((heading_score(origin, (1.0, 0.0)) - PI).abs() < 1e-12);
        assert!(heading_score(origin, (-1.0, 0.0)).abs() < 1e-12);
        assert!((heading_score(origin, (0.0, 1.0)) - PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn each_term_counts_relative_to_its_sum_over_the_samples() {
        let sample = |v, head, dist| Sample {
            v,
            w: 0.0,
            head,
            dist,
            smooth: 0.0,
            way_gap: f64::INFINITY,
        };
        // clearances of 0.01 vs 0.02 m weigh as much as 1 vs 2 m: only ratios count
        let samples = [sample(0.5, 1.0, 0.01), sample(0.5, 1.0, 0.02)];
        let w = Weights {
            alpha: 0.4,
            beta: 0.1,
            gamma: 0.5,
            smooth: 0.0,
        };
        assert_eq!(best_sample(&samples, &w).unwrap().dist, 0.02);
        // speed outweighs heading at gamma 0.5 against alpha 0.4 when both differ alike
        let samples = [sample(0.2, 2.0, 1.0), sample(0.4, 1.0, 1.0)];
        assert_eq!(best_sample(&samples, &w).unwrap().v, 0.4);
        assert!(best_sample(&[], &w).is_none());
    }
}
