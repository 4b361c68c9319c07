//! `viewer`: watch a namespace live in Foxglove and/or record it as MCAP; replay a recording.

use clap::Parser;
use shared_types::ipc::Node;
use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// The viewer: every topic of a namespace, live in Foxglove and/or recorded as MCAP.
///
/// Samples map, goal, odom, scan, plan, raw_plan, cmd_vel, cmd_receipt, status, truth and
/// obstacles of zeronav/<namespace>/... every --period-ms, never asking to be notified, and
/// logs each as Foxglove's well-known schemas (/map foxglove.Grid, /scan foxglove.LaserScan,
/// /odom and /goal foxglove.PoseInFrame, /tf map -> odom -> base_link (REP-105; map -> odom
/// the localization's), /plan, /plan/raw and /particles foxglove.PosesInFrame, /obstacles foxglove.SceneUpdate, /log foxglove.Log, /cmd_vel and
/// /latency as JSON) and, in a recording, as its own bytes on /zeronav/<topic>. Prints
/// `ready` on stdout once subscribed. SIGINT or SIGTERM finishes the recording.
#[derive(Parser, Debug)]
#[command(name = "viewer", version)]
struct Args {
    #[command(subcommand)]
    command: Option<Cmd>,
    /// Namespace of the topics.
    #[arg(long, default_value = "default", global = true)]
    namespace: String,
    /// Serve Foxglove's WebSocket protocol on this address (connect with ws://HOST:PORT).
    /// Loopback unless you name another address on purpose.
    #[arg(long, value_name = "HOST:PORT")]
    foxglove: Option<SocketAddr>,
    /// Record to this MCAP file (zstd chunks); an existing file is never overwritten.
    #[arg(long, value_name = "FILE.mcap")]
    record: Option<PathBuf>,
    /// Attach this file to the recording (repeatable): the launcher attaches the run's
    /// component configurations, which `check` needs.
    #[arg(long, value_name = "FILE")]
    attach: Vec<PathBuf>,
    /// The local planner's configuration (its `[local_planner]` table as TOML), whose
    /// numeric parameters Foxglove's parameters panel lists and changes live, and whose
    /// footprint `/footprint` draws (defaults without it).
    #[arg(long, value_name = "FILE")]
    local_planner_config: Option<PathBuf>,
    /// How often to look at the topics [ms].
    #[arg(long, default_value_t = 10)]
    period_ms: u64,
}

#[derive(clap::Subcommand, Debug)]
enum Cmd {
    /// Rerun the local planner on a recording's inputs (map, plan, scans, odometry, at the
    /// times the planner received them) and compare each command with the recorded one.
    /// Exit 0 when every command is identical, 3 when any differs.
    Check {
        /// The recording (made by `launch run --record`).
        file: PathBuf,
        /// Rerun with this local planner configuration (a `[local_planner]` table as TOML)
        /// instead of the recorded one: which commands a change of parameters changes.
        #[arg(long, value_name = "FILE")]
        config: Option<PathBuf>,
    },
    /// Write a recording's attachments (the run's configurations, its launch file and map)
    /// into a folder, and `truth.json`: the recorded ground truth's tick and run digest, one
    /// per recorded tick, what `launch replay --check` compares a whole rerun with.
    Unpack {
        /// The recording.
        file: PathBuf,
        /// The folder to write into (made when missing).
        #[arg(long)]
        into: PathBuf,
    },
    /// Republish a recording's zeronav messages into --namespace at their recorded pace.
    Replay {
        /// The recording.
        file: PathBuf,
        /// Pace: 2 replays twice as fast; 0 as fast as possible.
        #[arg(long, default_value_t = 1.0)]
        time_scale: f64,
    },
}

fn main() {
    shared_types::cli::init_logging();
    let args = Args::parse();
    shared_types::cli::exit("viewer", run(args));
}

fn run(args: Args) -> anyhow::Result<i32> {
    match args.command {
        Some(Cmd::Replay { file, time_scale }) => {
            viewer::replay::replay(&file, &args.namespace, time_scale)?;
            Ok(0)
        }
        Some(Cmd::Unpack { file, into }) => {
            let n = viewer::replay::unpack(&file, &into)?;
            println!("{n} attachments and truth.json in {}", into.display());
            Ok(0)
        }
        Some(Cmd::Check { file, config }) => {
            let report = viewer::check::check(&file, config.as_deref())?;
            print!("{report}");
            Ok(if report.identical() { 0 } else { 3 })
        }
        None => view(&args),
    }
}

fn view(args: &Args) -> anyhow::Result<i32> {
    use anyhow::Context as _;
    if args.foxglove.is_none() && args.record.is_none() {
        anyhow::bail!("nothing to do: give --foxglove HOST:PORT, --record FILE.mcap or both");
    }
    if args.period_ms == 0 {
        anyhow::bail!("--period-ms 0: the viewer samples; give a period of 1 ms or more");
    }
    let ctx = foxglove::Context::new();
    let recorder = match &args.record {
        Some(path) => {
            let options = foxglove::McapWriteOptions::new()
                .compression(Some(foxglove::McapCompression::Zstd))
                .chunk_size(Some(viewer::node::CHUNK_BYTES));
            Some(
                ctx.mcap_writer_with_options(options)
                    .create_new_buffered_file(path)
                    .with_context(|| format!("--record {}", path.display()))?,
            )
        }
        None => None,
    };
    if let Some(r) = &recorder {
        for path in &args.attach {
            let data =
                std::fs::read(path).with_context(|| format!("--attach {}", path.display()))?;
            let name = path
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into());
            r.attach(&foxglove::McapAttachment {
                log_time: 0,
                create_time: 0,
                name,
                media_type: "application/toml".into(),
                data: data.into(),
            })
            .with_context(|| format!("attaching {}", path.display()))?;
        }
    }
    let (listener, client_events) = viewer::live::ClientListener::new();
    let planner_config: local_planner::LocalPlannerConfig = match &args.local_planner_config {
        Some(p) => shared_types::config::load(p)?,
        None => Default::default(),
    };
    // the robot as the local planner sees it: its polygon, or the circle of its radius
    let outline = shared_types::footprint::Footprint::from_spec(
        "local_planner.footprint",
        planner_config.robot_radius,
        &planner_config.footprint,
    )?
    .outline(shared_types::messages::Pose2D::new(0.0, 0.0, 0.0));
    let parameters = viewer::live::LocalPlannerParameters::new(planner_config, &listener);
    let server = match args.foxglove {
        Some(addr) => Some(
            ctx.websocket_server()
                .name(format!("zeronav {}", args.namespace))
                .bind(addr.ip().to_string(), addr.port())
                // a goal clicked in the 3D panel comes back on /goal; a subscription is
                // answered with the latest map, goal and plans
                .capabilities([
                    foxglove::websocket::Capability::ClientPublish,
                    foxglove::websocket::Capability::Parameters,
                ])
                .parameter_handler(Arc::new(parameters))
                .supported_encodings(["json"])
                .listener(Arc::new(listener))
                // zeronav's own bytes are for recordings, not for the app
                .channel_filter_fn(|c| !c.topic().starts_with(viewer::recording::PREFIX))
                .start_blocking()
                .with_context(|| format!("--foxglove {addr}"))?,
        ),
        None => None,
    };
    let node = Node::new(&args.namespace, "viewer")?;
    let client_events = server.is_some().then_some(client_events);
    let mut viewer = viewer::node::Viewer::new(&node, &ctx, client_events)?.with_footprint(outline);
    if let Some(s) = &server {
        tracing::info!(
            "Foxglove: open a connection to ws://{}:{}",
            args.foxglove
                .map_or_else(String::new, |a| a.ip().to_string()),
            s.port()
        );
    }
    if let Some(p) = &args.record {
        tracing::info!("recording to {}", p.display());
    }
    println!("ready");
    std::io::stdout().flush()?;
    let period = Duration::from_millis(args.period_ms);
    let mut flush = || -> anyhow::Result<()> {
        if let Some(r) = &recorder {
            r.flush().context("writing the recording")?;
        }
        Ok(())
    };
    let result = viewer.run(period, &mut flush);
    tracing::info!("{}", viewer.summary());
    if let Some(r) = recorder {
        r.close().context("finishing the recording")?;
    }
    if let Some(s) = server {
        s.stop().wait_blocking();
    }
    result?;
    Ok(0)
}
