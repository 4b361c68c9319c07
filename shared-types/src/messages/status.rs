//! The `status` topic (what each process reports) and the `parameter` topic (a change of a
//! parameter, answered on `status`).

use iceoryx2::prelude::ZeroCopySend;

/// Which process a [`Status`] comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum ProcessKind {
    /// Anything else (tools, user processes).
    Other = 0,
    /// map-server.
    MapServer = 1,
    /// global-planner.
    GlobalPlanner = 2,
    /// local-planner.
    LocalPlanner = 3,
    /// The base (sim-base, or a real one).
    Base = 4,
    /// The launcher.
    Launcher = 5,
    /// The localizer.
    Localizer = 6,
}

impl ProcessKind {
    /// The kind from its wire value, `None` when out of range.
    pub fn from_wire(value: u32) -> Option<Self> {
        Some(match value {
            0 => Self::Other,
            1 => Self::MapServer,
            2 => Self::GlobalPlanner,
            3 => Self::LocalPlanner,
            4 => Self::Base,
            5 => Self::Launcher,
            6 => Self::Localizer,
            _ => return None,
        })
    }

    /// The process's name as in a launch file.
    pub fn name(self) -> &'static str {
        match self {
            Self::Other => "other",
            Self::MapServer => "map-server",
            Self::GlobalPlanner => "global-planner",
            Self::LocalPlanner => "local-planner",
            Self::Base => "base",
            Self::Launcher => "launcher",
            Self::Localizer => "localizer",
        }
    }
}

/// What a [`Status`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum StatusEvent {
    /// The process has created all its ports and is serving.
    Ready = 0,
    /// The process is about to exit normally.
    Stopping = 1,
    /// A recoverable error; `text` says what.
    Error = 2,
    /// A received message was refused; `code` is the topic's index, `text` the reason.
    Rejected = 3,
    /// global-planner: a plan was published (`value` = length \[m\]).
    Planned = 4,
    /// global-planner: no path to the goal (`text` says why).
    NoPath = 5,
    /// global-planner: replanning (`text` says why: the local planner is blocked, the path is
    /// blocked by what the laser sees, a recovery, marked obstacles cleared).
    Replanning = 6,
    /// local-planner: within the goal tolerance.
    GoalReached = 7,
    /// local-planner: blocked (no admissible velocity, or no progress).
    Blocked = 8,
    /// local-planner: a recovery behaviour began; `code` is its [`RecoveryKind`], `text`
    /// what blocks.
    Recovery = 9,
    /// local-planner: every recovery of a blockage, or the goal's last, was tried and the
    /// robot is still blocked; `text` says which were tried and what blocks. The robot stands
    /// still until a plan for a new goal.
    GaveUp = 10,
    /// local-planner: a [`ParameterSet`] was applied (`code` 0, `value` the new value) or
    /// refused (`code` 1); `text` names it and says why.
    Parameter = 11,
    /// base (a bridge to a robot): the robot's odometry stopped for longer than the command
    /// timeout; the robot is commanded zero and commands are held back until it returns
    /// (`value` the seconds since the last odometry).
    OdometryStopped = 12,
    /// base (a bridge to a robot): odometry is back, commands go through again (`value` how
    /// long it was missing \[s\]).
    OdometryResumed = 13,
    /// localizer: the localization's state changed (`code` the new
    /// [`super::LocalizationState`], `value` the position's standard deviation \[m\], `text`
    /// why).
    Localization = 14,
    /// local-planner: the robot stood where a moving obstacle's swept region would reach it
    /// and no command got it out: it goes to a place out of the way and waits there until the
    /// obstacle has passed (`text` what it yields to and where it goes, `value` the
    /// obstacle's speed \[m/s\]).
    Yielding = 15,
    /// base (a bridge to a robot that localizes itself): the robot's map -> odom transform
    /// is missing, or older than the odometry by more than its timeout; the robot is
    /// commanded zero and commands are held back until a transform comes (`value` how much
    /// older \[s\], 0 when none came yet).
    TransformStopped = 16,
    /// base (a bridge to a robot that localizes itself): map -> odom is current again,
    /// commands go through (`value` how long it was missing \[s, the robot's clock\]).
    TransformResumed = 17,
}

impl StatusEvent {
    /// The event from its wire value, `None` when out of range.
    pub fn from_wire(value: u32) -> Option<Self> {
        Some(match value {
            0 => Self::Ready,
            1 => Self::Stopping,
            2 => Self::Error,
            3 => Self::Rejected,
            4 => Self::Planned,
            5 => Self::NoPath,
            6 => Self::Replanning,
            7 => Self::GoalReached,
            8 => Self::Blocked,
            9 => Self::Recovery,
            10 => Self::GaveUp,
            11 => Self::Parameter,
            12 => Self::OdometryStopped,
            13 => Self::OdometryResumed,
            14 => Self::Localization,
            15 => Self::Yielding,
            16 => Self::TransformStopped,
            17 => Self::TransformResumed,
            _ => return None,
        })
    }

    /// A lowercase name for logs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ready => "ready",
            Self::Stopping => "stopping",
            Self::Error => "error",
            Self::Rejected => "rejected",
            Self::Planned => "planned",
            Self::NoPath => "no_path",
            Self::Replanning => "replanning",
            Self::GoalReached => "goal_reached",
            Self::Blocked => "blocked",
            Self::Recovery => "recovery",
            Self::GaveUp => "gave_up",
            Self::Parameter => "parameter",
            Self::OdometryStopped => "odometry_stopped",
            Self::OdometryResumed => "odometry_resumed",
            Self::Localization => "localization",
            Self::Yielding => "yielding",
            Self::TransformStopped => "transform_stopped",
            Self::TransformResumed => "transform_resumed",
        }
    }
}

/// The recovery behaviours of a blocked local planner, in the order it tries them (the `code`
/// of a [`StatusEvent::Recovery`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum RecoveryKind {
    /// Stand still for a while: what blocks may move away.
    Wait = 0,
    /// Ask the global planner to forget the obstacles it saw around the robot and to replan.
    ClearAndReplan = 1,
    /// Back up a short way, when nothing is behind.
    BackUp = 2,
    /// Turn in place toward free space.
    Spin = 3,
}

impl RecoveryKind {
    /// Every kind, in the order they are tried.
    pub const ALL: [RecoveryKind; 4] = [Self::Wait, Self::ClearAndReplan, Self::BackUp, Self::Spin];

    /// The kind from its wire value, `None` when out of range.
    pub fn from_wire(value: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|k| *k as u32 == value)
    }

    /// A lowercase name for logs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Wait => "wait",
            Self::ClearAndReplan => "clear_and_replan",
            Self::BackUp => "back_up",
            Self::Spin => "spin",
        }
    }
}

/// Capacity of [`ParameterSet::name`] in bytes.
pub const PARAMETER_NAME_LEN: usize = 48;

/// The `parameter` topic: a request to change one numeric parameter of the local planner
/// while it runs (from a viewer); it answers on `status` (event `parameter`).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v10::ParameterSet")]
pub struct ParameterSet {
    /// Increments with every request from one sender.
    pub seq: u64,
    /// When it was sent [ns, monotonic].
    pub stamp_ns: u64,
    /// The new value, in the parameter's unit (as in the launch file).
    pub value: f64,
    /// The parameter's name in the `[local_planner]` table, UTF-8, NUL-padded.
    pub name: [u8; PARAMETER_NAME_LEN],
}

impl Default for ParameterSet {
    fn default() -> Self {
        Self {
            seq: 0,
            stamp_ns: 0,
            value: 0.0,
            name: [0; PARAMETER_NAME_LEN],
        }
    }
}

impl ParameterSet {
    /// A request; `None` when the name does not fit [`PARAMETER_NAME_LEN`] bytes.
    pub fn new(name: &str, value: f64) -> Option<Self> {
        let mut p = Self {
            value,
            ..Self::default()
        };
        p.name
            .get_mut(..name.len())?
            .copy_from_slice(name.as_bytes());
        Some(p)
    }

    /// The name up to the first NUL; `None` when it is not UTF-8.
    pub fn name(&self) -> Option<&str> {
        let end = self
            .name
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(self.name.len());
        std::str::from_utf8(&self.name[..end]).ok()
    }
}

/// Capacity of [`Status::text`] in bytes.
pub const STATUS_TEXT_LEN: usize = 192;

/// The `status` topic: per-process state and events, for the launcher and `topic echo`.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v10::Status")]
pub struct Status {
    /// Increments with every status message from one process.
    pub seq: u64,
    /// When it was sent [ns, monotonic].
    pub stamp_ns: u64,
    /// A number that goes with the event (see [`StatusEvent`]); 0 when none.
    pub value: f64,
    /// The sender's process id.
    pub pid: u32,
    /// A [`ProcessKind`] as `u32`.
    pub process: u32,
    /// A [`StatusEvent`] as `u32`.
    pub event: u32,
    /// An event-specific code; 0 when none.
    pub code: u32,
    /// UTF-8 text, NUL-padded; [`Status::text`] reads it.
    pub text: [u8; STATUS_TEXT_LEN],
    /// The base's time of the tick the event happened at \[ns\] (the odometry's
    /// `sim_time_ns`), so a report places it on the run's own clock; 0 when not known.
    pub sim_time_ns: u64,
}

impl Default for Status {
    fn default() -> Self {
        Self {
            seq: 0,
            stamp_ns: 0,
            value: 0.0,
            pid: 0,
            process: 0,
            event: 0,
            code: 0,
            text: [0; STATUS_TEXT_LEN],
            sim_time_ns: 0,
        }
    }
}

impl Status {
    /// A status message with its text truncated to [`STATUS_TEXT_LEN`] bytes on a character
    /// boundary.
    pub fn new(process: ProcessKind, event: StatusEvent, text: &str) -> Self {
        let mut status = Status {
            pid: std::process::id(),
            process: process as u32,
            event: event as u32,
            ..Status::default()
        };
        let mut end = text.len().min(STATUS_TEXT_LEN);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        status.text[..end].copy_from_slice(&text.as_bytes()[..end]);
        status
    }

    /// The same, happened at the tick of the base's time `sim_time_ns` \[ns\].
    pub fn at(self, sim_time_ns: u64) -> Self {
        Status {
            sim_time_ns,
            ..self
        }
    }

    /// The text up to the first NUL; invalid UTF-8 is replaced.
    pub fn text(&self) -> String {
        let end = self
            .text
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(STATUS_TEXT_LEN);
        String::from_utf8_lossy(&self.text[..end]).into_owned()
    }
}

super::layout!(ParameterSet, size = 72);
super::layout!(Status, size = 240, value @ 16, process @ 28, text @ 40, sim_time_ns @ 232);
