//! Stage 2 (Alg. 2): for each finger with a normal from a slip, a binary search of the angle between its force
//! and its normal at which it starts to slip (eq. 3-4): the friction cone's half-angle, `mu = tan(alpha)`.

use super::math;
use super::params::{SearchMode, SlipReference};
use super::procedure::{finger_list, Explorer, Findings, Online};
use super::stage1::angles_from;
use crate::error::{Error, Result};
use crate::hand::Hand;
use crate::log::msg::Stage;
use nalgebra::Vector3;

impl<H: Hand + ?Sized> Explorer<'_, H> {
    /// The anchors of a trial that judges `group`: every other finger with a rigid reference (they press
    /// inside their cones), else the thumb (the paper), or the first other finger when the thumb is judged.
    pub(super) fn anchors_for(&self, group: &[usize]) -> Vec<usize> {
        let others = (0..self.n).filter(|i| !group.contains(i));
        if self.p.slip.reference == SlipReference::Anchors {
            others.collect()
        } else if !group.contains(&self.thumb) {
            vec![self.thumb]
        } else {
            others.take(1).collect()
        }
    }

    /// The regrasp reference after a trial: the thumb, unless it was judged (then the trial's anchors).
    pub(super) fn regrasp_refs(&self, group: &[usize], anchors: &[usize]) -> Vec<usize> {
        if group.contains(&self.thumb) {
            anchors.to_vec()
        } else {
            vec![self.thumb]
        }
    }

    /// The stage-2 groups: one finger each (sequential); in parallel, the non-thumb fingers together and the
    /// thumb (if it was probed) alone. With the rigid anchor reference, a parallel group leaves at least
    /// `stage2.min_anchors` anchors out of it (hx: 2, groups of at most `n - 2` fingers, in finger order): one anchor (the thumb) fits only the
    /// object's translation, and a rotation of the object under the searched fingers' tilted forces moves
    /// the far fingers 1-2 mm relative to it, a false slip at an angle well inside the cone (a friction
    /// estimate far below the truth); two anchors fit the rotation too ([`math::rigid_residual`]).
    pub(super) fn groups(&self, searched: &[usize]) -> Vec<Vec<usize>> {
        match self.p.stage2.mode {
            SearchMode::Sequential => searched.iter().map(|&i| vec![i]).collect(),
            SearchMode::Parallel => {
                let rest: Vec<usize> = searched
                    .iter()
                    .copied()
                    .filter(|&i| i != self.thumb)
                    .collect();
                let size = if self.p.slip.reference == SlipReference::Anchors {
                    self.n.saturating_sub(self.p.stage2.min_anchors).max(1)
                } else {
                    rest.len().max(1)
                };
                let mut g: Vec<Vec<usize>> = rest.chunks(size).map(|c| c.to_vec()).collect();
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
    pub(super) fn search(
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
            for step in 0..self.p.stage2.search_steps {
                let mut dirs = press.clone();
                for &i in group {
                    let a =
                        *math::search_angles(theta0[i], &online[i].2, self.p.stage2.search_steps)
                            .last()
                            .ok_or_else(|| Error::failed("internal: empty search"))?;
                    dirs[i] = math::search_direction(&normals[i], &search_ref[i], a);
                }
                *index += 1;
                let first = *index;
                let before = self.obs.tips.clone();
                let s = self.trial(
                    Stage::Stage2,
                    *index,
                    dirs.clone(),
                    group,
                    &anchors,
                    self.p.stage2.trial_hold_s,
                    false,
                    &safe2,
                )?;
                // a guarded trial: the fingers that had not slipped are repeated (their outcome is void)
                let void: Vec<usize> = if self.guarded && self.p.stage2.repeat_guarded {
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
                    Stage::Stage2,
                    format!(
                        "trial {first} ({}, step {}/{}): slipped: {}",
                        list(group),
                        step + 1,
                        self.p.stage2.search_steps,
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
                        Stage::Stage2,
                        *index,
                        again,
                        &void,
                        &anchors2,
                        self.p.stage2.trial_hold_s,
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
                        Stage::Stage2,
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

    /// The cone of the stage-1 slippers, searched before the probes (extension, "cone first").
    pub(super) fn search_stage1_slippers(&mut self, fd: &mut Findings) -> Result<()> {
        let first: Vec<usize> = (0..self.n).filter(|&i| fd.slip1[i]).collect();
        let groups = self.groups(&first);
        let theta0 = angles_from(&fd.f_c, &fd.normals);
        let normals = fd.normals.clone();
        self.search(
            &groups,
            &normals,
            &normals,
            &fd.f_c,
            &theta0,
            &mut fd.online,
            &mut fd.index2,
        )?;
        for &i in &first {
            fd.searched_first[i] = true;
        }
        Ok(())
    }

    /// Stage 2 (Alg. 2): binary search of the cone edge for each finger with a normal from a slip (stage 1
    /// or a probe, the thumb's probe excepted) that was not searched first.
    pub(super) fn stage2(&mut self, fd: &mut Findings) -> Result<()> {
        let n = self.n;
        let thumb = self.thumb;
        // A probed thumb presses along its centre-bound direction again (inside its cone, as the paper's
        // grasp) and is not searched: its probe gives its normal; tilting it pushes the object.
        let mut press = fd.normals.clone();
        if fd.probed[thumb] {
            press[thumb] = fd.f_c[thumb];
        }
        let searched: Vec<usize> = (0..n)
            .filter(|&i| (fd.slip1[i] || (fd.probed[i] && i != thumb)) && !fd.searched_first[i])
            .collect();
        for (i, o) in fd.online.iter_mut().enumerate() {
            o.1 = fd.probed[i];
        }
        let groups = self.groups(&searched);
        let theta0 = angles_from(&fd.search_ref, &fd.normals);
        self.search(
            &groups,
            &press,
            &fd.normals,
            &fd.search_ref,
            &theta0,
            &mut fd.online,
            &mut fd.index2,
        )?;
        if groups.is_empty() && !fd.searched_first.iter().any(|&x| x) {
            self.say(
                Stage::Stage2,
                "nothing to search (no finger slipped)".into(),
            );
        }
        Ok(())
    }
}
