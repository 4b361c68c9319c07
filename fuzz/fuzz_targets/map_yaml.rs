//! A ROS map YAML: any text gives a map description or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|text: &str| {
    let _ = map_server::ros::parse_yaml(text, Path::new("fuzz.yaml"));
});
