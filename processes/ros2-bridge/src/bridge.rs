//! The bridge as a base: a ROS 2 robot's odometry and laser become zeronav's `odom` and `scan`
//! (each odometry message a tick), zeronav's `cmd_vel` becomes the robot's twist; the map and
//! the plan go out for RViz and Foxglove, with the map -> odom transform. A robot that
//! localizes itself (`map_to_odom = "tf"`) has its own map -> odom read from `/tf` instead, at
//! each odometry message's stamp, and published on `localization`. With the fixed transform,
//! the stack's own estimate (the localizer's, on `localization`) corrects it on `/tf`: ROS
//! tools see the robot where the stack believes it is.
//!
//! One thread sleeps in one `epoll` on the DDS readers and the zeronav subscribers, so a
//! message on either side is handled as it arrives, and wakes for nothing else but the
//! odometry watchdog.

use crate::config::Ros2BridgeConfig;
use crate::convert::{self, CentredScan};
use crate::dds;
use crate::ros_msgs::{self, type_names, Header, LaserScan, Odometry, Time};
use crate::tf::{Gap, TransformBuffer};
use anyhow::Context as _;
use ros2_client::{Publisher as RosPublisher, Subscription};
use rustdds::mio1::{unix::SourceFd, Events, Interest, Poll, Token};
use shared_types::cli::RejectionReport;
use shared_types::clock::monotonic_ns;
use shared_types::geometry::compose;
use shared_types::ipc::{Node, Publisher, SlicePublisher, SliceSubscriber, Subscriber, Wakeable};
use shared_types::messages::{
    CmdReceipt, LocalizationState, Odometry as ZeronavOdometry, Pose2D, PoseEstimate, ProcessKind,
    ScanHeader, Status, StatusEvent, Twist2D,
};
use shared_types::topics::{
    CmdReceiptTopic, CmdVelTopic, LocalizationTopic, MapTopic, OdomTopic, PlanTopic, ScanTopic,
    StatusTopic,
};
use shared_types::TwistLimits;
use std::time::{Duration, Instant};

/// Names the ROS side's refusals in logs and on `status`.
const ROS_ODOM: &str = "ros odom";
const ROS_SCAN: &str = "ros scan";
const ROS_TF: &str = "ros tf";
const CMD_VEL: &str = "cmd_vel";

/// A scan older than this beside the odometry it goes out with is not re-timed to it: the
/// laser stopped, and its pose is the odometry's own.
const MAX_SCAN_AGE: Duration = Duration::from_secs(1);

/// How often the loop wakes when nothing happens (to see a termination request).
const IDLE_WAKE: Duration = Duration::from_millis(200);

/// How often the bridge says it still waits for the robot's first odometry.
const WAITING_LOG_PERIOD: Duration = Duration::from_secs(5);

const ODOM: Token = Token(0);
const SCAN: Token = Token(1);
const CMD: Token = Token(2);
const MAP: Token = Token(3);
const PLAN: Token = Token(4);
const TF: Token = Token(5);

/// The robot's command topic, as the launch file chose it.
enum CommandPublisher {
    Twist(RosPublisher<ros_msgs::Twist>),
    Stamped(RosPublisher<ros_msgs::TwistStamped>, String),
}

impl CommandPublisher {
    fn publish(&self, twist: Twist2D) -> anyhow::Result<()> {
        let t = convert::ros_twist(twist);
        match self {
            Self::Twist(p) => p.publish(t).map_err(|e| anyhow::anyhow!("{e:?}")),
            Self::Stamped(p, frame) => p
                .publish(ros_msgs::TwistStamped {
                    header: Header {
                        stamp: Time::now(),
                        frame_id: frame.clone(),
                    },
                    twist: t,
                })
                .map_err(|e| anyhow::anyhow!("{e:?}")),
        }
    }
}

/// What the bridge counts, for its log line at exit and the tests.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    /// ROS odometry messages forwarded (zeronav ticks).
    pub odometry: u64,
    /// ROS scans forwarded (once each; a scan may go out with several ticks).
    pub scans: u64,
    /// Commands forwarded to the robot.
    pub commands: u64,
    /// Commands held back while odometry was missing, or older than the command timeout.
    pub held: u64,
    /// Zero twists the watchdog sent.
    pub watchdog_stops: u64,
    /// map -> odom transforms taken from the robot's `/tf`.
    pub transforms: u64,
    /// Times the robot was stopped for want of a current map -> odom.
    pub transform_stops: u64,
}

/// The robot's own localization (`map_to_odom = "tf"`): its transforms, where the estimate
/// goes, and whether the robot stands for want of a current one.
struct OwnLocalization {
    tf_in: Subscription<ros_msgs::TfMessage>,
    out: Publisher<LocalizationTopic>,
    transforms: TransformBuffer,
    seq: u64,
    /// The robot's stamp \[ns\] of the first odometry message without a current transform,
    /// while there is none.
    stopped_since_ns: Option<i64>,
}

/// The newest scan and when it was taken (the ROS stamp \[ns\]).
struct NewestScan {
    scan: CentredScan,
    stamp_ns: i64,
    sent: bool,
}

/// The bridge between one ROS 2 robot and one zeronav namespace.
pub struct Bridge {
    config: Ros2BridgeConfig,
    limits: TwistLimits,
    cmd_timeout: Duration,
    // zeronav
    _node: Node,
    odom_out: Publisher<OdomTopic>,
    scan_out: SlicePublisher<ScanTopic>,
    receipts: Publisher<CmdReceiptTopic>,
    status: Publisher<StatusTopic>,
    cmd_in: Subscriber<CmdVelTopic>,
    map_in: SliceSubscriber<MapTopic>,
    plan_in: SliceSubscriber<PlanTopic>,
    // ROS 2, in drop order: readers and writers before their node, the node before its
    // context
    odom_in: Subscription<Odometry>,
    scan_in: Subscription<LaserScan>,
    cmd_out: CommandPublisher,
    map_out: RosPublisher<ros_msgs::OccupancyGrid>,
    plan_out: RosPublisher<ros_msgs::Path>,
    /// map -> odom out, when it is fixed.
    tf_out: Option<RosPublisher<ros_msgs::TfMessage>>,
    /// The stack's estimates, when map -> odom is fixed: a localizer's correction of it.
    estimate_in: Option<Subscriber<LocalizationTopic>>,
    /// The newest estimate's map -> odom (zeronav's odom frame is the fixed transform's map).
    correction: Pose2D,
    /// map -> odom in, when the robot localizes itself.
    own: Option<OwnLocalization>,
    _ros_node: ros2_client::Node,
    _context: ros2_client::Context,
    // the loop's state
    poll: Poll,
    rejections: RejectionReport,
    seq: u64,
    first_stamp_ns: Option<i64>,
    newest_scan: Option<NewestScan>,
    last_odometry: Option<Instant>,
    stopped_since: Option<Instant>,
    last_zero: Option<Instant>,
    waiting_logged: Instant,
    counts: Counts,
}

impl Bridge {
    /// Opens both sides: zeronav's services in `namespace`, and the ROS topics of `config`.
    pub fn new(namespace: &str, config: Ros2BridgeConfig) -> anyhow::Result<Self> {
        let node = Node::new(namespace, "ros2-bridge")?;
        let status = node.publisher::<StatusTopic>()?;
        let odom_out = node.publisher::<OdomTopic>()?;
        // scans up to the contract's limit keep their beams; most lasers have far fewer
        let scan_out = node.slice_publisher::<ScanTopic>(2048)?;
        let receipts = node.publisher::<CmdReceiptTopic>()?;
        let cmd_in = node.subscriber::<CmdVelTopic>()?;
        let map_in = node.slice_subscriber::<MapTopic>()?;
        let plan_in = node.slice_subscriber::<PlanTopic>()?;

        let context = dds::context(config.networks())?;
        let mut ros = dds::node(&context, &config.node_name)?;
        let odom_topic = dds::topic(
            &mut ros,
            &config.odom_topic,
            type_names::odometry(),
            &dds::qos(config.odom_qos),
        )?;
        let scan_topic = dds::topic(
            &mut ros,
            &config.scan_topic,
            type_names::laser_scan(),
            &dds::qos(config.scan_qos),
        )?;
        let odom_in = ros.create_subscription(&odom_topic, None)?;
        let scan_in = ros.create_subscription(&scan_topic, None)?;
        let cmd_qos = dds::qos(config.cmd_vel_qos);
        let cmd_out = if config.twist_stamped {
            let t = dds::topic(
                &mut ros,
                &config.cmd_vel_topic,
                type_names::twist_stamped(),
                &cmd_qos,
            )?;
            CommandPublisher::Stamped(ros.create_publisher(&t, None)?, config.base_frame.clone())
        } else {
            let t = dds::topic(
                &mut ros,
                &config.cmd_vel_topic,
                type_names::twist(),
                &cmd_qos,
            )?;
            CommandPublisher::Twist(ros.create_publisher(&t, None)?)
        };
        let map_topic = dds::topic(
            &mut ros,
            &config.map_topic,
            type_names::occupancy_grid(),
            &dds::latched(),
        )?;
        let map_out = ros.create_publisher(&map_topic, None)?;
        let plan_topic = dds::topic(
            &mut ros,
            &config.plan_topic,
            type_names::path(),
            &dds::qos(crate::config::Reliability::Reliable),
        )?;
        let plan_out = ros.create_publisher(&plan_topic, None)?;
        let tf_topic = dds::topic(
            &mut ros,
            &config.tf_topic,
            type_names::tf(),
            &dds::qos(crate::config::Reliability::Reliable),
        )?;
        let (tf_out, own, estimate_in) = if config.fixed_map_to_odom().is_some() {
            // taken when a transform goes out, never waited for
            let estimates = node.subscriber::<LocalizationTopic>()?;
            estimates.never_notify();
            (
                Some(ros.create_publisher(&tf_topic, None)?),
                None,
                Some(estimates),
            )
        } else {
            let own = OwnLocalization {
                tf_in: ros.create_subscription(&tf_topic, None)?,
                out: node.publisher::<LocalizationTopic>()?,
                transforms: TransformBuffer::default(),
                seq: 0,
                stopped_since_ns: None,
            };
            (None, Some(own), None)
        };

        let poll = Poll::new().context("creating the bridge's poll")?;
        let mut bridge = Self {
            limits: TwistLimits {
                max_v_x: config.max_v,
                max_v_y: 0.0,
                max_w: config.max_w,
            },
            cmd_timeout: Duration::from_secs_f64(config.cmd_timeout),
            config,
            _node: node,
            odom_out,
            scan_out,
            receipts,
            status,
            cmd_in,
            map_in,
            plan_in,
            odom_in,
            scan_in,
            cmd_out,
            map_out,
            plan_out,
            tf_out,
            estimate_in,
            correction: Pose2D::default(),
            own,
            _ros_node: ros,
            _context: context,
            poll,
            rejections: RejectionReport::new(ProcessKind::Base),
            seq: 0,
            first_stamp_ns: None,
            newest_scan: None,
            last_odometry: None,
            stopped_since: None,
            last_zero: None,
            waiting_logged: Instant::now(),
            counts: Counts::default(),
        };
        bridge.register()?;
        Ok(bridge)
    }

    fn register(&mut self) -> anyhow::Result<()> {
        let registry = self.poll.registry();
        registry.register(&mut self.odom_in, ODOM, Interest::READABLE)?;
        registry.register(&mut self.scan_in, SCAN, Interest::READABLE)?;
        if let Some(own) = &mut self.own {
            registry.register(&mut own.tf_in, TF, Interest::READABLE)?;
        }
        for (fd, token) in [
            (self.cmd_in.wake_fd(), CMD),
            (self.map_in.wake_fd(), MAP),
            (self.plan_in.wake_fd(), PLAN),
        ] {
            registry.register(&mut SourceFd(&fd), token, Interest::READABLE)?;
        }
        Ok(())
    }

    /// Runs until SIGINT/SIGTERM; returns what it counted.
    pub fn run(mut self) -> anyhow::Result<Counts> {
        self.status.send(Status::new(
            ProcessKind::Base,
            StatusEvent::Ready,
            &format!(
                "ros2-bridge: {} in, {} out",
                self.config.odom_topic, self.config.cmd_vel_topic
            ),
        ))?;
        tracing::info!(
            "bridging ROS 2 {} + {} -> zeronav odom + scan, zeronav cmd_vel -> {} ({})",
            self.config.odom_topic,
            self.config.scan_topic,
            self.config.cmd_vel_topic,
            if self.config.twist_stamped {
                "TwistStamped"
            } else {
                "Twist"
            }
        );
        let mut events = Events::with_capacity(16);
        while !Node::termination_requested() {
            let timeout = self.watchdog_due().unwrap_or(IDLE_WAKE).min(IDLE_WAKE);
            match self.poll.poll(&mut events, Some(timeout)) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e).context("waiting on the bridge's topics"),
            }
            // every source is looked at on every wake: a look at an empty one costs nothing,
            // and the order (scan before odometry, commands after) is the contract's
            self.take_scans();
            self.take_transforms();
            self.take_odometry()?;
            self.take_commands()?;
            self.take_map_and_plan()?;
            self.watchdog()?;
        }
        tracing::info!(
            "stopping: {} odometry messages forwarded, {} scans, {} commands ({} held back, {} \
             watchdog stops), {} map -> odom transforms ({} stops for want of one), {} refused",
            self.counts.odometry,
            self.counts.scans,
            self.counts.commands,
            self.counts.held,
            self.counts.watchdog_stops,
            self.counts.transforms,
            self.counts.transform_stops,
            self.rejections.total()
        );
        let _ = self.cmd_out.publish(Twist2D::ZERO);
        let _ = self.status.send(Status::new(
            ProcessKind::Base,
            StatusEvent::Stopping,
            "ros2-bridge",
        ));
        Ok(self.counts)
    }

    /// How long until odometry counts as stopped; `None` before the first or once stopped.
    fn watchdog_due(&self) -> Option<Duration> {
        match (self.last_odometry, self.stopped_since) {
            (Some(last), None) => Some(self.cmd_timeout.saturating_sub(last.elapsed())),
            (Some(_), Some(_)) => Some(self.cmd_timeout),
            _ => None,
        }
    }

    fn take_scans(&mut self) {
        loop {
            match self.scan_in.take() {
                Ok(Some((scan, _))) => {
                    match convert::centre_scan(&scan, self.config.laser_pose()) {
                        Ok(centred) => {
                            self.newest_scan = Some(NewestScan {
                                scan: centred,
                                stamp_ns: scan.header.stamp.to_nanos(),
                                sent: false,
                            })
                        }
                        Err(why) => {
                            self.rejections
                                .note(ROS_SCAN, 1, &why.to_string(), &self.status)
                        }
                    }
                }
                Ok(None) => return,
                Err(e) => self
                    .rejections
                    .note(ROS_SCAN, 1, &format!("{e:?}"), &self.status),
            }
        }
    }

    fn take_odometry(&mut self) -> anyhow::Result<()> {
        loop {
            let odom = match self.odom_in.take() {
                Ok(Some((odom, _))) => odom,
                Ok(None) => return Ok(()),
                Err(e) => {
                    self.rejections
                        .note(ROS_ODOM, 1, &format!("{e:?}"), &self.status);
                    continue;
                }
            };
            // a robot that localizes itself: its odometry stays in its odom frame
            let map_to_odom = self.config.fixed_map_to_odom().unwrap_or_default();
            match convert::odometry_in_map(&odom, map_to_odom) {
                Ok((pose, twist)) => self.tick(&odom, pose, twist)?,
                Err(why) => self
                    .rejections
                    .note(ROS_ODOM, 1, &why.to_string(), &self.status),
            }
        }
    }

    /// The robot's map -> odom transforms on `/tf` (the others are not the bridge's).
    fn take_transforms(&mut self) {
        let Some(own) = &mut self.own else {
            return;
        };
        loop {
            match own.tf_in.take() {
                Ok(Some((tf, _))) => {
                    for t in &tf.transforms {
                        let frames = (&self.config.map_frame, &self.config.odom_frame);
                        match convert::map_to_odom_of(t, frames.0, frames.1) {
                            Some(Ok((stamp_ns, transform))) => {
                                own.transforms.insert(stamp_ns, transform);
                                self.counts.transforms += 1;
                            }
                            Some(Err(why)) => {
                                self.rejections
                                    .note(ROS_TF, 1, &why.to_string(), &self.status)
                            }
                            None => {}
                        }
                    }
                }
                Ok(None) => return,
                Err(e) => self
                    .rejections
                    .note(ROS_TF, 1, &format!("{e:?}"), &self.status),
            }
        }
    }

    /// One tick: the robot's own map -> odom at the odometry's stamp when it localizes
    /// itself, then the newest scan (at the pose the robot had when it was taken), then the
    /// odometry, then the fixed map -> odom transform (corrected by the stack's newest estimate).
    fn tick(&mut self, odom: &Odometry, pose: Pose2D, twist: Twist2D) -> anyhow::Result<()> {
        let stamp_ns = odom.header.stamp.to_nanos();
        let first = *self.first_stamp_ns.get_or_insert(stamp_ns);
        let seq = self.seq;
        self.seq += 1;
        self.localize(
            seq,
            stamp_ns,
            stamp_ns.saturating_sub(first).max(0) as u64,
            pose,
        )?;
        if let Some(newest) = &mut self.newest_scan {
            let age_s = (stamp_ns - newest.stamp_ns) as f64 * 1e-9;
            let scan_pose = if age_s.abs() <= MAX_SCAN_AGE.as_secs_f64() {
                convert::advance(pose, twist, -age_s)
            } else {
                pose
            };
            let s = &newest.scan;
            self.scan_out.send_slice(
                ScanHeader {
                    seq,
                    stamp_ns: monotonic_ns(),
                    pose: scan_pose,
                    angle_min: s.angle_min,
                    angle_increment: s.angle_increment,
                    range_min: s.range_min,
                    range_max: s.range_max,
                    count: s.ranges.len() as u32,
                    _reserved: 0,
                },
                &s.ranges,
            )?;
            if !newest.sent {
                newest.sent = true;
                self.counts.scans += 1;
            }
        }
        self.odom_out.send(ZeronavOdometry {
            seq,
            stamp_ns: monotonic_ns(),
            sim_time_ns: stamp_ns.saturating_sub(first).max(0) as u64,
            pose,
            twist,
        })?;
        self.counts.odometry += 1;
        self.last_odometry = Some(Instant::now());
        if let Some(map_to_odom) = self.config.fixed_map_to_odom() {
            if let Some(estimates) = &self.estimate_in {
                if let Some(e) = estimates.latest()? {
                    self.correction = e.map_to_odom;
                }
            }
            self.publish_tf(odom.header.stamp, compose(self.correction, map_to_odom));
        }
        if let Some(since) = self.stopped_since.take() {
            let missing = since.elapsed().as_secs_f64() + self.config.cmd_timeout;
            tracing::info!("odometry is back after {missing:.2} s: commands go through again");
            let mut s = Status::new(
                ProcessKind::Base,
                StatusEvent::OdometryResumed,
                &format!("{} is back after {missing:.2} s", self.config.odom_topic),
            );
            s.value = missing;
            self.status.send(s)?;
        }
        Ok(())
    }

    /// A robot that localizes itself: its map -> odom at the odometry's stamp goes out on
    /// `localization` (before the odometry, so that every consumer puts the tick on the map
    /// with its own transform); with none current, the robot is stopped until one comes.
    fn localize(
        &mut self,
        seq: u64,
        stamp_ns: i64,
        sim_time_ns: u64,
        odom_pose: Pose2D,
    ) -> anyhow::Result<()> {
        let Some(own) = &mut self.own else {
            return Ok(());
        };
        let timeout_ns = (self.config.tf_timeout * 1e9) as i64;
        match own.transforms.at(stamp_ns, timeout_ns) {
            Ok(map_to_odom) => {
                own.seq += 1;
                own.out.send(PoseEstimate {
                    seq: own.seq,
                    stamp_ns: monotonic_ns(),
                    odom_seq: seq,
                    sim_time_ns,
                    update_ns: 0,
                    map_to_odom,
                    pose: compose(map_to_odom, odom_pose),
                    // the robot's /tf carries no covariance; its particles are its own
                    covariance: [0.0; 9],
                    particles: 0,
                    state: LocalizationState::Tracking as u32,
                    updated: 1,
                    _reserved: 0,
                })?;
                if let Some(since_ns) = own.stopped_since_ns.take() {
                    let missing = (stamp_ns - since_ns) as f64 * 1e-9 + self.config.tf_timeout;
                    tracing::info!(
                        "map -> odom on {} is current again: commands go through",
                        self.config.tf_topic
                    );
                    let mut s = Status::new(
                        ProcessKind::Base,
                        StatusEvent::TransformResumed,
                        &format!("map -> odom on {} is current again", self.config.tf_topic),
                    );
                    s.value = missing;
                    self.status.send(s)?;
                }
            }
            Err(gap) if own.stopped_since_ns.is_none() => {
                own.stopped_since_ns = Some(stamp_ns);
                let (text, value) = match gap {
                    Gap::Missing => (
                        format!(
                            "no {} -> {} on {} yet: is the robot's localization running?",
                            self.config.map_frame, self.config.odom_frame, self.config.tf_topic
                        ),
                        0.0,
                    ),
                    Gap::Stale { age_s } => (
                        format!(
                            "the newest {} -> {} on {} is {age_s:.2} s older than the odometry \
                             (tf_timeout {} s)",
                            self.config.map_frame,
                            self.config.odom_frame,
                            self.config.tf_topic,
                            self.config.tf_timeout
                        ),
                        age_s,
                    ),
                };
                tracing::warn!("{text}: commanding zero, holding commands back until it comes");
                self.cmd_out.publish(Twist2D::ZERO)?;
                self.counts.transform_stops += 1;
                let mut s = Status::new(ProcessKind::Base, StatusEvent::TransformStopped, &text);
                s.value = value;
                self.status.send(s)?;
            }
            Err(_) => {}
        }
        Ok(())
    }

    /// Whether the robot stands for want of a current map -> odom.
    fn without_transform(&self) -> bool {
        self.own
            .as_ref()
            .is_some_and(|own| own.stopped_since_ns.is_some())
    }

    fn publish_tf(&self, stamp: Time, map_to_odom: Pose2D) {
        let Some(tf_out) = &self.tf_out else {
            return;
        };
        let t = convert::ros_pose(map_to_odom);
        let tf = ros_msgs::TfMessage {
            transforms: vec![ros_msgs::TransformStamped {
                header: Header {
                    stamp,
                    frame_id: self.config.map_frame.clone(),
                },
                child_frame_id: self.config.odom_frame.clone(),
                transform: ros_msgs::Transform {
                    translation: t.position,
                    rotation: t.orientation,
                },
            }],
        };
        if let Err(e) = tf_out.publish(tf) {
            tracing::debug!("{}: {e:?}", self.config.tf_topic);
        }
    }

    fn take_commands(&mut self) -> anyhow::Result<()> {
        while let Some(cmd) = self.cmd_in.receive()? {
            let received = monotonic_ns();
            if let Err(why) = self.limits.check(&cmd.twist) {
                self.rejections
                    .note(CMD_VEL, 1, &why.to_string(), &self.status);
                continue;
            }
            // never command the robot from data older than the timeout, nor while its
            // odometry is missing
            let age = Duration::from_nanos(received.saturating_sub(cmd.odom_stamp_ns));
            if self.stopped_since.is_some() || self.without_transform() || age > self.cmd_timeout {
                self.counts.held += 1;
                continue;
            }
            self.cmd_out.publish(cmd.twist)?;
            self.counts.commands += 1;
            self.receipts.send(CmdReceipt::of(&cmd, received))?;
        }
        self.rejections.check(CMD_VEL, &self.cmd_in, &self.status);
        Ok(())
    }

    fn take_map_and_plan(&mut self) -> anyhow::Result<()> {
        if let Some(map) = self.map_in.latest()? {
            let (h, cells) = (map.user_header(), map.payload());
            let grid = ros_msgs::OccupancyGrid {
                header: Header {
                    stamp: Time::now(),
                    frame_id: self.config.map_frame.clone(),
                },
                info: ros_msgs::MapMetaData {
                    map_load_time: Time::now(),
                    resolution: h.resolution as f32,
                    width: h.width,
                    height: h.height,
                    origin: convert::ros_pose(h.origin),
                },
                data: cells.iter().map(|&c| convert::ros_occupancy(c)).collect(),
            };
            tracing::info!(
                "map {} x {} at {} m/cell out on {}",
                h.width,
                h.height,
                h.resolution,
                self.config.map_topic
            );
            self.map_out
                .publish(grid)
                .map_err(|e| anyhow::anyhow!("{}: {e:?}", self.config.map_topic))?;
        }
        if let Some(plan) = self.plan_in.latest()? {
            let stamp = Time::now();
            let header = Header {
                stamp,
                frame_id: self.config.map_frame.clone(),
            };
            let path = ros_msgs::Path {
                header: header.clone(),
                poses: plan
                    .payload()
                    .iter()
                    .map(|p| ros_msgs::PoseStamped {
                        header: header.clone(),
                        pose: convert::ros_pose(*p),
                    })
                    .collect(),
            };
            self.plan_out
                .publish(path)
                .map_err(|e| anyhow::anyhow!("{}: {e:?}", self.config.plan_topic))?;
        }
        Ok(())
    }

    /// Odometry missing for longer than the command timeout: command zero, hold commands back
    /// and say so; while it stays missing, command zero again every timeout.
    fn watchdog(&mut self) -> anyhow::Result<()> {
        let Some(last) = self.last_odometry else {
            if self.waiting_logged.elapsed() >= WAITING_LOG_PERIOD {
                self.waiting_logged = Instant::now();
                tracing::warn!(
                    "no odometry on {} yet: is the robot's driver running, on ROS_DOMAIN_ID {} \
                     (this bridge's), reachable through {}?",
                    self.config.odom_topic,
                    crate::config::domain_id().unwrap_or(0),
                    if self.config.networks.is_empty() {
                        "any interface".to_string()
                    } else {
                        self.config.networks.join(", ")
                    }
                );
            }
            return Ok(());
        };
        let missing = last.elapsed();
        if missing <= self.cmd_timeout {
            return Ok(());
        }
        if self
            .last_zero
            .is_some_and(|t| t.elapsed() < self.cmd_timeout)
            && self.stopped_since.is_some()
        {
            return Ok(());
        }
        self.cmd_out.publish(Twist2D::ZERO)?;
        self.counts.watchdog_stops += 1;
        self.last_zero = Some(Instant::now());
        if self.stopped_since.is_none() {
            self.stopped_since = Some(Instant::now());
            tracing::warn!(
                "no odometry on {} for {:.2} s (command timeout {} s): commanding zero, holding \
                 commands back until it returns",
                self.config.odom_topic,
                missing.as_secs_f64(),
                self.config.cmd_timeout
            );
            let mut s = Status::new(
                ProcessKind::Base,
                StatusEvent::OdometryStopped,
                &format!(
                    "no odometry on {} for {:.2} s",
                    self.config.odom_topic,
                    missing.as_secs_f64()
                ),
            );
            s.value = missing.as_secs_f64();
            self.status.send(s)?;
        }
        Ok(())
    }
}
