//! The peers a tunnel's TLS listener refused, learnt from the link's own warnings.
//!
//! Zenoh refuses a peer whose TLS handshake fails (no certificate, one from another CA, plain
//! TCP on a TLS port, no handshake in time) inside its accept loop and tells nobody but its
//! log; the vendored `zenoh-link-tls` names the peer's address in that warning
//! (`vendor/README.md`). [`RefusalObserver`] is a logging layer that keeps those warnings as
//! [`RefusedPeer`]s for the tunnel's statistics, whatever `RUST_LOG` lets the log show.

use std::fmt::Debug;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use tracing::field::{Field, Visit};
use tracing_subscriber::filter::{Filtered, Targets};
use tracing_subscriber::layer::{Context, Layer};

/// The target of the TLS link's events.
const TLS_LINK_TARGET: &str = "zenoh_link_tls";
/// How the vendored link begins the warning of a refused handshake.
const REFUSED: &str = "TLS handshake refused: ";

/// A peer refused before it could join: the attempts from one host for one reason (a peer
/// that retries comes from a new port each time).
#[derive(Debug, Clone, PartialEq)]
pub struct RefusedPeer {
    /// Its address at the first attempt, as the listener saw it.
    pub address: String,
    /// Why (rustls's words).
    pub reason: String,
    /// How many attempts.
    pub attempts: u64,
    /// When the first and the last were, since the tunnel started [s].
    pub first_s: f64,
    pub last_s: f64,
}

/// The most refused hosts and reasons kept; later ones are counted in the last.
const MAX_KEPT: usize = 64;

/// The host part of `ADDRESS:PORT` (`[::1]:7447` gives `[::1]`).
fn host_of(address: &str) -> &str {
    address.rsplit_once(':').map_or(address, |(host, _)| host)
}

/// The refused peers, shared between the logging layer and the tunnel.
#[derive(Debug, Clone)]
pub struct Refusals {
    started: Instant,
    refused: Arc<Mutex<Vec<RefusedPeer>>>,
}

impl Default for Refusals {
    fn default() -> Self {
        Self {
            started: Instant::now(),
            refused: Arc::default(),
        }
    }
}

impl Refusals {
    /// Every peer refused so far, oldest first.
    pub fn all(&self) -> Vec<RefusedPeer> {
        self.refused
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    fn push(&self, address: String, reason: String) {
        let at_s = self.started.elapsed().as_secs_f64();
        let mut refused = self.refused.lock().unwrap_or_else(|p| p.into_inner());
        let same =
            |r: &&mut RefusedPeer| host_of(&r.address) == host_of(&address) && r.reason == reason;
        let full = refused.len() >= MAX_KEPT;
        match refused.iter_mut().find(same) {
            Some(r) => {
                r.attempts += 1;
                r.last_s = at_s;
            }
            None if full => {
                let last = refused.last_mut().expect("full");
                last.attempts += 1;
                last.last_s = at_s;
            }
            None => refused.push(RefusedPeer {
                address,
                reason,
                attempts: 1,
                first_s: at_s,
                last_s: at_s,
            }),
        }
    }

    /// The logging layer that fills these, seeing the TLS link's warnings only.
    pub fn observer<S>(&self) -> Filtered<RefusalObserver, Targets, S>
    where
        S: tracing::Subscriber + for<'a> tracing_subscriber::registry::LookupSpan<'a>,
    {
        let targets = Targets::new().with_target(TLS_LINK_TARGET, tracing::Level::WARN);
        RefusalObserver {
            refusals: self.clone(),
        }
        .with_filter(targets)
    }
}

/// See the module's documentation.
#[derive(Debug)]
pub struct RefusalObserver {
    refusals: Refusals,
}

/// An event's message and `peer` field.
#[derive(Default)]
struct Fields {
    message: String,
    peer: Option<String>,
}

impl Visit for Fields {
    fn record_str(&mut self, field: &Field, value: &str) {
        self.record_debug(field, &format_args!("{value}"));
    }

    fn record_debug(&mut self, field: &Field, value: &dyn Debug) {
        match field.name() {
            "message" => self.message = format!("{value:?}"),
            "peer" => self.peer = Some(format!("{value:?}")),
            _ => {}
        }
    }
}

impl<S: tracing::Subscriber> Layer<S> for RefusalObserver {
    fn on_event(&self, event: &tracing::Event<'_>, _: Context<'_, S>) {
        let mut fields = Fields::default();
        event.record(&mut fields);
        if let (Some(reason), Some(peer)) = (fields.message.strip_prefix(REFUSED), fields.peer) {
            self.refusals.push(peer, reason.to_string());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tracing_subscriber::layer::SubscriberExt;

    #[test]
    fn a_refused_handshake_is_kept_with_its_peer_and_reason_and_nothing_else_is() {
        let refusals = Refusals::default();
        let subscriber = tracing_subscriber::registry().with(refusals.observer());
        tracing::subscriber::with_default(subscriber, || {
            let peer: std::net::SocketAddr = "127.0.0.1:40312".parse().unwrap();
            tracing::warn!(target: "zenoh_link_tls::unicast", peer = %peer,
                "TLS handshake refused: peer sent no certificates");
            // the same host again from another port, and for another reason
            tracing::warn!(target: "zenoh_link_tls::unicast", peer = "127.0.0.1:40320",
                "TLS handshake refused: peer sent no certificates");
            tracing::warn!(target: "zenoh_link_tls::unicast", peer = "127.0.0.1:40330",
                "TLS handshake refused: received corrupt message");
            // another warning of the link, and the same words from elsewhere
            tracing::warn!(target: "zenoh_link_tls::unicast", "Error getting client cert");
            tracing::warn!(target: "tunnel", peer = %peer, "TLS handshake refused: not ours");
            tracing::info!(target: "zenoh_link_tls::unicast", peer = %peer,
                "TLS handshake refused: below the level");
        });
        let all = refusals.all();
        assert_eq!(all.len(), 2, "{all:?}");
        assert_eq!(all[0].address, "127.0.0.1:40312");
        assert_eq!(all[0].reason, "peer sent no certificates");
        assert_eq!(all[0].attempts, 2);
        assert!(all[0].last_s >= all[0].first_s);
        assert_eq!(
            (all[1].reason.as_str(), all[1].attempts),
            ("received corrupt message", 1)
        );
    }
}
