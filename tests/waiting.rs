//! The adaptive waiting strategy still delivers every message when the period changes or a
//! tick is late: the planner-like peer of `lab bench latency`, waiting adaptively, must
//! answer each odometry message of an irregular sequence.

use shared_types::ipc::{Node, WaitStrategy, Waiter};
use shared_types::messages::Odometry;
use shared_types::topics::{CmdVelTopic, OdomTopic, StatusTopic};
use std::time::{Duration, Instant};
use zeronav::{namespace, Proc};

fn exchange(peer_strategy: &str, base_strategy: WaitStrategy) {
    let ns = namespace(&format!("waiting-{peer_strategy}"));
    let node = Node::new(&ns, "test-base").unwrap();
    let odom = node.publisher::<OdomTopic>().unwrap();
    let cmd = node.subscriber::<CmdVelTopic>().unwrap();
    let status = node.subscriber::<StatusTopic>().unwrap();
    // 30 ticks at 10 ms, 30 at 3 ms, one 80 ms late, 20 at 20 ms
    let mut gaps: Vec<u64> = vec![10; 30];
    gaps.extend(vec![3; 30]);
    gaps.push(80);
    gaps.extend(vec![20; 20]);
    let _peer = Proc::start(
        "lab",
        &[
            "bench-peer",
            "--namespace",
            &ns,
            "--strategy",
            peer_strategy,
            "--ticks",
            &gaps.len().to_string(),
        ],
    );
    status
        .wait(Duration::from_secs(30))
        .unwrap()
        .expect("peer ready");
    std::thread::sleep(Duration::from_millis(100));
    let mut waiter = Waiter::new(base_strategy);
    for (seq, gap) in gaps.iter().enumerate() {
        std::thread::sleep(Duration::from_millis(*gap));
        let sent = Instant::now();
        odom.send(Odometry {
            seq: seq as u64,
            stamp_ns: shared_types::clock::monotonic_ns(),
            ..Odometry::default()
        })
        .unwrap();
        loop {
            let answer = cmd
                .wait_with(&mut waiter, Some(sent), sent + Duration::from_secs(5))
                .unwrap();
            let a = answer.unwrap_or_else(|| {
                panic!("{peer_strategy}: tick {seq} (after a {gap} ms gap) was never answered")
            });
            if a.odom_seq == seq as u64 {
                break;
            }
            assert!(a.odom_seq < seq as u64, "answers in order");
        }
    }
}

#[test]
fn adaptive_answers_every_tick_of_an_irregular_sequence() {
    exchange("adaptive", WaitStrategy::Adaptive);
}

#[test]
fn block_and_spin_answer_every_tick_too() {
    exchange("block", WaitStrategy::Block);
    exchange("spin", WaitStrategy::Spin);
}
