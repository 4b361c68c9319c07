//! `lab experiment encounters`: a person who never yields meets the robot in an aisle, the
//! family issue 40 asks for. Aisles 1.2 to 3.0 m wide; the person walks at 0.3 to 1.2 m/s
//! head-on down the robot's aisle, across it at a junction, or ahead of it the way it goes
//! (the robot overtakes); with and without a cart parked where they meet. Every aisle is first
//! driven without the person, through the real processes in lockstep: an aisle the robot does
//! not get through alone is no encounter (a cart can leave a narrow aisle no way for it), and
//! the drive's time says when the robot reaches the meeting point, which the person is timed
//! to; then each encounter, for how it went and the time it cost.
//!
//! Whether the aisle leaves the robot room to get out of the way is decided from the geometry
//! and the robot alone, before the run: head-on, room means a side of the aisle beside the
//! person's disc wide enough for the robot with its crawl margin on both sides (it can wait
//! there, or short of the cart, as the person passes); across a junction or walking ahead the
//! person never comes at the robot, which can always hold back.

use crate::trials::{self, Trial};
use anyhow::Context;
use launch::launch_file::LaunchFile;
use serde_json::{json, Value};
use shared_types::grid::{GridInfo, OccupancyGrid, FREE, OCCUPIED};
use sim_base::ObstacleSpec;
use std::path::Path;

/// How a person meets the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Down the robot's aisle toward it.
    HeadOn,
    /// Across the robot's aisle at a junction, as the robot reaches it.
    Crossing,
    /// Ahead of the robot the way it goes: the robot overtakes a slower person.
    Overtaking,
}

impl Kind {
    /// Every kind, in table order.
    pub const ALL: [Kind; 3] = [Kind::HeadOn, Kind::Crossing, Kind::Overtaking];

    /// The name in tables and folders.
    pub fn name(self) -> &'static str {
        match self {
            Kind::HeadOn => "head-on",
            Kind::Crossing => "crossing",
            Kind::Overtaking => "overtaking",
        }
    }
}

/// The aisles' geometry \[m\], shared by every encounter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// The map's resolution.
    pub resolution: f64,
    /// Wall thickness.
    pub wall: f64,
    /// The aisle's length inside its end walls.
    pub length: f64,
    /// Where the robot starts and its goal, along the aisle.
    pub start_x: f64,
    /// The goal, along the aisle.
    pub goal_x: f64,
    /// Where the person and the robot meet, along the aisle (the junction's centre).
    pub meet_x: f64,
    /// How long each arm of the crossing aisle is, from the robot's aisle.
    pub arm: f64,
    /// The person's radius.
    pub walker_radius: f64,
    /// The cart: along the aisle, across it.
    pub cart: [f64; 2],
}

impl Default for Geometry {
    fn default() -> Self {
        Geometry {
            resolution: 0.05,
            wall: 0.2,
            length: 22.0,
            start_x: 1.0,
            goal_x: 19.0,
            meet_x: 10.0,
            arm: 6.0,
            walker_radius: 0.25,
            cart: [0.8, 0.6],
        }
    }
}

/// One encounter of the family.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encounter {
    /// How they meet.
    pub kind: Kind,
    /// The aisle's width inside its walls \[m\].
    pub width: f64,
    /// The person's speed \[m/s\].
    pub walker_speed: f64,
    /// A cart parked where they meet.
    pub cart: bool,
}

/// Whether the aisle leaves the robot room to get out of the way, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Room {
    /// There is room.
    pub exists: bool,
    /// In words, with the widths.
    pub why: String,
}

impl Encounter {
    /// Its name: kind, width, speed, cart.
    pub fn name(&self) -> String {
        format!(
            "{}-w{:.1}-v{:.1}{}",
            self.kind.name(),
            self.width,
            self.walker_speed,
            if self.cart { "-cart" } else { "" }
        )
    }

    /// The aisle's centre line, across it \[m\] (y on the map).
    pub fn centre_y(&self, g: &Geometry) -> f64 {
        let below = if self.kind == Kind::Crossing {
            g.arm
        } else {
            0.0
        };
        below + g.wall + self.width / 2.0
    }

    /// Where the person walks, across the aisle from its centre line (head-on and
    /// overtaking): the centre, or beside the cart with a hand's width to spare.
    pub fn walker_offset(&self, g: &Geometry) -> f64 {
        if self.cart {
            -(g.cart[1] / 2.0 + g.walker_radius + 0.1)
        } else {
            0.0
        }
    }

    /// Whether the person fits the aisle where they walk (a cart leaves a narrow aisle no
    /// way beside it): encounters that do not are not in the family.
    pub fn fits(&self, g: &Geometry) -> bool {
        self.width > 0.0
            && (self.kind == Kind::Crossing
                || self.walker_offset(g).abs() + g.walker_radius + 0.05 <= self.width / 2.0)
    }

    /// The map: the aisle along x between its end walls, and for a crossing the aisle across
    /// it at the meeting point, as long as its arms.
    pub fn map(&self, g: &Geometry) -> OccupancyGrid {
        let res = g.resolution;
        let outer_y = if self.kind == Kind::Crossing {
            2.0 * g.arm + self.width + 2.0 * g.wall
        } else {
            self.width + 2.0 * g.wall
        };
        let (width, height) = (
            ((g.length + 2.0 * g.wall) / res).round() as usize,
            (outer_y / res).round() as usize,
        );
        let (lo, hi) = (
            self.centre_y(g) - self.width / 2.0,
            self.centre_y(g) + self.width / 2.0,
        );
        let free = |x: f64, y: f64| {
            let along = x > g.wall && x < g.wall + g.length && y > lo && y < hi;
            let across = self.kind == Kind::Crossing
                && (x - self.junction_x(g)).abs() < self.width / 2.0
                && y > g.wall
                && y < outer_y - g.wall;
            along || across
        };
        let mut cells = vec![OCCUPIED; width * height];
        for row in 0..height {
            for col in 0..width {
                let (x, y) = ((col as f64 + 0.5) * res, (row as f64 + 0.5) * res);
                if free(x, y) {
                    cells[row * width + col] = FREE;
                }
            }
        }
        OccupancyGrid {
            info: GridInfo {
                width,
                height,
                resolution: res,
                origin: Default::default(),
            },
            cells,
        }
    }

    /// The drive alone's name: the aisle and the cart (the person's speed changes nothing).
    pub fn alone_name(&self) -> String {
        format!(
            "{}-w{:.1}{}-alone",
            self.kind.name(),
            self.width,
            if self.cart { "-cart" } else { "" }
        )
    }

    /// The share of the drive at which the robot reaches the meeting point.
    pub fn meet_share(g: &Geometry) -> f64 {
        (g.meet_x - g.start_x) / (g.goal_x - g.start_x)
    }

    /// The meeting point along the map's x.
    fn junction_x(&self, g: &Geometry) -> f64 {
        g.wall + g.meet_x
    }

    /// The robot's drive, the cart, and the person timed to reach the meeting point at
    /// `meet_s` \[s\] (none: the drive alone).
    pub fn trial(&self, g: &Geometry, meet_s: Option<f64>) -> Trial {
        let y = self.centre_y(g);
        let x = |along: f64| g.wall + along;
        let meet = self.junction_x(g);
        let mut obstacles = Vec::new();
        if self.cart {
            // head-on and overtaking: on the centre line where they meet; crossing: just past
            // the junction, where the robot swerves as the person crosses
            let cart_x = match self.kind {
                Kind::Crossing => meet + self.width / 2.0 + g.cart[0],
                _ => meet,
            };
            obstacles.push(ObstacleSpec {
                shape: sim_base::ShapeKind::Box,
                size: g.cart,
                ..ObstacleSpec::circle(g.cart[1] / 2.0, [cart_x, y], None)
            });
        }
        if let Some(meet_s) = meet_s {
            obstacles.push(self.walker(g, meet_s));
        }
        Trial {
            name: if meet_s.is_some() {
                self.name()
            } else {
                self.alone_name()
            },
            start: [x(g.start_x), y, 0.0],
            goal: [x(g.goal_x), y],
            obstacles,
        }
    }

    /// The person: from where they start, timed to reach the meeting point at `meet_s` (the
    /// one walking ahead starts three metres ahead of the robot), along a straight line to
    /// the far end; they never yield.
    fn walker(&self, g: &Geometry, meet_s: f64) -> ObstacleSpec {
        let (y, v, r) = (self.centre_y(g), self.walker_speed, g.walker_radius);
        let meet = self.junction_x(g);
        let line = y + self.walker_offset(g);
        let end_gap = 0.3;
        let (from, to, to_meet) = match self.kind {
            Kind::HeadOn => {
                let from = [g.wall + g.length - end_gap, line];
                ([from[0], line], [g.wall + end_gap, line], from[0] - meet)
            }
            Kind::Crossing => {
                let top = y + self.width / 2.0 + g.arm - end_gap;
                let bottom = y - self.width / 2.0 - g.arm + end_gap;
                ([meet, top], [meet, bottom], top - y)
            }
            // three metres ahead of the robot, to the aisle's end
            Kind::Overtaking => (
                [g.wall + g.start_x + 3.0, line],
                [g.wall + g.length - end_gap, line],
                0.0,
            ),
        };
        ObstacleSpec {
            waypoints: vec![to],
            speed: v,
            delay: if self.kind == Kind::Overtaking {
                0.0
            } else {
                (meet_s - to_meet / v).max(0.0)
            },
            ..ObstacleSpec::circle(r, from, None)
        }
    }

    /// Whether the robot of `radius` with `crawl_margin` \[m\] has room to get out of the
    /// way ([`Room`]).
    pub fn room(&self, g: &Geometry, radius: f64, crawl_margin: f64) -> Room {
        let needed = 2.0 * (radius + crawl_margin);
        match self.kind {
            Kind::Crossing => Room {
                exists: true,
                why: "the person crosses: the robot can hold back before the junction".into(),
            },
            Kind::Overtaking => Room {
                exists: true,
                why: "the person walks ahead, never at the robot: it can hold back".into(),
            },
            Kind::HeadOn => {
                let (o, r, half) = (self.walker_offset(g), g.walker_radius, self.width / 2.0);
                let side = ((o - r) + half).max(half - (o + r));
                Room {
                    exists: side >= needed,
                    why: format!(
                        "{side:.2} m beside the person's line for a robot needing {needed:.2} m"
                    ),
                }
            }
        }
    }
}

/// The family: every kind in aisles of 1.2, 1.6, 2.0, 2.5 and 3.0 m, at 0.3, 0.6, 0.9 and 1.2
/// m/s, with and without a cart (where the person fits beside it); `quick`: 1.6 and 2.5 m at
/// 0.6 m/s.
pub fn family(g: &Geometry, quick: bool) -> Vec<Encounter> {
    let (widths, speeds): (&[f64], &[f64]) = if quick {
        (&[1.6, 2.5], &[0.6])
    } else {
        (&[1.2, 1.6, 2.0, 2.5, 3.0], &[0.3, 0.6, 0.9, 1.2])
    };
    let mut out = Vec::new();
    for kind in Kind::ALL {
        for &width in widths {
            for &walker_speed in speeds {
                for cart in [false, true] {
                    let e = Encounter {
                        kind,
                        width,
                        walker_speed,
                        cart,
                    };
                    if e.fits(g) {
                        out.push(e);
                    }
                }
            }
        }
    }
    out
}

/// How one encounter went.
#[derive(Debug, Clone)]
pub struct EncounterRun {
    /// The encounter.
    pub encounter: Encounter,
    /// Room to get out of the way, decided before the run.
    pub room: Room,
    /// The run's report.json.
    pub report: Value,
    /// The same aisle without the person: its simulated time \[s\].
    pub alone_s: Option<f64>,
}

impl EncounterRun {
    /// The robot reached its goal.
    pub fn reached(&self) -> bool {
        self.report["outcome"] == "reached"
    }

    /// The first collision's blame (`moving_toward`, `standing`, `moving_away`), if any.
    pub fn blame(&self) -> Option<&str> {
        self.report["collision"]["blame"].as_str()
    }

    /// A collision the robot could have kept out of: it stood or moved toward the person
    /// where the aisle left it room.
    pub fn avoidable_collision(&self) -> bool {
        self.room.exists && matches!(self.blame(), Some("moving_toward" | "standing"))
    }

    /// What the encounter cost in time over the drive alone \[s\] (reached both ways).
    pub fn time_lost_s(&self) -> Option<f64> {
        let with = self.report["sim_time_s"].as_f64()?;
        self.reached().then_some(with - self.alone_s?)
    }
}

/// Simulated time an encounter may take \[s\].
pub const TIME_LIMIT_S: f64 = 150.0;

/// `lab experiment encounters`: the family ([`family`]) with `base`'s robot in lockstep, two
/// at a time: each aisle alone first, then every encounter in an aisle the robot got through
/// alone; the maps and runs in `out/`, `encounters.json` and `encounters_time_lost.svg`.
/// Returns the encounters run, and the names of those left out (their aisle is no way).
pub fn experiment(
    base: &LaunchFile,
    quick: bool,
    out: &Path,
) -> anyhow::Result<(Vec<EncounterRun>, Vec<String>)> {
    let g = Geometry::default();
    let encounters = family(&g, quick);
    let mut lf = base.clone();
    lf.time_limit_s = TIME_LIMIT_S;
    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    let parallel = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(2);
    // each aisle (kind, width, cart) alone, on its map
    let mut aisles: Vec<(LaunchFile, Trial)> = Vec::new();
    for e in &encounters {
        if aisles.iter().any(|(_, t)| t.name == e.alone_name()) {
            continue;
        }
        let yaml = out.join(format!(
            "{}.yaml",
            e.alone_name().trim_end_matches("-alone")
        ));
        map_server::ros::save(&e.map(&g), &yaml).with_context(|| yaml.display().to_string())?;
        let mut aisle_lf = lf.clone();
        aisle_lf.map = std::fs::canonicalize(&yaml)?.to_string_lossy().into_owned();
        aisles.push((aisle_lf, e.trial(&g, None)));
    }
    let alone = trials::run_each(&aisles, out, parallel)?;
    let alone_s = |e: &Encounter| {
        let r = alone.iter().find(|r| r.trial.name == e.alone_name())?;
        (r.outcome() == "reached")
            .then(|| r.report["sim_time_s"].as_f64())
            .flatten()
    };
    let (mut drives, mut kept, mut left_out) = (Vec::new(), Vec::new(), Vec::new());
    for e in &encounters {
        let Some(t) = alone_s(e) else {
            left_out.push(e.name());
            continue;
        };
        let (aisle_lf, _) = aisles
            .iter()
            .find(|(_, a)| a.name == e.alone_name())
            .expect("every aisle was driven");
        drives.push((
            aisle_lf.clone(),
            e.trial(&g, Some(t * Encounter::meet_share(&g))),
        ));
        kept.push((*e, t));
    }
    let results = trials::run_each(&drives, out, parallel)?;
    let (radius, crawl) = (lf.robot.radius(), lf.local_planner.min_safety_margin);
    let runs: Vec<EncounterRun> = kept
        .iter()
        .zip(results)
        .map(|(&(e, t), r)| EncounterRun {
            encounter: e,
            room: e.room(&g, radius, crawl),
            report: r.report,
            alone_s: Some(t),
        })
        .collect();
    std::fs::write(
        out.join("encounters.json"),
        serde_json::to_string_pretty(&encounters_json(&runs, &left_out))? + "\n",
    )?;
    let groups: Vec<(String, Vec<f64>)> = Kind::ALL
        .iter()
        .map(|k| {
            let lost = runs
                .iter()
                .filter(|r| r.encounter.kind == *k)
                .filter_map(EncounterRun::time_lost_s);
            (k.name().to_string(), lost.collect())
        })
        .collect();
    let svg = crate::boxplot::render("time lost to the person per encounter [s]", &groups, 0.0);
    std::fs::write(out.join("encounters_time_lost.svg"), svg)?;
    Ok((runs, left_out))
}

/// `encounters.json`: every encounter, its room, and how it ended; and those left out.
pub fn encounters_json(runs: &[EncounterRun], left_out: &[String]) -> Value {
    let runs: Vec<Value> = runs
        .iter()
        .map(|r| {
            let e = &r.encounter;
            json!({
                "name": e.name(),
                "kind": e.kind.name(),
                "aisle_width_m": e.width,
                "walker_speed_mps": e.walker_speed,
                "cart": e.cart,
                "room": r.room.exists,
                "room_why": r.room.why,
                "outcome": r.report["outcome"],
                "reason": r.report["reason"],
                "collision": r.report["collision"],
                "avoidable_collision": r.avoidable_collision(),
                "min_obstacle_gap_m": r.report["min_obstacle_gap_m"],
                "yields": r.report["yields"]["count"],
                "sim_time_s": r.report["sim_time_s"],
                "alone_s": r.alone_s,
                "time_lost_s": r.time_lost_s(),
            })
        })
        .collect();
    json!({ "runs": runs, "left_out_no_way_alone": left_out })
}

/// The table `lab experiment encounters` prints: per kind, reached, collisions by blame, the
/// avoidable ones, yields, the median time lost and least gap; then every encounter that did
/// not reach its goal or collided, and those left out.
pub fn encounters_table(runs: &[EncounterRun], left_out: &[String]) -> String {
    let mut s = String::new();
    s.push_str(
        "kind        encounters  reached  collisions (toward/standing/away)  avoidable  yields  \
         time lost p50  least gap p50\n",
    );
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied()
    };
    let show = |v: Option<f64>, unit: &str| v.map_or("-".into(), |v| format!("{v:.2} {unit}"));
    for kind in Kind::ALL {
        let mine: Vec<&EncounterRun> = runs.iter().filter(|r| r.encounter.kind == kind).collect();
        if mine.is_empty() {
            continue;
        }
        let blamed = |b: &str| mine.iter().filter(|r| r.blame() == Some(b)).count();
        let gaps = mine
            .iter()
            .filter_map(|r| r.report["min_obstacle_gap_m"].as_f64())
            .collect();
        let yields: u64 = mine
            .iter()
            .filter_map(|r| r.report["yields"]["count"].as_u64())
            .sum();
        s.push_str(&format!(
            "{:<11} {:>10}  {:>7}  {:>10} ({}/{}/{})  {:>21}  {:>6}  {:>13}  {:>13}\n",
            kind.name(),
            mine.len(),
            mine.iter().filter(|r| r.reached()).count(),
            mine.iter().filter(|r| r.blame().is_some()).count(),
            blamed("moving_toward"),
            blamed("standing"),
            blamed("moving_away"),
            mine.iter().filter(|r| r.avoidable_collision()).count(),
            yields,
            show(
                median(mine.iter().filter_map(|r| r.time_lost_s()).collect()),
                "s"
            ),
            show(median(gaps), "m"),
        ));
    }
    let reached = runs.iter().filter(|r| r.reached()).count();
    s.push_str(&format!(
        "all: {reached} of {} reached ({:.1} %), {} avoidable collisions\n",
        runs.len(),
        100.0 * reached as f64 / runs.len().max(1) as f64,
        runs.iter().filter(|r| r.avoidable_collision()).count()
    ));
    for r in runs.iter().filter(|r| !r.reached() || r.blame().is_some()) {
        s.push_str(&format!(
            "  {}: {} ({}){}; room: {}\n",
            r.encounter.name(),
            r.report["outcome"].as_str().unwrap_or("?"),
            r.report["reason"].as_str().unwrap_or(""),
            r.report["collision"]["what_happened"]
                .as_str()
                .map_or(String::new(), |w| format!(", {w}")),
            r.room.why,
        ));
    }
    if !left_out.is_empty() {
        s.push_str(&format!(
            "left out, the robot does not get through the aisle alone: {}\n",
            left_out.join(", ")
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_family_keeps_the_person_inside_the_aisle_beside_the_cart() {
        let g = Geometry::default();
        let all = family(&g, false);
        // a cart leaves the person no way beside it in aisles under 1.9 m
        assert!(all
            .iter()
            .all(|e| !e.cart || e.kind == Kind::Crossing || e.width >= 1.9));
        assert!(all.iter().any(|e| e.cart && e.width == 2.0));
        assert_eq!(family(&g, true).len(), 10);
        for e in &all {
            let grid = e.map(&g);
            let t = e.trial(&g, Some(20.0));
            // the robot's start, its goal and the person's way are on free cells
            let free = |x: f64, y: f64| {
                let (c, r) = grid.info.world_to_cell(x, y).unwrap();
                grid.cells[grid.info.index(c, r)] == FREE
            };
            assert!(
                free(t.start[0], t.start[1]) && free(t.goal[0], t.goal[1]),
                "{e:?}"
            );
            let walker = t.obstacles.last().unwrap();
            let to = walker.waypoints[0];
            for k in 0..=20 {
                let f = k as f64 / 20.0;
                let (x, y) = (
                    walker.start[0] + f * (to[0] - walker.start[0]),
                    walker.start[1] + f * (to[1] - walker.start[1]),
                );
                assert!(free(x, y), "{e:?} at ({x}, {y})");
            }
        }
    }

    #[test]
    fn head_on_in_a_narrow_aisle_leaves_no_room_and_a_wide_one_does() {
        let g = Geometry::default();
        let head_on = |width, cart| Encounter {
            kind: Kind::HeadOn,
            width,
            walker_speed: 0.6,
            cart,
        };
        // 1.2 m: 0.35 m either side of a person on the centre line, a 0.4 m robot needs 0.46
        assert!(!head_on(1.2, false).room(&g, 0.2, 0.03).exists);
        assert!(head_on(1.6, false).room(&g, 0.2, 0.03).exists);
        // beside the cart the person walks off the centre: the far side is wider
        let r = head_on(2.0, true).room(&g, 0.2, 0.03);
        assert!(r.exists && r.why.contains("1.40 m"), "{}", r.why);
        // the person never comes at the robot otherwise
        for kind in [Kind::Crossing, Kind::Overtaking] {
            let e = Encounter {
                kind,
                ..head_on(1.2, false)
            };
            assert!(e.room(&g, 0.2, 0.03).exists);
        }
    }

    #[test]
    fn the_person_is_timed_to_meet_the_robot_where_the_aisles_cross() {
        let g = Geometry::default();
        let e = Encounter {
            kind: Kind::Crossing,
            width: 2.0,
            walker_speed: 1.2,
            cart: false,
        };
        let w = e.walker(&g, 17.5);
        let to_centre = w.start[1] - e.centre_y(&g);
        // at the junction's centre when the robot is timed to get there
        assert!((w.delay + to_centre / w.speed - 17.5).abs() < 1e-9);
        assert_eq!(w.start[0], g.wall + g.meet_x);
    }
}
