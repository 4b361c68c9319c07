//! Launch files: which processes to start, on which map, with which scenario, clock, limits
//! and component parameters. Unknown keys are errors naming the key and the file.

use global_planner::GlobalPlannerConfig;
use local_planner::{LocalPlannerConfig, RobotLimits};
use localizer::LocalizerConfig;
use serde::{Deserialize, Serialize};
use shared_types::config::{self, ConfigError, LoadError};
use shared_types::footprint::Footprint;
use sim_base::{BaseConfig, LaserConfig, ObstacleSpec};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The control loop's clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Clock {
    /// Ticks on the wall clock (optionally time-scaled).
    Realtime,
    /// The base steps as soon as the command answering the tick arrives.
    Lockstep,
}

impl Clock {
    /// The name sim-base's `--clock` takes.
    pub fn name(self) -> &'static str {
        match self {
            Clock::Realtime => "realtime",
            Clock::Lockstep => "lockstep",
        }
    }
}

/// Where the robot's pose on the map comes from (REP-105's map -> odom).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Localization {
    /// The stack's localizer process (adaptive Monte Carlo localization on the map): what a
    /// base with a drifting odometry needs. Every shipped launch file says so.
    Localizer,
    /// The base localizes itself and publishes `localization` (a ROS 2 robot's own AMCL or
    /// slam_toolbox through ros2-bridge).
    Base,
    /// The odometry is the pose on the map: a simulated base without odometry error, and the
    /// experiments that reproduce the paper's tables. The default of a launch file that does
    /// not say (the launcher warns when its base is not simulated).
    #[default]
    Odometry,
}

impl Localization {
    /// The name in a launch file and a report.
    pub fn name(self) -> &'static str {
        match self {
            Localization::Localizer => "localizer",
            Localization::Base => "base",
            Localization::Odometry => "odometry",
        }
    }
}

/// One process of the stack.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcessSpec {
    /// The program: a name looked up beside the `launch` binary first, then on PATH, or a path.
    /// Default: the stack's own binary for the role.
    #[serde(default)]
    pub command: String,
    /// Extra arguments, after the ones the launcher passes (`--namespace NS` always). In
    /// the command and its arguments `{launch_dir}` is the launch file's folder; in the
    /// arguments `{launch_file}` is the launch file itself, `{map}` is the map's path, `{start}` the start pose `X,Y,YAW`, `{rate}` the
    /// control-loop rate \[Hz\] and `{time_scale}` the realtime time scale, as the run has
    /// them after the command line's overrides: what a base of one's own needs to know.
    #[serde(default)]
    pub args: Vec<String>,
    /// Restart it when it dies. Default true.
    #[serde(default = "yes")]
    pub respawn: bool,
    /// For the base: it is sim-base (gets --world, --start, --scenario, --clock, ...). Default:
    /// true when the command is `sim-base`.
    #[serde(default)]
    pub simulated: Option<bool>,
    /// CPUs it may run on, e.g. `[1]`. Default: any. See [`crate::sched`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cpus: Vec<usize>,
    /// SCHED_FIFO priority, 1-99, under the realtime clock; 0 (the default): the normal
    /// scheduler. Needs CAP_SYS_NICE or an RLIMIT_RTPRIO (`ulimit -r`) this high; without, the
    /// process runs normally and the launcher says so. Ignored under the lockstep clock,
    /// whose loop never sleeps and would starve the machine.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub realtime_priority: u8,
    /// The domain (host) it runs in, one of `[domains]`; required when there are domains.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub domain: Option<String>,
}

fn is_zero(v: &u8) -> bool {
    *v == 0
}

fn yes() -> bool {
    true
}

/// Start, goal and extra obstacles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Start pose [x, y, yaw] [m, m, rad].
    pub start: [f64; 3],
    /// Goal [x, y] \[m\].
    pub goal: [f64; 2],
    /// Obstacles the planner's map does not show (static or moving).
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
}

/// The robot's body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotSpec {
    /// A round robot's radius \[m\]; sets the DWA's radius, the base's footprint and, with the
    /// DWA's margins and `path_margin`, the global planner's lethal radius and inflation cost
    /// (`LaunchFile::apply_robot`). Default 0.2; not given with a `footprint`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// A robot that is not round: its polygon in base_link, REP-103 (x forward, y left),
    /// `[[x, y], ...]` \[m\], convex or concave, around the origin (the point it turns about).
    /// The DWA and the base use the polygon; the global planner is lethal within the radius
    /// the DWA keeps beside it (its inscribed one, within the local planner's
    /// `footprint_tolerance`) and costs out to the circumscribed one plus the margins.
    /// Default none (the circle of `radius`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub footprint: Vec<[f64; 2]>,
    /// Clearance the global path keeps, where the map leaves room, beyond the local planner's
    /// full safety margin \[m\]: the global planner's inflation cost reaches that far. The
    /// local planner may only drive as fast as it can stop within the clearance it has beyond
    /// its margin, so a path at the margin itself is one it can only crawl along. Default
    /// 0.05 (room to drive at 0.14 m/s at its acceleration limit of 0.2 m/s^2).
    pub path_margin: f64,
    /// The hardware's fastest forward speed \[m/s\]: the base's limit, and the most the local
    /// planner may use. Table III: 1.0.
    pub max_v: f64,
    /// The hardware's largest yaw rate \[rad/s\]. Table III: 20 deg/s.
    pub max_w: f64,
    /// The hardware's linear acceleration limit \[m/s^2\]. Table III: 0.2.
    pub acc_v: f64,
    /// The hardware's angular acceleration limit \[rad/s^2\]. Table III: 50 deg/s^2.
    pub acc_w: f64,
    /// How hard the base brakes when commands stop \[m/s^2\]. Default 2.0.
    pub emergency_decel: f64,
}

impl Default for RobotSpec {
    fn default() -> Self {
        let base = BaseConfig::default();
        Self {
            radius: None,
            footprint: Vec::new(),
            path_margin: 0.05,
            max_v: base.max_v,
            max_w: base.max_w,
            acc_v: base.acc_v,
            acc_w: base.acc_w,
            emergency_decel: base.emergency_decel,
        }
    }
}

impl RobotSpec {
    /// A round robot's radius when none is given \[m\].
    pub const DEFAULT_RADIUS: f64 = 0.2;

    /// The robot's footprint; an error names `robot.radius` beside a `robot.footprint`, or
    /// what is wrong with the polygon.
    pub fn footprint(&self) -> Result<Footprint, ConfigError> {
        if let (Some(_), false) = (self.radius, self.footprint.is_empty()) {
            return Err(ConfigError::invalid(
                "robot.radius",
                "give either radius (a round robot) or footprint (a polygon), not both",
            ));
        }
        let radius = self.radius.unwrap_or(Self::DEFAULT_RADIUS);
        config::non_negative(&[("robot.radius", radius)])?;
        Footprint::from_spec("robot.footprint", radius, &self.footprint)
    }

    /// The radius of the circle around the robot \[m\]: a round robot's own, a polygon's
    /// circumscribed one.
    pub fn radius(&self) -> f64 {
        match self.footprint() {
            Ok(f) => f.circumscribed_radius(),
            Err(_) => self.radius.unwrap_or(Self::DEFAULT_RADIUS),
        }
    }

    /// The hardware limits by name: `robot.NAME`, and the field of the same name in
    /// `[base]` (sim-base's) and in `[local_planner]` (which may use less).
    fn limits(&self) -> [(&'static str, f64); 5] {
        [
            ("max_v", self.max_v),
            ("max_w", self.max_w),
            ("acc_v", self.acc_v),
            ("acc_w", self.acc_w),
            ("emergency_decel", self.emergency_decel),
        ]
    }
}

/// A launch file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaunchFile {
    /// Where it was read from, for messages (`launch/paper.toml`); what an experiment made it
    /// from when it was built in memory. Not part of the file.
    #[serde(skip)]
    pub origin: String,
    /// A name for reports.
    #[serde(default)]
    pub name: String,
    /// The map: ROS YAML (relative to the launch file), MovingAI .map, or `paper`.
    pub map: String,
    /// Clock. Default realtime.
    #[serde(default = "realtime")]
    pub clock: Clock,
    /// Realtime only: how many times faster than the wall clock. Default 1.
    #[serde(default = "one")]
    pub time_scale: f64,
    /// Control-loop rate \[Hz\]. Default 10 (the paper's 0.1 s).
    #[serde(default = "ten")]
    pub rate: f64,
    /// The run ends as a timeout after this much simulated time \[s\]. Default 300.
    #[serde(default = "three_hundred")]
    pub time_limit_s: f64,
    /// How the base waits for commands and the local planner for odometry: block, spin or
    /// adaptive. Default adaptive.
    #[serde(default)]
    pub wait: shared_types::ipc::WaitStrategy,
    /// Namespace; a fresh unique one when empty. Default empty.
    #[serde(default)]
    pub namespace: String,
    /// Start, goal, obstacles.
    pub scenario: ScenarioSpec,
    /// The robot.
    #[serde(default)]
    pub robot: RobotSpec,
    /// Where the pose on the map comes from: `localizer`, `base` or `odometry` (the default).
    #[serde(default)]
    pub localization: Localization,
    /// The processes: keys `map-server`, `global-planner`, `local-planner`, `localizer` (run
    /// with `localization = "localizer"`), `base`; those not given run the stack's own
    /// binaries.
    #[serde(default)]
    pub processes: BTreeMap<String, ProcessSpec>,
    /// Global planner parameters.
    #[serde(default)]
    pub global_planner: GlobalPlannerConfig,
    /// Local planner parameters.
    #[serde(default)]
    pub local_planner: LocalPlannerConfig,
    /// Localizer parameters (`localization = "localizer"`).
    #[serde(default)]
    pub localizer: LocalizerConfig,
    /// Simulated base parameters.
    #[serde(default)]
    pub base: BaseConfig,
    /// Simulated laser parameters.
    #[serde(default)]
    pub laser: LaserConfig,
    /// ros2-bridge's parameters, which the bridge reads from this file itself
    /// (`args = ["--config", "{launch_file}"]`): the launcher only carries them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ros2_bridge: Option<toml::Table>,
    /// The domains of a split run, by name: each process names one, and each domain's tunnel
    /// carries the topics that cross. None (the default): one machine, one domain.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub domains: BTreeMap<String, DomainSpec>,
}

fn realtime() -> Clock {
    Clock::Realtime
}
fn one() -> f64 {
    1.0
}
fn ten() -> f64 {
    10.0
}
fn three_hundred() -> f64 {
    300.0
}

/// The configuration files a launch writes for its components.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ComponentConfigs {
    /// The `[global_planner]` table.
    pub global_planner: PathBuf,
    /// The `[local_planner]` table.
    pub local_planner: PathBuf,
    /// sim-base's `[base]` and `[laser]` tables.
    pub base: PathBuf,
    /// The scenario's obstacles.
    pub scenario: PathBuf,
    /// The localizer's.
    pub localizer: PathBuf,
}

/// Every role, in start order; the localizer runs only with `localization = "localizer"`
/// ([`LaunchFile::roles`]).
pub const ROLES: [&str; 5] = [
    "map-server",
    "global-planner",
    "local-planner",
    "localizer",
    "base",
];

/// The default process table: the stack's own binaries, respawned when they die.
pub fn default_processes() -> BTreeMap<String, ProcessSpec> {
    let command = |c: &str| ProcessSpec {
        command: c.to_string(),
        args: Vec::new(),
        respawn: true,
        simulated: None,
        cpus: Vec::new(),
        realtime_priority: 0,
        domain: None,
    };
    BTreeMap::from([
        ("map-server".to_string(), command("map-server")),
        ("global-planner".to_string(), command("global-planner")),
        ("local-planner".to_string(), command("local-planner")),
        ("localizer".to_string(), command("localizer")),
        ("base".to_string(), command("sim-base")),
    ])
}

impl ProcessSpec {
    /// The scheduling it asks for under `clock`.
    pub fn scheduling(&self, clock: Clock) -> crate::sched::Scheduling {
        crate::sched::Scheduling {
            cpus: self.cpus.clone(),
            fifo_priority: match clock {
                Clock::Realtime => self.realtime_priority,
                Clock::Lockstep => 0,
            },
        }
    }

    /// True when its arguments take the scenario's start (`{start}`).
    pub fn takes_start(&self) -> bool {
        self.args.iter().any(|a| a.contains("{start}"))
    }

    /// True when this is the simulated base.
    pub fn is_simulated(&self) -> bool {
        self.simulated.unwrap_or_else(|| {
            Path::new(&self.command)
                .file_name()
                .is_some_and(|n| n == "sim-base")
        })
    }
}

impl LaunchFile {
    /// The roles this run starts, in start order.
    pub fn roles(&self) -> impl Iterator<Item = &'static str> + '_ {
        ROLES
            .into_iter()
            .filter(|&r| r != "localizer" || self.localization == Localization::Localizer)
    }

    /// Parses a launch file's text; `path` names it in errors and anchors relative map paths.
    pub fn parse(text: &str, path: &Path) -> Result<Self, LoadError> {
        let mut f: LaunchFile = toml::from_str(text).map_err(|e| LoadError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        // a relative map file is relative to the launch file
        if map_server::builtin(&f.map).is_none() && Path::new(&f.map).is_relative() {
            let beside = path.parent().unwrap_or(Path::new("")).join(&f.map);
            if beside.exists() {
                f.map = beside.to_string_lossy().into_owned();
            }
        }
        // so are a domain's TLS credentials
        let folder = path.parent().unwrap_or(Path::new(""));
        for d in f.domains.values_mut() {
            d.anchor_paths(folder);
        }
        let given = std::mem::take(&mut f.processes);
        f.processes = default_processes();
        for (role, mut spec) in given {
            // a role given without a command runs the stack's own binary
            if spec.command.is_empty() {
                if let Some(default) = f.processes.get(&role) {
                    spec.command = default.command.clone();
                }
            }
            f.processes.insert(role, spec);
        }
        // `{launch_dir}` in a command or its arguments is the launch file's folder
        let dir = path.parent().unwrap_or(Path::new(""));
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        let dir = dir.to_string_lossy();
        let file = path.to_string_lossy();
        for p in f.processes.values_mut() {
            p.command = p.command.replace("{launch_dir}", &dir);
            for a in &mut p.args {
                *a = a
                    .replace("{launch_dir}", &dir)
                    .replace("{launch_file}", &file);
            }
        }
        f.origin = path.display().to_string();
        f.refuse_base_limits()
            .map_err(|reason| LoadError::Invalid {
                path: path.to_path_buf(),
                reason,
            })?;
        f.apply_robot();
        f.validate().map_err(|reason| LoadError::Invalid {
            path: path.to_path_buf(),
            reason,
        })?;
        Ok(f)
    }

    /// The file with the odometry as the pose on the map: how the paper's experiments run
    /// (its tables measure planning on a robot that knows where it is; the simulated base's
    /// odometry is exact unless `[base.odometry_error]` says otherwise).
    pub fn with_odometry_as_map(mut self) -> Self {
        self.localization = Localization::Odometry;
        self
    }

    /// This file driving the robot of the profile at `path` (`launch/robots/*.toml`: a
    /// `[robot]` table and optionally a `[laser]`): its footprint, hardware limits and laser
    /// replace the file's, and the local planner's limits are lowered to the robot's where
    /// they are higher (a profile serves any launch file). Checked as a launch file is.
    pub fn with_robot_profile(mut self, path: &Path) -> Result<Self, LoadError> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Profile {
            robot: RobotSpec,
            laser: Option<LaserConfig>,
        }
        // the robot's table is checked with the launch file it joins
        impl config::Configuration for Profile {
            fn validate(&self) -> Result<(), ConfigError> {
                self.laser
                    .as_ref()
                    .map_or(Ok(()), |l| l.validate().map_err(|e| e.within("laser")))
            }
        }
        let profile: Profile = config::load(path)?;
        self.robot = profile.robot;
        if let Some(laser) = profile.laser {
            self.laser = laser;
        }
        let (r, lp) = (&self.robot, &mut self.local_planner);
        lp.max_v = lp.max_v.min(r.max_v);
        lp.max_w = lp.max_w.min(r.max_w);
        lp.acc_v = lp.acc_v.min(r.acc_v);
        lp.acc_w = lp.acc_w.min(r.acc_w);
        self.apply_robot();
        self.validate().map_err(|reason| LoadError::Invalid {
            path: path.to_path_buf(),
            reason,
        })?;
        self.origin = format!("{} with the robot of {}", self.origin, path.display());
        Ok(self)
    }

    /// Where `--robot NAME` finds a profile: `NAME` itself when it is a file, otherwise
    /// `robots/NAME.toml` beside the launch file at `launch_file`; the error lists the
    /// profiles there.
    pub fn robot_profile_path(name: &str, launch_file: &Path) -> Result<PathBuf, String> {
        let direct = Path::new(name);
        if direct.is_file() {
            return Ok(direct.to_path_buf());
        }
        let dir = launch_file
            .parent()
            .unwrap_or(Path::new("."))
            .join("robots");
        let path = dir.join(format!("{name}.toml"));
        if path.is_file() {
            return Ok(path);
        }
        let mut known: Vec<String> = std::fs::read_dir(&dir)
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| {
                let p = e.path();
                let stem = p.file_stem()?.to_string_lossy().into_owned();
                (p.extension()? == "toml").then_some(stem)
            })
            .collect();
        known.sort();
        Err(format!(
            "--robot {name}: no such profile: neither a file nor {} (the profiles there: {})",
            path.display(),
            if known.is_empty() {
                "none".to_string()
            } else {
                known.join(", ")
            }
        ))
    }

    /// Reads and parses a launch file.
    pub fn load(path: &Path) -> Result<Self, LoadError> {
        let text = std::fs::read_to_string(path).map_err(|reason| LoadError::Read {
            path: path.to_path_buf(),
            reason,
        })?;
        Self::parse(&text, path)
    }

    /// The robot's radius is the one source of the inflation, the DWA radius and the footprint.
    /// The global planner's lethal radius is the closest the local planner ever drives to the
    /// map's obstacles (the radius plus its margin at a crawl): a gap wider than twice that is
    /// plannable. Its inflation cost reaches out to the radius plus the full margin and the
    /// robot's `path_margin`, where the local planner drives at full speed, so the path keeps
    /// that clearance wherever the map leaves room. What the laser sees and the map does not
    /// have (the obstacle layer's marks) is lethal out to that whole clearance, and a mark
    /// closer to the path than the radius plus the full margin blocks it.
    ///
    /// The robot's hardware limits are the base's: sim-base drives with exactly them.
    pub fn apply_robot(&mut self) {
        if self.robot.footprint.is_empty() {
            self.robot.radius.get_or_insert(RobotSpec::DEFAULT_RADIUS);
        }
        let r = &self.robot;
        (self.base.max_v, self.base.max_w) = (r.max_v, r.max_w);
        (self.base.acc_v, self.base.acc_w) = (r.acc_v, r.acc_w);
        self.base.emergency_decel = r.emergency_decel;
        // a polygon: the DWA and the base take it; a round robot: its radius
        let (round, polygon) = match r.radius {
            Some(radius) => (radius, Vec::new()),
            None => (r.radius(), r.footprint.clone()),
        };
        self.local_planner.robot_radius = round;
        self.local_planner.footprint = polygon.clone();
        self.base.robot_radius = round;
        self.base.footprint = polygon;
        // what the DWA keeps beside the body (a round robot's radius, a polygon's covering
        // discs'), and what a turn in place sweeps
        let (beside, around) = match local_planner::Body::of(&self.local_planner) {
            Ok(body) => (body.radius, body.circumscribed),
            Err(_) => (round, round),
        };
        let lp = &self.local_planner;
        let keep_off = around + lp.safety_margin + r.path_margin;
        let g = &mut self.global_planner;
        g.lethal_radius_m = beside + lp.min_safety_margin;
        g.inflation_radius_m = keep_off;
        g.obstacle_layer.lethal_radius_m = keep_off;
        g.obstacle_layer.blocking_clearance_m = around + lp.safety_margin;
        self.local_planner.robot_limits = Some(RobotLimits {
            max_v: r.max_v,
            max_w: r.max_w,
            acc_v: r.acc_v,
            acc_w: r.acc_w,
        });
    }

    /// Checks the values; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        config::positive(&[
            ("time_scale", self.time_scale),
            ("rate", self.rate),
            ("time_limit_s", self.time_limit_s),
        ])?;
        self.robot.footprint()?;
        self.validate_limits()?;
        for role in self.processes.keys() {
            if !ROLES.contains(&role.as_str()) {
                return Err(ConfigError::invalid(
                    &format!("processes.{role}"),
                    format!("unknown process (the roles are {})", ROLES.join(", ")),
                ));
            }
        }
        for role in ROLES {
            if !self.processes.contains_key(role) {
                return Err(ConfigError::invalid(
                    &format!("processes.{role}"),
                    "missing",
                ));
            }
        }
        for (role, p) in &self.processes {
            if p.realtime_priority > 99 {
                return Err(ConfigError::out_of_range(
                    &format!("processes.{role}.realtime_priority"),
                    "0-99",
                    p.realtime_priority,
                ));
            }
            if let Some(cpu) = p.cpus.iter().find(|&&c| c >= libc::CPU_SETSIZE as usize) {
                return Err(ConfigError::invalid(
                    &format!("processes.{role}.cpus"),
                    format!(
                        "{cpu} is beyond the {} CPUs Linux can name",
                        libc::CPU_SETSIZE
                    ),
                ));
            }
        }
        self.validate_domains()?;
        self.validate_own_localization()?;
        if !self.namespace.is_empty() {
            shared_types::topics::check_namespace(&self.namespace)
                .map_err(|e| ConfigError::invalid("namespace", e.to_string()))?;
        }
        self.global_planner
            .validate()
            .map_err(|e| e.within("global_planner"))?;
        self.local_planner
            .validate()
            .map_err(|e| e.within("local_planner"))?;
        self.base.validate().map_err(|e| e.within("base"))?;
        self.localizer
            .validate()
            .map_err(|e| e.within("localizer"))?;
        self.laser.validate().map_err(|e| e.within("laser"))?;
        for (i, o) in self.scenario.obstacles.iter().enumerate() {
            o.validate()
                .map_err(|e| e.within(&format!("scenario.obstacles[{i}]")))?;
        }
        for (field, p) in [
            ("scenario.start", &self.scenario.start[..]),
            ("scenario.goal", &self.scenario.goal[..]),
        ] {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(ConfigError::out_of_range(field, "finite", format!("{p:?}")));
            }
        }
        Ok(())
    }

    /// A ROS 2 robot's map -> odom from its own `/tf` (`ros2_bridge.map_to_odom = "tf"`) is
    /// the base localizing itself, and only that: the two settings go together.
    fn validate_own_localization(&self) -> Result<(), ConfigError> {
        let from_tf = self
            .ros2_bridge
            .as_ref()
            .and_then(|t| t.get("map_to_odom"))
            .is_some_and(|v| v.as_str() == Some("tf"));
        let bridged = self
            .processes
            .get("base")
            .is_some_and(|b| b.command == "ros2-bridge");
        match (from_tf, self.localization) {
            (false, Localization::Base) if bridged => Err(ConfigError::invalid(
                "localization",
                "\"base\" with ros2-bridge and a fixed ros2_bridge.map_to_odom: nothing would \
                 publish the robot's pose on the map (write map_to_odom = \"tf\" to take the \
                 robot's own from /tf)",
            )),
            (true, Localization::Base) | (false, _) => Ok(()),
            (true, other) => Err(ConfigError::invalid(
                "localization",
                format!(
                    "{:?} with ros2_bridge.map_to_odom = \"tf\": a robot whose own localization \
                     publishes map -> odom localizes itself (write localization = \"base\")",
                    other.name()
                ),
            )),
        }
    }

    /// A hardware limit written in `[base]` (sim-base's table) instead of `[robot]` is refused
    /// naming both: the limits live in one place, or the base and the planner disagree. The
    /// robot's own value there is no disagreement: a run's saved launch file
    /// (`config/launch.toml`, a recording's) carries the copies the launcher made.
    fn refuse_base_limits(&self) -> Result<(), ConfigError> {
        let (d, b, r) = (BaseConfig::default(), &self.base, &self.robot);
        let written = [
            ("max_v", b.max_v, d.max_v, r.max_v),
            ("max_w", b.max_w, d.max_w, r.max_w),
            ("acc_v", b.acc_v, d.acc_v, r.acc_v),
            ("acc_w", b.acc_w, d.acc_w, r.acc_w),
            (
                "emergency_decel",
                b.emergency_decel,
                d.emergency_decel,
                r.emergency_decel,
            ),
        ];
        let differs = |&(_, v, default, robot): &(&str, f64, f64, f64)| v != default && v != robot;
        match written.into_iter().find(differs) {
            Some((name, v, _, _)) => Err(ConfigError::invalid(
                &format!("base.{name}"),
                format!(
                    "the robot's hardware limits live in [robot]: write robot.{name} = {v} \
                     (the base drives with them, and the local planner may use less)"
                ),
            )),
            None => Ok(()),
        }
    }

    /// The robot's limits are positive and the base has exactly them.
    fn validate_limits(&self) -> Result<(), ConfigError> {
        let limits = self.robot.limits();
        let named: Vec<(String, f64)> = limits
            .iter()
            .map(|&(name, v)| (format!("robot.{name}"), v))
            .collect();
        let named: Vec<(&str, f64)> = named.iter().map(|(n, v)| (n.as_str(), *v)).collect();
        config::positive(&named)?;
        let b = &self.base;
        let base = [b.max_v, b.max_w, b.acc_v, b.acc_w, b.emergency_decel];
        for (&(name, robot), base) in limits.iter().zip(base) {
            if base != robot {
                return Err(ConfigError::invalid(
                    &format!("base.{name}"),
                    format!(
                        "{base} differs from robot.{name} {robot}: the robot's hardware limits \
                         live in [robot] alone (write robot.{name} = {base})"
                    ),
                ));
            }
        }
        // the local planner's own are checked against them by its configuration
        // (`LocalPlannerConfig::robot_limits`, set by `apply_robot`), also when changed live
        Ok(())
    }

    /// Writes into `dir` what reruns this run on another machine: `launch.toml` (this launch
    /// file as it runs, overrides and robot profile applied, a fresh namespace, its map file
    /// copied beside it: the YAML and its image, or a MovingAI .map) and the map's files. The
    /// launcher attaches them to a recording, and `launch replay --check` reruns from them.
    pub fn write_rerun(&self, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
        use anyhow::Context;
        std::fs::create_dir_all(dir)?;
        let mut lf = self.clone();
        lf.namespace.clear();
        let mut files = Vec::new();
        if map_server::builtin(&self.map).is_none() {
            let map = Path::new(&self.map);
            let copy = |from: &Path| -> anyhow::Result<PathBuf> {
                let name = from.file_name().context("a map file has a name")?;
                let to = dir.join(name);
                std::fs::copy(from, &to)
                    .with_context(|| format!("copying {} for a rerun", from.display()))?;
                Ok(to)
            };
            let is_yaml = map.extension().is_some_and(|e| e == "yaml" || e == "yml");
            let beside = if is_yaml {
                let text = std::fs::read_to_string(map)?;
                let parsed = map_server::ros::parse_yaml(&text, map)?;
                let image = copy(&parsed.image)?;
                let image_name = image.file_name().unwrap().to_string_lossy().into_owned();
                // the YAML beside it names the copied image, wherever the original's was
                let rewritten: Vec<String> = text
                    .lines()
                    .map(|l| {
                        if l.trim_start().starts_with("image:") {
                            format!("image: {image_name}")
                        } else {
                            l.to_string()
                        }
                    })
                    .collect();
                let yaml = dir.join(map.file_name().context("a map file has a name")?);
                std::fs::write(&yaml, rewritten.join("\n") + "\n")?;
                files.push(image);
                yaml
            } else {
                copy(map)?
            };
            lf.map = beside.file_name().unwrap().to_string_lossy().into_owned();
            files.push(beside);
        }
        let text = toml::to_string(&lf).context("writing the launch file for a rerun")?;
        let launch = dir.join("launch.toml");
        std::fs::write(&launch, text)?;
        files.insert(0, launch);
        Ok(files)
    }

    /// Writes each component's configuration file into `dir`, returning their paths.
    pub fn write_component_configs(&self, dir: &Path) -> std::io::Result<ComponentConfigs> {
        std::fs::create_dir_all(dir)?;
        let write = |name: &str, text: String| -> std::io::Result<PathBuf> {
            let p = dir.join(name);
            std::fs::write(&p, text)?;
            Ok(p)
        };
        #[derive(Serialize)]
        struct BaseFile<'a> {
            base: &'a BaseConfig,
            laser: &'a LaserConfig,
        }
        #[derive(Serialize)]
        struct ScenarioFile<'a> {
            obstacles: &'a [ObstacleSpec],
        }
        Ok(ComponentConfigs {
            global_planner: write(
                "global_planner.toml",
                toml::to_string(&self.global_planner).unwrap_or_default(),
            )?,
            local_planner: write(
                "local_planner.toml",
                toml::to_string(&self.local_planner).unwrap_or_default(),
            )?,
            base: write(
                "base.toml",
                toml::to_string(&BaseFile {
                    base: &self.base,
                    laser: &self.laser,
                })
                .unwrap_or_default(),
            )?,
            scenario: write(
                "scenario.toml",
                toml::to_string(&ScenarioFile {
                    obstacles: &self.scenario.obstacles,
                })
                .unwrap_or_default(),
            )?,
            localizer: write(
                "localizer.toml",
                toml::to_string(&self.localizer).unwrap_or_default(),
            )?,
        })
    }
}

mod domains;
pub use domains::{DomainSpec, TlsSpec, CROSSING_BY_DEFAULT, RATE_LIMITED_BY_DEFAULT};

#[cfg(test)]
mod tests;
