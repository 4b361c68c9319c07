//! MovingAI grid benchmarks (Sturtevant 2012): `.map` files and their `.scen` problem sets.
//!
//! A `.map` is `type octile`, `height H`, `width W`, `map`, then H rows of W characters:
//! `.`, `G`, `S` passable; `@`, `O`, `T`, `W` blocked. File row r becomes grid row r with
//! 1 m cells and origin (0, 0), so cell (c, r) is centred at (c + 0.5, r + 0.5) m and the
//! benchmark's (x, y) = (column, row) coordinates carry over unchanged. CRLF is accepted.

use crate::error::MapError;
use crate::grid::{GridInfo, OccupancyGrid, FREE, OCCUPIED};
use shared_types::messages::Pose2D;
use shared_types::validate::limits::MAX_GRID_CELLS;
use std::path::Path;

fn format_err(path: &Path, line: usize, message: impl Into<String>) -> MapError {
    MapError::Format {
        path: path.to_path_buf(),
        line,
        message: message.into(),
    }
}

/// Parses a `.map` file's text; `path` names it in errors.
pub fn parse_map(text: &str, path: &Path) -> Result<OccupancyGrid, MapError> {
    let mut lines = text
        .lines()
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .enumerate();
    let mut height = None;
    let mut width = None;
    // Header: `type ...`, `height H`, `width W` in any order, ended by `map`.
    loop {
        let Some((n, line)) = lines.next() else {
            return Err(format_err(path, text.lines().count(), "missing `map` line"));
        };
        let mut words = line.split_whitespace();
        match (words.next(), words.next(), words.next()) {
            (Some("type"), Some(_), None) => {}
            (Some("height"), Some(v), None) => height = Some(parse_dim(v, "height", path, n + 1)?),
            (Some("width"), Some(v), None) => width = Some(parse_dim(v, "width", path, n + 1)?),
            (Some("map"), None, None) => break,
            _ => {
                return Err(format_err(
                    path,
                    n + 1,
                    format!("expected `type`, `height H`, `width W` or `map`, got {line:?}"),
                ))
            }
        }
    }
    let (Some(height), Some(width)) = (height, width) else {
        return Err(format_err(
            path,
            1,
            "header must give both height and width",
        ));
    };
    if width.saturating_mul(height) > MAX_GRID_CELLS {
        return Err(MapError::Size {
            path: path.to_path_buf(),
            width,
            height,
            max: MAX_GRID_CELLS,
        });
    }
    let mut cells = Vec::with_capacity(width * height);
    for row in 0..height {
        let Some((n, line)) = lines.next() else {
            return Err(format_err(
                path,
                text.lines().count() + 1,
                format!("expected {height} map rows, found {row}"),
            ));
        };
        if line.len() != width {
            return Err(format_err(
                path,
                n + 1,
                format!(
                    "row {row} has {} characters, expected width {width}",
                    line.len()
                ),
            ));
        }
        for (col, ch) in line.bytes().enumerate() {
            cells.push(match ch {
                b'.' | b'G' | b'S' => FREE,
                b'@' | b'O' | b'T' | b'W' => OCCUPIED,
                other => {
                    return Err(format_err(
                        path,
                        n + 1,
                        format!(
                        "unknown terrain {:?} at column {col} (passable: . G S; blocked: @ O T W)",
                        other as char
                    ),
                    ))
                }
            });
        }
    }
    if let Some((n, extra)) = lines.find(|(_, l)| !l.trim().is_empty()) {
        return Err(format_err(
            path,
            n + 1,
            format!("more rows than height {height}: {extra:?}"),
        ));
    }
    Ok(OccupancyGrid {
        info: GridInfo {
            width,
            height,
            resolution: 1.0,
            origin: Pose2D::default(),
        },
        cells,
    })
}

fn parse_dim(v: &str, what: &str, path: &Path, line: usize) -> Result<usize, MapError> {
    match v.parse::<usize>() {
        Ok(d) if d > 0 => Ok(d),
        _ => Err(format_err(
            path,
            line,
            format!("{what} must be a positive whole number, got {v:?}"),
        )),
    }
}

/// The text of the file at `path` (an error names the file when it cannot be read or is not
/// UTF-8).
fn read_text(path: &Path) -> Result<String, MapError> {
    let bytes = std::fs::read(path).map_err(|error| MapError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    String::from_utf8(bytes).map_err(|e| format_err(path, 1, format!("not text (UTF-8): {e}")))
}

/// Loads a `.map` file.
pub fn load_map(path: &Path) -> Result<OccupancyGrid, MapError> {
    parse_map(&read_text(path)?, path)
}

/// One problem of a `.scen` file. Coordinates are the benchmark's: x = column, y = row.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenProblem {
    /// Difficulty bucket (by optimal length).
    pub bucket: u32,
    /// The map's width as the scenario states it.
    pub map_width: usize,
    /// The map's height as the scenario states it.
    pub map_height: usize,
    /// Start column.
    pub start_x: usize,
    /// Start row.
    pub start_y: usize,
    /// Goal column.
    pub goal_x: usize,
    /// Goal row.
    pub goal_y: usize,
    /// The optimal 8-connected length (sqrt 2 diagonals, no corner cutting) \[cells\].
    pub optimal_length: f64,
}

/// Parses a `.scen` file: `version 1` (tab-separated) or the old `version 1.0`
/// (space-separated), CRLF or LF.
pub fn parse_scen(text: &str, path: &Path) -> Result<Vec<ScenProblem>, MapError> {
    let mut lines = text
        .lines()
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .enumerate();
    match lines.next() {
        Some((_, l)) if matches!(l.trim(), "version 1" | "version 1.0") => {}
        other => {
            return Err(format_err(
                path,
                1,
                format!(
                    "expected `version 1` or `version 1.0`, got {:?}",
                    other.map(|(_, l)| l).unwrap_or("")
                ),
            ))
        }
    }
    let mut problems = Vec::new();
    for (n, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.len() != 9 {
            return Err(format_err(
                path,
                n + 1,
                format!(
                    "expected 9 fields (bucket map width height sx sy gx gy length), got {}",
                    fields.len()
                ),
            ));
        }
        let int = |i: usize, what: &str| -> Result<usize, MapError> {
            fields[i].parse::<usize>().map_err(|_| {
                format_err(
                    path,
                    n + 1,
                    format!("{what} must be a whole number, got {:?}", fields[i]),
                )
            })
        };
        let optimal_length = fields[8]
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| {
                format_err(
                    path,
                    n + 1,
                    format!("optimal length must be a number >= 0, got {:?}", fields[8]),
                )
            })?;
        problems.push(ScenProblem {
            bucket: int(0, "bucket")? as u32,
            map_width: int(2, "map width")?,
            map_height: int(3, "map height")?,
            start_x: int(4, "start x")?,
            start_y: int(5, "start y")?,
            goal_x: int(6, "goal x")?,
            goal_y: int(7, "goal y")?,
            optimal_length,
        });
    }
    Ok(problems)
}

/// Loads a `.scen` file.
pub fn load_scen(path: &Path) -> Result<Vec<ScenProblem>, MapError> {
    parse_scen(&read_text(path)?, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_tiny_map_row_r_is_grid_row_r() {
        let text = "type octile\r\nheight 2\r\nwidth 3\r\nmap\r\n.@G\r\nTS.\r\n";
        let g = parse_map(text, Path::new("t.map")).unwrap();
        assert_eq!((g.info.width, g.info.height), (3, 2));
        assert_eq!(g.cells, vec![0, 100, 0, 100, 0, 0]);
        assert_eq!(g.info.cell_center(1, 0), (1.5, 0.5));
    }

    #[test]
    fn ragged_rows_name_the_line() {
        let text = "type octile\nheight 2\nwidth 3\nmap\n...\n..\n";
        let e = parse_map(text, Path::new("r.map")).unwrap_err().to_string();
        assert_eq!(e, "r.map:6: row 1 has 2 characters, expected width 3");
        let short = "type octile\nheight 3\nwidth 1\nmap\n.\n";
        assert!(parse_map(short, Path::new("s.map"))
            .unwrap_err()
            .to_string()
            .contains("expected 3 map rows"));
        let bad = "type octile\nheight 1\nwidth 1\nmap\nx\n";
        assert!(parse_map(bad, Path::new("b.map"))
            .unwrap_err()
            .to_string()
            .contains("unknown terrain"));
    }

    #[test]
    fn scen_both_versions() {
        let v1 = "version 1\n0\tm.map\t3\t2\t0\t0\t2\t1\t2.41421356\n";
        let p = parse_scen(v1, Path::new("a.scen")).unwrap();
        assert_eq!(p.len(), 1);
        assert_eq!((p[0].goal_x, p[0].goal_y), (2, 1));
        let old = "version 1.0\r\n5 maps/m.map 3 2 0 0 2 1 2.41\r\n";
        let p = parse_scen(old, Path::new("b.scen")).unwrap();
        assert_eq!(p[0].bucket, 5);
        assert!((p[0].optimal_length - 2.41).abs() < 1e-12);
        assert!(parse_scen("version 2\n", Path::new("c.scen")).is_err());
        assert!(parse_scen("version 1\n0 m 1 1 0 0 x 0 1\n", Path::new("c.scen")).is_err());
    }
}
