//! A manipulation run over any [`Hand`]: hold, lift with the arm, execute the learned task with the hybrid
//! controller, log everything. A run where the object is lost is logged and reported as a failure
//! ([`Outcome::failed`]), never a crash.

use super::{limit_to_workspace, tip_targets, weight_wrench, GraspForces};
use crate::dmp::pose::{apply_offset, offset_between};
use crate::dmp::PoseDmp;
use crate::error::Result;
use crate::frame::{virtual_frame, Centre};
use crate::hand::{Command, Hand, HandSensors, Observation};
use crate::log::msg::{
    self, Event, Fingertips, FrameTransform, FrameTransforms, JointState, Pose, TipCommand,
};
use crate::log::{ChannelId, LogWriter};
use nalgebra::{Isometry3, Point3, Vector3, Vector6};
use std::collections::BTreeMap;

/// Name of the metadata record written at the end of a run with its outcome.
pub const OUTCOME_METADATA: &str = "hx.outcome";

/// Settings of a manipulation run (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct ManipulateParams {
    /// Hold before lifting (s).
    pub hold_s: f64,
    /// Height the arm lifts the object (m).
    pub lift_height: f64,
    /// Duration of the lift (s); the object's weight enters the GFO gradually over it.
    pub lift_s: f64,
    /// Hold after lifting, before the task (s).
    pub settle_s: f64,
    /// Task duration (s).
    pub duration: f64,
    /// Offset of the goal from the demonstrated one (palm frame; translation added, rotation pre-multiplied).
    pub goal_offset: Option<Isometry3<f64>>,
    /// Object mass for the weight wrench (kg).
    pub mass: f64,
    /// Gravity in the palm frame (m/s^2).
    pub gravity_palm: Vector3<f64>,
    /// The run fails when fewer fingers than this are in touch ...
    pub min_fingers_in_touch: usize,
    /// ... for longer than this (s).
    pub lost_touch_s: f64,
    /// The run fails when the tracked object is further than this from where the hand should hold it (m).
    pub max_object_error: f64,
    /// Rate of the pose channels and joint states in the log (Hz); tips and commands are logged every tick.
    pub log_rate: f64,
    /// Write the GFO's wall-clock solve time of every tick into `/hand/command` (`solve_time_s`). Off by
    /// default: it is a measurement of the machine, so a log with it is not byte-identical between two runs
    /// of the same seed; without it the field is 0 and the log is deterministic. The outcome reports the
    /// mean and maximum solve times either way.
    pub log_solve_time: bool,
}

impl Default for ManipulateParams {
    fn default() -> Self {
        ManipulateParams {
            hold_s: 0.3,
            lift_height: 0.05,
            lift_s: 1.5,
            settle_s: 0.5,
            duration: 16.0,
            goal_offset: None,
            mass: 0.1,
            gravity_palm: Vector3::new(0.0, 0.0, -9.81),
            min_fingers_in_touch: 2,
            lost_touch_s: 0.5,
            max_object_error: 0.03,
            log_rate: 100.0,
            log_solve_time: false,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The object was lost.
    pub failed: bool,
    /// Why, if it failed.
    pub reason: Option<String>,
    /// Control ticks run.
    pub ticks: usize,
    /// Simulated (or real) time at the end (s).
    pub end_time: f64,
    /// Ticks per force status (`solved`, `infeasible-relaxed`, `failed-relaxed`, `infeasible-fallback`,
    /// `failed-fallback`, `vsf`).
    pub statuses: BTreeMap<String, usize>,
    /// Mean and largest solver time (s).
    pub solve_time_mean_s: f64,
    /// Largest solver time (s).
    pub solve_time_max_s: f64,
}

struct Channels {
    joints: ChannelId,
    tips: ChannelId,
    command: ChannelId,
    marker: ChannelId,
    truth: ChannelId,
    desired: ChannelId,
    virt: ChannelId,
    events: ChannelId,
    tf: ChannelId,
}

impl Channels {
    fn new(w: &mut LogWriter) -> Result<Self> {
        Ok(Channels {
            joints: w.channel::<JointState>(msg::JOINT_STATES)?,
            tips: w.channel::<Fingertips>(msg::TIPS)?,
            command: w.channel::<TipCommand>(msg::COMMAND)?,
            marker: w.channel::<Pose>(msg::OBJECT_MARKER)?,
            truth: w.channel::<Pose>(msg::OBJECT_TRUE)?,
            desired: w.channel::<Pose>(msg::OBJECT_DESIRED)?,
            virt: w.channel::<Pose>(msg::VIRTUAL_FRAME)?,
            events: w.channel::<Event>(msg::EVENTS)?,
            tf: w.channel::<FrameTransforms>(msg::TF)?,
        })
    }
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Virtual frame, fingertips and marker pose at the start of the task.
type TaskStart = (Isometry3<f64>, Vec<Point3<f64>>, Isometry3<f64>);

enum Phase {
    Hold,
    Lift { t0: f64 },
    Settle,
    Task,
}

impl Phase {
    fn name(&self) -> &'static str {
        match self {
            Phase::Hold => "hold",
            Phase::Lift { .. } => "lift",
            Phase::Settle => "settle",
            Phase::Task => "task",
        }
    }
}

/// Runs a manipulation on a pre-grasped `hand`: hold, lift, task (the `dmp` reproduced from the virtual
/// frame at the start of the task), logging to `log`. `truth` gives the true object pose (palm frame) where
/// the hand knows it (a simulator). `workspace`, the hand's kinematic model if known, keeps the method's
/// fingertip targets inside the joint ranges ([`super::limit_to_workspace`]; `None`: no such restriction).
/// Errors only for invalid input or a log that cannot be written; a lost
/// object is an [`Outcome`] with `failed = true`, also written to the log's `hx.outcome` record.
pub fn manipulate<H: Hand + ?Sized>(
    hand: &mut H,
    forces: &mut GraspForces,
    dmp: &PoseDmp,
    params: &ManipulateParams,
    log: &mut LogWriter,
    truth: &dyn Fn(&H) -> Option<Isometry3<f64>>,
    workspace: Option<&crate::hand::HandModel>,
) -> Result<Outcome> {
    let ch = Channels::new(log)?;
    let layout = hand.layout().clone();
    let dt = layout.dt;
    let log_every = ((1.0 / params.log_rate) / dt).round().max(1.0) as usize;
    let obs0 = hand.observe();
    let tips0 = obs0.tips.clone();
    let mut frame = virtual_frame(&tips0, Centre::MidRange)?;
    let marker0 = obs0.marker;
    let weight = weight_wrench(params.mass, &params.gravity_palm);

    // The desired virtual frame trajectory, demonstrated motion re-based on the task's start (set later).
    let goal = match &params.goal_offset {
        Some(off) => apply_offset(&dmp.goal, off),
        None => dmp.goal,
    };
    let rollout = dmp.rollout(&dmp.start, &goal, params.duration, 1.0 / dt);

    let mut outcome = Outcome {
        failed: false,
        reason: None,
        ticks: 0,
        end_time: obs0.t,
        statuses: BTreeMap::new(),
        solve_time_mean_s: 0.0,
        solve_time_max_s: 0.0,
    };
    let mut solve_sum = 0.0;
    let mut phase = Phase::Hold;
    let mut phase_start = obs0.t;
    let mut task_start: Option<TaskStart> = None;
    let mut lost_since: Option<f64> = None;
    let mut last_marker: Option<Isometry3<f64>> = None;
    let mut tick = 0usize;
    let event = |log: &mut LogWriter, t: f64, stage: &str, kind: &str, data: serde_json::Value| {
        log.write(
            ch.events,
            t,
            &Event {
                t,
                stage: stage.to_string(),
                kind: kind.to_string(),
                finger: None,
                data,
            },
        )
    };
    event(log, obs0.t, "hold", "start", serde_json::Value::Null)?;

    loop {
        let obs: Observation = hand.observe();
        let t = obs.t;
        // Phase transitions.
        let elapsed = t - phase_start;
        let next = match phase {
            Phase::Hold if elapsed >= params.hold_s => Some(Phase::Lift { t0: t }),
            Phase::Lift { .. } if elapsed >= params.lift_s => Some(Phase::Settle),
            Phase::Settle if elapsed >= params.settle_s => Some(Phase::Task),
            Phase::Task if elapsed >= params.duration => None,
            _ => Some(match phase {
                Phase::Hold => Phase::Hold,
                Phase::Lift { t0 } => Phase::Lift { t0 },
                Phase::Settle => Phase::Settle,
                Phase::Task => Phase::Task,
            }),
        };
        let Some(next) = next else {
            event(log, t, "task", "end", serde_json::Value::Null)?;
            break;
        };
        if next.name() != phase.name() {
            event(log, t, phase.name(), "end", serde_json::Value::Null)?;
            event(log, t, next.name(), "start", serde_json::Value::Null)?;
            phase_start = t;
            if let Phase::Task = next {
                // The task starts from the virtual frame and marker pose the hand holds now.
                let m = obs.marker.or(marker0).unwrap_or(frame);
                task_start = Some((frame, obs.tips.clone(), m));
            }
        }
        phase = next;

        if let Ok(f) = virtual_frame(&obs.tips, Centre::MidRange) {
            frame = f;
        }
        // The desired virtual frame and fingertip targets of this tick.
        let (targets, desired_object) = match (&phase, &task_start) {
            (Phase::Task, Some((xs, tips_s, ms))) => {
                let k = (((t - phase_start) / dt).round() as usize).min(rollout.poses.len() - 1);
                let xd = apply_offset(xs, &offset_between(&dmp.start, &rollout.poses[k]));
                let desired_object = xd * xs.inverse() * ms;
                (tip_targets(xs, tips_s, &xd), Some(desired_object))
            }
            _ => (tips0.clone(), None),
        };
        let mut targets = forces.position_targets(&obs.tips, &targets);
        if let (Some(model), GraspForces::Gfo { .. }) = (workspace, &*forces) {
            targets = limit_to_workspace(model, &obs.q, &obs.tips, &targets);
        }
        let (w_ext, arm) = match phase {
            Phase::Hold => (Vector6::zeros(), 0.0),
            Phase::Lift { t0 } => {
                let s = ((t - t0) / params.lift_s).clamp(0.0, 1.0);
                (weight * s, params.lift_height * s)
            }
            Phase::Settle | Phase::Task => (weight, params.lift_height),
        };
        let tf = forces.forces(&obs.tips, &frame, &w_ext)?;
        *outcome.statuses.entry(tf.status.to_string()).or_insert(0) += 1;
        solve_sum += tf.solve_time_s;
        outcome.solve_time_max_s = outcome.solve_time_max_s.max(tf.solve_time_s);

        // Log this tick.
        log.write(
            ch.tips,
            t,
            &Fingertips {
                t,
                position: obs.tips.iter().map(|p| arr(&p.coords)).collect(),
                force: obs.forces.iter().map(arr).collect(),
                touch: obs.touch.clone(),
            },
        )?;
        log.write(
            ch.command,
            t,
            &TipCommand {
                t,
                force: tf.forces.iter().map(arr).collect(),
                status: tf.status.to_string(),
                solve_time_s: if params.log_solve_time {
                    tf.solve_time_s
                } else {
                    0.0
                },
            },
        )?;
        if let Some(m) = obs.marker {
            if last_marker != Some(m) {
                log.write(ch.marker, t, &Pose::from_isometry(t, &m))?;
                log.write(
                    ch.tf,
                    t,
                    &FrameTransforms {
                        transforms: vec![
                            FrameTransform::new(t, "palm", "object_marker", &m),
                            FrameTransform::new(t, "palm", "virtual_frame", &frame),
                        ],
                    },
                )?;
                last_marker = Some(m);
            }
        }
        if tick.is_multiple_of(log_every) {
            log.write(
                ch.joints,
                t,
                &JointState {
                    t,
                    name: layout.joints.clone(),
                    position: obs.q.iter().copied().collect(),
                    velocity: obs.qd.iter().copied().collect(),
                    effort: Vec::new(),
                },
            )?;
            log.write(ch.virt, t, &Pose::from_isometry(t, &frame))?;
            if let Some(x) = truth(hand) {
                log.write(ch.truth, t, &Pose::from_isometry(t, &x))?;
            }
            if let Some(d) = &desired_object {
                log.write(ch.desired, t, &Pose::from_isometry(t, d))?;
            }
        }

        // Is the object lost?
        let in_touch = obs.touch.iter().filter(|&&b| b).count();
        if in_touch < params.min_fingers_in_touch {
            let since = *lost_since.get_or_insert(t);
            if t - since > params.lost_touch_s {
                outcome.failed = true;
                outcome.reason = Some(format!(
                    "fewer than {} fingers in touch for more than {} s (at t = {:.3} s, {} phase)",
                    params.min_fingers_in_touch,
                    params.lost_touch_s,
                    t,
                    phase.name()
                ));
            }
        } else {
            lost_since = None;
        }
        if let (Some(m), false) = (obs.marker, outcome.failed) {
            // Where the object should be: carried by the palm until the task, then the desired pose.
            let expected = desired_object.or(marker0);
            if let Some(e) = expected {
                let d = (m.translation.vector - e.translation.vector).norm();
                if d > params.max_object_error {
                    outcome.failed = true;
                    outcome.reason = Some(format!(
                        "object lost: tracked {:.1} cm from where the hand should hold it (limit {:.1} cm) at t = {:.3} s, {} phase",
                        d * 100.0,
                        params.max_object_error * 100.0,
                        t,
                        phase.name()
                    ));
                }
            }
        }
        if outcome.failed {
            event(
                log,
                t,
                phase.name(),
                "failure",
                serde_json::json!({"reason": outcome.reason}),
            )?;
            break;
        }

        hand.command(&Command {
            tip_forces: Some(tf.forces),
            tip_targets: Some(targets),
            gravity_compensation: true,
            arm_height: Some(arm),
            ..Default::default()
        })?;
        if !hand.advance()? {
            break;
        }
        tick += 1;
    }
    outcome.ticks = tick;
    outcome.end_time = hand.observe().t;
    outcome.solve_time_mean_s = if tick > 0 {
        solve_sum / tick as f64
    } else {
        0.0
    };
    let mut m = BTreeMap::new();
    m.insert(
        "outcome".to_string(),
        if outcome.failed { "failure" } else { "success" }.to_string(),
    );
    if let Some(r) = &outcome.reason {
        m.insert("failure_reason".to_string(), r.clone());
    }
    for (k, v) in &outcome.statuses {
        m.insert(format!("ticks.{k}"), v.to_string());
    }
    log.metadata(OUTCOME_METADATA, m)?;
    Ok(outcome)
}

/// Default initial spring force per finger of the baseline, in object weights: 3 W lifts every object of
/// `data/objects` in the nominal case (1 W, the `hx::grasp` default, does not lift obj1 at all), so the
/// baseline is a working grasp, as the paper's hand-tuned springs were.
pub const DEFAULT_VSF_SQUEEZE_PER_WEIGHT: f64 = 3.0;

/// Which grasp forces a simulated run uses.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// The method: GFO informed by this contact model file.
    Exploration(std::path::PathBuf),
    /// The baseline: virtual springs.
    Baseline,
}

impl Method {
    /// `exploration` or `baseline` (the run log's `method`).
    pub fn name(&self) -> &'static str {
        match self {
            Method::Exploration(_) => "exploration",
            Method::Baseline => "baseline",
        }
    }
}

/// Everything a simulated run needs (`hx manipulate`).
#[derive(Debug, Clone)]
pub struct SimulatedRun {
    /// The DMP model file.
    pub dmp: std::path::PathBuf,
    /// Task name for the log (default: the DMP file name without `.dmp.json`).
    pub task: Option<String>,
    /// Object name or file.
    pub object: String,
    /// Method.
    pub method: Method,
    /// Seed.
    pub seed: u64,
    /// Simulator fidelity.
    pub fidelity: crate::sim::Fidelity,
    /// GFO force bounds.
    pub bounds: crate::grasp::GfoBounds,
    /// Baseline: initial spring force per finger as a multiple of the object weight (the paper's hand-tuned
    /// stiffness "depending on the object weight").
    pub vsf_squeeze_per_weight: f64,
    /// Run settings (`mass` and `gravity_palm` are filled in from the simulator).
    pub params: ManipulateParams,
    /// The run log to write.
    pub output: std::path::PathBuf,
    /// The command line, for the log's metadata.
    pub command: String,
}

/// Task name from a DMP file name: `task2.dmp.json` -> `task2`.
pub fn task_name(dmp: &std::path::Path) -> String {
    let name = dmp
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    name.trim_end_matches(".json")
        .trim_end_matches(".dmp")
        .to_string()
}

/// Runs a manipulation on the simulated hand: pre-grasp, the given method's forces, lift, task; writes the
/// run log (even for a failed run) and returns its outcome.
pub fn run_simulated(run: &SimulatedRun) -> Result<Outcome> {
    use crate::sim::{ObjectSpec, SimHand};
    let (_, dmp, _) = crate::dmp::ModelFile::read(&run.dmp)?;
    let object = crate::sim::variation::vary(&ObjectSpec::load(&run.object)?, run.seed);
    let contact = match &run.method {
        Method::Exploration(p) => Some((p.clone(), crate::explore::ContactModel::load(p)?)),
        Method::Baseline => None,
    };
    let task = run.task.clone().unwrap_or_else(|| task_name(&run.dmp));
    let mut info = crate::log::RunInfo::new(run.command.clone());
    info.seed = Some(run.seed);
    info.inputs
        .insert("dmp".into(), run.dmp.display().to_string());
    info.inputs.insert("object".into(), object.source.clone());
    if let Some((p, _)) = &contact {
        info.inputs
            .insert("contact".into(), p.display().to_string());
    }
    for (k, v) in [
        ("object", object.name.clone()),
        ("task", task),
        ("method", run.method.name().to_string()),
        ("fidelity", run.fidelity.as_str().to_string()),
        ("true_mu", object.mu.to_string()),
    ] {
        info.extra.insert(k.to_string(), v);
    }
    let mass = object.mass;
    let mut hand = SimHand::new(object, run.fidelity, run.seed)?;
    hand.pregrasp()?;
    let fingers = hand.layout().fingers.clone();
    let mut forces = match &contact {
        Some((p, model)) => {
            GraspForces::from_model(model, &p.display().to_string(), &fingers, run.bounds)?
        }
        None => {
            let obs = hand.observe();
            let frame = virtual_frame(&obs.tips, Centre::MidRange)?;
            let pts: Vec<Vector3<f64>> = obs.tips.iter().map(|p| p.coords).collect();
            GraspForces::Vsf(crate::grasp::VirtualSprings::with_squeeze(
                &pts,
                &frame.translation.vector,
                run.vsf_squeeze_per_weight * mass * 9.81,
            )?)
        }
    };
    let mut params = run.params.clone();
    params.mass = mass;
    params.gravity_palm = hand.palm_pose().rotation.inverse() * Vector3::new(0.0, 0.0, -9.81);
    let mut log = LogWriter::create(&run.output, &info)?;
    // The joint ranges bind where the simulator has joints: the articulated hand. The fingertips fidelity's
    // tips are free bodies (its joint values are IK reconstructions), so it moves them where no joint could.
    let model = hand.model().clone();
    let workspace = match run.fidelity {
        crate::sim::Fidelity::Articulated => Some(&model),
        crate::sim::Fidelity::Fingertips => None,
    };
    let outcome = manipulate(
        &mut hand,
        &mut forces,
        &dmp,
        &params,
        &mut log,
        &|h: &SimHand| Some(h.true_object_pose()),
        workspace,
    )?;
    log.finish()?;
    Ok(outcome)
}
