//! What the machine does to the loop's threads: stalls of a running one, lateness of a
//! sleeping one.
//!
//! A control loop's tail latency can be no better than its CPUs allow. On a VM the host takes
//! a vCPU away for tens to thousands of microseconds at a time, and no scheduling inside the
//! guest prevents it; an idle vCPU may also be slow to get back. Two probes measure it, as
//! `cyclictest` and `hwlatdetect` do:
//! - a thread that reads the clock in a tight loop (about 25 ns a read) sees every stall as a
//!   jump between two reads;
//! - a thread that sleeps to each tick of the loop's period sees how late its timer wakes it.
//!
//! `lab bench latency` runs them beside the stack cases, so a missed latency goal can be
//! told apart from a noisy machine. The first probe spins on purpose: one thread per CPU, for
//! a second or two, in a benchmark only.

use hdrhistogram::Histogram;
use serde_json::{json, Value};
use std::time::{Duration, Instant};

/// A jump between two clock reads longer than this is time the thread did not have: no read
/// loop takes it by itself, and a guest's timer interrupt costs a few microseconds.
pub const LOST_AFTER: Duration = Duration::from_micros(10);
/// Stall lengths counted separately \[us\]: a control tick's slack is tens of microseconds.
pub const COUNTED_US: [u64; 3] = [20, 50, 100];

/// What one or more spinning threads saw.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stalls {
    /// Time spent spinning, summed over the threads \[ns\].
    pub spun_ns: u64,
    /// Time lost in jumps longer than [`LOST_AFTER`] \[ns\].
    pub lost_ns: u64,
    /// Jumps at least [`COUNTED_US`]\[k\] long.
    pub at_least: [u64; 3],
    /// The longest jump \[ns\].
    pub longest_ns: u64,
}

impl Stalls {
    /// Counts one jump of `gap_ns` between two clock reads.
    pub fn add_gap(&mut self, gap_ns: u64) {
        self.spun_ns += gap_ns;
        if gap_ns > LOST_AFTER.as_nanos() as u64 {
            self.lost_ns += gap_ns;
        }
        for (count, us) in self.at_least.iter_mut().zip(COUNTED_US) {
            *count += u64::from(gap_ns >= us * 1000);
        }
        self.longest_ns = self.longest_ns.max(gap_ns);
    }

    /// Adds what another thread saw.
    pub fn merge(&mut self, other: &Stalls) {
        self.spun_ns += other.spun_ns;
        self.lost_ns += other.lost_ns;
        for (a, b) in self.at_least.iter_mut().zip(other.at_least) {
            *a += b;
        }
        self.longest_ns = self.longest_ns.max(other.longest_ns);
    }

    /// `{lost_percent, per_cpu_second: {"20": .., "50": .., "100": ..}, longest_us}`.
    pub fn to_json(&self) -> Value {
        let seconds = self.spun_ns as f64 * 1e-9;
        let per_s = |n: u64| {
            if seconds > 0.0 {
                n as f64 / seconds
            } else {
                0.0
            }
        };
        let mut per = serde_json::Map::new();
        for (us, n) in COUNTED_US.iter().zip(self.at_least) {
            per.insert(us.to_string(), json!(per_s(n)));
        }
        json!({
            "lost_percent": if self.spun_ns > 0 { 100.0 * self.lost_ns as f64 / self.spun_ns as f64 } else { 0.0 },
            "per_cpu_second": per,
            "longest_us": self.longest_ns as f64 * 1e-3,
        })
    }
}

/// Spins on the clock for `duration` on the calling thread.
fn spin(duration: Duration) -> Stalls {
    let mut stalls = Stalls::default();
    let start = Instant::now();
    let mut last = start;
    while last - start < duration {
        let now = Instant::now();
        stalls.add_gap((now - last).as_nanos() as u64);
        last = now;
    }
    stalls
}

/// Sleeps to each tick of `period` for `duration` on the calling thread; how late each sleep
/// ended \[ns\].
fn wake_lateness(duration: Duration, period: Duration) -> Histogram<u64> {
    let mut late = launch::stats::histogram();
    // as the stack's processes sleep (shared_types::ipc::Node::new)
    shared_types::ipc::without_timer_slack();
    let start = Instant::now();
    let mut tick = start + period;
    while tick - start <= duration {
        shared_types::ipc::sleep_until(tick);
        let _ =
            late.record((Instant::now().saturating_duration_since(tick).as_nanos() as u64).max(1));
        tick += period;
    }
    late
}

/// Runs both probes on every CPU this process may use, one pinned thread each, all CPUs at
/// once: first spinning for `duration`, then sleeping to ticks of `period` for `duration`.
/// Returns `{cpus, seconds, lost_percent, per_cpu_second, longest_us, wake_late_us: {p50,
/// p99, max, count}}`.
pub fn probe(duration: Duration, period: Duration) -> Value {
    let cpus = launch::sched::allowed_cpus();
    let threads: Vec<_> = cpus
        .iter()
        .map(|&cpu| {
            std::thread::spawn(move || {
                // unpinned, the thread still runs on some CPU: a stall is a stall
                let _ = launch::sched::pin_this_thread(cpu);
                (spin(duration), wake_lateness(duration, period))
            })
        })
        .collect();
    let mut stalls = Stalls::default();
    let mut late = launch::stats::histogram();
    for t in threads {
        if let Ok((s, l)) = t.join() {
            stalls.merge(&s);
            let _ = late.add(&l);
        }
    }
    let mut v = stalls.to_json();
    v["cpus"] = json!(cpus.len());
    v["seconds"] = json!(duration.as_secs_f64());
    let us = |ns: u64| ns as f64 * 1e-3;
    v["wake_late_us"] = json!({
        "p50": us(late.value_at_quantile(0.5)),
        "p99": us(late.value_at_quantile(0.99)),
        "max": us(late.max()),
        "count": late.len(),
    });
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jumps_are_counted_by_length_and_only_long_ones_lost() {
        let mut s = Stalls::default();
        // a second of 250 ns reads with four stalls in it
        for _ in 0..4_000_000 - 4 {
            s.add_gap(250);
        }
        for us in [15, 20, 60, 250] {
            s.add_gap(us * 1000);
        }
        assert_eq!(s.at_least, [3, 2, 1]);
        assert_eq!(s.lost_ns, (15 + 20 + 60 + 250) * 1000);
        assert_eq!(s.longest_ns, 250_000);
        let v = s.to_json();
        let spun = (4_000_000 - 4) * 250 + 345_000;
        let lost = 100.0 * 345_000.0 / spun as f64;
        assert!((v["lost_percent"].as_f64().unwrap() - lost).abs() < 1e-9);
        let per_s = 1e9 / spun as f64;
        assert!((v["per_cpu_second"]["50"].as_f64().unwrap() - 2.0 * per_s).abs() < 1e-9);
        assert_eq!(v["longest_us"], 250.0);
    }

    #[test]
    fn two_threads_add_up() {
        let (mut a, mut b) = (Stalls::default(), Stalls::default());
        a.add_gap(30_000);
        b.add_gap(120_000);
        b.add_gap(5);
        a.merge(&b);
        assert_eq!(a.spun_ns, 150_005);
        assert_eq!(a.lost_ns, 150_000);
        assert_eq!(a.at_least, [2, 1, 1]);
        assert_eq!(a.longest_ns, 120_000);
    }

    #[test]
    fn a_probe_spins_and_sleeps_on_every_cpu() {
        let v = probe(Duration::from_millis(50), Duration::from_millis(5));
        let cpus = v["cpus"].as_u64().unwrap();
        assert!(cpus >= 1);
        // ten ticks of 5 ms in 50 ms on each CPU
        assert_eq!(v["wake_late_us"]["count"].as_u64().unwrap(), 10 * cpus);
        assert!(v["wake_late_us"]["p50"].as_f64().unwrap() > 0.0);
        assert!(v["lost_percent"].as_f64().unwrap() >= 0.0);
        assert!(v["longest_us"].as_f64().unwrap() > 0.0);
    }
}
