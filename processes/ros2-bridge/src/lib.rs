//! zeronav's bridge to ROS 2: a robot whose driver speaks ROS 2 (odometry and laser in,
//! velocity commands out, over DDS) as zeronav's base, by the contract of
//! `shared-types/README.md`; and the ROS side of the latency benchmark.
//!
//! The only crate that links DDS (`ros2-client`, RustDDS): no other process pays for it.

pub mod bench;
pub mod bridge;
pub mod config;
pub mod convert;
pub mod dds;
pub mod ros_msgs;
pub mod tf;
