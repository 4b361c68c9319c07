//! zeronav's tunnel: carries a domain's topics to other domains (other hosts) over Zenoh,
//! with iceoryx2's own tunnel (`iceoryx2-link-tunnel` and its Zenoh carrier).
//!
//! - [`endpoints`]: the Zenoh session's configuration from the checked endpoints (peer mode,
//!   only those endpoints, no scouting).
//! - [`counting`]: the carrier wrapper that counts what crosses, lets in only what may come in
//!   (the topics that cross into the domain, messages that pass the contract's checks),
//!   measures the plan's delivery and gives late joiners on the far side a history topic's
//!   latest message.
//! - [`tls`]: mutual TLS: the credentials, Zenoh's settings, the peers linked and under which
//!   certificate.
//! - [`refusals`]: the peers the TLS listener refused, from the link's warnings.
//! - [`certs`]: `certs`, a CA and a certificate per host.
//! - [`tunnel`]: the loop, woken by the link and by the crossing topics' notifications.
//! - [`bench`]: the `zenoh` case of `launch bench latency` (Zenoh pub/sub alone).

pub mod bench;
pub mod certs;
pub mod counting;
pub mod endpoints;
pub mod refusals;
pub mod tls;
pub mod tunnel;
