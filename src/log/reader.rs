//! Reading MCAP files: any valid MCAP for inspection, hx's own channels as typed messages.

use super::ros2::{self, RosMessage};
use super::{Message, RunInfo, LOG_METADATA, LOG_VERSION, RUN_METADATA};
use crate::error::{Error, Result};
use scan::Rec;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod scan;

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
}

/// A whole MCAP file in memory, checked once: frame, every record's lengths, CRCs, every chunk (decompressed
/// to its declared size and CRC-checked), message counts against the summary's statistics. Truncated or
/// corrupted files are an [`Error::Mcap`] (exit code 2) naming the file and the byte offset, never a panic, a
/// huge allocation or a partial read. Messages are read through the same bounded walker (`scan`).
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
    /// Log time of the first message (ns), if any.
    pub start_ns: Option<u64>,
    /// Log time of the last message (ns), if any.
    pub end_ns: Option<u64>,
    /// The file's top-level records in file order.
    layout: scan::Layout,
    /// The decompressed records of each chunk item, by item index ([`ChunkCache::Keep`]; empty otherwise).
    chunks: Vec<Option<Vec<u8>>>,
}

/// What a [`LogReader`] keeps of a file's chunks once it has checked them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChunkCache {
    /// Nothing: each read of messages decompresses the chunks again (memory: the file's size).
    Drop,
    /// The decompressed chunks: the checks and every read decompress each chunk once between them (memory:
    /// the file's size plus its uncompressed size). For readers that go over the messages, e.g. evaluation.
    Keep,
}

fn corrupt(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::mcap(
        path,
        format!("not a readable MCAP file (truncated or corrupted?): {e}"),
    )
}

/// What one top-level item (a chunk or a record) holds, for the scan in [`LogReader::from_bytes`].
#[derive(Default)]
struct ItemScan {
    header: Option<(String, String)>,
    schemas: Vec<(u16, String, String, String)>,
    channels: Vec<(u16, u16, String, String)>,
    counts: BTreeMap<u16, u64>,
    times: Option<(u64, u64)>,
    metadata: Vec<(String, BTreeMap<String, String>)>,
    stats: Option<(u64, BTreeMap<u16, u64>)>,
}

fn scan_item(
    path: &Path,
    bytes: &[u8],
    item: &scan::Item,
    cache: ChunkCache,
) -> Result<(ItemScan, Option<Vec<u8>>)> {
    let mut s = ItemScan::default();
    let mut visit = |rec: Rec<'_>| -> Result<()> {
        match rec {
            Rec::Header { profile, library } => s.header = Some((profile, library)),
            Rec::Schema {
                id,
                name,
                encoding,
                data,
            } => s.schemas.push((
                id,
                name,
                encoding,
                String::from_utf8_lossy(data).into_owned(),
            )),
            Rec::Channel {
                id,
                schema_id,
                topic,
                message_encoding,
            } => s.channels.push((id, schema_id, topic, message_encoding)),
            Rec::Message {
                channel_id,
                log_time: t,
                ..
            } => {
                *s.counts.entry(channel_id).or_insert(0) += 1;
                s.times = Some(s.times.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
            }
            Rec::Metadata { name, map } => s.metadata.push((name, map)),
            Rec::Statistics {
                message_count,
                channel_counts,
            } => s.stats = Some((message_count, channel_counts)),
            Rec::Other => {}
        }
        Ok(())
    };
    let kept = match (item, cache) {
        (scan::Item::Chunk(c), ChunkCache::Keep) => {
            let data = scan::open_chunk(path, bytes, c)?.into_owned();
            scan::for_each_in_records(path, c.offset(), &data, &mut visit)?;
            Some(data)
        }
        _ => {
            scan::for_each_in_item(path, bytes, item, &mut visit)?;
            None
        }
    };
    Ok((s, kept))
}

impl LogReader {
    /// Reads (size-capped, see [`crate::output::read_input`]) and checks `path`.
    pub fn open(path: &Path) -> Result<Self> {
        Self::open_with(path, ChunkCache::Drop)
    }

    /// [`LogReader::open`], keeping what `cache` says of the chunks.
    pub fn open_with(path: &Path, cache: ChunkCache) -> Result<Self> {
        let bytes = crate::output::read_input(path, crate::output::InputKind::Mcap)?;
        Self::from_bytes_with(path, bytes, cache)
    }

    /// Checks an MCAP held in memory; `path` names it in errors. Every chunk is decompressed and checked
    /// once here (in parallel); channels, message counts and times are what the records say, and must agree
    /// with the summary's statistics when the file has them.
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> Result<Self> {
        Self::from_bytes_with(path, bytes, ChunkCache::Drop)
    }

    /// [`LogReader::from_bytes`], keeping what `cache` says of the chunks.
    pub fn from_bytes_with(path: &Path, bytes: Vec<u8>, cache: ChunkCache) -> Result<Self> {
        use rayon::prelude::*;
        let layout = scan::layout(path, &bytes)?;
        let scans: Vec<Result<(ItemScan, Option<Vec<u8>>)>> = layout
            .items
            .par_iter()
            .map(|item| scan_item(path, &bytes, item, cache))
            .collect();
        let mut chunks = Vec::new();
        let (mut profile, mut library) = (String::new(), String::new());
        let mut schemas: BTreeMap<u16, (String, String, String)> = BTreeMap::new();
        let mut defs: BTreeMap<u16, (u16, String, String)> = BTreeMap::new();
        let mut counts: BTreeMap<u16, u64> = BTreeMap::new();
        let mut times: Option<(u64, u64)> = None;
        let mut metadata = Vec::new();
        let mut stats = None;
        for s in scans {
            let (s, kept) = s?;
            if cache == ChunkCache::Keep {
                chunks.push(kept);
            }
            if let Some((p, l)) = s.header {
                (profile, library) = (p, l);
            }
            for (id, name, enc, text) in s.schemas {
                schemas.entry(id).or_insert((name, enc, text));
            }
            for (id, schema_id, topic, enc) in s.channels {
                defs.entry(id).or_insert((schema_id, topic, enc));
            }
            for (id, n) in s.counts {
                *counts.entry(id).or_insert(0) += n;
            }
            if let Some((a, b)) = s.times {
                times = Some(times.map_or((a, b), |(x, y)| (x.min(a), y.max(b))));
            }
            metadata.extend(s.metadata);
            if s.stats.is_some() {
                stats = s.stats;
            }
        }
        if let Some(id) = counts.keys().find(|id| !defs.contains_key(id)) {
            return Err(corrupt(path, format!("messages on unknown channel {id}")));
        }
        let mut channels = Vec::with_capacity(defs.len());
        for (id, (schema_id, topic, message_encoding)) in defs {
            let (schema_name, schema_encoding, schema_text) = if schema_id == 0 {
                Default::default()
            } else {
                schemas.get(&schema_id).cloned().ok_or_else(|| {
                    corrupt(
                        path,
                        format!("channel {topic:?} refers to unknown schema {schema_id}"),
                    )
                })?
            };
            channels.push(ChannelInfo {
                id,
                topic,
                message_encoding,
                schema_name,
                schema_encoding,
                schema_text,
                count: counts.get(&id).copied().unwrap_or(0),
            });
        }
        if let Some((total, per_channel)) = stats {
            let found: u64 = counts.values().sum();
            let per_channel: BTreeMap<u16, u64> =
                per_channel.into_iter().filter(|(_, n)| *n > 0).collect();
            if total != found || per_channel != counts {
                return Err(corrupt(
                    path,
                    format!(
                        "the summary's statistics count {total} messages, the chunks and records hold {found} \
                         (or the per-channel counts differ)"
                    ),
                ));
            }
        }
        Ok(LogReader {
            path: path.to_path_buf(),
            bytes,
            profile,
            library,
            channels,
            metadata,
            start_ns: times.map(|t| t.0),
            end_ns: times.map(|t| t.1),
            layout,
            chunks,
        })
    }

    /// Calls `f` with the records of item `k` of the layout: a kept chunk from memory, any other item from
    /// the file's bytes.
    fn for_each_record(&self, k: usize, f: impl FnMut(Rec<'_>) -> Result<()>) -> Result<()> {
        let item = &self.layout.items[k];
        match (item, self.chunks.get(k).and_then(|c| c.as_deref())) {
            (scan::Item::Chunk(c), Some(data)) => {
                scan::for_each_in_records(&self.path, c.offset(), data, f)
            }
            _ => scan::for_each_in_item(&self.path, &self.bytes, item, f),
        }
    }

    /// The whole file's bytes, as read.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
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
        for k in 0..self.layout.items.len() {
            self.for_each_record(k, |rec| match rec {
                Rec::Message {
                    channel_id,
                    log_time,
                    data,
                } if ids.contains(&channel_id) => f(log_time, data),
                _ => Ok(()),
            })?;
        }
        Ok(())
    }

    /// [`LogReader::for_each_raw`] on a channel that must have schema `schema_name` and message encoding
    /// `encoding` (e.g. `sensor_msgs/msg/JointState`, `cdr`); otherwise an error naming the file, the
    /// topic and what the channel has.
    pub fn for_each_typed(
        &self,
        topic: &str,
        schema_name: &str,
        encoding: &str,
        f: impl FnMut(u64, &[u8]) -> Result<()>,
    ) -> Result<()> {
        self.check_channels(topic, schema_name, encoding)?;
        self.for_each_raw(topic, f)
    }

    /// Checks that every channel on `topic` has schema `schema_name` and message encoding `encoding`.
    pub fn check_channels(&self, topic: &str, schema_name: &str, encoding: &str) -> Result<()> {
        for c in self.require_topic(topic)? {
            if c.schema_name != schema_name || c.message_encoding != encoding {
                return Err(Error::invalid_found(
                    self.path.display().to_string(),
                    format!("channel {topic} schema"),
                    format!("schema {schema_name} with message encoding {encoding}"),
                    format!(
                        "schema `{}` with message encoding `{}`",
                        crate::error::escape(&c.schema_name),
                        crate::error::escape(&c.message_encoding)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// `f(channel_id, log_time_ns, data)` for every message on the channels `ids`, chunks in parallel,
    /// results in file order. `f` stops its chunk at its first error; `bad(channel, k, e)` turns it into the
    /// error, `k` being the message's index among the messages of its channel.
    pub fn map_messages<T: Send, E: Send>(
        &self,
        ids: &[u16],
        f: impl Fn(u16, u64, &[u8]) -> std::result::Result<T, E> + Sync,
        bad: impl Fn(&ChannelInfo, usize, E) -> Error,
    ) -> Result<Vec<(u16, T)>> {
        use rayon::prelude::*;
        type Out<T, E> = Vec<(u16, std::result::Result<T, E>)>;
        let per_item: Vec<Result<Out<T, E>>> = self
            .layout
            .items
            .par_iter()
            .enumerate()
            .map(|(k, _)| {
                let mut out: Out<T, E> = Vec::new();
                let mut failed = false;
                self.for_each_record(k, |rec| {
                    if let Rec::Message {
                        channel_id,
                        log_time,
                        data,
                    } = rec
                    {
                        if !failed && ids.contains(&channel_id) {
                            let r = f(channel_id, log_time, data);
                            failed = r.is_err();
                            out.push((channel_id, r));
                        }
                    }
                    Ok(())
                })?;
                Ok(out)
            })
            .collect();
        let mut seen: BTreeMap<u16, usize> = BTreeMap::new();
        let mut out = Vec::new();
        for item in per_item {
            for (id, r) in item? {
                let k = seen.entry(id).or_insert(0);
                match r {
                    Ok(v) => out.push((id, v)),
                    Err(e) => {
                        let ch = self.channels.iter().find(|c| c.id == id);
                        return Err(match ch {
                            Some(c) => bad(c, *k, e),
                            None => corrupt(&self.path, format!("message on unknown channel {id}")),
                        });
                    }
                }
                *k += 1;
            }
        }
        Ok(out)
    }

    /// Whether every channel on `topic` is CDR-encoded (a ROS 2 channel); false when there is none.
    pub fn is_cdr(&self, topic: &str) -> bool {
        let mut chans = self.channels.iter().filter(|c| c.topic == topic).peekable();
        chans.peek().is_some() && chans.all(|c| c.message_encoding == "cdr")
    }

    /// The finger names of a version-2 log (metadata `hx.log`, key `fingers`), checking its version.
    pub fn log_fingers(&self) -> Result<Vec<String>> {
        let source = self.path.display().to_string();
        let m = self.metadata_record(LOG_METADATA).ok_or_else(|| {
            Error::invalid(
                &source,
                format!("metadata {LOG_METADATA}"),
                "the log's version record (an hx version-2 log)",
            )
        })?;
        match m.get("version") {
            Some(v) if v == LOG_VERSION => {}
            other => {
                return Err(Error::invalid_found(
                    &source,
                    format!("metadata {LOG_METADATA}.version"),
                    format!("version {LOG_VERSION}"),
                    format!("{other:?}"),
                ))
            }
        }
        let f = m.get("fingers").ok_or_else(|| {
            Error::invalid(
                &source,
                format!("metadata {LOG_METADATA}.fingers"),
                "the comma-separated finger names",
            )
        })?;
        Ok(f.split(',')
            .filter(|s| !s.is_empty())
            .map(str::to_string)
            .collect())
    }

    /// All CDR messages of type `M` on `topic` as `(log time ns, message)`, in file order. Checks that the
    /// channel exists with schema `M::DEF.name` and encoding `cdr`, and that every message decodes (an error
    /// names the file, the channel, the message's index and type).
    pub fn read_ros<M: RosMessage>(&self, topic: &str) -> Result<Vec<(u64, M)>> {
        let source = self.path.display().to_string();
        let name = M::DEF.name;
        self.check_channels(topic, name, "cdr")?;
        let ids: Vec<u16> = self.require_topic(topic)?.iter().map(|c| c.id).collect();
        let out = self.map_messages(
            &ids,
            |_, log_time, data| ros2::decode_raw::<M>(data).map(|m| (log_time, m)),
            |_, k, e| {
                Error::invalid_found(
                    &source,
                    format!("channel {topic} message #{k}"),
                    format!("a valid CDR {name}"),
                    e,
                )
            },
        )?;
        Ok(out.into_iter().map(|(_, m)| m).collect())
    }

    /// All messages of type `M` on `topic` as `(t, message)` with `t` in seconds, from a version-2 (ROS 2,
    /// [`Message::read_ros2`]) or a version-1 (JSON) log. For JSON, checks that the channel exists, is
    /// JSON-encoded with schema `M::SCHEMA_NAME`, and that every message parses.
    pub fn read<M: Message>(&self, topic: &str) -> Result<Vec<(f64, M)>> {
        if self.is_cdr(topic) {
            return M::read_ros2(self, topic);
        }
        let source = self.path.display().to_string();
        self.check_channels(topic, M::SCHEMA_NAME, "json")?;
        let ids: Vec<u16> = self.require_topic(topic)?.iter().map(|c| c.id).collect();
        let out = self.map_messages(
            &ids,
            |_, log_time, data| {
                serde_json::from_slice::<M>(data).map(|m| (log_time as f64 * 1e-9, m))
            },
            |_, k, e| {
                Error::invalid_found(
                    &source,
                    format!("channel {topic} message #{k}"),
                    format!("a {} message", M::SCHEMA_NAME),
                    e,
                )
            },
        )?;
        Ok(out.into_iter().map(|(_, m)| m).collect())
    }
}
