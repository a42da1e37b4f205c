//! The MCAP log layer: a writer and a reader for hx's own channels.
//!
//! hx logs (version 2) are MCAP files in the ROS 2 profile: CDR messages (`message_encoding = "cdr"`) with
//! `ros2msg` schemas, standard ROS 2 types wherever one exists and `hx_msgs/msg/*` for the rest
//! ([`ros2`]), written through the channels of [`RunChannels`]; zstd-compressed chunks; a metadata record
//! `hx.run` with the run's configuration ([`RunInfo`]) and one `hx.log` with the log's version and finger
//! names. hx still reads version-1 logs (profile `""`, JSON messages, JSON Schemas; [`msg`]). The layout
//! is documented in `docs/formats.md`.
//!
//! Time: every message is stamped with seconds since the start of the run (simulated time for the
//! simulator); the MCAP log and publish times are `round(t * 1e9)` nanoseconds.

mod channels;
pub mod frames;
mod from_ros2;
pub mod msg;
mod reader;
pub mod ros2;
pub mod scene;
mod writer;

pub use channels::{
    quant, rate_due, wrench_topic, HandFrames, PoseTopic, Resolution, RunChannels, Topics,
    ANGLE_RESOLUTION, FORCE_RESOLUTION, JOINT_STATE_RATE, POSE_RATE, POSITION_RESOLUTION,
};
pub use reader::{ChannelInfo, ChunkCache, LogReader};
pub use writer::{ChannelId, LogWriter, RUN_LOG_ZSTD_LEVEL};

use crate::error::{Error, Result};
use std::collections::BTreeMap;

/// Name of the metadata record that holds a run's [`RunInfo`].
pub const RUN_METADATA: &str = "hx.run";
/// MCAP profile of hx logs.
pub const PROFILE: &str = "ros2";
/// Name of the metadata record with the log's version (`version`) and finger names (`fingers`).
pub const LOG_METADATA: &str = "hx.log";
/// The version of the logs hx writes (in [`LOG_METADATA`]); version-1 logs have no such record.
pub const LOG_VERSION: &str = "2";

/// The two formats of hx logs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogFormat {
    /// Version 2: the ROS 2 profile, CDR messages, `ros2msg` schemas.
    Ros2,
    /// Version 1: JSON messages with JSON Schemas, profile `""` (read for older files).
    Json,
}

impl LogFormat {
    /// The MCAP header's profile.
    pub fn profile(self) -> &'static str {
        match self {
            LogFormat::Ros2 => PROFILE,
            LogFormat::Json => "",
        }
    }

    fn profile_name(self) -> &'static str {
        match self {
            LogFormat::Ros2 => "ROS 2",
            LogFormat::Json => "JSON (version 1)",
        }
    }
}

/// A message type that can be written to and read from an hx log.
pub trait Message: serde::Serialize + serde::de::DeserializeOwned + Send {
    /// The schema name, e.g. `hx.Pose` or `foxglove.FrameTransforms`.
    const SCHEMA_NAME: &'static str;
    /// A JSON Schema describing the message.
    fn schema() -> serde_json::Value;
    /// The messages on `topic` of a version-2 (ROS 2) log, as `(t, message)` (`t` in seconds).
    fn read_ros2(r: &LogReader, topic: &str) -> Result<Vec<(f64, Self)>>;
}

/// The configuration of a run, stored as the MCAP metadata record `hx.run`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RunInfo {
    /// hx version that wrote the file.
    pub hx_version: String,
    /// The command line (space-separated arguments).
    pub command: String,
    /// Random seed of the run, if any.
    pub seed: Option<u64>,
    /// Input files and their roles (e.g. `object -> data/objects/obj2.json`).
    pub inputs: BTreeMap<String, String>,
    /// Anything else (e.g. `object`, `task`, `method`, `outcome`).
    pub extra: BTreeMap<String, String>,
}

impl RunInfo {
    /// A run info for this hx version and the given command line.
    pub fn new(command: impl Into<String>) -> Self {
        RunInfo {
            hx_version: env!("CARGO_PKG_VERSION").to_string(),
            command: command.into(),
            ..Default::default()
        }
    }

    /// Flattens to the MCAP metadata map: `hx_version`, `command`, `seed`, `input.<role>`, and the extra
    /// keys as they are.
    pub fn to_map(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert("hx_version".to_string(), self.hx_version.clone());
        m.insert("command".to_string(), self.command.clone());
        if let Some(s) = self.seed {
            m.insert("seed".to_string(), s.to_string());
        }
        for (k, v) in &self.inputs {
            m.insert(format!("input.{k}"), v.clone());
        }
        for (k, v) in &self.extra {
            m.insert(k.clone(), v.clone());
        }
        m
    }

    /// Reads back [`RunInfo::to_map`]'s layout; `source` names the file in errors.
    pub fn from_map(source: &str, m: &BTreeMap<String, String>) -> Result<Self> {
        let get = |k: &str| {
            m.get(k).cloned().ok_or_else(|| {
                Error::invalid(source, format!("metadata {RUN_METADATA}.{k}"), "a value")
            })
        };
        let seed = match m.get("seed") {
            Some(s) => Some(s.parse::<u64>().map_err(|_| {
                Error::invalid_found(
                    source,
                    format!("metadata {RUN_METADATA}.seed"),
                    "an unsigned integer",
                    s,
                )
            })?),
            None => None,
        };
        let mut info = RunInfo {
            hx_version: get("hx_version")?,
            command: get("command")?,
            seed,
            ..Default::default()
        };
        for (k, v) in m {
            if let Some(role) = k.strip_prefix("input.") {
                info.inputs.insert(role.to_string(), v.clone());
            } else if !matches!(k.as_str(), "hx_version" | "command" | "seed") {
                info.extra.insert(k.clone(), v.clone());
            }
        }
        Ok(info)
    }
}

/// Seconds to MCAP nanoseconds (negative times clamp to 0).
pub fn to_nanos(t: f64) -> u64 {
    if t <= 0.0 {
        0
    } else {
        (t * 1e9).round() as u64
    }
}
