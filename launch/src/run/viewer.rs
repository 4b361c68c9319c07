//! The viewer beside a run (`--foxglove`, `--record`): started before the stack so it sees
//! the first tick, stopped after it with SIGINT so the recording is finished.

use super::supervise::last_error_line;
use anyhow::{bail, Context};
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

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
    child: Child,
    log: PathBuf,
}

impl Viewer {
    /// Starts `viewer` on `namespace` and waits until it has subscribed (it prints `ready`);
    /// a recording gets the files of `attach` (the run's component configurations).
    pub(super) fn start(
        namespace: &str,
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
        let log = logs.join("viewer.log");
        let log_file = std::fs::File::create(&log).with_context(|| log.display().to_string())?;
        let program = super::resolve("viewer");
        let mut command = Command::new(&program);
        command.args(["--namespace", namespace]);
        if let Some(a) = &opts.foxglove {
            command.args(["--foxglove", a]);
            if let Some(config) = attach.iter().find(|p| p.ends_with("local_planner.toml")) {
                // the parameters Foxglove lists and changes live
                command.arg("--local-planner-config").arg(config);
            }
        }
        if let Some(r) = &opts.record {
            command.arg("--record").arg(r);
            for a in attach {
                command.arg("--attach").arg(a);
            }
        }
        let mut child = command
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(log_file)
            .spawn()
            .with_context(|| format!("starting the viewer ({})", program.display()))?;
        let mut line = String::new();
        let stdout = child.stdout.take().expect("stdout is piped");
        std::io::BufReader::new(stdout).read_line(&mut line)?;
        if line.trim() != "ready" {
            let status = child.wait()?;
            let why = last_error_line(&log).unwrap_or_else(|| "no output".into());
            bail!(
                "the viewer exited with {status} before it was ready: {why} (see {})",
                log.display()
            );
        }
        Ok(Self { child, log })
    }

    /// Asks the viewer to finish (SIGINT), waits for it, and says whether it ended well.
    pub(super) fn stop(mut self) -> anyhow::Result<()> {
        // SAFETY: plain kill(2) on our own child's pid.
        unsafe { libc::kill(self.child.id() as i32, libc::SIGINT) };
        let deadline = Instant::now() + STOP_GRACE;
        loop {
            if let Some(status) = self.child.try_wait()? {
                if status.success() {
                    return Ok(());
                }
                let why = last_error_line(&self.log).unwrap_or_else(|| "no output".into());
                bail!(
                    "the viewer ended with {status}: {why} (see {})",
                    self.log.display()
                );
            }
            if Instant::now() >= deadline {
                let _ = self.child.kill();
                let _ = self.child.wait();
                bail!(
                    "the viewer did not finish within {} s of SIGINT and was killed (see {})",
                    STOP_GRACE.as_secs(),
                    self.log.display()
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}
