//! `hx sim`: place an object, pre-grasp, hold it with forces toward the centre (optionally lift it), log
//! everything and summarise.

use super::hand::{Fidelity, SimHand};
use super::scene::{ObjectVariation, Scene, SceneOptions};
use crate::error::Result;
use crate::frame::{virtual_frame, Centre};
use crate::hand::{Command, HandSensors, Observation};
use crate::log::msg::{Fingertips, FrameTransform, FrameTransforms, JointState, Pose};
use crate::log::{ChannelId, LogWriter, RunInfo};
use nalgebra::{Isometry3, Point3};
use std::path::PathBuf;

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct SimRunOptions {
    /// Built-in object name or object file path.
    pub object: String,
    /// Simulated time of the hold after the pre-grasp (s).
    pub seconds: f64,
    /// Hand fidelity.
    pub fidelity: Fidelity,
    /// Noise seed.
    pub seed: u64,
    /// Arm lift during the hold (m, 0 for none).
    pub lift: f64,
    /// MCAP log to write, if any.
    pub log: Option<PathBuf>,
    /// The command line, for the log's run info.
    pub command_line: String,
}

/// What happened.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSummary {
    /// Object name.
    pub object: String,
    /// Fidelity.
    pub fidelity: Fidelity,
    /// Simulated time, pre-grasp included (s).
    pub sim_time: f64,
    /// Displacement of the object in the world over the hold (m).
    pub object_displacement_world: f64,
    /// Displacement of the object relative to the palm over the hold (m).
    pub object_displacement_hand: f64,
    /// Largest displacement of a contact point relative to the object over the hold (m): a slip.
    pub max_slip: f64,
    /// Finger names.
    pub fingers: Vec<String>,
    /// Mean measured contact force magnitude per finger over the hold (N).
    pub mean_force: Vec<f64>,
    /// Angle between the force toward the centre and the true inward normal, per grasp point (rad).
    pub centre_force_deviation: Vec<f64>,
    /// Friction cone half-angle arctan(mu) (rad).
    pub cone: f64,
    /// Number of simulated steps.
    pub steps: u64,
}

struct Channels {
    joints: ChannelId,
    tips: ChannelId,
    truth: ChannelId,
    marker: ChannelId,
    virt: ChannelId,
    tf: ChannelId,
}

struct Logger {
    w: LogWriter,
    ch: Channels,
    last_marker: Option<Isometry3<f64>>,
}

impl Logger {
    fn create(path: &std::path::Path, info: &RunInfo) -> Result<Logger> {
        let mut w = LogWriter::create(path, info)?;
        let ch = Channels {
            joints: w.channel::<JointState>("/hand/joint_states")?,
            tips: w.channel::<Fingertips>("/hand/tips")?,
            truth: w.channel::<Pose>("/object/true")?,
            marker: w.channel::<Pose>("/object/marker")?,
            virt: w.channel::<Pose>("/frame/virtual")?,
            tf: w.channel::<FrameTransforms>("/tf")?,
        };
        Ok(Logger {
            w,
            ch,
            last_marker: None,
        })
    }

    fn write(&mut self, hand: &SimHand, o: &Observation) -> Result<()> {
        let t = o.t;
        let layout = hand.layout();
        let effort = vec![0.0; o.q.len()];
        self.w.write(
            self.ch.joints,
            t,
            &JointState {
                t,
                name: layout.joints.clone(),
                position: o.q.iter().copied().collect(),
                velocity: o.qd.iter().copied().collect(),
                effort,
            },
        )?;
        self.w.write(
            self.ch.tips,
            t,
            &Fingertips {
                t,
                position: o.tips.iter().map(|p| [p.x, p.y, p.z]).collect(),
                force: o.forces.iter().map(|f| [f.x, f.y, f.z]).collect(),
                touch: o.touch.clone(),
            },
        )?;
        let truth = hand.true_object_pose();
        self.w
            .write(self.ch.truth, t, &Pose::from_isometry(t, &truth))?;
        let mut tf = vec![
            FrameTransform::new(t, "world", "palm", &hand.palm_pose()),
            FrameTransform::new(t, "palm", "object", &truth),
        ];
        if let Some(m) = o.marker {
            if self.last_marker != Some(m) {
                self.w
                    .write(self.ch.marker, t, &Pose::from_isometry(t, &m))?;
                self.last_marker = Some(m);
            }
            tf.push(FrameTransform::new(t, "palm", "marker", &m));
        }
        if let Ok(v) = virtual_frame(&o.tips, Centre::MidRange) {
            self.w.write(self.ch.virt, t, &Pose::from_isometry(t, &v))?;
            tf.push(FrameTransform::new(t, "palm", "virtual", &v));
        }
        for (k, p) in o.tips.iter().enumerate() {
            let iso = Isometry3::translation(p.x, p.y, p.z);
            tf.push(FrameTransform::new(
                t,
                "palm",
                &format!("tip_{}", layout.fingers[k]),
                &iso,
            ));
        }
        self.w
            .write(self.ch.tf, t, &FrameTransforms { transforms: tf })
    }
}

/// Runs `hx sim`: pre-grasp, hold with [`SimHand`]'s hold force toward the centre of the tips (position targets
/// at the contacts), lift the arm by `lift` if asked, log every step.
pub fn run_sim(opts: &SimRunOptions) -> Result<SimSummary> {
    crate::error::check_finite("hx sim", "--seconds", &[opts.seconds])?;
    if opts.seconds < 0.0 {
        return Err(crate::Error::invalid_found(
            "hx sim",
            "--seconds",
            "a non-negative duration (s)",
            opts.seconds,
        ));
    }
    crate::error::check_finite("hx sim", "--lift", &[opts.lift])?;
    let scene = Scene::new(&SceneOptions {
        variation: ObjectVariation::Nominal,
        ..SceneOptions::trial(&opts.object, opts.fidelity, opts.seed)
    })?;
    let mut log = match &opts.log {
        Some(p) => Some(Logger::create(p, &scene.run_info(&opts.command_line))?),
        None => None,
    };
    let Scene {
        object: obj,
        mut hand,
        ..
    } = scene;
    if let Some(l) = log.as_mut() {
        l.write(&hand, &hand.observe())?;
    }
    // pre-grasp, logged step by step
    hand.pregrasp_with(|h| match log.as_mut() {
        Some(l) => l.write(h, &h.observe()),
        None => Ok(()),
    })?;
    let start_obj_world = hand.true_object_pose_world();
    let start_obj_hand = hand.true_object_pose();
    let start_tips: Vec<Point3<f64>> = {
        let inv = start_obj_hand.inverse();
        hand.observe().tips.iter().map(|p| inv * p).collect()
    };
    let mut hold = Command {
        tip_targets: Some(hand.true_tip_centres()),
        gravity_compensation: true,
        ..Default::default()
    };
    let steps = (opts.seconds / hand.layout().dt).round() as u64;
    let nf = hand.layout().fingers.len();
    let mut force_sum = vec![0.0; nf];
    let mut max_slip: f64 = 0.0;
    for i in 0..steps {
        let o = hand.observe();
        let c = crate::sim::object::mid_range(&o.tips);
        hold.tip_forces = Some(
            o.tips
                .iter()
                .map(|p| (c - p).normalize() * hand.config().hold_force)
                .collect(),
        );
        if i == 0 && opts.lift != 0.0 {
            hold.arm_height = Some(opts.lift);
        }
        hand.command_centres(&hold)?;
        hand.advance()?;
        let o = hand.observe();
        let inv = hand.true_object_pose().inverse();
        for k in 0..nf {
            force_sum[k] += o.forces[k].norm();
            max_slip = max_slip.max((inv * o.tips[k] - start_tips[k]).norm());
        }
        if let Some(l) = log.as_mut() {
            l.write(&hand, &o)?;
        }
    }
    if let Some(l) = log {
        l.w.finish()?;
    }
    let end_world = hand.true_object_pose_world();
    let end_hand = hand.true_object_pose();
    Ok(SimSummary {
        object: obj.name.clone(),
        fidelity: opts.fidelity,
        sim_time: hand.time(),
        object_displacement_world: (end_world.translation.vector
            - start_obj_world.translation.vector)
            .norm(),
        object_displacement_hand: (end_hand.translation.vector - start_obj_hand.translation.vector)
            .norm(),
        max_slip,
        fingers: hand.layout().fingers.clone(),
        mean_force: force_sum.iter().map(|s| s / steps.max(1) as f64).collect(),
        centre_force_deviation: obj.centre_force_deviation().to_vec(),
        cone: obj.mu.atan(),
        steps: (hand.time() / hand.layout().dt).round() as u64,
    })
}
