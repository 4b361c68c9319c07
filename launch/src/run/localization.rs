//! What a run's localization did, as the launcher sees it: each odometry pose put on the map
//! by the estimate the stack had then, compared with the simulator's truth of the same tick.

use crate::launch_file::Localization;
use serde_json::{json, Value};
use shared_types::frames::{MapFrame, LARGE_CORRECTION_M};
use shared_types::messages::*;
use std::collections::VecDeque;

/// Most corrected poses kept waiting for their tick's truth.
const PENDING: usize = 4096;

/// The run's localization record.
#[derive(Debug)]
pub(super) struct LocalizationRecord {
    source: Localization,
    /// The estimates received and not yet applied: one applies to the odometry after the
    /// tick it was based on, as the consumers apply it (`FrameHistory::before`; a queue here,
    /// since a look reads up to a thousand ticks of estimates before their odometry).
    queued: VecDeque<PoseEstimate>,
    frame: MapFrame,
    /// The odometry poses on the map by seq, waiting for the truth of their tick.
    pending: VecDeque<(u64, Pose2D)>,
    /// The truths by seq, waiting for the odometry of their tick (a look can read a tick's
    /// truth, which the base sends first, before its odometry).
    truths: VecDeque<(u64, Pose2D)>,
    /// Each tick's distance from the corrected odometry to the truth \[m\].
    errors_m: Vec<f64>,
    /// Each filter update's compute time \[us\].
    update_us: Vec<f64>,
    /// Fewest and most particles.
    particles: Option<(u32, u32)>,
    /// Filter updates received.
    updates: u64,
    /// Corrections that moved the robot's pose by more than [`LARGE_CORRECTION_M`]:
    /// `{at_s, jump_m}`.
    large_corrections: Vec<Value>,
    /// When the estimate became lost \[s of the base's clock\].
    lost_at_s: Vec<f64>,
    /// The newest odometry pose.
    odom: Option<Pose2D>,
}

impl LocalizationRecord {
    pub(super) fn new(source: Localization) -> Self {
        LocalizationRecord {
            source,
            queued: VecDeque::new(),
            frame: MapFrame::new(),
            pending: VecDeque::new(),
            truths: VecDeque::new(),
            errors_m: Vec::new(),
            update_us: Vec::new(),
            particles: None,
            updates: 0,
            large_corrections: Vec::new(),
            lost_at_s: Vec::new(),
            odom: None,
        }
    }

    /// Takes an estimate from `localization`.
    pub(super) fn take_estimate(&mut self, e: &PoseEstimate) {
        if e.updated == 1 {
            self.updates += 1;
            self.update_us.push(e.update_ns as f64 * 1e-3);
            let (lo, hi) = self.particles.unwrap_or((e.particles, e.particles));
            self.particles = Some((lo.min(e.particles), hi.max(e.particles)));
        }
        self.queued.push_back(*e);
    }

    /// Takes one odometry message: applies the estimates based on earlier ticks and returns
    /// the pose on the map.
    pub(super) fn take_odometry(&mut self, o: &Odometry) -> Pose2D {
        while let Some(e) = self.queued.front().filter(|e| e.odom_seq < o.seq).copied() {
            self.queued.pop_front();
            let c = self.frame.take(&e, o.pose);
            let at_s = e.sim_time_ns as f64 * 1e-9;
            if c.jump_m > LARGE_CORRECTION_M {
                self.large_corrections
                    .push(json!({"at_s": at_s, "jump_m": c.jump_m}));
            }
            if c.now == LocalizationState::Lost && c.was != Some(LocalizationState::Lost) {
                self.lost_at_s.push(at_s);
            }
        }
        // a restarted base counts from 0 again: what waited for the old count is dropped
        if self
            .queued
            .front()
            .is_some_and(|e| e.odom_seq > o.seq + PENDING as u64)
        {
            self.queued.clear();
        }
        let on_map = self.frame.to_map(o.pose);
        self.odom = Some(o.pose);
        push_bounded(&mut self.pending, (o.seq, on_map));
        self.compare();
        on_map
    }

    /// Takes the truth of a tick (its seq is the odometry's of the next tick: the truth
    /// after stepping from odometry `seq - 1`): compares the corrected odometry of that
    /// tick with it.
    pub(super) fn take_truth(&mut self, t: &SimTruth) {
        push_bounded(&mut self.truths, (t.seq, t.pose));
        self.compare();
    }

    /// Compares the corrected odometry and the truth of every tick both have arrived for;
    /// what can no longer find its other half (both come in seq order) is dropped.
    fn compare(&mut self) {
        while let (Some(&(odom_seq, pose)), Some(&(truth_seq, truth))) =
            (self.pending.front(), self.truths.front())
        {
            if odom_seq <= truth_seq {
                self.pending.pop_front();
            }
            if truth_seq <= odom_seq {
                self.truths.pop_front();
            }
            if odom_seq == truth_seq {
                self.errors_m
                    .push((pose.x - truth.x).hypot(pose.y - truth.y));
            }
        }
    }

    /// The localization's state now: `None` without any estimate.
    pub(super) fn state(&self) -> Option<LocalizationState> {
        self.frame.state()
    }

    /// The newest estimate's pose on the map.
    pub(super) fn estimated_pose(&self) -> Option<Pose2D> {
        self.frame.estimate().map(|e| e.pose)
    }

    /// The report's `localization` block; `odometry_error_m` is the odometry's own error at
    /// the end, for contrast.
    pub(super) fn report(&self, odometry_error_m: Option<f64>) -> Value {
        let error = (!self.errors_m.is_empty()).then(|| {
            json!({
                "p50": percentile(&self.errors_m, 0.5),
                "p95": percentile(&self.errors_m, 0.95),
                "max": percentile(&self.errors_m, 1.0),
                "ticks": self.errors_m.len(),
            })
        });
        let update = (!self.update_us.is_empty()).then(|| {
            json!({
                "p50": percentile(&self.update_us, 0.5),
                "p99": percentile(&self.update_us, 0.99),
            })
        });
        json!({
            "source": self.source.name(),
            "error_m": error,
            "update_us": update,
            "updates": self.updates,
            "particles": self.particles.map(|(lo, hi)| json!({"min": lo, "max": hi})),
            "large_corrections": self.large_corrections,
            "lost_at_s": self.lost_at_s,
            "final_state": self.state().map(LocalizationState::name),
            "odometry_error_m": odometry_error_m,
        })
    }
}

/// Appends `item`, dropping the oldest beyond [`PENDING`].
fn push_bounded(queue: &mut VecDeque<(u64, Pose2D)>, item: (u64, Pose2D)) {
    queue.push_back(item);
    if queue.len() > PENDING {
        queue.pop_front();
    }
}

/// The `q` quantile of `values`.
fn percentile(values: &[f64], q: f64) -> f64 {
    crate::stats::quantile(&shared_types::stats::sorted(values.to_vec()), q)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn odom(seq: u64, x: f64) -> Odometry {
        Odometry {
            seq,
            pose: Pose2D::new(x, 0.0, 0.0),
            ..Odometry::default()
        }
    }

    #[test]
    fn an_estimate_applies_from_the_tick_after_its_own_and_errors_are_against_the_truth() {
        let mut r = LocalizationRecord::new(Localization::Localizer);
        r.take_estimate(&PoseEstimate {
            odom_seq: 1,
            map_to_odom: Pose2D::new(0.5, 0.0, 0.0),
            state: LocalizationState::Tracking as u32,
            updated: 1,
            particles: 500,
            update_ns: 300_000,
            ..PoseEstimate::default()
        });
        // tick 1 is the estimate's own: no consumer had it yet
        assert_eq!(r.take_odometry(&odom(1, 1.0)).x, 1.0);
        assert_eq!(r.take_odometry(&odom(2, 2.0)).x, 2.5);
        let truth = |seq, x| SimTruth {
            seq,
            pose: Pose2D::new(x, 0.0, 0.0),
            ..SimTruth::default()
        };
        r.take_truth(&truth(1, 1.5));
        r.take_truth(&truth(2, 2.5));
        let report = r.report(Some(0.5));
        assert_eq!(report["error_m"]["max"], 0.5);
        assert_eq!(report["error_m"]["ticks"], 2);
        assert_eq!(report["updates"], 1);
        assert_eq!(report["update_us"]["p50"], 300.0);
        assert_eq!(report["final_state"], "tracking");
        assert_eq!(report["source"], "localizer");
    }

    #[test]
    fn a_truth_read_before_its_odometry_is_compared_all_the_same() {
        let mut r = LocalizationRecord::new(Localization::Odometry);
        let truth = |seq, x| SimTruth {
            seq,
            pose: Pose2D::new(x, 0.0, 0.0),
            ..SimTruth::default()
        };
        r.take_odometry(&odom(1, 1.0));
        r.take_truth(&truth(1, 1.0));
        // tick 2's truth first, then its odometry; tick 3's truth never came
        r.take_truth(&truth(2, 2.25));
        r.take_odometry(&odom(2, 2.0));
        r.take_odometry(&odom(3, 3.0));
        r.take_odometry(&odom(4, 4.0));
        r.take_truth(&truth(4, 4.5));
        let report = r.report(None);
        assert_eq!(report["error_m"]["ticks"], 3);
        assert_eq!(report["error_m"]["max"], 0.5);
    }

    #[test]
    fn a_lost_estimate_and_a_jump_are_recorded() {
        let mut r = LocalizationRecord::new(Localization::Localizer);
        r.take_estimate(&PoseEstimate {
            odom_seq: 0,
            sim_time_ns: 2_000_000_000,
            map_to_odom: Pose2D::new(2.0, 0.0, 0.0),
            state: LocalizationState::Lost as u32,
            ..PoseEstimate::default()
        });
        r.take_odometry(&odom(1, 0.0));
        let report = r.report(None);
        assert_eq!(report["lost_at_s"], json!([2.0]));
        assert_eq!(report["large_corrections"][0]["jump_m"], 2.0);
        assert_eq!(report["error_m"], Value::Null);
        assert_eq!(r.state(), Some(LocalizationState::Lost));
    }
}
