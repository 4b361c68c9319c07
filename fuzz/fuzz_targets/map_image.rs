//! A map image (PGM, PNG or BMP, told apart by content) under a fixed, valid YAML: any bytes
//! give a grid or an error, never a panic nor an unbounded allocation.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use std::sync::OnceLock;

const YAML: &str = "image: m.pgm\nresolution: 0.05\norigin: [-1.0, 2.0, 0.5]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n";

fuzz_target!(|bytes: &[u8]| {
    static DESC: OnceLock<map_server::ros::MapYaml> = OnceLock::new();
    let desc = DESC.get_or_init(|| map_server::ros::parse_yaml(YAML, Path::new("m.yaml")).unwrap());
    let _ = map_server::ros::grid_from_image_bytes(desc, bytes);
});
