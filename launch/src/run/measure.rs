//! What the launcher measures of a run from the topics every base has, so a base that is not
//! sim-base is measured too: from odometry the ticks, the base's time, the driven length, the
//! turning, the trajectory and the lost messages; from the commands the control loop's latency
//! and its breakdown, and the commands that came too late.
//!
//! A command's end of the loop is when the base received it: from the base's own receipt
//! (`cmd_receipt`) when it publishes one, else from the launcher's observation of `cmd_vel`.

use crate::stats::{histogram, quantile, summary_us};
use hdrhistogram::Histogram;
use serde_json::{json, Value};
use shared_types::messages::{CmdReceipt, CmdVel, Odometry, Pose2D};

/// Who said when a command reached the base.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LatencySource {
    /// The base, on `cmd_receipt`.
    Base,
    /// The launcher, receiving `cmd_vel` itself.
    Launcher,
}

impl LatencySource {
    /// As `report.json` spells it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Base => "base",
            Self::Launcher => "launcher",
        }
    }
}

/// One command and when it arrived where its source says \[ns, monotonic\].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CommandArrival {
    /// The odometry it answers.
    pub odom_seq: u64,
    pub odom_stamp_ns: u64,
    /// The planner's receipt of that odometry and its send of the command.
    pub receive_stamp_ns: u64,
    pub send_stamp_ns: u64,
    /// When it arrived.
    pub arrived_ns: u64,
}

impl CommandArrival {
    /// `command`, taken by the launcher at `arrived_ns`.
    pub fn observed(command: &CmdVel, arrived_ns: u64) -> Self {
        CommandArrival {
            odom_seq: command.odom_seq,
            odom_stamp_ns: command.odom_stamp_ns,
            receive_stamp_ns: command.receive_stamp_ns,
            send_stamp_ns: command.send_stamp_ns,
            arrived_ns,
        }
    }

    /// What a base's receipt says.
    pub fn reported(r: &CmdReceipt) -> Self {
        CommandArrival {
            odom_seq: r.odom_seq,
            odom_stamp_ns: r.odom_stamp_ns,
            receive_stamp_ns: r.receive_stamp_ns,
            send_stamp_ns: r.send_stamp_ns,
            arrived_ns: r.base_receive_stamp_ns,
        }
    }
}

/// A base's run as its odometry tells it. A base that starts again (its `seq` goes back) is
/// a restart: its ticks, time, length and turning add to the earlier instance's.
#[derive(Debug, Default)]
pub struct OdometryTrack {
    last: Option<Odometry>,
    /// Ticks and base time of the earlier instances.
    earlier_ticks: u64,
    earlier_time_ns: u64,
    first_seq: u64,
    /// Distance driven, from successive poses \[m\].
    pub driven_m: f64,
    /// Sum of |yaw change| over successive poses \[rad\].
    pub turning_rad: f64,
    /// Odometry messages whose `seq` never arrived (gaps).
    pub lost: u64,
    /// Every odometry stamp, in order (the monotonic clock is the machine's: one order across
    /// restarts), to tell which commands came after the next odometry.
    stamps: Vec<u64>,
}

impl OdometryTrack {
    /// Takes the next odometry message.
    pub fn push(&mut self, o: &Odometry) {
        match self.last {
            Some(prev) if o.seq > prev.seq => {
                self.lost += o.seq - prev.seq - 1;
                self.driven_m += (o.pose.x - prev.pose.x).hypot(o.pose.y - prev.pose.y);
                self.turning_rad +=
                    shared_types::geometry::angle_diff(o.pose.yaw, prev.pose.yaw).abs();
            }
            Some(prev) => {
                // a new instance of the base
                self.earlier_ticks += prev.seq - self.first_seq + 1;
                self.earlier_time_ns += prev.sim_time_ns;
                self.first_seq = o.seq;
            }
            None => self.first_seq = o.seq,
        }
        self.stamps.push(o.stamp_ns);
        self.last = Some(*o);
    }

    /// Ticks the base made, lost ones included.
    pub fn ticks(&self) -> u64 {
        self.earlier_ticks + self.last.map_or(0, |o| o.seq - self.first_seq + 1)
    }

    /// The pose of the newest odometry message.
    pub fn last_pose(&self) -> Option<Pose2D> {
        self.last.map(|o| o.pose)
    }

    /// The base's time \[s\], over all its instances.
    pub fn time_s(&self) -> f64 {
        (self.earlier_time_ns + self.last.map_or(0, |o| o.sim_time_ns)) as f64 * 1e-9
    }

    /// The stamp of the first odometry after `stamp_ns`, if one came.
    fn next_after(&self, stamp_ns: u64) -> Option<u64> {
        let i = self.stamps.partition_point(|&s| s <= stamp_ns);
        self.stamps.get(i).copied()
    }
}

/// The control loop's latency from one source, with the breakdown from the command's stamps.
#[derive(Debug)]
pub struct LoopLatency {
    source: LatencySource,
    total: Histogram<u64>,
    odom_delivery: Histogram<u64>,
    compute: Histogram<u64>,
    cmd_delivery: Histogram<u64>,
    arrivals: Vec<CommandArrival>,
}

impl LoopLatency {
    /// Nothing recorded yet, from `source`.
    pub fn new(source: LatencySource) -> Self {
        LoopLatency {
            source,
            total: histogram(),
            odom_delivery: histogram(),
            compute: histogram(),
            cmd_delivery: histogram(),
            arrivals: Vec::new(),
        }
    }

    /// Where the figures come from.
    pub fn source(&self) -> LatencySource {
        self.source
    }

    /// Records one command.
    pub fn push(&mut self, c: CommandArrival) {
        let record = |h: &mut Histogram<u64>, from: u64, to: u64| {
            let _ = h.record(to.saturating_sub(from).max(1));
        };
        record(&mut self.total, c.odom_stamp_ns, c.arrived_ns);
        record(&mut self.odom_delivery, c.odom_stamp_ns, c.receive_stamp_ns);
        record(&mut self.compute, c.receive_stamp_ns, c.send_stamp_ns);
        record(&mut self.cmd_delivery, c.send_stamp_ns, c.arrived_ns);
        self.arrivals.push(c);
    }

    /// Commands recorded.
    pub fn count(&self) -> u64 {
        self.total.len()
    }

    /// Commands that arrived after the base had already published the next odometry: they
    /// answer a tick that was over.
    pub fn late(&self, odometry: &OdometryTrack) -> u64 {
        self.arrivals
            .iter()
            .filter(|c| {
                odometry
                    .next_after(c.odom_stamp_ns)
                    .is_some_and(|next| next < c.arrived_ns)
            })
            .count() as u64
    }

    /// `{p50, .., count}` of the round trip \[us\].
    pub fn summary_us(&self) -> Value {
        summary_us(&self.total)
    }

    /// The three parts of the round trip \[us\].
    pub fn breakdown_us(&self) -> Value {
        json!({
            "odom_delivery": summary_us(&self.odom_delivery),
            "compute": summary_us(&self.compute),
            "cmd_delivery": summary_us(&self.cmd_delivery),
        })
    }

    /// How much later than `base` the launcher (`self`) had each command that both have:
    /// `{count, p50, p99}` of `self.arrived - base.arrived` \[us\], `None` when none match.
    pub fn lag_behind(&self, base: &LoopLatency) -> Option<Value> {
        let by_send: std::collections::HashMap<(u64, u64), u64> = base
            .arrivals
            .iter()
            .map(|c| ((c.odom_stamp_ns, c.send_stamp_ns), c.arrived_ns))
            .collect();
        let lag: Vec<i64> = self
            .arrivals
            .iter()
            .filter_map(|c| {
                let at_base = by_send.get(&(c.odom_stamp_ns, c.send_stamp_ns))?;
                Some(c.arrived_ns as i64 - *at_base as i64)
            })
            .collect();
        if lag.is_empty() {
            return None;
        }
        let mut us: Vec<f64> = lag.iter().map(|&ns| ns as f64 / 1e3).collect();
        us.sort_by(f64::total_cmp);
        let count = us.len();
        Some(json!({"count": count, "p50": quantile(&us, 0.5), "p99": quantile(&us, 0.99)}))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::messages::{Pose2D, Twist2D};

    fn odom(seq: u64, stamp_ns: u64, x: f64, yaw: f64) -> Odometry {
        Odometry {
            seq,
            stamp_ns,
            sim_time_ns: seq * 100_000_000,
            pose: Pose2D::new(x, 0.0, yaw),
            twist: Twist2D::ZERO,
        }
    }

    #[test]
    fn odometry_gives_ticks_time_length_turning_and_gaps() {
        let mut t = OdometryTrack::default();
        t.push(&odom(0, 1_000, 0.0, 0.0));
        t.push(&odom(1, 2_000, 0.1, 0.1));
        // seq 2 lost
        t.push(&odom(3, 4_000, 0.3, -0.1));
        assert_eq!(t.ticks(), 4);
        assert_eq!(t.lost, 1);
        assert!((t.driven_m - 0.3).abs() < 1e-12);
        assert!((t.turning_rad - 0.3).abs() < 1e-12);
        assert!((t.time_s() - 0.3).abs() < 1e-12);
        // turning across +-pi counts the short way
        let mut u = OdometryTrack::default();
        u.push(&odom(0, 1, 0.0, 3.1));
        u.push(&odom(1, 2, 0.0, -3.1));
        assert!((u.turning_rad - (std::f64::consts::TAU - 6.2)).abs() < 1e-9);
    }

    #[test]
    fn a_restarted_base_adds_to_what_came_before() {
        let mut t = OdometryTrack::default();
        for seq in 0..10 {
            t.push(&odom(seq, 1_000 + seq, seq as f64 * 0.1, 0.0));
        }
        // the new instance starts at 0 again, where the robot is
        for seq in 0..5 {
            t.push(&odom(seq, 5_000 + seq, 0.9 + seq as f64 * 0.1, 0.0));
        }
        assert_eq!(t.ticks(), 15);
        assert_eq!(t.lost, 0);
        assert!((t.driven_m - 1.3).abs() < 1e-9, "{}", t.driven_m);
        assert!((t.time_s() - 1.3).abs() < 1e-9);
    }

    fn command(odom_stamp_ns: u64, arrived_ns: u64) -> CommandArrival {
        CommandArrival {
            odom_seq: 0,
            odom_stamp_ns,
            receive_stamp_ns: odom_stamp_ns + 10_000,
            send_stamp_ns: odom_stamp_ns + 60_000,
            arrived_ns,
        }
    }

    #[test]
    fn latency_and_its_parts_come_from_the_stamps_and_late_commands_are_counted() {
        let mut odometry = OdometryTrack::default();
        odometry.push(&odom(0, 1_000_000, 0.0, 0.0));
        odometry.push(&odom(1, 2_000_000, 0.0, 0.0));
        let mut l = LoopLatency::new(LatencySource::Base);
        l.push(command(1_000_000, 1_080_000));
        // arrives after odometry 1 went out: late
        l.push(command(1_000_000, 2_500_000));
        // answers the newest odometry: nothing is known after it
        l.push(command(2_000_000, 2_080_000));
        assert_eq!(l.count(), 3);
        assert_eq!(l.late(&odometry), 1);
        let s = l.summary_us();
        assert_eq!(s["count"], 3);
        assert!((s["p50"].as_f64().unwrap() - 80.0).abs() < 0.1, "{s}");
        let b = l.breakdown_us();
        assert!((b["odom_delivery"]["p50"].as_f64().unwrap() - 10.0).abs() < 0.1);
        assert!((b["compute"]["p50"].as_f64().unwrap() - 50.0).abs() < 0.1);
        assert!((b["cmd_delivery"]["p50"].as_f64().unwrap() - 20.0).abs() < 0.1);
    }

    #[test]
    fn the_launchers_lag_behind_the_base_is_taken_command_by_command() {
        let mut base = LoopLatency::new(LatencySource::Base);
        let mut seen = LoopLatency::new(LatencySource::Launcher);
        for i in 0..100u64 {
            let stamp = 1_000_000 * (i + 1);
            base.push(command(stamp, stamp + 80_000));
            // the launcher 5 us after the base, or 3 us before it every tenth time
            let lag = if i % 10 == 0 { -3_000 } else { 5_000 };
            seen.push(command(stamp, (stamp as i64 + 80_000 + lag) as u64));
        }
        // a command only the launcher saw is not compared
        seen.push(command(999_000_000, 999_080_000));
        let lag = seen.lag_behind(&base).unwrap();
        assert_eq!(lag["count"], 100);
        assert_eq!(lag["p50"], 5.0);
        assert_eq!(lag["p99"], 5.0);
        assert!(LoopLatency::new(LatencySource::Launcher)
            .lag_behind(&base)
            .is_none());
    }
}
