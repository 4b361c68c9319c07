//! Lockstep runs repeat themselves bit for bit (issue 42): ten runs of each scenario, some of
//! them with two CPU hogs running and four at a time, give one `run_digest` (a digest of every
//! tick's odometry, command and plan), replans, moving obstacles and the localizer included.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use zeronav::{data, launch_file, launch_run, namespace, out_dir, report};

/// Processes that keep both cores busy while they live: the load that made lockstep runs
/// differ when the global planner's answers landed after however many ticks the loop ran
/// meanwhile.
struct Hogs(Vec<Child>);

impl Hogs {
    fn start(n: usize) -> Self {
        Hogs(
            (0..n)
                .map(|_| {
                    Command::new("sh")
                        .args(["-c", "while :; do :; done"])
                        .stdout(Stdio::null())
                        .spawn()
                        .expect("a shell for the CPU hog")
                })
                .collect(),
        )
    }
}

impl Drop for Hogs {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// One lockstep run of `file`, the `i`-th of `tag`: its report.
fn run_once(file: &str, tag: &str, i: usize) -> Value {
    let (ns, out) = (
        namespace(&format!("{tag}-{i}")),
        out_dir(&format!("{tag}-{i}")),
    );
    let (code, stdout, stderr) = launch_run(file, &ns, &out, &["--clock", "lockstep"]);
    let r = report(&out);
    assert!(
        r["run_digest"].is_string(),
        "{tag} run {i}: exit {code}\n{stdout}\n{stderr}"
    );
    r
}

/// Ten lockstep runs of `file`: two on a quiet machine, then, with two CPU hogs running, four
/// one after another and four at a time. Asserts they all give one digest, and returns a
/// report of them.
fn ten_runs_agree(file: &str, tag: &str) -> Value {
    let mut reports: Vec<Value> = (0..2).map(|i| run_once(file, tag, i)).collect();
    {
        let _hogs = Hogs::start(2);
        reports.extend((2..6).map(|i| run_once(file, tag, i)));
        std::thread::scope(|s| {
            let runs: Vec<_> = (6..10)
                .map(|i| s.spawn(move || run_once(file, tag, i)))
                .collect();
            reports.extend(runs.into_iter().map(|h| h.join().expect("a run")));
        });
    }
    let first = &reports[0];
    for (i, r) in reports.iter().enumerate() {
        for field in ["run_digest", "ticks", "final_pose", "outcome", "replans"] {
            assert_eq!(
                r[field], first[field],
                "{tag}: run {i} differs from run 0 in {field}\nrun {i}: {r}\nrun 0: {first}"
            );
        }
    }
    eprintln!(
        "{tag}: 10 runs, digest {}, {} ticks, {}",
        first["run_digest"], first["ticks"], first["outcome"]
    );
    first.clone()
}

/// Writes `text` as launch file `name` into a directory of its own; its path.
fn write_launch_file(name: &str, text: &str) -> String {
    let dir: PathBuf = out_dir(&format!("{name}-file"));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    file.to_string_lossy().into_owned()
}

fn map_path(rel: &str) -> String {
    let p = data(rel);
    assert!(Path::new(&p).exists(), "{}", p.display());
    p.to_string_lossy().into_owned()
}

#[test]
fn the_paper_run_repeats_bit_for_bit_under_load() {
    let r = ten_runs_agree(&launch_file("paper.toml"), "repeat-paper");
    assert_eq!(r["outcome"], "reached", "{r}");
}

#[test]
fn the_dynamic_paper_run_with_its_replans_repeats_bit_for_bit_under_load() {
    let r = ten_runs_agree(&launch_file("paper-dynamic.toml"), "repeat-dynamic");
    assert_eq!(r["outcome"], "reached", "{r}");
    assert!(r["replans"]["count"].as_u64().unwrap() > 0, "{r}");
}

#[test]
fn the_crowd_with_the_localizer_repeats_bit_for_bit_under_load() {
    let r = ten_runs_agree(&launch_file("crowd.toml"), "repeat-crowd");
    assert_eq!(r["outcome"], "reached", "{r}");
    assert_eq!(r["localization"]["source"], "localizer", "{r}");
    assert!(r["replans"]["count"].as_u64().unwrap() > 0, "{r}");
}

#[test]
fn a_box_parked_in_the_corridor_and_planned_around_repeats_bit_for_bit_under_load() {
    let out = out_dir("repeat-corridor-file");
    let file = crate::parked::corridor("two-ways", &out, "around", crate::parked::CORRIDOR_BOX);
    let r = ten_runs_agree(&file, "repeat-corridor");
    assert_eq!(r["outcome"], "reached", "{r}");
    assert!(r["replans"]["count"].as_u64().unwrap() > 0, "{r}");
}

#[test]
fn a_box_parked_on_a_random_pair_on_depot_repeats_bit_for_bit_under_load() {
    // a pair `launch experiment robustness --seed 1` draws on depot, with its box on the path:
    // the obstacle layer marks it and the global planner replans around it
    let file = write_launch_file(
        "repeat-depot",
        &format!(
            "name = \"repeat-depot\"\nmap = \"{}\"\nclock = \"lockstep\"\nrate = 10.0\n\
             time_limit_s = 300.0\n\n[scenario]\nstart = [3.806, 2.993, 2.868]\n\
             goal = [26.081, 14.453]\n\n[[scenario.obstacles]]\nshape = \"box\"\n\
             size = [0.6, 0.6]\nstart = [15.035, 8.580]\n",
            map_path("ros-maps/depot/depot.yaml")
        ),
    );
    let r = ten_runs_agree(&file, "repeat-depot");
    assert_eq!(r["outcome"], "reached", "{r}");
    assert_eq!(r["collisions"], 0, "{r}");
    assert!(r["replans"]["count"].as_u64().unwrap() > 0, "{r}");
}
