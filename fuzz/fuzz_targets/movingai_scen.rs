//! A MovingAI `.scen` file: any text gives problems or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|text: &str| {
    let _ = map_server::movingai::parse_scen(text, Path::new("fuzz.scen"));
});
