//! `map-server --check --json` on every shipped map, against counts computed here from the
//! raw pixels (or characters) with Nav2's rule, and on each kind of bad input.

use serde_json::Value;
use std::path::Path;
use std::time::Duration;
use zeronav::{data, run};

const T: Duration = Duration::from_secs(30);

fn check(map: &Path) -> Value {
    let (code, out, err) = run(
        "map-server",
        &["--map", map.to_str().unwrap(), "--check", "--json"],
        T,
    );
    assert_eq!(
        code,
        0,
        "map-server --check {} failed: {err}",
        map.display()
    );
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("not JSON ({e}): {out}"))
}

/// A binary PGM (P5, 8-bit) parsed by hand: header tokens with `#` comments skipped.
fn read_pgm(path: &Path) -> (usize, usize, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    let mut pos = 0;
    let mut tokens = Vec::new();
    while tokens.len() < 4 {
        while bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if bytes[pos] == b'#' {
            while bytes[pos] != b'\n' {
                pos += 1;
            }
            continue;
        }
        let start = pos;
        while !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        tokens.push(String::from_utf8(bytes[start..pos].to_vec()).unwrap());
    }
    pos += 1; // the single whitespace after maxval
    assert_eq!(tokens[0], "P5");
    assert_eq!(tokens[3], "255");
    let (w, h): (usize, usize) = (tokens[1].parse().unwrap(), tokens[2].parse().unwrap());
    (w, h, bytes[pos..pos + w * h].to_vec())
}

/// (occupied, free, unknown) by Nav2's trinary rule, negate 0.
fn trinary_counts(pixels: &[u8], occupied_thresh: f64, free_thresh: f64) -> (u64, u64, u64) {
    let mut c = (0, 0, 0);
    for &p in pixels {
        let occ = 1.0 - p as f64 / 255.0;
        if occ > occupied_thresh {
            c.0 += 1
        } else if occ < free_thresh {
            c.1 += 1
        } else {
            c.2 += 1
        }
    }
    c
}

fn counts(v: &Value) -> (u64, u64, u64) {
    (
        v["occupied"].as_u64().unwrap(),
        v["free"].as_u64().unwrap(),
        v["unknown"].as_u64().unwrap(),
    )
}

#[test]
fn ros_trinary_maps_match_nav2_rule_on_raw_pixels() {
    for (yaml, pgm, occ, free, w, h, origin) in [
        (
            "ros-maps/tb3_sandbox/tb3_sandbox.yaml",
            "ros-maps/tb3_sandbox/tb3_sandbox.pgm",
            0.65,
            0.196,
            384,
            384,
            [-10.0, -10.0, 0.0],
        ),
        (
            "ros-maps/turtlebot3_world_robotis/map.yaml",
            "ros-maps/turtlebot3_world_robotis/map.pgm",
            0.65,
            0.196,
            384,
            384,
            [-10.0, -10.0, 0.0],
        ),
        (
            "ros-maps/depot/depot.yaml",
            "ros-maps/depot/depot.pgm",
            0.65,
            0.25,
            604,
            307,
            [0.0, 0.0, 0.0],
        ),
        (
            "paper/paper.yaml",
            "paper/paper.pgm",
            0.65,
            0.196,
            32,
            24,
            [-0.5, -0.5, 0.0],
        ),
    ] {
        let v = check(&data(yaml));
        let (pw, ph, pixels) = read_pgm(&data(pgm));
        assert_eq!(
            (v["width"].as_u64().unwrap(), v["height"].as_u64().unwrap()),
            (pw as u64, ph as u64)
        );
        assert_eq!((pw, ph), (w, h), "{yaml}");
        assert_eq!(counts(&v), trinary_counts(&pixels, occ, free), "{yaml}");
        assert_eq!(
            v["resolution"].as_f64().unwrap(),
            if yaml.starts_with("paper") { 1.0 } else { 0.05 }
        );
        let o: Vec<f64> = v["origin"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(o, origin, "{yaml}");
    }
}

#[test]
fn ros_scale_map_matches_nav2_rule_on_raw_pixels() {
    // depot_speed: mode scale, occupied_thresh 1.0, free_thresh 0.0, so every pixel is scaled:
    // value = rint(occ * 100); "occupied" counts 100s and "free" counts 0s.
    let v = check(&data("ros-maps/depot_speed/depot_speed.yaml"));
    let (_, _, pixels) = read_pgm(&data("ros-maps/depot_speed/depot_speed.pgm"));
    let mut expected = (0, 0, 0);
    for &p in &pixels {
        let occ = 1.0 - p as f64 / 255.0;
        match (occ * 100.0).round_ties_even() as i64 {
            100 => expected.0 += 1,
            0 => expected.1 += 1,
            _ => {}
        }
    }
    assert_eq!(counts(&v), expected);
    assert!(expected.0 > 0 && expected.1 > 0);
}

#[test]
fn nav2_testmap_is_the_same_in_png_pgm_and_bmp() {
    let dir = tempdir("testmap");
    let src = data("ros-maps/nav2_map_server_testmap");
    let png = check(&src.join("testmap.yaml"));
    let (_, _, pixels) = read_pgm(&src.join("testmap.pgm"));
    assert_eq!(counts(&png), trinary_counts(&pixels, 0.65, 0.196));
    assert_eq!(counts(&png), (29, 71, 0));
    let o: Vec<f64> = png["origin"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(o, [2.0, 3.0, 1.0]);
    for ext in ["pgm", "bmp"] {
        std::fs::copy(
            src.join(format!("testmap.{ext}")),
            dir.join(format!("testmap.{ext}")),
        )
        .unwrap();
        let yaml = std::fs::read_to_string(src.join("testmap.yaml"))
            .unwrap()
            .replace("testmap.png", &format!("testmap.{ext}"));
        let path = dir.join(format!("testmap-{ext}.yaml"));
        std::fs::write(&path, yaml).unwrap();
        assert_eq!(check(&path), png, "{ext}");
    }
}

#[test]
fn movingai_maps_match_their_characters() {
    for map in [
        "dao/den201d.map",
        "dao/den312d.map",
        "dao/arena2.map",
        "dao/den602d.map",
        "street/Boston_0_256.map",
        "street/Berlin_0_512.map",
        "maze/maze512-4-6.map",
        "random/random512-10-0.map",
        "room/8room_000.map",
        "bg512/AR0011SR.map",
    ] {
        let path = data(&format!("movingai/{map}"));
        let v = check(&path);
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().map(|l| l.trim_end_matches('\r')).collect();
        let h: u64 = lines[1].strip_prefix("height ").unwrap().parse().unwrap();
        let w: u64 = lines[2].strip_prefix("width ").unwrap().parse().unwrap();
        let rows = &lines[4..4 + h as usize];
        let free = rows
            .iter()
            .flat_map(|r| r.chars())
            .filter(|c| ".GS".contains(*c))
            .count() as u64;
        let blocked = rows
            .iter()
            .flat_map(|r| r.chars())
            .filter(|c| "@OTW".contains(*c))
            .count() as u64;
        assert_eq!(
            (v["width"].as_u64().unwrap(), v["height"].as_u64().unwrap()),
            (w, h),
            "{map}"
        );
        assert_eq!(counts(&v), (blocked, free, 0), "{map}");
        assert_eq!(v["resolution"], 1.0);
        assert_eq!(v["origin"], serde_json::json!([0.0, 0.0, 0.0]));
    }
}

#[test]
fn builtin_paper_map_needs_no_file() {
    let (code, out, err) = run("map-server", &["--map", "paper", "--check", "--json"], T);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v, check(&data("paper/paper.yaml")));
}

/// A fresh directory under the target dir for one test's files.
fn tempdir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("zeronav-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `--check` on a bad map and returns the one error line.
fn bad(path: &Path) -> String {
    let (code, out, err) = run(
        "map-server",
        &["--map", path.to_str().unwrap(), "--check", "--json"],
        T,
    );
    assert_eq!(
        code,
        1,
        "expected exit 1 for {}, got {code}; stdout {out:?} stderr {err:?}",
        path.display()
    );
    assert!(out.is_empty(), "nothing on stdout for a bad map: {out:?}");
    assert!(!err.contains("panicked"), "{err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "one clear line, got {err:?}");
    assert!(lines[0].starts_with("map-server: error: "), "{err}");
    lines[0].to_string()
}

const GOOD_YAML: &str = "image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

#[test]
fn bad_maps_give_one_line_naming_file_and_problem() {
    let dir = tempdir("bad-maps");
    let pgm = std::fs::read(data("paper/paper.pgm")).unwrap();
    std::fs::write(dir.join("m.pgm"), &pgm).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    // the good one loads
    assert_eq!(check(&write("good.yaml", GOOD_YAML))["width"], 32);

    let e = bad(&dir.join("missing.yaml"));
    assert!(
        e.contains("missing.yaml") && e.contains("No such file"),
        "{e}"
    );

    let e = bad(&write(
        "nores.yaml",
        &GOOD_YAML.replace("resolution: 0.05\n", ""),
    ));
    assert!(
        e.contains("nores.yaml") && e.contains("missing field `resolution`"),
        "{e}"
    );

    let e = bad(&write(
        "wrongtype.yaml",
        &GOOD_YAML.replace("negate: 0", "negate: maybe"),
    ));
    assert!(e.contains("wrongtype.yaml") && e.contains("negate"), "{e}");

    let e = bad(&write("negres.yaml", &GOOD_YAML.replace("0.05", "-0.05")));
    assert!(
        e.contains("negres.yaml") && e.contains("resolution") && e.contains("-0.05"),
        "{e}"
    );

    let e = bad(&write(
        "order.yaml",
        &GOOD_YAML.replace("free_thresh: 0.196", "free_thresh: 0.9"),
    ));
    assert!(
        e.contains("order.yaml") && e.contains("free_thresh") && e.contains("occupied_thresh"),
        "{e}"
    );

    std::fs::write(dir.join("trunc.pgm"), &pgm[..pgm.len() / 2]).unwrap();
    let e = bad(&write(
        "trunc.yaml",
        &GOOD_YAML.replace("m.pgm", "trunc.pgm"),
    ));
    assert!(
        e.contains("trunc.pgm") && e.contains("cannot decode image"),
        "{e}"
    );

    std::fs::write(dir.join("junk.pgm"), b"P5\n32 x\n255\n\x00\x01").unwrap();
    let e = bad(&write("junk.yaml", &GOOD_YAML.replace("m.pgm", "junk.pgm")));
    assert!(
        e.contains("junk.pgm") && e.contains("cannot decode image"),
        "{e}"
    );

    let e = bad(&write(
        "noimage.yaml",
        &GOOD_YAML.replace("m.pgm", "gone.pgm"),
    ));
    assert!(e.contains("gone.pgm") && e.contains("cannot read"), "{e}");

    let e = bad(&write(
        "ragged.map",
        "type octile\nheight 3\nwidth 4\nmap\n....\n...\n....\n",
    ));
    assert!(
        e.contains("ragged.map:6") && e.contains("row 1 has 3 characters, expected width 4"),
        "{e}"
    );

    let e = bad(&write(
        "terrain.map",
        "type octile\nheight 1\nwidth 2\nmap\n.x\n",
    ));
    assert!(
        e.contains("terrain.map:5") && e.contains("unknown terrain"),
        "{e}"
    );

    let _ = std::fs::remove_dir_all(&dir);
}
