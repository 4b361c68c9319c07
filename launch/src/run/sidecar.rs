//! Processes beside the stack (the viewer, the tunnels): started before it, each ready once
//! it prints `ready` on stdout, stopped after it with SIGINT so it finishes what it writes.

use super::supervise::last_error_line;
use anyhow::{bail, Context};
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running process beside the stack.
pub(super) struct Sidecar {
    /// What it is, for messages ("the viewer", "the tunnel of domain robot").
    what: String,
    child: Child,
    log: PathBuf,
}

impl Sidecar {
    /// Starts `command` with its stderr in `log` and waits until it prints `ready`.
    pub(super) fn start(what: &str, mut command: Command, log: &Path) -> anyhow::Result<Self> {
        let log_file = std::fs::File::create(log).with_context(|| log.display().to_string())?;
        let mut child = command
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(log_file)
            .spawn()
            .with_context(|| format!("starting {what} ({:?})", command.get_program()))?;
        let mut line = String::new();
        let stdout = child.stdout.take().expect("stdout is piped");
        std::io::BufReader::new(stdout).read_line(&mut line)?;
        if line.trim() != "ready" {
            let status = child.wait()?;
            let why = last_error_line(log).unwrap_or_else(|| "no output".into());
            bail!(
                "{what} exited with {status} before it was ready: {why} (see {})",
                log.display()
            );
        }
        Ok(Self {
            what: what.to_string(),
            child,
            log: log.to_path_buf(),
        })
    }

    /// Asks it to finish (SIGINT), waits up to `grace` (then kills it), and says whether it
    /// ended well.
    pub(super) fn stop(mut self, grace: Duration) -> anyhow::Result<()> {
        // SAFETY: plain kill(2) on our own child's pid.
        unsafe { libc::kill(self.child.id() as i32, libc::SIGINT) };
        let deadline = Instant::now() + grace;
        loop {
            if let Some(status) = self.child.try_wait()? {
                if status.success() {
                    return Ok(());
                }
                let why = last_error_line(&self.log).unwrap_or_else(|| "no output".into());
                bail!(
                    "{} ended with {status}: {why} (see {})",
                    self.what,
                    self.log.display()
                );
            }
            if Instant::now() >= deadline {
                let _ = self.child.kill();
                let _ = self.child.wait();
                bail!(
                    "{} did not finish within {} s of SIGINT and was killed (see {})",
                    self.what,
                    grace.as_secs(),
                    self.log.display()
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}
