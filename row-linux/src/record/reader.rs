//! [`ReplayReader`]: the inputs of a follower, read back from an MCAP file in
//! recorded (log) time order — a rowfollow recording or a rosbag2 bag with
//! any compression the mcap crate reads (zstd, lz4, none).
//!
//! The file is streamed: memory stays bounded by the largest chunk plus a
//! short reordering window, whatever the length of the recording. Messages
//! are released in log-time order within [`REORDER_WINDOW_NS`] (ties keep
//! file order, which is the order a rowfollow recorder saw them), which
//! covers the small disorder of bags whose writers interleave topics.
//!
//! Follower time is the header stamp of each message (the sensor's time), or
//! the log time where a driver left the stamp at zero.
//!
//! No input panics: the bytes may be anything (a fuzz target checks it), and
//! every problem is a [`ReplayError`].

use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;

use mcap::sans_io::{LinearReaderOptions, SummaryReadEvent, SummaryReader, SummaryReaderOptions};
use mcap::{Channel, Message};
use row_core::{BeamGeometry, Instant, Scan, UST10LX_BEAMS};
use row_hal::Sample;

use super::beam_map::{map_laser_scan, BeamMapping};
use super::error::ReplayError;
use super::ros_msgs::{Header, Imu, LaserScan, Odometry, RosMessage, Time};
use super::run_info::RunInfo;
use super::salvage::{self, salvage_point, Prefix, SalvagePoint};
use super::topics::{self, ReplayTopics};

/// Messages are released once a later one is this far ahead in log time.
pub const REORDER_WINDOW_NS: u64 = 500_000_000;

/// Messages a salvaged recording is searched for its recorded settings.
const SETTINGS_SEARCH_MESSAGES: usize = 10_000;

/// Largest MCAP record read, bytes (a corrupt length cannot allocate more).
const RECORD_LIMIT: usize = 64 << 20;

/// One input of the follower.
#[derive(Clone, Debug, PartialEq)]
pub enum ReplayInput {
    /// A scan on the row finder's beams.
    Scan(Box<Scan<UST10LX_BEAMS>>),
    /// A gyro sample: yaw rate, rad/s.
    YawRate(Sample),
    /// A wheel-odometry sample: forward speed, m/s.
    Speed(Sample),
    /// The recorded follower was reset (start, intervention).
    Reset(Instant),
}

/// An input with its log time.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayEvent {
    /// When it was recorded, nanoseconds.
    pub log_time: u64,
    /// What it is.
    pub input: ReplayInput,
}

/// What the reader did with the file, for the summary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReadCounts {
    /// Scans read.
    pub scans: u64,
    /// Scans copied as they were (already 1081 beams at 0.25°).
    pub scans_exact: u64,
    /// Scans resampled onto the finder's beams.
    pub scans_resampled: u64,
    /// Gyro samples read.
    pub imu: u64,
    /// Odometry samples read.
    pub odom: u64,
    /// Reset markers read.
    pub resets: u64,
    /// Messages on other topics, skipped.
    pub skipped: u64,
    /// Every message read, on any topic.
    pub messages: u64,
    /// Log times of the first and the last message read (file order),
    /// nanoseconds.
    pub log_span: Option<(u64, u64)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Scan,
    Imu,
    Odom,
    Reset,
    Skip,
}

/// True if `found` names the ROS 2 type `expected` (`pkg/msg/Type`), also in
/// the older `pkg/Type` spelling some converters write.
fn same_type(found: &str, expected: &str) -> bool {
    found == expected || found == expected.replacen("/msg/", "/", 1)
}

struct Pending {
    key: Reverse<(u64, u64)>,
    event: ReplayEvent,
}

impl PartialEq for Pending {
    fn eq(&self, other: &Self) -> bool {
        self.key == other.key
    }
}
impl Eq for Pending {}
impl PartialOrd for Pending {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Pending {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.key.cmp(&other.key)
    }
}

/// Streams a recording's follower inputs in log-time order. See the module docs.
pub struct ReplayReader<R: Read> {
    messages: mcap::io::MessageReader<R>,
    topics: ReplayTopics,
    roles: BTreeMap<u16, Role>,
    seen_topics: BTreeMap<String, ()>,
    pending: BinaryHeap<Pending>,
    arrivals: u64,
    newest_log: u64,
    done: bool,
    failed: bool,
    counts: ReadCounts,
    decoded: LaserScan,
    target: BeamGeometry,
    run_info: Option<RunInfo>,
}

impl ReplayReader<BufReader<File>> {
    /// Opens `path`. Checks the summary (when the file has one) for the
    /// topics first, so a missing or mistyped topic is reported before any
    /// input.
    pub fn open(path: &Path, topics: ReplayTopics) -> Result<Self, ReplayError> {
        let file = File::open(path).map_err(|e| ReplayError::Io(e.to_string()))?;
        ReplayReader::new(BufReader::with_capacity(1 << 16, file), topics)
    }
}

impl ReplayReader<salvage::Prefix<BufReader<File>>> {
    /// Opens `path` as a recording that may be cut short (see
    /// [`ReplayReader::salvage`]).
    pub fn open_salvaged(
        path: &Path,
        topics: ReplayTopics,
    ) -> Result<(Self, SalvagePoint), ReplayError> {
        let file = File::open(path).map_err(|e| ReplayError::Io(e.to_string()))?;
        ReplayReader::salvage(BufReader::with_capacity(1 << 16, file), topics)
    }
}

fn corrupt(e: mcap::McapError) -> ReplayError {
    match e {
        mcap::McapError::Io(io) => ReplayError::Corrupt(format!("read failed: {io}")),
        other => ReplayError::Corrupt(other.to_string()),
    }
}

/// The summary of `source` if its footer says it has one; an error if the
/// file does not end in a footer (truncated, or not MCAP).
fn read_summary<R: Read + Seek>(source: &mut R) -> Result<Option<mcap::Summary>, ReplayError> {
    let size = source
        .seek(SeekFrom::End(0))
        .map_err(|e| ReplayError::Io(e.to_string()))?;
    let mut reader = SummaryReader::new_with_options(
        SummaryReaderOptions::default()
            .with_file_size(size)
            .with_record_length_limit(RECORD_LIMIT),
    );
    while let Some(event) = reader.next_event() {
        let event = match event {
            Ok(event) => event,
            Err(mcap::McapError::BadMagic) => return Err(truncated_or_not_mcap(source, size)),
            Err(other) => return Err(corrupt(other)),
        };
        match event {
            SummaryReadEvent::ReadRequest(n) => {
                let buf = reader.insert(n);
                let read = source
                    .read(buf)
                    .map_err(|e| ReplayError::Io(e.to_string()))?;
                reader.notify_read(read);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let pos = source
                    .seek(to)
                    .map_err(|e| ReplayError::Io(e.to_string()))?;
                reader.notify_seeked(pos);
            }
        }
    }
    Ok(reader.finish())
}

/// Checks every chunk of `source`, then rewinds it: the options to read its
/// messages with (record lengths bounded, chunk CRCs checked).
fn checked_from_start<R: Read + Seek>(source: &mut R) -> Result<LinearReaderOptions, ReplayError> {
    super::chunk_check::check_chunks(source)?;
    source
        .seek(SeekFrom::Start(0))
        .map_err(|e| ReplayError::Io(e.to_string()))?;
    Ok(LinearReaderOptions::default()
        .with_record_length_limit(RECORD_LIMIT)
        .with_validate_chunk_crcs(true))
}

/// A file without the MCAP magic at its end: cut short if it starts with it.
fn truncated_or_not_mcap<R: Read + Seek>(source: &mut R, size: u64) -> ReplayError {
    let mut start = [0u8; 8];
    let starts_right = source.seek(SeekFrom::Start(0)).is_ok()
        && source.read_exact(&mut start).is_ok()
        && start == salvage::MAGIC;
    if starts_right {
        ReplayError::Truncated { size }
    } else {
        ReplayError::Corrupt("it does not end in the MCAP magic: truncated, or not MCAP".into())
    }
}

impl<R: Read + Seek> ReplayReader<Prefix<R>> {
    /// A reader over the whole records of `source`, a recording that may be
    /// cut short (a power cut, a full disk): its records up to the end of
    /// the last one that lies whole in the file, and where that end is. The
    /// recorded follower settings are taken from the estimate channel when
    /// one of the first messages is on it. An error if `source` is not MCAP
    /// or holds no whole chunk.
    pub fn salvage(
        mut source: R,
        topics: ReplayTopics,
    ) -> Result<(Self, SalvagePoint), ReplayError> {
        let point = salvage_point(&mut source)?;
        let mut prefix =
            Prefix::new(source, point.whole_end).map_err(|e| ReplayError::Io(e.to_string()))?;
        let options = checked_from_start(&mut prefix)?
            // The prefix ends at a record boundary, with no end magic.
            .with_skip_end_magic(true);
        // The recorded settings ride on the estimate channel, which the
        // recorder writes with the first scan: look for it among the first
        // messages, then read from the start again.
        let run_info = mcap::io::MessageReader::new_with_options(&mut prefix, options.clone())
            .take(SETTINGS_SEARCH_MESSAGES)
            .map_while(Result::ok)
            .find(|m| m.channel.topic == topics::ROW_ESTIMATE)
            .and_then(|m| RunInfo::from_metadata(&m.channel.metadata));
        prefix
            .seek(SeekFrom::Start(0))
            .map_err(|e| ReplayError::Io(e.to_string()))?;
        Ok((
            ReplayReader::with_messages(prefix, options, topics, run_info),
            point,
        ))
    }
}

impl<R: Read + Seek> ReplayReader<R> {
    /// A reader over `source` (positioned anywhere).
    pub fn new(mut source: R, topics: ReplayTopics) -> Result<Self, ReplayError> {
        let mut run_info = None;
        if let Some(summary) = read_summary(&mut source)? {
            let channels: Vec<_> = summary.channels.values().cloned().collect();
            let have = |topic: &str| channels.iter().find(|c| c.topic == topic);
            let available = || {
                let mut v: Vec<String> = channels.iter().map(|c| c.topic.clone()).collect();
                v.sort();
                v.dedup();
                v
            };
            run_info = have(topics::ROW_ESTIMATE).and_then(|c| RunInfo::from_metadata(&c.metadata));
            match have(&topics.scan) {
                None => {
                    return Err(ReplayError::MissingTopic {
                        topic: topics.scan.clone(),
                        role: "scans",
                        available: available(),
                    })
                }
                Some(c) => check_schema::<LaserScan>(c)?,
            }
            for (topic, required, role) in [
                (&topics.imu, topics.require_imu, "gyro"),
                (&topics.odom, topics.require_odom, "odometry"),
            ] {
                match have(topic) {
                    None if required => {
                        return Err(ReplayError::MissingTopic {
                            topic: topic.clone(),
                            role,
                            available: available(),
                        })
                    }
                    None => {}
                    Some(c) if role == "gyro" => check_schema::<Imu>(c)?,
                    Some(c) => check_schema::<Odometry>(c)?,
                }
            }
        }
        let options = checked_from_start(&mut source)?;
        Ok(ReplayReader::with_messages(
            source, options, topics, run_info,
        ))
    }
}

impl<R: Read> ReplayReader<R> {
    fn with_messages(
        source: R,
        options: LinearReaderOptions,
        topics: ReplayTopics,
        run_info: Option<RunInfo>,
    ) -> Self {
        ReplayReader {
            messages: mcap::io::MessageReader::new_with_options(source, options),
            topics,
            roles: BTreeMap::new(),
            seen_topics: BTreeMap::new(),
            pending: BinaryHeap::new(),
            arrivals: 0,
            newest_log: 0,
            done: false,
            failed: false,
            counts: ReadCounts::default(),
            decoded: LaserScan::default(),
            target: BeamGeometry::UST10LX,
            run_info,
        }
    }
}

fn check_schema<M: RosMessage>(channel: &Channel<'_>) -> Result<(), ReplayError> {
    let name = channel.schema.as_ref().map(|s| s.name.as_str());
    let ok = channel.message_encoding == "cdr" && name.is_some_and(|n| same_type(n, M::NAME));
    if ok {
        return Ok(());
    }
    Err(ReplayError::WrongSchema {
        topic: channel.topic.clone(),
        expected: M::NAME,
        found: format!(
            "{} in {} encoding",
            name.filter(|n| !n.is_empty()).unwrap_or("no schema"),
            if channel.message_encoding.is_empty() {
                "no"
            } else {
                &channel.message_encoding
            }
        ),
    })
}

/// The follower time of a header: its stamp, or the log time for a zero stamp.
fn stamp_of(header: &Header, log_time: u64) -> Instant {
    match header.stamp {
        Time { sec: 0, nanosec: 0 } => Instant::from_micros(log_time / 1000),
        t => t
            .to_instant()
            .unwrap_or(Instant::from_micros(log_time / 1000)),
    }
}

impl<R: Read> ReplayReader<R> {
    /// How the recorded run's follower was configured, if the file is a
    /// rowfollow recording with a summary.
    pub fn run_info(&self) -> Option<&RunInfo> {
        self.run_info.as_ref()
    }

    /// What has been read so far.
    pub fn counts(&self) -> ReadCounts {
        self.counts
    }

    fn role(&mut self, channel: &Channel<'_>) -> Result<Role, ReplayError> {
        if let Some(r) = self.roles.get(&channel.id) {
            return Ok(*r);
        }
        let t = &self.topics;
        let role = if channel.topic == t.scan {
            check_schema::<LaserScan>(channel)?;
            Role::Scan
        } else if channel.topic == t.imu {
            check_schema::<Imu>(channel)?;
            Role::Imu
        } else if channel.topic == t.odom {
            check_schema::<Odometry>(channel)?;
            Role::Odom
        } else if channel.topic == topics::RESET && check_schema::<Header>(channel).is_ok() {
            Role::Reset
        } else {
            Role::Skip
        };
        self.roles.insert(channel.id, role);
        self.seen_topics.insert(channel.topic.clone(), ());
        Ok(role)
    }

    fn decode(
        &mut self,
        message: &Message<'_>,
        role: Role,
    ) -> Result<Option<ReplayInput>, ReplayError> {
        let log_time = message.log_time;
        let bad = |reason: String| ReplayError::BadMessage {
            topic: message.channel.topic.clone(),
            log_time,
            reason,
        };
        let input = match role {
            Role::Skip => {
                self.counts.skipped += 1;
                return Ok(None);
            }
            Role::Scan => {
                self.decoded = LaserScan::decode(&message.data).map_err(|e| bad(e.to_string()))?;
                let mut scan = Box::new(Scan::<UST10LX_BEAMS>::default());
                let mapping =
                    map_laser_scan(&self.decoded, &self.target, &mut scan).map_err(|reason| {
                        ReplayError::Geometry {
                            topic: message.channel.topic.clone(),
                            reason,
                        }
                    })?;
                scan.stamp = stamp_of(&self.decoded.header, log_time);
                self.counts.scans += 1;
                match mapping {
                    BeamMapping::Exact => self.counts.scans_exact += 1,
                    BeamMapping::Resampled { .. } => self.counts.scans_resampled += 1,
                }
                ReplayInput::Scan(scan)
            }
            Role::Imu => {
                let m = Imu::decode(&message.data).map_err(|e| bad(e.to_string()))?;
                self.counts.imu += 1;
                ReplayInput::YawRate(Sample {
                    stamp: stamp_of(&m.header, log_time),
                    value: m.angular_velocity.z as f32,
                })
            }
            Role::Odom => {
                let m = Odometry::decode(&message.data).map_err(|e| bad(e.to_string()))?;
                self.counts.odom += 1;
                ReplayInput::Speed(Sample {
                    stamp: stamp_of(&m.header, log_time),
                    value: m.twist.twist.linear.x as f32,
                })
            }
            Role::Reset => {
                let m = <Header as RosMessage>::decode(&message.data)
                    .map_err(|e| bad(e.to_string()))?;
                self.counts.resets += 1;
                ReplayInput::Reset(stamp_of(&m, log_time))
            }
        };
        Ok(Some(input))
    }

    /// Checks, at the end of a file without a summary, that the topics were there.
    fn check_seen(&self) -> Result<(), ReplayError> {
        let available = || self.seen_topics.keys().cloned().collect::<Vec<_>>();
        let t = &self.topics;
        for (topic, required, role) in [
            (&t.scan, true, "scans"),
            (&t.imu, t.require_imu, "gyro"),
            (&t.odom, t.require_odom, "odometry"),
        ] {
            if required && !self.seen_topics.contains_key(topic.as_str()) {
                return Err(ReplayError::MissingTopic {
                    topic: topic.clone(),
                    role,
                    available: available(),
                });
            }
        }
        Ok(())
    }

    fn next_inner(&mut self) -> Result<Option<ReplayEvent>, ReplayError> {
        loop {
            if let Some(top) = self.pending.peek() {
                let Reverse((t, _)) = top.key;
                if self.done || t.saturating_add(REORDER_WINDOW_NS) < self.newest_log {
                    return Ok(self.pending.pop().map(|p| p.event));
                }
            } else if self.done {
                return Ok(None);
            }
            match self.messages.next() {
                None => {
                    self.done = true;
                    self.check_seen()?;
                }
                Some(Err(e)) => return Err(corrupt(e)),
                Some(Ok(message)) => {
                    self.counts.messages += 1;
                    let (first, _) = self
                        .counts
                        .log_span
                        .unwrap_or((message.log_time, message.log_time));
                    self.counts.log_span = Some((first, message.log_time));
                    let role = self.role(&message.channel)?;
                    if let Some(input) = self.decode(&message, role)? {
                        self.newest_log = self.newest_log.max(message.log_time);
                        self.arrivals += 1;
                        self.pending.push(Pending {
                            key: Reverse((message.log_time, self.arrivals)),
                            event: ReplayEvent {
                                log_time: message.log_time,
                                input,
                            },
                        });
                    }
                }
            }
        }
    }
}

impl<R: Read> Iterator for ReplayReader<R> {
    type Item = Result<ReplayEvent, ReplayError>;

    /// The next input in log-time order; after an error, `None`.
    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        match self.next_inner() {
            Ok(Some(e)) => Some(Ok(e)),
            Ok(None) => None,
            Err(e) => {
                self.failed = true;
                Some(Err(e))
            }
        }
    }
}
