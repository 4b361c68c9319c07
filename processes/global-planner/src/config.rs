//! The global planner's parameters, one struct, loadable from a launch file's
//! `[global_planner]` table. Defaults follow the paper (Sec. II) and `docs/paper-notes.md`.

use serde::{Deserialize, Serialize};
use shared_types::config::{self, ConfigError, Configuration};

/// Which search runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Algorithm {
    /// 8-connected A* (eq. 1, 2): sqrt 2 diagonals, no corner cutting.
    Traditional,
    /// 24-direction A* with the safety cost (eq. 3), Fig. 2/3.
    Improved,
}

/// A planner name that is neither `traditional` nor `improved`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("planner must be traditional or improved, got {0:?}")]
pub struct UnknownAlgorithm(pub String);

impl std::str::FromStr for Algorithm {
    type Err = UnknownAlgorithm;
    fn from_str(s: &str) -> Result<Self, UnknownAlgorithm> {
        match s {
            "traditional" => Ok(Self::Traditional),
            "improved" => Ok(Self::Improved),
            _ => Err(UnknownAlgorithm(s.to_string())),
        }
    }
}

/// Parameters of the global planner. Distances are in metres, so one configuration serves a
/// 1 m grid and a 3 cm SLAM map alike.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GlobalPlannerConfig {
    /// Search variant. Default `improved`.
    pub algorithm: Algorithm,
    /// Weight a of the path length g(n) in eq. 3. Default 1.
    pub length_weight: f64,
    /// Weight b of the heuristic h(n) in eq. 3 (b <= a keeps the search optimal). Default 1.
    pub heuristic_weight: f64,
    /// Weight c of the safety cost s(n) in eq. 3; 0 turns it off. Only the improved search
    /// uses it. Default 0.5: on the paper map this keeps the path in the middle of the 3-cell
    /// passage (Fig. 5) while lengthening it by under 2 %.
    pub safety_weight: f64,
    /// Radius of the window in which s(n) counts occupied cells \[m\]. Default 1.0 (the 8
    /// neighbours on the paper's 1 m grid).
    pub safety_window_m: f64,
    /// Run the path-point optimisation (Sec. II.E). Default true.
    pub optimize: bool,
    /// Line-of-sight shortcuts keep more than this clearance from obstacle cell squares \[m\].
    /// Default 0.5 (half a cell of the paper's grid).
    pub safety_threshold_m: f64,
    /// Cells whose centre is closer than this to an occupied cell's square are not traversable
    /// \[m\]: the robot's inscribed radius, which a launch file sets from its robot. Default 0.
    pub lethal_radius_m: f64,
    /// Out to this distance from an obstacle cell's square \[m\], beyond the lethal radius, a
    /// cell carries the inflation cost (as Nav2's inflation layer's `inflation_radius`): the
    /// search prefers clearance and still finds a gap the robot just fits through. A launch
    /// file sets it to the robot's radius plus the local planner's margin and `path_margin`.
    /// Default 0 (no inflation cost).
    pub inflation_radius_m: f64,
    /// How fast the inflation cost falls with the distance beyond the lethal radius
    /// \[1/m\] (Nav2's `cost_scaling_factor`). Default 10.
    pub cost_scaling_factor: f64,
    /// Weight of the inflation cost per metre in eq. 3's sum, beside a and c: a cell at the
    /// lethal radius costs `1 + inflation_weight` times its length. Default 100: the band is
    /// all but lethal, taken only where a detour would be tens of metres longer, so a tight
    /// gap is the way only when there is no other (with 4, near Nav2's ratio, the robot took
    /// the pillar gaps of tb3_sandbox beside a parked box and was blocked in 3 of 20 runs).
    pub inflation_weight: f64,
    /// Treat unknown cells (-1) as occupied. Default true.
    pub unknown_is_occupied: bool,
    /// Cells with at least this occupancy (0..100) are obstacles. Default 65 (as ROS's
    /// occupied_thresh 0.65).
    pub occupied_threshold: i8,
    /// Most node expansions before a search gives up with `IterationLimit`. Default 50,000,000.
    pub max_expansions: u64,
    /// The obstacle layer of the process (`[global_planner.obstacle_layer]`).
    pub obstacle_layer: crate::obstacle_layer::ObstacleLayerConfig,
}

impl Default for GlobalPlannerConfig {
    fn default() -> Self {
        Self {
            algorithm: Algorithm::Improved,
            length_weight: 1.0,
            heuristic_weight: 1.0,
            safety_weight: 0.5,
            safety_window_m: 1.0,
            optimize: true,
            safety_threshold_m: 0.5,
            lethal_radius_m: 0.0,
            inflation_radius_m: 0.0,
            cost_scaling_factor: 10.0,
            inflation_weight: 100.0,
            unknown_is_occupied: true,
            occupied_threshold: 65,
            max_expansions: 50_000_000,
            obstacle_layer: crate::obstacle_layer::ObstacleLayerConfig::default(),
        }
    }
}

impl GlobalPlannerConfig {
    /// The paper's traditional A*: 8-connected, no safety cost, no optimisation.
    pub fn traditional() -> Self {
        Self {
            algorithm: Algorithm::Traditional,
            safety_weight: 0.0,
            optimize: false,
            ..Self::default()
        }
    }

    /// The clearance from obstacles that a path keeps wherever the map leaves room: the
    /// inflation radius, or the lethal radius when that is larger \[m\].
    pub fn keep_off_m(&self) -> f64 {
        self.inflation_radius_m.max(self.lethal_radius_m)
    }

    /// Checks every value; the error names the field and the value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        config::positive(&[("length_weight", self.length_weight)])?;
        config::non_negative(&[
            ("heuristic_weight", self.heuristic_weight),
            ("safety_weight", self.safety_weight),
            ("safety_window_m", self.safety_window_m),
            ("safety_threshold_m", self.safety_threshold_m),
            ("lethal_radius_m", self.lethal_radius_m),
            ("inflation_radius_m", self.inflation_radius_m),
            ("cost_scaling_factor", self.cost_scaling_factor),
            ("inflation_weight", self.inflation_weight),
        ])?;
        config::occupancy("occupied_threshold", self.occupied_threshold)?;
        self.obstacle_layer
            .validate()
            .map_err(|e| e.within("obstacle_layer"))?;
        Ok(())
    }
}

impl Configuration for GlobalPlannerConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        GlobalPlannerConfig::validate(self)
    }
}
