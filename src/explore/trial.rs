//! One force trial, the primitive of every stage: balanced forces along given directions, held until the
//! judged fingers slip (eq. 5) or the hold ends, with the motion guard and the safety checks.

use super::procedure::Explorer;
use super::trace::*;
use crate::error::Result;
use crate::hand::{Command, Hand};
use crate::log::msg::{EventKind, Stage};
use nalgebra::Vector3;
use serde_json::json;

impl<H: Hand + ?Sized> Explorer<'_, H> {
    /// One force trial: `dirs` for every finger, balanced; the `searched` fingers are judged for slip and
    /// a slipping one is switched to `safe(i, slip)`. Ends when every searched finger slipped or after
    /// `hold` s. Returns the slip of each finger (None: no slip).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn trial(
        &mut self,
        stage: Stage,
        index: usize,
        mut dirs: Vec<Vector3<f64>>,
        searched: &[usize],
        anchors: &[usize],
        hold: f64,
        end_on_first: bool,
        safe: &dyn Fn(usize, &Vector3<f64>) -> Vector3<f64>,
    ) -> Result<Vec<Option<Slip>>> {
        let t_start = self.obs.t;
        // the holding confirmation in stage 1 only: there a false slip gives a wrong normal; in stage 2 it
        // would delay true slips (the finger slides further before it is switched to its normal)
        let holding = self.p.slip.holding_check && stage == Stage::Stage1;
        self.event(
            stage,
            EventKind::TrialStart,
            None,
            json!({
                "trial": index,
                "searched": searched,
                "anchors": anchors,
                "holding": holding,
                "anchor_check": self.p.slip.anchor_check,
                "refine": self.p.slip.refine,
                "coulomb": self.p.slip.coulomb_check,
                "repeat_guarded": self.p.stage2.repeat_guarded && stage == Stage::Stage2,
                "repeat": self.repeat,
                "directions": dirs.iter().map(arr).collect::<Vec<_>>(),
            }),
        );
        let initial_dirs = dirs.clone();
        let mut reference: Option<Fingertips> = None;
        let mut slips: Vec<Option<Vector3<f64>>> = vec![None; self.n];
        let mut when = vec![0.0; self.n];
        let mut low: Vec<bool> = (0..self.n)
            .map(|i| self.along_normal(i, &dirs[i]))
            .collect();
        let mut forces = self.balanced(&dirs, &low)?;
        loop {
            match &reference {
                None => {
                    if is_reference(&self.sample, t_start, self.p.slip.settle_s) {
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
                        &slipped,
                        &|_| true,
                        self.p.slip.threshold,
                        &SlipChecks {
                            holding,
                            anchor: self.p.slip.anchor_check,
                            coulomb: self.p.slip.coulomb_check.then_some(initial_dirs.as_slice()),
                        },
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
                                EventKind::Slip,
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
            let after = match (stage == Stage::Stage1, self.p.stage1.after_slip_s) {
                (true, Some(a)) => searched
                    .iter()
                    .filter(|&&i| slips[i].is_some())
                    .map(|&i| when[i] + a)
                    .fold(f64::INFINITY, f64::min),
                _ => f64::INFINITY,
            };
            // the object moves (extension): an anchor moved beyond the limit from its reference
            let moved = match (&reference, self.p.stage2.motion_limit) {
                (Some(r), Some(lim)) => anchors_moved(r, &self.sample, anchors, lim),
                _ => false,
            };
            let lost = !self.lost.is_empty();
            if (all && !searched.is_empty())
                || (end_on_first && any)
                || moved
                || lost
                || self.obs.t - t_start >= hold
                || self.obs.t >= after
            {
                self.guarded = moved;
                if lost {
                    self.event(
                        stage,
                        EventKind::TrialEnd,
                        None,
                        json!({ "trial": index, "reason": "lost_touch" }),
                    );
                } else if moved {
                    self.event(
                        stage,
                        EventKind::TrialEnd,
                        None,
                        json!({ "trial": index, "reason": "object_moved" }),
                    );
                } else {
                    self.event(stage, EventKind::TrialEnd, None, json!({ "trial": index }));
                }
                if self.p.slip.refine {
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
                self.recover(stage, &dirs)?;
                let t_ref = reference.as_ref().map_or(t_start, |r| r.t);
                return Ok((0..self.n)
                    .map(|i| {
                        slips[i].map(|d| Slip {
                            d,
                            t: when[i],
                            t_ref,
                        })
                    })
                    .collect());
            }
            let cmd = Command {
                tip_forces: Some(forces.clone()),
                gravity_compensation: true,
                ..Default::default()
            };
            self.step(&cmd, "force")?;
        }
    }
}
