//! The payloads on the wire: `#[repr(C)]`, no pointers, no heap, no `Drop`.
//!
//! Every type carries an explicit `#[type_name]` with the contract's version in it
//! (`zeronav::v10::CmdVel`, [`crate::contract`]), so a base written in C, C++ or Python that
//! declares the same layout and name connects to the same service (iceoryx2 compares both),
//! and a base built for another version of the contract is refused by name, never read with
//! the wrong layout. Fields are ordered 8-byte first and padded explicitly (`_reserved`), so
//! the layout is the same on every 64-bit target without relying on implicit padding. The
//! exact layout of each type is documented in `shared-types/README.md` and pinned by a
//! compile-time assertion next to the type.
//!
//! Units and frames follow ROS REP-103/105: metres, radians, seconds, right-handed frames, yaw
//! counter-clockwise from +x. Odometry and scan poses are in the base's odometry frame; goals,
//! plans, obstacles and the ground truth are in the map frame; `localization` carries the
//! map -> odom transform between the two ([`crate::frames`]). Stamps are nanoseconds of the system-wide monotonic
//! clock ([`crate::clock::monotonic_ns`]), so stamps from different processes compare.

mod localization;
mod map;
mod motion;
mod obstacles;
mod plan;
mod pose;
mod status;
mod truth;

pub use localization::*;
pub use map::*;
pub use motion::*;
pub use obstacles::*;
pub use plan::*;
pub use pose::*;
pub use status::*;
pub use truth::*;

/// Fails the build when a payload's size, or a field's offset, is not what the contract
/// (`shared-types/README.md`) documents: a C, C++ or Python base declares the same structs,
/// so a change here is a breaking change of the contract (a new version, see
/// `shared-types/CHANGELOG.md`).
macro_rules! layout {
    ($t:ty, size = $size:expr $(, $field:ident @ $offset:expr)* $(,)?) => {
        const _: () = {
            assert!(core::mem::size_of::<$t>() == $size, "size of a contract type");
            $(assert!(
                core::mem::offset_of!($t, $field) == $offset,
                "offset of a contract field"
            );)*
        };
    };
}
pub(crate) use layout;

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::align_of;

    /// Every payload's type name, as iceoryx2 compares it.
    fn type_name<T: iceoryx2::prelude::ZeroCopySend>() -> &'static str {
        // SAFETY: only reads the name; the layout guarantee it asks for is the one every
        // contract type gives (`#[repr(C)]`, pinned by the `layout!` assertions).
        unsafe { <T as iceoryx2::prelude::ZeroCopySend>::type_name() }
    }

    #[test]
    fn every_type_name_carries_the_contract_version() {
        let prefix = format!("zeronav::v{}::", crate::contract::CONTRACT_VERSION);
        let names = [
            type_name::<Pose2D>(),
            type_name::<Twist2D>(),
            type_name::<GridHeader>(),
            type_name::<Goal>(),
            type_name::<Odometry>(),
            type_name::<ScanHeader>(),
            type_name::<PlanHeader>(),
            type_name::<DwaWeights>(),
            type_name::<CmdVel>(),
            type_name::<CmdReceipt>(),
            type_name::<Status>(),
            type_name::<ObstaclesHeader>(),
            type_name::<TrackedObstacle>(),
            type_name::<TrajectoriesHeader>(),
            type_name::<Rollout>(),
            type_name::<ParameterSet>(),
            type_name::<LatencySummary>(),
            type_name::<SimTruth>(),
            type_name::<PoseEstimate>(),
            type_name::<InitialPose>(),
            type_name::<ParticlesHeader>(),
            type_name::<PlannedTick>(),
        ];
        for name in names {
            assert!(name.starts_with(&prefix), "{name} lacks {prefix}");
            assert_eq!(
                crate::contract::version_of(name),
                Some(crate::contract::CONTRACT_VERSION)
            );
        }
    }

    #[test]
    fn the_payloads_a_base_declares_are_8_byte_aligned() {
        for align in [
            align_of::<GridHeader>(),
            align_of::<Odometry>(),
            align_of::<CmdVel>(),
            align_of::<Status>(),
        ] {
            assert_eq!(align, 8);
        }
    }

    #[test]
    fn status_text_round_trips_and_truncates_on_char_boundary() {
        let s = Status::new(ProcessKind::MapServer, StatusEvent::Ready, "serving paper");
        assert_eq!(s.text(), "serving paper");
        let long = "é".repeat(100); // 200 bytes, 2 per char
        let s = Status::new(ProcessKind::Other, StatusEvent::Error, &long);
        assert_eq!(s.text(), "é".repeat(STATUS_TEXT_LEN / 2));
    }

    #[test]
    fn wire_enums_round_trip_and_reject_out_of_range() {
        for v in 0..4 {
            assert_eq!(PlanStatus::from_wire(v).unwrap() as u32, v);
        }
        assert_eq!(PlanStatus::from_wire(4), None);
        for v in 0..7 {
            assert_eq!(PlannerState::from_wire(v).unwrap() as u32, v);
        }
        assert_eq!(PlannerState::from_wire(7), None);
        for v in 0..7 {
            assert_eq!(ProcessKind::from_wire(v).unwrap() as u32, v);
        }
        assert_eq!(ProcessKind::from_wire(7), None);
        for v in 0..3 {
            assert_eq!(LocalizationState::from_wire(v).unwrap() as u32, v);
        }
        assert_eq!(LocalizationState::from_wire(3), None);
        for v in 0..18 {
            assert_eq!(StatusEvent::from_wire(v).unwrap() as u32, v);
        }
        assert_eq!(StatusEvent::from_wire(18), None);
        for v in 0..4 {
            assert_eq!(CollisionWith::from_wire(v).unwrap() as u32, v);
            assert_eq!(CollisionBlame::from_wire(v).unwrap() as u32, v);
        }
        assert_eq!(CollisionWith::from_wire(4), None);
        assert_eq!(CollisionBlame::from_wire(4), None);
        for v in 0..4 {
            assert_eq!(RecoveryKind::from_wire(v).unwrap() as u32, v);
        }
        assert_eq!(RecoveryKind::from_wire(4), None);
    }
}
