//! Where demonstrations come from: tasks (ideal demos), DMPBBO text files, hx demonstration logs
//! (`/frame/virtual`), and ROS 2 rosbag2 MCAPs (CDR `geometry_msgs/msg/PoseArray` fingertip poses turned
//! into the virtual frame, eq. 1; `sensor_msgs/msg/JointState` read and name-checked for the caller).

use super::demo::Demo;
use super::ros;
use super::task::Task;
use crate::log::{msg, LogReader};
use crate::{Error, Result};
use nalgebra::Point3;
use std::path::Path;

/// Topic of the virtual object frame in hx demonstration logs.
pub const FRAME_TOPIC: &str = "/frame/virtual";
/// Default fingertip-pose topic of the Allegro driver (rosbag2).
pub const ROS_POSE_ARRAY_TOPIC: &str = "/allegroHand_0/pose_array";
/// Default joint-state topic of the Allegro driver (rosbag2).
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
    rosbag_fingertips(&r, topic)
}

fn rosbag_fingertips(r: &LogReader, topic: &str) -> Result<Demo> {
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
    Demo::from_samples(&src, samples)
}

/// Reads joint states (`sensor_msgs/msg/JointState`, CDR) from a rosbag2 MCAP on `topic`: per message the
/// log time (s) and the positions ordered as `expected` (e.g. [`ros::allegro_joint_names`]). Unknown or
/// missing joint names are errors naming them. Turning these into fingertips needs the hand kinematics.
pub fn read_rosbag_joint_states(
    path: &Path,
    topic: &str,
    expected: &[String],
) -> Result<Vec<(f64, Vec<f64>)>> {
    let r = LogReader::open(path)?;
    let src = format!("{}: {topic}", path.display());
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
    let hand = crate::hand::HandModel::allegro()?;
    let names = hand.joint_names();
    let src = format!("{}: {topic}", path.display());
    let mut samples = Vec::new();
    for (k, (t, q)) in read_rosbag_joint_states(path, topic, &names)?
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
    Demo::from_samples(&src, samples)
}

/// Options for [`load_demo`].
#[derive(Clone, Debug, PartialEq)]
pub struct SourceOptions {
    /// Sample rate of task demos, Hz.
    pub rate: f64,
    /// Fingertip PoseArray topic for rosbag2 files.
    pub pose_array_topic: String,
    /// Joint-state topic for rosbag2 files (Allegro joint names `joint_0.0`..`joint_15.0`).
    pub joint_states_topic: String,
}

impl Default for SourceOptions {
    fn default() -> Self {
        SourceOptions {
            rate: DEFAULT_RATE,
            pose_array_topic: ROS_POSE_ARRAY_TOPIC.into(),
            joint_states_topic: ROS_JOINT_STATES_TOPIC.into(),
        }
    }
}

/// Loads a demonstration from `spec`: `task:NAME` / an embedded task name / a task `.json` (sampled at
/// `opt.rate`), an `.mcap` (hx log with `/frame/virtual`, or a rosbag2 with fingertip PoseArrays), or
/// otherwise a DMPBBO text file.
pub fn load_demo(spec: &str, opt: &SourceOptions) -> Result<Demo> {
    let lower = spec.to_ascii_lowercase();
    if spec.starts_with("task:")
        || super::task::EMBEDDED.contains(&spec)
        || lower.ends_with(".json")
    {
        return Ok(Task::resolve(spec)?.sample(opt.rate));
    }
    if lower.ends_with(".mcap") {
        let r = LogReader::open(Path::new(spec))?;
        if r.has_topic(FRAME_TOPIC) {
            return demo_from_log(&r);
        }
        if r.has_topic(&opt.pose_array_topic) {
            return rosbag_fingertips(&r, &opt.pose_array_topic);
        }
        if r.has_topic(&opt.joint_states_topic) {
            return rosbag_joint_states(Path::new(spec), &opt.joint_states_topic);
        }
        let have: Vec<&str> = r.channels.iter().map(|c| c.topic.as_str()).collect();
        return Err(Error::invalid_found(
            spec,
            "topic",
            format!(
                "`{FRAME_TOPIC}` (hx.Pose), `{}` (geometry_msgs/msg/PoseArray) or `{}` (sensor_msgs/msg/JointState)",
                opt.pose_array_topic, opt.joint_states_topic
            ),
            format!("only [{}]", have.join(", ")),
        ));
    }
    super::demo::read_dmpbbo(Path::new(spec))
}
