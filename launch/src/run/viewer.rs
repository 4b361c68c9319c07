//! The viewer beside a run (`--foxglove`, `--record`): started before the stack so it sees
//! the first tick, stopped after it with SIGINT so the recording is finished.

use super::sidecar::Sidecar;
use anyhow::bail;
use shared_types::ipc::DOMAIN_ENV;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// What to do with the viewer.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ViewerOptions {
    /// Serve Foxglove's WebSocket protocol on this address.
    pub foxglove: Option<String>,
    /// Record to this MCAP file.
    pub record: Option<PathBuf>,
}

impl ViewerOptions {
    /// Whether the run needs a viewer at all.
    pub fn wanted(&self) -> bool {
        self.foxglove.is_some() || self.record.is_some()
    }
}

/// The address `--foxglove` serves on when none is given: loopback only.
pub const DEFAULT_FOXGLOVE: &str = "127.0.0.1:8765";

/// How long the viewer has to finish its recording once asked to stop.
const STOP_GRACE: Duration = Duration::from_secs(10);

/// A running viewer.
pub(super) struct Viewer {
    sidecar: Sidecar,
}

impl Viewer {
    /// Starts `viewer` on `namespace` in `domain` (the base's) and waits until it has
    /// subscribed (it prints `ready`); a recording gets the files of `attach` (the run's
    /// component configurations).
    pub(super) fn start(
        namespace: &str,
        domain: Option<&str>,
        opts: &ViewerOptions,
        attach: &[&Path],
        logs: &Path,
    ) -> anyhow::Result<Self> {
        if let Some(r) = &opts.record {
            if r.exists() {
                bail!("--record {}: the file exists; not overwritten", r.display());
            }
        }
        if let Some(a) = &opts.foxglove {
            if a.parse::<std::net::SocketAddr>().is_err() {
                bail!("--foxglove {a}: not HOST:PORT (an IP address and a port, e.g. {DEFAULT_FOXGLOVE})");
            }
        }
        let program = super::resolve("viewer");
        let mut command = Command::new(&program);
        command
            .args(["--namespace", namespace])
            .env(DOMAIN_ENV, domain.unwrap_or(""));
        if let Some(a) = &opts.foxglove {
            command.args(["--foxglove", a]);
        }
        if let Some(config) = attach.iter().find(|p| p.ends_with("local_planner.toml")) {
            // the parameters Foxglove lists and changes live, and the footprint drawn
            command.arg("--local-planner-config").arg(config);
        }
        if let Some(r) = &opts.record {
            command.arg("--record").arg(r);
            for a in attach {
                command.arg("--attach").arg(a);
            }
        }
        let sidecar = Sidecar::start("the viewer", command, &logs.join("viewer.log"))?;
        Ok(Self { sidecar })
    }

    /// Asks the viewer to finish (SIGINT), waits for it, and says whether it ended well.
    pub(super) fn stop(self) -> anyhow::Result<()> {
        self.sidecar.stop(STOP_GRACE)
    }
}
