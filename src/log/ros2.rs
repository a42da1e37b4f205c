//! The ROS 2 messages of hx's logs (MCAP profile `ros2`, schema encoding `ros2msg`, message encoding `cdr`):
//! serde structs mirroring the message definitions field by field, encoded and decoded by the `cdr` crate
//! (little-endian CDR after the 4-byte encapsulation header `00 01 00 00`), and each type's `ros2msg`
//! definition as embedded in the file's schema record.
//!
//! Standard types where ROS 2 has one (`sensor_msgs`, `geometry_msgs`, `tf2_msgs`, `visualization_msgs`);
//! `hx_msgs/msg/*` for what has none (fingertip contacts and touch flags, commanded tip forces with the
//! force status of the tick, events).
//!
//! Decoding untrusted bytes is bounded: strings are read element by element ([`RosString`]), never through
//! the `cdr` crate's string reader, which allocates the declared length before reading it; sequences are
//! read by serde, which pre-allocates at most 1 MiB whatever the declared count, and end at the message's
//! last byte.

use crate::{Error, Result};
use serde::de::{DeserializeOwned, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};

/// A message definition: its full name (`geometry_msgs/msg/Pose`), its `.msg` text and the definitions its
/// fields use.
#[derive(Debug)]
pub struct MsgDef {
    /// Full ROS 2 name, `package/msg/Type`.
    pub name: &'static str,
    /// The `.msg` text (fields refer to other types as `package/Type`).
    pub text: &'static str,
    /// Definitions of the field types that are messages.
    pub deps: &'static [&'static MsgDef],
}

/// The line that separates the definitions of a `ros2msg` schema.
const SEPARATOR: &str =
    "================================================================================";

impl MsgDef {
    /// `package/Type`, as fields and `MSG:` lines name it.
    pub fn short_name(&self) -> String {
        self.name.replacen("/msg/", "/", 1)
    }

    /// The `ros2msg` schema text: this definition, then every definition it depends on, once each (depth
    /// first), each after a line of 80 `=` and `MSG: package/Type`.
    pub fn schema_text(&self) -> String {
        let mut seen: Vec<&'static str> = Vec::new();
        let mut order: Vec<&MsgDef> = Vec::new();
        fn visit<'a>(d: &'a MsgDef, seen: &mut Vec<&'static str>, order: &mut Vec<&'a MsgDef>) {
            for dep in d.deps {
                if !seen.contains(&dep.name) {
                    seen.push(dep.name);
                    order.push(dep);
                    visit(dep, seen, order);
                }
            }
        }
        visit(self, &mut seen, &mut order);
        let mut s = self.text.to_string();
        for d in order {
            s.push_str(SEPARATOR);
            s.push_str("\nMSG: ");
            s.push_str(&d.short_name());
            s.push('\n');
            s.push_str(d.text);
        }
        s
    }
}

/// A ROS 2 message type of hx's logs.
pub trait RosMessage: Serialize + DeserializeOwned + Send {
    /// Its definition.
    const DEF: &'static MsgDef;
}

macro_rules! def {
    ($id:ident, $name:literal, [$($dep:ident),*], $text:expr) => {
        #[doc = concat!("The definition of `", $name, "`.")]
        pub static $id: MsgDef = MsgDef { name: $name, text: $text, deps: &[$(&$dep),*] };
    };
}

/// Message definitions.
pub mod defs {
    use super::MsgDef;
    def!(
        TIME,
        "builtin_interfaces/msg/Time",
        [],
        "int32 sec\nuint32 nanosec\n"
    );
    def!(
        DURATION,
        "builtin_interfaces/msg/Duration",
        [],
        "int32 sec\nuint32 nanosec\n"
    );
    def!(
        HEADER,
        "std_msgs/msg/Header",
        [TIME],
        "builtin_interfaces/Time stamp\nstring frame_id\n"
    );
    def!(
        COLOR,
        "std_msgs/msg/ColorRGBA",
        [],
        "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n"
    );
    def!(
        POINT,
        "geometry_msgs/msg/Point",
        [],
        "float64 x\nfloat64 y\nfloat64 z\n"
    );
    def!(
        VECTOR3,
        "geometry_msgs/msg/Vector3",
        [],
        "float64 x\nfloat64 y\nfloat64 z\n"
    );
    def!(
        QUATERNION,
        "geometry_msgs/msg/Quaternion",
        [],
        "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
    );
    def!(
        POSE,
        "geometry_msgs/msg/Pose",
        [POINT, QUATERNION],
        "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"
    );
    def!(
        POSE_STAMPED,
        "geometry_msgs/msg/PoseStamped",
        [HEADER, POSE],
        "std_msgs/Header header\ngeometry_msgs/Pose pose\n"
    );
    def!(
        POSE_ARRAY,
        "geometry_msgs/msg/PoseArray",
        [HEADER, POSE],
        "std_msgs/Header header\ngeometry_msgs/Pose[] poses\n"
    );
    def!(
        WRENCH,
        "geometry_msgs/msg/Wrench",
        [VECTOR3],
        "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n"
    );
    def!(
        WRENCH_STAMPED,
        "geometry_msgs/msg/WrenchStamped",
        [HEADER, WRENCH],
        "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n"
    );
    def!(
        TRANSFORM,
        "geometry_msgs/msg/Transform",
        [VECTOR3, QUATERNION],
        "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n"
    );
    def!(
        TRANSFORM_STAMPED,
        "geometry_msgs/msg/TransformStamped",
        [HEADER, TRANSFORM],
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n"
    );
    def!(
        TF_MESSAGE,
        "tf2_msgs/msg/TFMessage",
        [TRANSFORM_STAMPED],
        "geometry_msgs/TransformStamped[] transforms\n"
    );
    def!(
        JOINT_STATE,
        "sensor_msgs/msg/JointState",
        [HEADER],
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n"
    );
    def!(
        MARKER,
        "visualization_msgs/msg/Marker",
        [HEADER, POSE, VECTOR3, COLOR, DURATION, POINT],
        "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\nint32 LINE_LIST=5\n\
int32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\nint32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\n\
int32 TRIANGLE_LIST=11\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n\
std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\n\
geometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\nbool frame_locked\n\
geometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring text\nstring mesh_resource\n\
bool mesh_use_embedded_materials\n"
    );
    def!(
        MARKER_ARRAY,
        "visualization_msgs/msg/MarkerArray",
        [MARKER],
        "visualization_msgs/Marker[] markers\n"
    );
    def!(
        FINGERTIPS,
        "hx_msgs/msg/Fingertips",
        [HEADER, POINT],
        "# Fingertip contact points and touch flags of one control tick, one entry per finger in the order of\n\
# the log's hx.log metadata `fingers`; the force sensor readings of the same tick are the\n\
# geometry_msgs/WrenchStamped messages on /hand/<finger>/wrench.\n\
std_msgs/Header header\n\
# Time since the start of the run (s), exactly; header.stamp is it in whole nanoseconds.\n\
float64 t\n\
# Contact points (m), in header.frame_id.\n\
geometry_msgs/Point[] position\n\
# Touch flags: force sensor magnitude above the touch threshold.\n\
bool[] touch\n"
    );
    def!(
        TIP_COMMAND,
        "hx_msgs/msg/TipCommand",
        [HEADER, VECTOR3],
        "# Commanded fingertip forces of one control tick and how the force stage obtained them.\n\
std_msgs/Header header\n\
# Time since the start of the run (s), exactly; header.stamp is it in whole nanoseconds.\n\
float64 t\n\
# Commanded force per finger (N), in header.frame_id.\n\
geometry_msgs/Vector3[] force\n\
# The force status of the tick, e.g. solved, infeasible-relaxed, over-budget-last-good, vsf, balanced.\n\
string status\n\
# The force optimiser's wall-clock solve time (s); 0 unless logged on purpose (not deterministic).\n\
float64 solve_time_s\n"
    );
    def!(
        EVENT,
        "hx_msgs/msg/Event",
        [HEADER],
        "# A stage or trial event of a run (exploration stages, grasp phases, failures).\n\
std_msgs/Header header\n\
# Time since the start of the run (s), exactly; header.stamp is it in whole nanoseconds.\n\
float64 t\n\
# The stage: explore, stage1, probe, stage2, hold, lift, settle, task, demonstration.\n\
string stage\n\
# What happened: start, end, abort, ground_truth, trial_start, trial_end, slip, regrasp_start, regrasp_end, failure.\n\
string kind\n\
# The finger concerned (index into the hx.log metadata `fingers`), -1 for none.\n\
int32 finger\n\
# Details as a JSON text (null when there are none).\n\
string data\n"
    );
}

/// A CDR string. Decoded as a byte sequence (so a corrupt length cannot make the decoder allocate more
/// than the message holds), then the terminating NUL is stripped and the rest checked as UTF-8.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RosString(pub String);

impl From<&str> for RosString {
    fn from(s: &str) -> Self {
        RosString(s.to_string())
    }
}

impl Serialize for RosString {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(&self.0)
    }
}

impl<'de> Deserialize<'de> for RosString {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RosString;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a CDR string")
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> std::result::Result<RosString, A::Error> {
                let mut bytes = Vec::new();
                while let Some(b) = a.next_element::<u8>()? {
                    bytes.push(b);
                }
                if bytes.last() == Some(&0) {
                    bytes.pop();
                }
                String::from_utf8(bytes)
                    .map(RosString)
                    .map_err(|_| serde::de::Error::custom("string is not UTF-8"))
            }
        }
        d.deserialize_seq(V)
    }
}

/// `builtin_interfaces/msg/Time`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds.
    pub nanosec: u32,
}

impl Time {
    /// Seconds as f64.
    pub fn seconds(&self) -> f64 {
        self.nanos() as f64 * 1e-9
    }

    /// The time in nanoseconds.
    pub fn nanos(&self) -> i64 {
        self.sec as i64 * 1_000_000_000 + self.nanosec as i64
    }

    /// `t` seconds, rounded to whole nanoseconds (negative times clamp to 0, like the MCAP log time).
    pub fn from_secs(t: f64) -> Time {
        Time::from_nanos(super::to_nanos(t))
    }

    /// From nanoseconds (saturating at `i32::MAX` seconds).
    pub fn from_nanos(n: u64) -> Time {
        Time {
            sec: i32::try_from(n / 1_000_000_000).unwrap_or(i32::MAX),
            nanosec: (n % 1_000_000_000) as u32,
        }
    }
}

/// `builtin_interfaces/msg/Duration`.
pub type Duration = Time;

/// `std_msgs/msg/Header`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Stamp.
    pub stamp: Time,
    /// Frame id.
    pub frame_id: RosString,
}

impl Header {
    /// A header at `t` seconds in `frame`.
    pub fn new(t: f64, frame: &str) -> Header {
        Header {
            stamp: Time::from_secs(t),
            frame_id: frame.into(),
        }
    }
}

/// `std_msgs/msg/ColorRGBA`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRgba {
    /// Red, 0-1.
    pub r: f32,
    /// Green, 0-1.
    pub g: f32,
    /// Blue, 0-1.
    pub b: f32,
    /// Opacity, 0-1.
    pub a: f32,
}

/// `sensor_msgs/msg/JointState`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    /// Header.
    pub header: Header,
    /// Joint names.
    pub name: Vec<RosString>,
    /// Positions, rad.
    pub position: Vec<f64>,
    /// Velocities, rad/s.
    pub velocity: Vec<f64>,
    /// Efforts, N m.
    pub effort: Vec<f64>,
}

/// `geometry_msgs/msg/Point` (also `geometry_msgs/msg/Vector3`, the same fields).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl Point {
    /// From an array.
    pub fn from_array(v: &[f64; 3]) -> Point {
        Point {
            x: v[0],
            y: v[1],
            z: v[2],
        }
    }

    /// As an array.
    pub fn array(&self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
}

/// `geometry_msgs/msg/Vector3`.
pub type Vector3 = Point;

/// `geometry_msgs/msg/Quaternion`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RosQuaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

/// `geometry_msgs/msg/Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RosPose {
    /// Position.
    pub position: Point,
    /// Orientation.
    pub orientation: RosQuaternion,
}

impl RosPose {
    /// From a position and an `[x, y, z, w]` quaternion.
    pub fn new(p: &[f64; 3], q: &[f64; 4]) -> RosPose {
        RosPose {
            position: Point::from_array(p),
            orientation: RosQuaternion {
                x: q[0],
                y: q[1],
                z: q[2],
                w: q[3],
            },
        }
    }

    /// The `[x, y, z, w]` quaternion.
    pub fn quaternion(&self) -> [f64; 4] {
        let q = &self.orientation;
        [q.x, q.y, q.z, q.w]
    }
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Header.
    pub header: Header,
    /// Pose.
    pub pose: RosPose,
}

/// `geometry_msgs/msg/PoseArray`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseArray {
    /// Header.
    pub header: Header,
    /// Poses.
    pub poses: Vec<RosPose>,
}

/// `geometry_msgs/msg/Wrench`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Wrench {
    /// Force (N).
    pub force: Vector3,
    /// Torque (N m).
    pub torque: Vector3,
}

/// `geometry_msgs/msg/WrenchStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WrenchStamped {
    /// Header.
    pub header: Header,
    /// Wrench.
    pub wrench: Wrench,
}

/// `geometry_msgs/msg/Transform`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    /// Translation (m).
    pub translation: Vector3,
    /// Rotation.
    pub rotation: RosQuaternion,
}

/// `geometry_msgs/msg/TransformStamped`: the pose of `child_frame_id` in `header.frame_id`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TransformStamped {
    /// Header (the parent frame).
    pub header: Header,
    /// The child frame.
    pub child_frame_id: RosString,
    /// The transform.
    pub transform: Transform,
}

impl TransformStamped {
    /// The pose `iso` of `child` in `parent` at `t`.
    pub fn new(t: f64, parent: &str, child: &str, iso: &nalgebra::Isometry3<f64>) -> Self {
        let p = iso.translation.vector;
        let q = iso.rotation.quaternion();
        TransformStamped {
            header: Header::new(t, parent),
            child_frame_id: child.into(),
            transform: Transform {
                translation: Point {
                    x: p.x,
                    y: p.y,
                    z: p.z,
                },
                rotation: RosQuaternion {
                    x: q.i,
                    y: q.j,
                    z: q.k,
                    w: q.w,
                },
            },
        }
    }
}

/// `tf2_msgs/msg/TFMessage`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TfMessage {
    /// Transforms.
    pub transforms: Vec<TransformStamped>,
}

/// `visualization_msgs/msg/Marker` (the ROS 2 Foxy-Galactic field set).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    /// Header.
    pub header: Header,
    /// Namespace.
    pub ns: RosString,
    /// Id within the namespace.
    pub id: i32,
    /// Shape (`ARROW` 0, `SPHERE_LIST` 7, `LINE_LIST` 5, `TRIANGLE_LIST` 11, ...).
    #[serde(rename = "type")]
    pub kind: i32,
    /// `ADD` 0, `DELETE` 2, `DELETEALL` 3.
    pub action: i32,
    /// Pose in the header's frame.
    pub pose: RosPose,
    /// Scale (m; per shape).
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRgba,
    /// Lifetime (0: until replaced).
    pub lifetime: Duration,
    /// Whether the marker moves with its frame.
    pub frame_locked: bool,
    /// Points (m).
    pub points: Vec<Point>,
    /// Per-point colours (empty: `color`).
    pub colors: Vec<ColorRgba>,
    /// Text.
    pub text: RosString,
    /// Mesh resource.
    pub mesh_resource: RosString,
    /// Whether the mesh's materials are used.
    pub mesh_use_embedded_materials: bool,
}

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    /// Markers.
    pub markers: Vec<Marker>,
}

/// `hx_msgs/msg/Fingertips`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RosFingertips {
    /// Header.
    pub header: Header,
    /// Exact time since the start of the run (s).
    pub t: f64,
    /// Contact points (m).
    pub position: Vec<Point>,
    /// Touch flags.
    pub touch: Vec<bool>,
}

/// `hx_msgs/msg/TipCommand`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RosTipCommand {
    /// Header.
    pub header: Header,
    /// Exact time since the start of the run (s).
    pub t: f64,
    /// Commanded force per finger (N).
    pub force: Vec<Vector3>,
    /// Force status.
    pub status: RosString,
    /// Solve time (s).
    pub solve_time_s: f64,
}

/// `hx_msgs/msg/Event`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RosEvent {
    /// Header.
    pub header: Header,
    /// Exact time since the start of the run (s).
    pub t: f64,
    /// Stage.
    pub stage: RosString,
    /// Kind.
    pub kind: RosString,
    /// Finger index, -1 for none.
    pub finger: i32,
    /// Details, JSON text.
    pub data: RosString,
}

/// Borrowed wire forms of the messages written every control tick: the same CDR bytes as the owned types
/// (a `&str` is written as [`RosString`] writes its text, a slice as the `Vec` it stands for), without a
/// copy of the frame id, the joint names or the numbers per message.
pub mod wire;

macro_rules! ros_message {
    ($t:ty, $def:ident) => {
        impl RosMessage for $t {
            const DEF: &'static MsgDef = &defs::$def;
        }
    };
}
ros_message!(JointState, JOINT_STATE);
ros_message!(PoseStamped, POSE_STAMPED);
ros_message!(PoseArray, POSE_ARRAY);
ros_message!(WrenchStamped, WRENCH_STAMPED);
ros_message!(TfMessage, TF_MESSAGE);
ros_message!(MarkerArray, MARKER_ARRAY);
ros_message!(RosFingertips, FINGERTIPS);
ros_message!(RosTipCommand, TIP_COMMAND);
ros_message!(RosEvent, EVENT);

/// Encodes `m` as CDR little endian with the encapsulation header into `buf` (cleared first).
pub fn encode_into<T: Serialize>(m: &T, buf: &mut Vec<u8>) -> Result<()> {
    buf.clear();
    cdr::serialize_into::<_, _, _, cdr::CdrLe>(&mut *buf, m, cdr::Infinite)
        .map_err(|e| Error::failed(format!("CDR encoding failed: {e}")))
}

/// Encodes a message as CDR little endian with the ROS 2 encapsulation header (via the `cdr` crate).
pub fn encode<T: Serialize>(m: &T) -> Result<Vec<u8>> {
    let mut buf = Vec::new();
    encode_into(m, &mut buf)?;
    Ok(buf)
}

/// Decodes a CDR message of type `ty` (`source` names the file and channel in errors); the encapsulation
/// header must be CDR (little or big endian).
pub fn decode<T: DeserializeOwned>(bytes: &[u8], source: &str, ty: &str) -> Result<T> {
    if bytes.len() < 4 || bytes[0] != 0 || bytes[1] > 1 {
        return Err(Error::invalid_found(
            source,
            ty,
            "a CDR message starting with the encapsulation header 00 01 00 00 (LE) or 00 00 00 00 (BE)",
            format!("{:02x?}", &bytes[..bytes.len().min(4)]),
        ));
    }
    cdr::deserialize::<T>(bytes)
        .map_err(|e| Error::invalid_found(source, ty, format!("a valid CDR {ty}"), e))
}

/// [`decode`] without the error's context: the `cdr` crate's message, for [`super::LogReader::read_ros`].
pub fn decode_raw<T: DeserializeOwned>(bytes: &[u8]) -> std::result::Result<T, String> {
    if bytes.len() < 4 || bytes[0] != 0 || bytes[1] > 1 {
        return Err(format!(
            "encapsulation header {:02x?}, not 00 01 00 00 (CDR LE) or 00 00 00 00 (CDR BE)",
            &bytes[..bytes.len().min(4)]
        ));
    }
    cdr::deserialize::<T>(bytes).map_err(|e| e.to_string())
}

/// A stamped message whose body is a `std_msgs/msg/Header` and then `N` `float64`s (a
/// `geometry_msgs/msg/PoseStamped`: position, orientation; a `geometry_msgs/msg/WrenchStamped`: force,
/// torque), read straight from little-endian CDR: the stamp and the numbers, the frame id checked as
/// [`RosString`] checks it and skipped. `None` for anything else (big endian, other encapsulation options,
/// a short buffer, a frame id that is not UTF-8): the caller decodes it through serde ([`decode_raw`]),
/// which reads the same values from every buffer accepted here and names what is wrong otherwise.
pub fn decode_stamped_f64s<const N: usize>(bytes: &[u8]) -> Option<(Time, [f64; N])> {
    // encapsulation header 00 01 00 00 (CDR LE); offsets below are from its end, as CDR aligns them
    let body = bytes.strip_prefix(&[0u8, 1, 0, 0])?;
    let u32_at = |at: usize| -> Option<u32> {
        let b: [u8; 4] = body.get(at..at.checked_add(4)?)?.try_into().ok()?;
        Some(u32::from_le_bytes(b))
    };
    let sec = u32_at(0)? as i32;
    let nanosec = u32_at(4)?;
    let len = usize::try_from(u32_at(8)?).ok()?;
    let end = 12usize.checked_add(len)?;
    let s = body.get(12..end)?;
    let s = s.strip_suffix(&[0u8]).unwrap_or(s);
    std::str::from_utf8(s).ok()?;
    let mut at = end.checked_add(7)? & !7;
    let mut v = [0.0; N];
    for x in &mut v {
        let b: [u8; 8] = body.get(at..at + 8)?.try_into().ok()?;
        *x = f64::from_le_bytes(b);
        at += 8;
    }
    Some((Time { sec, nanosec }, v))
}

#[cfg(test)]
mod tests;
