//! [`Counting`]: a carrier that counts what crosses it, measures the plan's delivery, and
//! hands a history topic's latest message to peers that join late.
//!
//! It wraps the Zenoh carrier and adds no copy of its own to the data path beyond the one the
//! network needs: a frame of a history topic is kept (the last one sent) so a peer whose
//! subscriber joined after it crossed can be given it again ([`Traffic::resend`]). iceoryx2
//! hands history to a subscriber only when its publisher next sends, and the mirror's
//! publisher on the far side sends only what crosses: without the resend, a local planner
//! that starts after the map crossed would wait for a map that never comes.
//!
//! A stream given a rate limit ([`Traffic::limit_rate`]) crosses at most that often, each time
//! its newest message: the frames the link hands over in between replace one another, and
//! the newest goes at the first propagation after the period.
//!
//! What comes in is checked, not trusted ([`Traffic::let_in`]): a message reaches this domain
//! only on a topic that crosses into it, and only when it passes the contract's checks; a
//! service a peer offers that does not cross is never bridged. Everything refused is counted
//! and logged with the identities of the peers linked.

use crate::tls::LinkedPeer;
use iceoryx2_bb_elementary::generation::Generation;
use iceoryx2_link_backend::service_description::{ServiceDescriptor, ServiceTypes};
use iceoryx2_link_backend::AllowList;
use iceoryx2_link_backend::{Reactive, WakeHandle};
use iceoryx2_link_carrier::{Announcement, Carrier, Channel, Frame, Offer, PeerId};
use shared_types::clock::monotonic_ns;
use shared_types::messages::PlanHeader;
use shared_types::topics::{check_frame, read_from_bytes, PlanTopic, Topic};
use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// What crossed one direction of one topic.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Flow {
    /// Frames (messages, or notifications of an event service).
    pub messages: u64,
    /// Their bytes (user header and payload).
    pub bytes: u64,
}

impl Flow {
    fn add(&mut self, bytes: usize) {
        self.messages += 1;
        self.bytes += bytes as u64;
    }
}

/// One service's traffic.
#[derive(Debug, Default)]
pub struct ServiceTraffic {
    /// Sent to the peers.
    pub sent: Flow,
    /// Received from them.
    pub received: Flow,
    /// The last frame sent, for a history topic (`None` for the others): its header's
    /// length and its bytes, header then payload.
    last: Option<(usize, Vec<u8>)>,
    keeps_last: bool,
    resend: bool,
    /// How many times the last frame was sent again for a late joiner.
    pub resent: u64,
    /// A stream that crosses at a limited rate.
    limit: Option<RateLimit>,
    /// Messages replaced by a newer one before they could cross (a rate-limited stream).
    pub coalesced: u64,
}

/// A stream's rate limit: the least time between two frames sent, the newest frame not yet
/// sent (its header's length and its bytes), and when the last one went.
#[derive(Debug)]
struct RateLimit {
    period: Duration,
    pending: Option<(usize, Vec<u8>)>,
    last_sent: Option<Instant>,
}

impl RateLimit {
    /// The pending frame, taken, when the period since the last one has passed.
    fn take_due(&mut self, now: Instant) -> Option<(usize, Vec<u8>)> {
        if self.last_sent.is_some_and(|t| now < t + self.period) {
            return None;
        }
        let due = self.pending.take()?;
        self.last_sent = Some(now);
        Some(due)
    }
}

/// Everything the tunnel counted, shared between the carrier and the tunnel's loop.
#[derive(Debug, Default)]
pub struct TrafficLog {
    /// By full service name; publish-subscribe services only (the notifications that follow
    /// each message are counted apart in `notifications`).
    pub services: BTreeMap<String, ServiceTraffic>,
    /// Event frames (notifications) both ways.
    pub notifications: Flow,
    /// The plan's delivery across the tunnel: from its stamp (the global planner's send) to
    /// its arrival here [ns]. Meaningful when both sides share the monotonic clock (one
    /// machine); across hosts the stamps of one host mean nothing on the other.
    pub plan_delivery_ns: Vec<u64>,
    /// The newest plan's `seq` measured: a plan sent again for a late joiner is not
    /// delivered anew.
    last_plan_seq: Option<u64>,
    /// Every peer whose offers were ever listed: a new one (a peer that started, or
    /// restarted) has missed what crossed before it subscribed.
    pub peers: BTreeSet<PeerId>,
    /// The services a message arrived on since the tunnel last took this set.
    pub arrived: BTreeSet<String>,
    /// The services that cross (bridged by the link); `None`: every one offered.
    crossing: Option<AllowList>,
    /// The services whose messages are let in from the peers; `None`: every crossing one.
    inbound: Option<BTreeSet<String>>,
    /// What came in and was not let in, by service.
    pub refused: BTreeMap<String, RefusedMessages>,
    /// The services peers offered that do not cross (never bridged), each once, by peer.
    pub refused_offers: BTreeSet<(PeerId, String)>,
    /// Every peer linked so far, by id, as last listed.
    pub linked: BTreeMap<PeerId, LinkedPeer>,
}

/// The messages of one service that were not let in.
#[derive(Debug, Default, Clone)]
pub struct RefusedMessages {
    /// How many.
    pub messages: u64,
    /// Why the last one was refused.
    pub last_reason: String,
    last_logged: Option<Instant>,
}

/// How often one service's refused messages are logged.
const REFUSAL_LOG_PERIOD: Duration = Duration::from_secs(5);

impl TrafficLog {
    /// The peers linked now or before, for a log line: `server (0a1b...)`.
    fn peer_names(&self) -> String {
        if self.linked.is_empty() {
            return "no peer listed yet".into();
        }
        let names: Vec<String> = self.linked.values().map(peer_name).collect();
        names.join(", ")
    }
}

/// A peer as the log names it: its certificate's name and its id.
fn peer_name(p: &LinkedPeer) -> String {
    match &p.identity {
        Some(name) => format!("{name} ({})", p.id),
        None => format!("{} ({}, unauthenticated)", p.id, p.address),
    }
}

/// The shared handle on a [`TrafficLog`].
#[derive(Debug, Clone, Default)]
pub struct Traffic(Arc<Mutex<TrafficLog>>);

impl Traffic {
    /// Locks the log (a poisoned lock still holds valid counters).
    pub fn lock(&self) -> MutexGuard<'_, TrafficLog> {
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Keeps the last frame sent on `service` so it can be sent again.
    pub fn keep_last(&self, service: &str) {
        self.lock()
            .services
            .entry(service.to_string())
            .or_default()
            .keeps_last = true;
    }

    /// Lets `service` cross at most once per `period`, its newest message each time.
    pub fn limit_rate(&self, service: &str, period: Duration) {
        self.lock()
            .services
            .entry(service.to_string())
            .or_default()
            .limit = Some(RateLimit {
            period,
            pending: None,
            last_sent: None,
        });
    }

    /// When the tunnel, which is not woken by the rate-limited streams' messages, next looks
    /// for them: when one may next cross, or (none sent within its period: a stream that
    /// only arrives here, or one whose publisher is quiet) a period from `now`. Always after
    /// `now`; `None` without rate-limited streams.
    pub fn next_crossing(&self, now: Instant) -> Option<Instant> {
        self.lock()
            .services
            .values()
            .filter_map(|s| s.limit.as_ref())
            .map(|l| match l.last_sent {
                Some(t) if t + l.period > now => t + l.period,
                _ => now + l.period,
            })
            .min()
    }

    /// Whether `service` crosses at a limited rate.
    pub fn is_rate_limited(&self, service: &str) -> bool {
        self.lock()
            .services
            .get(service)
            .is_some_and(|s| s.limit.is_some())
    }

    /// Bridges only the services `crossing` admits; lets messages in only on `inbound` (full
    /// service names). Until called, everything offered crosses and comes in.
    pub fn restrict(&self, crossing: AllowList, inbound: BTreeSet<String>) {
        let mut log = self.lock();
        log.crossing = Some(crossing);
        log.inbound = Some(inbound);
    }

    /// Takes note of the peers Zenoh lists as linked now.
    pub fn note_linked(&self, peers: Vec<LinkedPeer>) {
        let mut log = self.lock();
        for p in peers {
            log.linked.insert(p.id, p);
        }
    }

    /// Whether messages that arrive on `service` may come in at all (it crosses into this
    /// domain), as [`Traffic::restrict`] said; a channel asks once, when it opens.
    pub fn lets_in(&self, service: &str) -> bool {
        self.lock()
            .inbound
            .as_ref()
            .is_none_or(|i| i.contains(service))
    }

    /// Whether a message that arrived on `service` (a `topic`'s, whose frames have a
    /// `header_len`-byte user header; `inbound` what [`Traffic::lets_in`] said of it) may be
    /// published in this domain: `Err` with why not, counted and logged.
    pub fn let_in(
        &self,
        service: &str,
        topic: &str,
        inbound: bool,
        header_len: usize,
        bytes: &[u8],
    ) -> Result<(), String> {
        let checked = if !inbound {
            Err(format!(
                "{topic} does not cross into this domain (it is sent from here)"
            ))
        } else if bytes.len() < header_len {
            Err(format!(
                "{topic}: {} bytes cannot hold its {header_len}-byte header",
                bytes.len()
            ))
        } else {
            let (header, payload) = bytes.split_at(header_len);
            check_frame(topic, header, payload).map_err(|e| e.to_string())
        };
        let Err(reason) = checked else {
            return Ok(());
        };
        let mut log = self.lock();
        let peers = log.peer_names();
        let r = log.refused.entry(service.to_string()).or_default();
        r.messages += 1;
        r.last_reason.clone_from(&reason);
        if r.last_logged
            .is_none_or(|t| t.elapsed() >= REFUSAL_LOG_PERIOD)
        {
            r.last_logged = Some(Instant::now());
            tracing::warn!(
                "refused a message from the peers ({peers}): {reason} ({} refused on {topic})",
                r.messages
            );
        }
        Err(reason)
    }

    /// Sends `service`'s last frame again at the next propagation, if one was sent.
    pub fn resend(&self, service: &str) {
        if let Some(s) = self.lock().services.get_mut(service) {
            s.resend = s.last.is_some();
        }
    }
}

/// A carrier that counts what crosses it (see the module's documentation).
pub struct Counting<C: Carrier> {
    inner: C,
    traffic: Traffic,
}

impl<C: Carrier> Counting<C> {
    /// Wraps `inner`, counting into `traffic`.
    pub fn new(inner: C, traffic: Traffic) -> Self {
        Self { inner, traffic }
    }
}

impl<C: Carrier> Carrier for Counting<C> {
    type AnnouncementError = C::AnnouncementError;
    type ListError = C::ListError;
    type ChannelError = C::ChannelError;
    type Channel = CountingChannel<C::Channel>;

    fn announce(&mut self, announcement: Announcement) -> Result<(), Self::AnnouncementError> {
        self.inner.announce(announcement)
    }

    fn generation(&self) -> Generation {
        self.inner.generation()
    }

    fn offers(&self, callback: &mut dyn FnMut(Offer)) -> Result<(), Self::ListError> {
        let mut peers = Vec::new();
        let mut not_crossing = Vec::new();
        let crossing = self.traffic.lock().crossing.clone();
        let listed = self.inner.offers(&mut |offer| {
            peers.push(offer.peer);
            let name = offer.descriptor.name.as_str();
            if crossing.as_ref().is_some_and(|c| !c.admits(name)) {
                not_crossing.push((offer.peer, name.to_string()));
            }
            callback(offer)
        });
        let mut log = self.traffic.lock();
        log.peers.extend(peers);
        for offer in not_crossing {
            if !log.refused_offers.contains(&offer) {
                let peer = log
                    .linked
                    .get(&offer.0)
                    .map(peer_name)
                    .unwrap_or_else(|| offer.0.to_string());
                tracing::warn!(
                    "peer {peer} offers {}, which does not cross here: not bridged",
                    offer.1
                );
                log.refused_offers.insert(offer);
            }
        }
        listed
    }

    fn open_channel(
        &mut self,
        descriptor: &ServiceDescriptor,
    ) -> Result<Self::Channel, Self::ChannelError> {
        let inner = self.inner.open_channel(descriptor)?;
        let service = descriptor.name.as_str().to_string();
        let kind = match &descriptor.types {
            ServiceTypes::Event => Kind::Event,
            ServiceTypes::PublishSubscribe(types) => {
                let is_plan = service.ends_with(&format!("/{}", PlanTopic::NAME));
                Kind::Data {
                    header_len: types.user_header.size,
                    is_plan,
                    inbound: self.traffic.lets_in(&service),
                }
            }
        };
        if kind != Kind::Event {
            self.traffic
                .lock()
                .services
                .entry(service.clone())
                .or_default();
        }
        // `zeronav/NAMESPACE/TOPIC`
        let topic = service.rsplit('/').next().unwrap_or_default().to_string();
        Ok(CountingChannel {
            inner,
            service,
            topic,
            kind,
            traffic: self.traffic.clone(),
        })
    }
}

impl<C: Carrier + Reactive> Reactive for Counting<C> {
    fn attach(&mut self, wake: WakeHandle) {
        self.inner.attach(wake);
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// An event service's notifications (no data: they wake subscribers).
    Event,
    /// A publish-subscribe service: the size of its frames' user header, whether it is the
    /// plan's, and whether its messages may come in (it crosses into this domain).
    Data {
        header_len: usize,
        is_plan: bool,
        inbound: bool,
    },
}

/// One service's channel, counted.
pub struct CountingChannel<H: Channel> {
    inner: H,
    service: String,
    /// The topic of a data channel (the service name's last part).
    topic: String,
    kind: Kind,
    traffic: Traffic,
}

impl<H: Channel> CountingChannel<H> {
    /// The frame to send again, taken from the log, when a resend is due.
    fn due_resend(&self) -> Option<(usize, Vec<u8>)> {
        let mut log = self.traffic.lock();
        let s = log.services.get_mut(&self.service)?;
        if !s.resend {
            return None;
        }
        s.resend = false;
        s.last.clone()
    }

    /// A rate-limited stream's newest frame, taken from the log, when its period has passed.
    fn due_limited(&self) -> Option<(usize, Vec<u8>)> {
        let mut log = self.traffic.lock();
        let s = log.services.get_mut(&self.service)?;
        s.limit.as_mut()?.take_due(Instant::now())
    }

    /// Sends a frame kept in the log (`header_len` bytes of header, then the payload) and
    /// counts it.
    fn send_kept(&mut self, header_len: usize, frame: &[u8], resent: bool) -> Result<(), H::Error> {
        let (header, payload) = frame.split_at(header_len);
        self.inner.send(Frame { header, payload })?;
        let mut log = self.traffic.lock();
        let s = log.services.entry(self.service.clone()).or_default();
        s.sent.add(frame.len());
        if resent {
            s.resent += 1;
        } else if s.keeps_last {
            s.last = Some((header_len, frame.to_vec()));
        }
        Ok(())
    }
}

impl<H: Channel> Channel for CountingChannel<H> {
    type Error = H::Error;

    fn send(&mut self, frame: Frame<'_>) -> Result<(), Self::Error> {
        let bytes = frame.header.len() + frame.payload.len();
        let (header, payload) = (frame.header, frame.payload);
        if self.kind != Kind::Event {
            // a rate-limited stream's frame waits (replacing an older one) for `receive`,
            // which the link calls right after handing over what it had
            let mut log = self.traffic.lock();
            if let Some(s) = log.services.get_mut(&self.service) {
                if let Some(limit) = s.limit.as_mut() {
                    let replaced = limit
                        .pending
                        .replace((header.len(), [header, payload].concat()));
                    s.coalesced += u64::from(replaced.is_some());
                    return Ok(());
                }
            }
        }
        self.inner.send(Frame { header, payload })?;
        let mut log = self.traffic.lock();
        match self.kind {
            Kind::Event => log.notifications.add(bytes),
            Kind::Data { .. } => {
                let s = log.services.entry(self.service.clone()).or_default();
                s.sent.add(bytes);
                if s.keeps_last {
                    s.last = Some((header.len(), [header, payload].concat()));
                }
            }
        }
        Ok(())
    }

    fn receive<R>(&mut self, on_frame: impl FnOnce(&[u8]) -> R) -> Result<Option<R>, Self::Error> {
        if let Some((header_len, last)) = self.due_resend() {
            self.send_kept(header_len, &last, true)?;
        }
        if let Some((header_len, newest)) = self.due_limited() {
            self.send_kept(header_len, &newest, false)?;
        }
        let (kind, traffic, service, topic) =
            (self.kind, &self.traffic, &self.service, &self.topic);
        // a refused frame is dropped and the next one taken, until one is let in or none is
        // left
        let mut on_frame = Some(on_frame);
        loop {
            let taken = self.inner.receive(|bytes| {
                if let Kind::Data {
                    header_len,
                    inbound,
                    ..
                } = kind
                {
                    if traffic
                        .let_in(service, topic, inbound, header_len, bytes)
                        .is_err()
                    {
                        return None;
                    }
                }
                let mut log = traffic.lock();
                match kind {
                    Kind::Event => log.notifications.add(bytes.len()),
                    Kind::Data {
                        header_len,
                        is_plan,
                        ..
                    } => {
                        if let Some(h) =
                            is_plan.then(|| plan_header_of(bytes, header_len)).flatten()
                        {
                            if log.last_plan_seq.is_none_or(|seen| h.seq > seen) {
                                log.last_plan_seq = Some(h.seq);
                                let delivery = monotonic_ns().saturating_sub(h.stamp_ns);
                                log.plan_delivery_ns.push(delivery);
                            }
                        }
                        let s = log.services.entry(service.clone()).or_default();
                        s.received.add(bytes.len());
                        log.arrived.insert(service.clone());
                    }
                }
                drop(log);
                on_frame.take().map(|f| f(bytes))
            })?;
            match taken {
                None => return Ok(None),
                Some(Some(r)) => return Ok(Some(r)),
                Some(None) => continue,
            }
        }
    }
}

/// The header of a plan frame whose user header is `header_len` bytes.
fn plan_header_of(frame: &[u8], header_len: usize) -> Option<PlanHeader> {
    if header_len != size_of::<PlanHeader>() || frame.len() < header_len {
        return None;
    }
    read_from_bytes::<PlanHeader>(&frame[..header_len])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A channel that keeps what it is asked to send and hands over the frames it was given,
    /// one per `receive`.
    #[derive(Default)]
    struct Recorder {
        sent: Vec<Vec<u8>>,
        incoming: std::collections::VecDeque<Vec<u8>>,
    }

    impl Channel for Recorder {
        type Error = std::io::Error;
        fn send(&mut self, frame: Frame<'_>) -> Result<(), Self::Error> {
            self.sent.push(frame.to_bytes());
            Ok(())
        }
        fn receive<R>(&mut self, f: impl FnOnce(&[u8]) -> R) -> Result<Option<R>, Self::Error> {
            Ok(self.incoming.pop_front().map(|b| f(&b)))
        }
    }

    /// A data channel of `service` (no user header) over a [`Recorder`] holding `incoming`.
    fn channel_with(
        traffic: &Traffic,
        service: &str,
        incoming: Vec<Vec<u8>>,
    ) -> CountingChannel<Recorder> {
        traffic.lock().services.entry(service.into()).or_default();
        CountingChannel {
            inner: Recorder {
                sent: Vec::new(),
                incoming: incoming.into(),
            },
            service: service.into(),
            topic: service.rsplit('/').next().unwrap().into(),
            kind: Kind::Data {
                header_len: 0,
                is_plan: false,
                inbound: traffic.lets_in(service),
            },
            traffic: traffic.clone(),
        }
    }

    fn channel(traffic: &Traffic, service: &str) -> CountingChannel<Recorder> {
        channel_with(traffic, service, Vec::new())
    }

    fn send(c: &mut CountingChannel<Recorder>, byte: u8) {
        c.send(Frame {
            header: &[],
            payload: &[byte; 3],
        })
        .unwrap();
    }

    fn propagate_end(c: &mut CountingChannel<Recorder>) {
        assert!(c.receive(|_| ()).unwrap().is_none());
    }

    #[test]
    fn a_rate_limited_stream_sends_its_newest_frame_once_per_period() {
        let traffic = Traffic::default();
        traffic.limit_rate("odom", Duration::from_secs(3600));
        let mut c = channel(&traffic, "odom");
        assert!(traffic.is_rate_limited("odom"));
        // nothing sent yet (or only received here): a look a period later, never a busy loop
        let now = Instant::now();
        assert_eq!(
            traffic.next_crossing(now),
            Some(now + Duration::from_secs(3600))
        );
        // what one propagation hands over: only the newest crosses, after the last
        for b in [1, 2, 3] {
            send(&mut c, b);
        }
        assert!(
            c.inner.sent.is_empty(),
            "nothing crosses before the link is done"
        );
        propagate_end(&mut c);
        assert_eq!(c.inner.sent, vec![vec![3; 3]]);
        // within the period the next one waits, however often the link propagates
        send(&mut c, 4);
        propagate_end(&mut c);
        propagate_end(&mut c);
        assert_eq!(c.inner.sent.len(), 1);
        let now = Instant::now();
        let next = traffic.next_crossing(now).expect("a rate-limited stream");
        assert!(
            next > now && next < now + Duration::from_secs(3600),
            "{next:?}"
        );
        let log = traffic.lock();
        let s = &log.services["odom"];
        assert_eq!((s.sent.messages, s.sent.bytes, s.coalesced), (1, 3, 2));
    }

    #[test]
    fn a_rate_limit_lets_the_pending_frame_go_once_its_period_passed() {
        let t0 = Instant::now();
        let mut limit = RateLimit {
            period: Duration::from_millis(100),
            pending: Some((0, vec![7])),
            last_sent: Some(t0),
        };
        assert_eq!(limit.take_due(t0 + Duration::from_millis(99)), None);
        assert_eq!(
            limit.take_due(t0 + Duration::from_millis(100)),
            Some((0, vec![7]))
        );
        assert_eq!(limit.last_sent, Some(t0 + Duration::from_millis(100)));
        assert_eq!(limit.take_due(t0 + Duration::from_secs(5)), None, "sent");
    }

    #[test]
    fn streams_without_a_limit_cross_at_once() {
        let traffic = Traffic::default();
        let mut c = channel(&traffic, "status");
        send(&mut c, 1);
        send(&mut c, 2);
        assert_eq!(c.inner.sent.len(), 2);
        assert_eq!(traffic.lock().services["status"].coalesced, 0);
        assert!(!traffic.is_rate_limited("status"));
        assert_eq!(traffic.next_crossing(Instant::now()), None);
    }

    #[test]
    fn only_valid_messages_on_topics_that_cross_into_the_domain_come_in() {
        use shared_types::messages::{Goal, Odometry};
        use shared_types::topics::bytes_of;
        let traffic = Traffic::default();
        let (goal, odom) = ("zeronav/t/goal", "zeronav/t/odom");
        traffic.restrict(
            AllowList::new(&[goal, odom]),
            [goal.to_string()].into_iter().collect(),
        );
        let mut nan = Goal::default();
        nan.pose.y = f64::NAN;
        let mut fine = Goal::default();
        fine.pose.x = 3.0;
        let frames = vec![
            bytes_of(&nan).to_vec(),
            vec![1, 2, 3],
            bytes_of(&fine).to_vec(),
        ];
        let mut goals = channel_with(&traffic, goal, frames);
        // the two bad ones are dropped on the way to the good one
        let got = goals.receive(|b| b.to_vec()).unwrap();
        assert_eq!(got.as_deref(), Some(bytes_of(&fine)));
        assert!(goals.receive(|b| b.to_vec()).unwrap().is_none());
        // odometry is sent from here: whatever comes in on it stays out
        let mut odoms = channel_with(
            &traffic,
            odom,
            vec![bytes_of(&Odometry::default()).to_vec()],
        );
        assert!(odoms.receive(|b| b.to_vec()).unwrap().is_none());
        let log = traffic.lock();
        assert_eq!(log.refused[goal].messages, 2);
        assert!(
            log.refused[goal].last_reason.contains("layout"),
            "{:?}",
            log.refused
        );
        assert_eq!(log.refused[odom].messages, 1);
        assert!(log.refused[odom]
            .last_reason
            .contains("does not cross into"));
        assert_eq!(log.services[goal].received.messages, 1);
        assert_eq!(
            log.services[odom].received.messages, 0,
            "nothing in on odom"
        );
    }
}
