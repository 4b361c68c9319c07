//! `launch run`: start the four processes, wait until each is ready, send the goal, supervise
//! (restart what dies when asked), stop on goal, collision, time limit or Ctrl-C, and write
//! the report and the picture.

mod localization;
mod measure;
mod observer;
mod process;
mod report;
mod sidecar;
mod supervise;
mod tunnels;
mod viewer;
mod watch;

pub use process::resolve;
pub use report::summary;
pub use viewer::{ViewerOptions, DEFAULT_FOXGLOVE};

use crate::launch_file::{Clock, LaunchFile, ROLES};
use crate::preflight::{self, ScenarioPoint};
use anyhow::{bail, Context};
use global_planner::{Planner, Point};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};
use supervise::{supervise, Ports};

/// Overrides from the command line.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// Clock.
    pub clock: Option<Clock>,
    /// Time scale.
    pub time_scale: Option<f64>,
    /// Map.
    pub map: Option<String>,
    /// Start pose.
    pub start: Option<[f64; 3]>,
    /// Goal.
    pub goal: Option<[f64; 2]>,
    /// Namespace.
    pub namespace: Option<String>,
    /// Time limit [simulated s].
    pub timeout: Option<f64>,
    /// Processes to SIGKILL at simulated times.
    pub kills: Vec<(String, f64)>,
    /// No live progress line.
    pub quiet: bool,
    /// Observe `cmd_vel` even when the base reports its receipts, and report how much later
    /// than the base the launcher had each command.
    pub observe_commands: bool,
    /// The viewer beside the run: live in Foxglove, recorded as MCAP.
    pub viewer: ViewerOptions,
    /// A split run: start only this domain's processes and tunnel (as on each host).
    pub only: Option<String>,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The local planner reached the goal.
    Reached,
    /// The time limit passed.
    Timeout,
    /// The robot touched an obstacle.
    Collision,
    /// Ctrl-C, or the stack could not start.
    Aborted,
    /// No progress for a long time.
    Stuck,
    /// The local planner tried every recovery and is still blocked.
    Blocked,
    /// The global planner found no path to the goal.
    NoPath,
    /// The base refused the local planner's commands and its time stopped advancing
    /// (lockstep).
    Refused,
    /// The localization was lost and turning in place did not find the robot again.
    Lost,
}

impl Outcome {
    /// The name in report.json.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Reached => "reached",
            Outcome::Timeout => "timeout",
            Outcome::Collision => "collision",
            Outcome::Aborted => "aborted",
            Outcome::Stuck => "stuck",
            Outcome::Blocked => "blocked",
            Outcome::NoPath => "no_path",
            Outcome::Refused => "refused",
            Outcome::Lost => "lost",
        }
    }
}

/// A finished run: the report and where it was written.
pub struct RunResult {
    /// How it ended.
    pub outcome: Outcome,
    /// report.json's content.
    pub report: Value,
    /// The picture's path.
    pub svg: PathBuf,
}

/// The launch file with the command line's overrides, checked, and the run's namespace.
fn prepare(lf: &LaunchFile, overrides: &Overrides) -> anyhow::Result<(LaunchFile, String)> {
    let mut lf = lf.clone();
    if let Some(c) = overrides.clock {
        lf.clock = c;
    }
    if let Some(k) = overrides.time_scale {
        lf.time_scale = k;
    }
    if let Some(m) = &overrides.map {
        lf.map = m.clone();
    }
    if let Some(s) = overrides.start {
        lf.scenario.start = s;
    }
    if let Some(g) = overrides.goal {
        lf.scenario.goal = g;
    }
    if let Some(t) = overrides.timeout {
        lf.time_limit_s = t;
    }
    if let Some(ns) = &overrides.namespace {
        lf.namespace = ns.clone();
    }
    lf.validate().with_context(|| lf.origin.clone())?;
    for (p, _) in &overrides.kills {
        let tunnel_of = p.strip_prefix(tunnels::KILL_PREFIX);
        if !ROLES.contains(&p.as_str()) && !tunnel_of.is_some_and(|d| lf.domains.contains_key(d)) {
            let domains: Vec<String> = lf
                .domains
                .keys()
                .map(|d| format!("{}{d}", tunnels::KILL_PREFIX))
                .collect();
            bail!(
                "--kill {p}: unknown process (the roles are {}{})",
                ROLES.join(", "),
                if domains.is_empty() {
                    String::new()
                } else {
                    format!("; the tunnels {}", domains.join(", "))
                }
            );
        }
    }
    if let Some(d) = &overrides.only {
        if !lf.domains.contains_key(d) {
            let known: Vec<&str> = lf.domains.keys().map(String::as_str).collect();
            bail!(
                "--only {d}: {} has no such domain (its domains: {})",
                lf.origin,
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            );
        }
        if lf.namespace.is_empty() {
            bail!(
                "--only {d}: the launchers of the domains must agree on the namespace: give \
                 --namespace NS (the same on every host) or `namespace` in {}",
                lf.origin
            );
        }
    }
    let namespace = if lf.namespace.is_empty() {
        unique_namespace("run")
    } else {
        lf.namespace.clone()
    };
    Ok((lf, namespace))
}

/// A namespace no other run on this machine uses: `PREFIX-PID-N`, N counting this process's
/// namespaces (runs of one process, on parallel threads too, never share one).
pub fn unique_namespace(prefix: &str) -> String {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    format!("{prefix}-{}-{n}", std::process::id())
}

/// The domains whose processes this launcher starts: `--only`'s, or every one.
fn domains_here<'a>(lf: &'a LaunchFile, overrides: &'a Overrides) -> Vec<&'a str> {
    match &overrides.only {
        Some(d) => vec![d.as_str()],
        None => lf.domains.keys().map(String::as_str).collect(),
    }
}

/// Whether this launcher holds the base (and so sends the goal and writes the run's report):
/// always, unless `--only` names another domain.
pub fn holds_the_base(lf: &LaunchFile, overrides: &Overrides) -> bool {
    overrides.only.is_none() || overrides.only.as_deref() == lf.base_domain()
}

/// Runs the launch file `file` to its end.
pub fn run(file: &Path, overrides: &Overrides, out: &Path) -> anyhow::Result<RunResult> {
    run_launch_file(&LaunchFile::load(file)?, overrides, out)
}

/// Runs a launch file (read, or built by an experiment) to its end, with the command line's
/// overrides, writing the report, the picture, the configs and the logs into `out`.
pub fn run_launch_file(
    lf: &LaunchFile,
    overrides: &Overrides,
    out: &Path,
) -> anyhow::Result<RunResult> {
    let (lf, namespace) = prepare(lf, overrides)?;
    // The map and the global path of the report come from the same libraries the processes
    // use; a scenario they would refuse is refused before anything starts.
    let grid = map_server::load(&lf.map)?;
    let (start, goal) = (lf.scenario.start, lf.scenario.goal);
    let mut planner = Planner::new(&grid, lf.global_planner.clone())?;
    let named = |flag: &str, key: &str, overridden: bool, values: &[f64]| {
        let numbers: Vec<String> = values.iter().map(f64::to_string).collect();
        if overridden {
            format!("--{flag} {}", numbers.join(","))
        } else {
            let xy = &numbers[..2];
            format!("{key} ({}) in {}", xy.join(", "), lf.origin)
        }
    };
    let base = &lf.processes["base"];
    let start_point = (base.is_simulated() || base.takes_start()).then(|| ScenarioPoint {
        label: named("start", "scenario.start", overrides.start.is_some(), &start),
        at: Point::new(start[0], start[1]),
    });
    let goal_point = ScenarioPoint {
        label: named("goal", "scenario.goal", overrides.goal.is_some(), &goal),
        at: Point::new(goal[0], goal[1]),
    };
    preflight::check(&mut planner, start_point.as_ref(), &goal_point)?;
    let reference = planner.plan(Point::new(start[0], start[1]), Point::new(goal[0], goal[1]));

    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    let config_dir = out.join("config");
    let configs = lf.write_component_configs(&config_dir)?;
    let rerun_files = lf.write_rerun(&config_dir)?;
    let logs = out.join("logs");
    std::fs::create_dir_all(&logs)?;

    // a split run's tunnels first: every domain's first messages find their way across
    let here = domains_here(&lf, overrides);
    let mut tunnels = tunnels::Tunnels::start(&lf, &here, &namespace, out, &logs)?;
    let ports = Ports::open(&lf, &namespace, &here)?;
    let mut procs = process::processes(&lf, &namespace, &configs, &logs);
    procs.retain(|p| {
        lf.domains.is_empty() || here.contains(&p.spec.domain.as_deref().unwrap_or(""))
    });
    for p in &procs {
        // `ProcessSpec::scheduling` drops the priority under the lockstep clock
        if p.spec.realtime_priority != p.wanted.fifo_priority {
            eprintln!(
                "launch: {}: realtime_priority ignored: a lockstep loop never sleeps, and at a \
                 real-time priority it would starve the machine",
                p.role
            );
        }
    }
    if lf.clock == Clock::Lockstep && !process::planner_beside_base(&lf) {
        eprintln!(
            "launch: the global planner runs in another domain than the base: in lockstep its \
             plans land at the tick they arrive, and the run does not repeat bit for bit"
        );
    }
    let viewer = if overrides.viewer.wanted() {
        let mut attach = vec![
            configs.global_planner.as_path(),
            &configs.local_planner,
            &configs.base,
            &configs.scenario,
        ];
        // what `launch replay --check` reruns the whole run from
        attach.extend(rerun_files.iter().map(PathBuf::as_path));
        Some(viewer::Viewer::start(
            &namespace,
            lf.base_domain(),
            &overrides.viewer,
            &attach,
            &logs,
        )?)
    } else {
        None
    };
    let wall_start = Instant::now();
    let result = supervise(&lf, &namespace, &mut procs, &mut tunnels, overrides, &ports);
    // the launchers of the other domains end with the run
    if let Ok(sup) = &result {
        ports.announce_end(sup.outcome);
    }
    for p in procs.iter_mut().rev() {
        p.stop(Duration::from_secs(3));
    }
    // the viewer goes last: it records the stack's last words
    let viewed = viewer.map(viewer::Viewer::stop);
    let crossed = (!lf.domains.is_empty()).then(|| tunnels.stop());
    let mut sup = result?;
    if let Some(Err(e)) = viewed {
        eprintln!("launch: {e:#}");
    }
    // with the processes gone the machine has room for the observer's idle thread to end
    if let Some(o) = sup.observer.take() {
        o.stop()?;
    }
    let finished = report::Finished {
        lf: &lf,
        namespace: &namespace,
        grid: &grid,
        reference: reference.as_ref().ok(),
        procs: &procs,
        crossed,
        sup,
        wall_time: wall_start.elapsed().as_secs_f64(),
    };
    report::write(finished, out)
}

/// What a launcher of a domain without the base (`--only`) saw: its processes served the run
/// until the base's launcher announced its end (or Ctrl-C).
pub struct Served {
    /// How the run ended, as the base's launcher announced it; `None` when this launcher was
    /// interrupted first.
    pub outcome: Option<String>,
    /// report.json's content.
    pub report: Value,
}

/// Starts the processes and the tunnel of `--only`'s domain, which does not hold the base,
/// keeps them running (restarting what dies when asked) until the base's launcher announces
/// the end of the run, then stops them and writes `out/report.json`.
pub fn serve(lf: &LaunchFile, overrides: &Overrides, out: &Path) -> anyhow::Result<Served> {
    let (lf, namespace) = prepare(lf, overrides)?;
    let domain = overrides
        .only
        .clone()
        .context("serve is for a launcher with --only")?;
    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    let configs = lf.write_component_configs(&out.join("config"))?;
    let logs = out.join("logs");
    std::fs::create_dir_all(&logs)?;
    let here = [domain.as_str()];
    let mut tunnels = tunnels::Tunnels::start(&lf, &here, &namespace, out, &logs)?;
    let mut procs = process::processes(&lf, &namespace, &configs, &logs);
    procs.retain(|p| p.spec.domain.as_deref() == Some(domain.as_str()));
    let served = supervise::serve(&domain, &namespace, &mut procs, &mut tunnels);
    for p in procs.iter_mut().rev() {
        p.stop(Duration::from_secs(3));
    }
    let crossed = tunnels.stop();
    let outcome = served?;
    let report = report::write_served(
        &lf,
        &domain,
        &namespace,
        &procs,
        outcome.as_deref(),
        crossed,
        out,
    )?;
    Ok(Served { outcome, report })
}

#[cfg(test)]
mod tests {
    use super::unique_namespace;
    use std::collections::HashSet;

    #[test]
    fn namespaces_taken_on_parallel_threads_never_collide() {
        let threads: Vec<_> = (0..8)
            .map(|_| std::thread::spawn(|| (0..1000).map(|_| unique_namespace("t")).collect()))
            .collect();
        let mut seen = HashSet::new();
        for t in threads {
            let names: Vec<String> = t.join().unwrap();
            for n in names {
                assert!(seen.insert(n.clone()), "{n} handed out twice");
            }
        }
        assert_eq!(seen.len(), 8000);
    }
}
