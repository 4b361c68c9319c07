//! The launch-file and scenario parsers return an error, never panic, on arbitrary input.

use launch::launch_file::LaunchFile;
use proptest::prelude::*;
use std::path::Path;

const PAPER: &str = include_str!("../paper-dynamic.toml");

fn mutate(base: &[u8], at: usize, junk: &[u8]) -> Vec<u8> {
    let mut v = base.to_vec();
    let at = at % (v.len() + 1);
    let end = (at + junk.len()).min(v.len());
    v.splice(at..end, junk.iter().copied());
    v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn launch_files(bytes in proptest::collection::vec(any::<u8>(), 0..400), at in 0usize..1200, junk in proptest::collection::vec(any::<u8>(), 0..12)) {
        let _ = LaunchFile::parse(&String::from_utf8_lossy(&bytes), Path::new("x.toml"));
        let _ = LaunchFile::parse(&String::from_utf8_lossy(&mutate(PAPER.as_bytes(), at, &junk)), Path::new("x.toml"));
    }

    #[test]
    fn scenarios(bytes in proptest::collection::vec(any::<u8>(), 0..300), at in 0usize..200, junk in proptest::collection::vec(any::<u8>(), 0..10)) {
        let valid = "[[obstacles]]\nshape = \"circle\"\nradius = 0.3\nstart = [11.0, 7.0]\nwaypoints = [[6.0, 4.5]]\nspeed = 0.4\n";
        let _ = sim_base::Scenario::parse(&String::from_utf8_lossy(&bytes), std::path::Path::new("s.toml"));
        let _ = sim_base::Scenario::parse(&String::from_utf8_lossy(&mutate(valid.as_bytes(), at, &junk)), std::path::Path::new("s.toml"));
    }
}
