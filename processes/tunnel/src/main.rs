//! `zeronav-tunnel`: one domain's end of a tunnel (see the library's documentation).

use clap::Parser;
use shared_types::ipc::{Domain, Endpoints, DOMAIN_ENV};
use std::path::PathBuf;
use std::time::Duration;
use tunnel::bench;
use tunnel::tunnel::{run, TunnelOptions};

/// Carries the topics of one zeronav domain to the tunnels of other domains (other hosts)
/// over Zenoh, both ways, with iceoryx2's own tunnel. Peer mode with only the endpoints
/// given: no multicast or gossip scouting, so nothing reaches any other address. Prints
/// `ready` on stdout once the session is open; SIGINT or SIGTERM stops it.
#[derive(Parser, Debug)]
#[command(
    name = "zeronav-tunnel",
    version,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
struct Args {
    #[command(subcommand)]
    bench: Option<Bench>,
    /// Namespace of the topics.
    #[arg(long, default_value = "default")]
    namespace: String,
    /// The domain whose end this is (the launcher sets ZERONAV_DOMAIN for it).
    #[arg(long, env = DOMAIN_ENV)]
    domain: Option<String>,
    /// Accept peers here: tcp/ADDRESS:PORT (repeatable), e.g. tcp/127.0.0.1:7447.
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
    /// Reach out to a peer here, retrying until it is up (repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    connect: Vec<String>,
    /// A topic that crosses (repeatable): map, goal, plan, status, odom, ...
    #[arg(long = "topic", value_name = "TOPIC", required = true)]
    topics: Vec<String>,
    /// Send a stream at most HZ times a second, each time its newest message
    /// (repeatable), e.g. odom=10: the far side gets the latest pose without the tunnel
    /// waking for every tick. Only streams (odom, scan, truth, obstacles, trajectories).
    #[arg(long = "max-rate", value_name = "TOPIC=HZ", value_parser = topic_rate)]
    max_rates: Vec<(String, f64)>,
    /// Write what crossed (JSON) to this file, every second and at the end.
    #[arg(long, value_name = "FILE")]
    stats: Option<PathBuf>,
    /// How often to look for services that appeared on either side once every crossing
    /// topic is bridged (every 100 ms before) [ms]. A look lists every service of the domain,
    /// which takes milliseconds of CPU.
    #[arg(long, default_value_t = 2000)]
    discovery_ms: u64,
    /// How every thread of the tunnel is scheduled. `idle` (SCHED_IDLE, the default): it
    /// runs only on a CPU nothing else wants, so it never delays the control loop whose
    /// messages it forwards, but on a saturated machine it waits; `nice`: the normal
    /// scheduler at niceness 10, for a machine that is always busy (a lockstep run).
    #[arg(long, value_enum, default_value_t = Scheduling::Idle)]
    scheduling: Scheduling,
}

/// `launch bench latency`'s `zenoh` case (inside a loopback-only namespace).
#[derive(clap::Subcommand, Debug)]
enum Bench {
    /// The base-like side: prints what it measured as JSON.
    #[command(name = "bench-ping", hide = true)]
    Ping {
        #[arg(long)]
        ticks: u64,
        #[arg(long)]
        rate: f64,
        #[arg(long, default_value_t = 20)]
        warmup: u64,
    },
    /// The planner-like side.
    #[command(name = "bench-echo", hide = true)]
    Echo,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Scheduling {
    Idle,
    Nice,
}

/// Schedules this thread, and so every thread it starts, as asked.
fn schedule(how: Scheduling) -> std::io::Result<()> {
    // SAFETY: plain syscalls on the calling thread (pid 0) with valid arguments.
    let failed = unsafe {
        match how {
            Scheduling::Idle => {
                let param = libc::sched_param { sched_priority: 0 };
                libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) != 0
            }
            Scheduling::Nice => libc::setpriority(libc::PRIO_PROCESS, 0, 10) != 0,
        }
    };
    if failed {
        Err(std::io::Error::last_os_error())
    } else {
        Ok(())
    }
}

fn main() {
    let args = Args::parse();
    // a benchmark's sessions say nothing but errors; a tunnel's warnings (a peer it cannot
    // reach) belong in its log
    shared_types::cli::init_logging_filtered(if args.bench.is_some() {
        "info,zenoh=error,zenoh_transport=error"
    } else {
        "info,zenoh=warn,zenoh_transport=warn"
    });
    match args.bench {
        Some(Bench::Echo) => shared_types::cli::exit("zeronav-tunnel", bench::echo().map(|()| 0)),
        Some(Bench::Ping {
            ticks,
            rate,
            warmup,
        }) => {
            let measured = std::env::current_exe()
                .map_err(anyhow::Error::from)
                .and_then(|exe| bench::ping(&exe, ticks, rate, warmup))
                .and_then(|r| Ok(serde_json::to_string(&r)?))
                .map(|json| {
                    println!("{json}");
                    0
                });
            shared_types::cli::exit("zeronav-tunnel", measured)
        }
        None => {}
    }
    // before Zenoh starts its threads, which inherit it
    if let Err(e) = schedule(args.scheduling) {
        tracing::warn!(
            "running at the normal priority ({:?} refused: {e})",
            args.scheduling
        );
    }
    shared_types::cli::exit("zeronav-tunnel", options(args).and_then(|o| run(&o)));
}

/// `TOPIC=HZ`.
fn topic_rate(s: &str) -> Result<(String, f64), String> {
    let (topic, hz) = s
        .split_once('=')
        .ok_or_else(|| format!("{s:?}: expected TOPIC=HZ, e.g. odom=10"))?;
    let hz: f64 = hz
        .parse()
        .map_err(|_| format!("{s:?}: {hz:?} is not a number of Hz"))?;
    Ok((topic.to_string(), hz))
}

fn options(args: Args) -> anyhow::Result<TunnelOptions> {
    let domain = match args.domain.as_deref() {
        Some(name) if !name.is_empty() => Domain::named(name)?,
        _ => Domain::default(),
    };
    Ok(TunnelOptions {
        namespace: args.namespace,
        domain,
        endpoints: Endpoints {
            listen: args.listen,
            connect: args.connect,
        },
        topics: args.topics,
        max_rates: args.max_rates,
        stats: args.stats,
        discovery_period: Duration::from_millis(args.discovery_ms.max(1)),
    })
}
