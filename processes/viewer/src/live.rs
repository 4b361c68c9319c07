//! What a Foxglove client does that the viewer answers: it subscribes (and is handed the
//! latest map, goal and plans, which are published once and would otherwise never reach a
//! client that connects later), and it sends a goal clicked in the 3D panel.
//!
//! The server advertises the client-publish capability; a client channel on `/goal` in JSON
//! (the 3D panel's "publish pose" as `geometry_msgs/PoseStamped`, a `foxglove.PoseInFrame`,
//! or plain `{"x": .., "y": .., "yaw": ..}`) becomes a zeronav goal once it is checked: in the
//! `map` frame, finite, on the map and on a free cell. The callback runs on the SDK's thread;
//! it only parses and hands the result to the viewer's loop, which publishes. The local
//! planner's parameters are listed and changed the same way ([`LocalPlannerParameters`]).

use foxglove::websocket::{
    AnyClient, ChannelView, Client, ClientChannel, GetParametersResponder, Parameter,
    ParameterHandler, ParameterValue, ServerListener, SetParametersResponder,
};
use foxglove::SinkId;
use local_planner::LocalPlannerConfig;
use serde_json::Value;
use shared_types::grid::{OccupancyGrid, FREE};
use shared_types::messages::Pose2D;
use std::sync::mpsc::{Receiver, Sender};
use std::sync::Mutex;

/// The topic a client publishes goals on.
pub const GOAL_TOPIC: &str = "/goal";

/// A goal as a client sent it: where, and whether the heading counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClientGoal {
    /// The pose in the map frame.
    pub pose: Pose2D,
    /// Whether the client gave an orientation.
    pub use_yaw: bool,
}

/// Reads a goal from a client message (JSON).
pub fn parse_goal(encoding: &str, payload: &[u8]) -> Result<ClientGoal, String> {
    if encoding != "json" {
        return Err(format!("encoding {encoding:?}: goals are taken in json"));
    }
    let v: Value = serde_json::from_slice(payload).map_err(|e| format!("not JSON: {e}"))?;
    let frame = v
        .get("header")
        .and_then(|h| h.get("frame_id"))
        .or_else(|| v.get("frame_id"))
        .and_then(Value::as_str)
        .unwrap_or("map");
    if !frame.is_empty() && frame != "map" {
        return Err(format!("frame_id {frame:?}: goals are in the map frame"));
    }
    let number = |o: &Value, k: &str| o.get(k).and_then(Value::as_f64);
    let (x, y, yaw) = match v.get("pose").and_then(|p| p.get("position")) {
        Some(position) => {
            let (x, y) = (number(position, "x"), number(position, "y"));
            let yaw = v["pose"].get("orientation").map(|q| {
                let (qx, qy, qz, qw) = (
                    number(q, "x").unwrap_or(0.0),
                    number(q, "y").unwrap_or(0.0),
                    number(q, "z").unwrap_or(0.0),
                    number(q, "w").unwrap_or(1.0),
                );
                // the quaternion's rotation about z (REP-103: yaw counter-clockwise from x)
                (2.0 * (qw * qz + qx * qy)).atan2(1.0 - 2.0 * (qy * qy + qz * qz))
            });
            (x, y, yaw)
        }
        None => (number(&v, "x"), number(&v, "y"), number(&v, "yaw")),
    };
    let (Some(x), Some(y)) = (x, y) else {
        return Err("no position: send pose.position.{x,y} or {x, y}".into());
    };
    let pose = Pose2D::new(x, y, yaw.unwrap_or(0.0));
    if !(pose.x.is_finite() && pose.y.is_finite() && pose.yaw.is_finite()) {
        return Err(format!("({x}, {y}, {}) is not finite", pose.yaw));
    }
    Ok(ClientGoal {
        pose,
        use_yaw: yaw.is_some(),
    })
}

/// Checks a goal against the map: on it, on a free cell.
pub fn check_on_map(goal: &ClientGoal, grid: Option<&OccupancyGrid>) -> Result<(), String> {
    let Some(grid) = grid else {
        return Err("no map yet".into());
    };
    let (x, y) = (goal.pose.x, goal.pose.y);
    match grid.info.world_to_cell(x, y) {
        None => Err(format!("({x:.2}, {y:.2}) is outside the map")),
        Some((c, r)) if grid.get(c, r) != FREE => {
            Err(format!("({x:.2}, {y:.2}) is not a free cell"))
        }
        Some(_) => Ok(()),
    }
}

/// What a client did, for the viewer's loop.
#[derive(Debug, Clone, PartialEq)]
pub enum ClientEvent {
    /// It sent a goal (or something that is not one, and why).
    Goal(Result<ClientGoal, String>),
    /// It subscribed to `topic`; `sink` reaches that client alone.
    Subscribed {
        /// The client's sink.
        sink: Option<SinkId>,
        /// The channel's topic.
        topic: String,
    },
    /// It changed a local planner parameter (checked): to publish on `parameter`.
    Parameter {
        /// The name in the `[local_planner]` table.
        name: String,
        /// The new value.
        value: f64,
    },
    /// It asked for something refused, and why (for `/log`).
    Refused(String),
}

/// Hands what clients do to the viewer's loop.
pub struct ClientListener {
    sender: Mutex<Sender<ClientEvent>>,
}

impl ClientListener {
    /// A listener and the receiving end the loop drains.
    pub fn new() -> (Self, Receiver<ClientEvent>) {
        let (sender, receiver) = std::sync::mpsc::channel();
        (
            Self {
                sender: Mutex::new(sender),
            },
            receiver,
        )
    }
}

impl ClientListener {
    fn send(&self, event: ClientEvent) {
        if let Ok(sender) = self.sender.lock() {
            let _ = sender.send(event);
        }
    }
}

impl ServerListener for ClientListener {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        self.send(ClientEvent::Subscribed {
            sink: client.sink_id(),
            topic: channel.topic().to_string(),
        });
    }

    fn on_message_data(&self, _client: Client, channel: &ClientChannel, payload: &[u8]) {
        let parsed = if channel.topic == GOAL_TOPIC {
            parse_goal(&channel.encoding, payload)
        } else {
            Err(format!(
                "{}: only {GOAL_TOPIC} is taken from clients",
                channel.topic
            ))
        };
        self.send(ClientEvent::Goal(parsed));
    }
}

/// The prefix of the local planner's parameters as Foxglove lists them (ROS 2's dotted form).
pub const PARAMETER_PREFIX: &str = "local_planner.";

/// The local planner's numeric parameters for Foxglove's parameters panel: read from the
/// run's configuration, changed by the same rules as a launch file's values (refused changes
/// leave everything as it was), and handed to the viewer's loop, which publishes them on
/// `parameter` for the local planner to apply at its next tick.
pub struct LocalPlannerParameters {
    config: Mutex<LocalPlannerConfig>,
    sender: Mutex<Sender<ClientEvent>>,
}

impl LocalPlannerParameters {
    /// Parameters starting from `config`, reporting changes through `listener`'s channel.
    pub fn new(config: LocalPlannerConfig, listener: &ClientListener) -> Self {
        let sender = listener
            .sender
            .lock()
            .map(|s| s.clone())
            .expect("the listener's lock is never poisoned");
        Self {
            config: Mutex::new(config),
            sender: Mutex::new(sender),
        }
    }

    fn listed(config: &LocalPlannerConfig, names: &[String]) -> Vec<Parameter> {
        config
            .numeric_parameters()
            .into_iter()
            .map(|(name, value)| (format!("{PARAMETER_PREFIX}{name}"), value))
            .filter(|(name, _)| names.is_empty() || names.contains(name))
            .map(|(name, value)| Parameter::float64(name, value))
            .collect()
    }

    /// Applies one requested change to `config`; the change to publish, or why not.
    pub fn change(config: &mut LocalPlannerConfig, p: &Parameter) -> Result<(String, f64), String> {
        let Some(name) = p.name.strip_prefix(PARAMETER_PREFIX) else {
            return Err(format!(
                "{}: only {PARAMETER_PREFIX}* parameters exist",
                p.name
            ));
        };
        let value = match &p.value {
            Some(ParameterValue::Float64(v)) => *v,
            Some(ParameterValue::Integer(v)) => *v as f64,
            other => return Err(format!("{}: {other:?} is not a number", p.name)),
        };
        *config = config
            .with_live_parameter(name, value)
            .map_err(|e| format!("{} = {value} refused: {e}", p.name))?;
        Ok((name.to_string(), value))
    }
}

impl ParameterHandler for LocalPlannerParameters {
    fn get(
        &self,
        _client: AnyClient,
        names: Vec<String>,
        _request_id: Option<String>,
        responder: GetParametersResponder,
    ) {
        let config = self.config.lock().expect("never poisoned").clone();
        responder.respond(Self::listed(&config, &names));
    }

    fn set(
        &self,
        _client: AnyClient,
        parameters: Vec<Parameter>,
        _request_id: Option<String>,
        responder: SetParametersResponder,
    ) {
        let mut config = self.config.lock().expect("never poisoned");
        let sender = self.sender.lock().expect("never poisoned");
        for p in &parameters {
            let event = match Self::change(&mut config, p) {
                Ok((name, value)) => ClientEvent::Parameter { name, value },
                Err(why) => ClientEvent::Refused(why),
            };
            let _ = sender.send(event);
        }
        let names: Vec<String> = parameters.into_iter().map(|p| p.name).collect();
        responder.respond(Self::listed(&config, &names));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pose_stamped_from_the_3d_panel_is_a_goal_with_its_heading() {
        let msg = br#"{"header":{"frame_id":"map","stamp":{"sec":1,"nsec":0}},
            "pose":{"position":{"x":28.0,"y":20.0,"z":0.0},
                    "orientation":{"x":0.0,"y":0.0,"z":0.7071067811865476,"w":0.7071067811865476}}}"#;
        let g = parse_goal("json", msg).unwrap();
        assert_eq!((g.pose.x, g.pose.y), (28.0, 20.0));
        assert!((g.pose.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(g.use_yaw);
    }

    #[test]
    fn a_plain_point_is_a_goal_without_heading() {
        let g = parse_goal("json", br#"{"x": 3.5, "y": 4}"#).unwrap();
        assert_eq!((g.pose.x, g.pose.y, g.use_yaw), (3.5, 4.0, false));
    }

    #[test]
    fn a_parameter_change_is_checked_as_a_launch_file_value() {
        let mut c = LocalPlannerConfig::default();
        let ok =
            LocalPlannerParameters::change(&mut c, &Parameter::float64("local_planner.max_v", 0.5));
        assert_eq!(ok, Ok(("max_v".into(), 0.5)));
        assert_eq!(c.max_v, 0.5);
        let bad = LocalPlannerParameters::change(
            &mut c,
            &Parameter::float64("local_planner.max_v", -1.0),
        );
        assert!(bad
            .unwrap_err()
            .contains("refused: max_v must be a finite number > 0"));
        assert_eq!(c.max_v, 0.5, "a refused change changes nothing");
        let nan = LocalPlannerParameters::change(
            &mut c,
            &Parameter::float64("local_planner.alpha", f64::NAN),
        );
        assert!(nan.unwrap_err().contains("alpha"), "NaN is refused");
        assert_eq!(
            c,
            LocalPlannerConfig {
                max_v: 0.5,
                ..Default::default()
            }
        );
        assert!(LocalPlannerParameters::change(&mut c, &Parameter::float64("max_v", 1.0)).is_err());
        let listed = LocalPlannerParameters::listed(&c, &[]);
        assert!(listed.iter().any(|p| p.name == "local_planner.alpha"));
    }

    #[test]
    fn bad_goals_are_refused_with_the_reason() {
        let frame = parse_goal(
            "json",
            br#"{"frame_id":"odom","pose":{"position":{"x":1,"y":1}}}"#,
        );
        assert!(frame.unwrap_err().contains("map frame"));
        assert!(parse_goal("json", b"{nope")
            .unwrap_err()
            .starts_with("not JSON"));
        assert!(parse_goal("json", br#"{"x": 1}"#)
            .unwrap_err()
            .contains("no position"));
        assert!(parse_goal("protobuf", b"").unwrap_err().contains("json"));
        let grid = shared_types::grid::paper();
        let outside = parse_goal("json", br#"{"x": 100, "y": 100}"#).unwrap();
        assert!(check_on_map(&outside, Some(&grid))
            .unwrap_err()
            .contains("outside"));
        let wall = parse_goal("json", br#"{"x": 0.0, "y": 0.0}"#).unwrap();
        assert!(check_on_map(&wall, Some(&grid))
            .unwrap_err()
            .contains("free"));
        let free = parse_goal("json", br#"{"x": 28, "y": 20}"#).unwrap();
        assert!(check_on_map(&free, Some(&grid)).is_ok());
        assert!(check_on_map(&free, None).is_err());
    }
}
