//! Mutual TLS for a tunnel's links: its credentials (a CA, its own certificate and key, PEM
//! files), the Zenoh settings that make every `tls/` link show and check certificates on both
//! sides, and which peers are linked under which certificate.
//!
//! A peer is let in only when its certificate is signed by the CA (`enable_mtls`); a tunnel
//! that connects checks the listener's certificate against the address it connects to
//! (`verify_name_on_connect`), and a link closes when either certificate expires
//! (`close_link_on_expiration`): a rotated certificate is taken at the tunnel's next start.

use anyhow::{bail, Context};
use iceoryx2_link_carrier::PeerId;
use std::path::{Path, PathBuf};
use zenoh::Wait;

/// A tunnel's credentials, PEM files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TlsFiles {
    /// The CA that signs every peer's certificate (and this tunnel's).
    pub ca: PathBuf,
    /// This tunnel's certificate, signed by the CA.
    pub cert: PathBuf,
    /// Its private key (readable by its owner only).
    pub key: PathBuf,
}

impl TlsFiles {
    /// Checks that each file holds what it should (a PEM certificate, a PEM private key), and
    /// warns when the key is readable by others than its owner.
    pub fn check(&self) -> anyhow::Result<()> {
        for (flag, path, label) in [
            ("--tls-ca", &self.ca, "CERTIFICATE"),
            ("--tls-cert", &self.cert, "CERTIFICATE"),
            ("--tls-key", &self.key, "PRIVATE KEY"),
        ] {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("{flag} {}", path.display()))?;
            // a key may be PKCS#8 (`PRIVATE KEY`) or of one algorithm (`EC PRIVATE KEY`)
            let pem = if label == "PRIVATE KEY" {
                text.contains(" PRIVATE KEY-----")
            } else {
                text.contains(&format!("-----BEGIN {label}-----"))
            };
            if !pem {
                bail!(
                    "{flag} {}: no PEM {} in it (`launch certs` makes them)",
                    path.display(),
                    label.to_lowercase()
                );
            }
        }
        if let Some(mode) = others_may_read(&self.key) {
            tracing::warn!(
                "{}: the private key is readable by others (mode {mode:o}); chmod 600 it",
                self.key.display()
            );
        }
        Ok(())
    }

    /// The Zenoh settings for these credentials (keys under `transport/link/tls`).
    pub fn zenoh_settings(&self) -> anyhow::Result<Vec<(&'static str, String)>> {
        let path = |p: &Path| -> anyhow::Result<String> {
            let absolute = std::path::absolute(p).with_context(|| p.display().to_string())?;
            let text = absolute
                .to_str()
                .with_context(|| format!("{}: not UTF-8", absolute.display()))?;
            Ok(serde_json::to_string(text).expect("a string serialises"))
        };
        Ok(vec![
            ("transport/link/tls/root_ca_certificate", path(&self.ca)?),
            ("transport/link/tls/listen_certificate", path(&self.cert)?),
            ("transport/link/tls/listen_private_key", path(&self.key)?),
            ("transport/link/tls/connect_certificate", path(&self.cert)?),
            ("transport/link/tls/connect_private_key", path(&self.key)?),
            ("transport/link/tls/enable_mtls", "true".into()),
            ("transport/link/tls/verify_name_on_connect", "true".into()),
            ("transport/link/tls/close_link_on_expiration", "true".into()),
        ])
    }
}

/// The permission bits of `path` when its group or others may read it.
fn others_may_read(path: &Path) -> Option<u32> {
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(path).ok()?.permissions().mode() & 0o777;
    (mode & 0o077 != 0).then_some(mode)
}

/// A peer linked to this tunnel's session, as Zenoh last listed it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LinkedPeer {
    /// Its Zenoh id, as the carrier names it.
    pub id: PeerId,
    /// The common name of the certificate it showed (TLS links only).
    pub identity: Option<String>,
    /// Its end of the link, e.g. `tls/127.0.0.1:40312`.
    pub address: String,
    /// The link's transport authenticated the peer (a `tls/` link: this tunnel checks every
    /// TLS peer's certificate against its CA).
    pub authenticated: bool,
}

/// The peers linked to `session` now.
pub fn linked_peers(session: &zenoh::Session) -> Vec<LinkedPeer> {
    session
        .info()
        .links()
        .wait()
        .map(|link| {
            let address = link.dst().to_string();
            LinkedPeer {
                id: PeerId::new(link.zid().to_le_bytes()),
                identity: link.auth_identifier().map(str::to_string),
                authenticated: address.starts_with("tls/"),
                address,
            }
        })
        .collect()
}
