//! The Zenoh session of a tunnel, configured from its checked [`Endpoints`]: peer mode, only
//! these endpoints, no scouting of any kind, mutual TLS when given credentials.

use crate::tls::TlsFiles;
use shared_types::ipc::{Endpoints, Transport};

/// How a tunnel's links are secured.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Security {
    /// The credentials of its `tls/` endpoints; `None`: no `tls/` endpoint.
    pub tls: Option<TlsFiles>,
    /// With credentials, whether plain `tcp/` endpoints are allowed beside the `tls/` ones
    /// (peers there are not authenticated).
    pub insecure_tcp: bool,
}

impl Security {
    /// Checks that the endpoints fit: `tls/` needs credentials, and credentials mean `tls/`
    /// only unless plain TCP is allowed on purpose.
    pub fn check(&self, endpoints: &Endpoints) -> Result<(), String> {
        match &self.tls {
            None if endpoints.uses(Transport::Tls) => Err(
                "a tls/ endpoint needs --tls-ca, --tls-cert and --tls-key (`launch certs` makes them)"
                    .into(),
            ),
            Some(_) if endpoints.uses(Transport::Tcp) && !self.insecure_tcp => Err(
                "a tcp/ endpoint beside TLS lets unauthenticated peers in: use tls/, or \
                 --insecure-tcp to allow it on purpose"
                    .into(),
            ),
            _ => Ok(()),
        }
    }
}

/// The Zenoh session's configuration: a peer with exactly these endpoints, multicast and
/// gossip scouting off (no traffic anywhere else), connecting in the background and retrying
/// every `retry_ms` at most (a peer that starts later, or restarts, is found), and with
/// `security`'s credentials for its `tls/` links.
pub fn zenoh_config(
    endpoints: &Endpoints,
    security: &Security,
    retry_ms: u64,
) -> Result<zenoh::Config, String> {
    endpoints.check().map_err(|e| e.to_string())?;
    security.check(endpoints)?;
    let list = |v: &[String]| serde_json::to_string(v).expect("strings serialise");
    let mut config = zenoh::Config::default();
    let settings = [
        ("mode", "\"peer\"".to_string()),
        ("listen/endpoints", list(&endpoints.listen)),
        ("connect/endpoints", list(&endpoints.connect)),
        ("scouting/multicast/enabled", "false".into()),
        ("scouting/gossip/enabled", "false".into()),
        // a timeout other than 0 with exit_on_failure false connects in the background,
        // retrying (0 tries once); open() does not wait for it
        ("connect/timeout_ms", "-1".into()),
        ("connect/exit_on_failure", "false".into()),
        (
            "connect/retry",
            format!(
                "{{ period_init_ms: {}, period_max_ms: {retry_ms}, period_increase_factor: 2 }}",
                retry_ms.min(100)
            ),
        ),
        ("listen/exit_on_failure", "true".into()),
    ];
    let tls = match &security.tls {
        Some(files) => files.zenoh_settings().map_err(|e| format!("{e:#}"))?,
        None => Vec::new(),
    };
    for (key, value) in settings.into_iter().chain(tls) {
        config
            .insert_json5(key, &value)
            .map_err(|e| format!("zenoh configuration {key} = {value}: {e}"))?;
    }
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_session_has_the_endpoints_and_no_scouting() {
        let endpoints = Endpoints {
            listen: vec!["tcp/127.0.0.1:7447".into()],
            connect: vec!["tcp/127.0.0.1:7448".into()],
        };
        let config = zenoh_config(&endpoints, &Security::default(), 500).unwrap();
        let json = |key: &str| config.get_json(key).unwrap();
        assert_eq!(json("mode"), "\"peer\"");
        assert_eq!(json("listen/endpoints"), "[\"tcp/127.0.0.1:7447\"]");
        assert_eq!(json("connect/endpoints"), "[\"tcp/127.0.0.1:7448\"]");
        assert_eq!(json("scouting/multicast/enabled"), "false");
        assert_eq!(json("scouting/gossip/enabled"), "false");
    }

    #[test]
    fn tls_endpoints_need_credentials_and_credentials_mean_tls_only() {
        let files = TlsFiles {
            ca: "ca.pem".into(),
            cert: "robot.pem".into(),
            key: "robot.key".into(),
        };
        let tls = Endpoints {
            listen: vec!["tls/127.0.0.1:7447".into()],
            connect: vec![],
        };
        let mixed = Endpoints {
            listen: vec!["tls/127.0.0.1:7447".into()],
            connect: vec!["tcp/127.0.0.1:7448".into()],
        };
        let none = Security::default();
        let secure = Security {
            tls: Some(files.clone()),
            insecure_tcp: false,
        };
        let insecure = Security {
            tls: Some(files),
            insecure_tcp: true,
        };
        assert!(none.check(&tls).unwrap_err().contains("--tls-ca"));
        assert!(secure.check(&mixed).unwrap_err().contains("--insecure-tcp"));
        assert_eq!(secure.check(&tls), Ok(()));
        assert_eq!(insecure.check(&mixed), Ok(()));
        let config = zenoh_config(&tls, &secure, 500).unwrap();
        let json = |key: &str| config.get_json(key).unwrap();
        assert_eq!(json("transport/link/tls/enable_mtls"), "true");
        assert_eq!(json("transport/link/tls/verify_name_on_connect"), "true");
        assert!(json("transport/link/tls/root_ca_certificate").ends_with("ca.pem\""));
        assert!(json("transport/link/tls/connect_private_key").ends_with("robot.key\""));
    }
}
