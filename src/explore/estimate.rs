//! The one pure function that turns an exploration's observation stream into its contact model
//! ([`estimate`]), and its re-application to a recorded stream ([`reestimate_trace`]). The online procedure
//! makes its slip decisions with the same per-reading test ([`super::reading_slips`]) and builds its model
//! with [`estimate`], so re-estimating from the log at the same threshold reproduces the online model exactly.

use super::math;
use super::model::*;
use super::params::FrictionRule;
use super::trace::{
    arr, is_reference, pt, reading_slips, refined_slip, sensed_force_sum, sensed_slip_angle,
    slide_start_angle, slip_normal, v3, Event, Fingertips, JudgeParams, Pose, Slip, SlipChecks,
    StartData, Trace,
};
use crate::error::{Error, Result};
use crate::log::msg::{EventKind, Stage};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

/// A force trial as the events describe it.
#[derive(Debug, Clone)]
struct Trial {
    stage: Stage,
    t_start: f64,
    t_end: f64,
    searched: Vec<usize>,
    /// The fingers whose rigid motion is the slip reference (the thumb in logs without `anchors`).
    anchors: Vec<usize>,
    /// Slips confirmed against the fingers still holding ([`reading_slips`]; false when absent).
    holding: bool,
    /// Apparent slips that an anchor's own slip explains are not slips ([`super::trace::anchor_slip`];
    /// false when absent).
    anchor_check: bool,
    /// Slip vectors refined over the slide ([`refined_slip`]; false when absent).
    refine: bool,
    /// Slips must go along the force ([`coulomb_consistent`]; false when absent).
    coulomb: bool,
    directions: Vec<Vector3<f64>>,
    /// Time of the online slip event of each finger in this trial (its force was changed then).
    stops: Vec<Option<f64>>,
    /// Ended by the motion guard (`trial_end` `reason` `object_moved`).
    guarded: bool,
    /// Ended early for a reason (`trial_end` `reason`: `object_moved`, `lost_touch`).
    cut: bool,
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

/// Overrides of a re-estimation; `None` keeps what the recorded exploration used.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReestimateParams {
    /// Slip threshold a_slip (m).
    pub slip_threshold: Option<f64>,
    /// The friction rule of the cone angles.
    pub friction: Option<FrictionRule>,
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
    let (_, sd) = start_data(trace, src)?;
    let jp = JudgeParams {
        slip_threshold: params
            .slip_threshold
            .or(sd.slip_threshold)
            .unwrap_or(super::math::DEFAULT_SLIP_THRESHOLD),
        settle_s: sd.settle_s.unwrap_or(0.0),
        friction: params
            .friction
            .or(sd.friction_rule)
            .or(sd.sensed_friction.map(|s| {
                if s {
                    FrictionRule::Sensed
                } else {
                    FrictionRule::Commanded
                }
            }))
            .unwrap_or(FrictionRule::Commanded),
        sensed_normal: sd.sensed_normal.unwrap_or(false),
    };
    estimate(trace, &jp, src)
}

/// The `explore` `start` event and what it carries.
fn start_data<'t>(trace: &'t Trace, src: &str) -> Result<(&'t Event, StartData)> {
    let start = trace
        .events
        .iter()
        .find(|e| e.stage == Stage::Explore && e.kind == EventKind::Start)
        .ok_or_else(|| field_err(src, "/events", "an `explore` `start` event"))?;
    let sd: StartData = serde_json::from_value(start.data.clone()).map_err(|e| {
        Error::invalid_found(
            src,
            "/events explore start data",
            "fingers, thumb, object, mode, search_steps",
            e,
        )
    })?;
    Ok((start, sd))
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
    let (start, sd) = start_data(trace, src)?;
    let n = sd.fingers.len();
    if n < 2 || sd.thumb >= n {
        return Err(Error::invalid_found(
            src,
            "/events explore start data",
            "at least 2 fingers and a thumb index among them",
            format!("{n} fingers, thumb {}", sd.thumb),
        ));
    }
    let end = check_stream(trace, src, n)?;
    let trials = parse_trials(trace, src, n, sd.thumb)?;
    let Some(first_stage1) = trials.iter().find(|t| t.stage == Stage::Stage1) else {
        return Err(Error::invalid_found(
            src,
            "/events",
            "at least one `stage1` trial",
            0,
        ));
    };
    let judged: Vec<Judged> = trials
        .iter()
        .map(|tr| judge_trial(trace, tr, p, n))
        .collect();
    let judgement = Judgement {
        trace,
        trials: &trials,
        judged: &judged,
        p,
    };
    // initial contacts: the first reading at or after the start event
    let first = trace
        .tips
        .iter()
        .find(|s| s.t >= start.t)
        .ok_or_else(|| field_err(src, "/hand/tips", "readings after the start event"))?;
    let init: Vec<Point3<f64>> = first.position.iter().map(pt).collect();
    let frame = crate::frame::virtual_frame(&init, crate::frame::Centre::MidRange)?;
    let inv = frame.inverse();
    let fingers: Vec<FingerModel> = (0..n)
        .map(|i| {
            judgement.finger(
                i,
                first_stage1.directions[i],
                &sd.fingers[i],
                &init[i],
                &inv,
            )
        })
        .collect();
    let mu = overall_mu(&fingers);
    let mu_lower_bound = fingers
        .iter()
        .filter_map(|f| f.mu_lower_bound)
        .reduce(f64::max);
    let truth = ground_truth(trace, src, n)?;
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
        mu_lower_bound,
        params: ModelParams {
            slip_threshold: p.slip_threshold,
            settle_s: p.settle_s,
            mode: sd.mode,
            search_steps: sd.search_steps,
            alpha_rule: p.friction.alpha_rule().into(),
            normal_rule: if p.sensed_normal {
                "sensed".into()
            } else {
                "commanded".into()
            },
        },
        duration: Durations {
            total_s: end.t - start.t,
            stage1_s: stage_span(trace, Stage::Stage1),
            stage2_s: stage_span(trace, Stage::Stage2),
            probe_s: stage_span(trace, Stage::Probe),
        },
        trials: trials.len(),
        object_displacement: displacement(trace, sd.thumb, start.t, end.t),
        ground_truth: truth,
        errors,
    };
    model.validate(src)?;
    Ok(model)
}

/// Checks the stream against the start event's `n` fingers: not aborted, ended, readings of `n` fingers
/// with finite positions. Returns the `explore` `end` event.
fn check_stream<'t>(trace: &'t Trace, src: &str, n: usize) -> Result<&'t Event> {
    if let Some(a) = trace.events.iter().find(|e| e.kind == EventKind::Abort) {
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
        .find(|e| e.stage == Stage::Explore && e.kind == EventKind::End)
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
    Ok(end)
}

/// The force trials the events describe (`trial_start` .. `trial_end`), in order; `thumb` is the anchor of
/// logs without `anchors`.
fn parse_trials(trace: &Trace, src: &str, n: usize, thumb: usize) -> Result<Vec<Trial>> {
    let mut trials: Vec<Trial> = vec![];
    for (k, e) in trace.events.iter().enumerate() {
        if e.kind != EventKind::TrialStart {
            continue;
        }
        let field = format!("/events[{k}] trial_start data");
        let searched: Vec<usize> = e
            .data
            .get("searched")
            .and_then(|v| serde_json::from_value(v.clone()).ok())
            .ok_or_else(|| field_err(src, &field, "`searched`: finger indices"))?;
        let anchors: Vec<usize> = match e.data.get("anchors") {
            None => vec![thumb],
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
            .find(|x| x.kind == EventKind::TrialEnd)
            .ok_or_else(|| field_err(src, &field, "a matching `trial_end` event"))?;
        let t_end = end_event.t;
        let reason = end_event.data.get("reason").and_then(|v| v.as_str());
        let guarded = reason == Some("object_moved");
        let cut = reason.is_some();
        let mut stops = vec![None; n];
        for x in trace.events[k + 1..]
            .iter()
            .take_while(|x| x.kind != EventKind::TrialEnd)
        {
            if x.kind == EventKind::Slip {
                if let Some(i) = x.finger.filter(|&i| i < n) {
                    stops[i].get_or_insert(x.t);
                }
            }
        }
        // boolean event fields, absent in older logs: false
        let flag = |k: &str| e.data.get(k).and_then(|v| v.as_bool()).unwrap_or(false);
        trials.push(Trial {
            stage: e.stage,
            t_start: e.t,
            t_end,
            searched,
            anchors,
            holding: flag("holding"),
            anchor_check: flag("anchor_check"),
            refine: flag("refine"),
            coulomb: flag("coulomb"),
            directions,
            stops,
            guarded,
            cut,
            repeat_guarded: flag("repeat_guarded"),
            repeat: flag("repeat"),
        });
    }
    Ok(trials)
}

/// One trial's judged slips: (slip vector, detection time) per finger, and the reference reading's time.
type Judged = (Vec<Option<(Vector3<f64>, f64)>>, f64);

/// A trial's slips, replayed reading by reading as online (eq. 5 with the trial's reference, anchors and
/// checks), each slip vector refined over the slide where the trial did so.
fn judge_trial(trace: &Trace, tr: &Trial, p: &JudgeParams, n: usize) -> Judged {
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
            &slipped,
            &judged,
            p.slip_threshold,
            &SlipChecks {
                holding: tr.holding,
                anchor: tr.anchor_check,
                coulomb: tr.coulomb.then_some(tr.directions.as_slice()),
            },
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
}

/// A stream's trials with their judged slips: what each finger's model is read from.
struct Judgement<'a> {
    trace: &'a Trace,
    trials: &'a [Trial],
    judged: &'a [Judged],
    p: &'a JudgeParams,
}

impl Judgement<'_> {
    /// Finger `i`'s slip in trial `k`: (slip vector, detection time, reference time).
    fn at(&self, k: usize, i: usize) -> Option<(Vector3<f64>, f64, f64)> {
        let (slips, t_ref) = &self.judged[k];
        slips[i].map(|(d, t)| (d, t, *t_ref))
    }

    /// The trials of `stage` that searched finger `i`, with their indices, in order.
    fn searching<'s>(
        &'s self,
        stage: Stage,
        i: usize,
    ) -> impl Iterator<Item = (usize, &'s Trial)> + 's {
        self.trials
            .iter()
            .enumerate()
            .filter(move |(_, t)| t.stage == stage && t.searched.contains(&i))
    }

    /// Finger `i`'s model. Stage 1 (one trial, or rounds): its first slip gives its normal (eq. 2). A finger
    /// that did not slip: the first probe that slipped gives it; else it keeps its centre-bound direction
    /// `f_c`. A finger with a normal from a slip then gets its stage-2 history and cone angle
    /// ([`Judgement::cone`]).
    fn finger(
        &self,
        i: usize,
        f_c: Vector3<f64>,
        name: &str,
        init: &Point3<f64>,
        inv: &Isometry3<f64>,
    ) -> FingerModel {
        let normal_of = |k: usize, tr: &Trial| {
            let slip = self.at(k, i).map(|(d, t, t_ref)| Slip { d, t, t_ref });
            slip_normal(
                &self.trace.tips,
                i,
                &tr.directions[i],
                slip,
                self.p.sensed_normal,
            )
        };
        // a stage-1 slip whose normal a recovery refuted is taken back, as online (`Explorer::stage1`)
        let outcome = self
            .searching(Stage::Stage1, i)
            .find_map(|(k, tr)| normal_of(k, tr))
            .filter(|_| !refuted_in_stage1(self.trace, i));
        let slipped = outcome.is_some();
        let probe = if slipped {
            None
        } else {
            self.searching(Stage::Probe, i)
                .find_map(|(k, tr)| normal_of(k, tr).map(|(d, nrm)| (tr.directions[i], d, nrm)))
        };
        let (normal, search_ref) = match (outcome, probe) {
            (Some(o), _) => (o.1, f_c),
            (None, Some((dir, _, nrm))) => (nrm, dir),
            (None, None) => (f_c, f_c),
        };
        let (search, alpha_mu) = if slipped || probe.is_some() {
            self.cone(i, &normal, &search_ref, slipped)
        } else {
            (vec![], None)
        };
        // the cone edge not measured: the forces it held under bound the cone from below (its stage-1,
        // probe and stage-2 trials it did not slip in). The sensed force, not the command: a finger that
        // is not a pure force source can hold a command beyond its cone while the contact force stays
        // inside it (held at 55 deg commanded on a 38 deg cone, prism-021 of the benchmark suite), and
        // the contact force of a contact that holds is inside the cone whatever was commanded.
        let mu_lower_bound = if alpha_mu.is_none() {
            // a trial cut short (the object moved, a finger lost touch) did not show that it held, nor does
            // a guarded trial's outcome that its repeat decides
            let held_in = |k: usize, tr: &Trial| {
                !tr.cut
                    && self.at(k, i).is_none()
                    && !(tr.guarded && tr.repeat_guarded && !tr.repeat)
            };
            let held: Vec<Vector3<f64>> = self
                .searching(Stage::Stage1, i)
                .chain(self.searching(Stage::Probe, i))
                .chain(self.searching(Stage::Stage2, i))
                .filter(|(k, tr)| held_in(*k, tr))
                .filter_map(|(k, tr)| {
                    sensed_force_sum(&self.trace.tips, i, self.judged[k].1, tr.t_end)
                })
                .collect();
            let mut half: f64 = 0.0;
            for (a, da) in held.iter().enumerate() {
                for db in &held[a + 1..] {
                    half = half.max(math::angle_between(da, db) / 2.0);
                }
            }
            (half > 0.0 && half < std::f64::consts::FRAC_PI_2).then(|| half.tan())
        } else {
            None
        };
        FingerModel {
            name: name.to_string(),
            contact_object: arr(&(inv * init).coords),
            contact_palm: arr(&init.coords),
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
            mu_lower_bound,
        }
    }

    /// Finger `i`'s stage-2 history, `(angle(commanded direction, normal), slipped, sensed angle)` per
    /// trial, and its cone angle: the lower median of the sensed angles (`sensed_friction`), else the
    /// smallest slipping angle with the search reference's included (Alg. 2). `slipped_stage1`: the finger
    /// slipped in stage 1 (its stage-1 angle counts even without stage-2 trials).
    fn cone(
        &self,
        i: usize,
        normal: &Vector3<f64>,
        search_ref: &Vector3<f64>,
        slipped_stage1: bool,
    ) -> (Vec<SearchStep>, Option<f64>) {
        let mut search = vec![];
        for (k, tr) in self.searching(Stage::Stage2, i) {
            let at = self.at(k, i);
            let slipped = at.is_some();
            // a guarded trial's fingers that had not slipped are repeated: void here
            if tr.guarded && tr.repeat_guarded && !tr.repeat && !slipped {
                continue;
            }
            let angle = math::angle_between(&tr.directions[i], normal);
            let tips = &self.trace.tips;
            let sensed_angle = at.and_then(|(_, t_slip, t_ref)| match self.p.friction {
                FrictionRule::SensedStart => slide_start_angle(
                    tips,
                    i,
                    &tr.anchors,
                    (t_ref, t_slip),
                    normal,
                    self.p.slip_threshold,
                ),
                _ => sensed_slip_angle(tips, i, t_ref, t_slip, normal),
            });
            search.push(SearchStep {
                angle,
                slipped,
                sensed_angle,
            });
        }
        let h: Vec<(f64, bool)> = search.iter().map(|s| (s.angle, s.slipped)).collect();
        let sensed: Vec<f64> = search.iter().filter_map(|s| s.sensed_angle).collect();
        // The sensed rule measures the cone on stage-2 slides; a finger without one has no measured cone
        // edge. Its stage-1 or probe angle `theta_0` only bounds the cone from above (and is the angle to a
        // normal estimated from that same slide): taking it as the estimate made values up (a probe tilted
        // 60 deg gave mu 1.7 on a surface of 0.35), so the finger is unidentified and gets the bound of the
        // directions it held (`Judgement::finger`). The commanded rule (the paper's) keeps `theta_0`.
        let a = if self.p.friction.sensed() {
            math::median_lower(&sensed)
        } else {
            Some(math::min_slip_angle(
                math::angle_between(search_ref, normal),
                &h,
            ))
        };
        // a probe's tilt can reach the cone's complement; no cone angle at or beyond pi/2; a probed
        // finger that was not searched (the thumb) has a normal but no cone estimate
        let alpha_mu = a
            .filter(|a| *a < std::f64::consts::FRAC_PI_2 && (slipped_stage1 || !search.is_empty()));
        (search, alpha_mu)
    }
}

/// Finger `i`'s stage-1 normal estimate was refuted: a stage-1 recovery of it tried the normal and touched
/// along another direction (`regrasp_end` with `tried` holding `normal` and `approach` not `normal`).
fn refuted_in_stage1(trace: &Trace, i: usize) -> bool {
    trace.events.iter().any(|e| {
        e.stage == Stage::Stage1
            && e.kind == EventKind::RegraspEnd
            && e.finger == Some(i)
            && e.data.get("approach").and_then(|a| a.as_str()) != Some("normal")
            && e.data
                .get("tried")
                .and_then(|t| t.as_array())
                .is_some_and(|t| t.iter().any(|x| x.as_str() == Some("normal")))
    })
}

/// The time from a stage's first event to its last (s), 0 without events.
fn stage_span(trace: &Trace, stage: Stage) -> f64 {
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
}

/// The ground truth the stream recorded (a simulator's), validated for `n` fingers.
fn ground_truth(trace: &Trace, src: &str, n: usize) -> Result<Option<GroundTruth>> {
    match trace
        .events
        .iter()
        .find(|e| e.stage == Stage::Explore && e.kind == EventKind::GroundTruth)
    {
        Some(e) => {
            let g: GroundTruth = serde_json::from_value(e.data.clone()).map_err(|x| {
                Error::invalid_found(src, "/events ground_truth data", "normals and mu", x)
            })?;
            g.validate(src, n)?;
            Ok(Some(g))
        }
        None => Ok(None),
    }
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

fn marker_iso(m: &Pose) -> Isometry3<f64> {
    let q = m.orientation;
    Isometry3::from_parts(
        Translation3::new(m.position[0], m.position[1], m.position[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2])),
    )
}

/// Object displacement relative to its pose at `t0`, from the marker if there is one, else the thumb tip.
fn displacement(trace: &Trace, thumb: usize, t0: f64, t1: f64) -> Displacement {
    let ms: Vec<&Pose> = trace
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
    let ts: Vec<&Fingertips> = trace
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
