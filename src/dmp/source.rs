//! Where demonstrations come from: tasks (ideal demos), DMPBBO text files, hx demonstration logs
//! (`/frame/virtual`), and ROS 2 rosbag2 MCAPs (CDR `geometry_msgs/msg/PoseArray` fingertip poses turned
//! into the virtual frame, eq. 1; `sensor_msgs/msg/JointState` read and name-checked for the caller).

use super::demo::Demo;
use super::ros;
use super::task::Task;
use crate::log::{msg, LogReader};
use crate::{Error, Result};
use nalgebra::{Isometry3, Point3};
use std::path::Path;

/// Topic of the virtual object frame in hx demonstration logs.
pub const FRAME_TOPIC: &str = "/frame/virtual";
/// Fingertip-pose topic of the Allegro driver (rosbag2).
pub const ROS_POSE_ARRAY_TOPIC: &str = "/allegroHand_0/pose_array";
/// Joint-state topic of the Allegro driver (rosbag2).
pub const ROS_JOINT_STATES_TOPIC: &str = "/allegroHand_0/joint_states";
/// Default rate of ideal task demonstrations and the thinning rate of dense demos, Hz.
pub const DEFAULT_RATE: f64 = 100.0;

/// Reads the virtual-frame trajectory (`/frame/virtual`, `hx.Pose`) of an hx demonstration log.
pub fn read_hx_mcap(path: &Path) -> Result<Demo> {
    let r = LogReader::open(path)?;
    demo_from_log(&r)
}

fn demo_from_log(r: &LogReader) -> Result<Demo> {
    let src = r.path().display().to_string();
    let msgs = r.read::<msg::Pose>(FRAME_TOPIC)?;
    Demo::from_samples(
        &format!("{src}: {FRAME_TOPIC}"),
        msgs.into_iter().map(|(t, p)| (t, p.isometry())).collect(),
    )
}

/// Reads fingertip poses (`geometry_msgs/msg/PoseArray`, CDR) from a rosbag2 MCAP on `topic` and turns the
/// fingertip positions of each message into the virtual object frame (eq. 1, `hx::frame`, default centre).
/// Times are the messages' log times, seconds.
pub fn read_rosbag_fingertips(path: &Path, topic: &str) -> Result<Demo> {
    let r = LogReader::open(path)?;
    let src = format!("{}: {topic}", r.path().display());
    Demo::from_samples(&src, rosbag_fingertip_samples(&r, topic)?)
}

/// Per PoseArray message on `topic`: its log time (s) and the virtual frame of its fingertip positions.
fn rosbag_fingertip_samples(r: &LogReader, topic: &str) -> Result<Vec<(f64, Isometry3<f64>)>> {
    let src = format!("{}: {topic}", r.path().display());
    let mut samples = Vec::new();
    let mut k = 0usize;
    r.for_each_typed(topic, ros::POSE_ARRAY_SCHEMA, "cdr", |t_ns, data| {
        let m = ros::decode_pose_array(data, &format!("{src}[{k}]"))?;
        let tips: Vec<Point3<f64>> = m
            .poses
            .iter()
            .map(|p| Point3::new(p.position.x, p.position.y, p.position.z))
            .collect();
        let frame = crate::frame::virtual_frame(&tips, Default::default()).map_err(|e| {
            Error::invalid_found(
                &src,
                format!("message {k}"),
                "fingertip poses that define a virtual frame",
                e,
            )
        })?;
        samples.push((t_ns as f64 * 1e-9, frame));
        k += 1;
        Ok(())
    })?;
    Ok(samples)
}

/// Reads joint states (`sensor_msgs/msg/JointState`, CDR) from a rosbag2 MCAP on `topic`: per message the
/// log time (s) and the positions ordered as `expected` (e.g. [`ros::allegro_joint_names`]). Unknown or
/// missing joint names are errors naming them. Turning these into fingertips needs the hand kinematics.
pub fn read_rosbag_joint_states(
    path: &Path,
    topic: &str,
    expected: &[String],
) -> Result<Vec<(f64, Vec<f64>)>> {
    joint_positions_of(&LogReader::open(path)?, topic, expected)
}

fn joint_positions_of(
    r: &LogReader,
    topic: &str,
    expected: &[String],
) -> Result<Vec<(f64, Vec<f64>)>> {
    let src = format!("{}: {topic}", r.path().display());
    let mut out = Vec::new();
    r.for_each_typed(topic, ros::JOINT_STATE_SCHEMA, "cdr", |t_ns, data| {
        let s = format!("{src}[{}]", out.len());
        let m = ros::decode_joint_state(data, &s)?;
        out.push((t_ns as f64 * 1e-9, ros::joint_positions(&m, expected, &s)?));
        Ok(())
    })?;
    Ok(out)
}

/// A demonstration from Allegro joint states in a rosbag2 MCAP: per message the fingertips by the embedded
/// Allegro URDF's forward kinematics (palm frame), then the virtual frame (eq. 1, mid-range).
pub fn rosbag_joint_states(path: &Path, topic: &str) -> Result<Demo> {
    let r = LogReader::open(path)?;
    let src = format!("{}: {topic}", path.display());
    Demo::from_samples(&src, rosbag_joint_samples(&r, topic)?)
}

/// Per JointState message on `topic`: its log time (s) and the virtual frame of the Allegro fingertips.
fn rosbag_joint_samples(r: &LogReader, topic: &str) -> Result<Vec<(f64, Isometry3<f64>)>> {
    let hand = crate::hand::HandModel::allegro()?;
    let names = hand.joint_names();
    let src = format!("{}: {topic}", r.path().display());
    let mut samples = Vec::new();
    for (k, (t, q)) in joint_positions_of(r, topic, &names)?
        .into_iter()
        .enumerate()
    {
        let q = nalgebra::DVector::from_vec(q);
        let tips = hand.tip_positions(&q);
        let frame =
            crate::frame::virtual_frame(&tips, crate::frame::Centre::MidRange).map_err(|e| {
                Error::invalid_found(
                    format!("{src}[{k}]"),
                    "position",
                    "joint angles whose fingertips define a virtual frame",
                    e,
                )
            })?;
        samples.push((t, frame));
    }
    Ok(samples)
}

/// Options for [`load_demo`].
#[derive(Clone, Debug, PartialEq)]
pub struct SourceOptions {
    /// Sample rate of task demos, Hz.
    pub rate: f64,
    /// The rosbag2 channel to learn from (`--topic`): its schema (PoseArray or JointState) chooses the decoder.
    /// `None`: the bag's one `geometry_msgs/msg/PoseArray` channel, else its one `sensor_msgs/msg/JointState`
    /// channel, whatever their topics ([`choose_ros_channel`]).
    pub topic: Option<String>,
}

impl Default for SourceOptions {
    fn default() -> Self {
        SourceOptions {
            rate: DEFAULT_RATE,
            topic: None,
        }
    }
}

/// A rosbag2 channel a demonstration is read from, by what its schema says it holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RosChannel {
    /// Fingertip poses (`geometry_msgs/msg/PoseArray`) on this topic.
    Fingertips(String),
    /// Allegro joint states (`sensor_msgs/msg/JointState`) on this topic.
    Joints(String),
}

/// The channel of a rosbag2 to learn from, chosen by schema name and CDR encoding: the given `topic` (whose
/// schema picks the decoder), or else the one PoseArray channel, or else the one JointState channel. Several
/// candidates, or none, are errors naming the file and the channels.
pub fn choose_ros_channel(r: &LogReader, topic: Option<&str>) -> Result<RosChannel> {
    let src = r.path().display().to_string();
    let listing = || {
        let have: Vec<String> = r
            .channels
            .iter()
            .map(|c| {
                format!(
                    "{} ({}, {})",
                    crate::error::escape(&c.topic),
                    crate::error::escape(&c.schema_name),
                    crate::error::escape(&c.message_encoding)
                )
            })
            .collect();
        format!("[{}]", have.join(", "))
    };
    if let Some(t) = topic {
        let chans: Vec<_> = r.channels.iter().filter(|c| c.topic == t).collect();
        let Some(c) = chans.first() else {
            return Err(Error::invalid_found(
                &src,
                "--topic",
                format!("a channel named `{}`", crate::error::escape(t)),
                format!("only {}", listing()),
            ));
        };
        r.check_channels(t, &c.schema_name, "cdr")?;
        return match c.schema_name.as_str() {
            ros::POSE_ARRAY_SCHEMA => Ok(RosChannel::Fingertips(t.to_string())),
            ros::JOINT_STATE_SCHEMA => Ok(RosChannel::Joints(t.to_string())),
            other => Err(Error::invalid_found(
                &src,
                format!("channel {} schema", crate::error::escape(t)),
                format!(
                    "{} or {} (CDR)",
                    ros::POSE_ARRAY_SCHEMA,
                    ros::JOINT_STATE_SCHEMA
                ),
                crate::error::escape(other),
            )),
        };
    }
    for (schema, make) in [
        (
            ros::POSE_ARRAY_SCHEMA,
            RosChannel::Fingertips as fn(String) -> RosChannel,
        ),
        (ros::JOINT_STATE_SCHEMA, RosChannel::Joints),
    ] {
        let mut topics: Vec<&str> = r
            .channels
            .iter()
            .filter(|c| c.schema_name == schema && c.message_encoding == "cdr")
            .map(|c| c.topic.as_str())
            .collect();
        topics.dedup();
        match topics.as_slice() {
            [] => continue,
            [one] => return Ok(make(one.to_string())),
            many => {
                let names: Vec<String> = many.iter().map(|t| crate::error::escape(t)).collect();
                return Err(Error::invalid_found(
                    &src,
                    "topic",
                    format!("one {schema} channel, or `--topic` to choose one"),
                    format!("{} of them: {}", names.len(), names.join(", ")),
                ));
            }
        }
    }
    Err(Error::invalid_found(
        &src,
        "topic",
        format!(
            "`{FRAME_TOPIC}` (hx.Pose), a {} channel or a {} channel (CDR)",
            ros::POSE_ARRAY_SCHEMA,
            ros::JOINT_STATE_SCHEMA
        ),
        format!("only {}", listing()),
    ))
}

/// Largest number of MCAP files of one rosbag2 directory.
pub const MAX_BAG_FILES: usize = 1000;

/// The MCAP files of a demonstration given as `path`: the file itself, or for a rosbag2 directory (a
/// `metadata.yaml` with `storage_identifier: mcap` beside the recording's `.mcap` files) its `.mcap` files in
/// the order of their split index (`bag_0.mcap`, `bag_1.mcap`, ..., by the number before `.mcap`).
pub fn bag_files(path: &Path) -> Result<Vec<std::path::PathBuf>> {
    if !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let src = path.display().to_string();
    let meta = path.join("metadata.yaml");
    if !meta.is_file() {
        return Err(Error::invalid(
            &src,
            "metadata.yaml",
            "a rosbag2 directory (metadata.yaml and the bag's .mcap files) or a file",
        ));
    }
    let text = String::from_utf8_lossy(&crate::output::read_input(
        &meta,
        crate::output::InputKind::Json,
    )?)
    .into_owned();
    let storage = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("storage_identifier:"))
        .map(|v| v.trim().trim_matches(|c| c == '"' || c == '\'').to_string());
    if storage.as_deref() != Some("mcap") {
        return Err(Error::invalid_found(
            meta.display().to_string(),
            "storage_identifier",
            "mcap (convert other bags with `ros2 bag convert`)",
            crate::error::escape(storage.as_deref().unwrap_or("none")),
        ));
    }
    let entries = std::fs::read_dir(path).map_err(|e| Error::io(path, e))?;
    let mut files: Vec<(u64, String, std::path::PathBuf)> = Vec::new();
    for e in entries {
        let p = e.map_err(|e| Error::io(path, e))?.path();
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !name.to_ascii_lowercase().ends_with(".mcap") || !p.is_file() {
            continue;
        }
        let stem = &name[..name.len() - 5];
        let digits: String = stem
            .chars()
            .rev()
            .take_while(|c| c.is_ascii_digit())
            .collect();
        let index = digits
            .chars()
            .rev()
            .collect::<String>()
            .parse()
            .unwrap_or(0);
        files.push((index, name, p));
        if files.len() > MAX_BAG_FILES {
            return Err(Error::invalid(
                &src,
                "files",
                format!("at most {MAX_BAG_FILES} .mcap files"),
            ));
        }
    }
    if files.is_empty() {
        return Err(Error::invalid(
            &src,
            "files",
            "at least one .mcap file beside metadata.yaml",
        ));
    }
    files.sort();
    Ok(files.into_iter().map(|f| f.2).collect())
}

/// Loads a demonstration from `spec`: `task:NAME` / an embedded task name / a task `.json` (sampled at
/// `opt.rate`), an `.mcap` or a rosbag2 directory (an hx log with `/frame/virtual`, or a rosbag2 with fingertip
/// PoseArrays or Allegro joint states, [`choose_ros_channel`]), or otherwise a DMPBBO text file.
pub fn load_demo(spec: &str, opt: &SourceOptions) -> Result<Demo> {
    let lower = spec.to_ascii_lowercase();
    if spec.starts_with("task:")
        || super::task::EMBEDDED.contains(&spec)
        || lower.ends_with(".json")
    {
        return Ok(Task::resolve(spec)?.sample(opt.rate));
    }
    let path = Path::new(spec);
    if !(lower.ends_with(".mcap") || path.is_dir()) {
        return super::demo::read_dmpbbo(path);
    }
    let mut samples = Vec::new();
    let mut channel: Option<RosChannel> = None;
    for f in bag_files(path)? {
        let r = LogReader::open(&f)?;
        if r.has_topic(FRAME_TOPIC) && opt.topic.is_none() && channel.is_none() {
            return demo_from_log(&r);
        }
        let c = choose_ros_channel(&r, opt.topic.as_deref())?;
        if channel.as_ref().is_some_and(|prev| *prev != c) {
            return Err(Error::invalid_found(
                f.display().to_string(),
                "topic",
                format!("the channel of the bag's first file ({channel:?})"),
                format!("{c:?}"),
            ));
        }
        samples.extend(match &c {
            RosChannel::Fingertips(t) => rosbag_fingertip_samples(&r, t)?,
            RosChannel::Joints(t) => rosbag_joint_samples(&r, t)?,
        });
        channel = Some(c);
    }
    Demo::from_samples(spec, samples)
}
