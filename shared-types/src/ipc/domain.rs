//! [`Domain`]: which iceoryx2 system a process belongs to.
//!
//! A domain is an iceoryx2 configuration prefix: processes in different domains share no
//! service, and see each other only through a tunnel (`zeronav-tunnel`), as processes on two
//! hosts would. The default domain is iceoryx2's own default configuration, so a base written
//! against raw iceoryx2 joins it with no setting at all; in a named domain it sets
//! `global.prefix` to [`Domain::prefix`] (`shared-types/README.md`). [`Endpoints`] are where a
//! domain's tunnel meets the others' (checked here, without Zenoh, so a launcher can refuse a
//! bad launch file before anything starts).

use super::IpcError;
use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, SemanticString};
use thiserror::Error;

/// The environment variable naming a process's domain; unset or empty: the default domain.
pub const DOMAIN_ENV: &str = "ZERONAV_DOMAIN";

/// Most characters of a domain's name.
const MAX_NAME_LEN: usize = 32;

/// An iceoryx2 domain: the default one, or a named one with its own configuration prefix.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Domain {
    /// `None`: iceoryx2's default domain.
    name: Option<String>,
}

impl Domain {
    /// The domain named `name`: 1 to 32 lowercase ASCII letters, digits or `-`. (No `_`: the
    /// prefix ends in one, so no domain's prefix is the start of another's.)
    pub fn named(name: &str) -> Result<Self, IpcError> {
        let ok = !name.is_empty()
            && name.len() <= MAX_NAME_LEN
            && name
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-');
        if !ok {
            return Err(IpcError::InvalidDomain(name.to_string()));
        }
        Ok(Domain {
            name: Some(name.to_string()),
        })
    }

    /// The domain of this process: [`DOMAIN_ENV`] when set and not empty, else the default.
    pub fn from_env() -> Result<Self, IpcError> {
        match std::env::var(DOMAIN_ENV) {
            Ok(name) if !name.is_empty() => Self::named(&name),
            _ => Ok(Self::default()),
        }
    }

    /// Its name; `None` for the default domain.
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    /// The iceoryx2 `global.prefix` of a named domain: `zeronav-<name>_`.
    pub fn prefix(&self) -> Option<String> {
        self.name.as_ref().map(|n| format!("zeronav-{n}_"))
    }

    /// The iceoryx2 configuration of this domain: the global one (iceoryx2's file or its
    /// defaults) with the domain's prefix.
    pub fn config(&self) -> Result<Config, IpcError> {
        let mut config = Config::global_config().clone();
        if let Some(prefix) = self.prefix() {
            config.global.prefix = FileName::new(prefix.as_bytes())
                .map_err(|e| IpcError::InvalidDomain(format!("{prefix}: {e:?}")))?;
        }
        Ok(config)
    }

    /// The key under which a service's polling registry is kept (`pollers.rs`): the service
    /// name itself in the default domain, so every domain has registries of its own.
    pub(crate) fn registry_key(&self, service: &str) -> String {
        match &self.name {
            None => service.to_string(),
            Some(n) => format!("{n}@{service}"),
        }
    }
}

impl std::fmt::Display for Domain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name.as_deref().unwrap_or("(default)"))
    }
}

/// Why an endpoint was refused.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum EndpointError {
    /// Not `tcp/ADDRESS:PORT` or `tls/ADDRESS:PORT`.
    #[error(
        "{flag} {endpoint}: not tcp/ADDRESS:PORT or tls/ADDRESS:PORT (e.g. tls/127.0.0.1:7447)"
    )]
    Form {
        /// `--listen` or `--connect`.
        flag: &'static str,
        /// What was given.
        endpoint: String,
    },
    /// A wildcard address, which would listen on (or reach for) every interface.
    #[error(
        "{flag} {endpoint}: a wildcard address reaches every network of the machine; name the \
         interface's address (tcp/127.0.0.1:PORT on one machine)"
    )]
    Wildcard {
        /// `--listen` or `--connect`.
        flag: &'static str,
        /// What was given.
        endpoint: String,
    },
    /// Neither listens nor connects: the tunnel could never reach a peer.
    #[error("a tunnel needs at least one --listen or --connect endpoint")]
    None,
}

/// A tunnel's Zenoh endpoints.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Endpoints {
    /// Where it accepts peers.
    pub listen: Vec<String>,
    /// Which peers it reaches out to (retrying until they are up).
    pub connect: Vec<String>,
}

/// A tunnel endpoint's transport.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transport {
    /// Plain TCP: anyone who reaches the address may join.
    Tcp,
    /// TLS: the peers show certificates (mutual authentication when the tunnel is given a CA).
    Tls,
}

/// An endpoint's transport and address: `tcp/ADDRESS:PORT` or `tls/ADDRESS:PORT`, the
/// address an IP address (what a certificate's name is checked against on connecting).
pub fn parse_endpoint(endpoint: &str) -> Option<(Transport, std::net::SocketAddr)> {
    let (transport, address) = if let Some(a) = endpoint.strip_prefix("tcp/") {
        (Transport::Tcp, a)
    } else {
        (Transport::Tls, endpoint.strip_prefix("tls/")?)
    };
    Some((transport, address.parse().ok()?))
}

impl Endpoints {
    /// Every endpoint, listening ones first.
    pub fn all(&self) -> impl Iterator<Item = &String> {
        self.listen.iter().chain(&self.connect)
    }

    /// Whether any endpoint uses `transport` (on checked endpoints).
    pub fn uses(&self, transport: Transport) -> bool {
        self.all()
            .any(|e| parse_endpoint(e).is_some_and(|(t, _)| t == transport))
    }

    /// The endpoints whose address is not a loopback one (on checked endpoints): traffic
    /// that leaves the machine.
    pub fn off_loopback(&self) -> Vec<&String> {
        self.all()
            .filter(|e| parse_endpoint(e).is_some_and(|(_, a)| !a.ip().is_loopback()))
            .collect()
    }

    /// Checks every endpoint: `tcp/ADDRESS:PORT` or `tls/ADDRESS:PORT` with an IP address
    /// that is not a wildcard.
    pub fn check(&self) -> Result<(), EndpointError> {
        if self.listen.is_empty() && self.connect.is_empty() {
            return Err(EndpointError::None);
        }
        let lists = [("--listen", &self.listen), ("--connect", &self.connect)];
        for (flag, list) in lists {
            for endpoint in list {
                check_one(flag, endpoint)?;
            }
        }
        Ok(())
    }
}

fn check_one(flag: &'static str, endpoint: &str) -> Result<(), EndpointError> {
    let form = || EndpointError::Form {
        flag,
        endpoint: endpoint.to_string(),
    };
    let (_, address) = parse_endpoint(endpoint).ok_or_else(form)?;
    if address.ip().is_unspecified() {
        return Err(EndpointError::Wildcard {
            flag,
            endpoint: endpoint.to_string(),
        });
    }
    if address.port() == 0 {
        return Err(form());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_checked_and_prefixes_never_start_one_another() {
        for bad in ["", "Robot", "a_b", "a b", "x/y", &"a".repeat(33)] {
            assert!(Domain::named(bad).is_err(), "{bad:?} accepted");
        }
        let a = Domain::named("a").unwrap().prefix().unwrap();
        let ab = Domain::named("a-b").unwrap().prefix().unwrap();
        assert!(!ab.starts_with(&a) && !a.starts_with(&ab));
        assert!(!a.starts_with("iox2_"));
        assert_eq!(Domain::default().prefix(), None);
        assert_eq!(Domain::default().registry_key("s"), "s");
        assert_eq!(Domain::named("robot").unwrap().registry_key("s"), "robot@s");
    }

    fn endpoints(listen: &[&str], connect: &[&str]) -> Endpoints {
        Endpoints {
            listen: listen.iter().map(|s| s.to_string()).collect(),
            connect: connect.iter().map(|s| s.to_string()).collect(),
        }
    }

    #[test]
    fn only_tcp_or_tls_to_a_named_address_and_port_is_accepted() {
        assert!(endpoints(&["tcp/127.0.0.1:7447"], &[]).check().is_ok());
        assert!(endpoints(&[], &["tcp/[::1]:7447"]).check().is_ok());
        let tls = endpoints(&["tls/127.0.0.1:7447"], &["tls/10.0.0.2:7447"]);
        assert!(tls.check().is_ok());
        assert!(tls.uses(Transport::Tls) && !tls.uses(Transport::Tcp));
        assert_eq!(tls.off_loopback(), vec!["tls/10.0.0.2:7447"]);
        assert_eq!(endpoints(&[], &[]).check(), Err(EndpointError::None));
        for bad in [
            "tcp/0.0.0.0:7447",
            "tls/0.0.0.0:7447",
            "tcp/[::]:7447",
            "quic/127.0.0.1:7447",
            "udp/127.0.0.1:7447",
            "tcp/localhost:7447",
            "tcp/127.0.0.1",
            "tcp/127.0.0.1:0",
            "127.0.0.1:7447",
        ] {
            let e = endpoints(&[bad], &[]).check().unwrap_err();
            assert!(e.to_string().contains(bad), "{e}");
        }
    }
}
