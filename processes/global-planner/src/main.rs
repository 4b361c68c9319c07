//! `global-planner`: plan on a map from the command line, run MovingAI scenarios, print the
//! paper's tables, or (no subcommand) run as the stack's global planner process.

mod cli;
mod node;

use clap::{Parser, Subcommand};
use cli::SearchOptions;
use global_planner::GlobalPlannerConfig;
use std::path::PathBuf;

/// The global planner: the paper's traditional and improved A* on occupancy grids.
///
/// Without a subcommand it runs as the stack's process: it subscribes to map, goal, odom and
/// status, and publishes a plan on every new goal, map change, and when the local planner
/// reports that it is blocked.
#[derive(Parser, Debug)]
#[command(name = "global-planner", version)]
struct Args {
    #[command(subcommand)]
    command: Option<Command>,
    /// Namespace of the topics (process mode).
    #[arg(long, default_value = "default")]
    namespace: String,
    /// TOML file with the planner's parameters (the `[global_planner]` table of a launch
    /// file); defaults from the paper otherwise.
    #[arg(long)]
    config: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Plan one path; prints one JSON line (exit 0 found, 2 unreachable, 1 bad input).
    Plan {
        /// Map: ROS YAML, MovingAI .map, or `paper`.
        #[arg(long)]
        map: String,
        /// Start X,Y in the map frame [m].
        #[arg(long, allow_hyphen_values = true)]
        start: String,
        /// Goal X,Y in the map frame [m].
        #[arg(long, allow_hyphen_values = true)]
        goal: String,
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
        /// Map: ROS YAML, MovingAI .map, or `paper`.
        #[arg(long)]
        map: String,
        /// Start X,Y [m].
        #[arg(long, allow_hyphen_values = true)]
        start: String,
        /// Goal X,Y [m].
        #[arg(long, allow_hyphen_values = true)]
        goal: String,
        /// Inflation radius [m].
        #[arg(long, default_value_t = 0.0)]
        inflation: f64,
    },
}

fn main() {
    shared_types::cli::init_logging();
    let args = Args::parse();
    shared_types::cli::exit("global-planner", run(args));
}

fn run(args: Args) -> anyhow::Result<i32> {
    match args.command {
        None => {
            let config = match &args.config {
                Some(path) => shared_types::config::load(path)?,
                None => GlobalPlannerConfig::default(),
            };
            node::run(&args.namespace, config)?;
            Ok(0)
        }
        Some(Command::Plan {
            map,
            start,
            goal,
            search,
            json,
        }) => cli::plan(&map, &start, &goal, &search, json),
        Some(Command::Scen {
            map,
            scen,
            search,
            min_bucket,
            max_bucket,
            every,
            json,
        }) => cli::run_scen(&map, &scen, &search, min_bucket, max_bucket, every, json),
        Some(Command::Compare {
            map,
            start,
            goal,
            inflation,
        }) => cli::compare(&map, &start, &goal, inflation),
    }
}
