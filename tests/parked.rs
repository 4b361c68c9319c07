//! Obstacles left on the way (issue 32): boxes parked on the global path and unlucky start
//! poses on real maps are driven around; an obstacle the laser sees is planned around, and
//! forgotten once it is gone; a way closed for good ends `blocked`, saying why, once the
//! recoveries are spent.

use serde_json::Value;
use std::path::Path;
use zeronav::{assert_clean, data, launch_run, namespace, out_dir, report, robustness};

/// At least this share of the runs of each set reaches its goal.
const REACHED_SHARE: f64 = 0.95;

#[test]
fn parked_boxes_and_random_starts_are_driven_around_on_the_paper_map_and_two_ros_maps() {
    let v = robustness("robustness", 20, 1, &[]);
    let sets = v["sets"].as_array().expect("sets");
    assert_eq!(sets.len(), 5, "{v}");
    // the paper's path with a box every 1.5 m: every placement that leaves a way around
    let paper = &sets[0];
    assert!(
        paper["runs"].as_array().unwrap().len() >= 19,
        "placements: {}",
        paper["runs"]
    );
    for set in sets {
        let runs = set["runs"].as_array().unwrap();
        let name = set["name"].as_str().unwrap();
        assert!(runs.len() >= 10, "{name}: only {} runs", runs.len());
        let reached = runs.iter().filter(|r| r["outcome"] == "reached").count();
        assert!(
            reached as f64 >= REACHED_SHARE * runs.len() as f64,
            "{name}: {reached} of {} reached\n{set}",
            runs.len()
        );
        for r in runs {
            assert_eq!(r["collisions"], 0, "{name}: {r}");
            if r["outcome"] != "reached" {
                assert_eq!(r["outcome"], "blocked", "{name}: {r}");
                assert!(!r["reason"].as_str().unwrap_or("").is_empty(), "{r}");
            }
        }
    }
}

/// A launch file for `map` (`two-ways`: a short way through a 1 m corridor and a long way
/// over the block; `one-way`: the corridor alone) from the west to the east, with
/// `obstacles` (TOML tables) not on the map, in lockstep (every replan lands at the tick the
/// run's inputs decide, so each of these runs is the same on every machine).
pub(crate) fn corridor(map: &str, out: &Path, name: &str, obstacles: &str) -> String {
    std::fs::create_dir_all(out).unwrap();
    let file = out.join(format!("{name}.toml"));
    let map = data(&format!("zeronav/{map}.yaml"));
    std::fs::write(
        &file,
        format!(
            "name = \"{name}\"\nmap = \"{}\"\nclock = \"lockstep\"\nrate = 10.0\n\
             time_limit_s = 300.0\n\n[scenario]\nstart = [2.0, 5.0, 0.0]\n\
             goal = [18.0, 5.0]\n{obstacles}",
            map.display()
        ),
    )
    .unwrap();
    file.to_string_lossy().into_owned()
}

/// A box closing the 1 m corridor.
pub(crate) const CORRIDOR_BOX: &str =
    "\n[[scenario.obstacles]]\nshape = \"box\"\nsize = [0.6, 1.2]\nstart = [10.0, 5.0]\n";
/// A box closing the passage over the block.
const PASSAGE_BOX: &str =
    "\n[[scenario.obstacles]]\nshape = \"box\"\nsize = [1.0, 2.6]\nstart = [10.0, 8.65]\n";

/// The kinds of the recoveries a run's report lists.
fn recovery_kinds(r: &Value) -> Vec<String> {
    r["recoveries"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["kind"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_box_in_the_corridor_is_planned_around_the_long_way() {
    let (ns, out) = (namespace("parked-around"), out_dir("parked-around"));
    let file = corridor("two-ways", &out, "around", CORRIDOR_BOX);
    let (code, stdout, stderr) = launch_run(&file, &ns, &out, &[]);
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    let r = report(&out);
    assert_eq!(r["outcome"], "reached", "{r}");
    assert_eq!(r["collisions"], 0);
    // replanned on what the laser saw, not because the local planner got stuck in front of it
    let reasons = r["replans"]["reasons"].as_array().unwrap();
    assert!(
        reasons.iter().any(|x| x["reason"]
            .as_str()
            .unwrap()
            .starts_with("path blocked by an obstacle")),
        "{r}"
    );
    // the long way over the block: more than the straight 16 m
    let driven = r["driven_length_m"].as_f64().unwrap();
    assert!(driven > 19.0, "driven {driven} m");
    assert_clean(&ns);
}

#[test]
fn a_way_closed_for_good_ends_blocked_with_a_reason_once_the_recoveries_are_spent() {
    let (ns, out) = (namespace("parked-closed"), out_dir("parked-closed"));
    let file = corridor(
        "two-ways",
        &out,
        "closed",
        &format!("{CORRIDOR_BOX}{PASSAGE_BOX}"),
    );
    let (code, stdout, stderr) = launch_run(&file, &ns, &out, &[]);
    assert_eq!(code, 3, "stdout {stdout}\nstderr {stderr}");
    let r = report(&out);
    assert_eq!(r["outcome"], "blocked", "{r}");
    assert_eq!(r["collisions"], 0, "{r}");
    // after every recovery of a blockage, or the goal's six: either way, the reason says
    // which were run and what blocks
    let reason = r["reason"].as_str().unwrap();
    assert!(
        reason.contains("wait, clear_and_replan") || reason.contains("the goal's 6 recoveries"),
        "{reason}"
    );
    assert!(reason.contains("not on the map"), "{reason}");
    assert!(stdout.contains("blocked (blocked at"), "{stdout}");
    let kinds = recovery_kinds(&r);
    assert_eq!(kinds.first().map(String::as_str), Some("wait"), "{kinds:?}");
    assert!(kinds.len() <= 6, "{kinds:?}");
    // ended by the recoveries, well before the time limit (300 s): six rounds of recoveries,
    // each cleared cell marked again after two updates of the obstacle layer
    let t = r["sim_time_s"].as_f64().unwrap();
    assert!(t < 260.0, "ended after {t} s");
    assert_clean(&ns);
}

#[test]
fn a_box_taken_away_while_the_robot_waits_is_forgotten_and_the_short_way_driven() {
    let (ns, out) = (namespace("parked-gone"), out_dir("parked-gone"));
    // the only way closed by a box that goes at 40 s, while the robot, stopped in front of
    // it, runs its recoveries
    let gone = CORRIDOR_BOX.replace("start = [10.0, 5.0]", "start = [10.0, 5.0]\nuntil = 40.0");
    let file = corridor("one-way", &out, "gone", &gone);
    let (code, stdout, stderr) = launch_run(&file, &ns, &out, &[]);
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    let r = report(&out);
    assert_eq!(r["outcome"], "reached", "{r}");
    assert_eq!(r["collisions"], 0);
    assert!(!recovery_kinds(&r).is_empty(), "it waited: {r}");
    // the layer forgot the box once the laser saw through where it was
    let reasons = r["replans"]["reasons"].as_array().unwrap();
    assert!(
        reasons.iter().any(|x| x["reason"]
            .as_str()
            .unwrap()
            .starts_with("obstacles cleared")),
        "{r}"
    );
    assert_clean(&ns);
}
