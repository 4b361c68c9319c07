//! The domains of a split run (`[domains.NAME]`): each one's tunnel endpoints, the topics
//! that cross and which of them come in, and its credentials for mutual TLS.

use super::{LaunchFile, Localization};
use serde::{Deserialize, Serialize};
use shared_types::config::ConfigError;
use shared_types::ipc::{Endpoints, Transport};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One domain of a split run (`[domains.NAME]`): a host, in effect, with its own iceoryx2
/// domain, joined to the others by its tunnel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    /// Zenoh endpoints its tunnel accepts peers on, e.g. `tcp/127.0.0.1:7447`.
    #[serde(default)]
    pub listen: Vec<String>,
    /// Zenoh endpoints of peers its tunnel reaches out to (retrying until they are up).
    #[serde(default)]
    pub connect: Vec<String>,
    /// The topics that cross its tunnel. Default: map, goal, plan, status, odom,
    /// localization (scan and cmd_vel, the tight loop, stay where they are unless listed).
    #[serde(default = "crossing_by_default")]
    pub topics: Vec<String>,
    /// Streams its tunnel sends at most this often [Hz], each time the newest message: the
    /// far side gets the latest state, and the base need not notify the tunnel of every
    /// tick. Default: the odometry at 10 Hz when it crosses ([`RATE_LIMITED_BY_DEFAULT`]);
    /// `{}` lets every message cross.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_rate_hz: Option<BTreeMap<String, f64>>,
    /// Mutual TLS for its tunnel: every endpoint `tls/`, a peer let in only with a
    /// certificate signed by the CA (`launch certs` makes them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tls: Option<TlsSpec>,
    /// With `tls`, allows plain `tcp/` endpoints beside the `tls/` ones, on purpose: their
    /// peers are not authenticated.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub insecure: bool,
    /// The crossing topics its tunnel lets in from the peers. Default: those published in
    /// the other domains ([`LaunchFile::inbound`]); the others are sent from here, and
    /// whatever comes in on them is refused.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inbound: Option<Vec<String>>,
}

/// A domain's credentials for mutual TLS: PEM files, relative to the launch file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TlsSpec {
    /// The CA that signs every host's certificate.
    pub ca: PathBuf,
    /// This domain's certificate.
    pub cert: PathBuf,
    /// Its private key (mode 0600).
    pub key: PathBuf,
}

impl DomainSpec {
    /// The streams sent at a limited rate, and how often [Hz]: `max_rate_hz`, or by default
    /// those of [`RATE_LIMITED_BY_DEFAULT`] that cross.
    pub fn max_rates(&self) -> BTreeMap<String, f64> {
        match &self.max_rate_hz {
            Some(given) => given.clone(),
            None => RATE_LIMITED_BY_DEFAULT
                .iter()
                .filter(|(t, _)| self.topics.iter().any(|c| c == t))
                .map(|(t, hz)| (t.to_string(), *hz))
                .collect(),
        }
    }
}

/// The streams a tunnel sends at a limited rate unless its domain says otherwise [Hz]: the
/// global planner samples the robot's pose (for a replan's start), so the latest ten times
/// a second serves it, and a base that had to notify the tunnel of every odometry message
/// would pay for it on the control loop (`docs/latency.md`).
pub const RATE_LIMITED_BY_DEFAULT: [(&str, f64); 1] = [("odom", 10.0)];

/// The topics that cross a tunnel unless a domain lists its own.
pub const CROSSING_BY_DEFAULT: [&str; 6] =
    ["map", "goal", "plan", "status", "odom", "localization"];

fn crossing_by_default() -> Vec<String> {
    CROSSING_BY_DEFAULT.iter().map(|t| t.to_string()).collect()
}

/// Who publishes each topic, by role; `launcher` is the launcher of the base's domain (the
/// goal, and a viewer's parameters and initial poses). `status` comes from every process.
fn published_by(topic: &str, localization: Localization) -> &'static [&'static str] {
    match topic {
        "map" => &["map-server"],
        "plan" | "raw_plan" | "planned_tick" => &["global-planner"],
        "odom" | "scan" | "truth" | "cmd_receipt" => &["base"],
        "cmd_vel" | "trajectories" | "obstacles" => &["local-planner"],
        "localization" | "particles" if localization == Localization::Base => &["base"],
        "localization" | "particles" => &["localizer"],
        "status" => &super::ROLES,
        _ => &["launcher"],
    }
}

impl DomainSpec {
    /// Checks the credentials against the endpoints: `tls` needs its files and `tls/`
    /// endpoints only (plain `tcp/` beside them only with `insecure`); a `tls/` endpoint
    /// needs `tls`.
    fn validate_security(&self, name: &str, endpoints: &Endpoints) -> Result<(), ConfigError> {
        let field = |f: &str| format!("domains.{name}{f}");
        let Some(tls) = &self.tls else {
            if endpoints.uses(Transport::Tls) {
                return Err(ConfigError::invalid(
                    &field(""),
                    "a tls/ endpoint needs tls = { ca, cert, key } (`launch certs DIR --hosts \
                     ...` makes them)",
                ));
            }
            if self.insecure {
                return Err(ConfigError::invalid(
                    &field(".insecure"),
                    "only means something beside tls",
                ));
            }
            return Ok(());
        };
        if endpoints.uses(Transport::Tcp) && !self.insecure {
            return Err(ConfigError::invalid(
                &field(""),
                "a tcp/ endpoint beside tls lets unauthenticated peers in: make it tls/, or \
                 say insecure = true on purpose",
            ));
        }
        for (key, path) in [("ca", &tls.ca), ("cert", &tls.cert), ("key", &tls.key)] {
            if !path.is_file() {
                return Err(ConfigError::invalid(
                    &field(&format!(".tls.{key}")),
                    format!(
                        "{}: no such file (`launch certs DIR --hosts {name},...` makes them)",
                        path.display()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The credentials' paths, relative to `dir` (the launch file's folder) when relative.
    pub(super) fn anchor_paths(&mut self, dir: &Path) {
        if let Some(tls) = &mut self.tls {
            for path in [&mut tls.ca, &mut tls.cert, &mut tls.key] {
                if path.is_relative() {
                    *path = dir.join(&*path);
                }
            }
        }
    }

    /// Its endpoints that leave the machine while its tunnel speaks plain TCP: anyone who
    /// reaches them may join.
    pub fn unauthenticated_off_loopback(&self) -> Vec<String> {
        let endpoints = Endpoints {
            listen: self.listen.clone(),
            connect: self.connect.clone(),
        };
        endpoints
            .off_loopback()
            .into_iter()
            .filter(|e| self.tls.is_none() || e.starts_with("tcp/"))
            .cloned()
            .collect()
    }
}

impl LaunchFile {
    /// Checks `[domains]` and the processes' `domain`: names, endpoints, topics, and that
    /// every process of a split run names a declared domain.
    pub(super) fn validate_domains(&self) -> Result<(), ConfigError> {
        for (name, d) in &self.domains {
            let field = |f: &str| format!("domains.{name}{f}");
            shared_types::ipc::Domain::named(name)
                .map_err(|e| ConfigError::invalid(&field(""), e.to_string()))?;
            let endpoints = shared_types::ipc::Endpoints {
                listen: d.listen.clone(),
                connect: d.connect.clone(),
            };
            endpoints
                .check()
                .map_err(|e| ConfigError::invalid(&field(""), e.to_string()))?;
            d.validate_security(name, &endpoints)?;
            if d.topics.is_empty() {
                return Err(ConfigError::invalid(
                    &field(".topics"),
                    "empty: nothing would cross",
                ));
            }
            if let Some(t) = d
                .topics
                .iter()
                .find(|t| !shared_types::topics::ALL.contains(&t.as_str()))
            {
                return Err(ConfigError::invalid(
                    &field(".topics"),
                    format!(
                        "{t:?} is no topic; the topics are {}",
                        shared_types::topics::ALL.join(", ")
                    ),
                ));
            }
            if let Some(t) = d.inbound.iter().flatten().find(|t| !d.topics.contains(t)) {
                return Err(ConfigError::invalid(
                    &field(".inbound"),
                    format!("{t:?} does not cross (it is not among topics)"),
                ));
            }
            for (t, hz) in &d.max_rates() {
                if let Some(why) = shared_types::topics::max_rate_refused(t, *hz, &d.topics) {
                    let field = field(&format!(".max_rate_hz.{t}"));
                    return Err(ConfigError::invalid(&field, why));
                }
            }
        }
        for role in self.roles() {
            let p = &self.processes[role];
            let field = format!("processes.{role}.domain");
            match (&p.domain, self.domains.is_empty()) {
                (Some(d), _) if !self.domains.contains_key(d) => {
                    let known: Vec<&str> = self.domains.keys().map(String::as_str).collect();
                    return Err(ConfigError::invalid(
                        &field,
                        format!("{d:?} is not among [domains] ({})", known.join(", ")),
                    ));
                }
                (None, false) => {
                    return Err(ConfigError::invalid(
                        &field,
                        "missing: in a run with [domains] every process names its domain",
                    ))
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The domain of the base, whose launcher observes the loop; `None` without domains.
    pub fn base_domain(&self) -> Option<&str> {
        self.processes["base"].domain.as_deref()
    }

    /// The domain a role runs in (`launcher`: the base's).
    fn domain_of(&self, role: &str) -> Option<&str> {
        match role {
            "launcher" => self.base_domain(),
            role => self.processes.get(role)?.domain.as_deref(),
        }
    }

    /// The crossing topics `domain`'s tunnel lets in: `inbound` when given, otherwise those
    /// some process (or the launcher) publishes in another domain.
    pub fn inbound(&self, domain: &str) -> Vec<String> {
        let Some(spec) = self.domains.get(domain) else {
            return Vec::new();
        };
        if let Some(given) = &spec.inbound {
            return given.clone();
        }
        let roles: Vec<&str> = self.roles().chain(["launcher"]).collect();
        spec.topics
            .iter()
            .filter(|t| {
                published_by(t, self.localization)
                    .iter()
                    .filter(|r| roles.contains(r))
                    .any(|r| self.domain_of(r).is_some_and(|d| d != domain))
            })
            .cloned()
            .collect()
    }
}
