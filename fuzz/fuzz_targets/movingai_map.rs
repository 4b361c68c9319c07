//! A MovingAI `.map` file: any text gives a grid or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|text: &str| {
    let _ = map_server::movingai::parse_map(text, Path::new("fuzz.map"));
});
