//! The exploration procedure's parameters (SI units), the paper's presets and their checks.

use super::math::DEFAULT_SLIP_THRESHOLD;
use super::trace::JudgeParams;
use crate::error::{Error, Result};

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
    /// `force_min`; default 0.6 N, the paper's and [`ExploreParams::core`]'s = `force_min`): such a finger only has to stay in touch, and a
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
    /// The exploration stops if the object moves more than this from its start pose (m).
    pub max_object_displacement: f64,
    /// A finger counts as having lost touch once it has been out of touch for longer than this (s).
    pub touch_grace_s: f64,
    /// Recovery of a finger that lost touch (extension, default 0.5 s; `None`: the exploration stops, the
    /// paper): the force trial or regrasp under way ends, and the finger re-approaches the surface along
    /// its normal estimate (the other contacts held in place) from its last touching point, for at most
    /// this long; the exploration stops only if touch does not come back. Why: on inclined or curved faces a
    /// probed or switched finger slides off its contact (the probe's tilt carries it over the face's edge,
    /// or the object turns away under it), but the surface is still where its normal says, at most the
    /// object's displacement bound away; 0.5 s at `regrasp_speed` (20 mm/s) covers that 10 mm.
    pub recover_timeout_s: Option<f64>,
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
            regrasp_speed: 0.02,
            max_object_displacement: 10e-3,
            touch_grace_s: 0.05,
            recover_timeout_s: Some(0.5),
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
            recover_timeout_s: None,
            ..ExploreParams::core()
        }
    }

    /// hx's core procedure (`hx explore --core`): the paper's with the rigid anchor reference, the probes and
    /// the refined slips, but eq. 6 unweighted with one lower bound, no Coulomb check, probes tilted by the
    /// stage-1 slip angle before stage 2, stage 1 held its whole 3 s, no motion guard and the commanded
    /// friction rule.
    pub fn core() -> ExploreParams {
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
            (
                "recover_timeout_s",
                self.recover_timeout_s,
                "a positive finite number",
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

/// The probe azimuths about the centre-bound direction (deg), in the order tried: opposite pairs first.
pub(super) const PROBE_AZIMUTHS: [f64; 8] = [0.0, 180.0, 90.0, 270.0, 45.0, 225.0, 135.0, 315.0];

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
