//! The bridge's parameters: the `[ros2_bridge]` table of a launch file, with ROS's defaults.

use serde::{Deserialize, Serialize};
use shared_types::messages::Pose2D;
use std::net::IpAddr;
use std::path::Path;

/// How a ROS topic delivers, as ROS 2's QoS presets name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reliability {
    /// Every message, resent until acknowledged (ROS's default).
    Reliable,
    /// The newest, never resent (ROS's sensor-data preset).
    BestEffort,
}

/// Where map -> odom comes from (REP-105).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "MapToOdomToml", into = "MapToOdomToml")]
pub enum MapToOdom {
    /// A fixed transform, `[x, y, yaw]` \[m, m, rad\]: the robot's odometry is taken as its
    /// pose on the map once composed with it (the bridge publishes it on `/tf`).
    Fixed([f64; 3]),
    /// `"tf"`: the robot localizes itself (its AMCL or slam_toolbox publishes map -> odom on
    /// `/tf`); the bridge reads it by the odometry's stamp and publishes it on `localization`
    /// (with `localization = "base"`).
    Tf,
}

/// [`MapToOdom`] as a launch file writes it.
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum MapToOdomToml {
    Fixed([f64; 3]),
    Name(String),
}

impl TryFrom<MapToOdomToml> for MapToOdom {
    type Error = String;

    fn try_from(value: MapToOdomToml) -> Result<Self, String> {
        match value {
            MapToOdomToml::Fixed(pose) => Ok(Self::Fixed(pose)),
            MapToOdomToml::Name(name) if name == "tf" => Ok(Self::Tf),
            MapToOdomToml::Name(name) => Err(format!(
                "map_to_odom = {name:?}: neither \"tf\" (from the robot's /tf) nor [x, y, yaw]"
            )),
        }
    }
}

impl From<MapToOdom> for MapToOdomToml {
    fn from(value: MapToOdom) -> Self {
        match value {
            MapToOdom::Fixed(pose) => Self::Fixed(pose),
            MapToOdom::Tf => Self::Name("tf".into()),
        }
    }
}

/// The `[ros2_bridge]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ros2BridgeConfig {
    /// ROS node name.
    pub node_name: String,
    /// The robot's odometry, `nav_msgs/msg/Odometry`.
    pub odom_topic: String,
    /// The robot's laser, `sensor_msgs/msg/LaserScan`.
    pub scan_topic: String,
    /// Commands to the robot, `geometry_msgs/msg/Twist` (or `TwistStamped`).
    pub cmd_vel_topic: String,
    /// The occupancy grid for RViz and Foxglove, `nav_msgs/msg/OccupancyGrid`.
    pub map_topic: String,
    /// The global plan, `nav_msgs/msg/Path`.
    pub plan_topic: String,
    /// Transforms, `tf2_msgs/msg/TFMessage` (map -> odom).
    pub tf_topic: String,
    /// Publish `TwistStamped` (Jazzy's diff_drive_controller default) instead of `Twist`.
    pub twist_stamped: bool,
    /// QoS of the odometry subscription.
    pub odom_qos: Reliability,
    /// QoS of the scan subscription.
    pub scan_qos: Reliability,
    /// QoS of the command publisher.
    pub cmd_vel_qos: Reliability,
    /// Frame names (REP-105).
    pub map_frame: String,
    pub odom_frame: String,
    pub base_frame: String,
    /// Where the odometry frame's origin is in the map frame: fixed, `[x, y, yaw]` \[m, m,
    /// rad\] (the robot's odometry (x, y, yaw) is at `map_to_odom` composed with it), or
    /// `"tf"`, the robot's own (see [`MapToOdom`]).
    pub map_to_odom: MapToOdom,
    /// With `map_to_odom = "tf"`: an odometry message this much newer than the newest map ->
    /// odom transform \[s, the robot's clock\] stops the robot (commanded zero, commands held
    /// back) until a transform comes again (Nav2's `transform_tolerance` default).
    pub tf_timeout: f64,
    /// Where the laser is mounted in base_link, `[x, y, yaw]` \[m, m, rad\].
    pub laser_pose: [f64; 3],
    /// Odometry missing for longer than this \[s\]: the robot is commanded zero and commands
    /// are held back until it returns (as ROS's diff_drive_controller times out commands).
    pub cmd_timeout: f64,
    /// Commands faster than this are refused \[m/s\]: the launch file's `robot.max_v` (the
    /// robot's limits live in `[robot]` alone; Table III by default).
    #[serde(skip)]
    pub max_v: f64,
    /// Commands turning faster than this are refused \[rad/s\]: `robot.max_w`.
    #[serde(skip)]
    pub max_w: f64,
    /// The local addresses DDS may use; `[]`: every interface. Loopback by default, for a
    /// robot whose driver runs on the same computer: a bridge talks to the network only when
    /// told to.
    pub networks: Vec<String>,
}

impl Default for Ros2BridgeConfig {
    fn default() -> Self {
        Self {
            node_name: "zeronav_bridge".into(),
            odom_topic: "/odom".into(),
            scan_topic: "/scan".into(),
            cmd_vel_topic: "/cmd_vel".into(),
            map_topic: "/map".into(),
            plan_topic: "/plan".into(),
            tf_topic: "/tf".into(),
            twist_stamped: false,
            odom_qos: Reliability::Reliable,
            scan_qos: Reliability::BestEffort,
            cmd_vel_qos: Reliability::Reliable,
            map_frame: "map".into(),
            odom_frame: "odom".into(),
            base_frame: "base_link".into(),
            map_to_odom: MapToOdom::Fixed([0.0; 3]),
            tf_timeout: 1.0,
            laser_pose: [0.0; 3],
            cmd_timeout: 0.5,
            max_v: table_iii_max_v(),
            max_w: table_iii_max_w(),
            networks: vec!["127.0.0.1".into()],
        }
    }
}

/// Table III's fastest forward speed \[m/s\], `robot.max_v`'s default.
fn table_iii_max_v() -> f64 {
    1.0
}

/// Table III's largest yaw rate (20 deg/s) \[rad/s\], `robot.max_w`'s default.
fn table_iii_max_w() -> f64 {
    20f64.to_radians()
}

/// A parameter the bridge cannot run with.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    #[error("{path}: ros2_bridge.{field} = {value}: {why}")]
    Field {
        path: String,
        field: &'static str,
        value: String,
        why: &'static str,
    },
    #[error("ROS_DOMAIN_ID={0}: not a domain id (0 to 232)")]
    DomainId(String),
}

/// The largest domain id ROS 2 accepts.
const MAX_DOMAIN_ID: u16 = 232;

impl Ros2BridgeConfig {
    /// Reads the `[ros2_bridge]` table of `path` (a launch file; its other tables are the
    /// launcher's), defaults where absent, and checks it.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Parse {
            path: name.clone(),
            message: e.to_string(),
        })?;
        /// The robot's limits, as the launcher reads `[robot]` (its other keys are the
        /// launcher's).
        #[derive(Deserialize)]
        struct Robot {
            #[serde(default = "table_iii_max_v")]
            max_v: f64,
            #[serde(default = "table_iii_max_w")]
            max_w: f64,
        }
        #[derive(Deserialize)]
        struct File {
            #[serde(default)]
            ros2_bridge: Option<toml::Table>,
            robot: Option<Robot>,
        }
        let parse = |message: String| ConfigError::Parse {
            path: name.clone(),
            message,
        };
        let f: File = toml::from_str(&text).map_err(|e| parse(e.to_string()))?;
        let table = f.ros2_bridge.unwrap_or_default();
        for limit in ["max_v", "max_w"] {
            if let Some(v) = table.get(limit) {
                return Err(parse(format!(
                    "ros2_bridge.{limit} = {v}: the robot's limits live in [robot] alone \
                     (write robot.{limit} = {v})"
                )));
            }
        }
        let mut config: Ros2BridgeConfig = table
            .try_into()
            .map_err(|e: toml::de::Error| parse(format!("[ros2_bridge]: {e}")))?;
        let robot = f.robot.unwrap_or(Robot {
            max_v: table_iii_max_v(),
            max_w: table_iii_max_w(),
        });
        (config.max_v, config.max_w) = (robot.max_v, robot.max_w);
        config.check(&name)?;
        Ok(config)
    }

    /// Checks every field; `path` names the file in errors.
    pub fn check(&self, path: &str) -> Result<(), ConfigError> {
        let field = |field, value: String, why| ConfigError::Field {
            path: path.to_string(),
            field,
            value,
            why,
        };
        for (name, topic) in [
            ("odom_topic", &self.odom_topic),
            ("scan_topic", &self.scan_topic),
            ("cmd_vel_topic", &self.cmd_vel_topic),
            ("map_topic", &self.map_topic),
            ("plan_topic", &self.plan_topic),
            ("tf_topic", &self.tf_topic),
        ] {
            if ros2_client::Name::parse(topic).is_err() {
                return Err(field(name, format!("{topic:?}"), "not a ROS topic name"));
            }
        }
        if ros2_client::NodeName::new("/", &self.node_name).is_err() {
            return Err(field(
                "node_name",
                format!("{:?}", self.node_name),
                "not a ROS node name",
            ));
        }
        for (name, frame) in [
            ("map_frame", &self.map_frame),
            ("odom_frame", &self.odom_frame),
            ("base_frame", &self.base_frame),
        ] {
            if frame.is_empty() {
                return Err(field(name, "\"\"".into(), "a frame needs a name"));
            }
        }
        let fixed = match &self.map_to_odom {
            MapToOdom::Fixed(pose) => pose,
            MapToOdom::Tf => &[0.0; 3],
        };
        for (name, pose) in [("map_to_odom", fixed), ("laser_pose", &self.laser_pose)] {
            if !pose.iter().all(|v| v.is_finite()) {
                return Err(field(
                    name,
                    format!("{pose:?}"),
                    "must be [x, y, yaw], finite",
                ));
            }
        }
        for (name, value) in [
            ("cmd_timeout", self.cmd_timeout),
            ("tf_timeout", self.tf_timeout),
            ("max_v", self.max_v),
            ("max_w", self.max_w),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(field(name, value.to_string(), "must be > 0"));
            }
        }
        for n in &self.networks {
            if n.parse::<IpAddr>().is_err() {
                return Err(field("networks", format!("{n:?}"), "not an IP address"));
            }
        }
        Ok(())
    }

    /// The fixed map -> odom transform; `None` when it comes from the robot's `/tf`.
    pub fn fixed_map_to_odom(&self) -> Option<Pose2D> {
        match self.map_to_odom {
            MapToOdom::Fixed([x, y, yaw]) => Some(Pose2D::new(x, y, yaw)),
            MapToOdom::Tf => None,
        }
    }

    /// The laser's pose in base_link.
    pub fn laser_pose(&self) -> Pose2D {
        let [x, y, yaw] = self.laser_pose;
        Pose2D::new(x, y, yaw)
    }

    /// The addresses DDS may use, `None` for every interface.
    pub fn networks(&self) -> Option<Vec<IpAddr>> {
        (!self.networks.is_empty()).then(|| {
            self.networks
                .iter()
                .filter_map(|n| n.parse().ok())
                .collect()
        })
    }
}

/// The DDS domain: `ROS_DOMAIN_ID` from the environment, as ROS reads it (0 when unset).
pub fn domain_id() -> Result<u16, ConfigError> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(v) if v.trim().is_empty() => Ok(0),
        Ok(v) => match v.trim().parse::<u16>() {
            Ok(id) if id <= MAX_DOMAIN_ID => Ok(id),
            _ => Err(ConfigError::DomainId(v)),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Result<Ros2BridgeConfig, ConfigError> {
        // a file of its own for each call: the tests run in parallel
        static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!(
            "zeronav-ros2-config-{}-{call}.toml",
            std::process::id()
        ));
        std::fs::write(&path, text).unwrap();
        let r = Ros2BridgeConfig::load(&path);
        let _ = std::fs::remove_file(&path);
        r
    }

    #[test]
    fn a_launch_file_without_the_table_gets_ros_defaults() {
        let c = load("map = \"paper\"\n[scenario]\nstart = [3.0, 3.0, 0.0]\n").unwrap();
        assert_eq!(c, Ros2BridgeConfig::default());
        assert_eq!(c.odom_topic, "/odom");
        assert_eq!(c.scan_qos, Reliability::BestEffort);
        assert_eq!(c.networks().unwrap(), vec![IpAddr::from([127, 0, 0, 1])]);
    }

    #[test]
    fn bad_fields_are_named() {
        let e = load("[ros2_bridge]\ncmd_vel_topic = \"//x\"\n").unwrap_err();
        assert!(e.to_string().contains("ros2_bridge.cmd_vel_topic"), "{e}");
        let e = load("[ros2_bridge]\ncmd_timeout = 0.0\n").unwrap_err();
        assert!(e.to_string().contains("cmd_timeout = 0"), "{e}");
        let e = load("[ros2_bridge]\nnetworks = [\"lo\"]\n").unwrap_err();
        assert!(e.to_string().contains("not an IP address"), "{e}");
        let e = load("[ros2_bridge]\nodom_qos = \"fast\"\n").unwrap_err();
        assert!(e.to_string().contains("odom_qos"), "{e}");
        let e = load("[ros2_bridge]\nlaser_offset = [0.1, 0.0, 0.0]\n").unwrap_err();
        assert!(e.to_string().contains("laser_offset"), "{e}");
    }

    #[test]
    fn map_to_odom_is_fixed_or_the_robot_s_own_from_tf() {
        let c = load("[ros2_bridge]\nmap_to_odom = [1.0, -2.0, 0.3]\n").unwrap();
        assert_eq!(c.fixed_map_to_odom(), Some(Pose2D::new(1.0, -2.0, 0.3)));
        let c = load("[ros2_bridge]\nmap_to_odom = \"tf\"\ntf_timeout = 0.4\n").unwrap();
        assert_eq!(
            (c.map_to_odom, c.fixed_map_to_odom()),
            (MapToOdom::Tf, None)
        );
        assert_eq!(c.tf_timeout, 0.4);
        // written back as it was read
        let text = toml::to_string(&c).unwrap();
        assert!(text.contains("map_to_odom = \"tf\""), "{text}");
        let e = load("[ros2_bridge]\nmap_to_odom = \"amcl\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("map_to_odom = \"amcl\"") && e.contains("\"tf\""),
            "{e}"
        );
        let e = load("[ros2_bridge]\nmap_to_odom = \"tf\"\ntf_timeout = -1.0\n").unwrap_err();
        assert!(e.to_string().contains("tf_timeout"), "{e}");
    }

    #[test]
    fn the_limits_commands_are_held_to_are_the_robot_s() {
        let c = load("[robot]\nradius = 0.3\nmax_v = 0.22\nmax_w = 2.84\n").unwrap();
        assert_eq!((c.max_v, c.max_w), (0.22, 2.84));
        // in the bridge's own table they are refused, naming where they belong
        let e = load("[ros2_bridge]\nmax_v = 2.0\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("ros2_bridge.max_v = 2.0") && e.contains("robot.max_v"),
            "{e}"
        );
    }
}
