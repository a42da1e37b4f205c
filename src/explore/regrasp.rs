//! Regrasps between trials: the contacts are moved back, at a limited speed, to where the next trial starts
//! from, with balanced forces along the current normal estimates.

use super::procedure::Explorer;
use crate::error::Result;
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
        if self.p.regrasp_absolute {
            return self.regrasp_goals(stage, dirs, base);
        }
        self.regrasp_to(stage, dirs, refs, &base)
    }

    /// The regrasp after a stage-2 trial of `searched`: back to the contacts before the trial (`before`,
    /// relative to `anchors`) when the thumb was searched or with `regrasp_local`, else [`Self::regrasp`]
    /// relative to `refs`.
    pub(super) fn regrasp_after_trial(
        &mut self,
        searched: &[usize],
        press: &[Vector3<f64>],
        anchors: &[usize],
        refs: &[usize],
        before: &[Point3<f64>],
    ) -> Result<()> {
        if searched.contains(&self.thumb) || self.p.regrasp_local {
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
        self.regrasp_goals(stage, dirs, goals)
    }

    /// Position control of every contact to `goals` (rate-limited set points), pressing along `dirs` with
    /// balanced forces, until within `regrasp_tolerance` or `regrasp_timeout_s`.
    pub(super) fn regrasp_goals(
        &mut self,
        stage: Stage,
        dirs: &[Vector3<f64>],
        goals: Vec<Point3<f64>>,
    ) -> Result<()> {
        self.event(stage, EventKind::RegraspStart, None, json!({}));
        let t0 = self.obs.t;
        let low: Vec<bool> = (0..self.n)
            .map(|i| self.along_normal(i, &dirs[i]))
            .collect();
        let forces = self.balanced(dirs, &low)?;
        // rate-limited set points, from where the contacts are to the goals
        let mut set = self.obs.tips.clone();
        let max_step = self.p.regrasp_speed * self.hand.layout().dt;
        let off = self.hand.tip_target_convention().offset();
        loop {
            let err = (0..self.n)
                .map(|i| (self.obs.tips[i] - goals[i]).norm())
                .fold(0.0, f64::max);
            let done = err <= self.p.regrasp_tolerance;
            if done || self.obs.t - t0 >= self.p.regrasp_timeout_s {
                self.event(
                    stage,
                    EventKind::RegraspEnd,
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
}
