//! What can go wrong in the IPC layer. Bad messages are not errors: they are counted and
//! dropped by the subscriber that refused them.

use crate::topics;

/// What went wrong in the IPC layer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IpcError {
    /// The namespace is not a valid path segment.
    #[error(transparent)]
    Namespace(#[from] topics::InvalidNamespace),
    /// A node, service or port could not be created (iceoryx2's reason in `detail`).
    #[error("cannot create {what} for {service}: {detail}")]
    Create {
        /// What was being created ("node", "publisher", ...).
        what: &'static str,
        /// The service (or node) name.
        service: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// Loaning or sending a sample failed.
    #[error("cannot send on {service}: {detail}")]
    Send {
        /// The service name.
        service: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// Receiving failed (not a bad message: those are counted, not errors).
    #[error("cannot receive on {service}: {detail}")]
    Receive {
        /// The service name.
        service: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// A domain name (`ZERONAV_DOMAIN`, `--domain`) that is not one.
    #[error("domain {0:?} must be 1 to 32 characters of lowercase ASCII letters, digits or '-'")]
    InvalidDomain(String),
    /// A service speaks another version of the contract than this process.
    #[error(transparent)]
    Contract(#[from] crate::contract::ContractMismatch),
    /// Waiting for events failed.
    #[error("cannot wait for events: {0}")]
    Wait(String),
}

pub(crate) fn create_err(what: &'static str, service: &str, e: impl core::fmt::Debug) -> IpcError {
    IpcError::Create {
        what,
        service: service.to_string(),
        detail: format!("{e:?}"),
    }
}

/// A failed loan, send or notification on `service`, with iceoryx2's reason.
pub(crate) fn send_err(service: &str, e: impl core::fmt::Debug) -> IpcError {
    IpcError::Send {
        service: service.to_string(),
        detail: format!("{e:?}"),
    }
}

/// A failed wait on a listener, with iceoryx2's reason.
pub(crate) fn wait_err(e: impl core::fmt::Debug) -> IpcError {
    IpcError::Wait(format!("{e:?}"))
}
