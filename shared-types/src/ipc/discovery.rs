//! The live services of the stack, as `topic list` shows them.

use super::node::quiet_iceoryx2_logs;
use super::{Domain, IpcError, Svc};
use crate::topics;
use iceoryx2::prelude::CallbackProgression;
use iceoryx2::service::static_config::messaging_pattern::MessagingPattern as StaticPattern;

/// One live service of the stack, as `topic list` shows it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceEntry {
    /// The full service name (`zeronav/<ns>/<topic>`).
    pub name: String,
    /// "publish_subscribe" or "event".
    pub pattern: &'static str,
}

/// Lists the stack's live services of `domain`, in `namespace` or in every namespace.
pub fn list_services(
    domain: &Domain,
    namespace: Option<&str>,
) -> Result<Vec<ServiceEntry>, IpcError> {
    quiet_iceoryx2_logs();
    let prefix = match namespace {
        Some(ns) => format!("{}/{ns}/", topics::PREFIX),
        None => format!("{}/", topics::PREFIX),
    };
    let mut out = Vec::new();
    let config = domain.config()?;
    <Svc as iceoryx2::service::Service>::list(&config, |s| {
        let name = s.static_details.name().as_str().to_string();
        if name.starts_with(&prefix) {
            let pattern = match s.static_details.messaging_pattern() {
                StaticPattern::PublishSubscribe(_) => "publish_subscribe",
                StaticPattern::Event(_) => "event",
                _ => "other",
            };
            out.push(ServiceEntry { name, pattern });
        }
        CallbackProgression::Continue
    })
    .map_err(|e| IpcError::Receive {
        service: prefix.clone(),
        detail: format!("{e:?}"),
    })?;
    out.sort_by(|a, b| a.name.cmp(&b.name).then(a.pattern.cmp(b.pattern)));
    Ok(out)
}
