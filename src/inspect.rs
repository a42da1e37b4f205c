//! `hx inspect`: a profile of any MCAP file (hx's own, ROS 2 rosbag2, or another writer's).

use crate::error::Result;
use crate::log::LogReader;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

/// One channel of an inspected file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ChannelSummary {
    /// Channel id.
    pub id: u16,
    /// Topic.
    pub topic: String,
    /// Message encoding.
    pub message_encoding: String,
    /// Schema name (empty without schema).
    pub schema_name: String,
    /// Schema encoding (empty without schema).
    pub schema_encoding: String,
    /// Number of messages.
    pub messages: u64,
}

/// What `hx inspect` reports about a file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileSummary {
    /// The file.
    pub path: String,
    /// Header profile.
    pub profile: String,
    /// Header library.
    pub library: String,
    /// Total number of messages.
    pub messages: u64,
    /// First log time (ns since the epoch of the file's clock), if any message.
    pub start_ns: Option<u64>,
    /// Last log time (ns), if any message.
    pub end_ns: Option<u64>,
    /// `end - start` in seconds (0 without messages).
    pub duration_s: f64,
    /// Channels in id order.
    pub channels: Vec<ChannelSummary>,
    /// Metadata records: name -> key/values.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
}

/// Reads and summarises `path`.
pub fn inspect(path: &Path) -> Result<FileSummary> {
    Ok(summarise(&LogReader::open(path)?))
}

/// Summarises an already opened file.
pub fn summarise(r: &LogReader) -> FileSummary {
    let (start_ns, end_ns) = (r.start_ns, r.end_ns);
    let duration_s = match (start_ns, end_ns) {
        (Some(a), Some(b)) => (b - a) as f64 * 1e-9,
        _ => 0.0,
    };
    FileSummary {
        path: r.path().display().to_string(),
        profile: r.profile.clone(),
        library: r.library.clone(),
        messages: r.channels.iter().map(|c| c.count).sum(),
        start_ns,
        end_ns,
        duration_s,
        channels: r
            .channels
            .iter()
            .map(|c| ChannelSummary {
                id: c.id,
                topic: c.topic.clone(),
                message_encoding: c.message_encoding.clone(),
                schema_name: c.schema_name.clone(),
                schema_encoding: c.schema_encoding.clone(),
                messages: c.count,
            })
            .collect(),
        metadata: r.metadata.clone(),
    }
}

fn time(ns: Option<u64>) -> String {
    match ns {
        Some(n) => format!("{}.{:09} s", n / 1_000_000_000, n % 1_000_000_000),
        None => "-".to_string(),
    }
}

impl fmt::Display for FileSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let or_none = |s: &str| {
            if s.is_empty() {
                "(none)".to_string()
            } else {
                s.to_string()
            }
        };
        writeln!(f, "file:     {}", self.path)?;
        writeln!(f, "profile:  {}", or_none(&self.profile))?;
        writeln!(f, "library:  {}", or_none(&self.library))?;
        writeln!(f, "messages: {}", self.messages)?;
        writeln!(f, "start:    {}", time(self.start_ns))?;
        writeln!(f, "end:      {}", time(self.end_ns))?;
        writeln!(f, "duration: {:.3} s", self.duration_s)?;
        writeln!(f, "channels: {}", self.channels.len())?;
        let w = self
            .channels
            .iter()
            .map(|c| c.topic.len())
            .max()
            .unwrap_or(5)
            .max(5);
        if !self.channels.is_empty() {
            writeln!(
                f,
                "  {:>3}  {:<w$}  {:>9}  {:<8}  {:<10}  schema",
                "id", "topic", "messages", "encoding", "schema enc"
            )?;
        }
        for c in &self.channels {
            writeln!(
                f,
                "  {:>3}  {:<w$}  {:>9}  {:<8}  {:<10}  {}",
                c.id,
                c.topic,
                c.messages,
                c.message_encoding,
                or_none(&c.schema_encoding),
                or_none(&c.schema_name)
            )?;
        }
        writeln!(f, "metadata: {}", self.metadata.len())?;
        for (name, m) in &self.metadata {
            writeln!(f, "  {name}")?;
            for (k, v) in m {
                writeln!(f, "    {k} = {v}")?;
            }
        }
        Ok(())
    }
}
