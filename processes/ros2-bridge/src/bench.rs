//! The ROS 2 side of `launch bench latency`, run inside a loopback-only network namespace:
//!
//! - `ros2_dds`: the transport case. A base-like process publishes `nav_msgs/Odometry` and
//!   waits for the `geometry_msgs/TwistStamped` that answers it (the answer carries the
//!   odometry's stamp), from a planner-like process that answers at once: the round trip
//!   that `adaptive`, `block`, `spin` and `uds` measure over shared memory and a socket.
//! - `stack_ros2`: a ROS 2 robot for the real stack behind the bridge. It publishes odometry
//!   and an empty scan at a rate, follows the twists, and times each odometry message to the
//!   first twist after it: the loop's round trip as the ROS side sees it.

use crate::config::Reliability;
use crate::dds;
use crate::ros_msgs::{self, type_names, Header, LaserScan, Odometry, Time, Twist, TwistStamped};
use anyhow::bail;
use ros2_client::{Publisher, Subscription};
use rustdds::mio1::{Events, Interest, Poll, Token};
use serde::{Deserialize, Serialize};
use shared_types::clock::monotonic_ns;
use shared_types::ipc::Node as ZeronavNode;
use shared_types::ping::PingLink;
use shared_types::ping::PingResult;
use std::net::IpAddr;
use std::time::{Duration, Instant};

/// The transport case's topics: apart from any robot's.
const BENCH_ODOM: &str = "/zeronav_bench/odom";
const BENCH_CMD: &str = "/zeronav_bench/cmd_vel";

/// How long the planner-like side waits for odometry before it decides the run is over.
const ECHO_IDLE: Duration = Duration::from_secs(3);

/// DDS on loopback only: these run inside a namespace that has nothing else.
fn loopback() -> Option<Vec<IpAddr>> {
    Some(vec![IpAddr::from([127, 0, 0, 1])])
}

/// One reader in its own poll, waited on until a deadline without spinning.
struct Waiting<M: 'static> {
    reader: Subscription<M>,
    poll: Poll,
    events: Events,
}

impl<M: 'static + serde::de::DeserializeOwned> Waiting<M> {
    fn new(mut reader: Subscription<M>) -> anyhow::Result<Self> {
        let poll = Poll::new()?;
        poll.registry()
            .register(&mut reader, Token(0), Interest::READABLE)?;
        Ok(Self {
            reader,
            poll,
            events: Events::with_capacity(4),
        })
    }

    /// The next message, or `None` once `deadline` passed.
    fn next_until(&mut self, deadline: Instant) -> anyhow::Result<Option<M>> {
        loop {
            match self.reader.take() {
                Ok(Some((m, _))) => return Ok(Some(m)),
                Ok(None) => {}
                Err(e) => bail!("reading: {e:?}"),
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            match self.poll.poll(&mut self.events, Some(deadline - now)) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e.into()),
            }
        }
    }
}

fn odometry_at(stamp: Time, x: f64, y: f64, yaw: f64, v: f64, w: f64) -> Odometry {
    let pose = crate::convert::ros_pose(shared_types::messages::Pose2D::new(x, y, yaw));
    Odometry {
        header: Header {
            stamp,
            frame_id: "odom".into(),
        },
        child_frame_id: "base_link".into(),
        pose: ros_msgs::PoseWithCovariance {
            pose,
            covariance: [[0.0; 6]; 6],
        },
        twist: ros_msgs::TwistWithCovariance {
            twist: crate::convert::ros_twist(shared_types::messages::Twist2D {
                v_x: v,
                v_y: 0.0,
                w,
            }),
            covariance: [[0.0; 6]; 6],
        },
    }
}

/// The planner-like side: answers every odometry message with a twist carrying its stamp,
/// until SIGTERM or [`ECHO_IDLE`] without odometry.
pub fn echo() -> anyhow::Result<()> {
    let _ = ZeronavNode::termination_requested();
    let context = dds::context(loopback())?;
    let mut node = dds::node(&context, "zeronav_bench_planner")?;
    let qos = dds::qos(Reliability::Reliable);
    let odom_topic = dds::topic(&mut node, BENCH_ODOM, type_names::odometry(), &qos)?;
    let cmd_topic = dds::topic(&mut node, BENCH_CMD, type_names::twist_stamped(), &qos)?;
    let mut odom: Waiting<Odometry> = Waiting::new(node.create_subscription(&odom_topic, None)?)?;
    let cmd: Publisher<TwistStamped> = node.create_publisher(&cmd_topic, None)?;
    while !ZeronavNode::termination_requested() {
        let Some(o) = odom.next_until(Instant::now() + ECHO_IDLE)? else {
            break;
        };
        cmd.publish(TwistStamped {
            header: o.header,
            twist: Twist::default(),
        })
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    }
    Ok(())
}

/// The base-like side: starts `echo_exe bench-echo`, then `warmup + ticks` round trips at
/// `rate`, the last `ticks` counted.
pub fn ping(
    echo_exe: &std::path::Path,
    ticks: u64,
    rate: f64,
    warmup: u64,
) -> anyhow::Result<PingResult> {
    shared_types::ping::ping(echo_exe, &[], ticks, rate, warmup, || {
        let context = dds::context(loopback())?;
        let mut node = dds::node(&context, "zeronav_bench_base")?;
        let qos = dds::qos(Reliability::Reliable);
        let odom_topic = dds::topic(&mut node, BENCH_ODOM, type_names::odometry(), &qos)?;
        let cmd_topic = dds::topic(&mut node, BENCH_CMD, type_names::twist_stamped(), &qos)?;
        Ok(DdsPing {
            odom: node.create_publisher(&odom_topic, None)?,
            cmd: Waiting::new(node.create_subscription(&cmd_topic, None)?)?,
            _node: node,
            _context: context,
        })
    })
}

/// The base-like side's DDS writer and reader: odometry out, each message's number as its
/// stamp, which the twist answering it carries back.
struct DdsPing {
    odom: Publisher<Odometry>,
    cmd: Waiting<TwistStamped>,
    _node: ros2_client::Node,
    _context: ros2_client::Context,
}

impl PingLink for DdsPing {
    fn send(&mut self, seq: u64) -> anyhow::Result<()> {
        let stamp = Time::from_nanos(seq as i64);
        self.odom
            .publish(odometry_at(stamp, 0.0, 0.0, 0.0, 0.0, 0.0))
            .map_err(|e| anyhow::anyhow!("{e:?}"))
    }

    fn answer_until(&mut self, deadline: Instant) -> anyhow::Result<Option<u64>> {
        Ok(self
            .cmd
            .next_until(deadline)?
            .map(|a| a.header.stamp.to_nanos() as u64))
    }
}

/// What the bench robot measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RobotResult {
    /// Odometry messages counted.
    pub ticks: u64,
    /// For each odometry message answered before the next, the time to the first twist \[ns\].
    pub round_trips_ns: Vec<u64>,
    /// Odometry messages no twist answered before the next.
    pub unanswered: u64,
}

/// A ROS 2 robot for `stack_ros2`: starts at `start`, publishes odometry and an empty
/// 360-beam scan every `1 / rate` s (its clock: the system's) until SIGTERM, follows the
/// newest twist, and times each odometry message to the first twist after it. Nothing is
/// counted before the first answer (the stack starting) and the `warmup` ticks after it, and
/// at most `ticks` are.
pub fn robot(start: [f64; 3], rate: f64, warmup: u64, ticks: u64) -> anyhow::Result<RobotResult> {
    const BEAMS: usize = 360;
    // the SIGTERM handler, before anything can send it
    let _ = ZeronavNode::termination_requested();
    let context = dds::context(loopback())?;
    let mut node = dds::node(&context, "zeronav_bench_robot")?;
    let reliable = dds::qos(Reliability::Reliable);
    let odom_topic = dds::topic(&mut node, "/odom", type_names::odometry(), &reliable)?;
    let scan_topic = dds::topic(
        &mut node,
        "/scan",
        type_names::laser_scan(),
        &dds::qos(Reliability::BestEffort),
    )?;
    let cmd_topic = dds::topic(&mut node, "/cmd_vel", type_names::twist(), &reliable)?;
    let odom: Publisher<Odometry> = node.create_publisher(&odom_topic, None)?;
    let scan: Publisher<LaserScan> = node.create_publisher(&scan_topic, None)?;
    let mut cmd: Waiting<Twist> = Waiting::new(node.create_subscription(&cmd_topic, None)?)?;
    let period = Duration::from_secs_f64(1.0 / rate);
    let dt = period.as_secs_f64();
    let increment = std::f32::consts::TAU / BEAMS as f32;
    let [mut x, mut y, mut yaw] = start;
    let (mut v, mut w) = (0.0, 0.0);
    let mut out = RobotResult {
        ticks: 0,
        round_trips_ns: Vec::new(),
        unanswered: 0,
    };
    let mut next = Instant::now();
    // ticks left before counting starts; None until the stack first answers
    let mut uncounted: Option<u64> = None;
    while !ZeronavNode::termination_requested() {
        let stamp = Time::now();
        scan.publish(LaserScan {
            header: Header {
                stamp,
                frame_id: "laser".into(),
            },
            angle_min: 0.0,
            angle_max: increment * (BEAMS - 1) as f32,
            angle_increment: increment,
            range_min: 0.05,
            range_max: 30.0,
            ranges: vec![f32::INFINITY; BEAMS],
            ..LaserScan::default()
        })
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
        let sent = monotonic_ns();
        odom.publish(odometry_at(stamp, x, y, yaw, v, w))
            .map_err(|e| anyhow::anyhow!("{e:?}"))?;
        next += period;
        let mut round_trip = None;
        while let Some(t) = cmd.next_until(next)? {
            round_trip = round_trip.or(Some(monotonic_ns() - sent));
            (v, w) = (t.linear.x, t.angular.z);
        }
        match uncounted.as_mut() {
            Some(0) if out.ticks < ticks => {
                out.ticks += 1;
                match round_trip {
                    Some(ns) => out.round_trips_ns.push(ns),
                    None => out.unanswered += 1,
                }
            }
            Some(0) => {}
            Some(n) => *n -= 1,
            None if round_trip.is_some() => uncounted = Some(warmup),
            None => {}
        }
        // the unicycle over the tick (eq. 4)
        x += v * yaw.cos() * dt;
        y += v * yaw.sin() * dt;
        yaw += w * dt;
    }
    Ok(out)
}
