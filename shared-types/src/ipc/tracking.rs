//! The estimators adaptive waiting learns from: when periodic messages arrive ([`Ticks`], an
//! alpha-beta tracker of period and phase) and how long a quantity takes ([`Estimate`]).
//! Pure: they take the times they learn from as arguments.

use std::time::{Duration, Instant};

/// The period and phase of a periodic message, tracked from its arrivals (an alpha-beta
/// tracker), and how far arrivals fall from the tracked ticks.
///
/// Why the phase and not just the period: a periodic sender sleeps until each tick and its
/// timer wakes it late by a varying amount. Predicting the next arrival as the last one plus
/// the period carries the last tick's lateness over, so after every late tick the receiver
/// woke after an on-time message had come. Tracked ticks sit at the sender's mean lateness,
/// and the arrivals' deviation from them is that of one lateness, not of a difference of two.
#[derive(Debug, Clone, Default)]
pub(crate) struct Ticks {
    /// The tracked tick the next arrival is expected at.
    next: Option<Instant>,
    /// Seconds.
    pub(crate) period: f64,
    /// Arrival minus tracked tick, seconds.
    pub(crate) residual: Estimate,
    /// Arrivals in a row too far from their ticks.
    outliers: u32,
    last_arrival: Option<Instant>,
    /// Arrivals since tracking (re)started, the two it started from included.
    arrivals: u32,
}

impl Ticks {
    /// Weight of a residual in the phase.
    const ALPHA: f64 = 0.1;
    /// Weight of a residual in the period: critically damped for `ALPHA`
    /// (beta = alpha^2 / (2 - alpha)).
    const BETA: f64 = Self::ALPHA * Self::ALPHA / (2.0 - Self::ALPHA);
    /// Until the residuals are learned, an arrival further than this share of the period from
    /// its tick is an outlier.
    const RESYNC: f64 = 0.25;
    /// Once they are, an arrival is an outlier beyond a few deviations of them, but never
    /// within this share of the period: the track lags a little while it settles, and a
    /// tight bound made it start again and again.
    const OUTLIER: f64 = 0.05;
    /// Consecutive outliers that mean the period or the phase changed: tracking starts again.
    const OUTLIERS: u32 = 3;

    /// Learns from a message that arrived at `now`.
    pub(crate) fn add(&mut self, now: Instant) {
        let last = self.last_arrival.replace(now);
        let Some(tick) = self.next else {
            if let Some(last) = last {
                self.start(now, (now - last).as_secs_f64());
            }
            return;
        };
        // A late or early arrival (a sender's timer waking it a millisecond late, a receiver
        // that took it late) moves the track by a bounded step only: unbounded, one outlier
        // moves the period, and the drift makes the receiver wake late for many ticks.
        let bound = if self.residual.ready() {
            (4.0 * self.residual.deviation + super::Waiter::MIN_GUARD.as_secs_f64())
                .max(Self::OUTLIER * self.period)
        } else {
            Self::RESYNC * self.period
        };
        let r = signed_secs(now, tick);
        if r.abs() > bound {
            self.outliers += 1;
            if self.outliers >= Self::OUTLIERS {
                let period = last.map_or(self.period, |l| (now - l).as_secs_f64());
                *self = Ticks {
                    last_arrival: Some(now),
                    ..Ticks::default()
                };
                self.start(now, period);
                return;
            }
        } else {
            self.outliers = 0;
        }
        let r = r.clamp(-bound, bound);
        self.residual.add(r);
        self.arrivals = self.arrivals.saturating_add(1);
        let (alpha, beta) = Self::gains(self.arrivals);
        self.period += beta * r;
        self.next = Some(offset(tick, alpha * r + self.period));
    }

    /// The gains for the `n`-th arrival of a track: those of a least-squares line through
    /// all `n` until they fall to the steady `ALPHA` and `BETA` (about 40 arrivals).
    ///
    /// Why: a track starts from one interval, off by the difference of two latenesses.
    /// With the steady gains from the start, that error drifted the
    /// track past its bounds before it was corrected, and with a lateness that alternates it
    /// started again and again and was never ready. A line through the arrivals so far is
    /// the best estimate there is, and it is the alpha-beta tracker with these gains.
    fn gains(n: u32) -> (f64, f64) {
        let n = f64::from(n.max(2));
        let alpha = 2.0 * (2.0 * n - 1.0) / (n * (n + 1.0));
        let beta = 6.0 / (n * (n + 1.0));
        (alpha.max(Self::ALPHA), beta.max(Self::BETA))
    }

    fn start(&mut self, now: Instant, period: f64) {
        self.period = period;
        self.next = (period > 0.0).then(|| offset(now, period));
        self.arrivals = 2;
    }

    /// The tracked tick of the next arrival, once two arrivals gave a period, and whether
    /// enough arrivals fell near their ticks for their spread to be known.
    pub(crate) fn expected(&self) -> Option<(Instant, bool)> {
        self.next.map(|next| (next, self.residual.ready()))
    }
}

/// `a - b` in seconds, negative when `a` is earlier.
pub(crate) fn signed_secs(a: Instant, b: Instant) -> f64 {
    if a >= b {
        (a - b).as_secs_f64()
    } else {
        -(b - a).as_secs_f64()
    }
}

/// `t + secs`, for `secs` of either sign.
pub(crate) fn offset(t: Instant, secs: f64) -> Instant {
    let d = Duration::from_secs_f64(secs.abs());
    if secs >= 0.0 {
        t + d
    } else {
        t.checked_sub(d).unwrap_or(t)
    }
}

/// An exponentially weighted mean and mean absolute deviation of a quantity (seconds here).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Estimate {
    pub(crate) mean: f64,
    /// Mean absolute deviation.
    pub(crate) deviation: f64,
    pub(crate) samples: u32,
}

impl Estimate {
    /// Samples before an estimate is trusted.
    pub(crate) const WARMUP: u32 = 8;
    /// Weight of a new sample.
    const GAIN: f64 = 0.1;

    pub(crate) fn add(&mut self, x: f64) {
        if self.samples == 0 {
            self.mean = x;
            self.deviation = 0.0;
        } else {
            let err = x - self.mean;
            self.mean += Self::GAIN * err;
            self.deviation += Self::GAIN * (err.abs() - self.deviation);
        }
        self.samples = self.samples.saturating_add(1);
    }

    pub(crate) fn ready(&self) -> bool {
        self.samples >= Self::WARMUP
    }
}
