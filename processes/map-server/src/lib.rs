//! Occupancy grids for zeronav: loading them from files. The grid type itself
//! ([`OccupancyGrid`], cells + [`GridInfo`] geometry) is part of the contract, in
//! `shared_types::grid`, so the planners need no map loader.
//!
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
pub mod movingai;
pub mod ros;

pub use error::MapError;
pub use shared_types::grid::{self, CellCounts, GridInfo, OccupancyGrid};

use std::path::Path;

/// Names of the built-in maps, usable wherever a map file is expected.
pub const BUILTIN_MAPS: [&str; 1] = ["paper"];

/// The built-in map `name`, if there is one: `paper` is the reconstruction of the paper's
/// Fig. 1 ([`shared_types::grid::paper`]; `data/paper/` holds the same map as a ROS map).
pub fn builtin(name: &str) -> Option<Result<OccupancyGrid, MapError>> {
    match name {
        "paper" => Some(Ok(shared_types::grid::paper())),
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

#[cfg(test)]
mod tests {
    #[test]
    fn the_ros_map_of_the_paper_is_the_built_in_one() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/paper/paper.yaml");
        let from_file = crate::ros::load(&dir).unwrap();
        assert_eq!(from_file, shared_types::grid::paper());
    }
}
