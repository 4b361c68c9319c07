//! How a subscriber waits: [`WaitStrategy`] names the ways, [`Waiter`] holds what adaptive
//! waiting has learned and runs one wait.

use super::node::Node;
use super::poll::wait_fds;
use super::pollers::{PollLease, PollSlot};
use super::timer::TimerLead;
use super::tracking::{Estimate, Ticks};
use super::IpcError;
use crate::clock::monotonic_ns;
use core::time::Duration;
use std::os::fd::RawFd;
use std::time::Instant;

/// How a subscriber waits for its next message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WaitStrategy {
    /// Sleep until notified (an iceoryx2 event: a Unix datagram wakes the process).
    Block,
    /// Poll without sleeping: lowest latency, a whole core. For experiments only.
    Spin,
    /// Learn when the message is due (the period and phase of periodic messages, or the
    /// delay of an answer after its request), sleep until shortly before, poll for a bounded
    /// window, then fall back to sleeping. The default: about `Block`'s CPU at a fraction of
    /// its latency, since no notification is sent while the other side polls
    /// (`docs/latency.md` has the figures).
    #[default]
    Adaptive,
}

impl WaitStrategy {
    /// Every strategy, in the order the benchmark reports them.
    const ALL: [WaitStrategy; 3] = [Self::Adaptive, Self::Block, Self::Spin];

    /// The strategy as the command line and the launch file spell it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Block => "block",
            Self::Spin => "spin",
            Self::Adaptive => "adaptive",
        }
    }
}

/// A wait strategy that is none of `block`, `spin` or `adaptive`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("wait strategy must be block, spin or adaptive, got {0:?}")]
pub struct UnknownWaitStrategy(pub String);

impl std::str::FromStr for WaitStrategy {
    type Err = UnknownWaitStrategy;
    fn from_str(s: &str) -> Result<Self, UnknownWaitStrategy> {
        Self::ALL
            .into_iter()
            .find(|w| w.name() == s)
            .ok_or_else(|| UnknownWaitStrategy(s.to_string()))
    }
}

/// The state of one waiting strategy: what it has learned about when messages arrive.
///
/// Adaptive waiting keeps two estimates, each an exponentially weighted mean with its mean
/// absolute deviation: the delay of an answer after its request, and how far periodic
/// messages arrive from the ticks of a tracked period and phase (`Ticks`). It sleeps (no
/// CPU) until `expected - guard`, polls until
/// `expected + window`, and then sleeps on the notification as `Block` does, so a late
/// or missing message costs at most the window of polling. The guard is a few deviations
/// wide, bounded by [`Waiter::MAX_GUARD`] (periodic messages) or [`Waiter::MAX_ANSWER_GUARD`]
/// (answers). The window is [`Waiter::TICK_WINDOW`] for a periodic message, and for an
/// answer a few deviations wide, at most [`Waiter::MAX_WINDOW`]. Until an estimate is
/// learned it polls the widest: an answer (after the first) from its request for
/// [`Waiter::MAX_WINDOW`], a periodic message from [`Waiter::MAX_GUARD`] before the tick its
/// first two arrivals predict.
///
/// A third estimate is how late this process's own timed sleeps end: on a VM a sleep can end
/// a large share of a tick late, and without it the waiter would wake after the message came
/// and be woken by the notification, as `Block` is. The sleep is cut short by that lateness
/// (mean + 2 deviations, bounded: `TimerLead`).
#[derive(Debug, Clone)]
pub struct Waiter {
    strategy: WaitStrategy,
    delay: Estimate,
    ticks: Ticks,
    timer: TimerLead,
}

/// Where a waiter polls for its next message: from `from`, `guard` before the message is due,
/// until `window` after it is due.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct PollWindow {
    pub(crate) from: Instant,
    pub(crate) guard: Duration,
    pub(crate) window: Duration,
}

impl Waiter {
    /// The longest adaptive polling before a periodic message is due: paid on every tick
    /// whose sender's lateness varies this much.
    pub const MAX_GUARD: Duration = Duration::from_micros(150);
    /// The longest adaptive polling before an answer is due, counted from its request: the
    /// requester polls through most of the other side's compute (a DWA cycle).
    pub const MAX_ANSWER_GUARD: Duration = Duration::from_micros(400);
    /// The longest adaptive polling after an answer is due. It is spent only when the answer
    /// is late, so a long one costs little CPU, and it saves a late answer a second wake-up.
    pub const MAX_WINDOW: Duration = Duration::from_micros(500);
    /// How long adaptive polling goes on after a periodic message is due (at most half its
    /// period): a sender held up by its host for a millisecond or two is still taken by
    /// polling, not by a wake-up. The window is spent only when the message is late, and only
    /// once when the sender stops (its next tick is then expected in the past).
    pub const TICK_WINDOW: Duration = Duration::from_millis(2);
    /// The earliest adaptive waking before a message is due.
    pub const MIN_GUARD: Duration = Duration::from_micros(30);

    /// A waiter with `strategy` and nothing learned yet.
    pub fn new(strategy: WaitStrategy) -> Self {
        Waiter {
            strategy,
            delay: Estimate::default(),
            ticks: Ticks::default(),
            timer: TimerLead::default(),
        }
    }

    /// The strategy.
    pub fn strategy(&self) -> WaitStrategy {
        self.strategy
    }

    /// When the next message is expected, and how long to poll around it; `None` when nothing
    /// is known to poll for (the waiter then sleeps until notified).
    pub(crate) fn expected(&self, sent: Option<Instant>) -> Option<PollWindow> {
        // when it is due, how long until then at most, its spread, and the most to poll before
        let (due, ahead, est, max_guard, tick_window) = match sent {
            Some(sent) if self.delay.ready() => {
                let delay = Duration::from_secs_f64(self.delay.mean.max(0.0));
                (
                    sent + delay,
                    delay,
                    self.delay,
                    Self::MAX_ANSWER_GUARD,
                    None,
                )
            }
            // Still learning the delay, once an answer showed the other side is there: poll
            // from the request for the longest window. Sleeping instead, the first answers
            // were woken by notification, and those few ticks made up much of the slowest 1 %.
            Some(sent) if self.delay.samples > 0 => {
                return Some(PollWindow {
                    from: sent,
                    guard: Duration::ZERO,
                    window: Self::MAX_WINDOW,
                })
            }
            Some(_) => return None,
            None => {
                let (due, learned) = self.ticks.expected()?;
                let period = Duration::from_secs_f64(self.ticks.period.max(0.0));
                let window = Self::TICK_WINDOW.min(period / 2);
                if !learned {
                    // still learning the phase: the widest guard, as for a first answer
                    let guard = Self::MAX_GUARD.min(period);
                    return Some(PollWindow {
                        from: due - guard,
                        guard,
                        window,
                    });
                }
                (
                    due,
                    period,
                    self.ticks.residual,
                    Self::MAX_GUARD,
                    Some(window),
                )
            }
        };
        let spread = Duration::from_secs_f64((4.0 * est.deviation).max(0.0));
        let guard = (spread + Self::MIN_GUARD).min(ahead).min(max_guard);
        let window =
            tick_window.unwrap_or_else(|| (spread * 4 + Self::MIN_GUARD * 2).min(Self::MAX_WINDOW));
        Some(PollWindow {
            from: due - guard,
            guard,
            window,
        })
    }

    pub(crate) fn learn(&mut self, sent: Option<Instant>, now: Instant) {
        match sent {
            Some(sent) => self.delay.add((now - sent).as_secs_f64()),
            None => self.ticks.add(now),
        }
    }

    /// Waits on descriptor `fd` until `try_take` yields or `deadline` passes. `try_take(true)`
    /// may make syscalls (drain notifications); `try_take(false)` must not (it is polled).
    pub(crate) fn wait<T>(
        &mut self,
        fd: RawFd,
        poll_slot: Option<&PollSlot>,
        sent: Option<Instant>,
        deadline: Instant,
        prepare: impl FnOnce(),
        mut try_take: impl FnMut(bool) -> Result<Option<T>, IpcError>,
    ) -> Result<Option<T>, IpcError> {
        let done = |this: &mut Self, v: T| {
            this.learn(sent, Instant::now());
            Ok(Some(v))
        };
        // No syscall before the first look: this is on the critical path when an answer is
        // awaited right after its request. A stale notification is drained before any sleep
        // (it ends the adaptive pre-sleep at once, which then looks again and drains).
        if let Some(v) = try_take(false)? {
            return done(self, v);
        }
        let spin_until = match self.strategy {
            WaitStrategy::Block => None,
            WaitStrategy::Spin => Some(deadline),
            WaitStrategy::Adaptive => match self.expected(sent) {
                None => None,
                Some(PollWindow {
                    from: wake,
                    guard,
                    window,
                }) => {
                    // Sleep until shortly before the message is due, woken early if it comes.
                    // A notification can trail the sample it announces (the sample was taken
                    // by polling before it arrived): such a stale wake-up is consumed and the
                    // sleep goes on, rather than turning into a long poll.
                    let wake = wake.min(deadline);
                    let sleep_until = wake - self.timer.lead();
                    loop {
                        let now = Instant::now();
                        if now >= sleep_until {
                            break;
                        }
                        if wait_fds(&[fd], sleep_until - now)? == 0 {
                            self.timer.woke(sleep_until);
                        } else if let Some(v) = try_take(true)? {
                            return done(self, v);
                        }
                        if Node::termination_requested() {
                            return Ok(None);
                        }
                    }
                    Some((wake + guard + window).min(deadline))
                }
            },
        };
        if let Some(until) = spin_until {
            // while polling, publishers may skip notifying this subscriber; the lease ends
            // (and the loop below looks once more) before any sleep
            let lease = PollLease::new(poll_slot);
            prepare();
            while Instant::now() < until {
                lease.renew(monotonic_ns());
                if let Some(v) = try_take(false)? {
                    drop(lease);
                    return done(self, v);
                }
                if Node::termination_requested() {
                    return Ok(None);
                }
                // Yield rather than spin: a process this one woke is often queued on this
                // CPU (Unix-socket wake-ups are "sync", made for a waker about to sleep), and
                // a spinning waker keeps it from running.
                // SAFETY: sched_yield has no arguments and cannot fail.
                unsafe { libc::sched_yield() };
            }
        }
        loop {
            if let Some(v) = try_take(true)? {
                return done(self, v);
            }
            let now = Instant::now();
            if now >= deadline || Node::termination_requested() {
                return Ok(None);
            }
            wait_fds(&[fd], deadline - now)?;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ipc::test_namespace;
    use crate::topics::OdomTopic;

    #[test]
    fn a_wait_strategy_is_spelt_one_way_on_the_command_line_and_in_launch_files() {
        for w in WaitStrategy::ALL {
            assert_eq!(w.name().parse::<WaitStrategy>(), Ok(w));
            assert_eq!(
                serde_json::to_value(w).unwrap(),
                w.name(),
                "serde spells it too"
            );
        }
        let err = "fast".parse::<WaitStrategy>().unwrap_err().to_string();
        assert!(err.contains("\"fast\""), "{err}");
    }

    #[test]
    fn an_answer_is_polled_for_longer_before_it_is_due_than_a_periodic_message() {
        // both vary by +-60 us: a spread wider than a periodic message's guard allows
        let jitter = |k: u64| Duration::from_micros(120 * (k % 2));
        let t0 = Instant::now();
        let mut answers = Waiter::new(WaitStrategy::Adaptive);
        let mut ticks = Waiter::new(WaitStrategy::Adaptive);
        for k in 0..50 {
            let request = t0 + Duration::from_millis(5 * k);
            answers.learn(
                Some(request),
                request + Duration::from_micros(130) + jitter(k),
            );
            ticks.learn(None, request + jitter(k));
        }
        let request = t0 + Duration::from_secs(1);
        let PollWindow {
            from: _,
            guard: answer_guard,
            window: answer_window,
        } = answers.expected(Some(request)).unwrap();
        let PollWindow {
            from: _,
            guard: tick_guard,
            window: tick_window,
        } = ticks.expected(None).unwrap();
        assert_eq!(tick_guard, Waiter::MAX_GUARD);
        assert!(answer_guard > Waiter::MAX_GUARD, "{answer_guard:?}");
        assert!(
            answer_guard <= Duration::from_micros(300),
            "{answer_guard:?}"
        );
        // after it is due, a late message of either kind is polled for well past the guard;
        // a late tick for up to half the period (its sender was held up)
        assert!(answer_window > 2 * Waiter::MAX_GUARD && answer_window <= Waiter::MAX_WINDOW);
        assert_eq!(
            tick_window,
            Waiter::TICK_WINDOW.min(Duration::from_micros(2500))
        );
    }

    #[test]
    fn a_waiter_still_learning_polls_widest_for_first_answers_and_ticks() {
        let t0 = Instant::now();
        let mut waiter = Waiter::new(WaitStrategy::Adaptive);
        // an answer: nothing to go on before the first (the other side may not be there)
        assert!(waiter.expected(Some(t0)).is_none());
        waiter.learn(Some(t0), t0 + Duration::from_micros(200));
        // then from its request, for the longest window
        let t1 = t0 + Duration::from_millis(5);
        let PollWindow {
            from: poll_from,
            guard,
            window,
        } = waiter.expected(Some(t1)).unwrap();
        assert_eq!(
            (poll_from, guard, window),
            (t1, Duration::ZERO, Waiter::MAX_WINDOW)
        );
        // a periodic message: nothing to go on before two arrivals give a period
        assert!(waiter.expected(None).is_none());
        waiter.learn(None, t0);
        assert!(waiter.expected(None).is_none());
        waiter.learn(None, t0 + Duration::from_millis(5));
        // then the widest guard before the next tick, and the tick window after it
        let PollWindow {
            from: poll_from,
            guard,
            window,
        } = waiter.expected(None).unwrap();
        assert_eq!(guard, Waiter::MAX_GUARD);
        assert_eq!(poll_from + guard, t0 + Duration::from_millis(10));
        assert_eq!(window, Waiter::TICK_WINDOW);
        // once learned, the guard narrows to the arrivals' spread (here none)
        for k in 2..20 {
            waiter.learn(None, t0 + Duration::from_millis(5 * k));
        }
        let PollWindow { guard, .. } = waiter.expected(None).unwrap();
        assert!(
            guard < Waiter::MIN_GUARD + Duration::from_micros(5),
            "{guard:?}"
        );
    }

    #[test]
    fn a_periodic_sender_that_stopped_is_polled_for_once_at_most() {
        let ns = test_namespace("stopped");
        let node = Node::new(&ns, "n").unwrap();
        let _odom_pub = node.publisher::<OdomTopic>().unwrap();
        let odom_sub = node.subscriber::<OdomTopic>().unwrap();
        let mut waiter = Waiter::new(WaitStrategy::Adaptive);
        // 200 Hz ticks up to now; then the sender stops
        let now = Instant::now();
        for k in (1..=100u64).rev() {
            waiter.learn(None, now - Duration::from_millis(5 * k));
        }
        let PollWindow {
            from: poll_from,
            guard,
            window,
        } = waiter.expected(None).unwrap();
        assert_eq!(window, Waiter::TICK_WINDOW);
        // the first wait polls through its window and sleeps out the rest
        let got = odom_sub
            .wait_with(
                &mut waiter,
                None,
                poll_from + guard + window + Duration::from_millis(5),
            )
            .unwrap();
        assert!(got.is_none());
        // later waits expect nothing they could poll for: the next tick lies in the past
        let PollWindow {
            from: poll_from,
            guard,
            window,
        } = waiter.expected(None).unwrap();
        assert!(poll_from + guard + window < Instant::now());
    }

    /// Arrival `k` of a sender ticking every 5 ms whose timer wakes it `late(k)` us late.
    fn arrival(t0: Instant, k: u64, late: impl Fn(u64) -> u64) -> Instant {
        t0 + Duration::from_millis(5 * k) + Duration::from_micros(late(k))
    }

    #[test]
    fn after_a_late_tick_the_next_message_is_expected_on_time() {
        // lateness 60-80 us, and every 10th tick 300 us: the sender's timer on a VM
        let late = |k: u64| if k % 10 == 9 { 300 } else { 60 + 20 * (k % 2) };
        let t0 = Instant::now();
        let mut waiter = Waiter::new(WaitStrategy::Adaptive);
        for k in 0..200 {
            waiter.learn(None, arrival(t0, k, late));
        }
        // tick 199 was late; 200 comes 60 us late again: the polling must start before it,
        // where the last arrival plus the period would have been 240 us after it
        let PollWindow {
            from: poll_from,
            guard,
            window,
        } = waiter.expected(None).unwrap();
        let on_time = arrival(t0, 200, late);
        assert!(poll_from <= on_time, "{:?} after it", poll_from - on_time);
        assert!(on_time - poll_from <= guard + Duration::from_micros(60));
        // and the late tick is still polled for when it comes
        assert!(poll_from + guard + window >= arrival(t0, 200, |_| 300));
    }

    #[test]
    fn a_track_settles_from_its_first_ticks_when_their_lateness_alternates() {
        // lateness alternating 60 and 180 us: the first interval is 120 us off the period
        let late = |k: u64| if k.is_multiple_of(2) { 60 } else { 180 };
        let t0 = Instant::now();
        let mut waiter = Waiter::new(WaitStrategy::Adaptive);
        for k in 0..12 {
            waiter.learn(None, arrival(t0, k, late));
        }
        // after a dozen ticks it is expected between its two latenesses, and polled for
        let PollWindow {
            from: poll_from,
            guard,
            window: _,
        } = waiter.expected(None).expect("tracked after 12 ticks");
        let due = poll_from + guard;
        let slack = Duration::from_micros(10);
        assert!(due + slack >= arrival(t0, 12, |_| 60), "{:?}", due);
        assert!(due <= arrival(t0, 12, |_| 180) + slack);
        assert!(poll_from <= arrival(t0, 12, late));
    }

    #[test]
    fn a_changed_period_or_phase_is_learned_again() {
        let t0 = Instant::now();
        let mut waiter = Waiter::new(WaitStrategy::Adaptive);
        for k in 0..50 {
            waiter.learn(None, arrival(t0, k, |_| 70));
        }
        // the sender moves to 10 ms ticks, starting 2.3 ms off the old phase
        let t1 = arrival(t0, 50, |_| 2370);
        let at = |k: u64| t1 + Duration::from_millis(10 * k);
        for k in 0..30 {
            waiter.learn(None, at(k));
        }
        let PollWindow {
            from: poll_from,
            guard: _,
            window: _,
        } = waiter.expected(None).unwrap();
        assert!(poll_from <= at(30) && at(30) - poll_from <= Waiter::MAX_GUARD * 2);
    }
}
