//! What every component's configuration shares: the checks of its values ([`ConfigError`],
//! [`positive`], [`non_negative`]) and loading it from a TOML file ([`load`]), with errors
//! that name the file, the field and the value.
//!
//! ```
//! use shared_types::config::{self, ConfigError, Configuration};
//! #[derive(serde::Deserialize)]
//! struct Limits { max_v: f64 }
//! impl Configuration for Limits {
//!     fn validate(&self) -> Result<(), ConfigError> {
//!         config::positive(&[("max_v", self.max_v)])
//!     }
//! }
//! let err = toml::from_str::<Limits>("max_v = -1.0").unwrap().validate().unwrap_err();
//! assert_eq!(err.to_string(), "max_v must be a finite number > 0, got -1");
//! assert_eq!(err.within("local_planner").to_string(),
//!            "local_planner.max_v must be a finite number > 0, got -1");
//! ```

use std::path::{Path, PathBuf};

/// A configuration value out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// A number that must be finite and positive is not.
    #[error("{field} must be a finite number > 0, got {value}")]
    NotPositive {
        /// The field, with its path from the file's top (`local_planner.max_v`).
        field: String,
        /// What it was.
        value: f64,
    },
    /// A number that must be finite and not negative is not.
    #[error("{field} must be a finite number >= 0, got {value}")]
    Negative {
        /// The field.
        field: String,
        /// What it was.
        value: f64,
    },
    /// A value outside the range it must lie in.
    #[error("{field} must be {expected}, got {value}")]
    OutOfRange {
        /// The field.
        field: String,
        /// The range, as a reader would write it (`within 0..=100`, `two numbers > 0`).
        expected: String,
        /// What it was.
        value: String,
    },
    /// A value that contradicts another one, or is wrong in a way no range says.
    #[error("{field}: {reason}")]
    Invalid {
        /// The field.
        field: String,
        /// Why, naming the values involved.
        reason: String,
    },
}

impl ConfigError {
    /// `field` must lie in `expected`, and is `value`.
    pub fn out_of_range(field: &str, expected: &str, value: impl std::fmt::Display) -> Self {
        ConfigError::OutOfRange {
            field: field.to_string(),
            expected: expected.to_string(),
            value: value.to_string(),
        }
    }

    /// `field` is wrong for `reason`.
    pub fn invalid(field: &str, reason: impl Into<String>) -> Self {
        ConfigError::Invalid {
            field: field.to_string(),
            reason: reason.into(),
        }
    }

    /// The field the error is about.
    pub fn field(&self) -> &str {
        match self {
            ConfigError::NotPositive { field, .. }
            | ConfigError::Negative { field, .. }
            | ConfigError::OutOfRange { field, .. }
            | ConfigError::Invalid { field, .. } => field,
        }
    }

    /// The same error for a field of the table `parent` (`within("local_planner")` turns
    /// `max_v` into `local_planner.max_v`; a `parent` ending in `]` is an array element).
    pub fn within(mut self, parent: &str) -> Self {
        let (ConfigError::NotPositive { field, .. }
        | ConfigError::Negative { field, .. }
        | ConfigError::OutOfRange { field, .. }
        | ConfigError::Invalid { field, .. }) = &mut self;
        *field = if field.is_empty() {
            parent.to_string()
        } else {
            format!("{parent}.{field}")
        };
        self
    }
}

/// Checks that every `(field, value)` is finite and > 0.
pub fn positive(fields: &[(&str, f64)]) -> Result<(), ConfigError> {
    match fields.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        Some(&(field, value)) => Err(ConfigError::NotPositive {
            field: field.to_string(),
            value,
        }),
        None => Ok(()),
    }
}

/// Checks that every `(field, value)` is finite and >= 0.
pub fn non_negative(fields: &[(&str, f64)]) -> Result<(), ConfigError> {
    match fields.iter().find(|(_, v)| !(v.is_finite() && *v >= 0.0)) {
        Some(&(field, value)) => Err(ConfigError::Negative {
            field: field.to_string(),
            value,
        }),
        None => Ok(()),
    }
}

/// Checks that an occupancy threshold `value` is a percentage, 0..=100 (the grid's values).
pub fn occupancy(field: &str, value: i8) -> Result<(), ConfigError> {
    if (0..=100).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::out_of_range(field, "within 0..=100", value))
    }
}

/// A component's configuration: a TOML table (unknown keys refused by the type's serde
/// attributes) and the checks of its values.
pub trait Configuration: serde::de::DeserializeOwned {
    /// Checks every value; the error names the field and the value.
    fn validate(&self) -> Result<(), ConfigError>;
}

/// Why a configuration file could not be used. Its message holds the whole reason (the file,
/// then why), and it has no separate `source`: an error chain printed link by link would
/// say the reason twice.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file could not be read.
    #[error("{}: cannot read: {reason}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        reason: std::io::Error,
    },
    /// The file is not valid TOML for the type (a syntax error, a wrong type, an unknown key).
    #[error("{}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message, with the line and the key.
        message: String,
    },
    /// A value is out of range.
    #[error("{}: {reason}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Which value, and why.
        reason: ConfigError,
    },
}

/// Parses `text` (the content of `path`, which only names it in errors) and checks it.
pub fn parse<C: Configuration>(text: &str, path: &Path) -> Result<C, LoadError> {
    let config: C = toml::from_str(text).map_err(|e| LoadError::Parse {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    config.validate().map_err(|reason| LoadError::Invalid {
        path: path.to_path_buf(),
        reason,
    })?;
    Ok(config)
}

/// Reads, parses and checks the configuration file `path`.
pub fn load<C: Configuration>(path: &Path) -> Result<C, LoadError> {
    let text = std::fs::read_to_string(path).map_err(|reason| LoadError::Read {
        path: path.to_path_buf(),
        reason,
    })?;
    parse(&text, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_load_error_says_its_reason_once_when_its_chain_is_printed() {
        use std::error::Error;
        let invalid = LoadError::Invalid {
            path: "robot.toml".into(),
            reason: ConfigError::invalid("robot.max_v", "must be > 0"),
        };
        let unreadable = LoadError::Read {
            path: "robot.toml".into(),
            reason: std::io::Error::from(std::io::ErrorKind::NotFound),
        };
        for e in [invalid, unreadable] {
            assert!(e.source().is_none(), "{e}");
            assert!(e.to_string().starts_with("robot.toml: "), "{e}");
        }
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Rates {
        rate: f64,
        #[serde(default)]
        delay: f64,
    }

    impl Configuration for Rates {
        fn validate(&self) -> Result<(), ConfigError> {
            positive(&[("rate", self.rate)])?;
            non_negative(&[("delay", self.delay)])
        }
    }

    #[test]
    fn errors_name_the_file_the_field_and_the_value() {
        let p = Path::new("rates.toml");
        let e = parse::<Rates>("rate = 0.0", p).unwrap_err().to_string();
        assert_eq!(e, "rates.toml: rate must be a finite number > 0, got 0");
        let e = parse::<Rates>("rate = 1.0\ndelay = nan", p)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "rates.toml: delay must be a finite number >= 0, got NaN");
        let e = parse::<Rates>("rate = 1.0\nrat = 2.0", p)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("rates.toml: ") && e.contains("rat"), "{e}");
        let e = load::<Rates>(Path::new("/nonexistent/rates.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("/nonexistent/rates.toml: cannot read"), "{e}");
        assert!(parse::<Rates>("rate = 5.0", p).is_ok());
    }

    #[test]
    fn a_field_of_a_nested_table_is_named_by_its_path() {
        let e = ConfigError::out_of_range("radius", "> 0", -1).within("obstacles[2]");
        assert_eq!(e.field(), "obstacles[2].radius");
        let e = e.within("scenario");
        assert_eq!(
            e.to_string(),
            "scenario.obstacles[2].radius must be > 0, got -1"
        );
        let e = ConfigError::invalid("", "waypoints need a speed > 0").within("obstacles[0]");
        assert_eq!(e.to_string(), "obstacles[0]: waypoints need a speed > 0");
    }
}
