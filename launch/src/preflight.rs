//! The checks a scenario passes before anything starts, on the map the launcher loads anyway:
//! start and goal on the map and where the robot fits (clear of obstacles by the global
//! planner's lethal radius), and the goal reachable from the start with the configured planner. A scenario that fails is refused
//! with the point, the reason and the nearest free cell, instead of four processes started to
//! find out.

use global_planner::{PlanError, Planner, Point};
use std::fmt;

/// A point of the scenario, as the user wrote it.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioPoint {
    /// How the user wrote it: `--goal 0,0`, or `scenario.goal (0, 0) in paper.toml`.
    pub label: String,
    /// Where it is in the map frame \[m\].
    pub at: Point,
}

/// Why a scenario is refused.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// The point lies outside the map.
    OutsideMap,
    /// The point lies in an obstacle cell.
    InObstacle,
    /// The point lies within the global planner's lethal radius of an obstacle: the robot
    /// does not fit there.
    DoesNotFit {
        /// The lethal radius \[m\].
        radius_m: f64,
    },
    /// The goal cannot be reached from the start.
    Unreachable {
        /// The start it was searched from.
        from: Point,
        /// The planner's words.
        why: Box<PlanError>,
    },
}

/// A refused scenario: the point, the problem, and the nearest cell that would do.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal {
    /// The point refused.
    pub point: ScenarioPoint,
    /// Why.
    pub problem: Problem,
    /// The centre of the traversable cell nearest to the point (none when the map has none).
    pub nearest_free: Option<Point>,
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.point.label)?;
        match &self.problem {
            Problem::OutsideMap => write!(f, "outside the map")?,
            Problem::InObstacle => write!(f, "in an obstacle")?,
            Problem::DoesNotFit { radius_m } => write!(
                f,
                "within {radius_m:.2} m of an obstacle (the robot does not fit: the global planner's lethal radius)"
            )?,
            Problem::Unreachable { from, why } => {
                return write!(
                    f,
                    "not reachable from the start ({:.2}, {:.2}): {why}",
                    from.x, from.y
                )
            }
        }
        match self.nearest_free {
            Some(p) => write!(f, "; nearest free cell ({:.2}, {:.2})", p.x, p.y),
            None => write!(f, "; the map has no free cell"),
        }
    }
}

impl std::error::Error for Refusal {}

/// Checks `start` (when the base is simulated: a real base is where it is) and `goal` on the
/// map of `planner`, then plans from one to the other.
pub fn check(
    planner: &mut Planner,
    start: Option<&ScenarioPoint>,
    goal: &ScenarioPoint,
) -> Result<(), Refusal> {
    for point in start.into_iter().chain([goal]) {
        if let Some(problem) = placement(planner, point.at) {
            return Err(refusal(planner, point, problem));
        }
    }
    let Some(start) = start else {
        return Ok(());
    };
    match planner.plan(start.at, goal.at) {
        Ok(_) => Ok(()),
        Err(why) => Err(Refusal {
            point: goal.clone(),
            problem: Problem::Unreachable {
                from: start.at,
                why: Box::new(why),
            },
            nearest_free: None,
        }),
    }
}

/// What is wrong with a robot at `p`, if anything.
fn placement(planner: &Planner, p: Point) -> Option<Problem> {
    let costmap = planner.costmap();
    let Some((col, row)) = costmap.info.world_to_cell(p.x, p.y) else {
        return Some(Problem::OutsideMap);
    };
    if costmap.is_obstacle(col, row) {
        Some(Problem::InObstacle)
    } else if !planner.is_free(p.x, p.y) {
        Some(Problem::DoesNotFit {
            radius_m: planner.config().lethal_radius_m,
        })
    } else {
        None
    }
}

fn refusal(planner: &Planner, point: &ScenarioPoint, problem: Problem) -> Refusal {
    let info = planner.costmap().info;
    // as far as the farthest corner of the map: the whole map
    let (w, h) = (
        info.width as f64 * info.resolution,
        info.height as f64 * info.resolution,
    );
    let reach = point.at.distance(&Point::new(info.origin.x, info.origin.y)) + w.hypot(h);
    Refusal {
        point: point.clone(),
        nearest_free: planner.nearest_free(point.at, reach),
        problem,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use global_planner::GlobalPlannerConfig;

    fn paper_planner() -> Planner {
        let config = GlobalPlannerConfig {
            lethal_radius_m: 0.35,
            ..GlobalPlannerConfig::default()
        };
        Planner::new(&map_server::load("paper").unwrap(), config).unwrap()
    }

    fn point(label: &str, x: f64, y: f64) -> ScenarioPoint {
        ScenarioPoint {
            label: label.into(),
            at: Point::new(x, y),
        }
    }

    #[test]
    fn the_paper_scenario_passes() {
        let mut p = paper_planner();
        let start = point("start", 3.0, 3.0);
        assert_eq!(
            check(&mut p, Some(&start), &point("goal", 28.0, 20.0)),
            Ok(())
        );
    }

    #[test]
    fn a_goal_off_the_map_or_in_a_wall_is_refused_with_the_nearest_free_cell() {
        let mut p = paper_planner();
        let start = point("start", 3.0, 3.0);
        let e = check(&mut p, Some(&start), &point("--goal 100,100", 100.0, 100.0)).unwrap_err();
        assert_eq!(e.problem, Problem::OutsideMap);
        let near = e.nearest_free.expect("a free cell");
        assert!(p.is_free(near.x, near.y));
        assert_eq!(
            e.to_string(),
            format!(
                "--goal 100,100: outside the map; nearest free cell ({:.2}, {:.2})",
                near.x, near.y
            )
        );
        // the outer wall's corner cell, and the free cell nearest it is just inside
        let e = check(&mut p, Some(&start), &point("--goal 0,0", 0.0, 0.0)).unwrap_err();
        assert_eq!(e.problem, Problem::InObstacle);
        let near = e.nearest_free.unwrap();
        assert!(near.distance(&Point::new(0.0, 0.0)) < 2.5, "{near:?}");
        assert!(e
            .to_string()
            .starts_with("--goal 0,0: in an obstacle; nearest free cell ("));
    }

    #[test]
    fn a_start_in_a_wall_is_refused_before_the_goal_is_looked_at() {
        let mut p = paper_planner();
        let e = check(
            &mut p,
            Some(&point("--start 0,0,0", 0.0, 0.0)),
            &point("goal", 100.0, 100.0),
        )
        .unwrap_err();
        assert_eq!(e.point.label, "--start 0,0,0");
        assert_eq!(e.problem, Problem::InObstacle);
    }

    #[test]
    fn a_free_goal_in_an_enclosed_room_is_refused_as_unreachable() {
        // 6 m x 6 m of 0.1 m cells, a room walled all round in the middle
        let (w, h) = (60, 60);
        let mut cells = vec![shared_types::grid::FREE; w * h];
        for i in 20..=40 {
            for (c, r) in [(i, 20), (i, 40), (20, i), (40, i)] {
                cells[r * w + c] = shared_types::grid::OCCUPIED;
            }
        }
        let grid = shared_types::grid::OccupancyGrid {
            info: shared_types::grid::GridInfo {
                width: w,
                height: h,
                resolution: 0.1,
                origin: Default::default(),
            },
            cells,
        };
        let config = GlobalPlannerConfig {
            lethal_radius_m: 0.35,
            ..GlobalPlannerConfig::default()
        };
        let mut p = Planner::new(&grid, config).unwrap();
        // a free cell 0.2 m from the wall's face
        let e = check(&mut p, None, &point("goal", 1.85, 3.0)).unwrap_err();
        assert_eq!(e.problem, Problem::DoesNotFit { radius_m: 0.35 });
        assert!(
            e.to_string().starts_with(
                "goal: within 0.35 m of an obstacle (the robot does not fit: the global planner's lethal radius); \
             nearest free cell (1.6"
            ),
            "{e}"
        );
        let start = point("start", 0.5, 0.5);
        let e = check(&mut p, Some(&start), &point("goal", 3.0, 3.0)).unwrap_err();
        assert!(matches!(e.problem, Problem::Unreachable { .. }), "{e:?}");
        assert!(
            e.to_string()
                .starts_with("goal: not reachable from the start (0.50, 0.50): no path"),
            "{e}"
        );
    }

    #[test]
    fn a_real_base_has_only_its_goal_checked() {
        let mut p = paper_planner();
        assert_eq!(check(&mut p, None, &point("goal", 28.0, 20.0)), Ok(()));
        assert!(check(&mut p, None, &point("goal", -1.0, 5.0)).is_err());
    }
}
