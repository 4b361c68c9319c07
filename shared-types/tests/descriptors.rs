//! Creating and dropping nodes leaks no descriptor. Every `Node::new` sweeps the polling
//! registries in /dev/shm (`shared-types/src/ipc/pollers.rs`), opening each file it finds; a
//! long experiment creates a node per trial, so a descriptor kept per file and node would
//! reach the usual soft limit of 1024 within seconds. The test makes more nodes than that
//! limit: a leak of one descriptor per node fails it either way (the count, or `EMFILE`).
//!
//! Its own test binary: it counts this process's descriptors, which a test running beside it
//! would change.

use shared_types::ipc::Node;
use shared_types::topics::OdomTopic;

/// More than the usual soft limit of open descriptors (1024).
const NODES: usize = 1_500;

fn open_descriptors() -> usize {
    std::fs::read_dir("/proc/self/fd")
        .expect("/proc/self/fd lists this process's descriptors")
        .count()
}

#[test]
fn more_nodes_than_the_descriptor_limit_created_and_dropped_leave_the_count_unchanged() {
    let ns = format!("descriptors-{}", std::process::id());
    // a live registry for every sweep to open: one subscriber's, held throughout
    let holder = Node::new(&ns, "holder").expect("node");
    let _odom = holder.subscriber::<OdomTopic>().expect("odom subscriber");
    // the first node pays for what is opened once per process (iceoryx2's own files)
    drop(Node::new(&ns, "warm-up").expect("node"));
    let before = open_descriptors();
    for k in 0..NODES {
        let node = Node::new(&ns, &format!("n{k}")).expect("node");
        drop(node);
    }
    let after = open_descriptors();
    assert_eq!(
        after, before,
        "open descriptors: {before} before {NODES} nodes, {after} after"
    );
}
