//! Services left half-created by a process killed while creating them.
//!
//! iceoryx2 (0.10) creates a service's static config file owner-writable, writes it, syncs it
//! to disk and only then makes it read-only, which marks it complete. A creator killed inside
//! that window (as wide as the `fsync`) leaves a file that is never completed: every later
//! open waits `creation_timeout` and fails with `HangsInCreation`, and the dead-node cleanup
//! does not remove it. Such a file, still incomplete after the timeout, belongs to nobody
//! alive and is removed, so the service can be created again.

use super::Svc;
use iceoryx2::config::Config;
use iceoryx2::service::builder::event::{EventOpenError, EventOpenOrCreateError};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeCreateError, PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::messaging_pattern::MessagingPattern;
use iceoryx2::service::service_hash::ServiceHash;
use iceoryx2::service::service_name::ServiceName;
use std::os::unix::fs::PermissionsExt;

/// The mode iceoryx2 gives a static config file until it is complete (owner read-write).
const IN_CREATION_MODE: u32 = 0o600;

/// True when opening or creating a publish-subscribe service failed on a half-created one.
pub(super) fn pubsub_hangs(e: &PublishSubscribeOpenOrCreateError) -> bool {
    matches!(
        e,
        PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
            PublishSubscribeOpenError::HangsInCreation
        ) | PublishSubscribeOpenOrCreateError::PublishSubscribeCreateError(
            PublishSubscribeCreateError::HangsInCreation
        )
    )
}

/// True when opening or creating an event service failed on a half-created one.
pub(super) fn event_hangs(e: &EventOpenOrCreateError) -> bool {
    matches!(
        e,
        EventOpenOrCreateError::EventOpenError(EventOpenError::HangsInCreation)
    )
}

/// Removes the static config of `service` (`pattern`) if it is still in creation after the
/// configured `creation_timeout`; true when it did. Logs what it removed.
pub(super) fn remove_half_created(
    config: &Config,
    service: &ServiceName,
    pattern: MessagingPattern,
) -> bool {
    let path = static_config_path(config, service, pattern);
    let Ok(meta) = std::fs::metadata(&path) else {
        return false;
    };
    let in_creation = meta.permissions().mode() & 0o777 == IN_CREATION_MODE;
    let age = meta.modified().ok().and_then(|m| m.elapsed().ok());
    let abandoned = age.is_some_and(|age| age > config.global.creation_timeout);
    if !(in_creation && abandoned) || std::fs::remove_file(&path).is_err() {
        return false;
    }
    tracing::warn!(
        "removed {}: the half-created service {service} of a process killed while creating it",
        path.display()
    );
    true
}

/// Where iceoryx2 keeps the static config of `service`: `<service dir>/<prefix><hash><suffix>`.
fn static_config_path(
    config: &Config,
    service: &ServiceName,
    pattern: MessagingPattern,
) -> std::path::PathBuf {
    let hash = ServiceHash::new::<<Svc as iceoryx2::service::Service>::ServiceNameHasher>(
        service, pattern,
    );
    let global = &config.global;
    let file = format!(
        "{}{}{}",
        global.prefix,
        hash.as_str(),
        global.service.static_config_storage_suffix
    );
    std::path::Path::new(&global.service_dir().to_string()).join(file)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ipc::Node;
    use crate::topics::{self, OdomTopic, Topic};

    /// A file as a creator killed before completing it leaves: owner read-write, written
    /// `creation_timeout` ago.
    fn leave_half_created(config: &Config, service: &str, pattern: MessagingPattern) {
        let service = ServiceName::new(service).unwrap();
        let path = static_config_path(config, &service, pattern);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, format!("service_name = \"{service}\"\n")).unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(IN_CREATION_MODE)).unwrap();
        let past = std::time::SystemTime::now() - config.global.creation_timeout * 2;
        std::fs::File::options()
            .write(true)
            .open(&path)
            .unwrap()
            .set_modified(past)
            .unwrap();
    }

    #[test]
    fn a_topic_whose_services_a_killed_creator_left_half_made_opens_again() {
        let ns = format!("orphans-{}", std::process::id());
        let node = Node::new(&ns, "test").unwrap();
        let config = node.domain().config().unwrap();
        let data = topics::service_name(&ns, OdomTopic::NAME);
        leave_half_created(&config, &data, MessagingPattern::PublishSubscribe);
        leave_half_created(&config, &data, MessagingPattern::Event);
        let publisher = node.publisher::<OdomTopic>();
        assert!(publisher.is_ok(), "{publisher:?}");
        let data = ServiceName::new(&data).unwrap();
        let path = static_config_path(&config, &data, MessagingPattern::PublishSubscribe);
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_ne!(
            mode, IN_CREATION_MODE,
            "the service was created anew and completed"
        );
    }

    #[test]
    fn a_service_in_creation_for_less_than_the_timeout_is_left_alone() {
        let ns = format!("orphans-young-{}", std::process::id());
        let node = Node::new(&ns, "test").unwrap();
        let config = node.domain().config().unwrap();
        let service = ServiceName::new(&topics::service_name(&ns, OdomTopic::NAME)).unwrap();
        let path = static_config_path(&config, &service, MessagingPattern::Event);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, "").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(IN_CREATION_MODE)).unwrap();
        assert!(!remove_half_created(
            &config,
            &service,
            MessagingPattern::Event
        ));
        assert!(path.exists());
        std::fs::remove_file(&path).unwrap();
    }
}
