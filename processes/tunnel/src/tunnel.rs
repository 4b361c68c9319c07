//! The tunnel's loop: a domain's crossing topics held with the stack's QoS, iceoryx2's link
//! over the counting Zenoh carrier, woken by the link (the peers sent something) and by the
//! topics' own notifications (a local process sent something), never polling.

use crate::counting::{Counting, Traffic};
use crate::endpoints::{zenoh_config, Security};
use crate::refusals::Refusals;
use crate::tls::linked_peers;
use anyhow::{bail, Context};
use iceoryx2::prelude::*;
use iceoryx2_integrations_zenoh_link_carrier::ZenohCarrier;
use iceoryx2_link::Link;
use iceoryx2_link_backend::AllowList;
use iceoryx2_link_tunnel::Tunnel;
use serde_json::{json, Value};
use shared_types::ipc::{wait_any, Domain, Endpoints, Fd, HeldTopic, Node, Wakeable};
use shared_types::topics;
use std::collections::BTreeSet;
use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use zenoh::Wait;

/// What one tunnel carries, where, and how it reports.
#[derive(Debug, Clone)]
pub struct TunnelOptions {
    /// The stack's namespace.
    pub namespace: String,
    /// The domain it serves (the process's own domain).
    pub domain: Domain,
    /// Its Zenoh endpoints.
    pub endpoints: Endpoints,
    /// How its links are secured (mutual TLS, or plain TCP).
    pub security: Security,
    /// The topics that cross, by name (`map`, `plan`, ...).
    pub topics: Vec<String>,
    /// The crossing topics whose messages are let in from the peers (those sent in other
    /// domains); `None`: all of them.
    pub inbound: Option<Vec<String>>,
    /// Where the TLS listener's refusals are gathered (see [`crate::refusals`]).
    pub refusals: Refusals,
    /// Streams this side sends at most this often, each time its newest message
    /// (topic, Hz): the tunnel is then not woken by their every message.
    pub max_rates: Vec<(String, f64)>,
    /// Where to write what crossed (JSON), every second and at the end.
    pub stats: Option<PathBuf>,
    /// How often the link looks for services that appeared or went on either side, once
    /// every crossing topic is bridged (before, every 100 ms).
    pub discovery_period: Duration,
}

/// How often the statistics file is rewritten.
const STATS_PERIOD: Duration = Duration::from_secs(1);
/// After a new peer is seen, when this side asks for every history topic's latest message.
const HISTORY_REQUEST_DELAYS: [Duration; 3] = [
    Duration::ZERO,
    Duration::from_millis(300),
    Duration::from_millis(1000),
];
/// How often the link looks for services until every crossing topic is bridged.
const STARTUP_DISCOVERY_PERIOD: Duration = Duration::from_millis(100);
/// The longest a peer that went away waits to be connected again [ms].
const RECONNECT_MS: u64 = 500;

type ZenohLink = Link<ipc::Service, Tunnel<Counting<ZenohCarrier>>>;

/// Runs the tunnel until SIGINT or SIGTERM. Prints `ready` on stdout once the topics are
/// held and the Zenoh session is open.
pub fn run(opts: &TunnelOptions) -> anyhow::Result<i32> {
    opts.endpoints.check()?;
    if opts.topics.is_empty() {
        bail!("no topic crosses: name at least one with --topic");
    }
    for t in &opts.topics {
        if !topics::ALL.contains(&t.as_str()) {
            bail!(
                "--topic {t}: no such topic; the topics are {}",
                topics::ALL.join(", ")
            );
        }
    }
    if let Some(t) = opts
        .inbound
        .iter()
        .flatten()
        .find(|t| !opts.topics.contains(t))
    {
        bail!("--inbound {t}: it does not cross (no --topic {t})");
    }
    for (t, hz) in &opts.max_rates {
        if let Some(why) = topics::max_rate_refused(t, *hz, &opts.topics) {
            bail!("--max-rate {t}={hz}: {why}");
        }
    }
    let node = Node::in_domain(&opts.domain, &opts.namespace, "tunnel")?;
    let mut held: Vec<HeldTopic> = opts
        .topics
        .iter()
        .map(|t| node.hold_topic(t))
        .collect::<Result<_, _>>()?;
    let traffic = Traffic::default();
    let mut admitted = Vec::new();
    for (h, t) in held.iter_mut().zip(&opts.topics) {
        if let Some((_, hz)) = opts.max_rates.iter().find(|(r, _)| r == t) {
            traffic.limit_rate(h.service(), Duration::from_secs_f64(1.0 / hz));
            // the link's subscriber is taken from at the limit's pace: its publisher (the
            // base, for odometry) need not notify it of every message
            h.sample_only();
        }
        admitted.push(h.service().to_string());
        if h.has_history() {
            traffic.keep_last(h.service());
            admitted.push(format!("{}/joins", h.service()));
        }
    }
    let inbound: BTreeSet<String> = opts
        .topics
        .iter()
        .filter(|t| opts.inbound.as_ref().is_none_or(|i| i.contains(t)))
        .map(|t| topics::service_name(&opts.namespace, t))
        .collect();
    traffic.restrict(AllowList::new(&admitted), inbound);
    let (mut link, session) = open_link(opts, &traffic, admitted)?;
    let wake = link
        .listener()
        .map_err(|e| anyhow::anyhow!("the link's listener: {e:?}"))?;
    tracing::info!(
        "domain {}: carrying {} of namespace {} over {:?} (listen) {:?} (connect), {}; \
         letting in {}",
        opts.domain,
        opts.topics.join(", "),
        opts.namespace,
        opts.endpoints.listen,
        opts.endpoints.connect,
        match &opts.security.tls {
            Some(t) => format!("mutual TLS under the CA {}", t.ca.display()),
            None => "plain TCP: unauthenticated".into(),
        },
        match &opts.inbound {
            Some(i) if i.is_empty() => "nothing".into(),
            Some(i) => i.join(", "),
            None => "every crossing topic".into(),
        }
    );
    println!("ready");
    std::io::stdout().flush()?;

    // SAFETY: polled only while `wake` lives (this function); nothing closes it.
    let wake_fd = Fd(unsafe { wake.file_descriptor().native_handle() });
    // A rate-limited stream's messages do not wake the tunnel (nor is its listener drained:
    // a publisher whose notification is still pending sends no other): it crosses when
    // its time comes.
    let woken: Vec<&HeldTopic> = held
        .iter()
        .filter(|h| !traffic.is_rate_limited(h.service()))
        .collect();
    let topic_fds: Vec<Fd> = woken.iter().flat_map(|h| h.fds()).map(Fd).collect();
    let mut bridged = vec![false; held.len()];
    let mut next_discovery = Instant::now();
    let mut next_stats = Instant::now();
    let mut slowest_discovery = Duration::ZERO;
    // when to ask the peers again for every history topic's latest message
    let mut history_requests: Vec<Instant> = Vec::new();
    let mut peers_known = 0;
    while !Node::termination_requested() {
        let mut sources: Vec<&dyn Wakeable> = vec![&wake_fd];
        sources.extend(topic_fds.iter().map(|f| f as &dyn Wakeable));
        let next = history_requests
            .iter()
            .copied()
            .chain(traffic.next_crossing(Instant::now()))
            .fold(next_discovery, Instant::min);
        wait_any(&sources, next.saturating_duration_since(Instant::now()))?;
        wake.try_wait(|_| {})
            .map_err(|e| anyhow::anyhow!("the link's listener: {e:?}"))?;
        for h in &woken {
            if h.drain()? {
                // a late joiner here, or one on the far side (its join crossed): the last
                // message this side sent goes again
                traffic.resend(h.service());
            }
        }
        if Instant::now() >= next_discovery {
            let t0 = Instant::now();
            if let Err(e) = link.discover() {
                tracing::warn!("discovery: {e:?}");
            }
            let took = t0.elapsed();
            slowest_discovery = slowest_discovery.max(took);
            // A new peer missed what crossed before its subscriptions reached this side (and
            // this side's requests before it was up): ask again now, and twice more while
            // the subscriptions of both sides settle.
            let peers = traffic.lock().peers.len();
            if peers > peers_known {
                peers_known = peers;
                let now = Instant::now();
                history_requests.extend(HISTORY_REQUEST_DELAYS.iter().map(|d| now + *d));
            }
            for (h, was) in held.iter().zip(bridged.iter_mut()) {
                let now = link.bridges().contains(h.service_hash());
                if now && !*was && h.has_history() {
                    // the link's new subscriber gets the latest message from its publisher
                    h.request_history()?;
                }
                *was = now;
            }
            // Discovery lists every service of the domain (milliseconds of CPU): quick until
            // every crossing topic is bridged, then only now and then. Each of them is held
            // here, so a bridge stays while the tunnel lives, whatever the peers do.
            let period = if bridged.iter().all(|b| *b) {
                opts.discovery_period
            } else {
                STARTUP_DISCOVERY_PERIOD
            };
            next_discovery = Instant::now() + period;
        }
        let due = history_requests.len();
        history_requests.retain(|at| *at > Instant::now());
        if history_requests.len() < due {
            // a join announced here crosses to the peers, whose tunnels answer it with the
            // last message they sent
            for h in held.iter().filter(|h| h.has_history()) {
                h.request_history()?;
            }
        }
        if let Err(e) = link.propagate() {
            tracing::warn!("propagation: {e:?}");
        }
        announce_arrivals(&held, &opts.topics, &traffic)?;
        if Instant::now() >= next_stats {
            traffic.note_linked(linked_peers(&session));
            write_stats(opts, &traffic, slowest_discovery)?;
            next_stats = Instant::now() + STATS_PERIOD;
        }
    }
    // what the last cycle took in still goes out
    if let Err(e) = link.propagate() {
        tracing::warn!("propagation: {e:?}");
    }
    traffic.note_linked(linked_peers(&session));
    write_stats(opts, &traffic, slowest_discovery)?;
    tracing::info!("stopped");
    Ok(0)
}

/// Notifies this domain of the messages that arrived from the peers, now that the link has
/// put them in place. The notification that crossed with a message travels on a channel of
/// its own and often comes first (a map's megabyte takes longer than its few bytes): a
/// subscriber woken by it finds nothing, and sleeps past the message. Streams are left out:
/// they are sampled, the next comes soon, and this notification crosses back to their
/// origin, where it would wake the control loop's subscribers for nothing.
fn announce_arrivals(
    held: &[HeldTopic],
    topics: &[String],
    traffic: &Traffic,
) -> anyhow::Result<()> {
    let arrived = std::mem::take(&mut traffic.lock().arrived);
    for (h, topic) in held.iter().zip(topics) {
        if arrived.contains(h.service()) && !topics::STREAMS.contains(&topic.as_str()) {
            h.announce()?;
        }
    }
    Ok(())
}

/// The link over the counting Zenoh carrier, admitting the crossing services only, and its
/// Zenoh session (which lists the peers linked).
fn open_link(
    opts: &TunnelOptions,
    traffic: &Traffic,
    admitted: Vec<String>,
) -> anyhow::Result<(ZenohLink, zenoh::Session)> {
    let config = opts.domain.config()?;
    let name = format!("tunnel-link@{}", opts.namespace);
    let node = NodeBuilder::new()
        .config(&config)
        .name(&NodeName::new(&name).map_err(|e| anyhow::anyhow!("node name {name}: {e:?}"))?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| anyhow::anyhow!("the link's node in domain {}: {e:?}", opts.domain))?;
    let zenoh =
        zenoh_config(&opts.endpoints, &opts.security, RECONNECT_MS).map_err(anyhow::Error::msg)?;
    let session = zenoh::open(zenoh).wait().map_err(|e| {
        anyhow::anyhow!(
            "opening the Zenoh session ({e}) on {:?} / {:?}: is the port taken?",
            opts.endpoints.listen,
            opts.endpoints.connect
        )
    })?;
    let carrier = ZenohCarrier::open(session.clone())
        .map_err(|e| anyhow::anyhow!("the Zenoh carrier: {e:?}"))?;
    let allow = AllowList::new(&admitted);
    let link = Link::new(
        node,
        Tunnel::new(Counting::new(carrier, traffic.clone()), &config),
    )
    .with_filter(move |name: &ServiceName| allow.admits(name.as_str()));
    Ok((link, session))
}

/// What crossed, as JSON: per topic both ways, the notifications, and the plan's delivery.
pub fn stats_json(opts: &TunnelOptions, traffic: &Traffic) -> Value {
    let log = traffic.lock();
    let prefix = topics::service_name(&opts.namespace, "");
    let mut per_topic = serde_json::Map::new();
    for (service, t) in &log.services {
        let topic = service.strip_prefix(&prefix).unwrap_or(service);
        per_topic.insert(
            topic.to_string(),
            json!({
                "sent": {"messages": t.sent.messages, "bytes": t.sent.bytes},
                "received": {"messages": t.received.messages, "bytes": t.received.bytes},
                "resent_for_late_joiners": t.resent,
                "coalesced": t.coalesced,
            }),
        );
    }
    let mut delivery: Vec<u64> = log.plan_delivery_ns.clone();
    delivery.sort_unstable();
    let quantile = |q: f64| -> Value {
        if delivery.is_empty() {
            return Value::Null;
        }
        let i = ((delivery.len() - 1) as f64 * q).round() as usize;
        json!(delivery[i] as f64 / 1e3)
    };
    let topic_of = |service: &str| service.strip_prefix(&prefix).unwrap_or(service).to_string();
    let refused: serde_json::Map<String, Value> = log
        .refused
        .iter()
        .map(|(service, r)| {
            let value = json!({"messages": r.messages, "last_reason": r.last_reason});
            (topic_of(service), value)
        })
        .collect();
    let peers: Vec<Value> = log
        .linked
        .values()
        .map(|p| {
            json!({"id": p.id.to_string(), "identity": p.identity, "address": p.address,
                   "authenticated": p.authenticated})
        })
        .collect();
    let refused_offers: Vec<Value> = log
        .refused_offers
        .iter()
        .map(|(peer, service)| {
            let identity = log.linked.get(peer).and_then(|p| p.identity.clone());
            json!({"peer": peer.to_string(), "identity": identity, "topic": topic_of(service)})
        })
        .collect();
    let refused_peers: Vec<Value> = opts
        .refusals
        .all()
        .into_iter()
        .map(|r| {
            json!({"address": r.address, "reason": r.reason, "attempts": r.attempts,
                   "first_s": r.first_s, "last_s": r.last_s})
        })
        .collect();
    json!({
        "domain": opts.domain.name(),
        "namespace": opts.namespace,
        "listen": opts.endpoints.listen,
        "connect": opts.endpoints.connect,
        "authenticated": opts.security.tls.is_some() && !opts.security.insecure_tcp,
        "peers": peers,
        "refused_peers": refused_peers,
        "refused_offers": refused_offers,
        "refused": refused,
        "topics": per_topic,
        "notifications": {"messages": log.notifications.messages, "bytes": log.notifications.bytes},
        "plan_delivery_us": {
            "count": delivery.len(),
            "p50": quantile(0.5),
            "p99": quantile(0.99),
            "max": quantile(1.0),
        },
    })
}

fn write_stats(
    opts: &TunnelOptions,
    traffic: &Traffic,
    slowest_discovery: Duration,
) -> anyhow::Result<()> {
    let Some(path) = &opts.stats else {
        return Ok(());
    };
    // whole or not at all: a reader never sees half a file
    let tmp = path.with_extension("json.tmp");
    let mut stats = stats_json(opts, traffic);
    stats["slowest_discovery_ms"] = json!(slowest_discovery.as_secs_f64() * 1e3);
    let text = serde_json::to_string_pretty(&stats)?;
    std::fs::write(&tmp, text).with_context(|| tmp.display().to_string())?;
    std::fs::rename(&tmp, path).with_context(|| path.display().to_string())?;
    Ok(())
}
