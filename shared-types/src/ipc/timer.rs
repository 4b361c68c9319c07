//! Timed sleeps that end when they should: absolute deadlines on the monotonic clock, no timer
//! slack, and a lead learned from how late this process's sleeps have ended.

use super::tracking::Estimate;
use core::time::Duration;
use std::time::Instant;

/// Makes the calling thread's timed sleeps (and those of threads it starts later) end when
/// asked, not up to 50 us later (Linux's default timer slack).
pub fn without_timer_slack() {
    // SAFETY: prctl with PR_SET_TIMERSLACK takes a plain integer.
    unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong) };
}

/// Sleeps until `deadline` on the monotonic clock (an absolute deadline: periodic loops do
/// not drift by the time their work took).
pub fn sleep_until(deadline: Instant) {
    let now = Instant::now();
    if deadline <= now {
        return;
    }
    let target = crate::clock::monotonic_ns() + (deadline - now).as_nanos() as u64;
    let ts = libc::timespec {
        tv_sec: (target / 1_000_000_000) as libc::time_t,
        tv_nsec: (target % 1_000_000_000) as libc::c_long,
    };
    // SAFETY: a valid timespec; EINTR just ends the sleep early.
    unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            std::ptr::null_mut(),
        )
    };
}

/// How late this process's timed sleeps end, learned from them: a sleep meant to end by a
/// time is asked to end this much earlier.
#[derive(Debug, Clone, Default)]
pub(crate) struct TimerLead {
    oversleep: Estimate,
}

impl TimerLead {
    /// The most a sleep is cut short.
    const MAX: Duration = Duration::from_micros(250);

    /// How much earlier than it must end to ask a sleep to end.
    pub(crate) fn lead(&self) -> Duration {
        if !self.oversleep.ready() {
            return Duration::ZERO;
        }
        let lead = self.oversleep.mean + 2.0 * self.oversleep.deviation;
        Duration::from_secs_f64(lead.max(0.0)).min(Self::MAX)
    }

    /// Learns from a sleep asked to end at `asked` that has just ended on its timer.
    pub(crate) fn woke(&mut self, asked: Instant) {
        let late = Instant::now().saturating_duration_since(asked);
        self.oversleep.add(late.as_secs_f64());
    }
}

/// A periodic loop's sleeps, ending on its ticks rather than up to a timer's lateness after
/// them.
///
/// It sleeps until shortly before each tick, by the lateness its timer has shown, and yields
/// the CPU until the tick. A sender publishing on its ticks lets a receiver waiting adaptively
/// expect each message closely (`docs/latency.md`).
#[derive(Debug, Default)]
pub struct Ticker {
    timer: TimerLead,
}

impl Ticker {
    /// A ticker with nothing learned yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sleeps until `tick`.
    pub fn sleep_until(&mut self, tick: Instant) {
        let wake = tick.checked_sub(self.timer.lead()).unwrap_or(tick);
        if wake > Instant::now() {
            sleep_until(wake);
            self.timer.woke(wake);
        }
        while Instant::now() < tick {
            // SAFETY: sched_yield has no arguments and cannot fail.
            unsafe { libc::sched_yield() };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ticker_never_ends_a_sleep_before_its_tick() {
        let mut ticker = Ticker::new();
        let mut tick = Instant::now();
        for _ in 0..30 {
            tick += Duration::from_millis(2);
            ticker.sleep_until(tick);
            assert!(Instant::now() >= tick);
        }
        // by now it has learned to wake early and yields the rest of the way
        assert!(ticker.timer.oversleep.ready());
    }

    #[test]
    fn the_timer_lead_is_the_lateness_seen_and_bounded() {
        let mut timer = TimerLead::default();
        assert_eq!(timer.lead(), Duration::ZERO, "nothing learned: no lead");
        for _ in 0..Estimate::WARMUP {
            timer.oversleep.add(100e-6);
        }
        assert_eq!(timer.lead(), Duration::from_micros(100));
        for _ in 0..50 {
            timer.oversleep.add(5e-3);
        }
        assert_eq!(timer.lead(), TimerLead::MAX);
    }
}
