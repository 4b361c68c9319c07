//! Latency statistics the launcher reports: histograms of nanoseconds, summarised in
//! microseconds.

use hdrhistogram::Histogram;
use serde_json::{json, Value};
use shared_types::messages::LatencySummary;

pub use shared_types::stats::quantile;

/// A histogram of nanoseconds from 1 ns to 10 s, to 3 significant digits.
pub fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 10_000_000_000, 3).expect("histogram bounds")
}

/// `{p50, p90, p99, p999, max, count}` of `h` \[us\].
pub fn summary_us(h: &Histogram<u64>) -> Value {
    let q = |p: f64| h.value_at_quantile(p) as f64 / 1e3;
    json!({"p50": q(0.5), "p90": q(0.9), "p99": q(0.99), "p999": q(0.999), "max": h.max() as f64 / 1e3, "count": h.len()})
}

/// A [`LatencySummary`] of nanoseconds (as a base reports it) in the same form \[us\].
pub fn latency_summary_us(l: &LatencySummary) -> Value {
    json!({"count": l.count, "p50": l.p50 as f64 / 1e3, "p90": l.p90 as f64 / 1e3, "p99": l.p99 as f64 / 1e3, "p999": l.p999 as f64 / 1e3, "max": l.max as f64 / 1e3})
}
