//! `global-planner`: the stack's global planner process. The offline commands that plan on
//! map files (`plan`, `scen`, `compare`) are the lab's (`lab plan --help`): the planner reads
//! its map from the `map` topic and links no map loader.

mod node;

use clap::Parser;
use global_planner::GlobalPlannerConfig;
use std::path::PathBuf;

/// The global planner: the paper's traditional and improved A* on occupancy grids.
///
/// It subscribes to map, goal, odom and status, and publishes a plan on every new goal, map
/// change, and when the local planner reports that it is blocked. To plan on a map file from
/// the command line, see `lab plan`, `lab scen` and `lab compare`.
#[derive(Parser, Debug)]
#[command(name = "global-planner", version)]
struct Args {
    /// Namespace of the topics.
    #[arg(long, default_value = "default")]
    namespace: String,
    /// TOML file with the planner's parameters (the `[global_planner]` table of a launch
    /// file); defaults from the paper otherwise.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Take the inputs in tick by tick, each once the local planner's command for it is out,
    /// and answer every tick on `planned_tick` (a lockstep base waits for the answer before
    /// its next tick, so every plan lands at the same tick in every run). The launcher passes
    /// it under the lockstep clock.
    #[arg(long)]
    lockstep: bool,
}

fn main() {
    shared_types::cli::init_logging();
    let args = Args::parse();
    shared_types::cli::exit("global-planner", run(args));
}

fn run(args: Args) -> anyhow::Result<i32> {
    let config = match &args.config {
        Some(path) => shared_types::config::load(path)?,
        None => GlobalPlannerConfig::default(),
    };
    node::run(
        &args.namespace,
        config,
        node::Options {
            lockstep: args.lockstep,
        },
    )?;
    Ok(0)
}
