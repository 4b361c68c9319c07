//! `topic`: look at (and poke) the stack's topics, like `ros2 topic`.

use anyhow::{bail, Context};
use clap::{Parser, Subcommand};
use launch::json;
use serde_json::Value;
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{list_services, Domain, Node, DOMAIN_ENV};
use shared_types::messages::{CmdVel, Goal, PlannerState, Pose2D, Twist2D};
use shared_types::topics::{self, *};
use std::time::{Duration, Instant};

/// Inspect zeronav's topics: list the live services, print messages, measure rates, and
/// publish hand-made messages (for tests and fault injection).
#[derive(Parser, Debug)]
#[command(name = "topic", version)]
struct Args {
    /// The iceoryx2 domain to look in (see `launch run`'s domains); the default domain when
    /// omitted.
    #[arg(long, global = true, env = DOMAIN_ENV)]
    domain: Option<String>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// List the live services of the stack (zeronav/<namespace>/<topic>).
    List {
        /// Only this namespace (all namespaces when omitted).
        #[arg(long)]
        namespace: Option<String>,
    },
    /// Print the messages of one topic as they arrive.
    Echo {
        /// map, goal, odom, scan, plan, cmd_vel or status.
        topic: String,
        /// Namespace of the topics.
        #[arg(long, default_value = "default")]
        namespace: String,
        /// Print one message, then exit.
        #[arg(long)]
        once: bool,
        /// One JSON object per line.
        #[arg(long)]
        json: bool,
        /// Give up after this many seconds without a message (exit 1) [s]; 0 waits forever.
        #[arg(long, default_value_t = 0.0)]
        timeout: f64,
    },
    /// Print the rate at which a topic's messages arrive, once a second.
    Hz {
        /// map, goal, odom, scan, plan, cmd_vel or status.
        topic: String,
        /// Namespace of the topics.
        #[arg(long, default_value = "default")]
        namespace: String,
        /// Stop after this many seconds [s]; 0 runs until Ctrl-C.
        #[arg(long, default_value_t = 0.0)]
        duration: f64,
    },
    /// Publish hand-made messages: `cmd_vel -- v,vy,w` or `goal -- x,y[,yaw]`.
    /// Values are not checked here (NaN and inf are allowed), so receivers can be tested.
    Pub {
        /// cmd_vel or goal.
        topic: String,
        /// Namespace of the topics.
        #[arg(long, default_value = "default")]
        namespace: String,
        /// How many messages to send.
        #[arg(long, default_value_t = 1)]
        count: u64,
        /// Messages per second when count > 1 [Hz].
        #[arg(long, default_value_t = 10.0)]
        rate: f64,
        /// Comma-separated numbers (see above).
        #[arg(allow_hyphen_values = true)]
        values: String,
    },
}

fn main() {
    shared_types::cli::init_logging();
    let args = Args::parse();
    shared_types::cli::exit("topic", run(args));
}

fn run(args: Args) -> anyhow::Result<i32> {
    let domain = match args.domain.as_deref() {
        Some(name) if !name.is_empty() => Domain::named(name)?,
        _ => Domain::default(),
    };
    // every node of this process lives in that domain (`Node::new` reads the variable)
    std::env::set_var(DOMAIN_ENV, domain.name().unwrap_or(""));
    match args.command {
        Command::List { namespace } => {
            if let Some(ns) = &namespace {
                topics::check_namespace(ns)?;
            }
            for s in list_services(&domain, namespace.as_deref())? {
                if s.pattern == "publish_subscribe" {
                    println!("{}", s.name);
                }
            }
            Ok(0)
        }
        Command::Echo {
            topic,
            namespace,
            once,
            json,
            timeout,
        } => echo(&topic, &namespace, once, json, timeout),
        Command::Hz {
            topic,
            namespace,
            duration,
        } => hz(&topic, &namespace, duration),
        Command::Pub {
            topic,
            namespace,
            count,
            rate,
            values,
        } => publish(&topic, &namespace, count, rate, &values),
    }
}

fn check_topic(topic: &str) -> anyhow::Result<()> {
    if !topics::ALL.contains(&topic) {
        bail!(
            "unknown topic {topic:?}; the topics are {}",
            topics::ALL.join(", ")
        );
    }
    Ok(())
}

/// Calls `on_message` with each message of `topic` as JSON until it returns false, SIGINT, or
/// `timeout` without a message (then an error).
fn for_each_message(
    topic: &str,
    namespace: &str,
    node_name: &str,
    timeout: Option<Duration>,
    mut on_message: impl FnMut(Value) -> bool,
) -> anyhow::Result<()> {
    check_topic(topic)?;
    let node = Node::new(namespace, node_name)?;
    let slice = 0.2_f64;
    let mut last = Instant::now();
    macro_rules! pump {
        ($sub:expr, $to_json:expr) => {{
            let sub = $sub;
            while !Node::termination_requested() {
                let mut got = false;
                if let Some(s) = sub.wait(Duration::from_secs_f64(slice))? {
                    got = true;
                    last = Instant::now();
                    if !on_message($to_json(&s)) {
                        return Ok(());
                    }
                    // more than the newest may have arrived: print every one in order
                    while let Some(s) = sub.receive()? {
                        if !on_message($to_json(&s)) {
                            return Ok(());
                        }
                    }
                }
                if let Some(why) = sub.take_rejection() {
                    eprintln!("topic: refused a message on {topic}: {why}");
                }
                if !got && timeout.is_some_and(|t| last.elapsed() >= t) {
                    bail!(
                        "no message on zeronav/{namespace}/{topic} within {:.1} s",
                        timeout.unwrap().as_secs_f64()
                    );
                }
            }
            Ok(())
        }};
    }
    match topic {
        "map" => pump!(
            node.slice_subscriber::<MapTopic>()?,
            |s: &shared_types::ipc::SliceSample<MapTopic>| json::grid(s.user_header(), s.payload())
        ),
        "scan" => pump!(
            node.slice_subscriber::<ScanTopic>()?,
            |s: &shared_types::ipc::SliceSample<ScanTopic>| json::scan(
                s.user_header(),
                s.payload()
            )
        ),
        "plan" => pump!(
            node.slice_subscriber::<PlanTopic>()?,
            |s: &shared_types::ipc::SliceSample<PlanTopic>| json::plan(
                s.user_header(),
                s.payload()
            )
        ),
        "obstacles" => pump!(
            node.slice_subscriber::<ObstaclesTopic>()?,
            |s: &shared_types::ipc::SliceSample<ObstaclesTopic>| json::obstacles(
                s.user_header(),
                s.payload()
            )
        ),
        "goal" => pump!(
            node.subscriber::<GoalTopic>()?,
            |s: &shared_types::ipc::Sample<GoalTopic>| json::goal(s)
        ),
        "odom" => pump!(
            node.subscriber::<OdomTopic>()?,
            |s: &shared_types::ipc::Sample<OdomTopic>| json::odometry(s)
        ),
        "cmd_vel" => pump!(
            node.subscriber::<CmdVelTopic>()?,
            |s: &shared_types::ipc::Sample<CmdVelTopic>| json::cmd_vel(s)
        ),
        "cmd_receipt" => pump!(
            node.subscriber::<CmdReceiptTopic>()?,
            |s: &shared_types::ipc::Sample<CmdReceiptTopic>| json::cmd_receipt(s)
        ),
        "truth" => pump!(
            node.subscriber::<TruthTopic>()?,
            |s: &shared_types::ipc::Sample<TruthTopic>| json::truth(s)
        ),
        "status" => pump!(
            node.subscriber::<StatusTopic>()?,
            |s: &shared_types::ipc::Sample<StatusTopic>| json::status(s)
        ),
        _ => unreachable!("checked above"),
    }
}

fn echo(
    topic: &str,
    namespace: &str,
    once: bool,
    as_json: bool,
    timeout: f64,
) -> anyhow::Result<i32> {
    let timeout = (timeout > 0.0).then(|| Duration::from_secs_f64(timeout));
    for_each_message(topic, namespace, "topic-echo", timeout, |v| {
        if as_json {
            println!("{v}");
        } else {
            println!(
                "{}\n---",
                serde_json::to_string_pretty(&v).unwrap_or_default()
            );
        }
        !once
    })?;
    Ok(0)
}

fn hz(topic: &str, namespace: &str, duration: f64) -> anyhow::Result<i32> {
    let start = Instant::now();
    let mut window_start = Instant::now();
    let mut stamps: Vec<Instant> = Vec::new();
    let until = (duration > 0.0).then(|| Duration::from_secs_f64(duration));
    let report = |stamps: &[Instant]| {
        if stamps.len() < 2 {
            println!("no messages");
            return;
        }
        let gaps: Vec<f64> = stamps
            .windows(2)
            .map(|w| (w[1] - w[0]).as_secs_f64())
            .collect();
        let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
        let min = gaps.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = gaps.iter().cloned().fold(0.0, f64::max);
        println!(
            "average rate: {:.3} Hz  min {:.4} s  max {:.4} s  n={}",
            1.0 / mean,
            min,
            max,
            stamps.len()
        );
    };
    for_each_message(topic, namespace, "topic-hz", None, |_| {
        stamps.push(Instant::now());
        if window_start.elapsed() >= Duration::from_secs(1) {
            report(&stamps);
            // keep the last stamp so the next window measures the gap across the boundary
            let last = *stamps.last().unwrap();
            stamps.clear();
            stamps.push(last);
            window_start = Instant::now();
        }
        until.is_none_or(|u| start.elapsed() < u)
    })?;
    Ok(0)
}

fn numbers(values: &str, topic: &str, expected: &str) -> anyhow::Result<Vec<f64>> {
    values
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .with_context(|| format!("{topic} takes {expected}; {v:?} is not a number"))
        })
        .collect()
}

/// How long `topic pub` keeps its publisher after the last message.
const PUBLISHER_LINGER: Duration = Duration::from_millis(500);

fn publish(
    topic: &str,
    namespace: &str,
    count: u64,
    rate: f64,
    values: &str,
) -> anyhow::Result<i32> {
    if !(rate.is_finite() && rate > 0.0) {
        bail!("--rate must be a positive number of messages per second, got {rate}");
    }
    let node = Node::new(namespace, "topic-pub")?;
    let period = Duration::from_secs_f64(1.0 / rate);
    let send: Box<dyn Fn(u64) -> anyhow::Result<()>> = match topic {
        "cmd_vel" => {
            let v = numbers(values, topic, "v,vy,w [m/s, m/s, rad/s]")?;
            let [v_x, v_y, w] = v[..] else {
                bail!("cmd_vel takes three values v,vy,w, got {}", v.len());
            };
            let publisher = node.publisher::<CmdVelTopic>()?;
            Box::new(move |_| {
                let now = monotonic_ns();
                publisher.send(CmdVel {
                    twist: Twist2D { v_x, v_y, w },
                    receive_stamp_ns: now,
                    send_stamp_ns: now,
                    state: PlannerState::Tracking as u32,
                    ..CmdVel::default()
                })?;
                Ok(())
            })
        }
        "goal" => {
            let v = numbers(values, topic, "x,y[,yaw] [m, m, rad]")?;
            let (x, y, yaw, use_yaw) = match v[..] {
                [x, y] => (x, y, 0.0, 0),
                [x, y, yaw] => (x, y, yaw, 1),
                _ => bail!("goal takes x,y or x,y,yaw, got {} values", v.len()),
            };
            let publisher = node.publisher::<GoalTopic>()?;
            Box::new(move |i| {
                publisher.send(Goal {
                    seq: i + 1,
                    stamp_ns: monotonic_ns(),
                    pose: Pose2D::new(x, y, yaw),
                    use_yaw,
                    _reserved: 0,
                })?;
                Ok(())
            })
        }
        other => bail!("topic pub supports cmd_vel and goal, not {other:?}"),
    };
    // Give subscribers that are being discovered a moment to connect (a history topic's late
    // joiners get the last message anyway).
    std::thread::sleep(Duration::from_millis(50));
    for i in 0..count {
        if Node::termination_requested() {
            break;
        }
        send(i)?;
        if i + 1 < count {
            std::thread::sleep(period);
        }
    }
    // A sample lives in its publisher's shared memory, and a subscriber that reads it after
    // the publisher is gone may find it gone too: the publisher stays a moment for them.
    std::thread::sleep(PUBLISHER_LINGER);
    Ok(0)
}
