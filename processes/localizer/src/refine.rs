//! Scan-to-map refinement of the filter's estimate: from the particles' mean, a correlative
//! hill climb on how well the scan's end points fall on the map's obstacles. The filter's
//! sensor model is deliberately soft (a wide Gaussian, beams counted as partly dependent) so
//! that it survives a wrong start or a kidnapping; the pose it publishes is then sharpened
//! against the same map with a narrow one, as slam_toolbox and Cartographer refine a pose by
//! scan matching. The particles are not moved: the filter stays as robust as it was.

use crate::config::LocalizerConfig;
use crate::field::LikelihoodField;
use crate::filter::chosen_beams;
use shared_types::geometry::{angle_diff, ScanGeometry};
use shared_types::messages::Pose2D;

/// The pose near `start` at which the scan fits the map best, by a hill climb from it;
/// `start` itself when no better one is there (or the scan has no returns). The caller
/// decides whether to take it (the localizer keeps it near the filter's estimate).
pub fn refine(
    field: &LikelihoodField,
    start: Pose2D,
    geometry: &ScanGeometry,
    ranges: &[f32],
    c: &LocalizerConfig,
) -> Pose2D {
    let beams = chosen_beams(geometry, ranges, c.refine_max_beams);
    if beams.is_empty() {
        return start;
    }
    let two_sigma2 = 2.0 * c.refine_sigma_m * c.refine_sigma_m;
    // the fit: each end point's closeness to an obstacle surface, a Gaussian of its distance
    let fit = |p: Pose2D| -> f64 {
        let (sin, cos) = p.yaw.sin_cos();
        beams
            .iter()
            .map(|&(bc, bs, r)| {
                let x = p.x + r * (cos * bc - sin * bs);
                let y = p.y + r * (sin * bc + cos * bs);
                let d = field.obstacle_distance(x, y);
                (-d * d / two_sigma2).exp()
            })
            .sum()
    };
    let (mut best, mut best_fit) = (start, fit(start));
    let (mut step_m, mut step_rad) = (c.refine_step_m, c.refine_step_rad);
    while step_m >= c.refine_min_step_m {
        let around = [
            (step_m, 0.0, 0.0),
            (-step_m, 0.0, 0.0),
            (0.0, step_m, 0.0),
            (0.0, -step_m, 0.0),
            (0.0, 0.0, step_rad),
            (0.0, 0.0, -step_rad),
        ];
        let mut moved = false;
        for (dx, dy, dyaw) in around {
            let p = Pose2D::new(best.x + dx, best.y + dy, angle_diff(best.yaw + dyaw, 0.0));
            let f = fit(p);
            if f > best_fit {
                (best, best_fit, moved) = (p, f, true);
            }
        }
        if !moved {
            step_m /= 2.0;
            step_rad /= 2.0;
        }
    }
    best
}

/// The share of the scan's returns (of `refine_max_beams`, evenly spread) that end within
/// `lost_match_m` of an obstacle of the map from `pose`: near 1 where the robot is where
/// `pose` says (less what the map does not hold: people, boxes), low where it is not. `None`
/// for a scan without returns.
pub fn match_ratio(
    field: &LikelihoodField,
    pose: Pose2D,
    geometry: &ScanGeometry,
    ranges: &[f32],
    c: &LocalizerConfig,
) -> Option<f64> {
    let beams = chosen_beams(geometry, ranges, c.refine_max_beams);
    if beams.is_empty() {
        return None;
    }
    let (sin, cos) = pose.yaw.sin_cos();
    let matched = beams
        .iter()
        .filter(|&&(bc, bs, r)| {
            let x = pose.x + r * (cos * bc - sin * bs);
            let y = pose.y + r * (sin * bc + cos * bs);
            field.obstacle_distance(x, y) <= c.lost_match_m
        })
        .count();
    Some(matched as f64 / beams.len() as f64)
}
