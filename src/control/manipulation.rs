//! A manipulation run over any [`Hand`]: hold, lift with the arm, execute the learned task with the hybrid
//! controller, log everything. A run where the object is lost is logged and reported as a failure
//! ([`Outcome::failed`]), never a crash.

use super::{limit_to_workspace, tip_targets, weight_wrench, GraspForces, TickForces};
use crate::dmp::pose::{apply_offset, offset_between};
use crate::dmp::PoseDmp;
use crate::error::Result;
use crate::frame::{virtual_frame, Centre};
use crate::hand::{Command, Hand, JointLimits, Observation};
use crate::log::msg::{Event, EventKind, Fingertips, JointState, Stage, TipCommand};
use crate::log::scene::{self, SceneTick};
use crate::log::{frames, LogWriter, PoseTopic, Resolution, RunChannels, Topics};
use nalgebra::{Isometry3, Point3, Vector3, Vector6};
use serde_json::Value;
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
    /// Gravity in the palm frame (m/s^2) for a hand that does not know it ([`crate::hand::HandSensors::gravity_palm`]).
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
    /// How the method's position targets come from the trajectory's (the baseline always follows the
    /// trajectory's).
    pub targets: super::TargetMode,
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
            log_rate: crate::log::POSE_RATE,
            log_solve_time: false,
            targets: super::TargetMode::default(),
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
    /// `failed-fallback`, `over-budget-last-good`, `over-budget-centre-bound`, `vsf`).
    pub statuses: BTreeMap<String, usize>,
    /// Mean and largest solver time (s).
    pub solve_time_mean_s: f64,
    /// Largest solver time (s).
    pub solve_time_max_s: f64,
    /// Median solver time of a tick (s; the lower median).
    pub solve_time_p50_s: f64,
    /// 99th percentile of the solver time of a tick (s; nearest rank).
    pub solve_time_p99_s: f64,
    /// Ticks per solver-time bin: `solve_time_histogram[i]` counts the ticks with a time in
    /// (`SOLVE_TIME_BINS_S[i - 1]`, `SOLVE_TIME_BINS_S[i]`], the last one those above the last edge.
    pub solve_time_histogram: Vec<usize>,
}

/// Upper edges of the solver-time bins of [`Outcome::solve_time_histogram`] (s): a 1 kHz loop's tick is 1 ms.
pub const SOLVE_TIME_BINS_S: [f64; 7] = [25e-6, 50e-6, 100e-6, 200e-6, 500e-6, 1e-3, 2e-3];

struct Channels {
    run: RunChannels,
    /// Joint names of the joint states.
    joint_names: Vec<String>,
    /// Every how many ticks the joint states and poses are logged.
    log_every: usize,
    /// Every how many ticks `/tf` is logged (its display rate).
    tf_every: usize,
    /// Log the solver's wall-clock time (not deterministic).
    log_solve_time: bool,
    /// The last marker pose logged (a new one is logged when it changes).
    last_marker: Option<Isometry3<f64>>,
}

/// What one control tick logs.
struct TickRecord<'a> {
    t: f64,
    tick: usize,
    obs: &'a Observation,
    forces: &'a TickForces,
    frame: &'a Isometry3<f64>,
    desired_object: Option<&'a Isometry3<f64>>,
    /// The true object pose on the ticks that log poses, where the hand knows it.
    truth: Option<Isometry3<f64>>,
    /// The joint torques of the last period, where the hand has them.
    effort: Option<nalgebra::DVector<f64>>,
    /// The palm's pose in the world, where the hand knows it.
    palm: Option<Isometry3<f64>>,
    /// The hand's kinematic model, if known (`/tf` of its links).
    model: Option<&'a crate::hand::HandModel>,
    /// The true and the estimated friction cones (on `/tf` ticks; empty where unknown).
    cones: [scene::Cones; 2],
}

impl Channels {
    fn new(
        w: &mut LogWriter,
        layout: &crate::hand::HandLayout,
        log_every: usize,
        log_solve_time: bool,
    ) -> Result<Self> {
        Ok(Channels {
            run: RunChannels::new(w, &layout.fingers, Topics::default(), Resolution::Sensor)?,
            joint_names: layout.joints.clone(),
            log_every,
            tf_every: frames::tf_every(layout.dt) as usize,
            log_solve_time,
            last_marker: None,
        })
    }

    /// Logs one tick: fingertips and command every tick, the marker when it changes, joint states and poses
    /// every `log_every` ticks, `/tf` every `tf_every` ticks.
    /// Logs an event of the run.
    fn event(
        &mut self,
        log: &mut LogWriter,
        t: f64,
        stage: Stage,
        kind: EventKind,
        data: Value,
    ) -> Result<()> {
        self.run.event(log, &Event::new(t, stage, kind, data))
    }

    fn tick(&mut self, log: &mut LogWriter, r: &TickRecord) -> Result<()> {
        let (t, obs) = (r.t, r.obs);
        self.run.tips(
            log,
            &Fingertips {
                t,
                position: obs.tips.iter().map(|p| arr(&p.coords)).collect(),
                force: obs.forces.iter().map(arr).collect(),
                touch: obs.touch.clone(),
            },
        )?;
        self.run.command(
            log,
            &TipCommand {
                t,
                force: r.forces.forces.iter().map(arr).collect(),
                status: r.forces.status.to_string(),
                solve_time_s: if self.log_solve_time {
                    r.forces.solve_time_s
                } else {
                    0.0
                },
            },
        )?;
        if let Some(m) = obs.marker {
            if self.last_marker != Some(m) {
                self.run.pose_at(log, PoseTopic::Marker, t, &m)?;
                self.last_marker = Some(m);
            }
        }
        if r.tick.is_multiple_of(self.log_every) {
            self.run.joints(
                log,
                &JointState {
                    t,
                    name: self.joint_names.clone(),
                    position: obs.q.iter().copied().collect(),
                    velocity: obs.qd.iter().copied().collect(),
                    effort: r
                        .effort
                        .as_ref()
                        .map(|e| e.iter().copied().collect())
                        .unwrap_or_default(),
                },
            )?;
            self.run.pose_at(log, PoseTopic::Virtual, t, r.frame)?;
            if let Some(x) = &r.truth {
                self.run.pose_at(log, PoseTopic::True, t, x)?;
            }
            if let Some(d) = r.desired_object {
                self.run.pose_at(log, PoseTopic::Desired, t, d)?;
            }
        }
        if r.tick.is_multiple_of(self.tf_every) {
            let mut objects: Vec<(&str, Isometry3<f64>)> = vec![(frames::VIRTUAL_FRAME, *r.frame)];
            if let Some(m) = self.last_marker {
                objects.push((frames::OBJECT_MARKER, m));
            }
            if let Some(x) = r.truth {
                objects.push((frames::OBJECT, x));
            }
            if let Some(d) = r.desired_object {
                objects.push((frames::OBJECT_DESIRED, *d));
            }
            self.run.display_tick(
                log,
                Some(&crate::log::HandFrames {
                    palm: r.palm,
                    model: r.model,
                    q: &obs.q,
                    objects: &objects,
                }),
                &SceneTick {
                    t,
                    contacts: obs.tips.clone(),
                    touch: obs.touch.clone(),
                    measured: obs.forces.clone(),
                    commanded: r.forces.forces.clone(),
                    true_cones: r.cones[0].clone(),
                    estimated_cones: r.cones[1].clone(),
                },
            )?;
        }
        Ok(())
    }
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Virtual frame, fingertips and marker pose at the start of the task.
struct TaskStart(Isometry3<f64>, Vec<Point3<f64>>, Isometry3<f64>);

impl TaskStart {
    /// The fingertip targets and the desired object pose when the demonstrated motion has gone from
    /// `demo_start` to `demo_now`, re-based on the task's start.
    fn desired(
        &self,
        demo_start: &Isometry3<f64>,
        demo_now: &Isometry3<f64>,
    ) -> (Vec<Point3<f64>>, Option<Isometry3<f64>>) {
        let TaskStart(xs, tips_s, ms) = self;
        let xd = apply_offset(xs, &offset_between(demo_start, demo_now));
        let desired_object = xd * xs.inverse() * ms;
        (tip_targets(xs, tips_s, &xd), Some(desired_object))
    }
}

#[derive(Clone, Copy)]
enum Phase {
    Hold,
    Lift { t0: f64 },
    Settle,
    Task,
}

impl Phase {
    /// The phase at time `t`, `elapsed` into this one; `None` when the task is over.
    fn next(self, elapsed: f64, t: f64, params: &ManipulateParams) -> Option<Phase> {
        match self {
            Phase::Hold if elapsed >= params.hold_s => Some(Phase::Lift { t0: t }),
            Phase::Lift { .. } if elapsed >= params.lift_s => Some(Phase::Settle),
            Phase::Settle if elapsed >= params.settle_s => Some(Phase::Task),
            Phase::Task if elapsed >= params.duration => None,
            _ => Some(self),
        }
    }

    /// The external wrench the grasp forces carry at `t` (the object's weight `weight`, entering over the
    /// lift) and the arm's height (m).
    fn load(self, t: f64, weight: &Vector6<f64>, params: &ManipulateParams) -> (Vector6<f64>, f64) {
        match self {
            Phase::Hold => (Vector6::zeros(), 0.0),
            Phase::Lift { t0 } => {
                let s = ((t - t0) / params.lift_s).clamp(0.0, 1.0);
                (weight * s, params.lift_height * s)
            }
            Phase::Settle | Phase::Task => (*weight, params.lift_height),
        }
    }
}

impl Phase {
    /// The log's stage of the phase.
    fn stage(&self) -> Stage {
        match self {
            Phase::Hold => Stage::Hold,
            Phase::Lift { .. } => Stage::Lift,
            Phase::Settle => Stage::Settle,
            Phase::Task => Stage::Task,
        }
    }

    fn name(&self) -> &'static str {
        self.stage().name()
    }
}

/// Runs a manipulation on a pre-grasped `hand`: hold, lift, task (the `dmp` reproduced from the virtual
/// frame at the start of the task), logging to `log`. What the hand knows of itself decides the rest: on a
/// hand whose joint ranges bind ([`JointLimits::Physical`]) the method's fingertip targets are kept inside
/// them ([`super::limit_to_workspace`]); gravity comes from [`crate::hand::HandSensors::gravity_palm`] where the hand
/// knows it (else `params.gravity_palm`); the true object pose is logged where the hand knows it.
/// Errors only for invalid input or a log that cannot be written; a lost
/// object is an [`Outcome`] with `failed = true`, also written to the log's `hx.outcome` record.
pub fn manipulate<H: Hand + ?Sized>(
    hand: &mut H,
    forces: &mut GraspForces,
    dmp: &PoseDmp,
    params: &ManipulateParams,
    log: &mut LogWriter,
) -> Result<Outcome> {
    let layout = hand.layout().clone();
    let dt = layout.dt;
    let log_every = ((1.0 / params.log_rate) / dt).round().max(1.0) as usize;
    let mut ch = Channels::new(log, &layout, log_every, params.log_solve_time)?;
    let obs0 = hand.observe();
    let tips0 = obs0.tips.clone();
    let mut frame = virtual_frame(&tips0, Centre::MidRange)?;
    let marker0 = obs0.marker;
    let gravity = hand.gravity_palm().unwrap_or(params.gravity_palm);
    let weight = weight_wrench(params.mass, &gravity);
    let workspace = hand
        .kinematics()
        .filter(|k| k.limits == JointLimits::Physical)
        .map(|k| k.model.clone());

    // The desired virtual frame trajectory, demonstrated motion re-based on the task's start (set later).
    let goal = match &params.goal_offset {
        Some(off) => apply_offset(&dmp.goal, off),
        None => dmp.goal,
    };
    let rollout = dmp.rollout(&dmp.start, &goal, params.duration, 1.0 / dt);
    let mut outcome = Outcome::started(obs0.t);
    let mut solve_times = SolveTimes::default();
    let mut phase = Phase::Hold;
    let mut phase_start = obs0.t;
    let mut task_start: Option<TaskStart> = None;
    let mut lost_since: Option<f64> = None;
    let mut tick = 0usize;
    ch.event(log, obs0.t, Stage::Hold, EventKind::Start, Value::Null)?;

    loop {
        let obs: Observation = hand.observe();
        let t = obs.t;
        // Phase transitions.
        let Some(next) = phase.next(t - phase_start, t, params) else {
            ch.event(log, t, Stage::Task, EventKind::End, Value::Null)?;
            break;
        };
        if next.name() != phase.name() {
            ch.event(log, t, phase.stage(), EventKind::End, Value::Null)?;
            ch.event(log, t, next.stage(), EventKind::Start, Value::Null)?;
            phase_start = t;
            if let Phase::Task = next {
                // The task starts from the marker pose the hand holds now, and the virtual frame and
                // fingertips: the measured ones for the GFO (its targets follow the contacts rigidly), the
                // held position targets for the virtual springs, whose targets are the springs' set points
                // (re-based on the measured tips, the sag that carries the object's weight since the lift
                // would be dropped at once).
                let m = obs.marker.or(marker0).unwrap_or(frame);
                task_start = Some(match &*forces {
                    GraspForces::Vsf(_) => {
                        let held = virtual_frame(&tips0, Centre::MidRange).unwrap_or(frame);
                        TaskStart(held, tips0.clone(), m)
                    }
                    GraspForces::Gfo { .. } => TaskStart(frame, obs.tips.clone(), m),
                });
            }
        }
        phase = next;

        if let Ok(f) = virtual_frame(&obs.tips, Centre::MidRange) {
            frame = f;
        }
        // The desired virtual frame and fingertip targets of this tick.
        let (targets, desired_object) = match (&phase, &task_start) {
            (Phase::Task, Some(start)) => {
                let k = (((t - phase_start) / dt).round() as usize).min(rollout.poses.len() - 1);
                start.desired(&dmp.start, &rollout.poses[k])
            }
            _ => (tips0.clone(), None),
        };
        let mut targets = forces.position_targets(params.targets, &obs.tips, &targets);
        if let (Some(model), GraspForces::Gfo { .. }, super::TargetMode::RigidMotion) =
            (&workspace, &*forces, params.targets)
        {
            targets = limit_to_workspace(model, &obs.q, &obs.tips, &targets);
        }
        let (w_ext, arm) = phase.load(t, &weight, params);
        let tf = forces.forces(&obs.tips, &frame, &w_ext)?;
        solve_times.record(&mut outcome, &tf);

        let truth = if tick.is_multiple_of(log_every) {
            hand.true_object_pose()
        } else {
            None
        };
        ch.tick(
            log,
            &TickRecord {
                t,
                tick,
                obs: &obs,
                forces: &tf,
                frame: &frame,
                desired_object: desired_object.as_ref(),
                truth,
                effort: if tick.is_multiple_of(log_every) {
                    hand.joint_efforts()
                } else {
                    None
                },
                palm: hand.palm_pose_world(),
                model: hand.kinematics().map(|k| k.model),
                cones: if tick.is_multiple_of(ch.tf_every) {
                    [scene::true_cones(&*hand), forces.estimated_cones(&frame)]
                } else {
                    [Vec::new(), Vec::new()]
                },
            },
        )?;

        // Is the object lost?
        if let Some(reason) = loss_reason(
            &obs,
            params,
            &mut lost_since,
            desired_object.or(marker0),
            &phase,
        ) {
            outcome.failed = true;
            outcome.reason = Some(reason);
        }
        if outcome.failed {
            let reason = serde_json::json!({"reason": outcome.reason});
            ch.event(log, t, phase.stage(), EventKind::Failure, reason)?;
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
    solve_times.summarise(&mut outcome, tick);
    log.metadata(OUTCOME_METADATA, outcome.metadata())?;
    Ok(outcome)
}

/// The GFO solve times of a run's ticks, summarised into its [`Outcome`].
#[derive(Default)]
struct SolveTimes {
    sum: f64,
    all: Vec<f64>,
}

impl SolveTimes {
    /// Books a tick's solve: its status count, time and the maximum.
    fn record(&mut self, outcome: &mut Outcome, tf: &TickForces) {
        *outcome.statuses.entry(tf.status.to_string()).or_insert(0) += 1;
        self.sum += tf.solve_time_s;
        self.all.push(tf.solve_time_s);
        outcome.solve_time_max_s = outcome.solve_time_max_s.max(tf.solve_time_s);
    }

    /// The mean over the run's `ticks` completed ticks, the p50 and p99 and the histogram.
    fn summarise(mut self, outcome: &mut Outcome, ticks: usize) {
        outcome.solve_time_mean_s = if ticks > 0 {
            self.sum / ticks as f64
        } else {
            0.0
        };
        outcome.solve_time_p50_s = percentile(&mut self.all, 0.5);
        outcome.solve_time_p99_s = percentile(&mut self.all, 0.99);
        outcome.solve_time_histogram = histogram(&self.all, &SOLVE_TIME_BINS_S);
    }
}

/// The `p` quantile (0 < p <= 1) of `v` by nearest rank (the smallest value with at least `p` of them at or
/// below it); 0 for no values. Sorts `v`.
fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let rank = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

/// Counts of `v` per bin of upper edges `edges` (ascending): bin `i` holds the values in
/// (`edges[i - 1]`, `edges[i]`], one more bin the values above the last edge.
fn histogram(v: &[f64], edges: &[f64]) -> Vec<usize> {
    let mut h = vec![0; edges.len() + 1];
    for x in v {
        h[edges.partition_point(|e| e < x)] += 1;
    }
    h
}

impl Outcome {
    /// A run that has not failed yet, at `t`.
    fn started(t: f64) -> Outcome {
        Outcome {
            failed: false,
            reason: None,
            ticks: 0,
            end_time: t,
            statuses: BTreeMap::new(),
            solve_time_mean_s: 0.0,
            solve_time_max_s: 0.0,
            solve_time_p50_s: 0.0,
            solve_time_p99_s: 0.0,
            solve_time_histogram: vec![0; SOLVE_TIME_BINS_S.len() + 1],
        }
    }

    /// The run log's `hx.outcome` record: `outcome`, `failure_reason`, `ticks.<status>`.
    fn metadata(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert(
            "outcome".to_string(),
            if self.failed { "failure" } else { "success" }.to_string(),
        );
        if let Some(r) = &self.reason {
            m.insert("failure_reason".to_string(), r.clone());
        }
        for (k, v) in &self.statuses {
            m.insert(format!("ticks.{k}"), v.to_string());
        }
        m
    }
}

/// Why the object counts as lost at this tick, if it does: fewer than `min_fingers_in_touch` fingers in
/// touch for longer than `lost_touch_s` (`lost_since` tracks since when), or the tracked object further than
/// `max_object_error` from `expected`, where the hand should hold it (carried by the palm until the task,
/// then the desired pose).
fn loss_reason(
    obs: &Observation,
    params: &ManipulateParams,
    lost_since: &mut Option<f64>,
    expected: Option<Isometry3<f64>>,
    phase: &Phase,
) -> Option<String> {
    let t = obs.t;
    let in_touch = obs.touch.iter().filter(|&&b| b).count();
    if in_touch < params.min_fingers_in_touch {
        let since = *lost_since.get_or_insert(t);
        if t - since > params.lost_touch_s {
            return Some(format!(
                "fewer than {} fingers in touch for more than {} s (at t = {:.3} s, {} phase)",
                params.min_fingers_in_touch,
                params.lost_touch_s,
                t,
                phase.name()
            ));
        }
    } else {
        *lost_since = None;
    }
    let (m, e) = (obs.marker?, expected?);
    let d = (m.translation.vector - e.translation.vector).norm();
    (d > params.max_object_error).then(|| {
        format!(
            "object lost: tracked {:.1} cm from where the hand should hold it (limit {:.1} cm) at t = {:.3} s, {} phase",
            d * 100.0,
            params.max_object_error * 100.0,
            t,
            phase.name()
        )
    })
}

/// Default initial spring force per finger of the baseline, in object weights: 3 W lifts every object of
/// `data/objects` in the nominal case (1 W, the `hx::grasp` default, does not lift obj1 at all), so the
/// baseline is a working grasp, as the paper's hand-tuned springs were.
pub const DEFAULT_VSF_SQUEEZE_PER_WEIGHT: f64 = 3.0;

/// Default force bounds of the method's GFO (eq. 7d): each normal force at least 3 N, each force at most 10 N.
///
/// The lower bound is about the baseline's initial squeeze (3 weights of the 0.1 kg the controller assumes,
/// [`DEFAULT_VSF_SQUEEZE_PER_WEIGHT`]), so both methods grip about as hard, and it is three times the force of a
/// 1 mm tracking error of the tip impedance (1000 N/m, `sim.tip_stiffness`). The thumb opposes the three
/// fingers, so a balanced grasp puts about the sum of their normal forces on it: with these bounds the thumb sits
/// at its upper bound on obj3 and the grasp turns infeasible once the task turns the object (docs/control.md).
/// The upper bound is an assumption for the hand's safety (the paper's `b_up`, value not given). Both are
/// `data/setup.json` entries (`method.gfo_f_min`, `method.gfo_f_max`).
pub const DEFAULT_GFO_BOUNDS: crate::grasp::GfoBounds = crate::grasp::GfoBounds {
    f_min: 3.0,
    f_max: 10.0,
};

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

#[cfg(test)]
mod tests {
    use super::{histogram, percentile};

    #[test]
    fn percentile_is_the_nearest_rank() {
        let mut v: Vec<f64> = (1..=200).rev().map(f64::from).collect();
        assert_eq!(percentile(&mut v, 0.5), 100.0);
        assert_eq!(percentile(&mut v, 0.99), 198.0);
        assert_eq!(percentile(&mut v, 1.0), 200.0);
        assert_eq!(percentile(&mut [3.0], 0.99), 3.0);
        assert_eq!(percentile(&mut [], 0.5), 0.0);
    }

    #[test]
    fn histogram_bins_are_closed_above() {
        let edges = [1.0, 2.0];
        assert_eq!(
            histogram(&[0.5, 1.0, 1.5, 2.0, 2.5, 9.0], &edges),
            vec![2, 2, 2]
        );
        assert_eq!(histogram(&[], &edges), vec![0, 0, 0]);
    }
}
