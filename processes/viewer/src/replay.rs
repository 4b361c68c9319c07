//! A recording's zeronav messages, read back and republished into a namespace at their
//! recorded pace (as `ros2 bag play`), so any process or `topic echo` can consume them.

use crate::recording::{self, decode_fixed, decode_slice, RecordedTopic};
use anyhow::{bail, Context};
use shared_types::ipc::{Node, Publisher, SlicePublisher};
use shared_types::messages::*;
use shared_types::topics::*;
use shared_types::Validate;
use std::path::Path;
use std::time::{Duration, Instant};

/// One recorded zeronav message.
#[derive(Debug, Clone)]
pub struct Recorded {
    /// Its topic.
    pub topic: &'static RecordedTopic,
    /// When it was logged [ns, Unix].
    pub log_time_ns: u64,
    /// Its bytes, as they crossed shared memory.
    pub bytes: Vec<u8>,
}

/// A recording's zeronav messages in log-time order, and why reading stopped early when the
/// file's tail is missing (a recording whose viewer was killed).
#[derive(Debug, Clone)]
pub struct Recording {
    /// The messages.
    pub messages: Vec<Recorded>,
    /// `Some(reason)` when the file ended inside a record.
    pub truncated: Option<String>,
    /// The attachments (name, content): the run's component configurations.
    pub attachments: Vec<(String, Vec<u8>)>,
}

/// Refuses a channel recorded with another version of the contract than this build's (its
/// bytes would be read with the wrong layout).
fn same_contract(file: &Path, channel: &str, recorded: &str, ours: &str) -> anyhow::Result<()> {
    use shared_types::contract::{version_of, CHANGELOG, CONTRACT_VERSION};
    if recorded == ours {
        return Ok(());
    }
    let theirs = match version_of(recorded) {
        Some(v) => format!("contract v{v}"),
        None => "a contract of v4 or earlier".to_string(),
    };
    bail!(
        "{}: {channel} was recorded with {theirs} ({recorded}); this build speaks contract \
         v{CONTRACT_VERSION} ({ours}): replay it with the build that recorded it ({CHANGELOG} \
         lists what changed)",
        file.display()
    )
}

impl Recording {
    /// Reads `file`; the viewer's own channels are skipped.
    pub fn read(file: &Path) -> anyhow::Result<Self> {
        let bytes = std::fs::read(file).with_context(|| file.display().to_string())?;
        // a file whose tail is missing (its viewer was killed) is read up to there; anything
        // else wrong (a chunk whose CRC or compression fails) refuses the file
        let (complete, truncated) = complete_prefix(&bytes)
            .map_err(|why| anyhow::anyhow!("{}: corrupt: {why}", file.display()))?;
        let bytes = &bytes[..complete];
        let options = mcap::read::Options::IgnoreEndMagic | mcap::read::Options::ValidateChunkCrcs;
        let stream = mcap::MessageStream::new_with_options(bytes, options)
            .with_context(|| format!("{}: not an MCAP file", file.display()))?;
        let mut messages = Vec::new();
        for m in stream {
            match m {
                Ok(m) => {
                    if let Some(topic) = recording::topic_of_channel(&m.channel.topic) {
                        if let Some(schema) = &m.channel.schema {
                            same_contract(file, &m.channel.topic, &schema.name, topic.type_name)?;
                        }
                        messages.push(Recorded {
                            topic,
                            log_time_ns: m.log_time,
                            bytes: m.data.into_owned(),
                        });
                    }
                }
                Err(e) if !messages.is_empty() => {
                    let last = messages.last().map_or(0, |m: &Recorded| m.log_time_ns);
                    bail!(
                        "{}: corrupt after {} zeronav messages (the last logged at {last} ns): \
                         {e}",
                        file.display(),
                        messages.len()
                    );
                }
                Err(e) => {
                    return Err(e)
                        .with_context(|| format!("{}: not a readable MCAP file", file.display()))
                }
            }
        }
        if messages.is_empty() {
            bail!(
                "{}: no zeronav messages (no /zeronav/* channel: was it recorded by `viewer \
                 --record`?)",
                file.display()
            );
        }
        messages.sort_by_key(|m| m.log_time_ns);
        let records = mcap::read::LinearReader::new_with_options(
            bytes,
            mcap::read::Options::IgnoreEndMagic.into(),
        )?;
        let attachments = records
            .map_while(Result::ok)
            .filter_map(|r| match r {
                mcap::records::Record::Attachment { header, data, .. } => {
                    Some((header.name, data.into_owned()))
                }
                _ => None,
            })
            .collect();
        Ok(Self {
            messages,
            truncated,
            attachments,
        })
    }

    /// The attachment named `name`.
    pub fn attachment(&self, name: &str) -> Option<&[u8]> {
        self.attachments
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, data)| data.as_slice())
    }

    /// The messages of one topic, in order.
    pub fn of<'a>(&'a self, topic: &'a str) -> impl Iterator<Item = &'a Recorded> + 'a {
        self.messages.iter().filter(move |m| m.topic.topic == topic)
    }
}

/// Writes `file`'s attachments into `dir` (each under its own name, refusing a name that is
/// not a plain file name) and `truth.json`, `[[seq, "run_digest"], ...]` of the recorded
/// ground truth in order; the number of attachments.
pub fn unpack(file: &Path, dir: &Path) -> anyhow::Result<usize> {
    let recording = Recording::read(file)?;
    std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    for (name, data) in &recording.attachments {
        let plain = Path::new(name)
            .file_name()
            .is_some_and(|n| n == name.as_str());
        if !plain {
            bail!(
                "{}: attachment {name:?} is not a plain file name: not written",
                file.display()
            );
        }
        std::fs::write(dir.join(name), data).with_context(|| format!("writing {name}"))?;
    }
    let mut truths = Vec::new();
    for m in recording.of("truth") {
        let t: SimTruth = decode_fixed(&m.topic.channel(), &m.bytes)?;
        truths.push(serde_json::json!([t.seq, format!("{:016x}", t.run_digest)]));
    }
    std::fs::write(
        dir.join("truth.json"),
        serde_json::Value::Array(truths).to_string(),
    )?;
    Ok(recording.attachments.len())
}

/// The MCAP records every file starts with, and the opcodes the tail check reads.
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";
const OPCODE_FOOTER: u8 = 0x02;
const OPCODE_CHUNK: u8 = 0x06;
const OPCODE_ATTACHMENT: u8 = 0x09;
/// The most uncompressed bytes a chunk may claim (zeronav writes 256 KiB chunks, rosbag2 and
/// Foxglove a few MiB): a damaged size field must not make the reader reserve it.
const MAX_CHUNK_UNCOMPRESSED: u64 = 1 << 30;
/// The length a chunk record carries until its writer closes it.
const UNFINISHED_CHUNK_LENGTH: u64 = u64::MAX;

/// How many bytes of an MCAP file are whole records, and why the rest is not: a writer killed
/// mid-file leaves a record cut by the end of the file, or the chunk it was filling with its
/// placeholder header. Only such a tail is cut; damage anywhere else is left for the reader to
/// refuse.
fn complete_prefix(bytes: &[u8]) -> Result<(usize, Option<String>), String> {
    const RECORD_HEADER: usize = 1 + 8; // opcode, length
    if !bytes.starts_with(MCAP_MAGIC) {
        return Ok((bytes.len(), None));
    }
    let mut at = MCAP_MAGIC.len();
    while at < bytes.len() {
        let Some(header) = bytes.get(at..at + RECORD_HEADER) else {
            return Ok((
                at,
                Some(format!("the file ends inside a record header at byte {at}")),
            ));
        };
        let opcode = header[0];
        let length = u64::from_le_bytes(header[1..].try_into().expect("8 bytes"));
        if opcode == OPCODE_CHUNK && length == UNFINISHED_CHUNK_LENGTH {
            return Ok((
                at,
                Some(format!("the chunk at byte {at} was never finished")),
            ));
        }
        if opcode == OPCODE_CHUNK && !chunk_length_agrees(&bytes[at + RECORD_HEADER..], length) {
            // a finished chunk whose length disagrees with its own header: damaged, not cut
            return Ok((bytes.len(), None));
        }
        if opcode == OPCODE_CHUNK {
            let content = &bytes[at + RECORD_HEADER..];
            let whole = usize::try_from(length).ok().and_then(|n| content.get(..n));
            if let Some(chunk) = whole {
                check_chunk(chunk).map_err(|why| format!("the chunk at byte {at} {why}"))?;
            }
        }
        if opcode == OPCODE_ATTACHMENT {
            let content = &bytes[at + RECORD_HEADER..];
            if let Some(false) = attachment_length_agrees(content, length) {
                return Err(format!(
                    "the attachment at byte {at} claims more data than its {length} bytes"
                ));
            }
        }
        let end = usize::try_from(length)
            .ok()
            .and_then(|length| (at + RECORD_HEADER).checked_add(length));
        match end {
            Some(end) if end <= bytes.len() => at = end,
            _ => {
                return Ok((
                    at,
                    Some(format!(
                        "the record at byte {at} (opcode {opcode:#04x}, {length} bytes) is cut \
                         by the end of the file at byte {}",
                        bytes.len()
                    )),
                ))
            }
        }
        if opcode == OPCODE_FOOTER {
            // the end magic follows; the reader checks it
            return Ok((bytes.len(), None));
        }
    }
    Ok((bytes.len(), None))
}

/// Checks a whole chunk (`chunk`: its record's content) before the reader sees it: the
/// uncompressed size it claims is at most [`MAX_CHUNK_UNCOMPRESSED`], and its records
/// decompress to exactly that size with the CRC it states (when it states one). The reader
/// checks the CRC too, but only after it has parsed the records, and a damaged record length
/// inside a chunk would make it reserve whatever that length says.
fn check_chunk(chunk: &[u8]) -> Result<(), String> {
    let u64_at = |at: usize| {
        chunk
            .get(at..at + 8)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
    };
    let u32_at = |at: usize| {
        chunk
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
    };
    let short = || "is shorter than its header".to_string();
    let size = u64_at(16).ok_or_else(short)?;
    if size > MAX_CHUNK_UNCOMPRESSED {
        return Err(format!(
            "claims {size} uncompressed bytes (at most {MAX_CHUNK_UNCOMPRESSED} are read)"
        ));
    }
    let crc = u32_at(24).ok_or_else(short)?;
    let name_length = u32_at(28).ok_or_else(short)? as usize;
    let name = chunk.get(32..32 + name_length).ok_or_else(short)?;
    let records_length = u64_at(32 + name_length).ok_or_else(short)?;
    let records = usize::try_from(records_length)
        .ok()
        .and_then(|n| chunk.get(40 + name_length..(40 + name_length).checked_add(n)?))
        .ok_or_else(short)?;
    let records = match name {
        b"" => std::borrow::Cow::Borrowed(records),
        b"zstd" => std::borrow::Cow::Owned(
            zstd::bulk::decompress(records, size as usize)
                .map_err(|e| format!("does not decompress: {e}"))?,
        ),
        // another compression: left to the reader
        _ => return Ok(()),
    };
    if records.len() as u64 != size {
        return Err(format!(
            "decompresses to {} bytes, not the {size} it claims",
            records.len()
        ));
    }
    if crc != 0 && crc32fast::hash(&records) != crc {
        return Err("fails its CRC".into());
    }
    Ok(())
}

/// Whether an attachment's fields fit its record's `length`: log and create time, name and
/// media type (each a u32 length and its bytes), the data (a u64 length and its bytes), a
/// CRC. The reader reserves the data's claimed length before it reads it. `None` when the
/// record is cut short by the end of the file (a tail, checked by the caller).
fn attachment_length_agrees(content: &[u8], length: u64) -> Option<bool> {
    let u32_at = |at: u64| {
        let at = usize::try_from(at).ok()?;
        let b = content.get(at..at.checked_add(4)?)?;
        Some(u64::from(u32::from_le_bytes(b.try_into().ok()?)))
    };
    let u64_at = |at: u64| {
        let at = usize::try_from(at).ok()?;
        let b = content.get(at..at.checked_add(8)?)?;
        Some(u64::from_le_bytes(b.try_into().ok()?))
    };
    let mut at: u64 = 16;
    for _ in 0..2 {
        at = at.checked_add(4)?.checked_add(u32_at(at)?)?;
        if at > length {
            return Some(false);
        }
    }
    let data = u64_at(at)?;
    let end = at.checked_add(8).and_then(|a| a.checked_add(data));
    Some(end.and_then(|e| e.checked_add(4)) == Some(length))
}

/// Whether a finished chunk's record `length` is what its header says: start and end time,
/// uncompressed size and CRC, the compression's name, the compressed size, and the data.
/// `content` starts at the chunk header and may be cut short by the end of the file.
fn chunk_length_agrees(content: &[u8], length: u64) -> bool {
    let u32_at = |at: usize| {
        content
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes(b.try_into().unwrap()))
    };
    let u64_at = |at: usize| {
        content
            .get(at..at + 8)
            .map(|b| u64::from_le_bytes(b.try_into().unwrap()))
    };
    let Some(name_length) = u32_at(28) else {
        return true; // cut inside the header: nothing to compare
    };
    let header = 8 + 8 + 8 + 4 + 4 + name_length as u64 + 8;
    match u64_at(header as usize - 8) {
        Some(compressed_size) => header.checked_add(compressed_size) == Some(length),
        None => true,
    }
}

/// Publishers of every recorded topic.
struct Publishers {
    map: SlicePublisher<MapTopic>,
    goal: Publisher<GoalTopic>,
    odom: Publisher<OdomTopic>,
    scan: SlicePublisher<ScanTopic>,
    plan: SlicePublisher<PlanTopic>,
    raw_plan: SlicePublisher<RawPlanTopic>,
    cmd_vel: Publisher<CmdVelTopic>,
    cmd_receipt: Publisher<CmdReceiptTopic>,
    status: Publisher<StatusTopic>,
    truth: Publisher<TruthTopic>,
    obstacles: SlicePublisher<ObstaclesTopic>,
    trajectories: SlicePublisher<TrajectoriesTopic>,
    parameter: Publisher<ParameterTopic>,
    localization: Publisher<LocalizationTopic>,
    particles: SlicePublisher<ParticlesTopic>,
    initial_pose: Publisher<InitialPoseTopic>,
    planned_tick: Publisher<PlannedTickTopic>,
}

impl Publishers {
    fn open(node: &Node) -> anyhow::Result<Self> {
        Ok(Self {
            map: node.slice_publisher::<MapTopic>(1 << 16)?,
            goal: node.publisher::<GoalTopic>()?,
            odom: node.publisher::<OdomTopic>()?,
            scan: node.slice_publisher::<ScanTopic>(1024)?,
            plan: node.slice_publisher::<PlanTopic>(1024)?,
            raw_plan: node.slice_publisher::<RawPlanTopic>(1024)?,
            cmd_vel: node.publisher::<CmdVelTopic>()?,
            cmd_receipt: node.publisher::<CmdReceiptTopic>()?,
            status: node.publisher::<StatusTopic>()?,
            truth: node.publisher::<TruthTopic>()?,
            obstacles: node.slice_publisher::<ObstaclesTopic>(64)?,
            trajectories: node.slice_publisher::<TrajectoriesTopic>(256)?,
            parameter: node.publisher::<ParameterTopic>()?,
            localization: node.publisher::<LocalizationTopic>()?,
            particles: node.slice_publisher::<ParticlesTopic>(4096)?,
            initial_pose: node.publisher::<InitialPoseTopic>()?,
            planned_tick: node.publisher::<PlannedTickTopic>()?,
        })
    }

    /// Sends one recorded message as it was.
    fn send(&self, m: &Recorded) -> anyhow::Result<()> {
        let ch = m.topic.channel();
        let b = &m.bytes;
        match m.topic.topic {
            "map" => {
                let (h, cells) = decode_slice::<GridHeader, i8>(&ch, b)?;
                self.map.send_slice(h, &cells)?
            }
            "goal" => self.goal.send(decode_fixed(&ch, b)?)?,
            "odom" => self.odom.send(decode_fixed(&ch, b)?)?,
            "scan" => {
                let (h, ranges) = decode_slice::<ScanHeader, f32>(&ch, b)?;
                self.scan.send_slice(h, &ranges)?
            }
            "plan" => {
                let (h, poses) = decode_slice::<PlanHeader, Pose2D>(&ch, b)?;
                self.plan.send_slice(h, &poses)?
            }
            "raw_plan" => {
                let (h, poses) = decode_slice::<PlanHeader, Pose2D>(&ch, b)?;
                self.raw_plan.send_slice(h, &poses)?
            }
            "cmd_vel" => self.cmd_vel.send(decode_fixed(&ch, b)?)?,
            "cmd_receipt" => self.cmd_receipt.send(decode_fixed(&ch, b)?)?,
            "status" => self.status.send(decode_fixed(&ch, b)?)?,
            "truth" => self.truth.send(decode_fixed(&ch, b)?)?,
            "obstacles" => {
                let (h, tracked) = decode_slice::<ObstaclesHeader, TrackedObstacle>(&ch, b)?;
                self.obstacles.send_slice(h, &tracked)?
            }
            "trajectories" => {
                let (h, rollouts) = decode_slice::<TrajectoriesHeader, Rollout>(&ch, b)?;
                self.trajectories.send_slice(h, &rollouts)?
            }
            "parameter" => self.parameter.send(decode_fixed(&ch, b)?)?,
            "localization" => self.localization.send(decode_fixed(&ch, b)?)?,
            "particles" => {
                let (h, poses) = decode_slice::<ParticlesHeader, Pose2D>(&ch, b)?;
                self.particles.send_slice(h, &poses)?
            }
            "initial_pose" => self.initial_pose.send(decode_fixed(&ch, b)?)?,
            "planned_tick" => self.planned_tick.send(decode_fixed(&ch, b)?)?,
            other => bail!("{ch}: no publisher for topic {other}"),
        }
        Ok(())
    }

    /// Hands the latest map, goal and plan to subscribers that joined since the last call.
    fn serve_late_joiners(&self) -> anyhow::Result<()> {
        self.map.serve_late_joiners()?;
        self.goal.serve_late_joiners()?;
        self.plan.serve_late_joiners()?;
        self.parameter.serve_late_joiners()?;
        Ok(())
    }
}

/// Decodes `m` and checks it as a subscriber checks what it receives: a replay publishes
/// nothing a subscriber would refuse.
fn validate(m: &Recorded) -> anyhow::Result<()> {
    fn slice<T: SliceTopic>(ch: &str, b: &[u8]) -> anyhow::Result<()>
    where
        T::Header: AnyBitPattern,
        T::Element: AnyBitPattern,
    {
        let (h, e) = decode_slice::<T::Header, T::Element>(ch, b)?;
        Ok(T::validate(&h, &e)?)
    }
    fn fixed<T: FixedTopic>(ch: &str, b: &[u8]) -> anyhow::Result<()>
    where
        T::Payload: AnyBitPattern,
    {
        Ok(decode_fixed::<T::Payload>(ch, b)?.validate()?)
    }
    let (ch, b) = (m.topic.channel(), m.bytes.as_slice());
    match m.topic.topic {
        "map" => slice::<MapTopic>(&ch, b),
        "scan" => slice::<ScanTopic>(&ch, b),
        "plan" => slice::<PlanTopic>(&ch, b),
        "raw_plan" => slice::<RawPlanTopic>(&ch, b),
        "obstacles" => slice::<ObstaclesTopic>(&ch, b),
        "trajectories" => slice::<TrajectoriesTopic>(&ch, b),
        "goal" => fixed::<GoalTopic>(&ch, b),
        "odom" => fixed::<OdomTopic>(&ch, b),
        "cmd_vel" => fixed::<CmdVelTopic>(&ch, b),
        "cmd_receipt" => fixed::<CmdReceiptTopic>(&ch, b),
        "status" => fixed::<StatusTopic>(&ch, b),
        "truth" => fixed::<TruthTopic>(&ch, b),
        "parameter" => fixed::<ParameterTopic>(&ch, b),
        "localization" => fixed::<LocalizationTopic>(&ch, b),
        "particles" => slice::<ParticlesTopic>(&ch, b),
        "initial_pose" => fixed::<InitialPoseTopic>(&ch, b),
        "planned_tick" => fixed::<PlannedTickTopic>(&ch, b),
        other => bail!("{ch}: no topic {other}"),
    }
}

/// The longest the replay sleeps at once, so late joiners and Ctrl-C are answered.
const MAX_NAP: Duration = Duration::from_millis(50);

/// Republishes `file` into `namespace`, `time_scale` times the recorded pace (0: as fast as
/// possible). Returns how many messages went out.
pub fn replay(file: &Path, namespace: &str, time_scale: f64) -> anyhow::Result<usize> {
    if !(time_scale.is_finite() && time_scale >= 0.0) {
        bail!("--time-scale {time_scale}: must be a number >= 0 (0: as fast as possible)");
    }
    let recording = Recording::read(file)?;
    if let Some(why) = &recording.truncated {
        tracing::warn!(
            "{}: the file ends early ({why}); replaying the {} messages before that",
            file.display(),
            recording.messages.len()
        );
    }
    let node = Node::new(namespace, "replay")?;
    let publishers = Publishers::open(&node)?;
    let first = recording.messages[0].log_time_ns;
    // every message checked before the first goes out
    let mut index = std::collections::BTreeMap::<&str, usize>::new();
    for m in &recording.messages {
        let i = index.entry(m.topic.topic).or_default();
        validate(m).with_context(|| {
            format!(
                "{}: refused: {} message {i} (logged at {} ns)",
                file.display(),
                m.topic.channel(),
                m.log_time_ns
            )
        })?;
        *i += 1;
    }
    let started = Instant::now();
    let mut sent = 0;
    for m in &recording.messages {
        if time_scale > 0.0 {
            let due = started
                + Duration::from_secs_f64((m.log_time_ns - first) as f64 * 1e-9 / time_scale);
            loop {
                publishers.serve_late_joiners()?;
                if Node::termination_requested() {
                    tracing::info!("interrupted after {sent} messages");
                    return Ok(sent);
                }
                let now = Instant::now();
                if now >= due {
                    break;
                }
                std::thread::sleep((due - now).min(MAX_NAP));
            }
        }
        publishers.send(m)?;
        sent += 1;
    }
    publishers.serve_late_joiners()?;
    tracing::info!(
        "replayed {sent} messages of {} into zeronav/{namespace}/ in {:.2} s",
        file.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(sent)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// An MCAP file as a writer killed mid-chunk leaves it (its unfinished chunk's placeholder
    /// header and part of its data on disk), and its length at the last flush.
    fn killed_recording() -> (Vec<u8>, usize) {
        static FILES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = FILES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let path =
            std::env::temp_dir().join(format!("zeronav-killed-{}-{n}.mcap", std::process::id()));
        let file = std::fs::File::create(&path).unwrap();
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .create(file)
            .unwrap();
        let channel = writer
            .add_channel(0, "/zeronav/odom", "zeronav.repr_c", &BTreeMap::new())
            .unwrap();
        let write = |writer: &mut mcap::Writer<std::fs::File>, seq: u32| {
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: seq,
                log_time: u64::from(seq),
                publish_time: u64::from(seq),
            };
            writer
                .write_to_known_channel(&header, &[seq as u8; 88])
                .unwrap();
        };
        for seq in 0..100 {
            write(&mut writer, seq);
        }
        writer.flush().unwrap();
        let flushed = std::fs::metadata(&path).unwrap().len() as usize;
        for seq in 100..5000 {
            write(&mut writer, seq);
        }
        let bytes = std::fs::read(&path).unwrap();
        std::mem::forget(writer); // killed: never finishes the file
        std::fs::remove_file(&path).unwrap();
        (bytes, flushed)
    }

    #[test]
    fn a_recording_of_another_contract_version_is_refused_with_both_versions() {
        let path = std::env::temp_dir().join(format!("zeronav-v4-{}.mcap", std::process::id()));
        let mut writer = mcap::WriteOptions::new()
            .create(std::fs::File::create(&path).unwrap())
            .unwrap();
        let schema = writer
            .add_schema(
                "zeronav::CmdVel",
                recording::SCHEMA_ENCODING,
                b"one zeronav::CmdVel",
            )
            .unwrap();
        let channel = writer
            .add_channel(
                schema,
                "/zeronav/cmd_vel",
                recording::ENCODING,
                &BTreeMap::new(),
            )
            .unwrap();
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: 0,
            log_time: 0,
            publish_time: 0,
        };
        writer.write_to_known_channel(&header, &[0; 80]).unwrap();
        writer.finish().unwrap();
        drop(writer);
        let Err(err) = Recording::read(&path) else {
            panic!("a recording of another contract version was read");
        };
        std::fs::remove_file(&path).unwrap();
        let text = format!("{err:#}");
        for part in [
            "/zeronav/cmd_vel",
            "v4 or earlier (zeronav::CmdVel)",
            "contract v10 (zeronav::v10::CmdVel)",
            "shared-types/CHANGELOG.md",
        ] {
            assert!(text.contains(part), "{text:?} does not say {part:?}");
        }
    }

    #[test]
    fn a_killed_writers_unfinished_chunk_is_the_tail_cut() {
        let (bytes, flushed) = killed_recording();
        assert!(
            bytes.len() > flushed,
            "the unfinished chunk reached the file"
        );
        let (complete, why) = complete_prefix(&bytes).unwrap();
        assert_eq!(complete, flushed);
        assert!(why.unwrap().contains("never finished"));
    }

    #[test]
    fn a_record_cut_by_the_end_of_the_file_is_the_tail_cut() {
        let (bytes, flushed) = killed_recording();
        for cut in [flushed - 1, flushed - 100, 8 + 4] {
            let (complete, why) = complete_prefix(&bytes[..cut]).unwrap();
            assert!(complete < cut, "cut at {cut}: {complete}");
            assert!(why.unwrap().contains("at byte"), "cut at {cut}");
        }
    }

    #[test]
    fn a_chunk_whose_length_disagrees_with_its_header_is_not_a_tail() {
        let (mut bytes, flushed) = killed_recording();
        let bytes = &mut bytes[..flushed];
        let first_chunk = (MCAP_MAGIC.len()..bytes.len())
            .find(|&at| bytes[at] == OPCODE_CHUNK)
            .unwrap();
        let complete = complete_prefix(bytes).unwrap();
        assert_eq!(complete, (flushed, None));
        bytes[first_chunk + 1 + 5] ^= 0x40; // the length now runs past the end of the file
        assert_eq!(complete_prefix(bytes).unwrap(), (flushed, None));
        bytes[first_chunk + 1 + 5] ^= 0x40;
        // a damaged uncompressed size is refused before anything reserves it
        bytes[first_chunk + 1 + 8 + 16 + 6] ^= 0x40;
        assert!(complete_prefix(bytes)
            .unwrap_err()
            .contains("uncompressed bytes"));
    }

    #[test]
    fn a_chunk_whose_records_are_damaged_is_refused_before_the_reader_parses_them() {
        let (mut bytes, flushed) = killed_recording();
        let bytes = &mut bytes[..flushed];
        let first_chunk = (MCAP_MAGIC.len()..bytes.len())
            .find(|&at| bytes[at] == OPCODE_CHUNK)
            .unwrap();
        // well inside the first chunk's compressed records
        for b in &mut bytes[first_chunk + 200..first_chunk + 264] {
            *b ^= 0xa5;
        }
        let why = complete_prefix(bytes).unwrap_err();
        assert!(
            why.starts_with(&format!("the chunk at byte {first_chunk} "))
                && (why.contains("CRC") || why.contains("decompress")),
            "{why}"
        );
    }

    #[test]
    fn an_attachment_claiming_more_data_than_its_record_is_refused() {
        // log time, create time, name "a", media type "t", data "xyz", crc
        let mut content = vec![0u8; 16];
        for field in [&b"a"[..], b"t"] {
            content.extend((field.len() as u32).to_le_bytes());
            content.extend(field);
        }
        content.extend(3u64.to_le_bytes());
        content.extend(b"xyz");
        content.extend(0u32.to_le_bytes());
        let length = content.len() as u64;
        assert_eq!(attachment_length_agrees(&content, length), Some(true));
        let mut record = MCAP_MAGIC.to_vec();
        record.push(OPCODE_ATTACHMENT);
        record.extend(length.to_le_bytes());
        record.extend(&content);
        assert_eq!(complete_prefix(&record).unwrap(), (record.len(), None));
        // the data's length with its top byte flipped
        let data_length_at = MCAP_MAGIC.len() + 9 + 16 + 5 + 5 + 7;
        record[data_length_at] ^= 0x80;
        assert!(complete_prefix(&record)
            .unwrap_err()
            .contains("the attachment at byte 8 claims more data"));
        // and the name's length flipped: past the record
        record[data_length_at] ^= 0x80;
        record[MCAP_MAGIC.len() + 9 + 16 + 3] ^= 0x10;
        assert!(complete_prefix(&record).is_err());
    }
}
