//! Telling which version of the contract a service speaks when iceoryx2 refuses to open it
//! ([`crate::contract`]), and marking the event services the stack creates with its version.

use super::{IpcError, Svc};
use crate::contract::{ContractMismatch, PayloadType, CONTRACT_VERSION, VERSION_ATTRIBUTE};
use iceoryx2::config::Config;
use iceoryx2::prelude::*;
use iceoryx2::service::attribute::{AttributeKey, AttributeValue, AttributeVerifier};
use iceoryx2::service::static_config::message_type_details::TypeDetail;

/// This process's payload type of a service: for a slice topic the header (its elements are
/// primitive types, whose names carry no version), else the payload.
pub(super) fn ours<P: ZeroCopySend, H: ZeroCopySend>(slice: bool) -> PayloadType {
    // SAFETY: `type_name` only reads the name; the layout guarantee it asks for is the one
    // every contract type gives (`#[repr(C)]`, pinned by `messages::layout!`).
    let (name, size) = unsafe {
        if slice {
            (<H as ZeroCopySend>::type_name(), core::mem::size_of::<H>())
        } else {
            (<P as ZeroCopySend>::type_name(), core::mem::size_of::<P>())
        }
    };
    PayloadType {
        name: name.to_string(),
        size,
    }
}

fn payload_type(detail: &TypeDetail) -> PayloadType {
    PayloadType {
        name: detail.type_name().to_string(),
        size: detail.size(),
    }
}

/// When the publish-subscribe service `service` exists with another payload (or header) type
/// than `ours`, the mismatch; `None` when it does not exist or its type is ours (the refusal
/// had another reason, such as a QoS of another version).
pub(super) fn mismatch(
    config: &Config,
    service: &ServiceName,
    name: &str,
    ours: &PayloadType,
    slice: bool,
) -> Option<IpcError> {
    let details = <Svc as iceoryx2::service::Service>::details(
        service,
        config,
        MessagingPattern::PublishSubscribe,
    )
    .ok()??;
    let types = details
        .static_details
        .publish_subscribe()
        .message_type_details();
    let theirs = payload_type(if slice {
        &types.user_header
    } else {
        &types.payload
    });
    (theirs != *ours).then(|| {
        IpcError::Contract(ContractMismatch {
            service: name.to_string(),
            ours: ours.clone(),
            theirs,
        })
    })
}

/// What an event service of the stack is opened or created with: the contract version,
/// required when opening and defined when creating (iceoryx2 makes the requirement the
/// attributes of a service it creates).
pub(super) fn event_attributes() -> AttributeVerifier {
    let key = AttributeKey::try_from(VERSION_ATTRIBUTE).expect("a short ASCII key");
    let value =
        AttributeValue::try_from(CONTRACT_VERSION.to_string().as_str()).expect("a short value");
    AttributeVerifier::new()
        .require(&key, &value)
        .expect("one attribute fits")
}
