//! `certs`: a certificate authority and one certificate per host for the tunnels' mutual
//! TLS (rcgen, ECDSA P-256).
//!
//! The folder gets `ca.pem` (every host needs it), `ca.key` (keep it off the robots: whoever
//! holds it can make a peer), and `HOST.pem` / `HOST.key` per host. Keys are written
//! readable by their owner only (0600). A folder that already holds `ca.pem` and `ca.key`
//! keeps its CA: only the hosts' certificates are made again (rotation).

use anyhow::{bail, Context};
use rcgen::{
    BasicConstraints, CertificateParams, DistinguishedName, DnType, ExtendedKeyUsagePurpose, IsCa,
    Issuer, KeyPair, KeyUsagePurpose, SanType,
};
use std::io::Write;
use std::net::IpAddr;
use std::path::{Path, PathBuf};
use time::{Duration, OffsetDateTime};

/// The CA's name, the issuer of every host certificate.
const CA_NAME: &str = "zeronav tunnel CA";
/// How long a CA made here is valid [days].
const CA_DAYS: i64 = 3650;

/// One host to make a certificate for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Host {
    /// Its name: the certificate's common name, the identity the report shows.
    pub name: String,
    /// The addresses peers connect to it on, besides loopback (which every certificate
    /// carries, for a run on one machine).
    pub addresses: Vec<IpAddr>,
}

/// What [`make`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Made {
    /// `ca.pem`.
    pub ca: PathBuf,
    /// Whether the CA was made now (not found in the folder).
    pub new_ca: bool,
    /// Per host: its name, certificate and key.
    pub hosts: Vec<(String, PathBuf, PathBuf)>,
}

/// Checks a host name: a certificate's name and a file's, so letters, digits, `-` and `.`.
pub fn check_host_name(name: &str) -> anyhow::Result<()> {
    let fine = !name.is_empty()
        && name.len() <= 63
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '.')
        && !name.starts_with(['-', '.'])
        && name != "ca";
    if !fine {
        bail!("host {name:?}: a name of letters, digits, '-' and '.' (not \"ca\"), at most 63");
    }
    Ok(())
}

/// Makes (or keeps) the CA in `dir` and a certificate valid `days` days for each host.
pub fn make(dir: &Path, hosts: &[Host], days: u32) -> anyhow::Result<Made> {
    if hosts.is_empty() {
        bail!("no host: name them with --hosts, e.g. --hosts robot,server");
    }
    for h in hosts {
        check_host_name(&h.name)?;
    }
    if days == 0 {
        bail!("--days 0: a certificate must be valid for at least a day");
    }
    std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    let (ca_pem, ca_key) = (dir.join("ca.pem"), dir.join("ca.key"));
    let new_ca = !(ca_pem.exists() && ca_key.exists());
    let ca_params = ca_params()?;
    let ca_signing_key = if new_ca {
        let key = KeyPair::generate().context("generating the CA's key")?;
        let cert = ca_params.self_signed(&key).context("signing the CA")?;
        write_private(&ca_key, &key.serialize_pem())?;
        write_public(&ca_pem, &cert.pem())?;
        key
    } else {
        let pem = std::fs::read_to_string(&ca_key).with_context(|| ca_key.display().to_string())?;
        KeyPair::from_pem(&pem).with_context(|| format!("{}: not a key", ca_key.display()))?
    };
    let issuer = Issuer::new(ca_params, ca_signing_key);
    let now = OffsetDateTime::now_utc();
    let mut made = Vec::new();
    for host in hosts {
        let mut params = CertificateParams::new(vec![host.name.clone(), "localhost".into()])
            .with_context(|| format!("host {}", host.name))?;
        let loopback: [IpAddr; 2] = [[127, 0, 0, 1].into(), std::net::Ipv6Addr::LOCALHOST.into()];
        for ip in loopback.iter().chain(&host.addresses) {
            params.subject_alt_names.push(SanType::IpAddress(*ip));
        }
        params.distinguished_name = DistinguishedName::new();
        params
            .distinguished_name
            .push(DnType::CommonName, host.name.as_str());
        params.not_before = now - Duration::minutes(5);
        params.not_after = now + Duration::days(i64::from(days));
        params.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        // each tunnel both listens and connects
        params.extended_key_usages = vec![
            ExtendedKeyUsagePurpose::ServerAuth,
            ExtendedKeyUsagePurpose::ClientAuth,
        ];
        params.use_authority_key_identifier_extension = true;
        let key = KeyPair::generate().context("generating a host's key")?;
        let cert = params
            .signed_by(&key, &issuer)
            .with_context(|| format!("signing {}'s certificate", host.name))?;
        let (pem, key_path) = (
            dir.join(format!("{}.pem", host.name)),
            dir.join(format!("{}.key", host.name)),
        );
        write_private(&key_path, &key.serialize_pem())?;
        write_public(&pem, &cert.pem())?;
        made.push((host.name.clone(), pem, key_path));
    }
    Ok(Made {
        ca: ca_pem,
        new_ca,
        hosts: made,
    })
}

/// The CA's parameters: the same name every time, so a CA kept in the folder signs again.
fn ca_params() -> anyhow::Result<CertificateParams> {
    let mut params = CertificateParams::new(Vec::<String>::new())?;
    params.distinguished_name = DistinguishedName::new();
    params.distinguished_name.push(DnType::CommonName, CA_NAME);
    params.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
    params.key_usages = vec![
        KeyUsagePurpose::KeyCertSign,
        KeyUsagePurpose::CrlSign,
        KeyUsagePurpose::DigitalSignature,
    ];
    let now = OffsetDateTime::now_utc();
    params.not_before = now - Duration::minutes(5);
    params.not_after = now + Duration::days(CA_DAYS);
    Ok(params)
}

/// Writes a key readable by its owner only: created 0600 beside its final name, then
/// renamed over it (a reader never sees half a key, nor a key with looser permissions).
fn write_private(path: &Path, text: &str) -> anyhow::Result<()> {
    use std::os::unix::fs::OpenOptionsExt;
    let tmp = path.with_extension("key.tmp");
    let _ = std::fs::remove_file(&tmp);
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(&tmp)
        .with_context(|| tmp.display().to_string())?;
    file.write_all(text.as_bytes())
        .and_then(|()| file.sync_all())
        .with_context(|| tmp.display().to_string())?;
    std::fs::rename(&tmp, path).with_context(|| path.display().to_string())
}

/// Writes a certificate, whole or not at all.
fn write_public(path: &Path, text: &str) -> anyhow::Result<()> {
    let tmp = path.with_extension("pem.tmp");
    std::fs::write(&tmp, text).with_context(|| tmp.display().to_string())?;
    std::fs::rename(&tmp, path).with_context(|| path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("zeronav-certs-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_ca_and_a_certificate_per_host_with_private_keys() {
        let dir = temp_dir("make");
        let hosts = [
            Host {
                name: "robot".into(),
                addresses: vec![],
            },
            Host {
                name: "server".into(),
                addresses: vec!["10.0.0.2".parse().unwrap()],
            },
        ];
        let made = make(&dir, &hosts, 30).unwrap();
        assert!(made.new_ca);
        assert_eq!(made.hosts.len(), 2);
        for (_, pem, key) in &made.hosts {
            let text = std::fs::read_to_string(pem).unwrap();
            assert!(text.starts_with("-----BEGIN CERTIFICATE-----"), "{text}");
            let mode = std::fs::metadata(key).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode, 0o600, "{}", key.display());
        }
        let ca_key = std::fs::metadata(dir.join("ca.key")).unwrap();
        assert_eq!(ca_key.permissions().mode() & 0o777, 0o600);
        // again: the CA is kept, the hosts' certificates are new
        let ca = std::fs::read_to_string(&made.ca).unwrap();
        let robot = std::fs::read_to_string(&made.hosts[0].1).unwrap();
        let again = make(&dir, &hosts[..1], 30).unwrap();
        assert!(!again.new_ca);
        assert_eq!(std::fs::read_to_string(&again.ca).unwrap(), ca);
        assert_ne!(std::fs::read_to_string(&again.hosts[0].1).unwrap(), robot);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_hosts_and_days_are_refused() {
        let dir = temp_dir("bad");
        for name in ["", "ca", "a b", "../x", "-x"] {
            let host = Host {
                name: name.into(),
                addresses: vec![],
            };
            let e = make(&dir, &[host], 30).unwrap_err();
            assert!(e.to_string().contains(&format!("{name:?}")), "{e}");
        }
        assert!(make(&dir, &[], 30).is_err());
        let host = Host {
            name: "robot".into(),
            addresses: vec![],
        };
        assert!(make(&dir, &[host], 0)
            .unwrap_err()
            .to_string()
            .contains("--days"));
        assert!(
            !dir.join("ca.pem").exists(),
            "nothing written for bad input"
        );
    }
}
