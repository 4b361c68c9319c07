//! `zeronav-tunnel`: one domain's end of a tunnel (see the library's documentation).

use clap::Parser;
use shared_types::ipc::{Domain, Endpoints, DOMAIN_ENV};
use std::path::PathBuf;
use std::time::Duration;
use tunnel::bench;
use tunnel::certs::{self, Host};
use tunnel::endpoints::Security;
use tunnel::refusals::Refusals;
use tunnel::tls::TlsFiles;
use tunnel::tunnel::{run, TunnelOptions};

/// Carries the topics of one zeronav domain to the tunnels of other domains (other hosts)
/// over Zenoh, both ways, with iceoryx2's own tunnel. Peer mode with only the endpoints
/// given: no multicast or gossip scouting, so nothing reaches any other address. With
/// --tls-ca, --tls-cert and --tls-key, every link is mutual TLS: a peer gets in only with a
/// certificate signed by the CA (`zeronav-tunnel certs` makes them). What comes in is
/// checked: only the --inbound topics, only messages that pass the contract's checks.
/// Prints `ready` on stdout once the session is open; SIGINT or SIGTERM stops it.
#[derive(Parser, Debug)]
#[command(
    name = "zeronav-tunnel",
    version,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
struct Args {
    #[command(subcommand)]
    command: Option<Subcommand>,
    /// Namespace of the topics.
    #[arg(long, default_value = "default")]
    namespace: String,
    /// The domain whose end this is (the launcher sets ZERONAV_DOMAIN for it).
    #[arg(long, env = DOMAIN_ENV)]
    domain: Option<String>,
    /// Accept peers here: tls/ADDRESS:PORT or tcp/ADDRESS:PORT (repeatable), e.g.
    /// tls/127.0.0.1:7447.
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
    /// Reach out to a peer here, retrying until it is up (repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    connect: Vec<String>,
    /// A topic that crosses (repeatable): map, goal, plan, status, odom, ...
    #[arg(long = "topic", value_name = "TOPIC", required = true)]
    topics: Vec<String>,
    /// The crossing topics whose messages are let in from the peers, comma-separated (those
    /// sent from other domains); `--inbound ''` lets nothing in. Default: every crossing topic.
    #[arg(long, value_name = "TOPICS", value_delimiter = ',')]
    inbound: Option<Vec<String>>,
    /// The CA that signs every peer's certificate (PEM): with --tls-cert and --tls-key, links
    /// are mutual TLS.
    #[arg(long, value_name = "FILE", requires_all = ["tls_cert", "tls_key"])]
    tls_ca: Option<PathBuf>,
    /// This tunnel's certificate (PEM), signed by the CA.
    #[arg(long, value_name = "FILE", requires_all = ["tls_ca", "tls_key"])]
    tls_cert: Option<PathBuf>,
    /// This tunnel's private key (PEM, mode 0600).
    #[arg(long, value_name = "FILE", requires_all = ["tls_ca", "tls_cert"])]
    tls_key: Option<PathBuf>,
    /// With TLS, allow plain tcp/ endpoints too: their peers are not authenticated.
    #[arg(long)]
    insecure_tcp: bool,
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

#[derive(clap::Subcommand, Debug)]
enum Subcommand {
    /// Makes a CA and a certificate per host for mutual TLS (ECDSA P-256) into DIR: ca.pem
    /// (for every host), ca.key (keep it off the robots), HOST.pem and HOST.key (0600). A DIR
    /// that holds ca.pem and ca.key keeps its CA and makes the hosts' certificates again.
    Certs {
        /// Where to write them.
        dir: PathBuf,
        /// The hosts, comma-separated: each certificate's name, the identity the report shows.
        #[arg(long, value_delimiter = ',', required = true)]
        hosts: Vec<String>,
        /// An address peers reach HOST on (repeatable), as HOST=IP: the name a connecting
        /// tunnel checks. Loopback is always in.
        #[arg(long = "address", value_name = "HOST=IP")]
        addresses: Vec<String>,
        /// How long the hosts' certificates are valid [days].
        #[arg(long, default_value_t = 365)]
        days: u32,
    },
    /// `launch bench latency`'s `zenoh` case, the base-like side: prints what it measured as
    /// JSON (inside a loopback-only namespace).
    #[command(name = "bench-ping", hide = true)]
    Ping {
        #[arg(long)]
        ticks: u64,
        #[arg(long)]
        rate: f64,
        #[arg(long, default_value_t = 20)]
        warmup: u64,
        /// Over mutual TLS (`zenoh_tls`), with certificates made for the run.
        #[arg(long)]
        tls: bool,
    },
    /// The planner-like side.
    #[command(name = "bench-echo", hide = true)]
    Echo {
        /// The folder of certificates the base-like side made (over mutual TLS).
        #[arg(long, value_name = "DIR")]
        tls_dir: Option<PathBuf>,
    },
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
    let refusals = Refusals::default();
    // a benchmark's sessions say nothing but errors; a tunnel's warnings (a peer it cannot
    // reach, or refused) belong in its log
    shared_types::cli::init_logging_observed(
        if args.command.is_some() {
            "info,zenoh=error,zenoh_transport=error"
        } else {
            "info,zenoh=warn,zenoh_transport=warn"
        },
        refusals.observer(),
    );
    match args.command {
        Some(Subcommand::Certs {
            dir,
            hosts,
            addresses,
            days,
        }) => shared_types::cli::exit("zeronav-tunnel", make_certs(&dir, &hosts, &addresses, days)),
        Some(Subcommand::Echo { tls_dir }) => shared_types::cli::exit(
            "zeronav-tunnel",
            bench::echo(tls_dir.as_deref()).map(|()| 0),
        ),
        Some(Subcommand::Ping {
            ticks,
            rate,
            warmup,
            tls,
        }) => {
            let measured = std::env::current_exe()
                .map_err(anyhow::Error::from)
                .and_then(|exe| bench::ping(&exe, ticks, rate, warmup, tls))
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
    match schedule(args.scheduling) {
        Ok(()) => tracing::info!(
            "scheduled {}",
            match args.scheduling {
                Scheduling::Idle => "at SCHED_IDLE",
                Scheduling::Nice => "at niceness 10",
            }
        ),
        Err(e) => tracing::warn!(
            "running at the normal priority ({:?} refused: {e})",
            args.scheduling
        ),
    }
    shared_types::cli::exit(
        "zeronav-tunnel",
        options(args, refusals).and_then(|o| run(&o)),
    );
}

/// `certs`: makes them, and prints where they are and the launch file's lines.
fn make_certs(
    dir: &std::path::Path,
    hosts: &[String],
    addresses: &[String],
    days: u32,
) -> anyhow::Result<i32> {
    let mut list: Vec<Host> = hosts
        .iter()
        .filter(|h| !h.is_empty())
        .map(|h| Host {
            name: h.clone(),
            addresses: Vec::new(),
        })
        .collect();
    for a in addresses {
        let (host, ip) = a.split_once('=').ok_or_else(|| {
            anyhow::anyhow!("--address {a}: expected HOST=IP, e.g. server=10.0.0.2")
        })?;
        let ip = ip
            .parse()
            .map_err(|_| anyhow::anyhow!("--address {a}: {ip:?} is not an IP address"))?;
        let h = list
            .iter_mut()
            .find(|h| h.name == host)
            .ok_or_else(|| anyhow::anyhow!("--address {a}: {host:?} is not among --hosts"))?;
        h.addresses.push(ip);
    }
    let made = certs::make(dir, &list, days)?;
    println!(
        "{} the CA {} (its key ca.key signs peers: keep it off the robots)",
        if made.new_ca { "made" } else { "kept" },
        made.ca.display()
    );
    println!("in the launch file, a line per domain (paths may be made relative to the file):");
    let absolute = |p: &std::path::Path| {
        std::path::absolute(p)
            .unwrap_or_else(|_| p.to_path_buf())
            .display()
            .to_string()
    };
    for (host, cert, key) in &made.hosts {
        println!(
            "[domains.{host}]\ntls = {{ ca = {:?}, cert = {:?}, key = {:?} }}",
            absolute(&made.ca),
            absolute(cert),
            absolute(key)
        );
    }
    Ok(0)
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

fn options(args: Args, refusals: Refusals) -> anyhow::Result<TunnelOptions> {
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
        security: Security {
            tls: tls_files(args.tls_ca, args.tls_cert, args.tls_key)?,
            insecure_tcp: args.insecure_tcp,
        },
        topics: args.topics,
        inbound: args
            .inbound
            .map(|i| i.into_iter().filter(|t| !t.is_empty()).collect()),
        refusals,
        max_rates: args.max_rates,
        stats: args.stats,
        discovery_period: Duration::from_millis(args.discovery_ms.max(1)),
    })
}

/// The credentials, checked, when all three are given (clap requires all or none).
fn tls_files(
    ca: Option<PathBuf>,
    cert: Option<PathBuf>,
    key: Option<PathBuf>,
) -> anyhow::Result<Option<TlsFiles>> {
    let (Some(ca), Some(cert), Some(key)) = (ca, cert, key) else {
        return Ok(None);
    };
    let files = TlsFiles { ca, cert, key };
    files.check()?;
    Ok(Some(files))
}
