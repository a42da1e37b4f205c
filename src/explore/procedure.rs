//! The exploration procedure (Alg. 1-2) driving any [`Hand`]: the explorer's state, its tick (command, step,
//! record, safety checks), the balanced forces of eq. 6, and the order of the stages ([`super::stage1`],
//! [`super::probe`], [`super::stage2`], with [`super::trial`] and [`super::regrasp`] between them).

use super::estimate::estimate;
use super::math;
use super::model::{ContactModel, GroundTruth};
use super::params::{ExploreParams, NormalRule, SlipReference, Stage1Mode, TorqueWeight};
use super::trace::*;
use crate::error::{Error, Result};
use crate::hand::{Command, Hand, HandSensors, Observation};
use crate::log::msg::{EventKind, Stage};
use nalgebra::{Point3, Vector3};
use serde_json::json;

/// A progress report: one per stage (and per stage-2 trial).
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// The stage reporting.
    pub stage: Stage,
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

pub(super) struct Explorer<'a, H: Hand + ?Sized> {
    pub(super) hand: &'a mut H,
    pub(super) p: &'a ExploreParams,
    pub(super) trace: &'a mut Trace,
    pub(super) progress: &'a mut dyn FnMut(&Progress),
    pub(super) n: usize,
    pub(super) thumb: usize,
    pub(super) obs: Observation,
    pub(super) sample: Fingertips,
    pub(super) init: Vec<Point3<f64>>,
    pub(super) marker0: Option<nalgebra::Isometry3<f64>>,
    pub(super) thumb0: Point3<f64>,
    pub(super) lost_since: Vec<Option<f64>>,
    /// Each finger's normal estimate once it has one (from a stage-1 slip or a probe).
    pub(super) normals: Vec<Option<Vector3<f64>>>,
    /// The next trial repeats a guarded one (event field `repeat`).
    pub(super) repeat: bool,
    /// The last trial was ended by the motion guard.
    pub(super) guarded: bool,
    /// The fingers that lost touch (beyond `safety.touch_grace_s`) and await recovery, in the order they
    /// lost it ([`Self::recover`]).
    pub(super) lost: Vec<usize>,
    /// The finger being recovered: its lack of touch is not a stop while it re-approaches.
    pub(super) recovering: Option<usize>,
    /// Fingers whose normal estimate a recovery refuted: pressing along it they lost touch, and along it
    /// they did not find the surface again, along their centre-bound direction they did. Set by stage-1
    /// recoveries only; stage 1 takes the slip back ([`Self::stage1`]).
    pub(super) refuted: Vec<bool>,
}

fn sample_of(o: &Observation) -> Fingertips {
    Fingertips {
        t: o.t,
        position: o.tips.iter().map(|p| arr(&p.coords)).collect(),
        force: o.forces.iter().map(arr).collect(),
        touch: o.touch.clone(),
    }
}

/// Runs the whole exploration (stage 1 then stage 2) on `hand`, which must already hold the object with
/// every finger in touch. `object` names the object in the model; the hand's ground truth at the start, where
/// it knows it (a simulator: [`HandSensors::true_contact_normals`], [`HandSensors::true_mu`]), is recorded
/// and the model's errors computed against it. `trace` receives every observation, command and
/// event, also when the exploration fails (so the log of a failed run can be written); the model is
/// returned only on success.
pub fn explore_into<H: Hand + ?Sized>(
    hand: &mut H,
    params: &ExploreParams,
    object: &str,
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
    // A light contact's touch flag can drop for a reading or two (the force sensor's noise about the touch
    // threshold): the exploration waits, holding the hand's grasp, up to `safety.touch_grace_s` (the
    // grace a touch loss gets during the trials) for every finger to touch.
    let mut obs = hand.observe();
    let t_wait = obs.t;
    while obs.touch.iter().any(|t| !t) && obs.t - t_wait < params.safety.touch_grace_s {
        if !hand.advance()? {
            break;
        }
        obs = hand.observe();
    }
    let truth = ground_truth_of(&*hand);
    if let Some(g) = &truth {
        g.validate("ground truth", n)?;
    }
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
            "exploration needs every finger in touch at the start; {} is not (after {:.3} s)",
            layout.fingers[i],
            obs.t - t_wait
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
        lost: vec![],
        recovering: None,
        refuted: vec![false; n],
        sample,
        obs,
        hand,
        p: params,
        trace,
        progress,
    };
    ex.record_obs();
    ex.event(
        Stage::Explore,
        EventKind::Start,
        None,
        serde_json::to_value(StartData {
            object: object.to_string(),
            fingers: layout.fingers.clone(),
            thumb,
            mode: params.stage2.mode.name().into(),
            search_steps: params.stage2.search_steps,
            slip_threshold: Some(params.slip.threshold),
            settle_s: Some(params.slip.settle_s),
            sensed_friction: Some(params.slip.friction_rule.sensed()),
            friction_rule: Some(params.slip.friction_rule),
            sensed_normal: Some(params.slip.normal_rule == NormalRule::Sensed),
            stage1_rounds: Some(params.stage1.mode == Stage1Mode::Rounds),
            rigid_reference: Some(params.slip.reference == SlipReference::Anchors),
            probe: Some(params.probes.fingers.any()),
        })
        .map_err(|e| Error::failed(format!("start event: {e}")))?,
    );
    if let Some(g) = &truth {
        ex.event(
            Stage::Explore,
            EventKind::GroundTruth,
            None,
            serde_json::to_value(g).map_err(|e| Error::failed(format!("truth event: {e}")))?,
        );
    }
    let r = ex.run();
    if let Err(e) = &r {
        let reason = e.to_string();
        ex.event(
            Stage::Explore,
            EventKind::Abort,
            None,
            json!({ "reason": reason }),
        );
        return Err(Error::failed(format!("exploration stopped: {reason}")));
    }
    ex.event(Stage::Explore, EventKind::End, None, json!({}));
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
        stage: Stage::Explore,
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
    progress: &mut dyn FnMut(&Progress),
) -> Result<Exploration> {
    let mut trace = Trace::default();
    let model = explore_into(hand, params, object, &mut trace, progress)?;
    Ok(Exploration { model, trace })
}

/// The hand's ground truth at the contacts, where it knows it: inward unit normals and mu.
fn ground_truth_of<H: HandSensors + ?Sized>(hand: &H) -> Option<GroundTruth> {
    let normals = hand
        .true_contact_normals()?
        .into_iter()
        .collect::<Option<Vec<_>>>()?;
    let mu = hand.true_mu()?;
    Some(GroundTruth {
        normals: normals
            .iter()
            .map(|n| {
                let n = -n.normalize();
                [n.x, n.y, n.z]
            })
            .collect(),
        mu,
    })
}

/// The virtual frame origin (eq. 1, mid-range) of the contacts: the target of the centre-bound forces and
/// the reference point of the balanced wrench. The origin alone, without the frame's orientation: two
/// contacts at one point (two tips on either side of one convex edge) leave the orientation undefined but
/// not the centre.
pub(super) fn centre_of(tips: &[Point3<f64>]) -> Result<Point3<f64>> {
    crate::frame::origin(tips, crate::frame::Centre::MidRange)
}

/// Per finger: (slipped in stage 1, a probe slipped, stage-2 slip outcomes).
pub(super) type Online = Vec<(bool, bool, Vec<bool>)>;

/// What the stages have found so far, per finger.
pub(super) struct Findings {
    /// Centre-bound directions toward the virtual frame origin (Alg. 1).
    pub(super) f_c: Vec<Vector3<f64>>,
    /// Normal estimates: `f_c` until a stage-1 slip or a probe gives one (eq. 2).
    pub(super) normals: Vec<Vector3<f64>>,
    /// Slipped in stage 1.
    pub(super) slip1: Vec<bool>,
    /// A probe slipped.
    pub(super) probed: Vec<bool>,
    /// Searched before the probes (cone first).
    pub(super) searched_first: Vec<bool>,
    /// Reference direction of each finger's stage-2 search: `f_c`, or the probe direction that slipped.
    pub(super) search_ref: Vec<Vector3<f64>>,
    /// The online decisions.
    pub(super) online: Online,
    /// Index of the next stage-2 trial.
    pub(super) index2: usize,
}

impl<H: Hand + ?Sized> Explorer<'_, H> {
    pub(super) fn event(
        &mut self,
        stage: Stage,
        kind: EventKind,
        finger: Option<usize>,
        data: serde_json::Value,
    ) {
        self.trace.events.push(Event {
            t: self.obs.t,
            stage,
            kind,
            finger,
            data,
        });
    }

    pub(super) fn say(&mut self, stage: Stage, message: String) {
        (self.progress)(&Progress { stage, message });
    }

    pub(super) fn record_obs(&mut self) {
        self.trace.tips.push(self.sample.clone());
        if let Some(m) = &self.obs.marker {
            let q = m.rotation.quaternion();
            self.trace.markers.push(Pose {
                t: self.obs.t,
                position: arr(&m.translation.vector),
                orientation: [q.i, q.j, q.k, q.w],
            });
        }
    }

    /// Commands, advances one period, observes, records and checks safety.
    pub(super) fn step(&mut self, cmd: &Command, status: &str) -> Result<()> {
        let forces = cmd
            .tip_forces
            .clone()
            .unwrap_or_else(|| vec![Vector3::zeros(); self.n]);
        self.trace.commands.push(TipCommand {
            t: self.obs.t,
            force: forces.iter().map(arr).collect(),
            status: status.into(),
            solve_time_s: 0.0,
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

    pub(super) fn safety(&mut self) -> Result<()> {
        let t = self.obs.t;
        for i in 0..self.n {
            if self.obs.touch[i] {
                self.lost_since[i] = None;
            } else {
                let since = *self.lost_since[i].get_or_insert(t);
                if self.recovering == Some(i) || self.lost.contains(&i) {
                    continue;
                }
                if t - since >= self.p.safety.touch_grace_s {
                    // with recovery, the phase under way ends and the finger re-approaches
                    // (`recover`), one finger after the other; a finger that loses touch while another
                    // re-approaches waits for its turn
                    if self.p.safety.recover_timeout_s.is_some() {
                        self.lost.push(i);
                        continue;
                    }
                    return Err(Error::failed(format!(
                        "finger {} lost touch at t = {since:.3} s",
                        self.hand.layout().fingers[i]
                    )));
                }
            }
        }
        let moved = self.object_drift();
        if moved > self.p.safety.max_object_displacement {
            return Err(Error::failed(format!(
                "the object moved {:.1} mm (limit {:.1} mm) at t = {t:.3} s",
                moved * 1e3,
                self.p.safety.max_object_displacement * 1e3
            )));
        }
        Ok(())
    }

    /// How far the object is from its start pose (m): the marker's translation, the thumb's contact
    /// without a marker.
    pub(super) fn object_drift(&self) -> f64 {
        self.object_drift_vector().norm()
    }

    /// The object's translation since the start (m, palm frame): the marker's, or the thumb contact's
    /// without a marker.
    pub(super) fn object_drift_vector(&self) -> Vector3<f64> {
        match (&self.marker0, &self.obs.marker) {
            (Some(m0), Some(m)) => m.translation.vector - m0.translation.vector,
            _ => self.obs.tips[self.thumb] - self.thumb0,
        }
    }

    /// The outcome of finger `i`'s slip `slip` under the command `commanded`: `(slip vector, normal of
    /// eq. 2)` by `slip.normal_rule` ([`slip_normal`]), from the trace as [`estimate`] reads it.
    pub(super) fn slip_normal(
        &self,
        i: usize,
        commanded: &Vector3<f64>,
        slip: Option<Slip>,
    ) -> Option<(Vector3<f64>, Vector3<f64>)> {
        slip_normal(
            &self.trace.tips,
            i,
            commanded,
            slip,
            self.p.slip.normal_rule == NormalRule::Sensed,
        )
    }

    /// True when `dir` is finger `i`'s normal estimate (it presses along it).
    pub(super) fn along_normal(&self, i: usize, dir: &Vector3<f64>) -> bool {
        self.normals[i].is_some_and(|n| math::angle_between(&n, dir) < 1e-9)
    }

    /// Balanced forces (eq. 6) along `dirs`; a finger flagged in `low` (pressing along its normal) has
    /// the lower bound `balance.force_min_normal` instead of `balance.force_min`.
    pub(super) fn balanced(
        &self,
        dirs: &[Vector3<f64>],
        low: &[bool],
    ) -> Result<Vec<Vector3<f64>>> {
        let c = centre_of(&self.obs.tips)?;
        let mut rel: Vec<Vector3<f64>> = self.obs.tips.iter().map(|p| p - c).collect();
        if self.p.balance.torque == TorqueWeight::LeverArm {
            // the torque in units of force at the contacts' mean lever arm (see `balance.torque`)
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
                    self.p
                        .balance
                        .force_min_normal
                        .min(self.p.balance.force_min)
                } else {
                    self.p.balance.force_min
                }
            })
            .collect();
        if lows.iter().all(|&l| l == self.p.balance.force_min) {
            let b = crate::grasp::balance(
                dirs,
                &rel,
                self.p.balance.force_min,
                self.p.balance.force_max,
            )?;
            return Ok(b.forces);
        }
        math::balance_bounded(dirs, &rel, &lows, self.p.balance.force_max)
            .ok_or_else(|| Error::failed("internal: force balancing failed"))
    }

    /// The whole procedure: stage 1, then (extensions) the cone of the stage-1 slippers and the probes, then
    /// stage 2. Returns the online decisions, checked against the estimate afterwards.
    pub(super) fn run(&mut self) -> Result<Online> {
        let mut fd = self.stage1()?;
        // Cone first (extension): search the stage-1 slippers before the probes, so the probes can be
        // tilted just past the measured cone instead of by the (larger) stage-1 slip angle.
        let cone_first = self.p.cone_first();
        if cone_first {
            self.search_stage1_slippers(&mut fd)?;
        }
        if self.p.probes.fingers.any() {
            self.probes(&mut fd, cone_first)?;
        }
        self.stage2(&mut fd)?;
        Ok(fd.online)
    }
}

/// The names of fingers `v` for a progress line, `none` when empty.
pub(super) fn finger_list(names: &[String], v: &[usize]) -> String {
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
    use super::centre_of;
    use nalgebra::Point3;

    /// The centre is the virtual frame's origin, and stays defined when two contacts coincide (two tips on
    /// either side of one convex edge), where the frame's orientation is not.
    #[test]
    fn centre_of_is_the_frame_origin_and_survives_coincident_contacts() {
        let tips = [
            Point3::new(0.03, 0.04, 0.10),
            Point3::new(0.03, 0.0, 0.11),
            Point3::new(0.03, -0.04, 0.10),
            Point3::new(-0.04, 0.0, 0.09),
        ];
        let f = crate::frame::virtual_frame(&tips, crate::frame::Centre::MidRange).unwrap();
        assert_eq!(centre_of(&tips).unwrap().coords, f.translation.vector);
        let mut same = tips;
        same[2] = same[1] + nalgebra::Vector3::new(3e-5, 0.0, 0.0);
        assert!(crate::frame::virtual_frame(&same, crate::frame::Centre::MidRange).is_err());
        let c = centre_of(&same).unwrap();
        assert!(c.coords.iter().all(|x| x.is_finite()));
        assert!((c - Point3::new(-0.005, 0.02, 0.10)).norm() < 0.02);
        same[0].x = f64::NAN;
        assert!(centre_of(&same).is_err());
        assert!(centre_of(&tips[..2]).is_err());
    }
}
