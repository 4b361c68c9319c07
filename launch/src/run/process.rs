//! The stack's processes as the launcher manages them: started with the scheduling they ask
//! for, signalled, stopped and always reaped.

use crate::launch_file::{Clock, ComponentConfigs, LaunchFile, Localization, ProcessSpec};
use crate::sched::Scheduling;
use anyhow::Context;
use shared_types::ipc::DOMAIN_ENV;
use shared_types::messages::ProcessKind;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// One process of the stack.
pub(super) struct Managed {
    pub(super) role: &'static str,
    pub(super) spec: ProcessSpec,
    /// The scheduling the launch file asks for, and the one it runs with.
    pub(super) wanted: Scheduling,
    pub(super) scheduling: Scheduling,
    pub(super) args: Vec<String>,
    pub(super) child: Option<Child>,
    pub(super) exits: u32,
    pub(super) restarts: u32,
    pub(super) log: PathBuf,
    pub(super) killed_at: Option<(f64, Instant)>,
    /// CPU time its instances used \[s\] and how long they ran \[s\], read when each was
    /// stopped (an instance that died on its own is not counted).
    pub(super) cpu: CpuUse,
}

/// A process's CPU time over its running time.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct CpuUse {
    pub(super) cpu_s: f64,
    pub(super) running_s: f64,
    started: Option<Instant>,
}

impl CpuUse {
    /// The share of one core it used \[%\]; `None` before an instance was stopped.
    pub(super) fn percent(&self) -> Option<f64> {
        (self.running_s > 0.0).then(|| 100.0 * self.cpu_s / self.running_s)
    }
}

/// The CPU time (user and system) process `pid` has used so far \[s\], from `/proc`.
fn cpu_time_s(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // the fields after the command's closing parenthesis, from the third (state)
    let fields: Vec<&str> = stat[stat.rfind(')')? + 1..].split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    // SAFETY: sysconf has no preconditions.
    let per_s = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    (per_s > 0).then(|| ticks / per_s as f64)
}

/// Finds a program: an absolute path as given; a relative path that exists from the working
/// directory; else the name or relative path beside the running `launch` binary (the build's
/// target directory, whose `examples/` holds the examples); else the name on PATH.
pub fn resolve(command: &str) -> PathBuf {
    let given = Path::new(command);
    if given.is_absolute() || (command.contains('/') && given.exists()) {
        return given.to_path_buf();
    }
    if let Some(dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf))
    {
        let beside = dir.join(command);
        if beside.exists() {
            return beside;
        }
    }
    given.to_path_buf()
}

impl Managed {
    /// Starts the process with the scheduling it asks for; when the kernel refuses that, with
    /// the same CPUs at the normal priority, then with neither, saying so.
    pub(super) fn spawn(&mut self) -> anyhow::Result<()> {
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.log)
            .with_context(|| self.log.display().to_string())?;
        let program = resolve(&self.spec.command);
        let wanted = &self.wanted;
        let mut attempts = vec![wanted.clone()];
        for fallback in [wanted.without_priority(), Scheduling::default()] {
            if !attempts.contains(&fallback) {
                attempts.push(fallback);
            }
        }
        let mut refused = None;
        for sched in attempts {
            let mut command = Command::new(&program);
            command
                .args(&self.args)
                .env(DOMAIN_ENV, self.spec.domain.as_deref().unwrap_or(""))
                .stdin(Stdio::null())
                .stdout(log.try_clone()?)
                .stderr(log.try_clone()?);
            sched.apply_in_child(&mut command);
            match command.spawn() {
                Ok(child) => {
                    if let Some(e) = refused {
                        let hint = if wanted.fifo_priority > 0 {
                            "; a real-time priority needs CAP_SYS_NICE or `ulimit -r`"
                        } else {
                            ""
                        };
                        eprintln!(
                            "launch: {}: {wanted} refused ({e}{hint}): running with {sched}",
                            self.role
                        );
                    }
                    self.scheduling = sched;
                    self.child = Some(child);
                    self.cpu.started = Some(Instant::now());
                    return Ok(());
                }
                Err(e) if !sched.is_default() => refused = refused.or(Some(e)),
                Err(e) => {
                    return Err(e)
                        .with_context(|| format!("starting {} ({})", self.role, program.display()))
                }
            }
        }
        unreachable!("the last attempt uses the default scheduling")
    }

    fn pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    pub(super) fn signal(&self, sig: i32) {
        if let Some(pid) = self.pid() {
            // SAFETY: plain kill(2) on our own child's pid.
            unsafe { libc::kill(pid as i32, sig) };
        }
    }

    /// Stops the child: SIGTERM, then SIGKILL after `grace`; always reaped.
    pub(super) fn stop(&mut self, grace: Duration) {
        let Some(mut child) = self.child.take() else {
            return;
        };
        if let (Some(cpu_s), Some(started)) = (cpu_time_s(child.id()), self.cpu.started.take()) {
            self.cpu.cpu_s += cpu_s;
            self.cpu.running_s += started.elapsed().as_secs_f64();
        }
        if let Ok(None) = child.try_wait() {
            // SAFETY: as above.
            unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
            let deadline = Instant::now() + grace;
            while Instant::now() < deadline {
                if let Ok(Some(_)) = child.try_wait() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
            let _ = child.kill();
        }
        let _ = child.wait();
    }
}

pub(super) fn process_kind_role(kind: u32) -> Option<&'static str> {
    match ProcessKind::from_wire(kind)? {
        ProcessKind::MapServer => Some("map-server"),
        ProcessKind::GlobalPlanner => Some("global-planner"),
        ProcessKind::LocalPlanner => Some("local-planner"),
        ProcessKind::Base => Some("base"),
        ProcessKind::Localizer => Some("localizer"),
        _ => None,
    }
}

/// Whether the global planner runs in the base's domain: only there does it answer every tick
/// in lockstep (across a tunnel each tick would wait a network round trip; a split run's plans
/// land at the tick they arrive).
pub(super) fn planner_beside_base(lf: &LaunchFile) -> bool {
    lf.processes["global-planner"].domain == lf.processes["base"].domain
}

/// The processes of `lf` in start order, with the arguments the launcher passes each:
/// `--namespace` always; the map and the component configuration files written into the
/// run's folder; the localizer's start; sim-base's world, start, scenario, rate and clock.
/// In lockstep the localizer answers every tick, and so does the global planner when it runs
/// in the base's domain; sim-base waits for both. Logs go to `logs`.
pub(super) fn processes(
    lf: &LaunchFile,
    namespace: &str,
    configs: &ComponentConfigs,
    logs: &Path,
) -> Vec<Managed> {
    let start = lf.scenario.start;
    let path = |p: &Path| p.to_string_lossy().into_owned();
    let wait = lf.wait.name().to_string();
    let lockstep = lf.clock == Clock::Lockstep;
    let localizing = lf.localization == Localization::Localizer;
    let tick_by_tick = lockstep && planner_beside_base(lf);
    lf.roles()
        .map(|role| {
            let spec = lf.processes[role].clone();
            let mut args = vec!["--namespace".to_string(), namespace.to_string()];
            match role {
                "map-server" => args.extend(["--map".into(), lf.map.clone()]),
                "global-planner" => {
                    args.extend(["--config".into(), path(&configs.global_planner)]);
                    if tick_by_tick {
                        args.push("--lockstep".into());
                    }
                }
                "local-planner" => {
                    args.extend([
                        "--config".into(),
                        path(&configs.local_planner),
                        "--wait".into(),
                        wait.clone(),
                    ]);
                    if lockstep {
                        args.push("--lockstep".into());
                    }
                }
                "localizer" => {
                    args.extend([
                        "--config".into(),
                        path(&configs.localizer),
                        "--start".into(),
                        format!("{},{},{}", start[0], start[1], start[2]),
                    ]);
                    if lockstep {
                        args.push("--every-tick".into());
                    }
                }
                _ if spec.is_simulated() => args.extend([
                    // the world is the map map-server serves, read from its topic
                    "--world".into(),
                    "map".into(),
                    "--start".into(),
                    format!("{},{},{}", start[0], start[1], start[2]),
                    "--scenario".into(),
                    path(&configs.scenario),
                    "--config".into(),
                    path(&configs.base),
                    "--rate".into(),
                    lf.rate.to_string(),
                    "--clock".into(),
                    lf.clock.name().into(),
                    "--time-scale".into(),
                    lf.time_scale.to_string(),
                    "--wait".into(),
                    wait.clone(),
                ]),
                _ => {}
            }
            if spec.is_simulated() && role == "base" && lockstep {
                // the run starts when the stack has planned, not when this machine got to it
                args.push("--hold-until-plan".into());
                if localizing {
                    args.push("--wait-for-localization".into());
                }
                if tick_by_tick {
                    args.push("--wait-for-planner".into());
                }
            }
            let start_arg = format!("{},{},{}", start[0], start[1], start[2]);
            args.extend(spec.args.iter().map(|a| {
                a.replace("{map}", &lf.map)
                    .replace("{start}", &start_arg)
                    .replace("{rate}", &lf.rate.to_string())
                    .replace("{time_scale}", &lf.time_scale.to_string())
            }));
            Managed {
                role,
                wanted: spec.scheduling(lf.clock),
                scheduling: Scheduling::default(),
                spec,
                args,
                child: None,
                exits: 0,
                restarts: 0,
                log: logs.join(format!("{role}.log")),
                killed_at: None,
                cpu: CpuUse::default(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_base_of_ones_own_gets_the_runs_map_start_rate_and_folder() {
        let dir = std::env::temp_dir().join(format!("zeronav-args-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("mine.toml");
        let text = "map = \"paper\"\nrate = 20.0\ntime_scale = 2.0\n\
                    [scenario]\nstart = [3.0, 3.0, 0.5]\ngoal = [28.0, 20.0]\n\
                    [processes.base]\ncommand = \"{launch_dir}/my-base\"\n\
                    args = [\"--map\", \"{map}\", \"--start\", \"{start}\", \"--hz\", \"{rate}\", \
                    \"--scale={time_scale}\", \"{unknown}\"]\nsimulated = false\n";
        let mut lf = LaunchFile::parse(text, &file).unwrap();
        // what the command line overrides is what the base gets
        lf.scenario.start = [4.0, 5.0, -1.0];
        let configs = ComponentConfigs {
            global_planner: dir.join("gp.toml"),
            local_planner: dir.join("lp.toml"),
            base: dir.join("base.toml"),
            scenario: dir.join("scenario.toml"),
            localizer: dir.join("localizer.toml"),
        };
        let procs = processes(&lf, "ns1", &configs, &dir);
        let base = procs.iter().find(|p| p.role == "base").unwrap();
        assert_eq!(base.spec.command, format!("{}/my-base", dir.display()));
        assert_eq!(
            base.args,
            [
                "--namespace",
                "ns1",
                "--map",
                "paper",
                "--start",
                "4,5,-1",
                "--hz",
                "20",
                "--scale=2",
                "{unknown}"
            ]
        );
        assert!(base.spec.takes_start());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
