//! Regrasps between trials: the contacts are moved back, at a limited speed, to where the next trial starts
//! from, with balanced forces along the current normal estimates.

use super::math;
use super::params::RegraspTarget;
use super::procedure::Explorer;
use crate::error::{Error, Result};
use crate::hand::{Command, Hand};
use crate::log::msg::{EventKind, Stage};
use nalgebra::{Point3, Vector3};
use serde_json::json;

impl<H: Hand + ?Sized> Explorer<'_, H> {
    /// Position control back to the initial contacts, relative to the mean displacement of `refs` since
    /// the start (the thumb, which holds still, unless it was the finger moved), pressing along `dirs`
    /// with balanced forces.
    pub(super) fn regrasp(
        &mut self,
        stage: Stage,
        dirs: &[Vector3<f64>],
        refs: &[usize],
    ) -> Result<()> {
        let base = self.init.clone();
        if self.p.regrasp.target == RegraspTarget::InitialAbsolute {
            return self.regrasp_goals(stage, dirs, base, json!({}));
        }
        let drift = self.object_drift_vector();
        if self
            .p
            .regrasp
            .recentre_beyond
            .is_some_and(|d| drift.norm() > d)
        {
            self.say(
                stage,
                format!(
                    "the object is {:.1} mm from its start: the grasp carries it back",
                    drift.norm() * 1e3
                ),
            );
            // the grasp as it is, moved back by the object's drift: every contact keeps its place on the
            // object, so none is pulled off its face (as goals at the initial contacts' absolute positions
            // do to a contact that slid), and the contacts that hold carry the object back
            let goals = self.obs.tips.iter().map(|p| p - drift).collect();
            self.regrasp_goals(stage, dirs, goals, json!({ "recentre_m": drift.norm() }))?;
        }
        self.regrasp_to(stage, dirs, refs, &base)
    }

    /// The regrasp after a stage-2 trial of `searched`: back to the contacts before the trial (`before`,
    /// relative to `anchors`) when the thumb was searched or with `regrasp.target` = `before_trial`, else [`Self::regrasp`]
    /// relative to `refs`.
    pub(super) fn regrasp_after_trial(
        &mut self,
        searched: &[usize],
        press: &[Vector3<f64>],
        anchors: &[usize],
        refs: &[usize],
        before: &[Point3<f64>],
    ) -> Result<()> {
        if searched.contains(&self.thumb) || (self.p.regrasp.target == RegraspTarget::BeforeTrial) {
            self.regrasp_to(Stage::Stage2, press, anchors, before)
        } else {
            self.regrasp(Stage::Stage2, press, refs)
        }
    }

    /// [`Self::regrasp`] to the contacts `base` (moved by the mean displacement of `refs` since `base`).
    pub(super) fn regrasp_to(
        &mut self,
        stage: Stage,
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
        self.regrasp_goals(stage, dirs, goals, json!({}))
    }

    /// Position control of every contact to `goals` (rate-limited set points), pressing along `dirs` with
    /// balanced forces, until within `regrasp_tolerance` or `regrasp_timeout_s`. `data`: the start
    /// event's data.
    pub(super) fn regrasp_goals(
        &mut self,
        stage: Stage,
        dirs: &[Vector3<f64>],
        goals: Vec<Point3<f64>>,
        data: serde_json::Value,
    ) -> Result<()> {
        self.event(stage, EventKind::RegraspStart, None, data);
        let t0 = self.obs.t;
        let low: Vec<bool> = (0..self.n)
            .map(|i| self.along_normal(i, &dirs[i]))
            .collect();
        let forces = self.balanced(dirs, &low)?;
        // rate-limited set points, from where the contacts are to the goals
        let mut set = self.obs.tips.clone();
        let max_step = self.p.regrasp.speed * self.hand.layout().dt;
        let off = self.hand.tip_target_convention().offset();
        loop {
            let err = (0..self.n)
                .map(|i| (self.obs.tips[i] - goals[i]).norm())
                .fold(0.0, f64::max);
            let done = err <= self.p.regrasp.tolerance;
            let lost = !self.lost.is_empty();
            if done || lost || self.obs.t - t0 >= self.p.regrasp.timeout_s {
                self.event(
                    stage,
                    EventKind::RegraspEnd,
                    None,
                    json!({
                        "converged": done && !lost,
                        "max_error_m": err,
                        "errors_m": (0..self.n)
                            .map(|i| (self.obs.tips[i] - goals[i]).norm())
                            .collect::<Vec<_>>(),
                    }),
                );
                return self.recover(stage, dirs);
            }
            for (s, g) in set.iter_mut().zip(&goals) {
                step_toward(s, g, max_step);
            }
            let cmd = pressing(&forces, set.iter().zip(dirs).map(|(p, d)| (*p, d)), off);
            self.step(&cmd, "regrasp")?;
        }
    }
}

impl<H: Hand + ?Sized> Explorer<'_, H> {
    /// Recovery (extension, `safety.recover_timeout_s`) of the finger that lost touch, if one did: it re-approaches
    /// its surface along its normal estimate (its centre-bound direction where it has none): its set
    /// point goes back to its last touching point (it slid off there) and on along the normal toward
    /// `safety.max_object_displacement` beyond it, at `regrasp.speed`, pressing along
    /// that direction; the other contacts are held where they are with their balanced forces along `dirs`.
    /// Ends when the finger touches again; if it does not within `safety.recover_timeout_s`, the exploration
    /// stops. Events: `regrasp_start` / `regrasp_end` with the finger and `recover: true`.
    pub(super) fn recover(&mut self, stage: Stage, dirs: &[Vector3<f64>]) -> Result<()> {
        while !self.lost.is_empty() {
            let i = self.lost.remove(0);
            self.recover_finger(stage, dirs, i)?;
        }
        Ok(())
    }

    /// [`Self::recover`] of finger `i`: a re-approach along its normal estimate, then, if that does not
    /// bring touch back within `safety.recover_timeout_s`, one along its centre-bound direction (the way
    /// it closed on the object). The second is for a finger whose estimate is what lifted it off: the
    /// estimate of a slide that was the object turning under a single anchor is off by up to 90 deg (the
    /// force of eq. 2 nearly along the "slip"), and pressing along it slides the finger off its face (the
    /// benchmark suite's prism-007: its ring 66-71 deg off, its centre-bound direction 21-23 deg).
    fn recover_finger(&mut self, stage: Stage, dirs: &[Vector3<f64>], i: usize) -> Result<()> {
        let Some(timeout) = self.p.safety.recover_timeout_s else {
            return Ok(());
        };
        let name = self.hand.layout().fingers[i].clone();
        let since = self.lost_since[i].unwrap_or(self.obs.t);
        // the centre-bound direction, the way it closed on the object (the force it was given can point
        // out of the face: a probe tilted past the face lifts the finger off)
        let centre = super::procedure::centre_of(&self.init)?;
        let closing = (centre - self.init[i])
            .try_normalize(1e-9)
            .unwrap_or(dirs[i]);
        let mut approaches = vec![];
        if let Some(nrm) = self.normals[i] {
            approaches.push((Approach::Normal, nrm.normalize()));
        }
        if approaches
            .first()
            .is_none_or(|(_, a)| math::angle_between(a, &closing) > 1e-6)
        {
            approaches.push((Approach::CentreBound, closing));
        }
        let from = self
            .trace
            .tips
            .iter()
            .rev()
            .find(|s| s.touch.get(i).copied().unwrap_or(false))
            .map(|s| Point3::from(Vector3::from(s.position[i])))
            .unwrap_or(self.obs.tips[i]);
        self.event(
            stage,
            EventKind::RegraspStart,
            Some(i),
            json!({ "recover": true, "lost_at": since }),
        );
        let t0 = self.obs.t;
        let mut touched = None;
        let mut tried = vec![];
        for (how, approach) in &approaches {
            tried.push(*how);
            if self.reapproach(dirs, i, approach, &from, timeout)? {
                touched = Some(*how);
                break;
            }
        }
        let Some(how) = touched else {
            let along: Vec<&str> = tried.iter().map(|a| a.phrase()).collect();
            return Err(Error::failed(format!(
                "finger {name} lost touch at t = {since:.3} s and was not recovered within {timeout:.2} s \
                 along {}",
                along.join(" or ")
            )));
        };
        self.event(
            stage,
            EventKind::RegraspEnd,
            Some(i),
            json!({
                "recover": true,
                "converged": true,
                "duration_s": self.obs.t - t0,
                "approach": how.as_str(),
                "tried": tried.iter().map(|a| a.as_str()).collect::<Vec<_>>(),
            }),
        );
        // only stage 1 takes a refuted slip back (`Explorer::stage1`; re-estimation reads stage-1 events)
        if stage == Stage::Stage1 && how != Approach::Normal && tried.contains(&Approach::Normal) {
            self.refuted[i] = true;
        }
        self.say(
            stage,
            format!(
                "{name} lost touch at t = {since:.3} s, re-approached along {}, in touch again after {:.2} s",
                how.phrase(),
                self.obs.t - t0
            ),
        );
        Ok(())
    }

    /// One re-approach of finger `i` along `approach`: its set point goes back to `from` (its last touching
    /// point) and on toward `safety.max_object_displacement` beyond it, at `regrasp.speed`, pressing along
    /// `approach`; the other contacts are held where they are with their balanced forces along `dirs`.
    /// True when it touches within `timeout`.
    fn reapproach(
        &mut self,
        dirs: &[Vector3<f64>],
        i: usize,
        approach: &Vector3<f64>,
        from: &Point3<f64>,
        timeout: f64,
    ) -> Result<bool> {
        let goal = from + approach * self.p.safety.max_object_displacement;
        let mut press = dirs.to_vec();
        press[i] = *approach;
        let low: Vec<bool> = (0..self.n)
            .map(|k| self.along_normal(k, &press[k]))
            .collect();
        let forces = self.balanced(&press, &low)?;
        let hold = self.obs.tips.clone();
        let mut set = self.obs.tips[i];
        let max_step = self.p.regrasp.speed * self.hand.layout().dt;
        let off = self.hand.tip_target_convention().offset();
        let t0 = self.obs.t;
        let mut back = false;
        self.recovering = Some(i);
        let r = loop {
            if self.obs.touch[i] {
                break Ok(true);
            }
            if self.obs.t - t0 >= timeout {
                break Ok(false);
            }
            back |= step_toward(&mut set, if back { &goal } else { from }, max_step) <= max_step;
            let points = (0..self.n).map(|k| (if k == i { set } else { hold[k] }, &press[k]));
            let cmd = pressing(&forces, points, off);
            if let Err(e) = self.step(&cmd, "regrasp") {
                break Err(e);
            }
        };
        self.recovering = None;
        r
    }
}

/// The direction a recovering finger re-approaches its surface along (`regrasp_end` `approach`, `tried`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Approach {
    /// Its normal estimate.
    Normal,
    /// Its centre-bound direction, the way it closed on the object.
    CentreBound,
}

impl Approach {
    /// The event field's value.
    fn as_str(self) -> &'static str {
        match self {
            Approach::Normal => "normal",
            Approach::CentreBound => "centre_bound",
        }
    }

    /// For a message: "along ...".
    fn phrase(self) -> &'static str {
        match self {
            Approach::Normal => "its normal estimate",
            Approach::CentreBound => "its centre-bound direction",
        }
    }
}

/// Moves `p` toward `goal` by at most `max_step`; returns the distance there was to go.
fn step_toward(p: &mut Point3<f64>, goal: &Point3<f64>, max_step: f64) -> f64 {
    let d = goal - *p;
    let k = d.norm();
    *p += if k > max_step { d * (max_step / k) } else { d };
    k
}

/// Position control of the contacts to `points`, each target `off` behind its point along its press
/// direction (the hand's tip-target convention), with `forces`.
fn pressing<'a>(
    forces: &[Vector3<f64>],
    points: impl Iterator<Item = (Point3<f64>, &'a Vector3<f64>)>,
    off: f64,
) -> Command {
    Command {
        tip_forces: Some(forces.to_vec()),
        tip_targets: Some(points.map(|(p, d)| p - d.normalize() * off).collect()),
        gravity_compensation: true,
        ..Default::default()
    }
}
