//! The round trip of `launch bench latency`'s transport cases that run over another
//! middleware (ROS 2's DDS in ros2-bridge, Zenoh in the tunnel), each in a pair of processes of
//! its own: a base-like side sends odometry-sized messages at a rate and waits for the
//! answer to each from a planner-like side (`bench-echo`) that answers at once. The
//! middleware is behind [`PingLink`]; the pacing, the warm-up, the answer matching and the
//! CPU accounting are here, the same for every case.

use crate::clock::{monotonic_ns, process_cpu_seconds};
use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::{Duration, Instant};

/// How long the base-like side waits for the first answer (the middleware's discovery and
/// matching) and for any later one.
pub const ANSWER_TIMEOUT: Duration = Duration::from_secs(20);

/// What the base-like side measured (printed as JSON by `bench-ping`): every counted round
/// trip, and the CPU both processes used over the wall time that counted them.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PingResult {
    /// Round trips \[ns\], in order.
    pub round_trips_ns: Vec<u64>,
    /// CPU time of both processes while counting \[s\].
    pub cpu_s: f64,
    /// Wall time while counting \[s\].
    pub wall_s: f64,
}

/// One middleware's half of the round trip, on the base-like side.
pub trait PingLink {
    /// Sends the odometry-sized message number `seq`.
    fn send(&mut self, seq: u64) -> anyhow::Result<()>;
    /// The number of the message the next answer answers, or `None` once `deadline` passed
    /// without one.
    fn answer_until(&mut self, deadline: Instant) -> anyhow::Result<Option<u64>>;
}

/// Opens the link (`open`, before the peer, which connects to it), starts `echo_exe
/// bench-echo`, then makes `warmup + ticks` round trips at `rate`, the last `ticks` counted;
/// the peer is stopped (SIGTERM) whatever happens.
pub fn ping<L: PingLink>(
    echo_exe: &Path,
    echo_args: &[String],
    ticks: u64,
    rate: f64,
    warmup: u64,
    open: impl FnOnce() -> anyhow::Result<L>,
) -> anyhow::Result<PingResult> {
    let mut link = open()?;
    let mut peer = std::process::Command::new(echo_exe)
        .arg("bench-echo")
        .args(echo_args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .spawn()
        .with_context(|| format!("starting {} bench-echo", echo_exe.display()))?;
    let result = round_trips(&mut link, peer.id(), ticks, rate, warmup, ANSWER_TIMEOUT);
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(peer.id() as i32, libc::SIGTERM) };
    let _ = peer.wait();
    result
}

fn round_trips(
    link: &mut impl PingLink,
    peer: u32,
    ticks: u64,
    rate: f64,
    warmup: u64,
    answer_timeout: Duration,
) -> anyhow::Result<PingResult> {
    let period = Duration::from_secs_f64(1.0 / rate);
    // discovery: a message each period until the first answer comes back
    let matched = Instant::now() + answer_timeout;
    let mut seq = 0u64;
    loop {
        seq += 1;
        link.send(seq)?;
        if link.answer_until(Instant::now() + period)?.is_some() {
            break;
        }
        if Instant::now() > matched {
            bail!("no answer from the planner-like side within {answer_timeout:?}");
        }
    }
    let both_cpu = || process_cpu_seconds(std::process::id()) + process_cpu_seconds(peer);
    let mut out = PingResult {
        round_trips_ns: Vec::with_capacity(ticks as usize),
        cpu_s: 0.0,
        wall_s: 0.0,
    };
    let mut next = Instant::now();
    let (mut t0, mut cpu0) = (Instant::now(), both_cpu());
    for i in 0..warmup + ticks {
        if i == warmup {
            (t0, cpu0) = (Instant::now(), both_cpu());
        }
        next += period;
        seq += 1;
        let sent = monotonic_ns();
        link.send(seq)?;
        // the answer to this message (an older one's, late, is skipped)
        let round_trip = loop {
            match link.answer_until(Instant::now() + answer_timeout)? {
                Some(answered) if answered == seq => break monotonic_ns() - sent,
                Some(_) => continue,
                None => bail!("message {seq} got no answer within {answer_timeout:?}"),
            }
        };
        if i >= warmup {
            out.round_trips_ns.push(round_trip);
        }
        if let Some(left) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(left);
        }
    }
    out.wall_s = t0.elapsed().as_secs_f64();
    out.cpu_s = both_cpu() - cpu0;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::VecDeque;

    /// A link that answers every message at once, and before one of them a stale answer.
    struct Loopback {
        answers: VecDeque<u64>,
        sent: u64,
    }

    impl PingLink for Loopback {
        fn send(&mut self, seq: u64) -> anyhow::Result<()> {
            self.sent += 1;
            if seq == 5 {
                self.answers.push_back(2); // late, for an earlier message
            }
            self.answers.push_back(seq);
            Ok(())
        }
        fn answer_until(&mut self, _: Instant) -> anyhow::Result<Option<u64>> {
            Ok(self.answers.pop_front())
        }
    }

    #[test]
    fn the_round_trips_counted_are_the_ticks_after_the_warm_up() {
        let mut link = Loopback {
            answers: VecDeque::new(),
            sent: 0,
        };
        let r = round_trips(
            &mut link,
            std::process::id(),
            6,
            10_000.0,
            3,
            ANSWER_TIMEOUT,
        )
        .unwrap();
        assert_eq!(r.round_trips_ns.len(), 6);
        // one message to match, then the warm-up and the counted ticks
        assert_eq!(link.sent, 1 + 3 + 6);
        assert!(r.wall_s > 0.0 && r.cpu_s >= 0.0);
    }

    #[test]
    fn a_link_that_never_answers_is_an_error_not_a_hang() {
        struct Silent;
        impl PingLink for Silent {
            fn send(&mut self, _: u64) -> anyhow::Result<()> {
                Ok(())
            }
            fn answer_until(&mut self, _: Instant) -> anyhow::Result<Option<u64>> {
                Ok(None)
            }
        }
        // the match phase gives up once the timeout passed
        let timeout = Duration::from_millis(20);
        let e = round_trips(&mut Silent, std::process::id(), 1, 1e3, 0, timeout).unwrap_err();
        assert!(e.to_string().contains("no answer"), "{e}");
    }
}
