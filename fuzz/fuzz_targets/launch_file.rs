//! A launch file: any text gives a launch description or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|text: &str| {
    let _ = launch::launch_file::LaunchFile::parse(text, Path::new("fuzz.toml"));
});
