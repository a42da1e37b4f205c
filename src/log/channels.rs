//! The channels of a run log, shared by every command that logs a run (`hx sim`, `hx record`, `hx explore`,
//! `hx manipulate`): one place that turns hx's messages ([`super::msg`]) into the log's ROS 2 messages
//! ([`super::ros2`]), or into the version-1 JSON messages for a [`LogFormat::Json`] writer.

use super::msg::{self, Event, Fingertips, JointState, Pose, TipCommand};
use super::ros2::{self as r2, Header, Point};
use super::{frames, ChannelId, LogFormat, LogWriter, LOG_METADATA, LOG_VERSION};
use crate::error::Result;
use nalgebra::Isometry3;
use std::collections::BTreeMap;

mod display;
pub use display::HandFrames;

/// Topic of the per-finger force sensor readings (`geometry_msgs/msg/WrenchStamped`).
pub fn wrench_topic(finger: &str) -> String {
    format!("/hand/{finger}/wrench")
}

/// The resolution of the values a log keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resolution {
    /// As computed (exploration logs: `hx explore --log` re-estimates the online model exactly).
    Exact,
    /// Rounded to the sensors' resolution: positions 1 um, joint angles, velocities, efforts and quaternion
    /// components 1e-6, forces 1e-4 N (50-200 times below the sensors' noise).
    Sensor,
}

/// Rate of `/hand/joint_states` (Hz): the Allegro hand driver's joint state rate, a 3 ms period (`data/setup.json`
/// `sensor.joint_state_rate`, docs/setup.md). The control loop and the force sensors run at 1 kHz; the joint
/// angles, velocities and efforts are logged as the hand reports them.
pub const JOINT_STATE_RATE: f64 = 1000.0 / 3.0;

/// Rate of the pose topics of a run log (Hz): `/object/true`, `/frame/virtual` and `/object/desired`, and
/// `/hand/joint_states` in `hx manipulate`'s run logs. The contacts and wrenches that these poses are
/// computed from or compared with are logged at the force sensors' 1 kHz.
pub const POSE_RATE: f64 = 100.0;

/// Whether a sample at `t_ns` is due on a channel of rate `rate` (Hz) whose last sample was at `last_ns`:
/// at least one period later, less a tenth of a period for the rounding of the caller's tick times.
pub fn rate_due(last_ns: Option<u64>, t_ns: u64, rate: f64) -> bool {
    let period = 1e9 / rate;
    match last_ns {
        None => true,
        Some(last) => t_ns < last || (t_ns - last) as f64 >= 0.9 * period,
    }
}

/// Resolution of logged positions (m): 1 um, 50 times below the fingertips' noise (50 um; marker 0.5 mm).
pub const POSITION_RESOLUTION: f64 = 1e-6;
/// Resolution of logged joint angles (rad), joint velocities (rad/s), efforts (N m) and quaternion
/// components: 200 times below the encoder noise (2e-4 rad).
pub const ANGLE_RESOLUTION: f64 = 1e-6;
/// Resolution of logged forces (N): 100 times below the force sensor noise (0.01 N).
pub const FORCE_RESOLUTION: f64 = 1e-4;

/// `x` rounded to a multiple of `res` (a power of ten): the log keeps the sensors' resolution, not 17 digits
/// of noise. Dividing by the exact `1 / res` makes the result the double nearest the short decimal.
pub fn quant(x: f64, res: f64) -> f64 {
    let inv = (1.0 / res).round();
    (x * inv).round() / inv
}

impl Resolution {
    fn q(self, x: f64, res: f64) -> f64 {
        match self {
            Resolution::Exact => x,
            Resolution::Sensor => quant(x, res),
        }
    }
    fn v(self, v: &[f64; 3], res: f64) -> [f64; 3] {
        [self.q(v[0], res), self.q(v[1], res), self.q(v[2], res)]
    }
    fn pose(self, p: &Pose) -> ([f64; 3], [f64; 4]) {
        let o = &p.orientation;
        (
            self.v(&p.position, POSITION_RESOLUTION),
            [
                self.q(o[0], ANGLE_RESOLUTION),
                self.q(o[1], ANGLE_RESOLUTION),
                self.q(o[2], ANGLE_RESOLUTION),
                self.q(o[3], ANGLE_RESOLUTION),
            ],
        )
    }
}

/// The pose topics of a run log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseTopic {
    /// `/object/marker`.
    Marker,
    /// `/object/true`.
    True,
    /// `/object/desired`.
    Desired,
    /// `/frame/virtual`.
    Virtual,
}

impl PoseTopic {
    /// The topic.
    pub fn topic(self) -> &'static str {
        match self {
            PoseTopic::Marker => msg::OBJECT_MARKER,
            PoseTopic::True => msg::OBJECT_TRUE,
            PoseTopic::Desired => msg::OBJECT_DESIRED,
            PoseTopic::Virtual => msg::VIRTUAL_FRAME,
        }
    }
    fn index(self) -> usize {
        self as usize
    }
}

/// Which of the standard channels a log has (all of them by default); channels are created when the log
/// starts, so a log has them even when a run ends before their first message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Topics {
    /// `/hand/joint_states`.
    pub joints: bool,
    /// `/hand/tips` and `/hand/<finger>/wrench`.
    pub tips: bool,
    /// `/hand/command`.
    pub command: bool,
    /// The pose topics, in [`PoseTopic`] order.
    pub poses: [bool; 4],
    /// `/events`.
    pub events: bool,
    /// `/tf` (and `/tf_static`).
    pub tf: bool,
    /// `/scene` and `/scene/object` (`visualization_msgs/msg/MarkerArray`; ROS 2 logs only).
    pub scene: bool,
}

impl Default for Topics {
    fn default() -> Self {
        Topics {
            joints: true,
            tips: true,
            command: true,
            poses: [true; 4],
            events: true,
            tf: true,
            scene: true,
        }
    }
}

/// The channels of one run log and what they are in its format. Create with [`RunChannels::new`], then
/// write hx's messages through it.
pub struct RunChannels {
    format: LogFormat,
    res: Resolution,
    fingers: Vec<String>,
    joints: Option<ChannelId>,
    tips: Option<ChannelId>,
    wrenches: Vec<ChannelId>,
    command: Option<ChannelId>,
    poses: [Option<ChannelId>; 4],
    events: Option<ChannelId>,
    tf: Option<ChannelId>,
    tf_static: Option<ChannelId>,
    /// Whether the fixed transforms are on `/tf_static` already.
    static_sent: bool,
    scene: Option<ChannelId>,
    scene_object: Option<ChannelId>,
    scene_cones: Option<ChannelId>,
    /// The frame of each cone, per set and finger ([`super::scene::cone_frame`]).
    cone_frames: [Vec<String>; 2],
    /// The cones (set, finger, mu's bits) last drawn on `/scene/cones`.
    cones_sent: Vec<(usize, usize, u64)>,
    /// Time of the last joint state logged (ns).
    last_joints_ns: Option<u64>,
    /// Reused buffers of the rounded joint angles, velocities and efforts.
    scratch: [Vec<f64>; 3],
    /// Reused buffer of the rounded contact points.
    scratch_points: Vec<Point>,
}

impl RunChannels {
    /// The channels `topics` of a log of a hand with `fingers`, values at resolution `res`; writes the
    /// `hx.log` metadata record (version, finger names) to a ROS 2 log.
    pub fn new(
        w: &mut LogWriter,
        fingers: &[String],
        topics: Topics,
        res: Resolution,
    ) -> Result<Self> {
        let format = w.format();
        let mut c = RunChannels {
            format,
            res,
            fingers: fingers.to_vec(),
            joints: None,
            tips: None,
            wrenches: Vec::new(),
            command: None,
            poses: [None; 4],
            events: None,
            tf: None,
            tf_static: None,
            static_sent: false,
            scene: None,
            scene_object: None,
            scene_cones: None,
            cone_frames: [0, 1].map(|set| {
                fingers
                    .iter()
                    .map(|f| super::scene::cone_frame(set, f))
                    .collect()
            }),
            cones_sent: Vec::new(),
            last_joints_ns: None,
            scratch: Default::default(),
            scratch_points: Vec::new(),
        };
        match format {
            LogFormat::Ros2 => {
                let mut meta = BTreeMap::new();
                meta.insert("version".to_string(), LOG_VERSION.to_string());
                meta.insert("fingers".to_string(), fingers.join(","));
                meta.insert("palm_frame".to_string(), frames::PALM.to_string());
                w.metadata(LOG_METADATA, meta)?;
                if topics.joints {
                    c.joints = Some(w.ros_channel::<r2::JointState>(msg::JOINT_STATES)?);
                }
                if topics.tips {
                    c.tips = Some(w.ros_channel::<r2::RosFingertips>(msg::TIPS)?);
                    for f in fingers {
                        c.wrenches
                            .push(w.ros_channel::<r2::WrenchStamped>(&wrench_topic(f))?);
                    }
                }
                if topics.command {
                    c.command = Some(w.ros_channel::<r2::RosTipCommand>(msg::COMMAND)?);
                }
                for p in [
                    PoseTopic::Marker,
                    PoseTopic::True,
                    PoseTopic::Desired,
                    PoseTopic::Virtual,
                ] {
                    if topics.poses[p.index()] {
                        c.poses[p.index()] = Some(w.ros_channel::<r2::PoseStamped>(p.topic())?);
                    }
                }
                if topics.events {
                    c.events = Some(w.ros_channel::<r2::RosEvent>(msg::EVENTS)?);
                }
                if topics.tf {
                    c.tf = Some(w.ros_channel::<r2::TfMessage>(msg::TF)?);
                    c.tf_static = Some(w.ros_channel::<r2::TfMessage>(msg::TF_STATIC)?);
                }
                if topics.scene {
                    c.scene = Some(w.ros_channel::<r2::MarkerArray>(msg::SCENE)?);
                    c.scene_object = Some(w.ros_channel::<r2::MarkerArray>(msg::SCENE_OBJECT)?);
                    c.scene_cones = Some(w.ros_channel::<r2::MarkerArray>(msg::SCENE_CONES)?);
                }
            }
            LogFormat::Json => {
                if topics.joints {
                    c.joints = Some(w.channel::<JointState>(msg::JOINT_STATES)?);
                }
                if topics.tips {
                    c.tips = Some(w.channel::<Fingertips>(msg::TIPS)?);
                }
                if topics.command {
                    c.command = Some(w.channel::<TipCommand>(msg::COMMAND)?);
                }
                for p in [
                    PoseTopic::Marker,
                    PoseTopic::True,
                    PoseTopic::Desired,
                    PoseTopic::Virtual,
                ] {
                    if topics.poses[p.index()] {
                        c.poses[p.index()] = Some(w.channel::<Pose>(p.topic())?);
                    }
                }
                if topics.events {
                    c.events = Some(w.channel::<Event>(msg::EVENTS)?);
                }
                if topics.tf {
                    c.tf = Some(w.channel::<msg::FrameTransforms>(msg::TF)?);
                }
            }
        }
        Ok(c)
    }

    /// The finger names.
    pub fn fingers(&self) -> &[String] {
        &self.fingers
    }

    /// Whether a joint state at `t` would be logged (the log has the channel and a driver period has passed
    /// since the last one): callers skip building a state that [`RunChannels::joints`] would leave out.
    pub fn joints_due(&self, t: f64) -> bool {
        self.joints.is_some() && rate_due(self.last_joints_ns, super::to_nanos(t), JOINT_STATE_RATE)
    }

    /// Joint states (`sensor_msgs/msg/JointState`, in the palm frame), at most at [`JOINT_STATE_RATE`]: a
    /// state less than a driver period after the last one logged is left out.
    pub fn joints(&mut self, w: &mut LogWriter, m: &JointState) -> Result<()> {
        self.joints_at(w, m.t, &m.name, &m.position, &m.velocity, &m.effort)
    }

    /// [`RunChannels::joints`] from borrowed names and values (no [`JointState`] built per tick).
    pub fn joints_at(
        &mut self,
        w: &mut LogWriter,
        t: f64,
        name: &[String],
        position: &[f64],
        velocity: &[f64],
        effort: &[f64],
    ) -> Result<()> {
        let Some(ch) = self.joints else { return Ok(()) };
        let ns = super::to_nanos(t);
        if !rate_due(self.last_joints_ns, ns, JOINT_STATE_RATE) {
            return Ok(());
        }
        self.last_joints_ns = Some(ns);
        let res = self.res;
        let [p, v, e] = &mut self.scratch;
        for (out, x) in [(&mut *p, position), (&mut *v, velocity), (&mut *e, effort)] {
            out.clear();
            out.extend(x.iter().map(|x| res.q(*x, ANGLE_RESOLUTION)));
        }
        match self.format {
            LogFormat::Ros2 => w.write_wire(
                ch,
                t,
                &r2::wire::JointState {
                    header: r2::wire::Header::new(t, frames::PALM),
                    name,
                    position: p,
                    velocity: v,
                    effort: e,
                },
            ),
            LogFormat::Json => w.write(
                ch,
                t,
                &JointState {
                    t,
                    name: name.to_vec(),
                    position: p.clone(),
                    velocity: v.clone(),
                    effort: e.clone(),
                },
            ),
        }
    }

    /// Measured fingertips: `hx_msgs/msg/Fingertips` (contact points, touch flags) and one
    /// `geometry_msgs/msg/WrenchStamped` per finger (the force sensor reading, palm frame, torque 0).
    pub fn tips(&mut self, w: &mut LogWriter, m: &Fingertips) -> Result<()> {
        self.write_tips(
            w,
            m.t,
            m.position.iter().copied(),
            m.force.iter().copied(),
            &m.touch,
        )
    }

    /// [`RunChannels::tips`] from borrowed contact points, forces and touch flags (no [`Fingertips`] built
    /// per tick).
    pub fn tips_at(
        &mut self,
        w: &mut LogWriter,
        t: f64,
        position: &[nalgebra::Point3<f64>],
        force: &[nalgebra::Vector3<f64>],
        touch: &[bool],
    ) -> Result<()> {
        self.write_tips(
            w,
            t,
            position.iter().map(|p| [p.x, p.y, p.z]),
            force.iter().map(|f| [f.x, f.y, f.z]),
            touch,
        )
    }

    fn write_tips(
        &mut self,
        w: &mut LogWriter,
        t: f64,
        position: impl Iterator<Item = [f64; 3]>,
        force: impl Iterator<Item = [f64; 3]>,
        touch: &[bool],
    ) -> Result<()> {
        let Some(ch) = self.tips else { return Ok(()) };
        let res = self.res;
        match self.format {
            LogFormat::Ros2 => {
                let header = r2::wire::Header::new(t, frames::PALM);
                let points = &mut self.scratch_points;
                points.clear();
                points.extend(position.map(|p| Point::from_array(&res.v(&p, POSITION_RESOLUTION))));
                w.write_wire(
                    ch,
                    t,
                    &r2::wire::Fingertips {
                        header,
                        t,
                        position: points,
                        touch,
                    },
                )?;
                for (f, wch) in force.zip(&self.wrenches) {
                    w.write_wire(
                        *wch,
                        t,
                        &r2::wire::WrenchStamped {
                            header,
                            wrench: r2::Wrench {
                                force: Point::from_array(&res.v(&f, FORCE_RESOLUTION)),
                                torque: Point::default(),
                            },
                        },
                    )?;
                }
                Ok(())
            }
            LogFormat::Json => {
                let position: Vec<[f64; 3]> =
                    position.map(|p| res.v(&p, POSITION_RESOLUTION)).collect();
                let force: Vec<[f64; 3]> = force.map(|f| res.v(&f, FORCE_RESOLUTION)).collect();
                w.write(
                    ch,
                    t,
                    &Fingertips {
                        t,
                        position,
                        force,
                        touch: touch.to_vec(),
                    },
                )
            }
        }
    }

    /// Commanded tip forces and the force status (`hx_msgs/msg/TipCommand`).
    pub fn command(&mut self, w: &mut LogWriter, m: &TipCommand) -> Result<()> {
        let Some(ch) = self.command else {
            return Ok(());
        };
        let res = self.res;
        let force: Vec<[f64; 3]> = m.force.iter().map(|f| res.v(f, FORCE_RESOLUTION)).collect();
        match self.format {
            LogFormat::Ros2 => w.write_ros(
                ch,
                m.t,
                &r2::RosTipCommand {
                    header: Header::new(m.t, frames::PALM),
                    t: m.t,
                    force: force.iter().map(Point::from_array).collect(),
                    status: m.status.as_str().into(),
                    solve_time_s: m.solve_time_s,
                },
            ),
            LogFormat::Json => w.write(
                ch,
                m.t,
                &TipCommand {
                    t: m.t,
                    force,
                    status: m.status.clone(),
                    solve_time_s: m.solve_time_s,
                },
            ),
        }
    }

    /// A pose (`geometry_msgs/msg/PoseStamped`, palm frame).
    pub fn pose(&mut self, w: &mut LogWriter, topic: PoseTopic, m: &Pose) -> Result<()> {
        let Some(ch) = self.poses[topic.index()] else {
            return Ok(());
        };
        let (position, orientation) = self.res.pose(m);
        match self.format {
            LogFormat::Ros2 => w.write_wire(
                ch,
                m.t,
                &r2::wire::PoseStamped {
                    header: r2::wire::Header::new(m.t, frames::PALM),
                    pose: r2::RosPose::new(&position, &orientation),
                },
            ),
            LogFormat::Json => w.write(
                ch,
                m.t,
                &Pose {
                    t: m.t,
                    position,
                    orientation,
                },
            ),
        }
    }

    /// The pose of an isometry at `t` on `topic`.
    pub fn pose_at(
        &mut self,
        w: &mut LogWriter,
        topic: PoseTopic,
        t: f64,
        iso: &Isometry3<f64>,
    ) -> Result<()> {
        self.pose(w, topic, &Pose::from_isometry(t, iso))
    }

    /// An event (`hx_msgs/msg/Event`: stage and kind as strings, `data` as a JSON text).
    pub fn event(&mut self, w: &mut LogWriter, e: &Event) -> Result<()> {
        let Some(ch) = self.events else {
            return Ok(());
        };
        match self.format {
            LogFormat::Ros2 => {
                let data = serde_json::to_string(&e.data).map_err(|x| {
                    crate::Error::failed(format!("cannot encode an event's data: {x}"))
                })?;
                w.write_ros(
                    ch,
                    e.t,
                    &r2::RosEvent {
                        header: Header::new(e.t, frames::PALM),
                        t: e.t,
                        stage: e.stage.name().into(),
                        kind: e.kind.name().into(),
                        finger: e.finger.and_then(|f| i32::try_from(f).ok()).unwrap_or(-1),
                        data: data.as_str().into(),
                    },
                )
            }
            LogFormat::Json => w.write(ch, e.t, e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_states_at_the_driver_rate_take_every_third_1ms_tick() {
        let mut last = None;
        let mut kept = Vec::new();
        for k in 0..10u64 {
            let ns = crate::log::to_nanos(k as f64 * 1e-3);
            if rate_due(last, ns, JOINT_STATE_RATE) {
                last = Some(ns);
                kept.push(k);
            }
        }
        assert_eq!(kept, vec![0, 3, 6, 9]);
        // a slower caller (5 ms ticks) keeps every tick; time going back starts again
        assert!(rate_due(Some(0), 5_000_000, JOINT_STATE_RATE));
        assert!(!rate_due(Some(5_000_000), 6_000_000, JOINT_STATE_RATE));
        assert!(rate_due(Some(5_000_000), 1_000_000, JOINT_STATE_RATE));
    }
}
