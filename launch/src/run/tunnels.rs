//! The tunnels of a split run: one `zeronav-tunnel` per domain, started before the stack
//! (so every domain's topics find their way across from the first message), stopped after
//! it, each writing what crossed it into the run's folder. One that ends during the run is
//! started again (its peers reconnect on their own).

use super::sidecar::Sidecar;
use crate::launch_file::LaunchFile;
use anyhow::Context;
use serde_json::{json, Value};
use shared_types::ipc::DOMAIN_ENV;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus};
use std::time::{Duration, Instant};

/// How `--kill` names a domain's tunnel: `tunnel:DOMAIN`.
pub const KILL_PREFIX: &str = "tunnel:";

/// How long a tunnel has to write its last statistics once asked to stop.
const STOP_GRACE: Duration = Duration::from_secs(5);

/// One domain's end.
struct End {
    domain: String,
    sidecar: Sidecar,
    stats: PathBuf,
    /// What the instances before the running one counted, oldest first.
    earlier: Vec<Value>,
    /// When it was killed as a fault (simulated s, and the wall clock).
    killed_at: Option<(f64, Instant)>,
}

/// A tunnel that ended during the run.
pub(super) struct TunnelExit {
    /// `tunnel:DOMAIN`, as `--kill` names it.
    pub process: String,
    pub status: ExitStatus,
    /// Whether it runs again.
    pub restarted: bool,
    /// If it was killed as a fault: when (simulated s), and how long after it its end was
    /// seen.
    pub killed: Option<(f64, Duration)>,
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
            for (t, hz) in &spec.max_rates() {
                command.arg("--max-rate").arg(format!("{t}={hz}"));
            }
            command.arg(format!("--inbound={}", lf.inbound(domain).join(",")));
            // a lockstep run keeps the CPUs busy on purpose: at SCHED_IDLE the tunnel would
            // wait for a CPU nothing wants while the stack waits for what it carries
            if lf.clock == crate::launch_file::Clock::Lockstep {
                command.args(["--scheduling", "nice"]);
            }
            if let Some(tls) = &spec.tls {
                command
                    .arg("--tls-ca")
                    .arg(&tls.ca)
                    .arg("--tls-cert")
                    .arg(&tls.cert)
                    .arg("--tls-key")
                    .arg(&tls.key);
                if spec.insecure {
                    command.arg("--insecure-tcp");
                }
            }
            let open = spec.unauthenticated_off_loopback();
            if !open.is_empty() {
                eprintln!(
                    "launch: warning: domain {domain}'s tunnel takes unauthenticated peers off \
                     this machine ({}): anyone who reaches it may join and send; give the domain \
                     tls (docs/split-runs.md)",
                    open.join(", ")
                );
            }
            let what = format!("the tunnel of domain {domain}");
            let log = logs.join(format!("tunnel-{domain}.log"));
            let sidecar = Sidecar::start(&what, command, &log)?;
            ends.push(End {
                domain: domain.clone(),
                sidecar,
                stats,
                earlier: Vec::new(),
                killed_at: None,
            });
        }
        Ok(Self { ends })
    }

    /// Kills the tunnel of `domain` (SIGKILL) at simulated time `at_s`; false when this
    /// launcher runs none there.
    pub(super) fn kill(&mut self, domain: &str, at_s: f64) -> bool {
        let Some(end) = self.ends.iter_mut().find(|e| e.domain == domain) else {
            return false;
        };
        end.sidecar.kill();
        end.killed_at = Some((at_s, Instant::now()));
        true
    }

    /// Starts again every tunnel that ended, keeping what it had counted at its last write of
    /// its statistics (every second; the file becomes `tunnel-DOMAIN.N.json`), and says
    /// which ended.
    pub(super) fn restart_exited(&mut self) -> Vec<TunnelExit> {
        let mut exits = Vec::new();
        for end in &mut self.ends {
            let Some(status) = end.sidecar.exited() else {
                continue;
            };
            let killed = end.killed_at.take().map(|(at, wall)| (at, wall.elapsed()));
            eprintln!("\nlaunch: {} exited with {status}", end.sidecar.what());
            let kept = end
                .stats
                .with_extension(format!("{}.json", end.earlier.len() + 1));
            let counted = std::fs::rename(&end.stats, &kept)
                .ok()
                .and_then(|()| std::fs::read_to_string(&kept).ok())
                .and_then(|t| serde_json::from_str::<Value>(&t).ok());
            end.earlier.push(counted.unwrap_or(Value::Null));
            let restarted = match end.sidecar.restart() {
                Ok(()) => true,
                Err(e) => {
                    eprintln!("launch: cannot restart {}: {e:#}", end.sidecar.what());
                    false
                }
            };
            exits.push(TunnelExit {
                process: format!("{KILL_PREFIX}{}", end.domain),
                status,
                restarted,
                killed,
            });
        }
        exits
    }

    /// Stops every tunnel and returns what crossed each, by domain (`null` for one whose
    /// statistics could not be read, with the reason printed); a tunnel that was restarted
    /// adds `restarts` and `earlier`, what its instances before the last one counted.
    pub(super) fn stop(self) -> Value {
        let mut by_domain = serde_json::Map::new();
        for end in self.ends {
            if let Err(e) = end.sidecar.stop(STOP_GRACE) {
                eprintln!("launch: {e:#}");
            }
            let stats = std::fs::read_to_string(&end.stats)
                .with_context(|| end.stats.display().to_string())
                .and_then(|t| serde_json::from_str::<Value>(&t).map_err(Into::into));
            let mut value = stats.unwrap_or_else(|e| {
                eprintln!("launch: the tunnel of domain {}: {e:#}", end.domain);
                Value::Null
            });
            if !end.earlier.is_empty() {
                if let Some(v) = value.as_object_mut() {
                    v.insert("restarts".into(), json!(end.earlier.len()));
                    v.insert("earlier".into(), json!(end.earlier));
                }
            }
            by_domain.insert(end.domain, value);
        }
        json!(by_domain)
    }
}

/// The faults a split run's tunnels saw in what crossed them (`crossed`, by domain): each
/// peer their TLS listeners refused, with its address and the reason.
pub(super) fn refused_peer_faults(crossed: Option<&Value>) -> Vec<Value> {
    let Some(Value::Object(by_domain)) = crossed else {
        return Vec::new();
    };
    let mut faults = Vec::new();
    for (domain, stats) in by_domain {
        let instances =
            std::iter::once(stats).chain(stats["earlier"].as_array().into_iter().flatten());
        for instance in instances {
            for r in instance["refused_peers"].as_array().into_iter().flatten() {
                faults.push(json!({
                    "process": format!("{KILL_PREFIX}{domain}"),
                    "fault": "peer refused",
                    "address": r["address"],
                    "reason": r["reason"],
                    "attempts": r["attempts"],
                }));
            }
        }
    }
    faults
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_refused_peer_of_every_instance_is_a_fault() {
        let refused = |address: &str| {
            json!({"refused_peers": [{"address": address, "reason": "peer sent no certificates",
                                      "attempts": 3, "first_s": 0.5, "last_s": 1.5}]})
        };
        let mut server = refused("127.0.0.1:40000");
        server["earlier"] = json!([refused("127.0.0.1:41000"), null]);
        let crossed = json!({"server": server, "robot": {"refused_peers": []}, "lost": null});
        let faults = refused_peer_faults(Some(&crossed));
        assert_eq!(faults.len(), 2, "{faults:?}");
        assert_eq!(faults[0]["process"], "tunnel:server");
        assert_eq!(faults[0]["address"], "127.0.0.1:40000");
        assert_eq!(faults[1]["address"], "127.0.0.1:41000");
        assert_eq!(faults[0]["reason"], "peer sent no certificates");
        assert!(refused_peer_faults(None).is_empty());
    }
}
