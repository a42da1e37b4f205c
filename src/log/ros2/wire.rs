use super::{Point, RosPose, Time, Transform, Wrench};
use serde::Serialize;

/// `std_msgs/msg/Header`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Header<'a> {
    /// Stamp.
    pub stamp: Time,
    /// Frame id.
    pub frame_id: &'a str,
}

impl<'a> Header<'a> {
    /// A header at `t` seconds in `frame`.
    pub fn new(t: f64, frame: &'a str) -> Self {
        Header {
            stamp: Time::from_secs(t),
            frame_id: frame,
        }
    }
}

/// `sensor_msgs/msg/JointState`.
#[derive(Debug, Serialize)]
pub struct JointState<'a> {
    /// Header.
    pub header: Header<'a>,
    /// Joint names.
    pub name: &'a [String],
    /// Angles, rad.
    pub position: &'a [f64],
    /// Velocities, rad/s.
    pub velocity: &'a [f64],
    /// Efforts, N m.
    pub effort: &'a [f64],
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Debug, Serialize)]
pub struct PoseStamped<'a> {
    /// Header.
    pub header: Header<'a>,
    /// Pose.
    pub pose: RosPose,
}

/// `geometry_msgs/msg/WrenchStamped`.
#[derive(Debug, Serialize)]
pub struct WrenchStamped<'a> {
    /// Header.
    pub header: Header<'a>,
    /// Wrench.
    pub wrench: Wrench,
}

/// `hx_msgs/msg/Fingertips`.
#[derive(Debug, Serialize)]
pub struct Fingertips<'a> {
    /// Header.
    pub header: Header<'a>,
    /// Exact time since the start of the run (s).
    pub t: f64,
    /// Contact points (m).
    pub position: &'a [Point],
    /// Touch flags.
    pub touch: &'a [bool],
}

/// `geometry_msgs/msg/TransformStamped`.
#[derive(Debug, Serialize)]
pub struct TransformStamped<'a> {
    /// Header (the parent frame).
    pub header: Header<'a>,
    /// The child frame.
    pub child_frame_id: &'a str,
    /// The transform.
    pub transform: Transform,
}

/// `tf2_msgs/msg/TFMessage`.
#[derive(Debug, Serialize)]
pub struct TfMessage<'a> {
    /// Transforms.
    pub transforms: &'a [TransformStamped<'a>],
}
