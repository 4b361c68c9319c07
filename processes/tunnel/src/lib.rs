//! zeronav's tunnel: carries a domain's topics to other domains (other hosts) over Zenoh,
//! with iceoryx2's own tunnel (`iceoryx2-link-tunnel` and its Zenoh carrier).
//!
//! - [`endpoints`]: the Zenoh session's configuration from the checked endpoints (peer mode,
//!   only those endpoints, no scouting).
//! - [`counting`]: the carrier wrapper that counts what crosses, measures the plan's delivery
//!   and gives late joiners on the far side a history topic's latest message.
//! - [`tunnel`]: the loop, woken by the link and by the crossing topics' notifications.
//! - [`bench`]: the `zenoh` case of `launch bench latency` (Zenoh pub/sub alone).

pub mod bench;
pub mod counting;
pub mod endpoints;
pub mod tunnel;
