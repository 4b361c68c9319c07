//! Why a map could not be loaded. Every variant names the file.

use std::path::PathBuf;

/// A map loading failure; `Display` gives one line naming the file and the problem.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MapError {
    /// The file could not be read.
    #[error("{path}: cannot read: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
    /// The map YAML is not valid YAML or misses or mistypes a field.
    #[error("{path}: {message}")]
    Yaml {
        /// The YAML file.
        path: PathBuf,
        /// What is wrong (names the field).
        message: String,
    },
    /// A field has a value outside what it may hold.
    #[error("{path}: {field} {message}")]
    Field {
        /// The file.
        path: PathBuf,
        /// The field's name.
        field: &'static str,
        /// What is wrong with the value (contains the value).
        message: String,
    },
    /// The image could not be decoded (truncated, malformed, unsupported).
    #[error("{path}: cannot decode image: {message}")]
    Image {
        /// The image file.
        path: PathBuf,
        /// The decoder's reason.
        message: String,
    },
    /// A MovingAI `.map` (or `.scen`) file is malformed.
    #[error("{path}:{line}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The map has no cells or more than the wire allows.
    #[error("{path}: {width} x {height} cells is not a usable map size (1 to {max} cells)")]
    Size {
        /// The file.
        path: PathBuf,
        /// Columns.
        width: usize,
        /// Rows.
        height: usize,
        /// The largest number of cells accepted.
        max: usize,
    },
}
