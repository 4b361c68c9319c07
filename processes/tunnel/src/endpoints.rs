//! The Zenoh session of a tunnel, configured from its checked [`Endpoints`]: peer mode, only
//! these endpoints, no scouting of any kind.

use shared_types::ipc::Endpoints;

/// The Zenoh session's configuration: a peer with exactly these endpoints, multicast and
/// gossip scouting off (no traffic anywhere else), connecting in the background and retrying
/// every `retry_ms` at most (a peer that starts later, or restarts, is found).
pub fn zenoh_config(endpoints: &Endpoints, retry_ms: u64) -> Result<zenoh::Config, String> {
    endpoints.check().map_err(|e| e.to_string())?;
    let list = |v: &[String]| serde_json::to_string(v).expect("strings serialise");
    let mut config = zenoh::Config::default();
    let settings = [
        ("mode", "\"peer\"".to_string()),
        ("listen/endpoints", list(&endpoints.listen)),
        ("connect/endpoints", list(&endpoints.connect)),
        ("scouting/multicast/enabled", "false".into()),
        ("scouting/gossip/enabled", "false".into()),
        // a timeout other than 0 with exit_on_failure false connects in the background,
        // retrying (0 tries once); open() does not wait for it
        ("connect/timeout_ms", "-1".into()),
        ("connect/exit_on_failure", "false".into()),
        (
            "connect/retry",
            format!(
                "{{ period_init_ms: {}, period_max_ms: {retry_ms}, period_increase_factor: 2 }}",
                retry_ms.min(100)
            ),
        ),
        ("listen/exit_on_failure", "true".into()),
    ];
    for (key, value) in settings {
        config
            .insert_json5(key, &value)
            .map_err(|e| format!("zenoh configuration {key} = {value}: {e}"))?;
    }
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_session_has_the_endpoints_and_no_scouting() {
        let endpoints = Endpoints {
            listen: vec!["tcp/127.0.0.1:7447".into()],
            connect: vec!["tcp/127.0.0.1:7448".into()],
        };
        let config = zenoh_config(&endpoints, 500).unwrap();
        let json = |key: &str| config.get_json(key).unwrap();
        assert_eq!(json("mode"), "\"peer\"");
        assert_eq!(json("listen/endpoints"), "[\"tcp/127.0.0.1:7447\"]");
        assert_eq!(json("connect/endpoints"), "[\"tcp/127.0.0.1:7448\"]");
        assert_eq!(json("scouting/multicast/enabled"), "false");
        assert_eq!(json("scouting/gossip/enabled"), "false");
    }
}
