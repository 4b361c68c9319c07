//! `check`: the local planner rerun on a recording's inputs, each command compared with the
//! one it sent in the run.
//!
//! Each tick is rebuilt from its recorded command: the plan it names (`plan_seq`), and, at its
//! `receive_stamp_ns` (when the planner had the odometry), the newest map and scan published
//! before. The planner runs as its process does ([`PlannerLoop`]), with the configuration
//! the run attached, so the same inputs give the same commands. What a recording cannot
//! rebuild: a tick whose command was not recorded (its receive time is taken as the
//! odometry's stamp, and its plan as the newest stamped before), and a scan the process took
//! between ticks, without odometry (a realtime run whose base stalled for 200 ms).

use crate::recording::{decode_fixed, decode_slice};
use crate::replay::{Recorded, Recording};
use anyhow::{bail, Context};
use local_planner::{LocalPlannerConfig, PlannerLoop};
use shared_types::frames::FrameHistory;
use shared_types::messages::*;
use shared_types::topics::{
    AnyBitPattern, CmdVelTopic, FixedTopic, LocalizationTopic, MapTopic, OdomTopic, PlanTopic,
    ScanTopic, SliceTopic,
};
use shared_types::Validate;
use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

/// The attachment the launcher stores the local planner's configuration in.
pub const CONFIG_ATTACHMENT: &str = "local_planner.toml";

/// How many differences a report lists.
const LISTED: usize = 5;

/// One command that came out differently.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// The odometry message it answers.
    pub odom_seq: u64,
    /// The recorded command's twist and state.
    pub recorded: (Twist2D, u32),
    /// The rerun's.
    pub rerun: (Twist2D, u32),
}

/// What a check found.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// Odometry messages in the recording.
    pub ticks: usize,
    /// Commands compared (one per odometry message with a recorded command).
    pub compared: usize,
    /// Odometry messages without a recorded command (not compared; the rerun still ticks).
    pub unanswered: usize,
    /// Commands that differ.
    pub differing: usize,
    /// The first few differences.
    pub first: Vec<Difference>,
}

impl CheckReport {
    /// Whether every compared command is identical (and at least one was compared).
    pub fn identical(&self) -> bool {
        self.differing == 0 && self.compared > 0
    }
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} ticks, {} commands compared, {} differ{}",
            self.ticks,
            self.compared,
            self.differing,
            if self.unanswered > 0 {
                format!(" ({} ticks had no recorded command)", self.unanswered)
            } else {
                String::new()
            }
        )?;
        for d in &self.first {
            let state = |s: u32| PlannerState::from_wire(s).map_or("?", PlannerState::name);
            writeln!(
                f,
                "  odom {}: recorded v {:.6} w {:.6} {}, rerun v {:.6} w {:.6} {}",
                d.odom_seq,
                d.recorded.0.v_x,
                d.recorded.0.w,
                state(d.recorded.1),
                d.rerun.0.v_x,
                d.rerun.0.w,
                state(d.rerun.1)
            )?;
        }
        Ok(())
    }
}

/// Messages of one topic with their stamps, taken in order as time passes.
struct Feed<T> {
    items: Vec<(u64, T)>,
    next: usize,
}

impl<T> Feed<T> {
    fn new(mut items: Vec<(u64, T)>) -> Self {
        items.sort_by_key(|(stamp, _)| *stamp);
        Self { items, next: 0 }
    }

    /// The newest message stamped at or before `t` that was not taken yet (older ones are
    /// skipped, as `latest()` skips them).
    fn latest_by(&mut self, t: u64) -> Option<&T> {
        let mut newest = None;
        while self.next < self.items.len() && self.items[self.next].0 <= t {
            newest = Some(self.next);
            self.next += 1;
        }
        newest.map(|i| &self.items[i].1)
    }

    /// The next message stamped at or before `t` not taken yet, one at a time (as
    /// `receive()` takes them all).
    fn next_by(&mut self, t: u64) -> Option<&T> {
        let i = self.next;
        (i < self.items.len() && self.items[i].0 <= t).then(|| {
            self.next += 1;
            &self.items[i].1
        })
    }
}

/// A slice topic's messages, each with its stamp.
type Stamped<H, E> = Vec<(u64, (H, Vec<E>))>;

/// Where a recorded message is, for an error that names it.
fn which(m: &Recorded, index: usize) -> String {
    format!(
        "{} message {index} (logged at {} ns)",
        m.topic.channel(),
        m.log_time_ns
    )
}

/// A slice topic's recorded messages, decoded and checked as a subscriber checks them.
fn slices<T: SliceTopic>(
    recording: &Recording,
    stamp: fn(&T::Header) -> u64,
) -> anyhow::Result<Stamped<T::Header, T::Element>>
where
    T::Header: AnyBitPattern,
    T::Element: AnyBitPattern,
{
    recording
        .of(T::NAME)
        .enumerate()
        .map(|(i, m)| {
            let (h, e) = decode_slice::<T::Header, T::Element>(&m.topic.channel(), &m.bytes)?;
            T::validate(&h, &e).with_context(|| which(m, i))?;
            Ok((stamp(&h), (h, e)))
        })
        .collect()
}

/// A fixed topic's recorded messages, decoded and checked as a subscriber checks them.
fn fixed<T: FixedTopic>(recording: &Recording) -> anyhow::Result<Vec<T::Payload>>
where
    T::Payload: AnyBitPattern,
{
    recording
        .of(T::NAME)
        .enumerate()
        .map(|(i, m)| {
            let p: T::Payload = decode_fixed(&m.topic.channel(), &m.bytes)?;
            p.validate().with_context(|| which(m, i))?;
            Ok(p)
        })
        .collect()
}

/// Reruns the local planner on `file` and compares its commands with the recorded ones; with
/// the configuration of the run, or the one in `config` when given.
pub fn check(file: &Path, config: Option<&Path>) -> anyhow::Result<CheckReport> {
    let recording = Recording::read(file)?;
    let config: LocalPlannerConfig = match (config, recording.attachment(CONFIG_ATTACHMENT)) {
        (Some(path), _) => shared_types::config::load(path)?,
        (None, Some(text)) => shared_types::config::parse(
            std::str::from_utf8(text).context("the configuration is not UTF-8")?,
            &file.join(CONFIG_ATTACHMENT),
        )?,
        (None, None) => bail!(
            "{}: no {CONFIG_ATTACHMENT} attached (record with `launch run --record`, which \
             attaches the run's configuration)",
            file.display()
        ),
    };
    let refused = || format!("{}: refused", file.display());
    let mut maps = Feed::new(slices::<MapTopic>(&recording, |h| h.stamp_ns).with_context(refused)?);
    let plan_list = slices::<PlanTopic>(&recording, |h| h.stamp_ns).with_context(refused)?;
    let plan_by_seq: BTreeMap<u64, (PlanHeader, Vec<Pose2D>)> = plan_list
        .iter()
        .map(|(_, (h, poses))| (h.seq, (*h, poses.clone())))
        .collect();
    let mut plans = Feed::new(plan_list);
    let mut scans =
        Feed::new(slices::<ScanTopic>(&recording, |h| h.stamp_ns).with_context(refused)?);
    let mut estimates = Feed::new(
        fixed::<LocalizationTopic>(&recording)
            .with_context(refused)?
            .into_iter()
            .map(|e| (e.stamp_ns, e))
            .collect(),
    );
    let mut history = FrameHistory::new();
    let mut applied: Option<(u64, u64)> = None;
    let mut odoms = fixed::<OdomTopic>(&recording).with_context(refused)?;
    odoms.sort_by_key(|o| o.seq);
    let mut commands = BTreeMap::new();
    for c in fixed::<CmdVelTopic>(&recording).with_context(refused)? {
        commands.entry((c.odom_seq, c.odom_stamp_ns)).or_insert(c);
    }
    if odoms.is_empty() {
        bail!("{}: no odometry recorded: nothing to rerun", file.display());
    }
    let mut planner_loop = PlannerLoop::new(config)?;
    let mut report = CheckReport {
        ticks: odoms.len(),
        compared: 0,
        unanswered: 0,
        differing: 0,
        first: Vec::new(),
    };
    for o in &odoms {
        let recorded = commands.get(&(o.seq, o.stamp_ns));
        // without the command, the planner's receive time is unknown: the odometry's stamp
        let received = recorded.map_or(o.stamp_ns, |c| c.receive_stamp_ns);
        if let Some((h, cells)) = maps.latest_by(received) {
            planner_loop.take_map(h, cells);
        }
        // the plan the command followed, when it names one not taken yet; without a
        // command, the newest stamped before the odometry
        let newest = plans.latest_by(received);
        let plan = match recorded {
            Some(c) if c.plan_seq != planner_loop.plan_seq() => {
                plan_by_seq.get(&c.plan_seq).map(|(h, p)| (h, p))
            }
            Some(_) => None,
            None => newest.map(|(h, p)| (h, p)),
        };
        if let Some((h, poses)) = plan {
            planner_loop.take_plan(h, poses);
        }
        // as the process: every estimate received by then, the newest of an earlier tick
        while let Some(e) = estimates.next_by(received).copied() {
            history.push(&e);
        }
        let due = history.before(o.seq).copied();
        if let Some(e) = due.filter(|e| applied != Some((e.seq, e.stamp_ns))) {
            applied = Some((e.seq, e.stamp_ns));
            planner_loop.take_localization(&e, o.pose);
        }
        let scan = scans.latest_by(received).map(|(h, r)| (h, r.as_slice()));
        let outcome = planner_loop.tick(o, received, scan);
        let Some(c) = recorded else {
            report.unanswered += 1;
            continue;
        };
        report.compared += 1;
        let rerun = (outcome.twist, outcome.state as u32);
        if (c.twist, c.state) != rerun {
            report.differing += 1;
            if report.first.len() < LISTED {
                report.first.push(Difference {
                    odom_seq: o.seq,
                    recorded: (c.twist, c.state),
                    rerun,
                });
            }
        }
    }
    Ok(report)
}
