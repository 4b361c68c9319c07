//! No notification is lost: a subscriber that takes turns polling and sleeping, in each of the
//! three ways to wait, must be woken for every message, never left asleep until its timeout.
//! This guards the notifications publishers skip while every subscriber polls
//! (`shared-types/src/pollers.rs`): the adaptive waits below hold a polling lease.

use shared_types::ipc::{wait_any, Node, WaitStrategy, Waiter};
use shared_types::messages::Odometry;
use shared_types::topics::OdomTopic;
use std::time::{Duration, Instant};

#[test]
fn every_message_wakes_a_sleeping_subscriber() {
    let ns = format!("wakeups-{}", std::process::id());
    let count = 3000u64;
    let publisher_ns = ns.clone();
    let subscriber = std::thread::spawn(move || {
        let node = Node::new(&ns, "sub").unwrap();
        let odom = node.subscriber::<OdomTopic>().unwrap();
        let mut waiter = Waiter::new(WaitStrategy::Adaptive);
        let (mut worst_ns, mut timeouts) = (0u64, 0);
        let mut seen = 0;
        let start = Instant::now();
        while seen < count && start.elapsed() < Duration::from_secs(60) {
            // take turns with the three ways of waiting
            let asked = Instant::now();
            let deadline = asked + Duration::from_secs(2);
            let got = match seen % 3 {
                0 => odom.wait(Duration::from_secs(2)).unwrap(),
                1 => odom.wait_with(&mut waiter, None, deadline).unwrap(),
                _ => loop {
                    // a wake-up can trail a sample already taken: look again until due
                    if let Some(o) = odom.latest().unwrap() {
                        break Some(o);
                    }
                    let now = Instant::now();
                    if now >= deadline {
                        break None;
                    }
                    wait_any(&[&odom], deadline - now).unwrap();
                },
            };
            match got {
                Some(o) => {
                    let latency = shared_types::clock::monotonic_ns() - o.stamp_ns;
                    worst_ns = worst_ns.max(latency);
                    seen = o.seq + 1;
                }
                // a wait that ran to its deadline while messages kept coming
                None if asked.elapsed() >= Duration::from_secs(1) => timeouts += 1,
                None => {}
            }
        }
        (seen, Duration::from_nanos(worst_ns), timeouts)
    });
    std::thread::sleep(Duration::from_millis(300));
    let node = Node::new(&publisher_ns, "pub").unwrap();
    let odom = node.publisher::<OdomTopic>().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let mut rng = 7u64;
    for seq in 0..count {
        odom.send(Odometry {
            seq,
            stamp_ns: shared_types::clock::monotonic_ns(),
            ..Odometry::default()
        })
        .unwrap();
        // gaps of 0-400 us: the subscriber is caught polling, going to sleep, and asleep
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let gap = (rng >> 33) % 400;
        let until = Instant::now() + Duration::from_micros(gap);
        while Instant::now() < until {
            std::hint::spin_loop();
        }
    }
    let (seen, worst, timeouts) = subscriber.join().unwrap();
    assert_eq!(seen, count, "messages seen");
    // a lost notification leaves the subscriber asleep until its 2 s timeout
    assert_eq!(timeouts, 0, "waits that slept through messages");
    assert!(worst < Duration::from_secs(1), "worst delivery {worst:?}");
}
