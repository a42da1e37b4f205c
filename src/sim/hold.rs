//! `hx sim`: place an object, pre-grasp, hold it with forces toward the centre (optionally lift it), log
//! everything and summarise.

use super::hand::{Fidelity, SimHand};
use super::scene::{ObjectVariation, Scene, SceneOptions};
use crate::error::Result;
use crate::frame::{virtual_frame, Centre};
use crate::hand::{Command, HandSensors, Observation};
use crate::log::{
    frames, LogWriter, PoseTopic, Resolution, RunChannels, RunInfo, Topics, POSE_RATE,
};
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
    /// The fingertips' contact model.
    pub tip_contact: super::contact::TipContactModel,
    /// Which point of each fingertip the hand reports as its position.
    pub tip_position: super::TipPosition,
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

struct Logger {
    w: LogWriter,
    ch: RunChannels,
    last_marker: Option<Isometry3<f64>>,
    /// Steps logged.
    steps: u64,
    tf_every: u64,
    /// Steps between two samples of `/object/true` and `/frame/virtual` (their rate in a run log,
    /// [`POSE_RATE`]).
    pose_every: u64,
}

impl Logger {
    fn create(path: &std::path::Path, info: &RunInfo, hand: &SimHand) -> Result<Logger> {
        let mut w = LogWriter::create(path, info)?;
        let topics = Topics {
            command: false,
            poses: [true, true, false, true],
            events: false,
            ..Topics::default()
        };
        let layout = hand.layout();
        let ch = RunChannels::new(&mut w, &layout.fingers, topics, Resolution::Sensor)?;
        Ok(Logger {
            w,
            ch,
            last_marker: None,
            steps: 0,
            tf_every: frames::tf_every(layout.dt),
            pose_every: ((1.0 / POSE_RATE) / layout.dt).round().max(1.0) as u64,
        })
    }

    fn write(&mut self, hand: &SimHand, o: &Observation) -> Result<()> {
        let t = o.t;
        let layout = hand.layout();
        if self.ch.joints_due(t) {
            let effort = hand.joint_efforts();
            self.ch.joints_at(
                &mut self.w,
                t,
                &layout.joints,
                o.q.as_slice(),
                o.qd.as_slice(),
                effort.as_ref().map_or(&[][..], |e| e.as_slice()),
            )?;
        }
        self.ch
            .tips_at(&mut self.w, t, &o.tips, &o.forces, &o.touch)?;
        let pose_due = self.steps.is_multiple_of(self.pose_every);
        let tf_due = self.steps.is_multiple_of(self.tf_every);
        let truth = hand.true_object_pose();
        if pose_due {
            self.ch.pose_at(&mut self.w, PoseTopic::True, t, &truth)?;
        }
        if let Some(m) = o.marker {
            if self.last_marker != Some(m) {
                self.ch.pose_at(&mut self.w, PoseTopic::Marker, t, &m)?;
                self.last_marker = Some(m);
            }
        }
        let virt = if pose_due || tf_due {
            virtual_frame(&o.tips, Centre::MidRange).ok()
        } else {
            None
        };
        if let (true, Some(v)) = (pose_due, &virt) {
            self.ch.pose_at(&mut self.w, PoseTopic::Virtual, t, v)?;
        }
        if tf_due {
            let mut objects = vec![(frames::OBJECT, truth)];
            if let Some(m) = self.last_marker {
                objects.push((frames::OBJECT_MARKER, m));
            }
            if let Some(v) = virt {
                objects.push((frames::VIRTUAL_FRAME, v));
            }
            self.ch.display_tick(
                &mut self.w,
                Some(&crate::log::HandFrames {
                    palm: Some(hand.palm_pose()),
                    model: Some(hand.model()),
                    q: &o.q,
                    objects: &objects,
                }),
                &crate::log::scene::SceneTick {
                    t,
                    contacts: o.tips.clone(),
                    touch: o.touch.clone(),
                    measured: o.forces.clone(),
                    commanded: Vec::new(),
                    true_cones: crate::log::scene::true_cones(hand),
                    estimated_cones: Vec::new(),
                },
            )?;
        }
        self.steps += 1;
        Ok(())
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
        tip_contact: opts.tip_contact,
        tip_position: opts.tip_position,
        ..SceneOptions::trial(&opts.object, opts.fidelity, opts.seed)
    })?;
    let mut log = match &opts.log {
        Some(p) => Some(Logger::create(
            p,
            &scene.run_info(&opts.command_line),
            &scene.hand,
        )?),
        None => None,
    };
    let Scene {
        object: obj,
        mut hand,
        ..
    } = scene;
    if let Some(l) = log.as_mut() {
        l.ch.scene_object(&mut l.w, hand.observe().t, &obj.parts)?;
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
