//! `launch`: runs the zeronav stack from a launch file.

use anyhow::{bail, Context};
use clap::{Parser, Subcommand};
use launch::launch_file::Clock;
use launch::run::{self, Outcome, Overrides};
use std::path::PathBuf;

/// The zeronav launcher: starts map-server, global-planner, local-planner and a base,
/// supervises them, measures the control loop, and reports and draws every run.
#[derive(Parser, Debug)]
#[command(name = "launch", version)]
struct Args {
    #[command(subcommand)]
    command: Cmd,
}

// parsed once at start-up: the size of its largest variant costs nothing
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand, Debug)]
enum Cmd {
    /// Run a launch file to its end; writes DIR/report.json and DIR/run.svg.
    /// Exit 0 when the goal was reached, 3 when not, 1 on a configuration error.
    Run {
        /// The launch file (TOML), e.g. launch/paper.toml.
        file: PathBuf,
        /// Override the clock.
        #[arg(long, value_enum)]
        clock: Option<Clock>,
        /// Override the realtime time scale.
        #[arg(long)]
        time_scale: Option<f64>,
        /// Override the map.
        #[arg(long)]
        map: Option<String>,
        /// Drive another robot: a profile of launch/robots/ by name (turtlebot3_burger,
        /// turtlebot3_waffle, jackal) or a profile file; its [robot] (footprint, hardware
        /// limits) and [laser] replace the launch file's, the local planner's limits lowered
        /// to the robot's where they are higher.
        #[arg(long, value_name = "NAME|FILE")]
        robot: Option<String>,
        /// Override the start X,Y,YAW [m, m, rad].
        #[arg(long, allow_hyphen_values = true)]
        start: Option<String>,
        /// Override the goal X,Y [m].
        #[arg(long, allow_hyphen_values = true)]
        goal: Option<String>,
        /// Namespace of the run (a fresh unique one by default).
        #[arg(long)]
        namespace: Option<String>,
        /// Where the report, picture, configs and logs go.
        #[arg(long, default_value = "out/run")]
        out: PathBuf,
        /// Override the time limit [simulated s].
        #[arg(long)]
        timeout: Option<f64>,
        /// Kill PROCESS with SIGKILL at SECONDS of simulated time (repeatable), e.g.
        /// local-planner@12; a split run's tunnel is tunnel:DOMAIN, e.g. tunnel:robot@4.
        #[arg(long = "kill")]
        kills: Vec<String>,
        /// No live progress line.
        #[arg(long)]
        quiet: bool,
        /// Observe cmd_vel in the launcher even when the base reports when it received each
        /// command (cmd_receipt), and report how much later the launcher had each one
        /// (observer_lag_us): how far to trust the launcher's figures for a base that does
        /// not report.
        #[arg(long)]
        observe_commands: bool,
        /// Watch the run live in Foxglove: serve its WebSocket protocol on HOST:PORT
        /// (127.0.0.1:8765 when none is given; connect with ws://HOST:PORT).
        #[arg(long, value_name = "HOST:PORT", num_args = 0..=1,
              default_missing_value = run::DEFAULT_FOXGLOVE)]
        foxglove: Option<String>,
        /// Record the run to an MCAP file (Foxglove's views and zeronav's own messages); an
        /// existing file is never overwritten.
        #[arg(long, value_name = "FILE.mcap")]
        record: Option<PathBuf>,
        /// A split run (a launch file with [domains]): start only DOMAIN's processes and its
        /// tunnel, as on each host. The launcher of the base's domain sends the goal and
        /// writes the run's report; the others serve until it ends the run, then exit with
        /// its outcome. Every launcher needs the same --namespace.
        #[arg(long, value_name = "DOMAIN")]
        only: Option<String>,
    },
    /// Replay a recording (`launch run --record`): republish its zeronav messages into
    /// --namespace at their recorded pace, as `ros2 bag play` does. With --check, rerun the
    /// local planner on the recorded inputs instead and compare its commands with the
    /// recorded ones; on a lockstep recording, then rerun the whole run (every process, from
    /// the launch file and map it carries) and compare its run digest with the recorded one
    /// (exit 3 when anything differs).
    Replay {
        /// The recording.
        file: PathBuf,
        /// Namespace to publish into.
        #[arg(long, default_value = "replay")]
        namespace: String,
        /// Pace: 2 replays twice as fast, 0 as fast as possible.
        #[arg(long, default_value_t = 1.0)]
        time_scale: f64,
        /// Rerun the local planner on the recording and compare the commands.
        #[arg(long)]
        check: bool,
        /// With --check: rerun with this local planner configuration (a `[local_planner]`
        /// table as TOML) instead of the recorded one.
        #[arg(long, value_name = "FILE", requires = "check")]
        config: Option<PathBuf>,
    },
    /// Run a program in a network namespace of its own with only loopback up (multicast on,
    /// 224.0.0.0/4 routed to it): whatever DDS or Zenoh it starts cannot reach another
    /// machine. `launch netns -- launch run launch/ros2-base.toml` with a robot simulator
    /// started the same way inside, e.g. from one shell: `launch netns -- sh -c '...'`.
    Netns {
        /// The program and its arguments.
        #[arg(required = true, trailing_var_arg = true, allow_hyphen_values = true)]
        command: Vec<String>,
    },
    /// Experiments through the real processes: `paper` (Tables I, II, V, Fig. 8, Fig. 10),
    /// `robustness`, `clutter`, `encounters`, `sweep`. Forwards to `lab experiment`
    /// (`launch experiment --help`).
    #[command(disable_help_flag = true)]
    Experiment {
        /// `lab experiment`'s arguments.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Make a CA and a certificate per host for the tunnels' mutual TLS, e.g. `launch certs
    /// certs/ --hosts robot,server --address server=10.0.0.2`, and print the launch file's
    /// lines. Forwards to `zeronav-tunnel certs` (`launch certs --help`).
    #[command(disable_help_flag = true)]
    Certs {
        /// `zeronav-tunnel certs`'s arguments.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Benchmarks: `latency`, the control loop's round trip through each waiting strategy,
    /// a Unix socket, a 1M-cell grid, DDS, Zenoh and the real stack, side by side. Forwards to
    /// `lab bench` (`launch bench --help`).
    #[command(disable_help_flag = true)]
    Bench {
        /// `lab bench`'s arguments.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
}

fn main() {
    shared_types::cli::init_logging();
    let args = Args::parse();
    shared_types::cli::exit("launch", run(args));
}

fn numbers(text: &str, what: &str, n: &[usize]) -> anyhow::Result<Vec<f64>> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("{what} must be comma-separated numbers, got {text:?}"))?;
    if !n.contains(&v.len()) || v.iter().any(|x| !x.is_finite()) {
        bail!("{what} takes {n:?} finite numbers, got {text:?}");
    }
    Ok(v)
}

/// Runs `lab SUBCOMMAND ARGS` (the lab binary beside this one) and exits with its status: the
/// experiments and benchmarks live in the lab, which links every planner's library.
fn forward_to_lab(subcommand: &str, args: &[String]) -> anyhow::Result<i32> {
    forward("lab", subcommand, args)
}

/// Runs `PROGRAM SUBCOMMAND ARGS` (a binary of the stack beside this one) and exits with its
/// status.
fn forward(program: &str, subcommand: &str, args: &[String]) -> anyhow::Result<i32> {
    let exe = run::resolve(program);
    let status = std::process::Command::new(&exe)
        .arg(subcommand)
        .args(args)
        .status()
        .with_context(|| {
            format!(
                "starting {} (built with the stack: cargo build --release --workspace --bins)",
                exe.display()
            )
        })?;
    Ok(status.code().unwrap_or(1))
}

fn run(args: Args) -> anyhow::Result<i32> {
    match args.command {
        Cmd::Netns { command } => {
            let status = launch::netns::isolated(&command[0], &command[1..])
                .status()
                .context("starting unshare (util-linux) to make the network namespace")?;
            Ok(status.code().unwrap_or(1))
        }
        Cmd::Replay {
            file,
            namespace,
            time_scale,
            check,
            config,
        } => {
            // the viewer links the MCAP reader and the Foxglove SDK; the launcher does not
            let mut viewer = std::process::Command::new(run::resolve("viewer"));
            viewer.args(["--namespace", &namespace]);
            if check {
                viewer.arg("check").arg(&file);
                if let Some(c) = &config {
                    viewer.arg("--config").arg(c);
                }
            } else {
                viewer
                    .arg("replay")
                    .arg(&file)
                    .args(["--time-scale", &time_scale.to_string()]);
            }
            let status = viewer.status().context("starting the viewer")?;
            let code = status.code().unwrap_or(1);
            if !check || config.is_some() || code == 1 {
                return Ok(code);
            }
            // a lockstep recording: the whole run again, every process, digests compared
            let work = std::env::temp_dir().join(format!(
                "zeronav-rerun-{}-{}",
                std::process::id(),
                file.file_stem()
                    .map_or_else(String::new, |s| s.to_string_lossy().into())
            ));
            let _ = std::fs::remove_dir_all(&work);
            let whole = launch::rerun::rerun(&file, &run::resolve("viewer"), &work)?;
            match whole {
                Some(w) if w.identical() => {
                    println!("{w}");
                    let _ = std::fs::remove_dir_all(&work);
                    Ok(code)
                }
                Some(w) => {
                    println!("{w}\n  the rerun's report and logs: {}", work.display());
                    Ok(3)
                }
                None => {
                    println!(
                        "whole run: not rerun (the recording carries no lockstep launch file)"
                    );
                    Ok(code)
                }
            }
        }
        Cmd::Experiment { args } => forward_to_lab("experiment", &args),
        Cmd::Bench { args } => forward_to_lab("bench", &args),
        // the tunnel's crate is the one that links the TLS stack
        Cmd::Certs { args } => forward("zeronav-tunnel", "certs", &args),
        Cmd::Run {
            file,
            clock,
            time_scale,
            map,
            robot,
            start,
            goal,
            namespace,
            out,
            timeout,
            kills,
            quiet,
            observe_commands,
            foxglove,
            record,
            only,
        } => {
            let mut o = Overrides {
                only,
                clock,
                time_scale,
                map,
                namespace,
                timeout,
                quiet,
                observe_commands,
                viewer: run::ViewerOptions { foxglove, record },
                ..Overrides::default()
            };
            if let Some(s) = start {
                let v = numbers(&s, "--start", &[2, 3])?;
                o.start = Some([v[0], v[1], v.get(2).copied().unwrap_or(0.0)]);
            }
            if let Some(g) = goal {
                let v = numbers(&g, "--goal", &[2])?;
                o.goal = Some([v[0], v[1]]);
            }
            for k in kills {
                let Some((p, s)) = k.split_once('@') else {
                    bail!("--kill takes PROCESS@SECONDS, got {k:?}")
                };
                let s: f64 = s
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite() && *v >= 0.0)
                    .with_context(|| format!("--kill {k}: SECONDS must be a number >= 0"))?;
                o.kills.push((p.to_string(), s));
            }
            let mut lf = launch::launch_file::LaunchFile::load(&file)?;
            if let Some(name) = robot {
                let profile = launch::launch_file::LaunchFile::robot_profile_path(&name, &file)
                    .map_err(anyhow::Error::msg)?;
                lf = lf.with_robot_profile(&profile)?;
            }
            if !run::holds_the_base(&lf, &o) {
                let served = run::serve(&lf, &o, &out)?;
                let outcome = served
                    .outcome
                    .as_deref()
                    .unwrap_or("interrupted before the end");
                println!("served domain     {}", o.only.as_deref().unwrap_or(""));
                println!("outcome           {outcome} (as the base's launcher announced it)");
                println!("report            {}", out.join("report.json").display());
                return Ok(if served.outcome.as_deref() == Some("reached") {
                    0
                } else {
                    3
                });
            }
            let result = run::run_launch_file(&lf, &o, &out)?;
            print!("{}", run::summary(&result.report, &result.svg));
            if let Some(r) = &o.viewer.record {
                println!("  recording  {}", r.display());
            }
            Ok(if result.outcome == Outcome::Reached {
                0
            } else {
                3
            })
        }
    }
}
