//! The contract's version, and what a process built for another version is told.
//!
//! Every payload's iceoryx2 type name carries the version (`zeronav::v10::CmdVel`), so
//! iceoryx2 refuses a service of another version by name before a byte is read with the wrong
//! layout; the IPC layer then reads the other side's type from the service's static
//! configuration and says which version each side speaks ([`ContractMismatch`]). Every event
//! service the stack creates carries the attribute [`VERSION_ATTRIBUTE`]: event services have
//! no payload type, so a base in any language can open one and read the stack's version
//! before it opens a data service (`examples/python-base/base.py` does).

/// The version of the contract this build speaks; `shared-types/CHANGELOG.md` lists every
/// version and what changed.
pub const CONTRACT_VERSION: u32 = 10;

/// The attribute key of the contract version on the stack's event services (value: the
/// version as decimal text, e.g. "6").
pub const VERSION_ATTRIBUTE: &str = "zeronav.contract";

/// Where the changes between versions are listed.
pub const CHANGELOG: &str = "shared-types/CHANGELOG.md";

/// The contract version a payload type name declares: `zeronav::v10::CmdVel` is 6;
/// `zeronav::CmdVel` (the names of v1 to v4 carried none) and foreign names are `None`.
pub fn version_of(type_name: &str) -> Option<u32> {
    let rest = type_name.strip_prefix("zeronav::v")?;
    let (digits, _) = rest.split_once("::")?;
    digits.parse().ok()
}

/// One side's payload type on a service: its iceoryx2 type name and size.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PayloadType {
    /// iceoryx2's type name, e.g. `zeronav::v10::CmdVel`.
    pub name: String,
    /// Its size in bytes.
    pub size: usize,
}

impl std::fmt::Display for PayloadType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (name, size) = (&self.name, self.size);
        match version_of(name) {
            Some(v) => write!(f, "contract v{v} ({name}, {size} bytes)"),
            None if name.starts_with("zeronav::") => write!(
                f,
                "a contract of v4 or earlier, whose type names carry no version ({name}, {size} bytes)"
            ),
            None => write!(f, "a type that is not zeronav's ({name}, {size} bytes)"),
        }
    }
}

/// A service whose existing ports speak another version of the contract than this process.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{service} speaks {theirs}; this process speaks {ours}: build both against the same \
     contract ({CHANGELOG} lists what changed between versions)"
)]
pub struct ContractMismatch {
    /// The service's full name.
    pub service: String,
    /// This process's payload type (for a slice topic, its header's).
    pub ours: PayloadType,
    /// The type the service was created with.
    pub theirs: PayloadType,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_version_is_read_from_a_type_name() {
        assert_eq!(version_of("zeronav::v5::CmdVel"), Some(5));
        assert_eq!(version_of("zeronav::v12::ScanHeader"), Some(12));
        assert_eq!(version_of("zeronav::CmdVel"), None);
        assert_eq!(version_of("zeronav::vx::CmdVel"), None);
        assert_eq!(version_of("f32"), None);
    }

    #[test]
    fn a_mismatch_names_both_versions_and_the_changelog() {
        let e = ContractMismatch {
            service: "zeronav/ns/cmd_vel".into(),
            ours: PayloadType {
                name: "zeronav::v10::CmdVel".into(),
                size: 88,
            },
            theirs: PayloadType {
                name: "zeronav::CmdVel".into(),
                size: 80,
            },
        };
        let text = e.to_string();
        for part in [
            "zeronav/ns/cmd_vel",
            "contract v10 (zeronav::v10::CmdVel, 88 bytes)",
            "v4 or earlier",
            "zeronav::CmdVel, 80 bytes",
            CHANGELOG,
        ] {
            assert!(text.contains(part), "{text:?} lacks {part:?}");
        }
    }
}
