//! The observation stream of an exploration (what the log's channels hold) and the one pure function that
//! turns it into a contact model: [`estimate`]. The online procedure makes its slip decisions with the same
//! per-sample test ([`slip_at`]) and builds its model with [`estimate`], so re-estimating from the log at the
//! same threshold reproduces the online model exactly.

use super::math;
use super::model::*;
use crate::error::{Error, Result};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// One reading of the fingertips (`/hand/tips`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TipSample {
    /// Time (s).
    pub t: f64,
    /// Contact points, palm frame (m).
    pub position: Vec<[f64; 3]>,
    /// Measured forces (N).
    pub force: Vec<[f64; 3]>,
    /// Touch flags.
    pub touch: Vec<bool>,
}

/// One fingertip force command (`/hand/command`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommandSample {
    /// Time (s).
    pub t: f64,
    /// Commanded forces (N), palm frame.
    pub force: Vec<[f64; 3]>,
    /// `"force"` or `"regrasp"` (position control to the initial contacts plus these forces).
    pub status: String,
}

/// One object pose from the marker tracker (`/object/marker`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarkerSample {
    /// Time (s).
    pub t: f64,
    /// Position (m).
    pub position: [f64; 3],
    /// Quaternion `[x, y, z, w]`.
    pub orientation: [f64; 4],
}

/// One exploration event (`/events`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventRecord {
    /// Time (s).
    pub t: f64,
    /// `"explore"`, `"stage1"` or `"stage2"`.
    pub stage: String,
    /// `start`, `end`, `abort`, `ground_truth`, `trial_start`, `trial_end`, `slip`, `regrasp_start`,
    /// `regrasp_end`.
    pub kind: String,
    /// The finger concerned (slip events).
    pub finger: Option<usize>,
    /// Kind-specific data (see docs/explore.md).
    pub data: serde_json::Value,
}

/// The whole observation stream of an exploration.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Trace {
    /// `/hand/tips`.
    pub tips: Vec<TipSample>,
    /// `/hand/command`.
    pub commands: Vec<CommandSample>,
    /// `/object/marker`.
    pub markers: Vec<MarkerSample>,
    /// `/events`.
    pub events: Vec<EventRecord>,
}

/// The parameters that decide a model from a trace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JudgeParams {
    /// Slip threshold a_slip (m).
    pub slip_threshold: f64,
    /// Settling time after a trial starts before the slip reference is taken (s).
    pub settle_s: f64,
    /// A finger's cone angle from the sensed force of its slipping stage-2 trials ([`sensed_slip_angle`]),
    /// instead of the smallest commanded angle that slipped (the paper).
    pub sensed_friction: bool,
}

/// Sensed-force window before a slip detection (s) of [`sensed_slip_angle`].
pub const SENSED_WINDOW_S: f64 = 0.05;

/// The angle (rad) between the mean sensed force of finger `i` over the readings in
/// `[max(t_from, t_slip - SENSED_WINDOW_S), t_slip]` that touch, and the normal `normal`; `None` without such
/// a reading.
///
/// An extension of Alg. 2 (which takes the commanded angle): while a contact slides, Coulomb friction puts the
/// contact force on the cone, `|f_t| = mu |f_n|`, whatever force was commanded beyond it, so the sensed angle
/// at a slip is the cone's half-angle itself. The commanded angle that slipped is only an upper bound, and a
/// loose one on a hand whose fingers slide slowly: on the articulated hand the joint damping holds a finger
/// commanded 2-4 deg beyond the cone to a slide below the slip threshold for a whole trial, and the commanded
/// estimate came out ~0.08 high in mu.
pub fn sensed_slip_angle(
    tips: &[TipSample],
    i: usize,
    t_from: f64,
    t_slip: f64,
    normal: &Vector3<f64>,
) -> Option<f64> {
    let t0 = t_from.max(t_slip - SENSED_WINDOW_S);
    let (sum, count) = tips
        .iter()
        .filter(|s| s.t >= t0 && s.t <= t_slip && s.touch[i])
        .fold((Vector3::zeros(), 0usize), |(a, c), s| {
            (a + v3(&s.force[i]), c + 1)
        });
    (count > 0 && sum.norm() > 0.0).then(|| math::angle_between(&sum, normal))
}

pub(crate) fn pt(a: &[f64; 3]) -> Point3<f64> {
    Point3::new(a[0], a[1], a[2])
}
pub(crate) fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}
pub(crate) fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The per-sample slip test (eq. 5, thumb-relative): `Some(displacement)` if `finger` has moved more than
/// `a_slip` from `reference`, relative to the thumb.
pub fn slip_at(
    reference: &TipSample,
    sample: &TipSample,
    finger: usize,
    thumb: usize,
    a_slip: f64,
) -> Option<Vector3<f64>> {
    slip_relative(reference, sample, finger, &[thumb], a_slip)
}

/// The per-sample slip test with a rigid reference (eq. 5 extended): `Some(displacement)` if `finger` has
/// moved more than `a_slip` from `reference` beyond the object's rigid motion fitted to the `anchors`
/// ([`math::rigid_residual`]; one anchor, the thumb, is the paper's thumb-relative test).
pub fn slip_relative(
    reference: &TipSample,
    sample: &TipSample,
    finger: usize,
    anchors: &[usize],
    a_slip: f64,
) -> Option<Vector3<f64>> {
    // a reading without touch has no contact point (the hand reports the tip centre, a tip radius off):
    // no slip is judged on it
    let touching = |s: &TipSample, j: usize| s.touch.get(j).copied().unwrap_or(false);
    if !touching(sample, finger)
        || !touching(reference, finger)
        || anchors
            .iter()
            .any(|&j| !touching(sample, j) || !touching(reference, j))
    {
        return None;
    }
    let p0: Vec<Point3<f64>> = reference.position.iter().map(pt).collect();
    let p1: Vec<Point3<f64>> = sample.position.iter().map(pt).collect();
    let d = math::rigid_residual(&p0, &p1, finger, anchors);
    math::is_slip(&d, a_slip).then_some(d)
}

/// The slips of one reading of a trial (shared by the online procedure and [`estimate`]): for each judged
/// finger not yet slipped (`slipped[i]` false) and still judged (`judged(i)`), its displacement relative
/// to the anchors ([`slip_relative`]) if it slipped. With `holding` (an extension against false slips),
/// a slip must also show relative to the rigid motion of the anchors and of the other judged fingers
/// that have not slipped so far in the trial (they hold the object too): a rotation of the object after
/// one finger's slip moves the far fingers relative to the thumb, not relative to the fingers still
/// holding. The decisions use the slipped set as it was before this reading (order-independent).
///
/// With `coulomb` (an extension: each finger's force direction in the trial), a displacement is a slip
/// only if it goes along the force's side, `d . f_i > 0` ([`coulomb_consistent`]): under Coulomb friction
/// a finger slides along the tangential part of its force, whatever the normal; an apparent displacement
/// against it comes from the object's motion (e.g. its rotation after another finger's slip).
#[allow(clippy::too_many_arguments)]
pub fn reading_slips(
    reference: &TipSample,
    sample: &TipSample,
    searched: &[usize],
    anchors: &[usize],
    holding: bool,
    slipped: &[bool],
    judged: &dyn Fn(usize) -> bool,
    a_slip: f64,
    coulomb: Option<&[Vector3<f64>]>,
) -> Vec<(usize, Vector3<f64>)> {
    let still: Vec<usize> = searched
        .iter()
        .copied()
        .filter(|&j| !slipped.get(j).copied().unwrap_or(true))
        .collect();
    let mut out = vec![];
    for &i in &still {
        if !judged(i) {
            continue;
        }
        let Some(d) = slip_relative(reference, sample, i, anchors, a_slip) else {
            continue;
        };
        if let Some(f) = coulomb.and_then(|f| f.get(i)) {
            if !coulomb_consistent(f, &d) {
                continue;
            }
        }
        if holding {
            let mut all: Vec<usize> = anchors.to_vec();
            all.extend(still.iter().copied().filter(|&j| j != i));
            if all.len() > anchors.len()
                && slip_relative(reference, sample, i, &all, a_slip).is_none()
            {
                continue;
            }
        }
        out.push((i, d));
    }
    out
}

/// The Coulomb consistency of an apparent slip `d` of a finger pushing along `force`: a sliding finger
/// moves along the tangential part `t = f - (f . n) n` of its force, and `t . f = |t|^2 > 0` for every
/// normal `n`, so a true slip has `d . f > 0` (its angle to the force is `90 deg - angle(f, n)`). The test
/// needs no normal; it rejects apparent slips against the force, which the object's motion produces.
pub fn coulomb_consistent(force: &Vector3<f64>, d: &Vector3<f64>) -> bool {
    d.dot(force) > 0.0
}

/// The slip vector refined over the slide (an extension against sensor noise): the direction of the
/// principal axis of the finger's displacements relative to the anchors ([`math::rigid_residual`]) over
/// the touching readings from the trial's reference (`t_ref`) to the reading that passed the threshold
/// (`t_slip`), signed and scaled as the detected displacement `d`. A slip vector from two readings has the
/// tip noise of both over 1.3 mm (a few degrees); the fit averages the whole slide. Falls back to `d` with
/// fewer than 3 readings or no clear axis. The slip decisions are not changed, only eq. 2's input.
pub fn refined_slip(
    tips: &[TipSample],
    t_ref: f64,
    t_slip: f64,
    finger: usize,
    anchors: &[usize],
    d: &Vector3<f64>,
) -> Vector3<f64> {
    let win: Vec<&TipSample> = tips
        .iter()
        .filter(|s| s.t >= t_ref && s.t <= t_slip)
        .collect();
    let Some(reference) = win.first() else {
        return *d;
    };
    let p0: Vec<Point3<f64>> = reference.position.iter().map(pt).collect();
    let pts: Vec<Vector3<f64>> = win
        .iter()
        .filter(|s| {
            s.touch.get(finger).copied().unwrap_or(false)
                && anchors
                    .iter()
                    .all(|&j| s.touch.get(j).copied().unwrap_or(false))
        })
        .map(|s| {
            let p1: Vec<Point3<f64>> = s.position.iter().map(pt).collect();
            math::rigid_residual(&p0, &p1, finger, anchors)
        })
        .collect();
    if pts.len() < 3 {
        return *d;
    }
    let mean = pts.iter().fold(Vector3::zeros(), |a, p| a + p) / pts.len() as f64;
    let mut c = nalgebra::Matrix3::zeros();
    for p in &pts {
        let q = p - mean;
        c += q * q.transpose();
    }
    let e = nalgebra::SymmetricEigen::new(c);
    let mut k = 0;
    for j in 1..3 {
        if e.eigenvalues[j] > e.eigenvalues[k] {
            k = j;
        }
    }
    let u: Vector3<f64> = e.eigenvectors.column(k).into_owned();
    let sign = if u.dot(d) < 0.0 { -1.0 } else { 1.0 };
    match (u * sign).try_normalize(1e-12) {
        Some(u) if u.dot(d) > 0.0 => u * d.norm(),
        _ => *d,
    }
}

/// True when a sample at time `t` is the slip reference of a trial started at `t_start`.
pub fn is_reference_time(t: f64, t_start: f64, settle_s: f64) -> bool {
    t >= t_start + settle_s
}

/// True when `s` can be the slip reference of a trial started at `t_start`: at or after the settling
/// time, with every finger in touch (a reading without touch reports a tip centre, not a contact point).
pub fn is_reference(s: &TipSample, t_start: f64, settle_s: f64) -> bool {
    is_reference_time(s.t, t_start, settle_s) && s.touch.iter().all(|&t| t)
}

/// True when an anchor in touch at `sample` is farther than `limit` (m) from its position at `reference`:
/// the anchors press inside their cones and move with the object, so this is the object moving (the
/// absolute tip motion, not relative to the thumb; a reading without touch is not judged).
pub fn anchors_moved(
    reference: &TipSample,
    sample: &TipSample,
    anchors: &[usize],
    limit: f64,
) -> bool {
    anchors.iter().any(|&j| {
        sample.touch.get(j).copied().unwrap_or(false)
            && match (reference.position.get(j), sample.position.get(j)) {
                (Some(a), Some(b)) => {
                    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() > limit
                }
                _ => false,
            }
    })
}

/// A force trial as the events describe it.
#[derive(Debug, Clone)]
struct Trial {
    stage: String,
    t_start: f64,
    t_end: f64,
    searched: Vec<usize>,
    /// The fingers whose rigid motion is the slip reference (the thumb in logs without `anchors`).
    anchors: Vec<usize>,
    /// Slips confirmed against the fingers still holding ([`reading_slips`]; false when absent).
    holding: bool,
    /// Slip vectors refined over the slide ([`refined_slip`]; false when absent).
    refine: bool,
    /// Slips must go along the force ([`coulomb_consistent`]; false when absent).
    coulomb: bool,
    directions: Vec<Vector3<f64>>,
    /// Time of the online slip event of each finger in this trial (its force was changed then).
    stops: Vec<Option<f64>>,
    /// Ended by the motion guard (`trial_end` `reason` `object_moved`).
    guarded: bool,
    /// A guarded end repeats the fingers that had not slipped (`repeat_guarded`; false when absent).
    repeat_guarded: bool,
    /// This trial repeats a guarded one (`repeat`; false when absent).
    repeat: bool,
}

fn field_err(src: &str, field: &str, expected: &str) -> Error {
    Error::invalid(src, field, expected)
}

fn parse_dirs(
    src: &str,
    v: &serde_json::Value,
    n: usize,
    field: &str,
) -> Result<Vec<Vector3<f64>>> {
    let a: Vec<[f64; 3]> = serde_json::from_value(v.clone())
        .map_err(|_| field_err(src, field, "an array of [x, y, z] unit directions"))?;
    if a.len() != n {
        return Err(Error::invalid_found(
            src,
            field,
            format!("{n} directions"),
            a.len(),
        ));
    }
    a.iter()
        .map(|d| {
            crate::error::check_finite(src, field, d)?;
            v3(d)
                .try_normalize(1e-12)
                .ok_or_else(|| field_err(src, field, "non-zero directions"))
        })
        .collect()
}

/// Stage-1 outcome of one finger: `Some((slip vector, normal of eq. 2))` if it slipped and the slip tells
/// a normal apart (a slip parallel to the force does not: the finger is then treated as not slipping).
pub fn stage1_outcome(
    f_c: &Vector3<f64>,
    slip: Option<Vector3<f64>>,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let s = slip?;
    math::normal_from_slip(f_c, &s).map(|n| (s, n))
}

/// What the start event carries.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct StartData {
    pub object: String,
    pub fingers: Vec<String>,
    pub thumb: usize,
    pub mode: String,
    pub search_steps: usize,
    /// The online slip threshold (m), the default of re-estimation.
    #[serde(default)]
    pub slip_threshold: Option<f64>,
    /// The online settling time (s), used by re-estimation (0 when absent).
    #[serde(default)]
    pub settle_s: Option<f64>,
    /// Cone angles from the sensed force at slips (absent in older logs: false, the commanded angle).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensed_friction: Option<bool>,
    /// Extensions used online (informative; the trial events carry what re-estimation needs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage1_rounds: Option<bool>,
    /// Slips judged relative to the anchors' rigid motion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rigid_reference: Option<bool>,
    /// Probes of the fingers that did not slip in stage 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probe: Option<bool>,
}

/// Overrides of a re-estimation; `None` keeps what the recorded exploration used.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReestimateParams {
    /// Slip threshold a_slip (m).
    pub slip_threshold: Option<f64>,
    /// Cone angles from the sensed force at slips (`true`) or the commanded angles (`false`).
    pub sensed_friction: Option<bool>,
}

/// Re-estimates the contact model from a recorded trace, with the recorded parameters unless overridden:
/// at the recorded threshold this reproduces the online model exactly.
///
/// A threshold larger than the online one can only see what was recorded: a finger whose force was
/// switched to its normal at an online slip stopped sliding there, so it may no longer count as slipping.
pub fn reestimate_trace(
    trace: &Trace,
    params: &ReestimateParams,
    src: &str,
) -> Result<ContactModel> {
    let start = trace
        .events
        .iter()
        .find(|e| e.stage == "explore" && e.kind == "start")
        .ok_or_else(|| field_err(src, "/events", "an `explore` `start` event"))?;
    let sd: StartData = serde_json::from_value(start.data.clone()).map_err(|e| {
        Error::invalid_found(
            src,
            "/events explore start data",
            "fingers, thumb, object, mode, search_steps",
            e,
        )
    })?;
    let jp = JudgeParams {
        slip_threshold: params
            .slip_threshold
            .or(sd.slip_threshold)
            .unwrap_or(super::run::DEFAULT_SLIP_THRESHOLD),
        settle_s: sd.settle_s.unwrap_or(0.0),
        sensed_friction: params
            .sensed_friction
            .or(sd.sensed_friction)
            .unwrap_or(false),
    };
    estimate(trace, &jp, src)
}

/// Builds the contact model from an observation stream: the pure function behind both the online model
/// and offline re-estimation. `src` names the stream (the log file) in errors.
///
/// Stage 1: each judged finger's first thumb-relative displacement beyond a_slip within its trial window
/// (from the reference sample to the trial end, or to its online slip event, after which its force was
/// changed) gives its slip vector and its normal (eq. 2); a finger that did not slip keeps its centre-bound
/// direction as normal. Stage 2: every trial that searched a stage-1-slipping finger adds
/// `(angle(commanded direction, normal), slipped)` to its history; `alpha_mu` = the smallest slipping
/// angle, the stage-1 angle included; `mu_i = tan(alpha_mu)`; overall mu = [`overall_mu`].
pub fn estimate(trace: &Trace, p: &JudgeParams, src: &str) -> Result<ContactModel> {
    if !(p.slip_threshold > 0.0 && p.slip_threshold.is_finite()) {
        return Err(Error::invalid_found(
            src,
            "slip threshold",
            "a positive distance (m)",
            p.slip_threshold,
        ));
    }
    let start = trace
        .events
        .iter()
        .find(|e| e.stage == "explore" && e.kind == "start")
        .ok_or_else(|| field_err(src, "/events", "an `explore` `start` event"))?;
    let sd: StartData = serde_json::from_value(start.data.clone()).map_err(|e| {
        Error::invalid_found(
            src,
            "/events explore start data",
            "fingers, thumb, object, mode, search_steps",
            e,
        )
    })?;
    let n = sd.fingers.len();
    if n < 2 || sd.thumb >= n {
        return Err(Error::invalid_found(
            src,
            "/events explore start data",
            "at least 2 fingers and a thumb index among them",
            format!("{n} fingers, thumb {}", sd.thumb),
        ));
    }
    if let Some(a) = trace.events.iter().find(|e| e.kind == "abort") {
        return Err(Error::failed(format!(
            "{src}: the exploration was aborted at t = {:.3} s: {}",
            a.t,
            a.data
                .get("reason")
                .and_then(|r| r.as_str())
                .unwrap_or("unknown reason")
        )));
    }
    let end = trace
        .events
        .iter()
        .find(|e| e.stage == "explore" && e.kind == "end")
        .ok_or_else(|| {
            field_err(
                src,
                "/events",
                "an `explore` `end` event (the log ends early)",
            )
        })?;
    if trace.tips.is_empty() {
        return Err(field_err(src, "/hand/tips", "fingertip readings"));
    }
    for (k, s) in trace.tips.iter().enumerate() {
        if s.position.len() != n || s.touch.len() != n || s.force.len() != n {
            return Err(Error::invalid_found(
                src,
                format!("/hand/tips[{k}]"),
                format!("{n} fingers (as the start event)"),
                s.position.len(),
            ));
        }
        for a in s.position.iter() {
            crate::error::check_finite(src, &format!("/hand/tips[{k}].position"), a)?;
        }
    }
    // trials
    let mut trials: Vec<Trial> = vec![];
    for (k, e) in trace.events.iter().enumerate() {
        if e.kind != "trial_start" {
            continue;
        }
        let field = format!("/events[{k}] trial_start data");
        let searched: Vec<usize> = e
            .data
            .get("searched")
            .and_then(|v| serde_json::from_value(v.clone()).ok())
            .ok_or_else(|| field_err(src, &field, "`searched`: finger indices"))?;
        let anchors: Vec<usize> = match e.data.get("anchors") {
            None => vec![sd.thumb],
            Some(v) => serde_json::from_value(v.clone())
                .map_err(|_| field_err(src, &field, "`anchors`: finger indices"))?,
        };
        if anchors.is_empty() || anchors.iter().any(|&i| i >= n) {
            return Err(field_err(
                src,
                &field,
                "anchors: at least one finger index below the finger count",
            ));
        }
        if searched.iter().any(|&i| i >= n || anchors.contains(&i)) {
            return Err(field_err(
                src,
                &field,
                "searched fingers: indices below the finger count, none of them an anchor (the thumb by default)",
            ));
        }
        let directions = parse_dirs(
            src,
            e.data.get("directions").unwrap_or(&serde_json::Value::Null),
            n,
            &format!("{field}.directions"),
        )?;
        let end_event = trace.events[k + 1..]
            .iter()
            .find(|x| x.kind == "trial_end")
            .ok_or_else(|| field_err(src, &field, "a matching `trial_end` event"))?;
        let t_end = end_event.t;
        let guarded = end_event.data.get("reason").and_then(|v| v.as_str()) == Some("object_moved");
        let mut stops = vec![None; n];
        for x in trace.events[k + 1..]
            .iter()
            .take_while(|x| x.kind != "trial_end")
        {
            if x.kind == "slip" {
                if let Some(i) = x.finger.filter(|&i| i < n) {
                    stops[i].get_or_insert(x.t);
                }
            }
        }
        // boolean event fields, absent in older logs: false
        let flag = |k: &str| e.data.get(k).and_then(|v| v.as_bool()).unwrap_or(false);
        trials.push(Trial {
            stage: e.stage.clone(),
            t_start: e.t,
            t_end,
            searched,
            anchors,
            holding: flag("holding"),
            refine: flag("refine"),
            coulomb: flag("coulomb"),
            directions,
            stops,
            guarded,
            repeat_guarded: flag("repeat_guarded"),
            repeat: flag("repeat"),
        });
    }
    let stage1: Vec<&Trial> = trials.iter().filter(|t| t.stage == "stage1").collect();
    if stage1.is_empty() {
        return Err(Error::invalid_found(
            src,
            "/events",
            "at least one `stage1` trial",
            0,
        ));
    }
    // every trial's slips, replayed reading by reading as online
    // (slip vector, detection time) per finger, and the reference time
    type Judged = (Vec<Option<(Vector3<f64>, f64)>>, f64);
    let judged_trials: Vec<Judged> = trials
        .iter()
        .map(|tr| {
            let mut slips: Vec<Option<Vector3<f64>>> = vec![None; n];
            let mut when = vec![0.0; n];
            let mut win = trace
                .tips
                .iter()
                .filter(|s| s.t >= tr.t_start && s.t <= tr.t_end);
            let Some(reference) = win.find(|s| is_reference(s, tr.t_start, p.settle_s)) else {
                return (vec![None; n], tr.t_start);
            };
            for s in win {
                let slipped: Vec<bool> = slips.iter().map(|x| x.is_some()).collect();
                let judged = |i: usize| s.t <= tr.stops[i].unwrap_or(f64::INFINITY);
                for (i, d) in reading_slips(
                    reference,
                    s,
                    &tr.searched,
                    &tr.anchors,
                    tr.holding,
                    &slipped,
                    &judged,
                    p.slip_threshold,
                    tr.coulomb.then_some(tr.directions.as_slice()),
                ) {
                    slips[i] = Some(d);
                    when[i] = s.t;
                }
            }
            if tr.refine {
                for i in 0..n {
                    if let Some(d) = slips[i] {
                        slips[i] = Some(refined_slip(
                            &trace.tips,
                            reference.t,
                            when[i],
                            i,
                            &tr.anchors,
                            &d,
                        ));
                    }
                }
            }
            let judged = (0..n).map(|i| slips[i].map(|d| (d, when[i]))).collect();
            (judged, reference.t)
        })
        .collect();
    let judged_at = |tr: &Trial, i: usize| -> Option<(Vector3<f64>, f64, f64)> {
        let k = trials.iter().position(|x| std::ptr::eq(x, tr))?;
        let (slips, t_ref) = &judged_trials[k];
        slips[i].map(|(d, t)| (d, t, *t_ref))
    };
    let judge = |tr: &Trial, i: usize| judged_at(tr, i).map(|(d, _, _)| d);
    // initial contacts: the first reading at or after the start event
    let first = trace
        .tips
        .iter()
        .find(|s| s.t >= start.t)
        .ok_or_else(|| field_err(src, "/hand/tips", "readings after the start event"))?;
    let init: Vec<Point3<f64>> = first.position.iter().map(pt).collect();
    let frame = crate::frame::virtual_frame(&init, crate::frame::Centre::MidRange)?;
    let inv = frame.inverse();

    let mut fingers = vec![];
    #[allow(clippy::needless_range_loop)] // i indexes fingers in several parallel arrays
    for i in 0..n {
        let f_c = stage1[0].directions[i];
        // stage 1 (one trial, or rounds): the first slip of the finger
        let mut outcome = None;
        for tr in stage1.iter().filter(|t| t.searched.contains(&i)) {
            if let Some(o) = stage1_outcome(&tr.directions[i], judge(tr, i)) {
                outcome = Some(o);
                break;
            }
        }
        let slipped = outcome.is_some();
        // probes of a finger that did not slip: the first probe that slipped gives the normal
        let mut probe = None;
        if !slipped {
            for tr in trials
                .iter()
                .filter(|t| t.stage == "probe" && t.searched.contains(&i))
            {
                if let Some((d, nrm)) = stage1_outcome(&tr.directions[i], judge(tr, i)) {
                    probe = Some((tr.directions[i], d, nrm));
                    break;
                }
            }
        }
        let (normal, search_ref) = match (outcome, probe) {
            (Some(o), _) => (o.1, f_c),
            (None, Some((dir, _, nrm))) => (nrm, dir),
            (None, None) => (f_c, f_c),
        };
        let mut search = vec![];
        let mut alpha_mu = None;
        if slipped || probe.is_some() {
            for tr in trials
                .iter()
                .filter(|t| t.stage == "stage2" && t.searched.contains(&i))
            {
                let at = judged_at(tr, i);
                let slipped = at.is_some();
                // a guarded trial's fingers that had not slipped are repeated: void here
                if tr.guarded && tr.repeat_guarded && !tr.repeat && !slipped {
                    continue;
                }
                let angle = math::angle_between(&tr.directions[i], &normal);
                let sensed_angle = at.and_then(|(_, t_slip, t_ref)| {
                    sensed_slip_angle(&trace.tips, i, t_ref, t_slip, &normal)
                });
                search.push(SearchStep {
                    angle,
                    slipped,
                    sensed_angle,
                });
            }
            let h: Vec<(f64, bool)> = search.iter().map(|s| (s.angle, s.slipped)).collect();
            let sensed: Vec<f64> = search.iter().filter_map(|s| s.sensed_angle).collect();
            let a = match math::median_lower(&sensed) {
                Some(a) if p.sensed_friction => a,
                _ => math::min_slip_angle(math::angle_between(&search_ref, &normal), &h),
            };
            // a probe's tilt can reach the cone's complement; no cone angle at or beyond pi/2; a probed
            // finger that was not searched (the thumb) has a normal but no cone estimate
            alpha_mu =
                (a < std::f64::consts::FRAC_PI_2 && (slipped || !search.is_empty())).then_some(a);
        }
        fingers.push(FingerModel {
            name: sd.fingers[i].clone(),
            contact_object: arr(&(inv * init[i]).coords),
            contact_palm: arr(&init[i].coords),
            initial_force_direction: arr(&f_c),
            slipped_stage1: slipped,
            slip_vector: outcome.map(|o| arr(&o.0)),
            normal: arr(&normal),
            normal_object: arr(&(inv.rotation * normal)),
            probe: probe.map(|(dir, d, _)| ProbeModel {
                direction: arr(&dir),
                tilt: math::angle_between(&dir, &f_c),
                slip_vector: arr(&d),
            }),
            search,
            alpha_mu,
            mu: alpha_mu.map(math::mu_of_angle),
        });
    }
    let n_trials = trials.len();
    let mu = overall_mu(&fingers);

    let stage_span = |stage: &str| {
        let ts: Vec<f64> = trace
            .events
            .iter()
            .filter(|e| e.stage == stage)
            .map(|e| e.t)
            .collect();
        match (ts.first(), ts.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    };
    let object_displacement = displacement(trace, sd.thumb, start.t, end.t);
    let truth: Option<GroundTruth> = match trace
        .events
        .iter()
        .find(|e| e.stage == "explore" && e.kind == "ground_truth")
    {
        Some(e) => {
            let g: GroundTruth = serde_json::from_value(e.data.clone()).map_err(|x| {
                Error::invalid_found(src, "/events ground_truth data", "normals and mu", x)
            })?;
            g.validate(src, n)?;
            Some(g)
        }
        None => None,
    };
    let errors = truth.as_ref().map(|g| g.errors(&fingers, mu));
    let q = frame.rotation.quaternion();
    let model = ContactModel {
        version: CONTACT_MODEL_VERSION,
        object: sd.object,
        hand: HandInfo {
            fingers: sd.fingers,
            thumb: sd.thumb,
        },
        object_frame: FramePose {
            position: arr(&frame.translation.vector),
            orientation: [q.i, q.j, q.k, q.w],
        },
        fingers,
        mu,
        mu_rule: "median".into(),
        params: ModelParams {
            slip_threshold: p.slip_threshold,
            settle_s: p.settle_s,
            mode: sd.mode,
            search_steps: sd.search_steps,
            alpha_rule: if p.sensed_friction {
                "sensed-median".into()
            } else {
                "commanded-min".into()
            },
        },
        duration: Durations {
            total_s: end.t - start.t,
            stage1_s: stage_span("stage1"),
            stage2_s: stage_span("stage2"),
            probe_s: stage_span("probe"),
        },
        trials: n_trials,
        object_displacement,
        ground_truth: truth,
        errors,
    };
    model.validate(src)?;
    Ok(model)
}

/// The overall friction coefficient of a uniform surface from the per-finger estimates: their median (the
/// lower middle one for an even count).
///
/// Each finger's `tan(alpha_mu)` would be an upper bound of the true mu up to the search resolution if every
/// detected slip were a true one. On the simulator they are not always: when the object moves, or a regrasp
/// leaves a finger off its point, a finger is judged slipping at a force well inside the cone, and its
/// estimate falls far below the truth (0.03 against 0.55 was seen on obj1). The minimum takes such an outlier
/// and leaves the grasp optimisation infeasible; the median of the searched fingers is robust to one outlier,
/// and the lower middle keeps it on the conservative side. `None` if no finger was searched.
pub fn overall_mu(fingers: &[FingerModel]) -> Option<f64> {
    let mus: Vec<f64> = fingers.iter().filter_map(|f| f.mu).collect();
    math::median_lower(&mus)
}

fn marker_iso(m: &MarkerSample) -> Isometry3<f64> {
    let q = m.orientation;
    Isometry3::from_parts(
        Translation3::new(m.position[0], m.position[1], m.position[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2])),
    )
}

/// Object displacement relative to its pose at `t0`, from the marker if there is one, else the thumb tip.
fn displacement(trace: &Trace, thumb: usize, t0: f64, t1: f64) -> Displacement {
    let ms: Vec<&MarkerSample> = trace
        .markers
        .iter()
        .filter(|m| m.t >= t0 && m.t <= t1)
        .collect();
    if let Some(first) = ms.first() {
        let x0 = marker_iso(first);
        let mut max_m: f64 = 0.0;
        let mut max_r: f64 = 0.0;
        let mut last = 0.0;
        for m in &ms {
            let x = marker_iso(m);
            last = (x.translation.vector - x0.translation.vector).norm();
            max_m = max_m.max(last);
            max_r = max_r.max(x0.rotation.angle_to(&x.rotation));
        }
        return Displacement {
            max_m,
            final_m: last,
            max_rotation_rad: max_r,
            source: "marker".into(),
        };
    }
    let ts: Vec<&TipSample> = trace
        .tips
        .iter()
        .filter(|s| s.t >= t0 && s.t <= t1)
        .collect();
    let p0 = ts
        .first()
        .map(|s| pt(&s.position[thumb]))
        .unwrap_or_else(Point3::origin);
    let d: Vec<f64> = ts
        .iter()
        .map(|s| (pt(&s.position[thumb]) - p0).norm())
        .collect();
    Displacement {
        max_m: d.iter().copied().fold(0.0, f64::max),
        final_m: d.last().copied().unwrap_or(0.0),
        max_rotation_rad: 0.0,
        source: "thumb".into(),
    }
}
