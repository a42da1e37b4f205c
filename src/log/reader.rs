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
    /// Log time of the first message (ns), if any.
    pub start_ns: Option<u64>,
    /// Log time of the last message (ns), if any.
    pub end_ns: Option<u64>,
    /// Chunk indexes of the summary in file order (empty when the file was scanned), for parallel reads.
    chunks: Vec<mcap::records::ChunkIndex>,
}

/// Calls `f` with every record of an MCAP buffer in file order, chunks flattened, borrowing the record's
/// data (no copy per message). Unlike `mcap::read::ChunkFlattener` it bounds record lengths, so a corrupted
/// length field is an error instead of a huge allocation.
fn for_each_record(path: &Path, buf: &[u8], f: impl FnMut(Record<'_>) -> Result<()>) -> Result<()> {
    for_each_record_in(path, buf, true, f)
}

/// [`for_each_record`] over a whole file (`magic`) or over a slice of records without the magic bytes.
fn for_each_record_in(
    path: &Path,
    buf: &[u8],
    magic: bool,
    mut f: impl FnMut(Record<'_>) -> Result<()>,
) -> Result<()> {
    use mcap::sans_io::LinearReadEvent;
    // A record (even inside a decompressed chunk) larger than this is a corrupted length.
    let limit = buf.len().max(1 << 20).saturating_mul(16);
    let mut reader = mcap::sans_io::LinearReader::new_with_options(
        mcap::sans_io::LinearReaderOptions::default()
            .with_record_length_limit(limit)
            .with_skip_start_magic(!magic)
            .with_skip_end_magic(!magic),
    );
    let mut rest = buf;
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| corrupt(path, e))? {
            LinearReadEvent::ReadRequest(need) => {
                let len = need.min(rest.len());
                reader.insert(len).copy_from_slice(&rest[..len]);
                reader.notify_read(len);
                rest = &rest[len..];
            }
            LinearReadEvent::Record { data, opcode } => {
                f(mcap::parse_record(opcode, data).map_err(|e| corrupt(path, e))?)?
            }
        }
    }
    Ok(())
}

/// The summary section and its statistics, if the file has both and they parse.
fn read_summary(bytes: &[u8]) -> Option<(mcap::Summary, mcap::records::Statistics)> {
    let summary = mcap::Summary::read(bytes).ok()??;
    let stats = summary.stats.clone()?;
    Some((summary, stats))
}

/// Profile and library of the header record that follows the leading magic.
fn read_header(path: &Path, bytes: &[u8]) -> Result<(String, String)> {
    let magic = mcap::MAGIC;
    if bytes.len() < magic.len() + 9 || &bytes[..magic.len()] != magic {
        return Err(corrupt(path, "no MCAP magic at the start"));
    }
    let rest = &bytes[magic.len()..];
    let op = rest[0];
    let len = u64::from_le_bytes(
        rest[1..9]
            .try_into()
            .map_err(|_| corrupt(path, "short header"))?,
    );
    let body = rest
        .get(9..)
        .and_then(|b| b.get(..usize::try_from(len).ok()?))
        .ok_or_else(|| corrupt(path, "the header record runs past the end"))?;
    match mcap::parse_record(op, body).map_err(|e| corrupt(path, e))? {
        Record::Header(h) => Ok((h.profile, h.library)),
        _ => Err(corrupt(path, "the first record is not a header")),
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

    /// Reads an MCAP held in memory; `path` names it in errors. A file with a summary section (schemas,
    /// channels, statistics, metadata indexes) is described from it; a file without one is scanned whole.
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> Result<Self> {
        if let Some(summary) = read_summary(&bytes) {
            return Self::from_summary(path, bytes, summary);
        }
        Self::scan(path, bytes)
    }

    fn from_summary(
        path: &Path,
        bytes: Vec<u8>,
        summary: (mcap::Summary, mcap::records::Statistics),
    ) -> Result<Self> {
        let (summary, stats) = summary;
        let (profile, library) = read_header(path, &bytes)?;
        let mut channels: Vec<ChannelInfo> = summary
            .channels
            .values()
            .map(|c| {
                let (schema_name, schema_encoding, schema_text) = match &c.schema {
                    Some(s) => (
                        s.name.clone(),
                        s.encoding.clone(),
                        String::from_utf8_lossy(&s.data).into_owned(),
                    ),
                    None => Default::default(),
                };
                ChannelInfo {
                    id: c.id,
                    topic: c.topic.clone(),
                    message_encoding: c.message_encoding.clone(),
                    schema_name,
                    schema_encoding,
                    schema_text,
                    count: stats
                        .channel_message_counts
                        .get(&c.id)
                        .copied()
                        .unwrap_or(0),
                }
            })
            .collect();
        channels.sort_by_key(|c| c.id);
        let mut metadata = Vec::new();
        let mut indexes = summary.metadata_indexes.clone();
        indexes.sort_by_key(|i| i.offset);
        for idx in &indexes {
            let in_file = idx
                .offset
                .checked_add(idx.length)
                .is_some_and(|end| end <= bytes.len() as u64);
            if !in_file {
                return Err(corrupt(path, "a metadata index points outside the file"));
            }
            let m = mcap::read::metadata(&bytes, idx).map_err(|e| corrupt(path, e))?;
            metadata.push((m.name, m.metadata));
        }
        let any = stats.message_count > 0;
        let mut chunks = summary.chunk_indexes.clone();
        chunks.sort_by_key(|c| c.chunk_start_offset);
        let in_file = chunks.iter().all(|c| {
            c.chunk_start_offset
                .checked_add(c.chunk_length)
                .is_some_and(|end| end <= bytes.len() as u64)
        });
        if !in_file {
            return Err(corrupt(path, "a chunk index points outside the file"));
        }
        Ok(LogReader {
            path: path.to_path_buf(),
            bytes,
            profile,
            library,
            channels,
            metadata,
            start_ns: any.then_some(stats.message_start_time),
            end_ns: any.then_some(stats.message_end_time),
            chunks,
        })
    }

    fn scan(path: &Path, bytes: Vec<u8>) -> Result<Self> {
        let mut profile = String::new();
        let mut library = String::new();
        let mut schemas: BTreeMap<u16, (String, String, String)> = BTreeMap::new();
        let mut channels: BTreeMap<u16, ChannelInfo> = BTreeMap::new();
        let mut metadata = Vec::new();
        let mut in_summary = false;
        let (mut start_ns, mut end_ns) = (None, None);
        for_each_record(path, &bytes, |rec| {
            match rec {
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
                        return Ok(());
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
                    start_ns = Some(start_ns.map_or(t, |f: u64| f.min(t)));
                    end_ns = Some(end_ns.map_or(t, |l: u64| l.max(t)));
                }
                Record::Metadata(m) if !in_summary => metadata.push((m.name, m.metadata)),
                Record::DataEnd(_) => in_summary = true,
                _ => {}
            }
            Ok(())
        })?;
        Ok(LogReader {
            path: path.to_path_buf(),
            bytes,
            profile,
            library,
            channels: channels.into_values().collect(),
            metadata,
            start_ns,
            end_ns,
            chunks: Vec::new(),
        })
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
        for_each_record(&self.path, &self.bytes, |rec| match rec {
            Record::Message { header, data } if ids.contains(&header.channel_id) => {
                f(header.log_time, &data)
            }
            _ => Ok(()),
        })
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
        let parse = |k: usize, log_time: u64, data: &[u8]| -> Result<(f64, M)> {
            let msg: M = serde_json::from_slice(data).map_err(|e| {
                Error::invalid_found(
                    &source,
                    format!("channel {topic} message #{k}"),
                    format!("a {} message", M::SCHEMA_NAME),
                    e,
                )
            })?;
            Ok((log_time as f64 * 1e-9, msg))
        };
        if self.chunks.is_empty() {
            let mut out = Vec::new();
            self.for_each_raw(topic, |log_time, data| {
                out.push(parse(out.len(), log_time, data)?);
                Ok(())
            })?;
            return Ok(out);
        }
        // Chunks are independent: decompress and parse them in parallel, keep the file order. (A chunk's
        // message index offsets name the channels it holds; chunks without the topic are skipped.)
        use rayon::prelude::*;
        let ids: Vec<u16> = self.require_topic(topic)?.iter().map(|c| c.id).collect();
        let per_chunk: Vec<Result<Vec<(f64, M)>>> = self
            .chunks
            .par_iter()
            .filter(|c| {
                c.message_index_offsets.is_empty()
                    || ids
                        .iter()
                        .any(|id| c.message_index_offsets.contains_key(id))
            })
            .map(|c| {
                let start = c.chunk_start_offset as usize;
                let slice = &self.bytes[start..start + c.chunk_length as usize];
                let mut out = Vec::new();
                for_each_record_in(&self.path, slice, false, |rec| {
                    if let Record::Message { header, data } = rec {
                        if ids.contains(&header.channel_id) {
                            out.push(parse(out.len(), header.log_time, &data)?);
                        }
                    }
                    Ok(())
                })?;
                Ok(out)
            })
            .collect();
        let mut out = Vec::new();
        for chunk in per_chunk {
            out.extend(chunk?);
        }
        Ok(out)
    }
}
