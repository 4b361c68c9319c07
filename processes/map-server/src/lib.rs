//! Occupancy grids for zeronav: loading them from files, and the grid type every process uses.
//!
//! - [`grid`]: [`OccupancyGrid`] (cells + [`GridInfo`] geometry) with cell/metre conversions.
//! - [`ros`]: ROS map_server YAML + PGM/PNG/BMP, read exactly as Nav2's map_server reads it.
//! - [`movingai`]: MovingAI `.map` grids and their `.scen` benchmark problems.
//! - [`load`]: one entry point that picks the loader from the name: `paper` is the built-in
//!   reconstruction of the paper's map, `*.map` is MovingAI, anything else a ROS YAML.
//!
//! Design decision: loading is pure (bytes in, grid out) and every error names the file and
//! the field, so the binary's only job is to print it and exit 1. The binary (`map-server`)
//! publishes the grid on the `map` topic with history 1, so late joiners get it.
//!
//! ```
//! let grid = map_server::load("paper")?;
//! assert_eq!((grid.info.width, grid.info.height), (32, 24));
//! # Ok::<(), map_server::MapError>(())
//! ```
#![deny(missing_docs)]

pub mod error;
pub mod grid;
pub mod movingai;
pub mod ros;

pub use error::MapError;
pub use grid::{CellCounts, GridInfo, OccupancyGrid};

use std::path::Path;

/// Names of the built-in maps, usable wherever a map file is expected.
pub const BUILTIN_MAPS: [&str; 1] = ["paper"];

const PAPER_YAML: &str = include_str!("../data/paper/paper.yaml");
const PAPER_PGM: &[u8] = include_bytes!("../data/paper/paper.pgm");

/// The built-in map `name`, if there is one: `paper` is the reconstruction of the paper's
/// Fig. 1 (32 x 24 cells of 1 m, cell (i, j) centred at (i, j) m, start (3, 3), goal (28, 20)).
pub fn builtin(name: &str) -> Option<Result<OccupancyGrid, MapError>> {
    match name {
        "paper" => {
            let path = Path::new("<built-in>/paper.yaml");
            Some(
                ros::parse_yaml(PAPER_YAML, path)
                    .and_then(|yaml| ros::grid_from_image_bytes(&yaml, PAPER_PGM)),
            )
        }
        _ => None,
    }
}

/// Loads a map: a built-in name (`paper`), a MovingAI `.map`, or a ROS map YAML.
pub fn load(spec: &str) -> Result<OccupancyGrid, MapError> {
    if let Some(grid) = builtin(spec) {
        return grid;
    }
    let path = Path::new(spec);
    match path.extension().and_then(|e| e.to_str()) {
        Some("map") => movingai::load_map(path),
        _ => ros::load(path),
    }
}
