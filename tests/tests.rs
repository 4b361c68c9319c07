//! zeronav's end-to-end tests: one test binary (ripgrep's layout), one module per feature.

// Map loading through `map-server --check`, on every shipped map and on bad input.
mod maps;
// The map topic across processes: a 1000 x 1000 grid, late joiners, clean shutdown.
mod map_topic;
// The global-planner process: plans, replans when blocked and on a map change, "no path".
mod global_planner;
// `launch run`: the paper scenario, latency, signals, parallel runs, bad files, a killed process.
mod launcher;
// Realtime faults: a dead planner stops the robot in time; a saturated CPU.
mod reliability;
// sim-base as a process: rate, laser ranges, refused commands.
mod sim_base;
// `launch bench latency` runs and reports every case.
mod bench;
// Waiting strategies: every message is delivered whatever the timing.
mod waiting;
// The examples in examples/ run as their headers say.
mod examples;
// Obstacles left on the way: driven around, planned around, forgotten, or blocked with a reason.
mod parked;
// Lockstep runs that repeat themselves bit for bit, under load and in parallel.
mod lockstep;
// `launch experiment sweep`: the paper's claims over every shipped map.
mod sweep;
// `launch experiment clutter`: BARN-style cluttered fields and BARN's metric.
mod clutter;
// `launch experiment encounters`: people who never yield, met in aisles.
mod encounters;
// The viewer: recorded runs read back with an independent reader, replay and rerun.
mod viewer;
// ros2-bridge with a fake ROS 2 robot on Cyclone DDS, inside a loopback-only namespace.
mod ros2;
// A run split across two domains joined by iceoryx2's tunnel over Zenoh, inside a loopback-only
// namespace.
mod split;
// The split run over mutual TLS: peers without our CA's certificate refused, a peer with one
// kept to what the launch file lets in.
mod split_tls;
// The commands of the README and docs/ work as written.
mod docs_commands;
// Odometry that drifts as a real base's does, and the robot on the map.
mod localization;
// People who do not yield: the robot gets out of their way, and a collision says who moved.
mod yielding;
