//! Reading MCAP files: any valid MCAP for inspection, hx's own channels as typed messages.

use super::{Message, RunInfo, RUN_METADATA};
use crate::error::{Error, Result};
use mcap::records::Record;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What a file says about one channel, and what its messages are.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// Channel id in the file.
    pub id: u16,
    /// Topic.
    pub topic: String,
    /// Message encoding, e.g. `json` or `cdr`.
    pub message_encoding: String,
    /// Schema name, e.g. `hx.Pose` or `sensor_msgs/msg/JointState` (empty without a schema).
    pub schema_name: String,
    /// Schema encoding, e.g. `jsonschema` or `ros2msg` (empty without a schema).
    pub schema_encoding: String,
    /// Schema text (lossy UTF-8), e.g. the `ros2msg` definition.
    pub schema_text: String,
    /// Number of messages.
    pub count: u64,
    /// Log time of the first message (ns), if any.
    pub first_time: Option<u64>,
    /// Log time of the last message (ns), if any.
    pub last_time: Option<u64>,
}

/// A whole MCAP file in memory, scanned once: header, channels with message counts, metadata records.
/// Truncated or corrupted files are an [`Error::Mcap`] (exit code 2), never a panic.
pub struct LogReader {
    path: PathBuf,
    bytes: Vec<u8>,
    /// The header's profile (e.g. `ros2`, or empty).
    pub profile: String,
    /// The header's library (the writer).
    pub library: String,
    /// Channels in id order.
    pub channels: Vec<ChannelInfo>,
    /// Metadata records (name, key/values) in file order.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
}

/// Every record of an MCAP buffer in file order, chunks flattened. Unlike `mcap::read::ChunkFlattener` it
/// bounds record lengths, so a corrupted length field is an error instead of a huge allocation.
struct Records<'a> {
    buf: &'a [u8],
    reader: mcap::sans_io::LinearReader,
}

impl<'a> Records<'a> {
    fn new(buf: &'a [u8]) -> Self {
        // A record (even inside a decompressed chunk) larger than this is a corrupted length.
        let limit = buf.len().max(1 << 20).saturating_mul(16);
        Records {
            buf,
            reader: mcap::sans_io::LinearReader::new_with_options(
                mcap::sans_io::LinearReaderOptions::default().with_record_length_limit(limit),
            ),
        }
    }
}

impl Iterator for Records<'_> {
    type Item = mcap::McapResult<Record<'static>>;

    fn next(&mut self) -> Option<Self::Item> {
        use mcap::sans_io::LinearReadEvent;
        while let Some(event) = self.reader.next_event() {
            match event {
                Ok(LinearReadEvent::ReadRequest(need)) => {
                    let len = need.min(self.buf.len());
                    self.reader.insert(len).copy_from_slice(&self.buf[..len]);
                    self.reader.notify_read(len);
                    self.buf = &self.buf[len..];
                }
                Ok(LinearReadEvent::Record { data, opcode }) => {
                    return Some(mcap::parse_record(opcode, data).map(|r| r.into_owned()))
                }
                Err(e) => return Some(Err(e)),
            }
        }
        None
    }
}

fn corrupt(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::mcap(
        path,
        format!("not a readable MCAP file (truncated or corrupted?): {e}"),
    )
}

impl LogReader {
    /// Reads and scans `path`.
    pub fn open(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        Self::from_bytes(path, bytes)
    }

    /// Scans an MCAP held in memory; `path` names it in errors.
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> Result<Self> {
        let mut profile = String::new();
        let mut library = String::new();
        let mut schemas: BTreeMap<u16, (String, String, String)> = BTreeMap::new();
        let mut channels: BTreeMap<u16, ChannelInfo> = BTreeMap::new();
        let mut metadata = Vec::new();
        let mut in_summary = false;
        for rec in Records::new(&bytes) {
            match rec.map_err(|e| corrupt(path, e))? {
                Record::Header(h) => {
                    profile = h.profile;
                    library = h.library;
                }
                Record::Schema { header, data } => {
                    schemas.entry(header.id).or_insert_with(|| {
                        (
                            header.name,
                            header.encoding,
                            String::from_utf8_lossy(&data).into_owned(),
                        )
                    });
                }
                Record::Channel(c) => {
                    if channels.contains_key(&c.id) {
                        continue;
                    }
                    let (schema_name, schema_encoding, schema_text) = if c.schema_id == 0 {
                        Default::default()
                    } else {
                        schemas.get(&c.schema_id).cloned().ok_or_else(|| {
                            corrupt(
                                path,
                                format!(
                                    "channel {} refers to unknown schema {}",
                                    c.topic, c.schema_id
                                ),
                            )
                        })?
                    };
                    channels.insert(
                        c.id,
                        ChannelInfo {
                            id: c.id,
                            topic: c.topic,
                            message_encoding: c.message_encoding,
                            schema_name,
                            schema_encoding,
                            schema_text,
                            count: 0,
                            first_time: None,
                            last_time: None,
                        },
                    );
                }
                Record::Message { header, .. } => {
                    let ch = channels.get_mut(&header.channel_id).ok_or_else(|| {
                        corrupt(
                            path,
                            format!("message on unknown channel {}", header.channel_id),
                        )
                    })?;
                    ch.count += 1;
                    let t = header.log_time;
                    ch.first_time = Some(ch.first_time.map_or(t, |f| f.min(t)));
                    ch.last_time = Some(ch.last_time.map_or(t, |l| l.max(t)));
                }
                Record::Metadata(m) if !in_summary => metadata.push((m.name, m.metadata)),
                Record::DataEnd(_) => in_summary = true,
                _ => {}
            }
        }
        Ok(LogReader {
            path: path.to_path_buf(),
            bytes,
            profile,
            library,
            channels: channels.into_values().collect(),
            metadata,
        })
    }

    /// The file this reader reads.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The run configuration (`hx.run` metadata), if the file has one.
    pub fn info(&self) -> Result<Option<RunInfo>> {
        match self.metadata.iter().find(|(n, _)| n == RUN_METADATA) {
            Some((_, m)) => RunInfo::from_map(&self.path.display().to_string(), m).map(Some),
            None => Ok(None),
        }
    }

    /// A metadata record by name.
    pub fn metadata_record(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, m)| m)
    }

    /// Whether a channel with this topic exists.
    pub fn has_topic(&self, topic: &str) -> bool {
        self.channels.iter().any(|c| c.topic == topic)
    }

    /// The channels on `topic`; an error naming the file and topic if there is none.
    pub fn require_topic(&self, topic: &str) -> Result<Vec<&ChannelInfo>> {
        let chans: Vec<_> = self.channels.iter().filter(|c| c.topic == topic).collect();
        if chans.is_empty() {
            let have: Vec<_> = self.channels.iter().map(|c| c.topic.as_str()).collect();
            return Err(Error::invalid_found(
                self.path.display().to_string(),
                format!("channel {topic}"),
                "a channel with this topic",
                format!("only [{}]", have.join(", ")),
            ));
        }
        Ok(chans)
    }

    /// Calls `f(log_time_ns, data)` for every message on `topic`, in file order, whatever its encoding.
    pub fn for_each_raw(
        &self,
        topic: &str,
        mut f: impl FnMut(u64, &[u8]) -> Result<()>,
    ) -> Result<()> {
        let ids: Vec<u16> = self.require_topic(topic)?.iter().map(|c| c.id).collect();
        for rec in Records::new(&self.bytes) {
            if let Record::Message { header, data } = rec.map_err(|e| corrupt(&self.path, e))? {
                if ids.contains(&header.channel_id) {
                    f(header.log_time, &data)?;
                }
            }
        }
        Ok(())
    }

    /// All messages of type `M` on `topic` as `(t, message)` with `t` in seconds. Checks that the channel
    /// exists, is JSON-encoded with schema `M::SCHEMA_NAME`, and that every message parses.
    pub fn read<M: Message>(&self, topic: &str) -> Result<Vec<(f64, M)>> {
        let source = self.path.display().to_string();
        for c in self.require_topic(topic)? {
            if c.schema_name != M::SCHEMA_NAME {
                return Err(Error::invalid_found(
                    &source,
                    format!("channel {topic} schema"),
                    format!("schema {}", M::SCHEMA_NAME),
                    format!("`{}`", c.schema_name),
                ));
            }
            if c.message_encoding != "json" {
                return Err(Error::invalid_found(
                    &source,
                    format!("channel {topic} message encoding"),
                    "json",
                    format!("`{}`", c.message_encoding),
                ));
            }
        }
        let mut out = Vec::new();
        self.for_each_raw(topic, |log_time, data| {
            let msg: M = serde_json::from_slice(data).map_err(|e| {
                Error::invalid_found(
                    &source,
                    format!("channel {topic} message #{}", out.len()),
                    format!("a {} message", M::SCHEMA_NAME),
                    e,
                )
            })?;
            out.push((log_time as f64 * 1e-9, msg));
            Ok(())
        })?;
        Ok(out)
    }
}
