//! zeronav's own messages in a recording, byte for byte as they crossed shared memory, so a
//! replay can republish them and `--check` can rerun the local planner on them.
//!
//! Each topic is one MCAP channel `/zeronav/<topic>` with message encoding [`ENCODING`]. A
//! message is the payload's bytes (`#[repr(C)]`, little-endian, the layouts of
//! `shared-types/README.md`); for a slice topic, the header's bytes followed by the elements'.
//! The channel's schema is named after the iceoryx2 type name and its data says the layout.

use shared_types::topics::{
    bytes_of, bytes_of_slice, read_from_bytes, read_slice_from_bytes, AnyBitPattern,
};

/// Where zeronav's channels live in a recording.
pub const PREFIX: &str = "/zeronav/";
/// The message encoding of zeronav's channels.
pub const ENCODING: &str = "zeronav.repr_c";
/// The schema encoding of zeronav's channels: the data is a text naming the layout.
pub const SCHEMA_ENCODING: &str = "zeronav.layout";

/// One topic as it is recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordedTopic {
    /// The topic's name (`odom`).
    pub topic: &'static str,
    /// The iceoryx2 type name of the payload, or of the header for a slice topic.
    pub type_name: &'static str,
    /// The slice's element type, `None` for a fixed-size payload.
    pub element: Option<&'static str>,
}

impl RecordedTopic {
    /// The channel's topic in a recording.
    pub fn channel(&self) -> String {
        format!("{PREFIX}{}", self.topic)
    }

    /// The schema data: what a reader needs to decode the bytes.
    pub fn layout(&self) -> String {
        let of = match self.element {
            None => format!("one {}", self.type_name),
            Some(e) => format!("a {} followed by its slice of {e}", self.type_name),
        };
        format!(
            "{of}, #[repr(C)], little-endian, as laid out in zeronav's shared-types/README.md \
             (section Layouts)"
        )
    }
}

/// Every recorded topic.
pub const TOPICS: [RecordedTopic; 17] = [
    slice("map", "zeronav::v10::GridHeader", "i8"),
    fixed("goal", "zeronav::v10::Goal"),
    fixed("odom", "zeronav::v10::Odometry"),
    slice("scan", "zeronav::v10::ScanHeader", "f32"),
    slice("plan", "zeronav::v10::PlanHeader", "zeronav::v10::Pose2D"),
    slice(
        "raw_plan",
        "zeronav::v10::PlanHeader",
        "zeronav::v10::Pose2D",
    ),
    fixed("cmd_vel", "zeronav::v10::CmdVel"),
    fixed("cmd_receipt", "zeronav::v10::CmdReceipt"),
    fixed("status", "zeronav::v10::Status"),
    fixed("truth", "zeronav::v10::SimTruth"),
    slice(
        "obstacles",
        "zeronav::v10::ObstaclesHeader",
        "zeronav::v10::TrackedObstacle",
    ),
    slice(
        "trajectories",
        "zeronav::v10::TrajectoriesHeader",
        "zeronav::v10::Rollout",
    ),
    fixed("parameter", "zeronav::v10::ParameterSet"),
    fixed("localization", "zeronav::v10::PoseEstimate"),
    slice(
        "particles",
        "zeronav::v10::ParticlesHeader",
        "zeronav::v10::Pose2D",
    ),
    fixed("initial_pose", "zeronav::v10::InitialPose"),
    fixed("planned_tick", "zeronav::v10::PlannedTick"),
];

const fn fixed(topic: &'static str, type_name: &'static str) -> RecordedTopic {
    RecordedTopic {
        topic,
        type_name,
        element: None,
    }
}

const fn slice(
    topic: &'static str,
    type_name: &'static str,
    element: &'static str,
) -> RecordedTopic {
    RecordedTopic {
        topic,
        type_name,
        element: Some(element),
    }
}

/// The recorded topic of a channel name, `None` for the viewer's own channels.
pub fn topic_of_channel(channel: &str) -> Option<&'static RecordedTopic> {
    let name = channel.strip_prefix(PREFIX)?;
    TOPICS.iter().find(|t| t.topic == name)
}

/// The bytes of a fixed-size message.
pub fn encode_fixed<T: AnyBitPattern>(payload: &T) -> Vec<u8> {
    bytes_of(payload).to_vec()
}

/// The bytes of a slice message: its header, then its elements.
pub fn encode_slice<H: AnyBitPattern, E: AnyBitPattern>(header: &H, elements: &[E]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(size_of::<H>() + size_of_val(elements));
    bytes.extend_from_slice(bytes_of(header));
    bytes.extend_from_slice(bytes_of_slice(elements));
    bytes
}

/// Why recorded bytes could not be read back.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{channel}: a message of {len} bytes is not {what}")]
pub struct BadRecord {
    /// The channel.
    pub channel: String,
    /// Its length.
    pub len: usize,
    /// What it should have been.
    pub what: String,
}

/// A fixed-size message back from its bytes.
pub fn decode_fixed<T: AnyBitPattern>(channel: &str, bytes: &[u8]) -> Result<T, BadRecord> {
    if bytes.len() != size_of::<T>() {
        return Err(BadRecord {
            channel: channel.into(),
            len: bytes.len(),
            what: format!("{} bytes", size_of::<T>()),
        });
    }
    Ok(read_from_bytes(bytes).expect("the length was checked"))
}

/// A slice message back from its bytes.
pub fn decode_slice<H: AnyBitPattern, E: AnyBitPattern>(
    channel: &str,
    bytes: &[u8],
) -> Result<(H, Vec<E>), BadRecord> {
    let bad = || BadRecord {
        channel: channel.into(),
        len: bytes.len(),
        what: format!(
            "a {}-byte header and whole {}-byte elements",
            size_of::<H>(),
            size_of::<E>()
        ),
    };
    let header = read_from_bytes::<H>(bytes).ok_or_else(bad)?;
    let elements = read_slice_from_bytes::<E>(&bytes[size_of::<H>()..]).ok_or_else(bad)?;
    Ok((header, elements))
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::messages::{Odometry, Pose2D, ScanHeader};

    #[test]
    fn every_topic_of_the_stack_is_recorded_once() {
        for name in shared_types::topics::ALL {
            assert_eq!(
                TOPICS.iter().filter(|t| t.topic == name).count(),
                1,
                "{name}"
            );
        }
        assert_eq!(TOPICS.len(), shared_types::topics::ALL.len());
    }

    #[test]
    fn messages_round_trip_through_their_bytes() {
        let odom = Odometry {
            seq: 3,
            stamp_ns: 11,
            pose: Pose2D::new(1.0, 2.0, 0.5),
            ..Default::default()
        };
        let bytes = encode_fixed(&odom);
        assert_eq!(bytes.len(), 72);
        assert_eq!(
            decode_fixed::<Odometry>("/zeronav/odom", &bytes).unwrap(),
            odom
        );
        let header = ScanHeader {
            seq: 9,
            count: 3,
            ..Default::default()
        };
        let bytes = encode_slice(&header, &[1.0f32, 2.0, f32::INFINITY]);
        let (h, r) = decode_slice::<ScanHeader, f32>("/zeronav/scan", &bytes).unwrap();
        assert_eq!((h, r), (header, vec![1.0, 2.0, f32::INFINITY]));
    }

    #[test]
    fn a_short_or_ragged_record_is_refused_with_its_channel() {
        let e = decode_fixed::<Odometry>("/zeronav/odom", &[0; 71]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "/zeronav/odom: a message of 71 bytes is not 72 bytes"
        );
        assert!(decode_slice::<ScanHeader, f32>("/zeronav/scan", &[0; 66]).is_err());
        assert_eq!(topic_of_channel("/zeronav/scan").unwrap().topic, "scan");
        assert!(topic_of_channel("/scan").is_none());
    }
}
