//! The exploration procedure (Alg. 1-2) driving any [`Hand`].

use super::math;
use super::model::{ContactModel, GroundTruth};
use super::trace::*;
use crate::error::{Error, Result};
use crate::hand::{Command, Hand, Observation};
use nalgebra::{Point3, Vector3};
use serde_json::json;

/// How stage 2 visits the fingers that slipped in stage 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchMode {
    /// One finger at a time, as the paper (every trial searches one finger; the others press along their
    /// normals).
    Sequential,
    /// Every slipping finger in the same trials.
    ///
    /// This gives the same decisions as [`SearchMode::Sequential`] because (1) Coulomb's cone is
    /// scale-invariant: whether finger i slips depends only on the angle between its force and its normal,
    /// not on the magnitudes that balancing (eq. 6) gives it, nor on the other fingers' forces; (2) slips
    /// are judged per finger relative to the thumb (eq. 5), so a rigid translation of the object caused by
    /// another finger's trial is not taken for a slip; (3) balancing keeps the net wrench minimal, so the
    /// object stays still, and a finger that slips is at once switched to its normal (inside the cone) and
    /// the forces rebalanced, so one finger's slip does not drag the object under the others. What can
    /// still differ: object rotation (not cancelled by the thumb reference) and a thumb slip; both are
    /// bounded by the safety checks and show up as the object displacement in the model.
    Parallel,
}

impl SearchMode {
    /// `"sequential"` or `"parallel"`.
    pub fn name(self) -> &'static str {
        match self {
            SearchMode::Sequential => "sequential",
            SearchMode::Parallel => "parallel",
        }
    }

    /// Parses `sequential` / `parallel`.
    pub fn parse(s: &str) -> Result<SearchMode> {
        match s {
            "sequential" => Ok(SearchMode::Sequential),
            "parallel" => Ok(SearchMode::Parallel),
            _ => Err(Error::invalid_found(
                "exploration parameters",
                "mode",
                "`sequential` or `parallel`",
                s,
            )),
        }
    }
}

/// The paper's slip threshold a_slip (m).
pub const DEFAULT_SLIP_THRESHOLD: f64 = 1.3e-3;

/// Exploration parameters (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct ExploreParams {
    /// Slip threshold a_slip of eq. 5 (m); the paper's 1.3 mm.
    pub slip_threshold: f64,
    /// Longest hold of the stage-1 centre-bound grasp (s); the paper's 3 s.
    pub stage1_hold_s: f64,
    /// Longest hold of one stage-2 trial (s).
    pub trial_hold_s: f64,
    /// Time after a force change before the slip reference is taken (s).
    pub settle_s: f64,
    /// Binary-search steps per finger (eq. 4); the paper's 5.
    pub search_steps: usize,
    /// Lower bound of the force magnitudes of eq. 6 (N, > 0).
    pub force_min: f64,
    /// Upper bound of the force magnitudes of eq. 6 (N).
    pub force_max: f64,
    /// Lower bound of eq. 6 for a finger pressing along its estimated normal (N, > 0; capped at
    /// `force_min`; default 0.6 N, the paper's and [`ExploreParams::previous`]'s = `force_min`): such a finger only has to stay in touch, and a
    /// small force limits the couple its off-centre normal force puts on the object (see
    /// [`math::balance_bounded`]).
    pub force_min_normal: f64,
    /// Weigh the torque of eq. 6 as a force at the contacts' RMS lever arm (extension, default; false: in
    /// N m against N, the paper's unweighted wrench). Unweighted, a torque residual of 0.03 N m costs as much
    /// as 0.03 N of net force, so when no exact balance exists the optimum leaves a couple that turns the
    /// object (on obj1 about the vertical after the index's slip).
    pub torque_lever: bool,
    /// A regrasp ends when every contact is this close to its initial point (m).
    pub regrasp_tolerance: f64,
    /// Longest regrasp (s).
    pub regrasp_timeout_s: f64,
    /// Speed of the regrasp set points toward the initial contacts (m/s).
    pub regrasp_speed: f64,
    /// Regrasp position targets are the contact points moved this far back along the pressing normal (m):
    /// 0 for a hand that follows the `Hand` trait's convention (targets are contact points, as
    /// `Observation::tips`; `hx::sim::SimHand` does), the tip radius for one that tracks tip centres.
    pub regrasp_target_offset: f64,
    /// The exploration stops if the object moves more than this from its start pose (m).
    pub max_object_displacement: f64,
    /// The exploration stops if a finger has lost touch for longer than this (s).
    pub touch_grace_s: f64,
    /// Stage-2 search mode.
    pub mode: SearchMode,
    /// Stage 1 in rounds (extension): a round ends at the first slip, the slipped fingers are switched to
    /// their normals and regrasped, and a new round judges the others (false: one trial, the paper).
    pub stage1_rounds: bool,
    /// Judge slips relative to the rigid motion of the trial's anchors (extension: the fingers not judged
    /// in the trial, which press inside their cones) instead of the thumb alone (false: the paper).
    pub rigid_reference: bool,
    /// Probe the fingers that did not slip in stage 1, the thumb included (extension): a force tilted from
    /// the centre-bound direction until the finger slips gives its normal by eq. 2 (false: the paper).
    pub probe: bool,
    /// Confirm each slip against the rigid motion of the fingers still holding in the trial (extension
    /// against false slips from object rotation, see [`reading_slips`]; false: the paper).
    pub holding_reference: bool,
    /// Refine each slip vector over the whole slide before eq. 2 (extension, see [`refined_slip`];
    /// false: the displacement at the detecting reading, the paper).
    pub refine_slip: bool,
    /// Regrasp after a probe or stage-2 trial to the contacts before the trial, moved with the trial's
    /// anchors (true), instead of to the initial contacts relative to the thumb (false, the paper).
    pub regrasp_local: bool,
    /// Probe the thumb too (judged relative to the other fingers).
    pub probe_thumb: bool,
    /// Search the stage-1 slippers before the probes and tilt the probes by at most the measured cone
    /// half-angle plus this margin (rad; extension, default 4 deg). `None`: probes first, tilted by the stage-1 slip
    /// angle (`probe_tilt_factor`), which on obj1 is 1.7 times the cone and pushes the object.
    pub probe_cone_margin: Option<f64>,
    /// Stage 1 ends this long after its first slip at the latest (s; extension, default 0.75 s; `None`: the whole
    /// `stage1_hold_s`, the paper): the slipped finger presses along its normal, the others have been
    /// judged under the new balance for as long as a stage-2 trial; holding longer lets the object creep.
    pub stage1_after_slip_s: Option<f64>,
    /// A slip must go along the side of the finger's force (extension, default; see
    /// [`super::trace::coulomb_consistent`]; false: any displacement beyond a_slip, the paper).
    pub coulomb_check: bool,
    /// Largest probe tilt from the centre-bound direction (rad); the tilt is
    /// `min(probe_tilt_factor * smallest stage-1 slip angle, probe_tilt_max)`.
    pub probe_tilt_max: f64,
    /// Probe tilt in units of the smallest stage-1 slip angle (> 0). That angle exceeds the cone's
    /// half-angle, so with a factor >= 1 one of two opposite azimuths slips for sure (the force is then at
    /// least the tilt from the normal); a factor >= 2 slips at any azimuth but pushes the object harder.
    pub probe_tilt_factor: f64,
    /// End a force trial when an anchor has moved more than this from its reference reading (m; extension,
    /// default 1.5 mm; `None`: no such end, the paper). The anchors press inside their cones and move with the object, so
    /// their absolute motion is the object's: a trial whose forces push the object (no exact balance of
    /// eq. 6 exists with the searched fingers' directions) is ended before the object is pushed off; the
    /// searched fingers that did not slip by then count as not slipped. The end is an event, so
    /// re-estimation follows.
    pub trial_motion_limit: Option<f64>,
    /// Regrasps to the initial contacts go to their absolute initial positions (extension), instead of
    /// relative to the thumb (false, the paper): the contacts that held on the object carry it back to its
    /// start pose, so the drift of a trial does not accumulate over the trials.
    pub regrasp_absolute: bool,
    /// Repeat a stage-2 trial ended by the motion guard, once, for its searched fingers that had not
    /// slipped (extension, default off: on the simulator it changes nothing but the time): their outcome in the guarded trial is void (they
    /// were judged for a shorter time, with the object moving), the repeat decides (event fields
    /// `repeat_guarded` on the trial and `repeat` on the repeat; absent: false).
    pub repeat_guarded: bool,
    /// A finger's cone angle from the sensed force at its stage-2 slips (extension, default; see
    /// [`sensed_slip_angle`](super::trace::sensed_slip_angle)) instead of the smallest commanded angle that
    /// slipped (the paper's Alg. 2). Only the model changes, not the trials.
    pub sensed_friction: bool,
    /// Probe azimuths tried (one trial each, in the order 0, 180, 90, 270, 45, 225, 135, 315 deg about the
    /// centre-bound direction) until the finger slips; 1..=8.
    pub probe_azimuths: usize,
}

impl Default for ExploreParams {
    fn default() -> Self {
        ExploreParams {
            slip_threshold: DEFAULT_SLIP_THRESHOLD,
            stage1_hold_s: 3.0,
            trial_hold_s: 0.75,
            settle_s: 0.0,
            search_steps: 5,
            force_min: 1.0,
            force_max: 4.0,
            force_min_normal: 0.6,
            torque_lever: true,
            regrasp_tolerance: 0.5e-3,
            regrasp_timeout_s: 0.4,
            regrasp_target_offset: 0.0,
            regrasp_speed: 0.02,
            max_object_displacement: 10e-3,
            touch_grace_s: 0.05,
            mode: SearchMode::Parallel,
            stage1_rounds: false,
            rigid_reference: true,
            probe: true,
            probe_thumb: false,
            coulomb_check: true,
            probe_cone_margin: Some(4f64.to_radians()),
            stage1_after_slip_s: Some(0.75),
            holding_reference: false,
            regrasp_local: false,
            refine_slip: true,
            probe_tilt_max: 60f64.to_radians(),
            probe_tilt_factor: 1.0,
            probe_azimuths: 4,
            trial_motion_limit: Some(1.5e-3),
            regrasp_absolute: false,
            repeat_guarded: false,
            sensed_friction: true,
        }
    }
}

impl ExploreParams {
    /// The paper's procedure (Alg. 1-2) without hx's extensions: one stage-1 trial, slips relative to the
    /// thumb, no probes (the fingers that do not slip in stage 1 keep their centre-bound direction).
    pub fn paper() -> ExploreParams {
        ExploreParams {
            stage1_rounds: false,
            rigid_reference: false,
            probe: false,
            holding_reference: false,
            regrasp_local: false,
            refine_slip: false,
            ..ExploreParams::previous()
        }
    }

    /// The defaults before the anti-rotation extensions and the motion guard became the default (hx's
    /// extensions as of the first obj1 sweep): eq. 6 unweighted with one lower bound, no Coulomb check,
    /// probes tilted by the stage-1 slip angle before stage 2, stage 1 held its whole 3 s, no motion guard
    /// (`hx explore --previous-defaults`).
    pub fn previous() -> ExploreParams {
        ExploreParams {
            force_min_normal: 1.0,
            torque_lever: false,
            coulomb_check: false,
            probe_cone_margin: None,
            stage1_after_slip_s: None,
            trial_motion_limit: None,
            sensed_friction: false,
            ..Default::default()
        }
    }

    /// The parameters that decide the model from the observations.
    pub fn judge(&self) -> JudgeParams {
        JudgeParams {
            slip_threshold: self.slip_threshold,
            settle_s: self.settle_s,
            sensed_friction: self.sensed_friction,
        }
    }

    /// Checks every parameter.
    pub fn validate(&self) -> Result<()> {
        let src = "exploration parameters";
        let pos = [
            ("slip_threshold", self.slip_threshold),
            ("stage1_hold_s", self.stage1_hold_s),
            ("trial_hold_s", self.trial_hold_s),
            ("force_min", self.force_min),
            ("force_max", self.force_max),
            ("regrasp_tolerance", self.regrasp_tolerance),
            ("regrasp_timeout_s", self.regrasp_timeout_s),
            ("regrasp_speed", self.regrasp_speed),
            ("max_object_displacement", self.max_object_displacement),
            ("probe_tilt_factor", self.probe_tilt_factor),
            ("force_min_normal", self.force_min_normal),
        ];
        // optional parameters are checked when set
        let positive = pos
            .into_iter()
            .map(|(f, v)| (f, Some(v), "a positive finite number"));
        let optional = [
            (
                "stage1_after_slip_s",
                self.stage1_after_slip_s,
                "a positive finite number",
            ),
            (
                "trial_motion_limit",
                self.trial_motion_limit,
                "a positive finite distance",
            ),
        ];
        for (f, v, expected) in positive.chain(optional) {
            if let Some(v) = v.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(Error::invalid_found(src, f, expected, v));
            }
        }
        let non_negative = [
            ("settle_s", Some(self.settle_s), "a finite number >= 0"),
            (
                "touch_grace_s",
                Some(self.touch_grace_s),
                "a finite number >= 0",
            ),
            (
                "probe_cone_margin",
                self.probe_cone_margin,
                "a finite angle >= 0",
            ),
        ];
        for (f, v, expected) in non_negative {
            if let Some(v) = v.filter(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(Error::invalid_found(src, f, expected, v));
            }
        }
        if self.force_max < self.force_min {
            return Err(Error::invalid_found(
                src,
                "force_max",
                "force_max >= force_min",
                self.force_max,
            ));
        }
        if self.search_steps == 0 || self.search_steps > 30 {
            return Err(Error::invalid_found(
                src,
                "search_steps",
                "1..=30",
                self.search_steps,
            ));
        }
        if !(self.probe_tilt_max.is_finite()
            && self.probe_tilt_max > 0.0
            && self.probe_tilt_max < std::f64::consts::FRAC_PI_2)
        {
            return Err(Error::invalid_found(
                src,
                "probe_tilt_max",
                "an angle in (0, pi/2) rad",
                self.probe_tilt_max,
            ));
        }
        if self.probe_azimuths == 0 || self.probe_azimuths > PROBE_AZIMUTHS.len() {
            return Err(Error::invalid_found(
                src,
                "probe_azimuths",
                "1..=8",
                self.probe_azimuths,
            ));
        }
        if self.settle_s >= self.trial_hold_s {
            return Err(Error::invalid_found(
                src,
                "settle_s",
                "less than trial_hold_s",
                self.settle_s,
            ));
        }
        Ok(())
    }
}

/// The probe azimuths about the centre-bound direction (deg), in the order tried: opposite pairs first.
const PROBE_AZIMUTHS: [f64; 8] = [0.0, 180.0, 90.0, 270.0, 45.0, 225.0, 135.0, 315.0];

/// The probe direction: `f_c` tilted by `tilt` toward the azimuth `azimuth` about it (rad). The azimuth is
/// measured from `e1 = f_c x a`, `a` the palm axis least aligned with `f_c`, toward `e2 = f_c x e1`.
pub fn probe_direction(f_c: &Vector3<f64>, tilt: f64, azimuth: f64) -> Vector3<f64> {
    let f = f_c.normalize();
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    let a = axes
        .iter()
        .min_by(|p, q| f.dot(p).abs().total_cmp(&f.dot(q).abs()))
        .copied()
        .unwrap_or_else(Vector3::x);
    let e1 = f.cross(&a).normalize();
    let e2 = f.cross(&e1);
    (f * tilt.cos() + (e1 * azimuth.cos() + e2 * azimuth.sin()) * tilt.sin()).normalize()
}

/// Parses a distance: a number in metres (`0.0015`) or a number with a unit `m`, `cm` or `mm`
/// (`1.5mm`, `1.5 mm`). `what` names the argument in errors.
pub fn parse_distance(what: &str, s: &str) -> Result<f64> {
    let t = s.trim();
    let (num, scale) = if let Some(x) = t.strip_suffix("mm") {
        (x, 1e-3)
    } else if let Some(x) = t.strip_suffix("cm") {
        (x, 1e-2)
    } else if let Some(x) = t.strip_suffix('m') {
        (x, 1.0)
    } else {
        (t, 1.0)
    };
    match num.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v * scale),
        _ => Err(Error::invalid_found(
            what,
            "value",
            "a positive distance in metres or with a unit (e.g. 0.0015 or 1.5mm)",
            format!("`{s}`"),
        )),
    }
}

/// A progress report: one per stage (and per stage-2 trial).
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// `"stage1"`, `"stage2"` or `"explore"`.
    pub stage: String,
    /// What happened, for a human.
    pub message: String,
}

/// The result of an exploration.
#[derive(Debug, Clone)]
pub struct Exploration {
    /// The contact model (built from `trace` by [`estimate`]).
    pub model: ContactModel,
    /// Everything observed, commanded and decided (what the log holds).
    pub trace: Trace,
}

struct Explorer<'a, H: Hand + ?Sized> {
    hand: &'a mut H,
    p: &'a ExploreParams,
    trace: &'a mut Trace,
    progress: &'a mut dyn FnMut(&Progress),
    n: usize,
    thumb: usize,
    obs: Observation,
    sample: TipSample,
    init: Vec<Point3<f64>>,
    marker0: Option<nalgebra::Isometry3<f64>>,
    thumb0: Point3<f64>,
    lost_since: Vec<Option<f64>>,
    /// Each finger's normal estimate once it has one (from a stage-1 slip or a probe).
    normals: Vec<Option<Vector3<f64>>>,
    /// The next trial repeats a guarded one (event field `repeat`).
    repeat: bool,
    /// The last trial was ended by the motion guard.
    guarded: bool,
}

fn sample_of(o: &Observation) -> TipSample {
    TipSample {
        t: o.t,
        position: o.tips.iter().map(|p| arr(&p.coords)).collect(),
        force: o.forces.iter().map(arr).collect(),
        touch: o.touch.clone(),
    }
}

/// Runs the whole exploration (stage 1 then stage 2) on `hand`, which must already hold the object with
/// every finger in touch. `object` names the object in the model; `truth`, if known (a simulator), is
/// recorded and the model's errors computed against it. `trace` receives every observation, command and
/// event, also when the exploration fails (so the log of a failed run can be written); the model is
/// returned only on success.
pub fn explore_into<H: Hand + ?Sized>(
    hand: &mut H,
    params: &ExploreParams,
    object: &str,
    truth: Option<&GroundTruth>,
    trace: &mut Trace,
    progress: &mut dyn FnMut(&Progress),
) -> Result<ContactModel> {
    params.validate()?;
    let layout = hand.layout().clone();
    let n = layout.fingers.len();
    let thumb = layout.thumb;
    if n < 2 || thumb >= n {
        return Err(Error::invalid_found(
            "hand layout",
            "fingers",
            "at least 2 fingers and a thumb among them",
            format!("{n} fingers, thumb {thumb}"),
        ));
    }
    if let Some(g) = truth {
        g.validate("ground truth", n)?;
    }
    let obs = hand.observe();
    if obs.tips.len() != n || obs.touch.len() != n || obs.forces.len() != n {
        return Err(Error::invalid_found(
            "hand observation",
            "tips",
            format!("{n} fingertips"),
            obs.tips.len(),
        ));
    }
    if let Some(i) = obs.touch.iter().position(|t| !t) {
        return Err(Error::failed(format!(
            "exploration needs every finger in touch at the start; {} is not",
            layout.fingers[i]
        )));
    }
    let sample = sample_of(&obs);
    let mut ex = Explorer {
        n,
        thumb,
        init: obs.tips.clone(),
        marker0: obs.marker,
        thumb0: obs.tips[thumb],
        lost_since: vec![None; n],
        normals: vec![None; n],
        repeat: false,
        guarded: false,
        sample,
        obs,
        hand,
        p: params,
        trace,
        progress,
    };
    ex.record_obs();
    ex.event(
        "explore",
        "start",
        None,
        serde_json::to_value(StartData {
            object: object.to_string(),
            fingers: layout.fingers.clone(),
            thumb,
            mode: params.mode.name().into(),
            search_steps: params.search_steps,
            slip_threshold: Some(params.slip_threshold),
            settle_s: Some(params.settle_s),
            sensed_friction: Some(params.sensed_friction),
            stage1_rounds: Some(params.stage1_rounds),
            rigid_reference: Some(params.rigid_reference),
            probe: Some(params.probe),
        })
        .map_err(|e| Error::failed(format!("start event: {e}")))?,
    );
    if let Some(g) = truth {
        ex.event(
            "explore",
            "ground_truth",
            None,
            serde_json::to_value(g).map_err(|e| Error::failed(format!("truth event: {e}")))?,
        );
    }
    let r = ex.run();
    if let Err(e) = &r {
        let reason = e.to_string();
        ex.event("explore", "abort", None, json!({ "reason": reason }));
        return Err(Error::failed(format!("exploration stopped: {reason}")));
    }
    ex.event("explore", "end", None, json!({}));
    let model = estimate(ex.trace, &params.judge(), "exploration")?;
    let online = r?;
    // The online decisions and the model come from the same function: a mismatch is a bug.
    for (i, f) in model.fingers.iter().enumerate() {
        let got: Vec<bool> = f.search.iter().map(|s| s.slipped).collect();
        if f.slipped_stage1 != online[i].0 || f.probe.is_some() != online[i].1 || got != online[i].2
        {
            return Err(Error::failed(format!(
                "internal: online slip decisions of {} differ from the estimate",
                f.name
            )));
        }
    }
    (ex.progress)(&Progress {
        stage: "explore".into(),
        message: format!(
            "done in {:.2} s sim time (stage 1 {:.2} s, probes {:.2} s, stage 2 {:.2} s, {} trials), mu = {}",
            model.duration.total_s,
            model.duration.stage1_s,
            model.duration.probe_s,
            model.duration.stage2_s,
            model.trials,
            model
                .mu
                .map(|m| format!("{m:.3}"))
                .unwrap_or_else(|| "unknown (no slip)".into())
        ),
    });
    Ok(model)
}

/// [`explore_into`] with a fresh trace, returned with the model.
pub fn explore<H: Hand + ?Sized>(
    hand: &mut H,
    params: &ExploreParams,
    object: &str,
    truth: Option<&GroundTruth>,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Exploration> {
    let mut trace = Trace::default();
    let model = explore_into(hand, params, object, truth, &mut trace, progress)?;
    Ok(Exploration { model, trace })
}

/// The virtual frame origin (eq. 1, mid-range) of the contacts: the target of the centre-bound forces and
/// the reference point of the balanced wrench.
fn centre_of(tips: &[Point3<f64>]) -> Result<Point3<f64>> {
    let f = crate::frame::virtual_frame(tips, crate::frame::Centre::MidRange)?;
    Ok(Point3::from(f.translation.vector))
}

/// Per finger: (slipped in stage 1, a probe slipped, stage-2 slip outcomes).
type Online = Vec<(bool, bool, Vec<bool>)>;

impl<H: Hand + ?Sized> Explorer<'_, H> {
    fn event(&mut self, stage: &str, kind: &str, finger: Option<usize>, data: serde_json::Value) {
        self.trace.events.push(EventRecord {
            t: self.obs.t,
            stage: stage.into(),
            kind: kind.into(),
            finger,
            data,
        });
    }

    fn say(&mut self, stage: &str, message: String) {
        (self.progress)(&Progress {
            stage: stage.into(),
            message,
        });
    }

    fn record_obs(&mut self) {
        self.trace.tips.push(self.sample.clone());
        if let Some(m) = &self.obs.marker {
            let q = m.rotation.quaternion();
            self.trace.markers.push(MarkerSample {
                t: self.obs.t,
                position: arr(&m.translation.vector),
                orientation: [q.i, q.j, q.k, q.w],
            });
        }
    }

    /// Commands, advances one period, observes, records and checks safety.
    fn step(&mut self, cmd: &Command, status: &str) -> Result<()> {
        let forces = cmd
            .tip_forces
            .clone()
            .unwrap_or_else(|| vec![Vector3::zeros(); self.n]);
        self.trace.commands.push(CommandSample {
            t: self.obs.t,
            force: forces.iter().map(arr).collect(),
            status: status.into(),
        });
        self.hand.command(cmd)?;
        if !self.hand.advance()? {
            return Err(Error::failed("the hand stopped (no more data)"));
        }
        let obs = self.hand.observe();
        if obs.tips.len() != self.n || obs.touch.len() != self.n || obs.forces.len() != self.n {
            return Err(Error::failed(format!(
                "the hand reported {} fingertips, expected {}",
                obs.tips.len(),
                self.n
            )));
        }
        if obs
            .tips
            .iter()
            .any(|p| !p.coords.iter().all(|v| v.is_finite()))
        {
            return Err(Error::failed(
                "the hand reported a non-finite fingertip position",
            ));
        }
        self.obs = obs;
        self.sample = sample_of(&self.obs);
        self.record_obs();
        self.safety()
    }

    fn safety(&mut self) -> Result<()> {
        let t = self.obs.t;
        for i in 0..self.n {
            if self.obs.touch[i] {
                self.lost_since[i] = None;
            } else {
                let since = *self.lost_since[i].get_or_insert(t);
                if t - since >= self.p.touch_grace_s {
                    return Err(Error::failed(format!(
                        "finger {} lost touch at t = {since:.3} s",
                        self.hand.layout().fingers[i]
                    )));
                }
            }
        }
        let moved = match (&self.marker0, &self.obs.marker) {
            (Some(m0), Some(m)) => (m.translation.vector - m0.translation.vector).norm(),
            _ => (self.obs.tips[self.thumb] - self.thumb0).norm(),
        };
        if moved > self.p.max_object_displacement {
            return Err(Error::failed(format!(
                "the object moved {:.1} mm (limit {:.1} mm) at t = {t:.3} s",
                moved * 1e3,
                self.p.max_object_displacement * 1e3
            )));
        }
        Ok(())
    }

    /// True when `dir` is finger `i`'s normal estimate (it presses along it).
    fn along_normal(&self, i: usize, dir: &Vector3<f64>) -> bool {
        self.normals[i].is_some_and(|n| math::angle_between(&n, dir) < 1e-9)
    }

    /// Balanced forces (eq. 6) along `dirs`; a finger flagged in `low` (pressing along its normal) has
    /// the lower bound `force_min_normal` instead of `force_min`.
    fn balanced(&self, dirs: &[Vector3<f64>], low: &[bool]) -> Result<Vec<Vector3<f64>>> {
        let c = centre_of(&self.obs.tips)?;
        let mut rel: Vec<Vector3<f64>> = self.obs.tips.iter().map(|p| p - c).collect();
        if self.p.torque_lever {
            // the torque in units of force at the contacts' mean lever arm (see `torque_lever`)
            let l = (rel.iter().map(|r| r.norm_squared()).sum::<f64>() / rel.len() as f64).sqrt();
            if l > 1e-6 {
                for r in rel.iter_mut() {
                    *r /= l;
                }
            }
        }
        let lows: Vec<f64> = (0..self.n)
            .map(|i| {
                if low.get(i).copied().unwrap_or(false) {
                    self.p.force_min_normal.min(self.p.force_min)
                } else {
                    self.p.force_min
                }
            })
            .collect();
        if lows.iter().all(|&l| l == self.p.force_min) {
            let b = crate::grasp::balance(dirs, &rel, self.p.force_min, self.p.force_max)?;
            return Ok(b.forces);
        }
        math::balance_bounded(dirs, &rel, &lows, self.p.force_max)
            .ok_or_else(|| Error::failed("internal: force balancing failed"))
    }

    /// Position control back to the initial contacts, relative to the mean displacement of `refs` since
    /// the start (the thumb, which holds still, unless it was the finger moved), pressing along `dirs`
    /// with balanced forces.
    fn regrasp(&mut self, stage: &str, dirs: &[Vector3<f64>], refs: &[usize]) -> Result<()> {
        let base = self.init.clone();
        if self.p.regrasp_absolute {
            return self.regrasp_goals(stage, dirs, base);
        }
        self.regrasp_to(stage, dirs, refs, &base)
    }

    /// The regrasp after a stage-2 trial of `searched`: back to the contacts before the trial (`before`,
    /// relative to `anchors`) when the thumb was searched or with `regrasp_local`, else [`Self::regrasp`]
    /// relative to `refs`.
    fn regrasp_after_trial(
        &mut self,
        searched: &[usize],
        press: &[Vector3<f64>],
        anchors: &[usize],
        refs: &[usize],
        before: &[Point3<f64>],
    ) -> Result<()> {
        if searched.contains(&self.thumb) || self.p.regrasp_local {
            self.regrasp_to("stage2", press, anchors, before)
        } else {
            self.regrasp("stage2", press, refs)
        }
    }

    /// [`Self::regrasp`] to the contacts `base` (moved by the mean displacement of `refs` since `base`).
    fn regrasp_to(
        &mut self,
        stage: &str,
        dirs: &[Vector3<f64>],
        refs: &[usize],
        base: &[Point3<f64>],
    ) -> Result<()> {
        let refs: Vec<usize> = if refs.is_empty() {
            vec![self.thumb]
        } else {
            refs.to_vec()
        };
        let shift = refs
            .iter()
            .fold(Vector3::zeros(), |a, &j| a + (self.obs.tips[j] - base[j]))
            / refs.len() as f64;
        let goals: Vec<Point3<f64>> = (0..self.n).map(|i| base[i] + shift).collect();
        self.regrasp_goals(stage, dirs, goals)
    }

    /// Position control of every contact to `goals` (rate-limited set points), pressing along `dirs` with
    /// balanced forces, until within `regrasp_tolerance` or `regrasp_timeout_s`.
    fn regrasp_goals(
        &mut self,
        stage: &str,
        dirs: &[Vector3<f64>],
        goals: Vec<Point3<f64>>,
    ) -> Result<()> {
        self.event(stage, "regrasp_start", None, json!({}));
        let t0 = self.obs.t;
        let low: Vec<bool> = (0..self.n)
            .map(|i| self.along_normal(i, &dirs[i]))
            .collect();
        let forces = self.balanced(dirs, &low)?;
        // rate-limited set points, from where the contacts are to the goals
        let mut set = self.obs.tips.clone();
        let max_step = self.p.regrasp_speed * self.hand.layout().dt;
        let off = self.p.regrasp_target_offset;
        loop {
            let err = (0..self.n)
                .map(|i| (self.obs.tips[i] - goals[i]).norm())
                .fold(0.0, f64::max);
            let done = err <= self.p.regrasp_tolerance;
            if done || self.obs.t - t0 >= self.p.regrasp_timeout_s {
                self.event(
                    stage,
                    "regrasp_end",
                    None,
                    json!({
                        "converged": done,
                        "max_error_m": err,
                        "errors_m": (0..self.n)
                            .map(|i| (self.obs.tips[i] - goals[i]).norm())
                            .collect::<Vec<_>>(),
                    }),
                );
                return Ok(());
            }
            for (s, g) in set.iter_mut().zip(&goals) {
                let d = g - *s;
                let k = d.norm();
                *s += if k > max_step { d * (max_step / k) } else { d };
            }
            let targets: Vec<Point3<f64>> = set
                .iter()
                .zip(dirs)
                .map(|(p, d)| p - d.normalize() * off)
                .collect();
            let cmd = Command {
                tip_forces: Some(forces.clone()),
                tip_targets: Some(targets),
                gravity_compensation: true,
                ..Default::default()
            };
            self.step(&cmd, "regrasp")?;
        }
    }

    /// One force trial: `dirs` for every finger, balanced; the `searched` fingers are judged for slip and
    /// a slipping one is switched to `safe(i, slip)`. Ends when every searched finger slipped or after
    /// `hold` s. Returns the slip vector of each finger (None: no slip).
    #[allow(clippy::too_many_arguments)]
    fn trial(
        &mut self,
        stage: &str,
        index: usize,
        mut dirs: Vec<Vector3<f64>>,
        searched: &[usize],
        anchors: &[usize],
        hold: f64,
        end_on_first: bool,
        safe: &dyn Fn(usize, &Vector3<f64>) -> Vector3<f64>,
    ) -> Result<Vec<Option<Vector3<f64>>>> {
        let t_start = self.obs.t;
        // the holding confirmation in stage 1 only: there a false slip gives a wrong normal; in stage 2 it
        // would delay true slips (the finger slides further before it is switched to its normal)
        let holding = self.p.holding_reference && stage == "stage1";
        self.event(
            stage,
            "trial_start",
            None,
            json!({
                "trial": index,
                "searched": searched,
                "anchors": anchors,
                "holding": holding,
                "refine": self.p.refine_slip,
                "coulomb": self.p.coulomb_check,
                "repeat_guarded": self.p.repeat_guarded && stage == "stage2",
                "repeat": self.repeat,
                "directions": dirs.iter().map(arr).collect::<Vec<_>>(),
            }),
        );
        let initial_dirs = dirs.clone();
        let mut reference: Option<TipSample> = None;
        let mut slips: Vec<Option<Vector3<f64>>> = vec![None; self.n];
        let mut when = vec![0.0; self.n];
        let mut low: Vec<bool> = (0..self.n)
            .map(|i| self.along_normal(i, &dirs[i]))
            .collect();
        let mut forces = self.balanced(&dirs, &low)?;
        loop {
            match &reference {
                None => {
                    if is_reference(&self.sample, t_start, self.p.settle_s) {
                        reference = Some(self.sample.clone());
                    }
                }
                Some(r) => {
                    let mut changed = false;
                    let slipped: Vec<bool> = slips.iter().map(|x| x.is_some()).collect();
                    let found = reading_slips(
                        r,
                        &self.sample,
                        searched,
                        anchors,
                        holding,
                        &slipped,
                        &|_| true,
                        self.p.slip_threshold,
                        self.p.coulomb_check.then_some(initial_dirs.as_slice()),
                    );
                    for (i, d) in found {
                        {
                            slips[i] = Some(d);
                            when[i] = self.obs.t;
                            dirs[i] = safe(i, &d);
                            // switched inside its cone (its normal, or f_c when no normal is told apart)
                            low[i] = true;
                            changed = true;
                            self.event(
                                stage,
                                "slip",
                                Some(i),
                                json!({ "trial": index, "displacement": arr(&d), "distance_m": d.norm() }),
                            );
                        }
                    }
                    if changed {
                        forces = self.balanced(&dirs, &low)?;
                    }
                }
            }
            let all = searched.iter().all(|&i| slips[i].is_some());
            let any = searched.iter().any(|&i| slips[i].is_some());
            // after a first slip in stage 1 the others are judged one trial longer at most (extension)
            let after = match (stage == "stage1", self.p.stage1_after_slip_s) {
                (true, Some(a)) => searched
                    .iter()
                    .filter(|&&i| slips[i].is_some())
                    .map(|&i| when[i] + a)
                    .fold(f64::INFINITY, f64::min),
                _ => f64::INFINITY,
            };
            // the object moves (extension): an anchor moved beyond the limit from its reference
            let moved = match (&reference, self.p.trial_motion_limit) {
                (Some(r), Some(lim)) => anchors_moved(r, &self.sample, anchors, lim),
                _ => false,
            };
            if (all && !searched.is_empty())
                || (end_on_first && any)
                || moved
                || self.obs.t - t_start >= hold
                || self.obs.t >= after
            {
                self.guarded = moved;
                if moved {
                    self.event(
                        stage,
                        "trial_end",
                        None,
                        json!({ "trial": index, "reason": "object_moved" }),
                    );
                } else {
                    self.event(stage, "trial_end", None, json!({ "trial": index }));
                }
                if self.p.refine_slip {
                    if let Some(r) = &reference {
                        for i in 0..self.n {
                            if let Some(d) = slips[i] {
                                slips[i] = Some(refined_slip(
                                    &self.trace.tips,
                                    r.t,
                                    when[i],
                                    i,
                                    anchors,
                                    &d,
                                ));
                            }
                        }
                    }
                }
                return Ok(slips);
            }
            let cmd = Command {
                tip_forces: Some(forces.clone()),
                gravity_compensation: true,
                ..Default::default()
            };
            self.step(&cmd, "force")?;
        }
    }

    /// The anchors of a trial that judges `group`: every other finger with a rigid reference (they press
    /// inside their cones), else the thumb (the paper), or the first other finger when the thumb is judged.
    fn anchors_for(&self, group: &[usize]) -> Vec<usize> {
        let others = (0..self.n).filter(|i| !group.contains(i));
        if self.p.rigid_reference {
            others.collect()
        } else if !group.contains(&self.thumb) {
            vec![self.thumb]
        } else {
            others.take(1).collect()
        }
    }

    /// The regrasp reference after a trial: the thumb, unless it was judged (then the trial's anchors).
    fn regrasp_refs(&self, group: &[usize], anchors: &[usize]) -> Vec<usize> {
        if group.contains(&self.thumb) {
            anchors.to_vec()
        } else {
            vec![self.thumb]
        }
    }

    /// The stage-2 groups: one finger each (sequential); in parallel, the non-thumb fingers together and the
    /// thumb (if it was probed) alone.
    fn groups(&self, searched: &[usize]) -> Vec<Vec<usize>> {
        match self.p.mode {
            SearchMode::Sequential => searched.iter().map(|&i| vec![i]).collect(),
            SearchMode::Parallel => {
                let rest: Vec<usize> = searched
                    .iter()
                    .copied()
                    .filter(|&i| i != self.thumb)
                    .collect();
                let mut g = vec![];
                if !rest.is_empty() {
                    g.push(rest);
                }
                if searched.contains(&self.thumb) {
                    g.push(vec![self.thumb]);
                }
                g
            }
        }
    }

    /// Stage-2 binary searches (Alg. 2) of `groups` (each group's fingers in the same trials), pressing
    /// along `press` otherwise; appends the outcomes to `online`, numbers the trials from `index`.
    #[allow(clippy::too_many_arguments)]
    fn search(
        &mut self,
        groups: &[Vec<usize>],
        press: &[Vector3<f64>],
        normals: &[Vector3<f64>],
        search_ref: &[Vector3<f64>],
        theta0: &[f64],
        online: &mut Online,
        index: &mut usize,
    ) -> Result<()> {
        let names = self.hand.layout().fingers.clone();
        let list = |v: &[usize]| finger_list(&names, v);
        let press = press.to_vec();
        let nn = press.clone();
        let safe2 = move |i: usize, _: &Vector3<f64>| nn[i];
        for group in groups {
            let anchors = self.anchors_for(group);
            let refs = self.regrasp_refs(group, &anchors);
            for step in 0..self.p.search_steps {
                let mut dirs = press.clone();
                for &i in group {
                    let a = *math::search_angles(theta0[i], &online[i].2, self.p.search_steps)
                        .last()
                        .ok_or_else(|| Error::failed("internal: empty search"))?;
                    dirs[i] = math::search_direction(&normals[i], &search_ref[i], a);
                }
                *index += 1;
                let first = *index;
                let before = self.obs.tips.clone();
                let s = self.trial(
                    "stage2",
                    *index,
                    dirs.clone(),
                    group,
                    &anchors,
                    self.p.trial_hold_s,
                    false,
                    &safe2,
                )?;
                // a guarded trial: the fingers that had not slipped are repeated (their outcome is void)
                let void: Vec<usize> = if self.guarded && self.p.repeat_guarded {
                    group.iter().copied().filter(|&i| s[i].is_none()).collect()
                } else {
                    vec![]
                };
                for &i in group {
                    if !void.contains(&i) {
                        online[i].2.push(s[i].is_some());
                    }
                }
                self.regrasp_after_trial(group, &press, &anchors, &refs, &before)?;
                self.say(
                    "stage2",
                    format!(
                        "trial {first} ({}, step {}/{}): slipped: {}",
                        list(group),
                        step + 1,
                        self.p.search_steps,
                        list(
                            &group
                                .iter()
                                .copied()
                                .filter(|&i| s[i].is_some())
                                .collect::<Vec<_>>()
                        )
                    ),
                );
                if !void.is_empty() {
                    let mut again = press.clone();
                    for &i in &void {
                        again[i] = dirs[i];
                    }
                    let anchors2 = self.anchors_for(&void);
                    let refs2 = self.regrasp_refs(&void, &anchors2);
                    *index += 1;
                    let before = self.obs.tips.clone();
                    self.repeat = true;
                    let r = self.trial(
                        "stage2",
                        *index,
                        again,
                        &void,
                        &anchors2,
                        self.p.trial_hold_s,
                        false,
                        &safe2,
                    );
                    self.repeat = false;
                    let s2 = r?;
                    for &i in &void {
                        online[i].2.push(s2[i].is_some());
                    }
                    self.regrasp_after_trial(&void, &press, &anchors2, &refs2, &before)?;
                    self.say(
                        "stage2",
                        format!(
                            "trial {index} (repeats {} of trial {first}, the object moved): slipped: {}",
                            list(&void),
                            list(
                                &void
                                    .iter()
                                    .copied()
                                    .filter(|&i| s2[i].is_some())
                                    .collect::<Vec<_>>()
                            )
                        ),
                    );
                }
            }
        }
        Ok(())
    }

    fn run(&mut self) -> Result<Online> {
        let n = self.n;
        let thumb = self.thumb;
        let names = self.hand.layout().fingers.clone();
        let list = |v: &[usize]| finger_list(&names, v);
        // Stage 1 (Alg. 1): centre-bound forces toward the virtual frame origin.
        let centre = centre_of(&self.init)?;
        let mut f_c = Vec::with_capacity(n);
        for (i, p) in self.init.iter().enumerate() {
            let d = (centre - p).try_normalize(1e-9).ok_or_else(|| {
                Error::failed(format!("contact {} is at the grasp centre", names[i]))
            })?;
            f_c.push(d);
        }
        self.say(
            "stage1",
            format!("centre-bound grasp, up to {:.1} s", self.p.stage1_hold_s),
        );
        let mut normals = f_c.clone();
        let mut slip1 = vec![false; n];
        let mut pending: Vec<usize> = (0..n).filter(|&i| i != thumb).collect();
        let mut held = 0.0;
        let mut round = 0;
        loop {
            let anchors = self.anchors_for(&pending);
            let fc = f_c.clone();
            let safe1 = move |i: usize, d: &Vector3<f64>| {
                stage1_outcome(&fc[i], Some(*d))
                    .map(|o| o.1)
                    .unwrap_or(fc[i])
            };
            // the rounds share the stage-1 hold (each at least one stage-2 trial long)
            let hold = if round == 0 {
                self.p.stage1_hold_s
            } else {
                (self.p.stage1_hold_s - held).max(self.p.trial_hold_s)
            };
            let t0 = self.obs.t;
            let s1 = self.trial(
                "stage1",
                round,
                normals.clone(),
                &pending,
                &anchors,
                hold,
                self.p.stage1_rounds,
                &safe1,
            )?;
            held += self.obs.t - t0;
            let mut new = vec![];
            for &i in &pending {
                if let Some((_, nrm)) = stage1_outcome(&f_c[i], s1[i]) {
                    normals[i] = nrm;
                    self.normals[i] = Some(nrm);
                    slip1[i] = true;
                    new.push(i);
                }
            }
            pending.retain(|&i| !slip1[i]);
            self.regrasp("stage1", &normals, &[thumb])?;
            self.say(
                "stage1",
                format!(
                    "round {}: slipped: {}; normals estimated, regrasped along them",
                    round + 1,
                    list(&new)
                ),
            );
            round += 1;
            if !self.p.stage1_rounds || new.is_empty() || pending.is_empty() {
                break;
            }
        }
        let mut online: Online = (0..n).map(|i| (slip1[i], false, vec![])).collect();
        let mut index2 = 0;
        let mut searched_first = vec![false; n];
        // Cone first (extension): search the stage-1 slippers before the probes, so the probes can be
        // tilted just past the measured cone instead of by the (larger) stage-1 slip angle.
        let cone_first = self.p.probe && self.p.probe_cone_margin.is_some();
        if cone_first {
            let first: Vec<usize> = (0..n).filter(|&i| slip1[i]).collect();
            let groups = self.groups(&first);
            let theta0: Vec<f64> = (0..n)
                .map(|i| math::angle_between(&f_c[i], &normals[i]))
                .collect();
            self.search(
                &groups,
                &normals.clone(),
                &normals.clone(),
                &f_c,
                &theta0,
                &mut online,
                &mut index2,
            )?;
            for &i in &first {
                searched_first[i] = true;
            }
        }
        // Probes (extension): tilt the force of each finger that did not slip until it slips.
        let mut probed = vec![false; n];
        let mut search_ref = f_c.clone();
        if self.p.probe {
            let theta_min = (0..n)
                .filter(|&i| slip1[i])
                .map(|i| math::angle_between(&f_c[i], &normals[i]))
                .fold(f64::INFINITY, f64::min);
            let mut tilt = (self.p.probe_tilt_factor * theta_min).min(self.p.probe_tilt_max);
            if let (true, Some(margin)) = (cone_first, self.p.probe_cone_margin) {
                // the cone measured on the searched fingers (median of their smallest slipping angles,
                // the lower middle), which bounds the cone from above
                let mut alphas: Vec<f64> = (0..n)
                    .filter(|&i| searched_first[i])
                    .map(|i| {
                        let theta = math::angle_between(&f_c[i], &normals[i]);
                        let angles = math::search_angles(theta, &online[i].2, self.p.search_steps);
                        let h: Vec<(f64, bool)> = angles
                            .iter()
                            .copied()
                            .zip(online[i].2.iter().copied())
                            .collect();
                        math::min_slip_angle(theta, &h)
                    })
                    .collect();
                alphas.sort_by(f64::total_cmp);
                if let Some(a) = alphas.get(alphas.len().saturating_sub(1) / 2) {
                    tilt = tilt.min(a + margin);
                }
            }
            let mut targets: Vec<usize> = (0..n).filter(|&i| !slip1[i] && i != thumb).collect();
            if self.p.probe_thumb {
                targets.push(thumb);
            }
            let mut index = 0;
            for &j in &targets {
                let anchors = self.anchors_for(&[j]);
                let refs = self.regrasp_refs(&[j], &anchors);
                for az in PROBE_AZIMUTHS.iter().take(self.p.probe_azimuths) {
                    let d = probe_direction(&f_c[j], tilt, az.to_radians());
                    let mut dirs = normals.clone();
                    dirs[j] = d;
                    let fcj = f_c[j];
                    let safe = move |_: usize, s: &Vector3<f64>| {
                        stage1_outcome(&d, Some(*s)).map(|o| o.1).unwrap_or(fcj)
                    };
                    let before = self.obs.tips.clone();
                    let s = self.trial(
                        "probe",
                        index,
                        dirs,
                        &[j],
                        &anchors,
                        self.p.trial_hold_s,
                        false,
                        &safe,
                    )?;
                    index += 1;
                    let got = stage1_outcome(&d, s[j]);
                    if let Some((_, nrm)) = got {
                        normals[j] = nrm;
                        self.normals[j] = Some(nrm);
                        probed[j] = true;
                        search_ref[j] = d;
                    }
                    if j == thumb || self.p.regrasp_local {
                        // the thumb slid: back to its point before the probe, the others hold; it
                        // presses along f_c again (see below)
                        let mut press = normals.clone();
                        press[thumb] = f_c[thumb];
                        self.regrasp_to("probe", &press, &anchors, &before)?;
                    } else {
                        self.regrasp("probe", &normals, &refs)?;
                    }
                    self.say(
                        "probe",
                        format!(
                            "{} tilted {:.1} deg at azimuth {az:.0} deg: {}",
                            names[j],
                            tilt.to_degrees(),
                            if got.is_some() {
                                "slipped, normal estimated"
                            } else {
                                "no slip"
                            }
                        ),
                    );
                    if got.is_some() {
                        break;
                    }
                }
            }
        }
        // A probed thumb presses along its centre-bound direction again (inside its cone, as the paper's
        // grasp) and is not searched: its probe gives its normal; tilting it pushes the object.
        let mut press = normals.clone();
        if probed[thumb] {
            press[thumb] = f_c[thumb];
        }
        // Stage 2 (Alg. 2): binary search of the cone edge for each finger with a normal from a slip.
        let searched: Vec<usize> = (0..n)
            .filter(|&i| (slip1[i] || (probed[i] && i != thumb)) && !searched_first[i])
            .collect();
        for (i, o) in online.iter_mut().enumerate() {
            o.1 = probed[i];
        }
        let groups = self.groups(&searched);
        let theta0: Vec<f64> = (0..n)
            .map(|i| math::angle_between(&search_ref[i], &normals[i]))
            .collect();
        self.search(
            &groups,
            &press,
            &normals,
            &search_ref,
            &theta0,
            &mut online,
            &mut index2,
        )?;
        if groups.is_empty() && !searched_first.iter().any(|&x| x) {
            self.say("stage2", "nothing to search (no finger slipped)".into());
        }
        Ok(online)
    }
}

/// The names of fingers `v` for a progress line, `none` when empty.
fn finger_list(names: &[String], v: &[usize]) -> String {
    if v.is_empty() {
        return "none".to_string();
    }
    v.iter()
        .map(|&i| names[i].as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_parse_with_units() {
        assert_eq!(parse_distance("a", "0.0015").unwrap(), 0.0015);
        assert!((parse_distance("a", "1.5mm").unwrap() - 0.0015).abs() < 1e-18);
        assert!((parse_distance("a", " 1.5 mm ").unwrap() - 0.0015).abs() < 1e-18);
        assert!((parse_distance("a", "0.2cm").unwrap() - 0.002).abs() < 1e-18);
        assert_eq!(parse_distance("a", "0.01m").unwrap(), 0.01);
        for bad in ["", "mm", "-1mm", "nan", "1.5 in", "0"] {
            let e = parse_distance("--slip-threshold", bad).unwrap_err();
            assert!(e.to_string().contains("--slip-threshold"), "{e}");
        }
    }

    #[test]
    fn defaults_are_the_papers_and_valid() {
        let p = ExploreParams::default();
        assert_eq!(p.slip_threshold, 1.3e-3);
        assert_eq!(p.stage1_hold_s, 3.0);
        assert_eq!(p.search_steps, 5);
        p.validate().unwrap();
        let bad = ExploreParams {
            force_min: 0.0,
            ..p.clone()
        };
        assert!(bad.validate().is_err());
        let bad = ExploreParams { settle_s: 1.0, ..p };
        assert!(bad.validate().is_err());
    }
}
