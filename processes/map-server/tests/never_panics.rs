//! Every parser returns an error, never panics, on arbitrary input: raw bytes, and valid files
//! with a stretch of bytes overwritten (which reaches the deeper checks).

use map_server::{movingai, ros};
use proptest::prelude::*;
use std::path::Path;

const YAML: &str = "image: m.pgm\nresolution: 0.05\norigin: [-1.0, 2.0, 0.5]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n";
const MAP: &str = "type octile\nheight 3\nwidth 4\nmap\n.@..\n..T.\n....\n";
const SCEN: &str = "version 1\n0\tm.map\t4\t3\t0\t0\t3\t2\t3.82842712\n";
const PGM: &[u8] = include_bytes!("../data/paper/paper.pgm");

/// `base` with `len` bytes at `at` replaced by `junk`.
fn mutate(base: &[u8], at: usize, junk: &[u8]) -> Vec<u8> {
    let mut v = base.to_vec();
    let at = at % (v.len() + 1);
    let end = (at + junk.len()).min(v.len());
    v.splice(at..end, junk.iter().copied());
    v
}

fn yaml() -> ros::MapYaml {
    ros::parse_yaml(YAML, Path::new("m.yaml")).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn map_yaml(bytes in proptest::collection::vec(any::<u8>(), 0..400), at in 0usize..200, junk in proptest::collection::vec(any::<u8>(), 0..12)) {
        let _ = ros::parse_yaml(&String::from_utf8_lossy(&bytes), Path::new("x.yaml"));
        let _ = ros::parse_yaml(&String::from_utf8_lossy(&mutate(YAML.as_bytes(), at, &junk)), Path::new("x.yaml"));
    }

    #[test]
    fn images(bytes in proptest::collection::vec(any::<u8>(), 0..600), at in 0usize..800, junk in proptest::collection::vec(any::<u8>(), 0..16)) {
        let y = yaml();
        let _ = ros::grid_from_image_bytes(&y, &bytes);
        let _ = ros::grid_from_image_bytes(&y, &mutate(PGM, at, &junk));
        let mut png_like = b"\x89PNG\r\n\x1a\n".to_vec();
        png_like.extend_from_slice(&bytes);
        let _ = ros::grid_from_image_bytes(&y, &png_like);
    }

    #[test]
    fn movingai_map_and_scen(bytes in proptest::collection::vec(any::<u8>(), 0..400), at in 0usize..80, junk in proptest::collection::vec(any::<u8>(), 0..10)) {
        let _ = movingai::parse_map(&String::from_utf8_lossy(&bytes), Path::new("x.map"));
        let _ = movingai::parse_map(&String::from_utf8_lossy(&mutate(MAP.as_bytes(), at, &junk)), Path::new("x.map"));
        let _ = movingai::parse_scen(&String::from_utf8_lossy(&bytes), Path::new("x.scen"));
        let _ = movingai::parse_scen(&String::from_utf8_lossy(&mutate(SCEN.as_bytes(), at, &junk)), Path::new("x.scen"));
    }
}

#[test]
fn a_huge_declared_size_is_refused_not_allocated() {
    let text = "type octile\nheight 99999999\nwidth 99999999\nmap\n";
    assert!(movingai::parse_map(text, Path::new("big.map")).is_err());
}
