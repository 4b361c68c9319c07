//! What every binary of the stack does the same way: logs to stderr, and errors turned into
//! one line and an exit code.

/// Logs to stderr through `tracing`, at `RUST_LOG` (default `info`), prefixed with nothing
/// but the level so a launcher can pass lines through with the process's name in front.
pub fn init_logging() {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .without_time()
        .try_init();
}

/// Ends the process: `Ok(code)` exits with `code`; an error prints
/// `program: error: <cause chain>` on one line and exits 1 (bad input, as every CLI of the
/// stack documents).
pub fn exit(program: &str, result: anyhow::Result<i32>) -> ! {
    match result {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            eprintln!("{program}: error: {}", chain.join(": "));
            std::process::exit(1)
        }
    }
}

/// Counts and reports the messages a process refused: logged at most once per topic per
/// [`RejectionReport::LOG_PERIOD`], and announced on `status` (event `rejected`, `value` the
/// process's running total) so the launcher can count them.
#[derive(Debug)]
pub struct RejectionReport {
    process: crate::messages::ProcessKind,
    total: u64,
    seen: Vec<(&'static str, u64, Option<std::time::Instant>)>,
}

impl RejectionReport {
    /// How often one topic's rejections may be logged.
    pub const LOG_PERIOD: std::time::Duration = std::time::Duration::from_secs(5);

    /// A report for `process`.
    pub fn new(process: crate::messages::ProcessKind) -> Self {
        Self {
            process,
            total: 0,
            seen: Vec::new(),
        }
    }

    /// Refusals so far.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// Takes note of `topic`'s subscriber count `rejected_so_far` and its last reason; logs
    /// and announces what is new. Returns how many were new.
    pub fn update(
        &mut self,
        topic: &'static str,
        rejected_so_far: u64,
        last: Option<crate::validate::InvalidMessage>,
        status: &crate::ipc::Publisher<crate::topics::StatusTopic>,
    ) -> u64 {
        let entry = match self.seen.iter().position(|e| e.0 == topic) {
            Some(i) => i,
            None => {
                self.seen.push((topic, 0, None));
                self.seen.len() - 1
            }
        };
        let new = rejected_so_far.saturating_sub(self.seen[entry].1);
        if new == 0 {
            return 0;
        }
        self.seen[entry].1 = rejected_so_far;
        let reason = last.map(|e| e.to_string()).unwrap_or_default();
        self.note(topic, new, &reason, status);
        new
    }

    /// Records `count` refusals of a message on `topic` for `reason` (for refusals decided by
    /// the process itself, e.g. a goal inside an obstacle).
    pub fn note(
        &mut self,
        topic: &'static str,
        count: u64,
        reason: &str,
        status: &crate::ipc::Publisher<crate::topics::StatusTopic>,
    ) {
        self.total += count;
        let entry = match self.seen.iter().position(|e| e.0 == topic) {
            Some(i) => i,
            None => {
                self.seen.push((topic, 0, None));
                self.seen.len() - 1
            }
        };
        let due = self.seen[entry]
            .2
            .is_none_or(|t| t.elapsed() >= Self::LOG_PERIOD);
        if due {
            tracing::warn!(
                "refused a message on {topic}: {reason} ({} refused so far)",
                self.total
            );
            self.seen[entry].2 = Some(std::time::Instant::now());
        }
        let mut s = crate::messages::Status::new(
            self.process,
            crate::messages::StatusEvent::Rejected,
            &format!("{topic}: {reason}"),
        );
        s.value = self.total as f64;
        let _ = status.send(s);
    }
}
