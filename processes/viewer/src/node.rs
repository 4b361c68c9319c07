//! The viewer's loop: sample every topic of a namespace, hand each message to Foxglove (live
//! and/or MCAP) as its well-known schema and as its own bytes.
//!
//! The viewer never asks to be notified: it looks every `period`, and keeps
//! [`OBSERVER_BUFFER`] unread messages of the per-tick topics, so the stack's publishers do
//! not wake it and the control loop does not pay for it. What it missed anyway (its buffer
//! overran) it counts from the sequence numbers and says.

use crate::convert::{self, Clock, CommandView, LatencyView};
use crate::live::{self, ClientEvent};
use crate::recording::{self, RecordedTopic, ENCODING, SCHEMA_ENCODING};
use anyhow::Context as _;
use foxglove::messages::{
    log, FrameTransforms, Grid, LaserScan, Log, PoseInFrame, PosesInFrame, SceneUpdate,
};
use foxglove::{Channel, Context, PartialMetadata, RawChannel, Schema, SinkId};
use shared_types::clock::monotonic_ns;
use shared_types::grid::OccupancyGrid;
use shared_types::ipc::Publisher;
use shared_types::ipc::{Node, SliceSubscriber, Subscriber};
use shared_types::messages::{Goal, ParameterSet};
use shared_types::topics::*;
use std::collections::BTreeMap;
use std::sync::mpsc::Receiver;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A recording's chunk size: small enough that a chunk fills every few seconds of a run, so
/// little is lost when the viewer is killed, large enough to compress well.
pub const CHUNK_BYTES: u64 = 256 * 1024;

/// Commands without any receipt after which a base is taken to send none.
const RECEIPT_GRACE: u64 = 20;

/// How often a recording is flushed to the file (the open chunk finished and written).
pub const FLUSH_PERIOD: Duration = Duration::from_secs(2);

/// The viewer's channels: Foxglove's views, and one raw channel per zeronav topic.
pub struct Channels {
    map: Channel<Grid>,
    scan: Channel<LaserScan>,
    odom: Channel<PoseInFrame>,
    tf: Channel<FrameTransforms>,
    goal: Channel<PoseInFrame>,
    plan: Channel<PosesInFrame>,
    raw_plan: Channel<PosesInFrame>,
    cmd_vel: Channel<CommandView>,
    obstacles: Channel<SceneUpdate>,
    latency: Channel<LatencyView>,
    log: Channel<Log>,
    trajectories: Channel<SceneUpdate>,
    particles: Channel<PosesInFrame>,
    footprint: Channel<SceneUpdate>,
    raw: BTreeMap<&'static str, Arc<RawChannel>>,
}

/// The Foxglove topics of the views, for the launcher, the layout and the tests.
pub const VIEW_TOPICS: [&str; 14] = [
    "/map",
    "/scan",
    "/odom",
    "/tf",
    "/goal",
    "/plan",
    "/plan/raw",
    "/cmd_vel",
    "/obstacles",
    "/latency",
    "/log",
    "/local_planner/trajectories",
    "/particles",
    "/footprint",
];

impl Channels {
    /// Every channel, in `ctx`.
    pub fn new(ctx: &Arc<Context>) -> anyhow::Result<Self> {
        let mut raw = BTreeMap::new();
        for t in recording::TOPICS {
            raw.insert(t.topic, raw_channel(ctx, &t)?);
        }
        Ok(Self {
            map: ctx.channel_builder("/map").build(),
            scan: ctx.channel_builder("/scan").build(),
            odom: ctx.channel_builder("/odom").build(),
            tf: ctx.channel_builder("/tf").build(),
            goal: ctx.channel_builder("/goal").build(),
            plan: ctx.channel_builder("/plan").build(),
            raw_plan: ctx.channel_builder("/plan/raw").build(),
            cmd_vel: ctx.channel_builder("/cmd_vel").build(),
            obstacles: ctx.channel_builder("/obstacles").build(),
            latency: ctx.channel_builder("/latency").build(),
            log: ctx.channel_builder("/log").build(),
            trajectories: ctx.channel_builder("/local_planner/trajectories").build(),
            particles: ctx.channel_builder("/particles").build(),
            footprint: ctx.channel_builder("/footprint").build(),
            raw,
        })
    }

    /// The viewer's own word on `/log`.
    fn say(&self, clock: &Clock, level: log::Level, text: String) {
        self.log.log(&Log {
            timestamp: Some(clock.timestamp(monotonic_ns())),
            level: level as i32,
            message: text,
            name: "viewer".into(),
            file: String::new(),
            line: 0,
        });
    }

    fn raw(&self, topic: &str, log_time_ns: u64, bytes: &[u8]) {
        self.raw[topic].log_with_meta(bytes, at(log_time_ns));
    }
}

fn raw_channel(ctx: &Arc<Context>, t: &RecordedTopic) -> anyhow::Result<Arc<RawChannel>> {
    ctx.channel_builder(t.channel())
        .message_encoding(ENCODING)
        .schema(Schema::new(
            t.type_name,
            SCHEMA_ENCODING,
            t.layout().into_bytes(),
        ))
        .build_raw()
        .with_context(|| format!("channel {}", t.channel()))
}

/// Log-time metadata; 0 ("no stamp") lets the SDK use the time of the call.
fn at(log_time_ns: u64) -> PartialMetadata {
    if log_time_ns == 0 {
        PartialMetadata::default()
    } else {
        PartialMetadata::with_log_time(log_time_ns)
    }
}

/// Counts messages and, from consecutive sequence numbers, the ones missed.
#[derive(Debug, Default, Clone, Copy)]
pub struct Continuity {
    /// Messages seen.
    pub seen: u64,
    /// Messages missed between two seen ones.
    pub missed: u64,
    last: Option<u64>,
}

impl Continuity {
    fn note(&mut self, seq: u64) {
        self.seen += 1;
        if let Some(last) = self.last {
            self.missed += seq.saturating_sub(last + 1);
        }
        self.last = Some(seq);
    }
}

/// The subscriptions, all sampling.
struct Ports {
    map: SliceSubscriber<MapTopic>,
    scan: SliceSubscriber<ScanTopic>,
    odom: Subscriber<OdomTopic>,
    goal: Subscriber<GoalTopic>,
    plan: SliceSubscriber<PlanTopic>,
    raw_plan: SliceSubscriber<RawPlanTopic>,
    cmd_vel: Subscriber<CmdVelTopic>,
    cmd_receipt: Subscriber<CmdReceiptTopic>,
    status: Subscriber<StatusTopic>,
    truth: Subscriber<TruthTopic>,
    obstacles: SliceSubscriber<ObstaclesTopic>,
    trajectories: SliceSubscriber<TrajectoriesTopic>,
    parameter: Subscriber<ParameterTopic>,
    localization: Subscriber<LocalizationTopic>,
    particles: SliceSubscriber<ParticlesTopic>,
    initial_pose: Subscriber<InitialPoseTopic>,
    planned_tick: Subscriber<PlannedTickTopic>,
}

impl Ports {
    fn open(node: &Node) -> anyhow::Result<Self> {
        let ports = Self {
            map: node.slice_subscriber::<MapTopic>()?,
            scan: node.slice_subscriber_keeping::<ScanTopic>(OBSERVER_BUFFER)?,
            odom: node.subscriber_keeping::<OdomTopic>(OBSERVER_BUFFER)?,
            goal: node.subscriber::<GoalTopic>()?,
            plan: node.slice_subscriber_keeping::<PlanTopic>(EVENT_BUFFER)?,
            raw_plan: node.slice_subscriber_keeping::<RawPlanTopic>(EVENT_BUFFER)?,
            cmd_vel: node.subscriber_keeping::<CmdVelTopic>(OBSERVER_BUFFER)?,
            cmd_receipt: node.subscriber_keeping::<CmdReceiptTopic>(OBSERVER_BUFFER)?,
            status: node.subscriber::<StatusTopic>()?,
            truth: node.subscriber_keeping::<TruthTopic>(OBSERVER_BUFFER)?,
            obstacles: node.slice_subscriber_keeping::<ObstaclesTopic>(OBSERVER_BUFFER)?,
            trajectories: node.slice_subscriber::<TrajectoriesTopic>()?,
            parameter: node.subscriber::<ParameterTopic>()?,
            localization: node.subscriber_keeping::<LocalizationTopic>(OBSERVER_BUFFER)?,
            particles: node.slice_subscriber::<ParticlesTopic>()?,
            initial_pose: node.subscriber::<InitialPoseTopic>()?,
            planned_tick: node.subscriber_keeping::<PlannedTickTopic>(OBSERVER_BUFFER)?,
        };
        ports.parameter.never_notify();
        ports.localization.never_notify();
        ports.particles.never_notify();
        ports.initial_pose.never_notify();
        ports.map.never_notify();
        ports.trajectories.never_notify();
        ports.scan.never_notify();
        ports.odom.never_notify();
        ports.goal.never_notify();
        ports.plan.never_notify();
        ports.raw_plan.never_notify();
        ports.cmd_vel.never_notify();
        ports.cmd_receipt.never_notify();
        ports.status.never_notify();
        ports.truth.never_notify();
        ports.obstacles.never_notify();
        ports.planned_tick.never_notify();
        Ok(ports)
    }
}

/// What the viewer saw of the per-tick topics.
#[derive(Debug, Default, Clone, Copy)]
pub struct Seen {
    /// Odometry, by `seq`.
    pub odom: Continuity,
    /// Scans, by `seq`.
    pub scan: Continuity,
    /// Commands, by the `odom_seq` they answer.
    pub cmd_vel: Continuity,
    /// Receipts, by `odom_seq`.
    pub cmd_receipt: Continuity,
    /// Messages of every topic.
    pub messages: u64,
}

/// A viewer of one namespace.
pub struct Viewer {
    ports: Ports,
    channels: Channels,
    clock: Clock,
    /// What Foxglove clients do: subscribe, send goals.
    clients: Option<Clients>,
    /// The latest map, goal and plans, for clients that subscribe later.
    latched: Latched,
    /// What it saw so far.
    pub seen: Seen,
    /// What map -> odom the views have had.
    localized: MapToOdom,
    /// The robot's outline in base_link, drawn on `/footprint` with the first odometry and
    /// every [`FOOTPRINT_EVERY`] after it, for viewers that join late.
    footprint: Vec<(f64, f64)>,
}

/// The footprint is drawn again with every this many odometry messages (a second at the
/// paper's 10 Hz; by count, so a lockstep run draws as many as a realtime one).
const FOOTPRINT_EVERY: u64 = 10;

/// The map -> odom transform the viewer has logged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum MapToOdom {
    /// None yet.
    Unknown,
    /// The identity, once, with the first odometry: the odometry is the map until an
    /// estimate says otherwise.
    Identity,
    /// The localization's, with each estimate.
    Estimated,
}

/// The views of the topics published once (with history), as last logged, with their log
/// times.
#[derive(Default)]
struct Latched {
    map: Option<(Grid, u64)>,
    goal: Option<(PoseInFrame, u64)>,
    plan: Option<(PosesInFrame, u64)>,
    raw_plan: Option<(PosesInFrame, u64)>,
}

impl Latched {
    /// Hands the latest view of `topic`, if it is one of the latched ones, to `sink` alone.
    fn hand_to(&self, ch: &Channels, sink: Option<SinkId>, topic: &str) {
        match topic {
            "/map" => {
                if let Some((v, t)) = &self.map {
                    ch.map.log_with_meta_to_sink(v, at(*t), sink);
                }
            }
            "/goal" => {
                if let Some((v, t)) = &self.goal {
                    ch.goal.log_with_meta_to_sink(v, at(*t), sink);
                }
            }
            "/plan" => {
                if let Some((v, t)) = &self.plan {
                    ch.plan.log_with_meta_to_sink(v, at(*t), sink);
                }
            }
            "/plan/raw" => {
                if let Some((v, t)) = &self.raw_plan {
                    ch.raw_plan.log_with_meta_to_sink(v, at(*t), sink);
                }
            }
            _ => {}
        }
    }
}

/// What answers Foxglove clients: the latest views for a new subscriber, and a clicked goal
/// turned into a zeronav goal.
struct Clients {
    events: Receiver<ClientEvent>,
    publisher: Publisher<GoalTopic>,
    parameters: Publisher<ParameterTopic>,
    /// The map the goals are checked against.
    grid: Option<OccupancyGrid>,
    /// The newest goal `seq` on the topic, so a client's goal comes after it.
    last_seq: u64,
}

impl Viewer {
    /// Subscribes to every topic of the node's namespace and logs into `ctx`'s channels;
    /// with `client_goals`, publishes the goals Foxglove clients send (see [`crate::live`]).
    pub fn new(
        node: &Node,
        ctx: &Arc<Context>,
        clients: Option<Receiver<ClientEvent>>,
    ) -> anyhow::Result<Self> {
        let channels = Channels::new(ctx)?;
        let clients = match clients {
            Some(events) => Some(Clients {
                events,
                publisher: node.publisher::<GoalTopic>()?,
                parameters: node.publisher::<ParameterTopic>()?,
                grid: None,
                last_seq: 0,
            }),
            None => None,
        };
        // nothing is tracked yet: the scene starts empty (and the channel exists from the start)
        channels.obstacles.log(&SceneUpdate::default());
        Ok(Self {
            ports: Ports::open(node)?,
            channels,
            clock: Clock::now(),
            clients,
            latched: Latched::default(),
            seen: Seen::default(),
            localized: MapToOdom::Unknown,
            footprint: Vec::new(),
        })
    }

    /// Draws the robot as `outline` (base_link) on `/footprint` from the next odometry on.
    pub fn with_footprint(mut self, outline: Vec<(f64, f64)>) -> Self {
        self.footprint = outline;
        self
    }

    /// Takes every message that came since the last look; returns the largest number taken
    /// from one per-tick topic (a sign to look again soon).
    pub fn look(&mut self) -> anyhow::Result<usize> {
        let (p, ch, clock) = (&self.ports, &self.channels, self.clock);
        let goals = &mut self.clients;
        let latched = &mut self.latched;
        let seen = &mut self.seen;
        let localized = &mut self.localized;
        let outline = &self.footprint;
        let mut most = 0;
        while let Some(s) = p.map.receive()? {
            let (h, cells) = (s.user_header(), s.payload());
            let t = clock.unix_ns(h.stamp_ns);
            let view = convert::grid(&clock, h, cells);
            ch.map.log_with_time(&view, t);
            latched.map = Some((view, t));
            ch.raw(MapTopic::NAME, t, &recording::encode_slice(h, cells));
            if let Some(g) = goals.as_mut() {
                g.grid = Some(OccupancyGrid::from_wire(h, cells));
            }
            seen.messages += 1;
        }
        while let Some(s) = p.goal.receive()? {
            let g = s.payload();
            let t = clock.unix_ns(g.stamp_ns);
            let view = convert::pose_in_map(&clock, g.stamp_ns, &g.pose);
            ch.goal.log_with_time(&view, t);
            latched.goal = Some((view, t));
            ch.raw(GoalTopic::NAME, t, &recording::encode_fixed(g));
            if let Some(c) = goals.as_mut() {
                c.last_seq = c.last_seq.max(g.seq);
            }
            seen.messages += 1;
        }
        while let Some(s) = p.raw_plan.receive()? {
            let (h, poses) = (s.user_header(), s.payload());
            let t = clock.unix_ns(h.stamp_ns);
            let view = convert::path(&clock, h, poses);
            ch.raw_plan.log_with_time(&view, t);
            latched.raw_plan = Some((view, t));
            ch.raw(RawPlanTopic::NAME, t, &recording::encode_slice(h, poses));
            seen.messages += 1;
        }
        while let Some(s) = p.plan.receive()? {
            let (h, poses) = (s.user_header(), s.payload());
            let t = clock.unix_ns(h.stamp_ns);
            let view = convert::path(&clock, h, poses);
            ch.plan.log_with_time(&view, t);
            latched.plan = Some((view, t));
            ch.raw(PlanTopic::NAME, t, &recording::encode_slice(h, poses));
            seen.messages += 1;
        }
        let mut n = 0;
        while let Some(s) = p.scan.receive()? {
            let (h, ranges) = (s.user_header(), s.payload());
            let t = clock.unix_ns(h.stamp_ns);
            ch.scan
                .log_with_time(&convert::laser_scan(&clock, h, ranges), t);
            ch.raw(ScanTopic::NAME, t, &recording::encode_slice(h, ranges));
            seen.scan.note(h.seq);
            n += 1;
        }
        most = most.max(n);
        n = 0;
        while let Some(s) = p.odom.receive()? {
            let o = s.payload();
            let t = clock.unix_ns(o.stamp_ns);
            ch.odom.log_with_time(&convert::odometry(&clock, o), t);
            ch.tf.log_with_time(&convert::base_transform(&clock, o), t);
            // by the messages seen, not the base's seq: a base's first seq may be anything
            if !outline.is_empty() && seen.odom.seen.is_multiple_of(FOOTPRINT_EVERY) {
                let view = convert::footprint(&clock, o.stamp_ns, outline);
                ch.footprint.log_with_time(&view, t);
            }
            if *localized == MapToOdom::Unknown {
                // the odometry is the map until an estimate says otherwise
                let identity = convert::odometry_on_map(&clock, o.stamp_ns, None);
                ch.tf.log_with_time(&identity, t);
                *localized = MapToOdom::Identity;
            }
            ch.raw(OdomTopic::NAME, t, &recording::encode_fixed(o));
            seen.odom.note(o.seq);
            n += 1;
        }
        most = most.max(n);
        n = 0;
        let mut receipts = false;
        while let Some(s) = p.cmd_receipt.receive()? {
            let r = s.payload();
            let t = clock.unix_ns(r.base_receive_stamp_ns);
            ch.latency.log_with_time(&LatencyView::of_receipt(r), t);
            ch.raw(CmdReceiptTopic::NAME, t, &recording::encode_fixed(r));
            seen.cmd_receipt.note(r.odom_seq);
            receipts = true;
            n += 1;
        }
        most = most.max(n);
        n = 0;
        while let Some(s) = p.cmd_vel.receive()? {
            let c = s.payload();
            let t = clock.unix_ns(c.send_stamp_ns);
            ch.cmd_vel.log_with_time(&CommandView::of(c), t);
            // a base that acknowledges commands gives the whole loop; one that sent no receipt
            // for the first commands sends none, and the planner's part is what is known
            if !receipts && seen.cmd_receipt.seen == 0 && seen.cmd_vel.seen >= RECEIPT_GRACE {
                ch.latency.log_with_time(&LatencyView::of_command(c), t);
            }
            ch.raw(CmdVelTopic::NAME, t, &recording::encode_fixed(c));
            seen.cmd_vel.note(c.odom_seq);
            n += 1;
        }
        most = most.max(n);
        while let Some(s) = p.obstacles.receive()? {
            let (h, tracked) = (s.user_header(), s.payload());
            let t = clock.unix_ns(h.stamp_ns);
            ch.obstacles
                .log_with_time(&convert::obstacles(&clock, h, tracked), t);
            ch.raw(
                ObstaclesTopic::NAME,
                t,
                &recording::encode_slice(h, tracked),
            );
            seen.messages += 1;
        }
        // every cycle's rollouts while anyone looks: only the newest of each look is kept
        if let Some(s) = p.trajectories.latest()? {
            let (h, rollouts) = (s.user_header(), s.payload());
            let t = clock.unix_ns(h.stamp_ns);
            ch.trajectories
                .log_with_time(&convert::trajectories(&clock, h, rollouts), t);
            ch.raw(
                TrajectoriesTopic::NAME,
                t,
                &recording::encode_slice(h, rollouts),
            );
            seen.messages += 1;
        }
        while let Some(s) = p.parameter.receive()? {
            let t = clock.unix_ns(s.payload().stamp_ns);
            ch.raw(
                ParameterTopic::NAME,
                t,
                &recording::encode_fixed(s.payload()),
            );
            seen.messages += 1;
        }
        while let Some(s) = p.status.receive()? {
            let st = s.payload();
            let t = clock.unix_ns(st.stamp_ns);
            ch.log.log_with_time(&convert::status_log(&clock, st), t);
            ch.raw(StatusTopic::NAME, t, &recording::encode_fixed(st));
            seen.messages += 1;
        }
        while let Some(s) = p.localization.receive()? {
            let t = clock.unix_ns(s.payload().stamp_ns);
            let map_to_odom = convert::odometry_on_map(&clock, 0, Some(s.payload()));
            ch.tf.log_with_time(&map_to_odom, t);
            *localized = MapToOdom::Estimated;
            ch.raw(
                LocalizationTopic::NAME,
                t,
                &recording::encode_fixed(s.payload()),
            );
            seen.messages += 1;
        }
        while let Some(s) = p.initial_pose.receive()? {
            let t = clock.unix_ns(s.payload().stamp_ns);
            ch.raw(
                InitialPoseTopic::NAME,
                t,
                &recording::encode_fixed(s.payload()),
            );
            seen.messages += 1;
        }
        // the particles of the newest update only
        if let Some(s) = p.particles.latest()? {
            let (h, poses) = (s.user_header(), s.payload());
            let t = clock.unix_ns(h.stamp_ns);
            ch.particles
                .log_with_time(&convert::particles(&clock, h, poses), t);
            ch.raw(ParticlesTopic::NAME, t, &recording::encode_slice(h, poses));
            seen.messages += 1;
        }
        while let Some(s) = p.planned_tick.receive()? {
            let t = clock.unix_ns(s.stamp_ns);
            ch.raw(
                PlannedTickTopic::NAME,
                t,
                &recording::encode_fixed(s.payload()),
            );
            seen.messages += 1;
        }
        while let Some(s) = p.truth.receive()? {
            // ground truth carries simulated time only: logged at the time it is seen
            ch.raw(TruthTopic::NAME, 0, &recording::encode_fixed(s.payload()));
            seen.messages += 1;
        }
        if let Some(g) = goals.as_mut() {
            g.publisher.serve_late_joiners()?;
            g.parameters.serve_late_joiners()?;
            while let Ok(event) = g.events.try_recv() {
                let goal = match event {
                    ClientEvent::Subscribed { sink, topic } => {
                        latched.hand_to(ch, sink, &topic);
                        continue;
                    }
                    ClientEvent::Goal(goal) => goal,
                    ClientEvent::Parameter { name, value } => {
                        let Some(mut p) = ParameterSet::new(&name, value) else {
                            continue;
                        };
                        p.stamp_ns = monotonic_ns();
                        g.parameters.send(p)?;
                        tracing::info!("parameter {name} = {value} from Foxglove: sent");
                        continue;
                    }
                    ClientEvent::Refused(why) => {
                        let text = format!("from Foxglove, refused: {why}");
                        tracing::warn!("{text}");
                        ch.say(&clock, log::Level::Warning, text);
                        continue;
                    }
                };
                let checked = goal.and_then(|c| {
                    live::check_on_map(&c, g.grid.as_ref())?;
                    Ok(c)
                });
                let message = match checked {
                    Ok(c) => {
                        g.last_seq += 1;
                        g.publisher.send(Goal {
                            seq: g.last_seq,
                            stamp_ns: monotonic_ns(),
                            pose: c.pose,
                            use_yaw: c.use_yaw as u32,
                            _reserved: 0,
                        })?;
                        let text = format!(
                            "goal {} from Foxglove: ({:.2}, {:.2})",
                            g.last_seq, c.pose.x, c.pose.y
                        );
                        tracing::info!("{text}");
                        (log::Level::Info, text)
                    }
                    Err(why) => {
                        let text = format!("goal from Foxglove refused: {why}");
                        tracing::warn!("{text}");
                        (log::Level::Warning, text)
                    }
                };
                ch.say(&clock, message.0, message.1);
            }
        }
        Ok(most)
    }

    /// Looks every `period` until SIGINT/SIGTERM, then once more. When messages come faster
    /// than a quarter of a buffer per period (a lockstep run ticks thousands of times a
    /// second) it looks sooner, in proportion, so no buffer overruns. Calls `flush` every
    /// [`FLUSH_PERIOD`], so a viewer that is killed loses at most that.
    pub fn run(
        &mut self,
        period: Duration,
        flush: &mut dyn FnMut() -> anyhow::Result<()>,
    ) -> anyhow::Result<()> {
        let per_look = (OBSERVER_BUFFER / 4) as f64;
        let mut flushed = Instant::now();
        let mut last_look = Instant::now();
        while !Node::termination_requested() {
            let since = last_look.elapsed();
            last_look = Instant::now();
            let most = self.look()?;
            if flushed.elapsed() >= FLUSH_PERIOD {
                flush()?;
                flushed = Instant::now();
            }
            let pause = if most as f64 > per_look {
                period.min(since.mul_f64(per_look / most as f64))
            } else {
                period
            };
            std::thread::sleep(pause);
        }
        self.look()?;
        Ok(())
    }

    /// Per-tick topics with the messages missed, and the total seen, as one line for the log.
    pub fn summary(&self) -> String {
        let s = &self.seen;
        let p = &self.ports;
        let per_tick = [
            ("odom", s.odom, p.odom.rejected()),
            ("scan", s.scan, p.scan.rejected()),
            ("cmd_vel", s.cmd_vel, p.cmd_vel.rejected()),
            ("cmd_receipt", s.cmd_receipt, p.cmd_receipt.rejected()),
        ];
        let total = s.messages + per_tick.iter().map(|(_, c, _)| c.seen).sum::<u64>();
        let parts: Vec<String> = per_tick
            .iter()
            .map(|(name, c, refused)| {
                format!("{name} {} ({} missed, {refused} refused)", c.seen, c.missed)
            })
            .collect();
        format!("{total} messages: {}", parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_foxglove_layout_shows_only_topics_the_viewer_publishes() {
        let layout: serde_json::Value =
            serde_json::from_str(include_str!("../../../launch/foxglove-layout.json")).unwrap();
        let mut named = Vec::new();
        for panel in layout["configById"].as_object().unwrap().values() {
            if let Some(topics) = panel["topics"].as_object() {
                named.extend(topics.keys().cloned());
            }
            for path in panel["paths"].as_array().into_iter().flatten() {
                let value = path["value"].as_str().unwrap();
                named.push(value.split('.').next().unwrap().to_string());
            }
            if let Some(t) = panel["topicToRender"].as_str() {
                named.push(t.to_string());
            }
            if let Some(t) = panel["publish"]["poseTopic"].as_str() {
                assert_eq!(t, crate::live::GOAL_TOPIC);
            }
        }
        assert!(named.len() >= 8, "{named:?}");
        for t in &named {
            assert!(
                VIEW_TOPICS.contains(&t.as_str()),
                "{t} is not a channel of the viewer"
            );
        }
        // the plotted fields exist in the JSON views
        let command = serde_json::to_value(CommandView::of(&Default::default())).unwrap();
        let latency = serde_json::to_value(LatencyView::of_receipt(&Default::default())).unwrap();
        for panel in layout["configById"].as_object().unwrap().values() {
            for path in panel["paths"].as_array().into_iter().flatten() {
                let (topic, field) = path["value"].as_str().unwrap().split_once('.').unwrap();
                let view = if topic == "/cmd_vel" {
                    &command
                } else {
                    &latency
                };
                assert!(view.get(field).is_some(), "{topic}.{field}");
            }
        }
    }
}
