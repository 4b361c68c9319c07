//! A minimal zeronav base: a unicycle that applies the newest valid command, brakes when
//! commands stop, and carries a laser that sees nothing (every beam +inf: the local planner
//! still avoids what the map shows). Everything `shared-types/README.md` asks of a base; start
//! here for your own robot.
//!
//! From the repository's root, as the base of the paper scenario:
//!
//! ```sh
//! cargo build --release --workspace --bins --examples && target/release/launch run examples/minimal-base.toml
//! ```
use shared_types::clock::monotonic_ns;
use shared_types::ipc::{Node, Ticker};
use shared_types::messages::*;
use shared_types::topics::{CmdVelTopic, OdomTopic, ScanTopic, StatusTopic};
use shared_types::TwistLimits;
use std::time::{Duration, Instant};

const RATE_HZ: f64 = 10.0;
const CMD_TIMEOUT_S: f64 = 0.5;
const BEAMS: usize = 360;

/// The value after `flag` on the command line.
fn arg(flag: &str) -> Option<String> {
    std::env::args().skip_while(|a| a != flag).nth(1)
}

fn main() -> std::process::ExitCode {
    // a stack of another contract version is refused here with both versions named
    // (shared-types/CHANGELOG.md): say it as it is, not as a debug dump
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("minimal_base: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let namespace = arg("--namespace").unwrap_or_else(|| "default".into());
    let start: Vec<f64> = arg("--start")
        .unwrap_or("3,3,0".into())
        .split(',')
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    let node = Node::new(&namespace, "minimal-base")?;
    let scan = node.slice_publisher::<ScanTopic>(BEAMS)?;
    let odom = node.publisher::<OdomTopic>()?;
    let cmd = node.subscriber::<CmdVelTopic>()?;
    let status = node.publisher::<StatusTopic>()?;
    status.send(Status::new(
        ProcessKind::Base,
        StatusEvent::Ready,
        "minimal base",
    ))?;
    let limits = TwistLimits {
        max_v_x: 1.0,
        max_v_y: 0.0,
        max_w: 20f64.to_radians(),
    };
    let dt = 1.0 / RATE_HZ;
    let (mut pose, mut twist) = (Pose2D::new(start[0], start[1], start[2]), Twist2D::ZERO);
    let (mut t, mut last_command_t) = (0.0, f64::NEG_INFINITY);
    let (mut ticker, mut tick) = (Ticker::new(), Instant::now());
    for seq in 0.. {
        if Node::termination_requested() {
            break;
        }
        // 1. the scan, then the odometry of the same tick, each stamped just before sending
        let angle_increment = std::f32::consts::TAU / BEAMS as f32;
        let header = ScanHeader {
            seq,
            stamp_ns: monotonic_ns(),
            pose,
            angle_min: 0.0,
            angle_increment,
            range_min: 0.05,
            range_max: 30.0,
            count: BEAMS as u32,
            _reserved: 0,
        };
        scan.send_slice(header, &[f32::INFINITY; BEAMS])?;
        let sim_time_ns = (t * 1e9) as u64;
        odom.send(Odometry {
            seq,
            stamp_ns: monotonic_ns(),
            sim_time_ns,
            pose,
            twist,
        })?;
        // 2. the commands that came by the next tick: each checked, the newest valid one kept
        tick += Duration::from_secs_f64(dt);
        ticker.sleep_until(tick);
        while let Some(c) = cmd.receive()? {
            match limits.check(&c.twist) {
                Ok(()) => (twist, last_command_t) = (c.twist, t),
                Err(why) => eprintln!("refused a command: {why}"),
            }
        }
        // 3. no command for too long: stop (a real base brakes at its emergency deceleration)
        if t - last_command_t > CMD_TIMEOUT_S {
            twist = Twist2D::ZERO;
        }
        // the unicycle: eq. 4 of the paper for one tick
        let (s, c) = pose.yaw.sin_cos();
        pose = Pose2D::new(
            pose.x + twist.v_x * c * dt,
            pose.y + twist.v_x * s * dt,
            pose.yaw + twist.w * dt,
        );
        t += dt;
    }
    Ok(())
}
