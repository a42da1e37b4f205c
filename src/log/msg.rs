//! hx's standard log messages. Positions and forces are in the palm frame (SI units); quaternions are
//! `[x, y, z, w]`. Each message carries `t`, seconds since the start of the run.

use super::{from_ros2, LogReader, Message};
use crate::error::Result;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

/// Topic of [`JointState`] messages.
pub const JOINT_STATES: &str = "/hand/joint_states";
/// Topic of measured [`Fingertips`].
pub const TIPS: &str = "/hand/tips";
/// Topic of commanded fingertip forces ([`TipCommand`]).
pub const COMMAND: &str = "/hand/command";
/// Topic of the marker-tracked object pose ([`Pose`]).
pub const OBJECT_MARKER: &str = "/object/marker";
/// Topic of the simulator's true object pose ([`Pose`]).
pub const OBJECT_TRUE: &str = "/object/true";
/// Topic of the desired object pose ([`Pose`]).
pub const OBJECT_DESIRED: &str = "/object/desired";
/// Topic of the virtual object frame computed from the fingertips ([`Pose`]).
pub const VIRTUAL_FRAME: &str = "/frame/virtual";
/// Topic of stage and trial events ([`Event`]).
pub const EVENTS: &str = "/events";
/// Topic of the frame transforms (`tf2_msgs/msg/TFMessage`; version 1: [`FrameTransforms`]).
pub const TF: &str = "/tf";
/// Topic of the fixed frame transforms (`tf2_msgs/msg/TFMessage`).
pub const TF_STATIC: &str = "/tf_static";
/// Topic of the 3D scene (`visualization_msgs/msg/MarkerArray`).
pub const SCENE: &str = "/scene";
/// Topic of the object's shape (`visualization_msgs/msg/MarkerArray`, once).
pub const SCENE_OBJECT: &str = "/scene/object";
/// Topic of the friction cones' geometry (`visualization_msgs/msg/MarkerArray`, when the cones change).
pub const SCENE_CONES: &str = "/scene/cones";

fn number_array(n: usize) -> Value {
    json!({"type": "array", "items": {"type": "number"}, "minItems": n, "maxItems": n})
}

fn schema_object(title: &str, properties: Value, required: &[&str]) -> Value {
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "type": "object",
        "properties": properties,
        "required": required,
    })
}

/// Joint encoder readings (like `sensor_msgs/JointState`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    /// Time (s).
    pub t: f64,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions (rad or m).
    pub position: Vec<f64>,
    /// Velocities (rad/s or m/s).
    pub velocity: Vec<f64>,
    /// Efforts: applied torques (N m) or forces (N).
    pub effort: Vec<f64>,
}

impl Message for JointState {
    const SCHEMA_NAME: &'static str = "hx.JointState";
    fn read_ros2(r: &LogReader, topic: &str) -> Result<Vec<(f64, Self)>> {
        from_ros2::joints(r, topic)
    }
    fn schema() -> Value {
        let nums = json!({"type": "array", "items": {"type": "number"}});
        schema_object(
            Self::SCHEMA_NAME,
            json!({"t": {"type": "number"}, "name": {"type": "array", "items": {"type": "string"}},
                   "position": nums, "velocity": nums, "effort": nums}),
            &["t", "name", "position", "velocity", "effort"],
        )
    }
}

/// Measured fingertips: contact points, force sensor readings and touch flags, one entry per finger.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fingertips {
    /// Time (s).
    pub t: f64,
    /// Contact points (m).
    pub position: Vec<[f64; 3]>,
    /// Force sensor readings: force applied to the object (N).
    pub force: Vec<[f64; 3]>,
    /// Touch flags.
    pub touch: Vec<bool>,
}

impl Message for Fingertips {
    const SCHEMA_NAME: &'static str = "hx.Fingertips";
    fn read_ros2(r: &LogReader, topic: &str) -> Result<Vec<(f64, Self)>> {
        from_ros2::tips(r, topic)
    }
    fn schema() -> Value {
        let vecs = json!({"type": "array", "items": number_array(3)});
        schema_object(
            Self::SCHEMA_NAME,
            json!({"t": {"type": "number"}, "position": vecs, "force": vecs,
                   "touch": {"type": "array", "items": {"type": "boolean"}}}),
            &["t", "position", "force", "touch"],
        )
    }
}

/// Commanded fingertip forces and how they were obtained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TipCommand {
    /// Time (s).
    pub t: f64,
    /// Commanded force per finger (N).
    pub force: Vec<[f64; 3]>,
    /// Where the forces came from, e.g. `solved`, `fallback`, `vsf`, `balanced`.
    pub status: String,
    /// Solver time (s), 0 when no solver ran.
    pub solve_time_s: f64,
}

impl Message for TipCommand {
    const SCHEMA_NAME: &'static str = "hx.TipCommand";
    fn read_ros2(r: &LogReader, topic: &str) -> Result<Vec<(f64, Self)>> {
        from_ros2::commands(r, topic)
    }
    fn schema() -> Value {
        schema_object(
            Self::SCHEMA_NAME,
            json!({"t": {"type": "number"}, "force": {"type": "array", "items": number_array(3)},
                   "status": {"type": "string"}, "solve_time_s": {"type": "number"}}),
            &["t", "force", "status", "solve_time_s"],
        )
    }
}

/// A pose: position (m) and orientation quaternion `[x, y, z, w]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Time (s).
    pub t: f64,
    /// Position (m).
    pub position: [f64; 3],
    /// Unit quaternion `[x, y, z, w]`.
    pub orientation: [f64; 4],
}

impl Pose {
    /// The pose of an isometry at time `t`.
    pub fn from_isometry(t: f64, iso: &Isometry3<f64>) -> Self {
        let p = iso.translation.vector;
        let q = iso.rotation.quaternion();
        Pose {
            t,
            position: [p.x, p.y, p.z],
            orientation: [q.i, q.j, q.k, q.w],
        }
    }

    /// The isometry of this pose (the quaternion is normalised).
    pub fn isometry(&self) -> Isometry3<f64> {
        let [x, y, z, w] = self.orientation;
        Isometry3::from_parts(
            Translation3::new(self.position[0], self.position[1], self.position[2]),
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        )
    }
}

impl Message for Pose {
    const SCHEMA_NAME: &'static str = "hx.Pose";
    fn read_ros2(r: &LogReader, topic: &str) -> Result<Vec<(f64, Self)>> {
        from_ros2::poses(r, topic)
    }
    fn schema() -> Value {
        schema_object(
            Self::SCHEMA_NAME,
            json!({"t": {"type": "number"}, "position": number_array(3), "orientation": number_array(4)}),
            &["t", "position", "orientation"],
        )
    }
}

/// A stage or trial event (exploration stages, grasp phases, failures).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Time (s).
    pub t: f64,
    /// The stage it belongs to.
    pub stage: Stage,
    /// What happened.
    pub kind: EventKind,
    /// The finger concerned, if any.
    #[serde(default)]
    pub finger: Option<usize>,
    /// Free-form details.
    #[serde(default)]
    pub data: Value,
}

/// The stage of a run an [`Event`] belongs to (its `stage` field, in snake case: `stage1`, `hold`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// An exploration as a whole (`start`, `ground_truth`, `abort`, `end`).
    Explore,
    /// Exploration stage 1, the centre-bound grasp (Alg. 1).
    Stage1,
    /// Exploration probes of the fingers that did not slip in stage 1.
    Probe,
    /// Exploration stage 2, the cone search (Alg. 2).
    Stage2,
    /// Manipulation: the hold before the lift.
    Hold,
    /// Manipulation: the lift.
    Lift,
    /// Manipulation: the hold after the lift.
    Settle,
    /// Manipulation: the task.
    Task,
    /// A recorded demonstration.
    Demonstration,
}

impl Stage {
    /// Its name in logs and progress lines.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Explore => "explore",
            Stage::Stage1 => "stage1",
            Stage::Probe => "probe",
            Stage::Stage2 => "stage2",
            Stage::Hold => "hold",
            Stage::Lift => "lift",
            Stage::Settle => "settle",
            Stage::Task => "task",
            Stage::Demonstration => "demonstration",
        }
    }
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What an [`Event`] says happened (its `kind` field, in snake case: `trial_start`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// A stage (or the run) starts.
    Start,
    /// A stage (or the run) ends.
    End,
    /// An exploration stopped on a safety check (`data.reason`).
    Abort,
    /// The simulator's ground truth at the start of an exploration (`data`: normals, mu).
    GroundTruth,
    /// A force trial starts (`data`: trial, searched, anchors, directions, flags; docs/explore.md).
    TrialStart,
    /// A force trial ends (`data`: trial, `reason`).
    TrialEnd,
    /// A finger slipped online (`finger`).
    Slip,
    /// A regrasp starts.
    RegraspStart,
    /// A regrasp ends (`data`: converged, max_error_m).
    RegraspEnd,
    /// A manipulation run lost the object (`data.reason`).
    Failure,
}

impl EventKind {
    /// Its name in logs (`trial_start`, ...).
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Start => "start",
            EventKind::End => "end",
            EventKind::Abort => "abort",
            EventKind::GroundTruth => "ground_truth",
            EventKind::TrialStart => "trial_start",
            EventKind::TrialEnd => "trial_end",
            EventKind::Slip => "slip",
            EventKind::RegraspStart => "regrasp_start",
            EventKind::RegraspEnd => "regrasp_end",
            EventKind::Failure => "failure",
        }
    }

    /// The kind of a name.
    pub fn from_name(s: &str) -> Option<EventKind> {
        ALL_KINDS.iter().copied().find(|k| k.name() == s)
    }
}

const ALL_KINDS: [EventKind; 10] = [
    EventKind::Start,
    EventKind::End,
    EventKind::Abort,
    EventKind::GroundTruth,
    EventKind::TrialStart,
    EventKind::TrialEnd,
    EventKind::Slip,
    EventKind::RegraspStart,
    EventKind::RegraspEnd,
    EventKind::Failure,
];

const ALL_STAGES: [Stage; 9] = [
    Stage::Explore,
    Stage::Stage1,
    Stage::Probe,
    Stage::Stage2,
    Stage::Hold,
    Stage::Lift,
    Stage::Settle,
    Stage::Task,
    Stage::Demonstration,
];

impl Stage {
    /// The stage of a name.
    pub fn from_name(s: &str) -> Option<Stage> {
        ALL_STAGES.iter().copied().find(|k| k.name() == s)
    }
}

impl Event {
    /// An event of no particular finger.
    pub fn new(t: f64, stage: Stage, kind: EventKind, data: Value) -> Event {
        Event {
            t,
            stage,
            kind,
            finger: None,
            data,
        }
    }
}

impl Message for Event {
    const SCHEMA_NAME: &'static str = "hx.Event";
    fn read_ros2(r: &LogReader, topic: &str) -> Result<Vec<(f64, Self)>> {
        from_ros2::events(r, topic)
    }
    fn schema() -> Value {
        schema_object(
            Self::SCHEMA_NAME,
            json!({"t": {"type": "number"}, "stage": {"type": "string"}, "kind": {"type": "string"},
                   "finger": {"type": ["integer", "null"]}, "data": {}}),
            &["t", "stage", "kind"],
        )
    }
}

/// Foxglove's `Time`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FoxgloveTime {
    /// Seconds.
    pub sec: u32,
    /// Nanoseconds.
    pub nsec: u32,
}

impl FoxgloveTime {
    /// From seconds.
    pub fn from_secs(t: f64) -> Self {
        let n = super::to_nanos(t);
        FoxgloveTime {
            sec: (n / 1_000_000_000) as u32,
            nsec: (n % 1_000_000_000) as u32,
        }
    }
}

/// Foxglove's `Vector3`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FoxgloveVector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// Foxglove's `Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FoxgloveQuaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

/// Foxglove's `FrameTransform`: the pose of `child_frame_id` in `parent_frame_id`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameTransform {
    /// Time.
    pub timestamp: FoxgloveTime,
    /// Parent frame.
    pub parent_frame_id: String,
    /// Child frame.
    pub child_frame_id: String,
    /// Translation (m).
    pub translation: FoxgloveVector3,
    /// Rotation.
    pub rotation: FoxgloveQuaternion,
}

impl FrameTransform {
    /// The transform of `child` in `parent` at time `t`.
    pub fn new(t: f64, parent: &str, child: &str, iso: &Isometry3<f64>) -> Self {
        let p = iso.translation.vector;
        let q = iso.rotation.quaternion();
        FrameTransform {
            timestamp: FoxgloveTime::from_secs(t),
            parent_frame_id: parent.to_string(),
            child_frame_id: child.to_string(),
            translation: FoxgloveVector3 {
                x: p.x,
                y: p.y,
                z: p.z,
            },
            rotation: FoxgloveQuaternion {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            },
        }
    }
}

/// Foxglove's well-known `foxglove.FrameTransforms` (a batch of frame transforms).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameTransforms {
    /// The transforms.
    pub transforms: Vec<FrameTransform>,
}

impl Message for FrameTransforms {
    const SCHEMA_NAME: &'static str = "foxglove.FrameTransforms";
    fn read_ros2(r: &LogReader, topic: &str) -> Result<Vec<(f64, Self)>> {
        let msgs = r.read_ros::<super::ros2::TfMessage>(topic)?;
        Ok(msgs
            .into_iter()
            .map(|(ns, m)| {
                let t = ns as f64 * 1e-9;
                let transforms = m
                    .transforms
                    .into_iter()
                    .map(|x| {
                        let (p, q) = (x.transform.translation, x.transform.rotation);
                        FrameTransform {
                            timestamp: FoxgloveTime {
                                sec: u32::try_from(x.header.stamp.sec).unwrap_or(0),
                                nsec: x.header.stamp.nanosec,
                            },
                            parent_frame_id: x.header.frame_id.0,
                            child_frame_id: x.child_frame_id.0,
                            translation: FoxgloveVector3 {
                                x: p.x,
                                y: p.y,
                                z: p.z,
                            },
                            rotation: FoxgloveQuaternion {
                                x: q.x,
                                y: q.y,
                                z: q.z,
                                w: q.w,
                            },
                        }
                    })
                    .collect();
                (t, FrameTransforms { transforms })
            })
            .collect())
    }
    fn schema() -> Value {
        let time = json!({"type": "object", "title": "time",
            "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}});
        let v3 = json!({"type": "object", "title": "foxglove.Vector3",
            "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}});
        let q = json!({"type": "object", "title": "foxglove.Quaternion",
            "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}});
        json!({
            "title": "foxglove.FrameTransforms",
            "description": "An array of FrameTransform messages",
            "$comment": "Generated by https://github.com/foxglove/foxglove-sdk",
            "type": "object",
            "properties": {
                "transforms": {
                    "type": "array",
                    "items": {
                        "title": "foxglove.FrameTransform",
                        "description": "A transform between two reference frames in 3D space",
                        "type": "object",
                        "properties": {
                            "timestamp": time,
                            "parent_frame_id": {"type": "string"},
                            "child_frame_id": {"type": "string"},
                            "translation": v3,
                            "rotation": q
                        }
                    }
                }
            }
        })
    }
}
