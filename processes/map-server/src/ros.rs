//! ROS map_server maps: a YAML file naming an image (PGM, PNG, BMP), read exactly as Nav2's
//! `nav2_map_server/src/map_io.cpp` reads it.
//!
//! The YAML's fields: `image` (relative to the YAML's folder), `resolution` [m/cell],
//! `origin` [x, y, yaw] (the lower-left pixel's pose), `negate` (0/1 or bool),
//! `occupied_thresh`, `free_thresh`, and the optional `mode` (`trinary` by default, `scale`,
//! `raw`). Other keys are ignored, as Nav2 ignores them.
//!
//! Per pixel (Nav2's rule): `shade` is the mean of the colour channels on a 0..1 scale (in
//! trinary mode an alpha channel, when the image has one, is averaged in as a fourth channel);
//! `occ = negate ? shade : 1 - shade`. Trinary: `occ > occupied_thresh` is 100,
//! `occ < free_thresh` is 0, anything else -1. Scale: a pixel that is not fully opaque is -1,
//! then the same thresholds, and in between `rint((occ - free) / (occupied - free) * 100)`.
//! Raw: `round(shade * 255)` when it is within 0..=100, else -1. Image row 0 is the top, so it
//! becomes the last grid row (grid row 0 is at the origin).

use crate::error::MapError;
use crate::grid::{GridInfo, OccupancyGrid, FREE, OCCUPIED, UNKNOWN};
use image::DynamicImage;
use shared_types::messages::Pose2D;
use shared_types::validate::limits::MAX_GRID_CELLS;
use std::path::{Path, PathBuf};

/// How pixel shades become occupancy values (the YAML's `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapMode {
    /// Occupied, free or unknown only.
    Trinary,
    /// Values between the thresholds scale linearly to 0..100; transparency is unknown.
    Scale,
    /// The pixel value is the occupancy (0..=100), anything else unknown.
    Raw,
}

/// The parameters of a map YAML, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct MapYaml {
    /// The image file, resolved against the YAML's folder.
    pub image: PathBuf,
    /// Cell edge [m/cell], > 0.
    pub resolution: f64,
    /// Pose of the lower-left pixel's corner.
    pub origin: Pose2D,
    /// Dark pixels free, light pixels occupied.
    pub negate: bool,
    /// `occ` above this is occupied, in [0, 1].
    pub occupied_thresh: f64,
    /// `occ` below this is free, in [0, 1], below `occupied_thresh`.
    pub free_thresh: f64,
    /// Interpretation of shades.
    pub mode: MapMode,
}

fn field_err(path: &Path, field: &'static str, message: String) -> MapError {
    MapError::Field {
        path: path.to_path_buf(),
        field,
        message,
    }
}

/// A decoder's message cut to one readable line (serde quotes whole values).
fn short(message: &str) -> String {
    const MAX: usize = 200;
    let line = message.lines().next().unwrap_or("");
    match line.char_indices().nth(MAX) {
        Some((end, _)) => format!("{}...", &line[..end]),
        None => line.to_string(),
    }
}

/// Parses and validates a map YAML's text; `path` names it in errors and anchors `image`.
pub fn parse_yaml(text: &str, path: &Path) -> Result<MapYaml, MapError> {
    let value: serde_yaml_ng::Value =
        serde_yaml_ng::from_str(text).map_err(|e| MapError::Yaml {
            path: path.to_path_buf(),
            message: short(&e.to_string()),
        })?;
    let Some(map) = value.as_mapping() else {
        return Err(MapError::Yaml {
            path: path.to_path_buf(),
            message: "expected a map YAML (image, resolution, origin, negate, occupied_thresh, free_thresh, mode)".into(),
        });
    };
    let get = |field: &'static str| -> Result<&serde_yaml_ng::Value, MapError> {
        map.get(field).ok_or_else(|| MapError::Yaml {
            path: path.to_path_buf(),
            message: format!("missing field `{field}`"),
        })
    };
    let shown =
        |v: &serde_yaml_ng::Value| short(serde_yaml_ng::to_string(v).unwrap_or_default().trim());
    let number = |field: &'static str| -> Result<f64, MapError> {
        let v = get(field)?;
        v.as_f64()
            .ok_or_else(|| field_err(path, field, format!("must be a number, got {}", shown(v))))
    };
    let image = match get("image")? {
        serde_yaml_ng::Value::String(s) => s.clone(),
        other => {
            return Err(field_err(
                path,
                "image",
                format!("must be a file name, got {}", shown(other)),
            ))
        }
    };
    let resolution = number("resolution")?;
    let origin: Vec<f64> = match get("origin")?.as_sequence() {
        Some(seq) => seq.iter().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect(),
        None => Vec::new(),
    };
    let negate_value = get("negate")?;
    let occupied_thresh = number("occupied_thresh")?;
    let free_thresh = number("free_thresh")?;
    let mode = match map.get("mode") {
        None => None,
        Some(serde_yaml_ng::Value::String(s)) => Some(s.as_str()),
        Some(other) => {
            return Err(field_err(
                path,
                "mode",
                format!("must be trinary, scale or raw, got {}", shown(other)),
            ))
        }
    };
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(field_err(
            path,
            "resolution",
            format!("must be a positive number of metres per cell, got {resolution}"),
        ));
    }
    if origin.len() != 3 || origin.iter().any(|v| !v.is_finite()) {
        return Err(field_err(
            path,
            "origin",
            format!(
                "must be three finite numbers [x, y, yaw], got {}",
                shown(get("origin")?)
            ),
        ));
    }
    // Nav2 reads negate as an int, falling back to a bool.
    let negate = match (negate_value.as_i64(), negate_value.as_bool()) {
        (Some(0), _) | (_, Some(false)) => false,
        (Some(1), _) | (_, Some(true)) => true,
        _ => {
            return Err(field_err(
                path,
                "negate",
                format!("must be 0, 1, true or false, got {}", shown(negate_value)),
            ));
        }
    };
    for (field, v) in [
        ("occupied_thresh", occupied_thresh),
        ("free_thresh", free_thresh),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return Err(field_err(
                path,
                field,
                format!("must be within [0, 1], got {v}"),
            ));
        }
    }
    if free_thresh >= occupied_thresh {
        return Err(field_err(
            path,
            "free_thresh",
            format!(
                "must be below occupied_thresh, got free_thresh {} >= occupied_thresh {}",
                free_thresh, occupied_thresh
            ),
        ));
    }
    let mode = match mode {
        None | Some("trinary") => MapMode::Trinary,
        Some("scale") => MapMode::Scale,
        Some("raw") => MapMode::Raw,
        Some(other) => {
            return Err(field_err(
                path,
                "mode",
                format!("must be trinary, scale or raw, got {other:?}"),
            ));
        }
    };
    if image.is_empty() {
        return Err(field_err(
            path,
            "image",
            "must name an image file, got \"\"".into(),
        ));
    }
    let image = match Path::new(&image) {
        p if p.is_absolute() => p.to_path_buf(),
        p => path.parent().unwrap_or(Path::new("")).join(p),
    };
    Ok(MapYaml {
        image,
        resolution,
        origin: Pose2D::new(origin[0], origin[1], origin[2]),
        negate,
        occupied_thresh,
        free_thresh,
        mode,
    })
}

/// Loads a map YAML and its image from disk.
pub fn load(yaml_path: &Path) -> Result<OccupancyGrid, MapError> {
    let text = std::fs::read_to_string(yaml_path).map_err(|error| MapError::Io {
        path: yaml_path.to_path_buf(),
        error,
    })?;
    let yaml = parse_yaml(&text, yaml_path)?;
    let bytes = std::fs::read(&yaml.image).map_err(|error| MapError::Io {
        path: yaml.image.clone(),
        error,
    })?;
    grid_from_image_bytes(&yaml, &bytes)
}

/// Decodes an image (format guessed from its bytes) and applies Nav2's rule.
pub fn grid_from_image_bytes(yaml: &MapYaml, bytes: &[u8]) -> Result<OccupancyGrid, MapError> {
    let img = image::load_from_memory(bytes).map_err(|e| MapError::Image {
        path: yaml.image.clone(),
        message: e.to_string(),
    })?;
    grid_from_image(yaml, &img)
}

/// Applies Nav2's rule to a decoded image.
pub fn grid_from_image(yaml: &MapYaml, img: &DynamicImage) -> Result<OccupancyGrid, MapError> {
    let (width, height) = (img.width() as usize, img.height() as usize);
    if width == 0 || height == 0 || width.saturating_mul(height) > MAX_GRID_CELLS {
        return Err(MapError::Size {
            path: yaml.image.clone(),
            width,
            height,
            max: MAX_GRID_CELLS,
        });
    }
    let mut cells = vec![UNKNOWN; width * height];
    // Each pixel as (mean colour, alpha if the image has one), both on a 0..1 scale.
    let mut put = |i: usize, mean: f64, alpha: Option<f64>| {
        let (x, y) = (i % width, i / width);
        cells[width * (height - y - 1) + x] = occupancy(yaml, mean, alpha);
    };
    const M8: f64 = u8::MAX as f64;
    const M16: f64 = u16::MAX as f64;
    match img {
        DynamicImage::ImageLuma8(b) => {
            for (i, p) in b.pixels().enumerate() {
                put(i, p.0[0] as f64 / M8, None);
            }
        }
        DynamicImage::ImageLumaA8(b) => {
            for (i, p) in b.pixels().enumerate() {
                put(i, p.0[0] as f64 / M8, Some(p.0[1] as f64 / M8));
            }
        }
        DynamicImage::ImageRgb8(b) => {
            for (i, p) in b.pixels().enumerate() {
                let [r, g, bl] = p.0;
                put(i, (r as f64 + g as f64 + bl as f64) / 3.0 / M8, None);
            }
        }
        DynamicImage::ImageRgba8(b) => {
            for (i, p) in b.pixels().enumerate() {
                let [r, g, bl, a] = p.0;
                put(
                    i,
                    (r as f64 + g as f64 + bl as f64) / 3.0 / M8,
                    Some(a as f64 / M8),
                );
            }
        }
        DynamicImage::ImageLuma16(b) => {
            for (i, p) in b.pixels().enumerate() {
                put(i, p.0[0] as f64 / M16, None);
            }
        }
        other => {
            // 16-bit colour and float images are rare for maps; one conversion serves them all.
            let has_alpha = other.color().has_alpha();
            for (i, p) in other.to_rgba16().pixels().enumerate() {
                let [r, g, bl, a] = p.0;
                let mean = (r as f64 + g as f64 + bl as f64) / 3.0 / M16;
                put(i, mean, has_alpha.then_some(a as f64 / M16));
            }
        }
    }
    Ok(OccupancyGrid {
        info: GridInfo {
            width,
            height,
            resolution: yaml.resolution,
            origin: yaml.origin,
        },
        cells,
    })
}

/// Nav2's per-pixel rule (see the module doc).
fn occupancy(yaml: &MapYaml, mean: f64, alpha: Option<f64>) -> i8 {
    let shade = match (yaml.mode, alpha) {
        // Trinary averages alpha in with the three colour channels.
        (MapMode::Trinary, Some(a)) => (3.0 * mean + a) / 4.0,
        _ => mean,
    };
    let occ = if yaml.negate { shade } else { 1.0 - shade };
    match yaml.mode {
        MapMode::Trinary => {
            if yaml.occupied_thresh < occ {
                OCCUPIED
            } else if occ < yaml.free_thresh {
                FREE
            } else {
                UNKNOWN
            }
        }
        MapMode::Scale => {
            if alpha.is_some_and(|a| a < 1.0) {
                UNKNOWN
            } else if yaml.occupied_thresh < occ {
                OCCUPIED
            } else if occ < yaml.free_thresh {
                FREE
            } else {
                let scaled = (occ - yaml.free_thresh) / (yaml.occupied_thresh - yaml.free_thresh);
                (scaled * 100.0).round_ties_even() as i8
            }
        }
        MapMode::Raw => {
            let value = (shade * 255.0).round();
            if (0.0..=100.0).contains(&value) {
                value as i8
            } else {
                UNKNOWN
            }
        }
    }
}

/// Writes `grid` as a ROS map: `yaml_path` and a trinary PGM beside it (same stem), which
/// [`load`] reads back to the same cells (occupied black, free white, unknown grey, with
/// map_server's default thresholds).
pub fn save(grid: &OccupancyGrid, yaml_path: &Path) -> std::io::Result<()> {
    // map_server's defaults, and shades that fall clearly on each side of them
    const OCCUPIED_THRESH: f64 = 0.65;
    const FREE_THRESH: f64 = 0.25;
    const SHADE_OCCUPIED: u8 = 0;
    const SHADE_FREE: u8 = 254;
    const SHADE_UNKNOWN: u8 = 128;
    let image = yaml_path.with_extension("pgm");
    let info = &grid.info;
    let mut pgm = format!("P5\n{} {}\n255\n", info.width, info.height).into_bytes();
    // image row 0 is the top: the grid's last row
    for row in (0..info.height).rev() {
        pgm.extend(
            (0..info.width).map(|col| match grid.cells[info.index(col, row)] {
                FREE => SHADE_FREE,
                UNKNOWN => SHADE_UNKNOWN,
                _ => SHADE_OCCUPIED,
            }),
        );
    }
    std::fs::write(&image, pgm)?;
    let name = image
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let o = info.origin;
    std::fs::write(
        yaml_path,
        format!(
            "image: {name}\nresolution: {}\norigin: [{}, {}, {}]\nnegate: 0\n\
             occupied_thresh: {OCCUPIED_THRESH}\nfree_thresh: {FREE_THRESH}\n",
            info.resolution, o.x, o.y, o.yaw
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn yaml(mode: MapMode, negate: bool) -> MapYaml {
        MapYaml {
            image: PathBuf::from("x.pgm"),
            resolution: 0.05,
            origin: Pose2D::default(),
            negate,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode,
        }
    }

    #[test]
    fn trinary_rule_on_the_usual_pixel_values() {
        let y = yaml(MapMode::Trinary, false);
        assert_eq!(occupancy(&y, 254.0 / 255.0, None), FREE);
        assert_eq!(occupancy(&y, 0.0, None), OCCUPIED);
        assert_eq!(occupancy(&y, 205.0 / 255.0, None), UNKNOWN);
        let n = yaml(MapMode::Trinary, true);
        assert_eq!(occupancy(&n, 254.0 / 255.0, None), OCCUPIED);
        assert_eq!(occupancy(&n, 0.0, None), FREE);
    }

    #[test]
    fn scale_and_raw_rules() {
        let mut y = yaml(MapMode::Scale, false);
        y.occupied_thresh = 1.0;
        y.free_thresh = 0.0;
        // occ = 1 - 127/255 = 0.50196 -> 50
        assert_eq!(occupancy(&y, 127.0 / 255.0, None), 50);
        assert_eq!(occupancy(&y, 127.0 / 255.0, Some(0.5)), UNKNOWN);
        let r = yaml(MapMode::Raw, false);
        assert_eq!(occupancy(&r, 42.0 / 255.0, None), 42);
        assert_eq!(occupancy(&r, 101.0 / 255.0, None), UNKNOWN);
    }

    #[test]
    fn yaml_errors_name_the_field() {
        let p = Path::new("m.yaml");
        let base = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
        assert!(parse_yaml(base, p).is_ok());
        let missing = base.replace("resolution: 0.05\n", "");
        let e = parse_yaml(&missing, p).unwrap_err().to_string();
        assert!(e.contains("m.yaml") && e.contains("resolution"), "{e}");
        let negative = base.replace("0.05", "-0.05");
        let e = parse_yaml(&negative, p).unwrap_err().to_string();
        assert!(e.contains("resolution") && e.contains("-0.05"), "{e}");
        let swapped = base.replace("0.65", "0.1");
        let e = parse_yaml(&swapped, p).unwrap_err().to_string();
        assert!(
            e.contains("free_thresh") && e.contains("occupied_thresh"),
            "{e}"
        );
        let wrong_type = base.replace("resolution: 0.05", "resolution: fine");
        assert!(parse_yaml(&wrong_type, p)
            .unwrap_err()
            .to_string()
            .contains("resolution"));
        let origin2 = base.replace("[0, 0, 0]", "[0, 0]");
        assert!(parse_yaml(&origin2, p)
            .unwrap_err()
            .to_string()
            .contains("origin"));
        let mode = format!("{base}mode: fancy\n");
        assert!(parse_yaml(&mode, p)
            .unwrap_err()
            .to_string()
            .contains("mode"));
        let negate_bool = base.replace("negate: 0", "negate: true");
        assert!(parse_yaml(&negate_bool, p).unwrap().negate);
    }

    #[test]
    fn image_path_is_relative_to_the_yaml() {
        let base = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
        let y = parse_yaml(base, Path::new("/maps/site/m.yaml")).unwrap();
        assert_eq!(y.image, PathBuf::from("/maps/site/m.pgm"));
    }

    #[test]
    fn a_saved_map_loads_back_to_the_same_cells() {
        let info = GridInfo {
            width: 7,
            height: 5,
            resolution: 0.25,
            origin: Pose2D::new(-1.0, 2.5, 0.0),
        };
        let cells = (0..35)
            .map(|i| match i % 3 {
                0 => FREE,
                1 => OCCUPIED,
                _ => UNKNOWN,
            })
            .collect();
        let grid = OccupancyGrid { info, cells };
        let dir = std::env::temp_dir().join(format!("zeronav-save-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let yaml = dir.join("saved.yaml");
        save(&grid, &yaml).unwrap();
        let back = load(&yaml).unwrap();
        assert_eq!(back.info, grid.info);
        assert_eq!(back.cells, grid.cells);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
