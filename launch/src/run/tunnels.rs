//! The tunnels of a split run: one `zeronav-tunnel` per domain, started before the stack
//! (so every domain's topics find their way across from the first message), stopped after
//! it, each writing what crossed it into the run's folder.

use super::sidecar::Sidecar;
use crate::launch_file::LaunchFile;
use anyhow::Context;
use serde_json::{json, Value};
use shared_types::ipc::DOMAIN_ENV;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// How long a tunnel has to write its last statistics once asked to stop.
const STOP_GRACE: Duration = Duration::from_secs(5);

/// One domain's end.
struct End {
    domain: String,
    sidecar: Sidecar,
    stats: PathBuf,
}

/// The running tunnels.
pub(super) struct Tunnels {
    ends: Vec<End>,
}

impl Tunnels {
    /// Starts the tunnel of each domain of `lf` that runs `here` (none without domains), the
    /// listening ones first, each ready before the next; the statistics go to `out/tunnel-DOMAIN.json`, the logs to `logs`.
    pub(super) fn start(
        lf: &LaunchFile,
        here: &[&str],
        namespace: &str,
        out: &Path,
        logs: &Path,
    ) -> anyhow::Result<Self> {
        let mut ends = Vec::new();
        // the ends that listen first, so the others connect at once
        let mut order: Vec<_> = lf
            .domains
            .iter()
            .filter(|(d, _)| here.contains(&d.as_str()))
            .collect();
        order.sort_by_key(|(_, spec)| spec.listen.is_empty());
        for (domain, spec) in order {
            let stats = out.join(format!("tunnel-{domain}.json"));
            let mut command = Command::new(super::resolve("zeronav-tunnel"));
            command
                .args(["--namespace", namespace])
                .env(DOMAIN_ENV, domain)
                .arg("--stats")
                .arg(&stats);
            for e in &spec.listen {
                command.args(["--listen", e]);
            }
            for e in &spec.connect {
                command.args(["--connect", e]);
            }
            for t in &spec.topics {
                command.args(["--topic", t]);
            }
            let what = format!("the tunnel of domain {domain}");
            let log = logs.join(format!("tunnel-{domain}.log"));
            let sidecar = Sidecar::start(&what, command, &log)?;
            ends.push(End {
                domain: domain.clone(),
                sidecar,
                stats,
            });
        }
        Ok(Self { ends })
    }

    /// Stops every tunnel and returns what crossed each, by domain (`null` for one whose
    /// statistics could not be read, with the reason printed).
    pub(super) fn stop(self) -> Value {
        let mut by_domain = serde_json::Map::new();
        for end in self.ends {
            if let Err(e) = end.sidecar.stop(STOP_GRACE) {
                eprintln!("launch: {e:#}");
            }
            let stats = std::fs::read_to_string(&end.stats)
                .with_context(|| end.stats.display().to_string())
                .and_then(|t| serde_json::from_str::<Value>(&t).map_err(Into::into));
            let value = stats.unwrap_or_else(|e| {
                eprintln!("launch: the tunnel of domain {}: {e:#}", end.domain);
                Value::Null
            });
            by_domain.insert(end.domain, value);
        }
        json!(by_domain)
    }
}
