//! Writing hx logs.

use super::ros2::{self, RosMessage};
use super::{to_nanos, LogFormat, Message, RunInfo, RUN_METADATA};
use crate::error::{Error, Result};
use std::collections::{BTreeMap, HashMap};
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The zstd level of run logs (level 0 of [`LogWriter::create_with`]): 1, zstd's fastest positive level.
/// The block compression is the largest part of what logging costs a run, and it runs at about a quarter of
/// the run's mean instructions per cycle (cache misses in zstd's hash table): level 1's table is 64 KiB
/// (hash log 14) against level 2's 256 KiB, which cuts the compression's share of a logged `hx sim` by about
/// 40 % for files about 15 % larger (docs/formats.md, "Size and cost").
pub const RUN_LOG_ZSTD_LEVEL: u32 = 1;

/// A channel of an open [`LogWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelId {
    id: u16,
}

/// Writes an hx log, in the ROS 2 profile ([`LogFormat::Ros2`], CDR messages through
/// [`LogWriter::ros_channel`] and [`LogWriter::write_ros`]) or in the JSON format of hx version-1 logs
/// ([`LogFormat::Json`], through [`LogWriter::channel`] and [`LogWriter::write`]). The file is written to a temporary file beside `path` and renamed into place by
/// [`LogWriter::finish`]; a writer dropped without `finish` leaves nothing behind.
pub struct LogWriter {
    path: PathBuf,
    writer: Option<mcap::Writer<BufWriter<tempfile::NamedTempFile>>>,
    schemas: HashMap<&'static str, u16>,
    topics: HashMap<String, (u16, &'static str)>,
    sequence: u32,
    buf: Vec<u8>,
    format: LogFormat,
}

impl LogWriter {
    /// Creates a ROS 2 log at `path` with the run's configuration as the `hx.run` metadata record.
    pub fn create(path: &Path, info: &RunInfo) -> Result<Self> {
        Self::create_with(path, info, 0)
    }

    /// Creates a log in the JSON format of hx version-1 logs (profile `""`, `jsonschema` schemas, `json`
    /// messages), as hx wrote them before the ROS 2 profile; hx still reads them.
    pub fn create_json(path: &Path, info: &RunInfo) -> Result<Self> {
        Self::create_in(path, info, 0, LogFormat::Json)
    }

    /// A log in `format` (zstd level as [`LogWriter::create_with`]).
    pub fn create_in(path: &Path, info: &RunInfo, level: u32, format: LogFormat) -> Result<Self> {
        Self::open(path, info, level, format)
    }

    /// The format of this log.
    pub fn format(&self) -> LogFormat {
        self.format
    }

    /// Like [`LogWriter::create`], with zstd at `level` (0: [`RUN_LOG_ZSTD_LEVEL`], fast; 19: compact, slow)
    /// and, for a non-zero level, 8 MiB chunks (larger chunks compress better). For files that are kept, e.g.
    /// shipped demos.
    pub fn create_with(path: &Path, info: &RunInfo, level: u32) -> Result<Self> {
        Self::open(path, info, level, LogFormat::Ros2)
    }

    fn open(path: &Path, info: &RunInfo, level: u32, format: LogFormat) -> Result<Self> {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        let tmp = crate::output::temp_file_in(&dir, ".mcap.tmp")?;
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_threads(0)
            .compression_level(if level == 0 {
                RUN_LOG_ZSTD_LEVEL
            } else {
                level
            })
            .chunk_size(if level > 0 {
                Some(8 << 20)
            } else {
                Some(mcap::WriteOptions::DEFAULT_CHUNK_SIZE)
            })
            .profile(format.profile())
            .library(format!("hx {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(tmp))
            .map_err(|e| Error::mcap(path, format!("cannot start the log: {e}")))?;
        writer
            .write_metadata(&mcap::records::Metadata {
                name: RUN_METADATA.to_string(),
                metadata: info.to_map(),
            })
            .map_err(|e| Error::mcap(path, format!("cannot write metadata: {e}")))?;
        Ok(LogWriter {
            path: path.to_path_buf(),
            writer: Some(writer),
            schemas: HashMap::new(),
            topics: HashMap::new(),
            sequence: 0,
            buf: Vec::with_capacity(512),
            format,
        })
    }

    fn inner(&mut self) -> Result<&mut mcap::Writer<BufWriter<tempfile::NamedTempFile>>> {
        let path = &self.path;
        self.writer
            .as_mut()
            .ok_or_else(|| Error::mcap(path, "the log is already finished"))
    }

    /// Adds (or returns the existing) channel for JSON messages of type `M` on `topic` (a JSON log only).
    pub fn channel<M: Message>(&mut self, topic: &str) -> Result<ChannelId> {
        self.require(LogFormat::Json, M::SCHEMA_NAME)?;
        if let Some((id, schema)) = self.topics.get(topic) {
            if *schema != M::SCHEMA_NAME {
                return Err(Error::mcap(
                    &self.path,
                    format!(
                        "topic {topic} already carries {schema}, not {}",
                        M::SCHEMA_NAME
                    ),
                ));
            }
            return Ok(ChannelId { id: *id });
        }
        let path = self.path.clone();
        let schema_id = match self.schemas.get(M::SCHEMA_NAME) {
            Some(id) => *id,
            None => {
                let data = serde_json::to_vec(&M::schema())
                    .map_err(|e| Error::mcap(&path, e.to_string()))?;
                let id = self
                    .inner()?
                    .add_schema(M::SCHEMA_NAME, "jsonschema", &data)
                    .map_err(|e| {
                        Error::mcap(&path, format!("cannot add schema {}: {e}", M::SCHEMA_NAME))
                    })?;
                self.schemas.insert(M::SCHEMA_NAME, id);
                id
            }
        };
        let id = self
            .inner()?
            .add_channel(schema_id, topic, "json", &BTreeMap::new())
            .map_err(|e| Error::mcap(&path, format!("cannot add channel {topic}: {e}")))?;
        self.topics.insert(topic.to_string(), (id, M::SCHEMA_NAME));
        Ok(ChannelId { id })
    }

    fn require(&self, format: LogFormat, schema: &str) -> Result<()> {
        if self.format == format {
            return Ok(());
        }
        Err(Error::mcap(
            &self.path,
            format!(
                "a {} log takes no {schema} messages",
                self.format.profile_name()
            ),
        ))
    }

    /// Adds (or returns the existing) channel for CDR messages of type `M` on `topic` (a ROS 2 log only),
    /// its `ros2msg` schema embedded.
    pub fn ros_channel<M: RosMessage>(&mut self, topic: &str) -> Result<ChannelId> {
        let name = M::DEF.name;
        self.require(LogFormat::Ros2, name)?;
        if let Some((id, schema)) = self.topics.get(topic) {
            if *schema != name {
                return Err(Error::mcap(
                    &self.path,
                    format!("topic {topic} already carries {schema}, not {name}"),
                ));
            }
            return Ok(ChannelId { id: *id });
        }
        let path = self.path.clone();
        let schema_id = match self.schemas.get(name) {
            Some(id) => *id,
            None => {
                let text = M::DEF.schema_text();
                let id = self
                    .inner()?
                    .add_schema(name, "ros2msg", text.as_bytes())
                    .map_err(|e| Error::mcap(&path, format!("cannot add schema {name}: {e}")))?;
                self.schemas.insert(name, id);
                id
            }
        };
        let id = self
            .inner()?
            .add_channel(schema_id, topic, "cdr", &BTreeMap::new())
            .map_err(|e| Error::mcap(&path, format!("cannot add channel {topic}: {e}")))?;
        self.topics.insert(topic.to_string(), (id, name));
        Ok(ChannelId { id })
    }

    /// Writes one CDR message at time `t` (s since the start of the run; the log time is `t` in ns, the
    /// message's stamp).
    pub fn write_ros<M: RosMessage>(&mut self, channel: ChannelId, t: f64, msg: &M) -> Result<()> {
        self.write_wire(channel, t, msg)
    }

    /// Writes one CDR message at time `t` in a borrowed wire form of the channel's type (the same bytes as
    /// [`LogWriter::write_ros`] with the owned message, see [`ros2::wire`]).
    pub fn write_wire<S: serde::Serialize>(
        &mut self,
        channel: ChannelId,
        t: f64,
        msg: &S,
    ) -> Result<()> {
        let mut buf = std::mem::take(&mut self.buf);
        if let Err(e) = ros2::encode_into(msg, &mut buf) {
            self.buf = buf;
            return Err(Error::mcap(
                &self.path,
                format!("cannot encode a message: {e}"),
            ));
        }
        self.put(channel, t, buf)
    }

    /// Writes one JSON message at time `t` (s since the start of the run).
    pub fn write<M: Message>(&mut self, channel: ChannelId, t: f64, msg: &M) -> Result<()> {
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        let r = serde_json::to_writer(&mut buf, msg);
        if let Err(e) = r {
            self.buf = buf;
            return Err(Error::mcap(
                &self.path,
                format!("cannot encode a message: {e}"),
            ));
        }
        self.put(channel, t, buf)
    }

    fn put(&mut self, channel: ChannelId, t: f64, buf: Vec<u8>) -> Result<()> {
        let nanos = to_nanos(t);
        let header = mcap::records::MessageHeader {
            channel_id: channel.id,
            sequence: self.sequence,
            log_time: nanos,
            publish_time: nanos,
        };
        self.sequence = self.sequence.wrapping_add(1);
        let r = match self.writer.as_mut() {
            Some(w) => w
                .write_to_known_channel(&header, &buf)
                .map_err(|e| Error::mcap(&self.path, format!("cannot write a message: {e}"))),
            None => Err(Error::mcap(&self.path, "the log is already finished")),
        };
        self.buf = buf;
        r
    }

    /// Adds another metadata record (e.g. results known only at the end of a run).
    pub fn metadata(&mut self, name: &str, values: BTreeMap<String, String>) -> Result<()> {
        let path = self.path.clone();
        self.inner()?
            .write_metadata(&mcap::records::Metadata {
                name: name.to_string(),
                metadata: values,
            })
            .map_err(|e| Error::mcap(&path, format!("cannot write metadata: {e}")))
    }

    /// Finishes the file (summary, footer) and renames it into place.
    pub fn finish(mut self) -> Result<()> {
        let path = self.path.clone();
        let mut writer = self
            .writer
            .take()
            .ok_or_else(|| Error::mcap(&path, "the log is already finished"))?;
        writer
            .finish()
            .map_err(|e| Error::mcap(&path, format!("cannot finish the log: {e}")))?;
        let buffered = writer.into_inner();
        let tmp = buffered
            .into_inner()
            .map_err(|e| Error::io(&path, e.into_error()))?;
        tmp.as_file().sync_all().map_err(|e| Error::io(&path, e))?;
        tmp.persist(&path).map_err(|e| Error::io(&path, e.error))?;
        Ok(())
    }
}
