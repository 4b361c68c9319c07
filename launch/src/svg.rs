//! The picture of a run, as the paper's figures: the map, the global path before and after
//! optimisation, the driven trajectory coloured by speed, moving obstacles' tracks, start,
//! goal, a scale bar and a legend. Plain SVG text, no dependency.

use shared_types::grid::OccupancyGrid;
use std::fmt::Write;

/// How far apart along the trajectory the picture draws the robot's footprint \[m\].
pub const FOOTPRINT_EVERY_M: f64 = 1.0;

/// What to draw.
#[derive(Debug, Default)]
pub struct Picture<'a> {
    /// Title line.
    pub title: String,
    /// The search's path (before optimisation).
    pub raw_path: &'a [(f64, f64)],
    /// The path followed (after optimisation).
    pub path: &'a [(f64, f64)],
    /// Driven trajectory: (x, y, speed).
    pub trajectory: &'a [(f64, f64, f64)],
    /// Where the stack believed the robot was (a localized odometry), beside the truth.
    pub estimated: &'a [(f64, f64)],
    /// The base's odometry alone, where it drifted from the truth.
    pub odometry_alone: &'a [(f64, f64)],
    /// Tracks of moving obstacles.
    pub obstacle_tracks: &'a [Vec<(f64, f64)>],
    /// The robot's footprint, as outlines in the map frame, along the way.
    pub footprints: &'a [Vec<(f64, f64)>],
    /// The scenario's obstacles (the static ones are drawn where they stand).
    pub scenario_obstacles: &'a [sim_base::world::ObstacleSpec],
    /// Start and goal.
    pub start: (f64, f64),
    /// Goal.
    pub goal: (f64, f64),
    /// Largest speed, for the colour scale [m/s].
    pub max_speed: f64,
}

/// Blue (slow) through green to red (fast).
fn speed_colour(v: f64, max: f64) -> String {
    let f = if max > 0.0 {
        (v / max).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let hue = 240.0 * (1.0 - f);
    format!("hsl({hue:.0},90%,45%)")
}

/// The legend's lines for what `pic` shows: (line style, label).
fn legend(pic: &Picture) -> Vec<(&'static str, &'static str)> {
    let entries = [
        (
            pic.raw_path.len() >= 2,
            r##"stroke="#888" stroke-width="3" stroke-dasharray="6 4""##,
            "global path (search)",
        ),
        (
            pic.path.len() >= 2,
            r##"stroke="#1f5fd6" stroke-width="3""##,
            "global path (optimised)",
        ),
        (
            pic.estimated.len() >= 2,
            r##"stroke="#111" stroke-width="1.5""##,
            "where the stack believed it was",
        ),
        (
            pic.odometry_alone.len() >= 2,
            r##"stroke="#7a4fb5" stroke-width="2" stroke-dasharray="2 3""##,
            "the odometry alone",
        ),
        (
            !pic.footprints.is_empty(),
            r##"stroke="#444" stroke-width="1.2""##,
            "the robot's footprint, every metre",
        ),
        (
            !pic.obstacle_tracks.is_empty(),
            r##"stroke="#e07b00" stroke-width="3" stroke-dasharray="5 4""##,
            "moving obstacle",
        ),
        (
            pic.scenario_obstacles.iter().any(|o| !o.moves()),
            r##"stroke="#e07b00" stroke-opacity="0.45" stroke-width="8""##,
            "obstacle not on the map",
        ),
    ];
    entries
        .into_iter()
        .filter(|e| e.0)
        .map(|e| (e.1, e.2))
        .collect()
}

/// Renders the picture of `grid` (axis-aligned maps; a rotated origin is drawn unrotated).
pub fn render(grid: &OccupancyGrid, pic: &Picture) -> String {
    let info = &grid.info;
    let (w_m, h_m) = (
        info.width as f64 * info.resolution,
        info.height as f64 * info.resolution,
    );
    let scale = 900.0 / w_m.max(h_m); // px per metre
    let legend = legend(pic);
    // four lines fit beside the speed scale; more lengthen the legend
    let (margin, legend_h) = (20.0, 110.0 + 18.0 * legend.len().saturating_sub(4) as f64);
    let (width, height) = (
        w_m * scale + 2.0 * margin,
        h_m * scale + 2.0 * margin + legend_h,
    );
    let px = |x: f64| margin + (x - info.origin.x) * scale;
    let py = |y: f64| margin + (h_m - (y - info.origin.y)) * scale;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" shape-rendering="geometricPrecision" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.1} {height:.1}" font-family="sans-serif" font-size="13">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r##"<rect x="{margin}" y="{margin}" width="{:.1}" height="{:.1}" fill="#fafafa" stroke="#999"/>"##,
        w_m * scale,
        h_m * scale
    );
    // cells: runs of equal value per row, so big maps stay small files
    let cell = info.resolution * scale;
    for row in 0..info.height {
        let mut col = 0;
        while col < info.width {
            let v = grid.get(col, row);
            let fill = match v {
                -1 => Some("#c8c8c8"),
                v if v >= 65 => Some("#222"),
                _ => None,
            };
            let mut end = col + 1;
            while end < info.width && grid.get(end, row) == v {
                end += 1;
            }
            if let Some(fill) = fill {
                let x = margin + col as f64 * cell;
                let y = margin + (info.height - 1 - row) as f64 * cell;
                let _ = writeln!(
                    s,
                    r#"<rect x="{x:.2}" y="{y:.2}" width="{:.2}" height="{:.2}" fill="{fill}" shape-rendering="crispEdges"/>"#,
                    // a hair of overlap so neighbouring rows show no seam
                    (end - col) as f64 * cell + 0.3,
                    cell + 0.3
                );
            }
            col = end;
        }
    }
    let polyline = |s: &mut String, pts: &[(f64, f64)], style: &str| {
        if pts.len() < 2 {
            return;
        }
        let d: Vec<String> = pts
            .iter()
            .map(|&(x, y)| format!("{:.2},{:.2}", px(x), py(y)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" {style}/>"#,
            d.join(" ")
        );
    };
    polyline(
        &mut s,
        pic.raw_path,
        r##"stroke="#888" stroke-width="2" stroke-dasharray="6 4""##,
    );
    polyline(&mut s, pic.path, r##"stroke="#1f5fd6" stroke-width="2.5""##);
    for &(x, y) in pic.path {
        let _ = writeln!(
            s,
            r##"<circle cx="{:.2}" cy="{:.2}" r="3.5" fill="#1f5fd6"/>"##,
            px(x),
            py(y)
        );
    }
    for seg in pic.trajectory.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        let _ = writeln!(
            s,
            r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="{}" stroke-width="3" stroke-linecap="round"/>"#,
            px(a.0),
            py(a.1),
            px(b.0),
            py(b.1),
            speed_colour(b.2, pic.max_speed)
        );
    }
    for outline in pic.footprints {
        let d: Vec<String> = outline
            .iter()
            .map(|&(x, y)| format!("{:.2},{:.2}", px(x), py(y)))
            .collect();
        let _ = writeln!(
            s,
            r##"<polygon points="{}" fill="none" stroke="#444" stroke-width="1.2"/>"##,
            d.join(" ")
        );
    }
    polyline(
        &mut s,
        pic.odometry_alone,
        r##"stroke="#7a4fb5" stroke-width="1.5" stroke-dasharray="2 3""##,
    );
    polyline(
        &mut s,
        pic.estimated,
        r##"stroke="#111" stroke-width="1.2""##,
    );
    // the scenario's static obstacles (not on the map: the planners see them only by laser)
    for o in pic.scenario_obstacles.iter().filter(|o| !o.moves()) {
        let style = r##"fill="#e07b00" fill-opacity="0.35" stroke="#e07b00" stroke-width="2""##;
        let _ = match o.shape {
            sim_base::world::ShapeKind::Circle => writeln!(
                s,
                r#"<circle cx="{:.2}" cy="{:.2}" r="{:.2}" {style}/>"#,
                px(o.start[0]),
                py(o.start[1]),
                o.radius * scale
            ),
            sim_base::world::ShapeKind::Box => writeln!(
                s,
                r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" {style}/>"#,
                px(o.start[0] - o.size[0] / 2.0),
                py(o.start[1] + o.size[1] / 2.0),
                o.size[0] * scale,
                o.size[1] * scale
            ),
        };
    }
    // obstacle tracks over the robot's: an obstacle driving down the path shares its ground
    for track in pic.obstacle_tracks {
        polyline(
            &mut s,
            track,
            r##"stroke="#e07b00" stroke-width="3.5" stroke-dasharray="5 4""##,
        );
        if let Some(&(x, y)) = track.last() {
            let _ = writeln!(
                s,
                r##"<circle cx="{:.2}" cy="{:.2}" r="6" fill="#e07b00"/>"##,
                px(x),
                py(y)
            );
        }
    }
    let _ = writeln!(
        s,
        r##"<circle cx="{:.2}" cy="{:.2}" r="7" fill="#1a9e3a" stroke="white" stroke-width="2"/>"##,
        px(pic.start.0),
        py(pic.start.1)
    );
    let (gx, gy) = (px(pic.goal.0), py(pic.goal.1));
    let _ = writeln!(
        s,
        r##"<path d="M{:.1},{:.1} l12,12 m0,-12 l-12,12" stroke="#d11" stroke-width="3"/>"##,
        gx - 6.0,
        gy - 6.0
    );
    // scale bar: a round number of metres near a fifth of the width
    let target = w_m / 5.0;
    let bar = [0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0]
        .into_iter()
        .rfind(|&b| b <= target)
        .unwrap_or(target);
    let by = height - legend_h + 25.0;
    let _ = writeln!(
        s,
        r##"<rect x="{margin}" y="{by:.1}" width="{:.1}" height="6" fill="#222"/><text x="{margin}" y="{:.1}">{bar} m</text>"##,
        bar * scale,
        by + 22.0
    );
    // legend: what the picture shows, nothing else
    let lx = margin + bar * scale + 40.0;
    for (i, (style, label)) in legend.iter().enumerate() {
        let y = by + i as f64 * 18.0;
        let _ = writeln!(
            s,
            r#"<line x1="{lx:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" {style}/><text x="{:.1}" y="{:.1}">{label}</text>"#,
            lx + 30.0,
            lx + 38.0,
            y + 4.0
        );
    }
    let cx = lx + 230.0;
    for i in 0..=10 {
        let v = pic.max_speed * i as f64 / 10.0;
        let _ = writeln!(
            s,
            r#"<rect x="{:.1}" y="{by:.1}" width="12" height="10" fill="{}"/>"#,
            cx + i as f64 * 12.0,
            speed_colour(v, pic.max_speed)
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{cx:.1}" y="{:.1}">driven, by speed: 0 .. {:.2} m/s</text>"#,
        by + 26.0,
        pic.max_speed
    );
    let _ = writeln!(
        s,
        r#"<text x="{cx:.1}" y="{:.1}">start ● green, goal ✕ red</text>"#,
        by + 44.0
    );
    let _ = writeln!(
        s,
        r#"<text x="{margin}" y="{:.1}" font-size="14">{}</text>"#,
        height - 8.0,
        xml_escape(&pic.title)
    );
    s.push_str("</svg>\n");
    s
}

fn xml_escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_a_well_formed_document() {
        let grid = map_server::load("paper").unwrap();
        let path = [(3.0, 3.0), (28.0, 20.0)];
        let traj = [(3.0, 3.0, 0.0), (4.0, 3.5, 0.5), (5.0, 4.0, 1.0)];
        let pic = Picture {
            title: "t <1>".into(),
            raw_path: &path,
            path: &path,
            trajectory: &traj,
            scenario_obstacles: &[sim_base::world::ObstacleSpec::circle(0.3, [7.0, 4.0], None)],
            start: (3.0, 3.0),
            goal: (28.0, 20.0),
            max_speed: 1.0,
            ..Picture::default()
        };
        let svg = render(&grid, &pic);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(
            svg.contains("fill-opacity=\"0.35\""),
            "the static obstacle is not drawn"
        );
        assert!(svg.contains("t &lt;1&gt;"));
        assert!(svg.matches("<line").count() >= 2);
    }

    #[test]
    fn the_footprint_is_drawn_where_the_robot_was() {
        let grid = map_server::load("paper").unwrap();
        let rectangle = shared_types::footprint::Footprint::polygon(
            "f",
            &[
                [0.21, 0.165],
                [-0.21, 0.165],
                [-0.21, -0.165],
                [0.21, -0.165],
            ],
        )
        .unwrap();
        let outlines = vec![
            rectangle.outline(shared_types::messages::Pose2D::new(3.0, 3.0, 0.0)),
            rectangle.outline(shared_types::messages::Pose2D::new(5.0, 4.0, 0.5)),
        ];
        let pic = Picture {
            footprints: &outlines,
            start: (3.0, 3.0),
            goal: (28.0, 20.0),
            max_speed: 1.0,
            ..Picture::default()
        };
        let svg = render(&grid, &pic);
        assert_eq!(svg.matches("<polygon").count(), 2);
        assert!(svg.contains("the robot's footprint, every metre"));
        let without = render(
            &grid,
            &Picture {
                footprints: &[],
                ..pic
            },
        );
        assert!(!without.contains("<polygon") && !without.contains("footprint"));
    }

    #[test]
    fn the_legend_lists_only_what_the_picture_shows() {
        let grid = map_server::load("paper").unwrap();
        let path = [(3.0, 3.0), (28.0, 20.0)];
        let plain = Picture {
            path: &path,
            start: (3.0, 3.0),
            goal: (28.0, 20.0),
            max_speed: 1.0,
            ..Picture::default()
        };
        let svg = render(&grid, &plain);
        assert!(svg.contains(">global path (optimised)<"));
        for absent in [
            "global path (search)",
            "moving obstacle",
            "obstacle not on the map",
        ] {
            assert!(!svg.contains(absent), "{absent} in a picture without it");
        }
        let tracks = vec![vec![(10.0, 10.0), (9.0, 9.0)]];
        let parked = [sim_base::world::ObstacleSpec::circle(0.3, [7.0, 4.0], None)];
        let busy = Picture {
            raw_path: &path,
            obstacle_tracks: &tracks,
            scenario_obstacles: &parked,
            ..plain
        };
        let svg = render(&grid, &busy);
        for present in [
            "global path (search)",
            "moving obstacle",
            "obstacle not on the map",
        ] {
            assert!(svg.contains(present), "{present} missing");
        }
        assert!(!svg.contains("where the stack believed it was"));
        // a localized run: the estimate and the odometry alone beside the truth, the legend
        // lengthened to hold six lines
        let believed = [(3.0, 3.0), (4.0, 3.4), (5.0, 4.1)];
        let odometry = [(3.0, 3.0), (4.1, 3.6), (5.3, 4.6)];
        let localized = Picture {
            estimated: &believed,
            odometry_alone: &odometry,
            ..busy
        };
        let tall = render(&grid, &localized);
        for present in ["where the stack believed it was", "the odometry alone"] {
            assert!(tall.contains(present), "{present} missing");
        }
        assert!(tall.contains(r##"stroke="#7a4fb5" stroke-width="1.5""##));
        let height = |svg: &str| -> f64 {
            let h = svg.split("height=\"").nth(1).unwrap();
            h[..h.find('"').unwrap()].parse().unwrap()
        };
        assert_eq!(height(&tall), height(&svg) + 2.0 * 18.0);
    }
}
