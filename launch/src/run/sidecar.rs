//! Processes beside the stack (the viewer, the tunnels): started before it, each ready once
//! it prints `ready` on stdout, stopped after it with SIGINT so it finishes what it writes.

use super::supervise::last_error_line;
use anyhow::{bail, Context};
use std::io::Read;
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// How long a process beside the stack has to print `ready`.
const READY_TIMEOUT: Duration = Duration::from_secs(20);

/// A running process beside the stack.
pub(super) struct Sidecar {
    /// What it is, for messages ("the viewer", "the tunnel of domain robot").
    what: String,
    /// How it is started, again when it is restarted.
    command: Command,
    child: Child,
    /// Its stdout, held open: it may say more than `ready`.
    _stdout: ChildStdout,
    log: PathBuf,
}

impl Sidecar {
    /// Starts `command` with its stderr in `log` and waits until it prints `ready`.
    pub(super) fn start(what: &str, mut command: Command, log: &Path) -> anyhow::Result<Self> {
        let log_file = std::fs::File::create(log).with_context(|| log.display().to_string())?;
        let (child, stdout) = spawn_ready(what, &mut command, log_file, log)?;
        Ok(Self {
            what: what.to_string(),
            command,
            child,
            _stdout: stdout,
            log: log.to_path_buf(),
        })
    }

    /// What it is.
    pub(super) fn what(&self) -> &str {
        &self.what
    }

    /// How it ended, once it has.
    pub(super) fn exited(&mut self) -> Option<ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// Kills it (SIGKILL), as a fault to recover from.
    pub(super) fn kill(&mut self) {
        let _ = self.child.kill();
    }

    /// Starts it again after it ended, its log continued, and waits until it is ready.
    pub(super) fn restart(&mut self) -> anyhow::Result<()> {
        let log_file = std::fs::File::options()
            .append(true)
            .open(&self.log)
            .with_context(|| self.log.display().to_string())?;
        let (child, stdout) = spawn_ready(&self.what, &mut self.command, log_file, &self.log)?;
        self.child = child;
        self._stdout = stdout;
        Ok(())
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

/// Spawns `command` (stderr to `log_file`) and waits until it prints `ready`; a process that
/// ends first or says nothing for [`READY_TIMEOUT`] is an error naming its log's last error.
fn spawn_ready(
    what: &str,
    command: &mut Command,
    log_file: std::fs::File,
    log: &Path,
) -> anyhow::Result<(Child, ChildStdout)> {
    let mut child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(log_file)
        .spawn()
        .with_context(|| format!("starting {what} ({:?})", command.get_program()))?;
    let mut stdout = child.stdout.take().expect("stdout is piped");
    let said = read_line_within(&mut stdout, READY_TIMEOUT);
    if said.as_deref().is_ok_and(|line| line.trim() == "ready") {
        return Ok((child, stdout));
    }
    let _ = child.kill();
    let status = child.wait()?;
    let why = last_error_line(log).unwrap_or_else(|| "no output".into());
    match said {
        Err(e) => bail!(
            "{what} was not ready ({e}; {status}): {why} (see {})",
            log.display()
        ),
        Ok(_) => bail!(
            "{what} exited with {status} before it was ready: {why} (see {})",
            log.display()
        ),
    }
}

/// The first line `from` says (without waiting for more once it ends), or an error when
/// nothing ends a line within `limit`.
fn read_line_within(from: &mut ChildStdout, limit: Duration) -> anyhow::Result<String> {
    let deadline = Instant::now() + limit;
    let mut line = Vec::new();
    let mut byte = [0u8; 1];
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            bail!("nothing within {} s", limit.as_secs());
        }
        let mut pfd = libc::pollfd {
            fd: from.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd, on a descriptor `from` owns for this call.
        let n = unsafe { libc::poll(&mut pfd, 1, left.as_millis().min(i32::MAX as u128) as i32) };
        if n < 0 {
            let e = std::io::Error::last_os_error();
            if e.kind() == std::io::ErrorKind::Interrupted {
                continue;
            }
            return Err(e.into());
        }
        if n == 0 {
            continue;
        }
        // readable: one byte at a time, so nothing past the line is taken
        match from.read(&mut byte)? {
            0 => return Ok(String::from_utf8_lossy(&line).into_owned()),
            _ if byte[0] == b'\n' => return Ok(String::from_utf8_lossy(&line).into_owned()),
            _ => line.push(byte[0]),
        }
    }
}
