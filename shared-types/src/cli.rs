//! What every binary of the stack does the same way: logs to stderr, errors turned into one
//! line and an exit code, and refused messages reported.

use crate::ipc::{Publisher, Rejecting};
use crate::messages::{ProcessKind, Status, StatusEvent};
use crate::topics::StatusTopic;
use std::time::{Duration, Instant};

/// Logs to stderr through `tracing`, at `RUST_LOG` (default `info`), prefixed with nothing
/// but the level so a launcher can pass lines through with the process's name in front.
pub fn init_logging() {
    init_logging_filtered("info");
}

/// As [`init_logging`], with `default_filter` (an `EnvFilter` directive such as
/// `info,rustdds=warn`) where `RUST_LOG` is unset: for a process whose libraries log their
/// routine at `info`.
pub fn init_logging_filtered(default_filter: &str) {
    init_logging_observed(default_filter, tracing_subscriber::layer::Identity::new());
}

/// As [`init_logging_filtered`], with `observer` beside the log: a layer that sees the events
/// its own filter lets through, whatever `RUST_LOG` says (a tunnel learns of the peers its
/// TLS link refused from the link's warnings).
pub fn init_logging_observed<L>(default_filter: &str, observer: L)
where
    L: tracing_subscriber::Layer<tracing_subscriber::Registry> + Send + Sync + 'static,
{
    use tracing_subscriber::layer::SubscriberExt;
    use tracing_subscriber::util::SubscriberInitExt;
    use tracing_subscriber::{EnvFilter, Layer};
    let filter =
        EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(default_filter));
    let log = tracing_subscriber::fmt::layer()
        .with_writer(std::io::stderr)
        .with_target(false)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .without_time()
        .with_filter(filter);
    let _ = tracing_subscriber::registry()
        .with(observer)
        .with(log)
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
    process: ProcessKind,
    total: u64,
    topics: Vec<TopicRejections>,
}

/// What a [`RejectionReport`] knows of one topic.
#[derive(Debug)]
struct TopicRejections {
    topic: &'static str,
    /// The subscriber's count when last looked at.
    counted: u64,
    last_logged: Option<Instant>,
}

impl RejectionReport {
    /// How often one topic's rejections may be logged.
    pub const LOG_PERIOD: Duration = Duration::from_secs(5);

    /// A report for `process`.
    pub fn new(process: ProcessKind) -> Self {
        Self {
            process,
            total: 0,
            topics: Vec::new(),
        }
    }

    /// Refusals so far.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// Takes note of what `subscriber` (of `topic`) refused since the last look; logs and
    /// announces what is new. Returns how many were new.
    pub fn check(
        &mut self,
        topic: &'static str,
        subscriber: &dyn Rejecting,
        status: &Publisher<StatusTopic>,
    ) -> u64 {
        let so_far = subscriber.rejected();
        let entry = self.entry(topic);
        let new = so_far.saturating_sub(entry.counted);
        if new == 0 {
            return 0;
        }
        entry.counted = so_far;
        let reason = subscriber
            .take_rejection()
            .map(|e| e.to_string())
            .unwrap_or_default();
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
        status: &Publisher<StatusTopic>,
    ) {
        self.total += count;
        let total = self.total;
        let entry = self.entry(topic);
        if entry
            .last_logged
            .is_none_or(|t| t.elapsed() >= Self::LOG_PERIOD)
        {
            tracing::warn!("refused a message on {topic}: {reason} ({total} refused so far)");
            entry.last_logged = Some(Instant::now());
        }
        let mut s = Status::new(
            self.process,
            StatusEvent::Rejected,
            &format!("{topic}: {reason}"),
        );
        s.value = total as f64;
        let _ = status.send(s);
    }

    fn entry(&mut self, topic: &'static str) -> &mut TopicRejections {
        let i = match self.topics.iter().position(|e| e.topic == topic) {
            Some(i) => i,
            None => {
                self.topics.push(TopicRejections {
                    topic,
                    counted: 0,
                    last_logged: None,
                });
                self.topics.len() - 1
            }
        };
        &mut self.topics[i]
    }
}
