//! Prints the odometry of a running stack, one line per message: the smallest subscriber of
//! zeronav's topics (`topic echo odom` is the full tool).
//!
//! With a stack running in namespace `demo` (for example
//! `target/release/launch run launch/paper.toml --namespace demo`), in another terminal:
//!
//! ```sh
//! cargo run --release --example echo_odom -- --namespace demo --count 10
//! ```
use shared_types::ipc::Node;
use shared_types::topics::OdomTopic;
use std::time::Duration;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arg = |flag: &str| std::env::args().skip_while(|a| a != flag).nth(1);
    let namespace = arg("--namespace").unwrap_or_else(|| "default".into());
    let count: u64 = arg("--count").map_or(Ok(u64::MAX), |c| c.parse())?;
    let node = Node::new(&namespace, "echo-odom")?;
    let odom = node.subscriber::<OdomTopic>()?;
    let mut printed = 0;
    while printed < count && !Node::termination_requested() {
        // sleeps until a message arrives (or half a second passes)
        if let Some(o) = odom.wait(Duration::from_millis(500))? {
            let p = o.pose;
            println!(
                "seq {} t {:.2} s  x {:.3} y {:.3} yaw {:.3}  v {:.3} w {:.3}",
                o.seq,
                o.sim_time_ns as f64 * 1e-9,
                p.x,
                p.y,
                p.yaw,
                o.twist.v_x,
                o.twist.w
            );
            printed += 1;
        }
    }
    Ok(())
}
