//! `lab`: zeronav's experiments and benchmarks, on the libraries of every planner and the
//! launcher's runner: the paper's results reproduced, the sweeps, the robustness sets, the
//! control loop's latency benchmark, and the global planner's offline commands on map files.
//! `launch experiment ...` and `launch bench ...` forward here.

use anyhow::bail;
use clap::{Parser, Subcommand};
use lab::planner::{self, SearchOptions};
use std::path::PathBuf;

/// zeronav's lab: experiments through the real processes, benchmarks, and the global
/// planner on map files.
#[derive(Parser, Debug)]
#[command(name = "lab", version)]
struct Args {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Benchmarks: `lab bench latency` measures the control loop's round trip through each
    /// waiting strategy, a Unix socket, a 1M-cell grid, and the real stack (scheduled normally,
    /// then with the base and the local planner at SCHED_FIFO 10 on CPUs 0 and 1), side by
    /// side; and, beside the stack, the machine's own stalls and timer lateness on each CPU.
    Bench {
        /// Which benchmark (only `latency`).
        which: String,
        /// Round trips counted per case (the transport cases run in 4 interleaved rounds, each
        /// after 20 uncounted warm-up ticks).
        #[arg(long, default_value_t = 2000)]
        ticks: u64,
        /// Rate of the exchange [Hz].
        #[arg(long, default_value_t = 200.0)]
        rate: f64,
        /// One JSON line.
        #[arg(long)]
        json: bool,
        /// The folder with paper.toml.
        #[arg(long, default_value = "launch")]
        launch_dir: PathBuf,
    },
    /// (internal) `bench latency`'s stack_ros2 case, inside its network namespace.
    #[command(hide = true)]
    BenchStackRos2 {
        #[arg(long)]
        ticks: u64,
        #[arg(long)]
        rate: f64,
        #[arg(long)]
        launch_dir: PathBuf,
    },
    /// (internal) the planner-like side of `bench latency`.
    #[command(hide = true)]
    BenchPeer {
        #[arg(long)]
        namespace: Option<String>,
        #[arg(long, default_value = "block")]
        strategy: shared_types::ipc::WaitStrategy,
        #[arg(long, default_value_t = 0)]
        ticks: u64,
        #[arg(long)]
        uds: Option<PathBuf>,
        #[arg(long)]
        grid: bool,
    },
    /// Reproduce the paper's results through the real processes (lockstep) and print them
    /// beside the paper's numbers: Tables I, II, V, Fig. 8 and Fig. 10.
    ///
    /// `robustness` runs the paper scenario with a box parked every 1.5 m along its path in
    /// turn, and on each map random start/goal pairs, with and without a box parked on each
    /// path; it prints the reached rate of each set and how every other run ended.
    ///
    /// `clutter` drives a Jackal-sized rectangle (0.42 x 0.33 m, 2 m/s) and the circle around
    /// it (0.27 m) through cluttered fields made as the BARN benchmark makes them (--pairs
    /// worlds, alias --worlds, from --seed), each kept only when the global planner finds a
    /// way through, and scores each run with BARN's metric; clutter.json, the maps and a box
    /// plot (--robot rectangle or circle: one of them).
    ///
    /// `encounters` has a person who never yields meet the robot in aisles 1.2 to 3.0 m wide
    /// (head-on, crossing at a junction, walking ahead of it; 0.3 to 1.2 m/s; with and
    /// without a cart where they meet), each once more without the person: per encounter
    /// whether the aisle leaves the robot room to get out of the way, the collision and its
    /// blame, the time lost and the least gap; encounters.json and a box plot (--quick: ten).
    ///
    /// `sweep` puts Tables I and II to many problems on every shipped map (or --maps): per map
    /// and pooled, the median improved/traditional ratios with 95 % bootstrap intervals, each
    /// claim marked holds / does not hold / inconclusive; sweep.json and a box plot per ratio.
    Experiment {
        /// Which experiment: `paper`, `robustness`, `clutter`, `encounters` or `sweep`.
        which: String,
        /// Where results.json and the SVGs go.
        #[arg(long, default_value = "out/experiment")]
        out: PathBuf,
        /// The folder with paper.toml and paper-dynamic.toml.
        #[arg(long, default_value = "launch")]
        launch_dir: PathBuf,
        /// robustness: the ROS maps to draw pairs on (default: depot and tb3_sandbox);
        /// sweep: MovingAI .map files (their .map.scen beside them) and ROS .yaml maps
        /// (default: every map under tests/data).
        #[arg(long, num_args = 1..)]
        maps: Vec<PathBuf>,
        /// robustness and sweep: start/goal pairs (problems) per map; clutter: worlds.
        #[arg(long, visible_alias = "worlds", default_value_t = 20)]
        pairs: usize,
        /// clutter: only this robot (`rectangle` or `circle`); both by default.
        #[arg(long)]
        robot: Option<String>,
        /// robustness, clutter and sweep: the seed the pairs (worlds) are drawn with.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// sweep: 3 problems per map; encounters: ten encounters; for a check that it runs.
        #[arg(long)]
        quick: bool,
        /// robustness: the base's odometry drifts as a real wheel base's (2 % on the
        /// wheels' travel, 5 % on their rotation, 0.005 rad/s of heading drift, per-tick
        /// noise) and the localizer puts the robot on the map; without it the odometry is
        /// taken as the map.
        #[arg(long)]
        drifting_odometry: bool,
    },
    // the global planner's offline commands
    /// Plan one path; prints one JSON line (exit 0 found, 2 unreachable, 1 bad input).
    Plan {
        #[command(flatten)]
        problem: Problem,
        #[command(flatten)]
        search: SearchOptions,
        /// One JSON line (the default output is the same JSON, pretty-printed).
        #[arg(long)]
        json: bool,
    },
    /// Run every problem of a MovingAI scenario file and compare with its optimal lengths.
    Scen {
        /// The .map file.
        #[arg(long)]
        map: PathBuf,
        /// The .map.scen file (version 1 or 1.0).
        #[arg(long)]
        scen: PathBuf,
        #[command(flatten)]
        search: SearchOptions,
        /// Only problems in buckets >= N.
        #[arg(long, default_value_t = 0)]
        min_bucket: u32,
        /// Only problems in buckets <= N.
        #[arg(long)]
        max_bucket: Option<u32>,
        /// Only every K-th problem (a sample of a large file).
        #[arg(long, default_value_t = 1)]
        every: usize,
        /// One JSON line.
        #[arg(long)]
        json: bool,
    },
    /// Print the paper's Table I (traditional vs improved A*) and Table II (before vs after
    /// path optimisation) for one problem.
    Compare {
        #[command(flatten)]
        problem: Problem,
        /// Inflation radius [m].
        #[arg(long, default_value_t = 0.0)]
        inflation: f64,
    },
}

/// One planning problem on a map file.
#[derive(clap::Args, Debug)]
struct Problem {
    /// Map: ROS YAML, MovingAI .map, or `paper`.
    #[arg(long)]
    map: String,
    /// Start X,Y in the map frame [m].
    #[arg(long, allow_hyphen_values = true)]
    start: String,
    /// Goal X,Y in the map frame [m].
    #[arg(long, allow_hyphen_values = true)]
    goal: String,
}

fn main() {
    shared_types::cli::init_logging();
    let args = Args::parse();
    shared_types::cli::exit("lab", run(args));
}

fn run(args: Args) -> anyhow::Result<i32> {
    match args.command {
        Cmd::Bench {
            which,
            ticks,
            rate,
            json,
            launch_dir,
        } => {
            if which != "latency" {
                bail!("unknown benchmark {which:?}; the benchmarks are: latency");
            }
            let v = lab::bench::latency(&launch_dir, ticks, rate)?;
            if json {
                println!("{v}");
            } else {
                print!("{}", lab::bench::table(&v));
            }
            Ok(0)
        }
        Cmd::BenchStackRos2 {
            ticks,
            rate,
            launch_dir,
        } => {
            let v = lab::bench::stack_ros2_inside(&launch_dir, ticks, rate)?;
            println!("{v}");
            Ok(0)
        }
        Cmd::BenchPeer {
            namespace,
            strategy,
            ticks,
            uds,
            grid,
        } => {
            match (uds, namespace) {
                (Some(path), _) => lab::bench::peer_uds(&path, grid)?,
                (None, Some(ns)) => lab::bench::peer_ipc(&ns, strategy, ticks, grid)?,
                (None, None) => bail!("bench-peer needs --uds or --namespace"),
            }
            Ok(0)
        }
        Cmd::Experiment {
            which,
            out,
            launch_dir,
            maps,
            pairs,
            seed,
            quick,
            robot,
            drifting_odometry,
        } => {
            match which.as_str() {
                "paper" => print!("{}", lab::experiment::paper(&launch_dir, &out)?),
                "robustness" => {
                    let maps = if maps.is_empty() {
                        ["depot/depot.yaml", "tb3_sandbox/tb3_sandbox.yaml"]
                            .map(|m| PathBuf::from("tests/data/ros-maps").join(m))
                            .to_vec()
                    } else {
                        maps
                    };
                    let sets = lab::experiment::robustness(
                        &launch_dir,
                        &maps,
                        pairs,
                        seed,
                        drifting_odometry,
                        &out,
                    )?;
                    print!("{}", lab::experiment::robustness_table(&sets));
                }
                "clutter" => {
                    let base = launch::launch_file::LaunchFile::load(&launch_dir.join("paper.toml"))?
                        .with_odometry_as_map();
                    let robots = lab::clutter::ClutterRobot::named(robot.as_deref())?;
                    let runs = lab::clutter::experiment(&base, &robots, pairs, seed, &out)?;
                    print!("{}", lab::clutter::clutter_table(&runs));
                    println!("results: {}", out.join("clutter.json").display());
                }
                "encounters" => {
                    let base = launch::launch_file::LaunchFile::load(&launch_dir.join("paper.toml"))?
                        .with_odometry_as_map();
                    let (runs, left_out) = lab::encounters::experiment(&base, quick, &out)?;
                    print!("{}", lab::encounters::encounters_table(&runs, &left_out));
                    println!("results: {}", out.join("encounters.json").display());
                }
                "sweep" => {
                    let maps = if maps.is_empty() {
                        lab::sweep::default_maps(std::path::Path::new("tests/data"))?
                    } else {
                        maps
                    };
                    let pairs = if quick { 3 } else { pairs };
                    let started = std::time::Instant::now();
                    let opts = lab::sweep::SweepOptions {
                        maps,
                        pairs,
                        seed,
                        quick,
                    };
                    print!("{}", lab::sweep::sweep(&launch_dir, &opts, &out)?);
                    println!("  ({:.1} s)", started.elapsed().as_secs_f64());
                }
                _ => bail!(
                    "unknown experiment {which:?}; the experiments are: paper, robustness, clutter, encounters, sweep"
                ),
            }
            Ok(0)
        }
        Cmd::Plan {
            problem: p,
            search,
            json,
        } => planner::plan(&p.map, &p.start, &p.goal, &search, json),
        Cmd::Scen {
            map,
            scen,
            search,
            min_bucket,
            max_bucket,
            every,
            json,
        } => planner::run_scen(&map, &scen, &search, min_bucket, max_bucket, every, json),
        Cmd::Compare {
            problem: p,
            inflation,
        } => planner::compare(&p.map, &p.start, &p.goal, inflation),
    }
}
