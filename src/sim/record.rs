//! Simulated kinesthetic demonstrations (`hx record`), as the paper's (Sec. IV-C, V): the hand grasps the
//! object with virtual springs (eq. 9) and compensates gravity, position control off; the teacher holds the
//! robot, guiding its fingers on their contacts, and moves the object along the task's path. Here the teacher
//! is two things acting from outside the hand: a grip on the object that moves it exactly along the path (an
//! infinitely stiff teacher: the object is kinematic, [`SimHand::hold_object`]) and a hold of each fingertip on its contact point, carried with the object (a spring-damper on the
//! tip, not one of the hand's actuators). The log records the joint states, the fingertip positions and forces
//! and the virtual object frame (eq. 1) at the control rate (1 kHz), for `hx learn` (`docs/dmp.md`).
//! The demonstration is what the fingertips did, not what the teacher wanted: the learner reads
//! `/frame/virtual`, computed from the sensed contacts.

use super::scene::{Scene, SceneOptions};
use super::{Fidelity, SimHand};
use crate::control::{GraspForces, TickForces, DEFAULT_VSF_SQUEEZE_PER_WEIGHT};
use crate::dmp::pose::apply_offset;
use crate::dmp::Task;
use crate::error::{Error, Result};
use crate::frame::{virtual_frame, Centre};
use crate::hand::{Command, Hand, HandSensors, Observation};
use crate::log::msg::{Event, EventKind, Fingertips, JointState, Pose, Stage, TipCommand};
use crate::log::{frames, LogWriter, PoseTopic, Resolution, RunChannels, Topics};
use nalgebra::{Isometry3, Point3, Vector3, Vector6};
use std::path::PathBuf;

/// What to record.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordOptions {
    /// Task name or file (`task2`, `task:task2`, `data/tasks/task2.json`).
    pub task: String,
    /// Object name or file.
    pub object: String,
    /// Seed of the object's variation (placement, friction; 0 = nominal) and of the sensor noise.
    pub seed: u64,
    /// Simulator fidelity.
    pub fidelity: Fidelity,
    /// Hold with the springs before the teacher moves (s, not logged).
    pub settle_s: f64,
    /// Initial spring force per finger, in object weights.
    pub squeeze_per_weight: f64,
    /// Stiffness of the teacher's hold of each fingertip on its contact (N/m).
    pub finger_stiffness: f64,
    /// zstd level of the log (0: fast default; 19: compact, for demos that are kept).
    pub compression_level: u32,
    /// The log to write.
    pub output: PathBuf,
    /// The command line, for the log's metadata.
    pub command_line: String,
}

impl RecordOptions {
    /// Checks the teacher's settings.
    fn check(&self) -> Result<()> {
        const SRC: &str = "hx record";
        crate::error::check_positive(
            SRC,
            "--finger-stiffness",
            "a finite positive stiffness (N/m)",
            self.finger_stiffness,
        )?;
        crate::error::check_positive(
            SRC,
            "--squeeze",
            "a finite positive number of object weights",
            self.squeeze_per_weight,
        )
    }

    /// Defaults for `task` on `object` written to `output`.
    pub fn new(task: &str, object: &str, output: PathBuf) -> Self {
        RecordOptions {
            task: task.to_string(),
            object: object.to_string(),
            seed: 0,
            fidelity: Fidelity::Articulated,
            settle_s: 0.5,
            squeeze_per_weight: DEFAULT_VSF_SQUEEZE_PER_WEIGHT,
            finger_stiffness: 2000.0,
            compression_level: 9,
            output,
            command_line: String::new(),
        }
    }
}

/// What a recording did (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSummary {
    /// Object name.
    pub object: String,
    /// Task name.
    pub task: String,
    /// Finger names, in the order of the per-finger fields.
    pub fingers: Vec<String>,
    /// Demonstration length (s).
    pub duration: f64,
    /// Control ticks logged (one message per channel each, marker at its own rate).
    pub samples: usize,
    /// Largest displacement of a contact point relative to the object over the demonstration (m).
    pub max_contact_slip: f64,
    /// The virtual frame's motion against the object's (both as palm-frame offsets from their start): largest
    /// position difference (m) ...
    pub frame_vs_object_position_max: f64,
    /// ... and largest rotation difference (rad).
    pub frame_vs_object_rotation_max: f64,
    /// Object motion over the demonstration: translation (m) and rotation angle (rad) from start to end.
    pub object_translation: f64,
    /// Rotation angle from start to end (rad).
    pub object_rotation: f64,
    /// Per finger, the largest distance (m) between where the teacher holds the fingertip (its contact point
    /// carried with the object) and the nearest tip position the finger reaches within its joint limits
    /// (damped-least-squares IK of the hand's URDF, warm-started at the finger's joints; at 100 Hz). Not 0:
    /// the task's path takes that contact out of the hand's workspace, and no hold can keep the finger on it.
    pub out_of_reach: Vec<f64>,
    /// Joints that reached one of their limits (within 0.01 rad) during the demonstration (articulated
    /// fidelity: the joint encoders; fingertips: the encoders' IK of the free tips).
    pub joints_at_limit: Vec<String>,
    /// Largest force (N) on the object from hand colliders other than the fingertip spheres (finger links or
    /// the palm: contact points not on a tip sphere's surface, within 0.5 mm; at 100 Hz). The fingertips
    /// fidelity has no such colliders (0).
    pub max_link_force: f64,
    /// The hand link (URDF name) that pressed with [`RecordSummary::max_link_force`]; `None` if none did.
    pub max_link_force_link: Option<String>,
    /// The smallest distance (rad) of any joint from its nearer limit over the demonstration (the joint
    /// encoders at 100 Hz; fingertips fidelity: the encoders' IK of the free tips), and that joint's name.
    pub min_joint_margin: (f64, String),
}

impl RecordSummary {
    /// Why the fingertips could not follow the object, as found: contacts out of the fingers' reach, joints
    /// at their limits, links other than the fingertips pressing on the object. Empty if none was found.
    pub fn causes(&self) -> Vec<String> {
        describe_causes(
            &self.fingers,
            &self.out_of_reach,
            &self.joints_at_limit,
            self.max_link_force,
            self.max_link_force_link.as_deref(),
        )
    }
}

/// The causes found, in words (see [`RecordSummary::causes`]): reach beyond 1 mm, link forces above 0.5 N.
fn describe_causes(
    fingers: &[String],
    out_of_reach: &[f64],
    joints_at_limit: &[String],
    link_force: f64,
    link: Option<&str>,
) -> Vec<String> {
    let mut out = Vec::new();
    for (k, d) in out_of_reach.iter().enumerate() {
        if *d > 1e-3 {
            let name = fingers.get(k).map(String::as_str).unwrap_or("?");
            out.push(format!(
                "the {name} finger's contact left its reach by up to {:.1} mm",
                d * 1e3
            ));
        }
    }
    if !joints_at_limit.is_empty() {
        out.push(format!(
            "joints at their limits: {}",
            joints_at_limit.join(", ")
        ));
    }
    if link_force > 0.5 {
        let at = link.map(|l| format!(" ({l})")).unwrap_or_default();
        out.push(format!(
            "finger links other than the tips pressed on the object with up to {link_force:.1} N{at}"
        ));
    }
    out
}

/// A contact point within this distance (m) of a tip sphere's surface is that fingertip's; any other hand
/// contact is a link's (or the palm's). Contact points lie on the colliders' surfaces (f32: ~1e-7 m).
const ON_SPHERE: f64 = 5e-4;

/// What the teacher's targets ask of the hand, tracked over the demonstration (see [`RecordSummary`]).
struct Feasibility {
    out_of_reach: Vec<f64>,
    at_limit: Vec<bool>,
    link_force: f64,
    /// The link of `link_force` (URDF name).
    link_name: Option<String>,
    /// Smallest distance of each joint from its nearer limit (rad).
    margin: Vec<f64>,
}

impl Feasibility {
    fn limit_names(&self, joints: &[String]) -> Vec<String> {
        joints
            .iter()
            .zip(&self.at_limit)
            .filter(|(_, &b)| b)
            .map(|(n, _)| n.clone())
            .collect()
    }

    fn causes(&self, joints: &[String], fingers: &[String]) -> Vec<String> {
        describe_causes(
            fingers,
            &self.out_of_reach,
            &self.limit_names(joints),
            self.link_force,
            self.link_name.as_deref(),
        )
    }

    /// The smallest joint margin (rad) and its joint.
    fn smallest_margin(&self, joints: &[String]) -> (f64, String) {
        self.margin
            .iter()
            .zip(joints)
            .fold((f64::INFINITY, String::new()), |a, (m, n)| {
                if *m < a.0 {
                    (*m, n.clone())
                } else {
                    a
                }
            })
    }

    fn new(fingers: usize, joints: usize) -> Self {
        Feasibility {
            out_of_reach: vec![0.0; fingers],
            at_limit: vec![false; joints],
            link_force: 0.0,
            link_name: None,
            margin: vec![f64::INFINITY; joints],
        }
    }

    /// One look at the hand: IK of each teacher target (`targets`, tip centres, palm frame), the joints'
    /// limits, the forces from colliders that are not at a tip sphere.
    fn update(&mut self, hand: &SimHand, q: &nalgebra::DVector<f64>, targets: &[Point3<f64>]) {
        let model = hand.model();
        for (k, t) in targets.iter().enumerate() {
            if let Ok(r) = model.ik_finger(k, t, q) {
                self.out_of_reach[k] = self.out_of_reach[k].max(r.error);
            }
        }
        for (i, (lo, hi)) in model.joint_limits().iter().enumerate() {
            if q[i] < lo + 0.01 || q[i] > hi - 0.01 {
                self.at_limit[i] = true;
            }
            self.margin[i] = self.margin[i].min((q[i] - lo).min(hi - q[i]));
        }
        let w = hand.world();
        let palm = hand.palm_pose();
        let centres: Vec<Point3<f64>> = hand.true_tip_centres().iter().map(|p| palm * p).collect();
        let r = model.tip_radius;
        let inv_dt = 1.0 / w.settings.dt;
        for pair in w.pw.narrow_phase.contact_pairs_with(w.object_collider) {
            let other_is_1 = pair.collider1 != w.object_collider;
            let other = if other_is_1 {
                pair.collider1
            } else {
                pair.collider2
            };
            if other == w.table {
                continue;
            }
            let coll = &w.pw.colliders[other];
            let mut force = 0.0;
            for m in pair.manifolds() {
                for c in &m.points {
                    if c.data.impulse <= 0.0 {
                        continue;
                    }
                    let local = if other_is_1 { c.local_p1 } else { c.local_p2 };
                    let p =
                        crate::sim::conv::point_from_rapier(coll.position().transform_point(local));
                    if centres
                        .iter()
                        .all(|c| ((c - p).norm() - r).abs() > ON_SPHERE)
                    {
                        force += c.data.impulse as f64 * inv_dt;
                    }
                }
            }
            if force > self.link_force {
                self.link_force = force;
                self.link_name = hand
                    .fingers
                    .link_of_collider(w, other)
                    .map(|l| model.tree.links[l].name.clone());
            }
        }
    }
}

/// The task's path from where the object starts (palm frame), and where the teacher holds the fingertips.
struct Path<'a> {
    task: &'a Task,
    /// Palm pose (world), fixed during the demonstration.
    palm: Isometry3<f64>,
    /// Object pose at the start (palm frame).
    start: Isometry3<f64>,
    /// Fingertip-sphere centres in the object frame, where the teacher holds them.
    tips_object: Vec<Point3<f64>>,
}

impl Path<'_> {
    /// Desired object pose (palm frame) at `t`.
    fn object_palm(&self, t: f64) -> Isometry3<f64> {
        apply_offset(&self.start, &self.task.pose_at(t))
    }

    /// Desired object pose (world) at `t`.
    fn object_world(&self, t: f64) -> Isometry3<f64> {
        self.palm * self.object_palm(t)
    }
}

/// Fingertip-sphere centres in the frame of the object at `object` (world).
fn tips_object(hand: &SimHand, object: &Isometry3<f64>) -> Vec<Point3<f64>> {
    let inv = object.inverse();
    hand.true_tip_states_world()
        .iter()
        .map(|(p, _)| inv * p)
        .collect()
}

/// The simulated teacher and the hand's springs, one control tick at a time.
struct Teacher<'a> {
    path: Path<'a>,
    springs: &'a mut GraspForces,
    /// The virtual frame at the grasp, for a tick whose contacts give none.
    frame0: Isometry3<f64>,
    dt: f64,
    /// Stiffness (N/m) and damping (N s/m) of the teacher's hold of each fingertip.
    finger_k: f64,
    finger_d: f64,
}

impl Teacher<'_> {
    /// One control tick at demonstration time `t`: the springs' forces (no position targets, gravity
    /// compensation), the teacher's grip moving the object along the path, and the teacher's hold of each
    /// fingertip on its contact, along the surface only (where a finger is in contact), so that the contact
    /// force stays the hand's spring force.
    fn tick(&mut self, hand: &mut SimHand, t: f64) -> Result<TickForces> {
        let dt = self.dt;
        let o = hand.observe();
        let frame = virtual_frame(&o.tips, Centre::MidRange).unwrap_or(self.frame0);
        let tf = self.springs.forces(&o.tips, &frame, &Vector6::zeros())?;
        // The teacher moves the object along the path (an infinitely stiff grip) ...
        let now = self.path.object_world(t);
        let next = self.path.object_world(t + dt);
        hand.hold_object(Some(next))?;
        // ... and holds each fingertip on its contact, carried with the object.
        let normals = hand.true_normals();
        let palm = self.path.palm;
        let guide = hand
            .true_tip_states_world()
            .iter()
            .zip(&self.path.tips_object)
            .zip(&normals)
            .map(|(((p, vp), c), n)| {
                let target = now * c;
                let vt = (next * c - target) / dt;
                let f = (target - p) * self.finger_k + (vt - vp) * self.finger_d;
                match n {
                    Some(n) => {
                        let n = palm.rotation * n;
                        f - n * n.dot(&f)
                    }
                    None => f,
                }
            })
            .collect();
        hand.set_tip_external_forces(Some(guide))?;
        // Position control off: the fingers carry only their spring forces (and gravity compensation).
        hand.command(&Command {
            tip_forces: Some(tf.forces.clone()),
            tip_targets: None,
            gravity_compensation: true,
            ..Default::default()
        })?;
        hand.advance()?;
        Ok(tf)
    }
}

/// The demonstration log and its channels.
struct DemoLog {
    log: LogWriter,
    ch: RunChannels,
    /// The last marker pose logged (a new one is logged when it changes).
    last_marker: Option<Isometry3<f64>>,
}

impl DemoLog {
    fn create(mut log: LogWriter, fingers: &[String]) -> Result<DemoLog> {
        Ok(DemoLog {
            ch: RunChannels::new(&mut log, fingers, Topics::default(), Resolution::Sensor)?,
            log,
            last_marker: None,
        })
    }

    fn pose(&mut self, topic: PoseTopic, t: f64, iso: &Isometry3<f64>) -> Result<()> {
        self.ch.pose(&mut self.log, topic, &pose_msg(t, iso))
    }

    fn event(&mut self, t: f64, kind: EventKind, data: serde_json::Value) -> Result<()> {
        let e = Event::new(t, Stage::Demonstration, kind, data);
        self.ch.event(&mut self.log, &e)
    }

    /// The demonstration's readings of one tick, at the sensors' resolution: joint states and fingertips.
    fn readings(
        &mut self,
        t: f64,
        o: &Observation,
        joints: &[String],
        effort: impl FnOnce() -> Vec<f64>,
    ) -> Result<()> {
        if self.ch.joints_due(t) {
            let js = JointState {
                t,
                name: joints.to_vec(),
                position: o.q.iter().map(|x| quant(*x, ANGLE_RESOLUTION)).collect(),
                velocity: o.qd.iter().map(|x| quant(*x, ANGLE_RESOLUTION)).collect(),
                effort: effort(),
            };
            self.ch.joints(&mut self.log, &js)?;
        }
        let tips = Fingertips {
            t,
            position: o
                .tips
                .iter()
                .map(|p| arr(&p.coords, POSITION_RESOLUTION))
                .collect(),
            force: o.forces.iter().map(|f| arr(f, FORCE_RESOLUTION)).collect(),
            touch: o.touch.clone(),
        };
        self.ch.tips(&mut self.log, &tips)
    }

    /// The springs' forces of a tick.
    fn command(&mut self, t: f64, tf: &TickForces) -> Result<()> {
        let c = TipCommand {
            t,
            force: tf.forces.iter().map(|f| arr(f, FORCE_RESOLUTION)).collect(),
            status: tf.status.to_string(),
            solve_time_s: 0.0,
        };
        self.ch.command(&mut self.log, &c)
    }

    /// A new marker pose `m` (logged when it changes).
    fn marker(&mut self, t: f64, m: &Isometry3<f64>) -> Result<()> {
        if self.last_marker == Some(*m) {
            return Ok(());
        }
        self.pose(PoseTopic::Marker, t, m)?;
        self.last_marker = Some(*m);
        Ok(())
    }

    /// A display tick: `/tf` (the palm in the world, the hand's links, the object frames, the cones' frames)
    /// and the scene.
    fn display_tick(
        &mut self,
        hand: &SimHand,
        q: &nalgebra::DVector<f64>,
        objects: &[(&str, Isometry3<f64>)],
        scene: &crate::log::scene::SceneTick,
    ) -> Result<()> {
        let mut objects = objects.to_vec();
        if let Some(m) = self.last_marker {
            objects.push((frames::OBJECT_MARKER, m));
        }
        self.ch.display_tick(
            &mut self.log,
            Some(&crate::log::HandFrames {
                palm: Some(hand.palm_pose()),
                model: Some(hand.model()),
                q,
                objects: &objects,
            }),
            scene,
        )
    }
}

/// The error of a demonstration whose grasp was lost at `t`, with what the record found of its causes.
fn grasp_lost(object: &str, t: f64, causes: &[String], opts: &RecordOptions) -> Error {
    let causes = if causes.is_empty() {
        String::new()
    } else {
        format!(" ({})", causes.join("; "))
    };
    Error::failed(format!(
        "hx record: the grasp of {object} was lost at t = {t:.3} s of the demonstration (fewer than 2 fingers in touch for 0.5 s){causes}; nothing written to {}",
        opts.output.display()
    ))
}

pub use crate::log::{quant, ANGLE_RESOLUTION, FORCE_RESOLUTION, POSITION_RESOLUTION};
/// Rate of the truth, teacher and command channels (Hz); the demonstration channels are logged every tick.
pub const AUX_RATE: f64 = 100.0;

fn arr(v: &Vector3<f64>, res: f64) -> [f64; 3] {
    [quant(v.x, res), quant(v.y, res), quant(v.z, res)]
}

/// A pose message with positions and quaternion components at the log's resolution.
fn pose_msg(t: f64, iso: &Isometry3<f64>) -> Pose {
    let mut p = Pose::from_isometry(t, iso);
    for x in p.position.iter_mut() {
        *x = quant(*x, POSITION_RESOLUTION);
    }
    for x in p.orientation.iter_mut() {
        *x = quant(*x, ANGLE_RESOLUTION);
    }
    p
}

/// How well the fingers and their virtual frame followed the object during the demonstration (palm frame).
struct Following {
    /// The object's pose when the demonstration starts.
    object_start: Isometry3<f64>,
    /// The tip-sphere centres then, in the object frame.
    tips_object: Vec<Point3<f64>>,
    /// The virtual frame's first pose.
    frame_start: Option<Isometry3<f64>>,
    /// Largest motion of a tip centre relative to the object (m).
    slip: f64,
    /// Largest difference between the virtual frame's and the object's motion, in position (m) and angle (rad).
    frame_position: f64,
    frame_rotation: f64,
}

impl Following {
    fn new(object_start: Isometry3<f64>, tips: &[Point3<f64>]) -> Self {
        let inv0 = object_start.inverse();
        Following {
            object_start,
            tips_object: tips.iter().map(|p| inv0 * p).collect(),
            frame_start: None,
            slip: 0.0,
            frame_position: 0.0,
            frame_rotation: 0.0,
        }
    }

    /// Books the virtual frame `f` against the object's true pose `truth`.
    fn frame(&mut self, f: &Isometry3<f64>, truth: &Isometry3<f64>) {
        let fs = *self.frame_start.get_or_insert(*f);
        let df = crate::dmp::pose::offset_between(&fs, f);
        let dobj = crate::dmp::pose::offset_between(&self.object_start, truth);
        self.frame_position = self
            .frame_position
            .max((df.translation.vector - dobj.translation.vector).norm());
        self.frame_rotation = self
            .frame_rotation
            .max(df.rotation.angle_to(&dobj.rotation));
    }

    /// Books the tip centres against the object's true pose.
    fn tips(&mut self, truth: &Isometry3<f64>, centres: &[Point3<f64>]) {
        let inv = truth.inverse();
        for (p, p0) in centres.iter().zip(&self.tips_object) {
            self.slip = self.slip.max((inv * p - p0).norm());
        }
    }
}

/// Records a demonstration on the simulated hand (see the module doc) and writes the log. Fails (no log
/// written) when the grasp is lost: fewer than 2 fingers in touch for more than 0.5 s.
pub fn record(opts: &RecordOptions) -> Result<RecordSummary> {
    opts.check()?;
    let task = Task::resolve(&opts.task)?;
    let scene = Scene::new(&SceneOptions::trial(&opts.object, opts.fidelity, opts.seed))?;
    let mut info = scene.run_info(&opts.command_line);
    let Scene {
        object, mut hand, ..
    } = scene;
    info.inputs.insert("task".into(), opts.task.clone());
    info.extra.insert("kind".into(), "demonstration".into());
    info.extra.insert("task".into(), task.file.name.clone());
    hand.pregrasp()?;
    let dt = hand.layout().dt;
    let fingers = hand.layout().fingers.clone();
    let joints = hand.layout().joints.clone();

    // The springs, set at the grasp.
    let tips0 = hand.observe().tips;
    let frame0 = virtual_frame(&tips0, Centre::MidRange)?;
    let pts: Vec<Vector3<f64>> = tips0.iter().map(|p| p.coords).collect();
    let mut springs = GraspForces::Vsf(crate::grasp::VirtualSprings::with_squeeze(
        &pts,
        &frame0.translation.vector,
        opts.squeeze_per_weight * object.mass * super::world::GRAVITY,
    )?);
    let palm = hand.palm_pose();
    let start_world = hand.true_object_pose_world();
    let finger_k = opts.finger_stiffness;
    let mut teacher = Teacher {
        path: Path {
            task: &task,
            palm,
            start: palm.inverse() * start_world,
            tips_object: tips_object(&hand, &start_world),
        },
        springs: &mut springs,
        frame0,
        dt,
        finger_k,
        finger_d: 2.0 * (finger_k * hand.config().tip_mass).sqrt(),
    };

    // Settle: the springs close, the teacher holds the object where it is.
    let settle = (opts.settle_s.max(0.0) / dt).round() as usize;
    for _ in 0..settle {
        teacher.tick(&mut hand, 0.0)?;
    }
    // The demonstration starts from where the object and the fingers are now.
    let start_world = hand.true_object_pose_world();
    teacher.path.start = palm.inverse() * start_world;
    teacher.path.tips_object = tips_object(&hand, &start_world);

    let mut log = DemoLog::create(
        LogWriter::create_with(&opts.output, &info, opts.compression_level)?,
        &hand.layout().fingers.clone(),
    )?;
    let tf_every = frames::tf_every(dt);
    log.ch.scene_object(&mut log.log, 0.0, &object.parts)?;
    log.event(
        0.0,
        EventKind::Start,
        serde_json::json!({"task": task.file.name, "object": object.name, "fingers": fingers}),
    )?;

    let t0 = hand.observe().t;
    let steps = (task.duration() / dt).round() as usize;
    let aux_every = ((1.0 / AUX_RATE) / dt).round().max(1.0) as usize;
    let mut follow = Following::new(teacher.path.start, &hand.true_tip_centres());
    let mut lost_since: Option<f64> = None;
    let mut samples = 0usize;
    let mut feas = Feasibility::new(fingers.len(), joints.len());
    for k in 0..=steps {
        let o = hand.observe();
        let t = quant((o.t - t0).max(0.0), 1e-6);
        let truth = hand.true_object_pose();
        let desired = teacher.path.object_palm(t);
        let effort = || {
            hand.joint_efforts()
                .map(|e| e.iter().map(|x| quant(*x, ANGLE_RESOLUTION)).collect())
                .unwrap_or_default()
        };
        log.readings(t, &o, &joints, effort)?;
        let aux = k % aux_every == 0;
        if aux {
            let targets: Vec<Point3<f64>> =
                teacher.path.tips_object.iter().map(|c| truth * c).collect();
            feas.update(&hand, &o.q, &targets);
            log.pose(PoseTopic::True, t, &truth)?;
            log.pose(PoseTopic::Desired, t, &desired)?;
        }
        let frame = virtual_frame(&o.tips, Centre::MidRange).ok();
        if let Some(f) = &frame {
            log.pose(PoseTopic::Virtual, t, f)?;
            follow.frame(f, &truth);
        }
        if let Some(m) = o.marker {
            log.marker(t, &m)?;
        }
        if (k as u64).is_multiple_of(tf_every) {
            let mut objects = vec![(frames::OBJECT, truth), (frames::OBJECT_DESIRED, desired)];
            if let Some(f) = &frame {
                objects.push((frames::VIRTUAL_FRAME, *f));
            }
            log.display_tick(
                &hand,
                &o.q,
                &objects,
                &crate::log::scene::SceneTick {
                    t,
                    contacts: o.tips.clone(),
                    touch: o.touch.clone(),
                    measured: o.forces.clone(),
                    commanded: Vec::new(),
                    true_cones: crate::log::scene::true_cones(&hand),
                    estimated_cones: Vec::new(),
                },
            )?;
        }
        follow.tips(&truth, &hand.true_tip_centres());
        samples += 1;
        // the grasp must hold
        if o.touch.iter().filter(|&&b| b).count() < 2 {
            let since = *lost_since.get_or_insert(t);
            if t - since > 0.5 {
                return Err(grasp_lost(
                    &object.name,
                    t,
                    &feas.causes(&joints, &fingers),
                    opts,
                ));
            }
        } else {
            lost_since = None;
        }
        if k == steps {
            break;
        }
        let tf = teacher.tick(&mut hand, t)?;
        if aux {
            log.command(t, &tf)?;
        }
    }
    let t_end = (hand.observe().t - t0).max(0.0);
    let end = hand.true_object_pose();
    let motion = crate::dmp::pose::offset_between(&follow.object_start, &end);
    log.event(t_end, EventKind::End, serde_json::Value::Null)?;
    log.log.finish()?;
    Ok(RecordSummary {
        object: object.name.clone(),
        task: task.file.name.clone(),
        fingers: fingers.clone(),
        duration: t_end,
        samples,
        max_contact_slip: follow.slip,
        frame_vs_object_position_max: follow.frame_position,
        frame_vs_object_rotation_max: follow.frame_rotation,
        object_translation: motion.translation.vector.norm(),
        object_rotation: motion.rotation.angle(),
        out_of_reach: feas.out_of_reach.clone(),
        joints_at_limit: feas.limit_names(&joints),
        max_link_force: feas.link_force,
        max_link_force_link: feas.link_name.clone(),
        min_joint_margin: feas.smallest_margin(&joints),
    })
}

#[cfg(test)]
mod tests {
    use super::describe_causes;

    #[test]
    fn causes_name_the_finger_the_joints_and_the_link() {
        let fingers: Vec<String> = ["index", "middle", "ring", "thumb"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let c = describe_causes(
            &fingers,
            &[0.0081, 0.0005, 0.0, 0.0],
            &["joint_0.0".to_string()],
            12.34,
            Some("link_6.0"),
        );
        assert_eq!(
            c,
            vec![
                "the index finger's contact left its reach by up to 8.1 mm".to_string(),
                "joints at their limits: joint_0.0".to_string(),
                "finger links other than the tips pressed on the object with up to 12.3 N (link_6.0)"
                    .to_string(),
            ]
        );
        // within 1 mm of reach and 0.5 N of link force: nothing to say
        assert!(describe_causes(&fingers, &[0.001, 0.0, 0.0, 0.0], &[], 0.5, None).is_empty());
    }
}
