//! The exploration procedure's parameters (SI units), the paper's presets and their checks.

use super::math::DEFAULT_SLIP_THRESHOLD;
use super::trace::JudgeParams;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// How stage 2 visits the fingers that slipped in stage 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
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

/// Exploration parameters (SI units, angles in rad), grouped by stage of the procedure. The params file
/// (`hx explore --params FILE`, kind `hx.explore_params`, docs/formats.md) has the same groups and fields.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExploreParams {
    /// How a slip is judged, in every force trial.
    pub slip: SlipJudging,
    /// Stage 1 (Alg. 1): the centre-bound grasp.
    pub stage1: Stage1,
    /// The probes of the fingers that did not slip in stage 1 (extension).
    pub probes: Probes,
    /// Stage 2 (Alg. 2): the binary search of the cone edge.
    pub stage2: Stage2,
    /// The regrasps between trials.
    pub regrasp: Regrasp,
    /// The force magnitudes of every trial (eq. 6).
    pub balance: Balance,
    /// When the exploration stops, and the recovery of a finger that lost touch.
    pub safety: Safety,
}

/// How a slip is judged (eq. 5) and turned into a normal (eq. 2) and a cone angle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlipJudging {
    /// Slip threshold a_slip of eq. 5 (m, > 0); the paper's 1.3 mm.
    pub threshold: f64,
    /// Time after a trial starts before the slip reference reading is taken (s, >= 0, below
    /// `stage2.trial_hold_s`); 0 in every preset (a slip during it is not seen).
    pub settle_s: f64,
    /// What a finger's displacement is measured against.
    pub reference: SlipReference,
    /// Confirm each stage-1 slip against the rigid motion of the anchors and of the judged fingers still
    /// holding (extension against false slips from object rotation, see [`reading_slips`]); false in every
    /// preset. Event field `holding`.
    ///
    /// [`reading_slips`]: super::trace::reading_slips
    pub holding_check: bool,
    /// An apparent slip that one anchor's own slip explains is not a slip: the judged finger holds against
    /// the rest of the reference group while that anchor moved against it (extension, hx; see
    /// [`anchor_slip`](super::trace::anchor_slip)); false: every displacement relative to the anchors
    /// (the paper, whose thumb reference assumes that the thumb holds). Event field `anchor_check`.
    /// Absent from a params file: false (the judgement of the files written before the check existed).
    #[serde(default)]
    pub anchor_check: bool,
    /// A slip must go along the side of the finger's force, `d . f > 0` (extension, hx; see
    /// [`coulomb_consistent`](super::trace::coulomb_consistent)); false: any displacement beyond a_slip
    /// (the paper). Event field `coulomb`.
    pub coulomb_check: bool,
    /// Refine each slip vector over the whole slide before eq. 2 (extension, hx; see
    /// [`refined_slip`](super::trace::refined_slip)); false: the displacement at the detecting reading
    /// (the paper). Event field `refine`.
    pub refine: bool,
    /// Where a finger's cone half-angle `alpha_mu` comes from. Only the model changes, not the trials.
    pub friction_rule: FrictionRule,
    /// The force of eq. 2, which turns a slip into a normal. The normals direct the later trials, so
    /// the trials change with it.
    pub normal_rule: NormalRule,
}

/// The force that eq. 2 projects off the slip vector to make a finger's normal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NormalRule {
    /// The commanded force direction `f_ci` (the paper's eq. 2); model `params.normal_rule` = `commanded`.
    Commanded,
    /// The mean sensed force over the slide (hx; see [`slip_normal`](super::trace::slip_normal)): under
    /// Coulomb friction it lies in the plane of the normal and the slide, whatever was commanded; model
    /// `params.normal_rule` = `sensed`.
    Sensed,
}

/// The reference of the slip test of eq. 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SlipReference {
    /// Relative to the thumb, which is never judged (the paper's eq. 5).
    Thumb,
    /// Relative to the rigid motion fitted to the trial's anchors, the fingers not judged in it (extension,
    /// hx; see [`math::rigid_residual`](super::math::rigid_residual)).
    Anchors,
}

/// The rule that makes a finger's cone half-angle `alpha_mu` from its stage-2 trials.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum FrictionRule {
    /// The smallest commanded force/normal angle that slipped (the paper's Alg. 2); model
    /// `params.alpha_rule` = `commanded-min`.
    Commanded,
    /// The sensed force at the stage-2 slips, its mean over the 50 ms before each detection (extension, hx;
    /// see `sensed_slip_angle`, docs/explore.md Friction); model `params.alpha_rule` = `sensed-median`.
    Sensed,
    /// The sensed force at the stage-2 slips, at the start of each slide (extension, hx; see
    /// `slide_start_angle`: on a curved face the window mean reads the cone low by the normal's turn
    /// over the slide); model `params.alpha_rule` = `sensed-start-median`.
    SensedStart,
}

impl FrictionRule {
    /// Whether the cone comes from the sensed force (either sensed rule).
    pub fn sensed(self) -> bool {
        self != FrictionRule::Commanded
    }

    /// The model's `params.alpha_rule` for this rule.
    pub fn alpha_rule(self) -> &'static str {
        match self {
            FrictionRule::Commanded => "commanded-min",
            FrictionRule::Sensed => "sensed-median",
            FrictionRule::SensedStart => "sensed-start-median",
        }
    }
}

/// Stage 1 (Alg. 1): every finger presses toward the grasp centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stage1 {
    /// Longest hold of the centre-bound grasp (s, > 0); the paper's 3 s.
    pub hold_s: f64,
    /// One trial or rounds.
    pub mode: Stage1Mode,
    /// Stage 1 ends this long after its first slip at the latest (s, > 0; extension, hx 0.75 s): the
    /// slipped finger presses along its normal, the others have been judged under the new balance for as
    /// long as a stage-2 trial; holding longer lets the object creep. `null`: the whole `hold_s` (the paper).
    pub after_slip_s: Option<f64>,
}

/// How stage 1 is run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage1Mode {
    /// One trial (the paper).
    SingleTrial,
    /// Rounds (extension): a round ends at the first slip, the slipped fingers are switched to their normals
    /// and regrasped, and a new round judges the others.
    Rounds,
}

/// The probes (extension): a finger that did not slip in stage 1 is pushed with a force tilted from its
/// centre-bound direction until it slips, which gives its normal by eq. 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Probes {
    /// Which fingers are probed.
    pub fingers: ProbeFingers,
    /// When the probes run relative to the stage-2 search of the stage-1 slippers, and how far they tilt.
    pub order: ProbeOrder,
    /// Largest probe tilt from the centre-bound direction (rad, in (0, pi/2)); hx 60 deg = 1.047 rad. The
    /// tilt is `min(tilt_factor * smallest stage-1 slip angle, tilt_max)`, and `tilt_max` when nothing
    /// slipped.
    pub tilt_max: f64,
    /// Probe tilt in units of the smallest stage-1 slip angle (> 0; hx 1). That angle exceeds the cone's
    /// half-angle, so with a factor >= 1 one of two opposite azimuths slips for sure (the force is then at
    /// least the tilt from the normal); a factor >= 2 slips at any azimuth but pushes the object harder.
    pub tilt_factor: f64,
    /// Probe azimuths tried (one trial each, in the order 0, 180, 90, 270, 45, 225, 135, 315 deg about the
    /// centre-bound direction) until the finger slips; 1..=8, hx 4.
    pub azimuths: usize,
    /// Where azimuth 0 points.
    pub frame: ProbeFrame,
}

/// Where a probe's azimuth 0 points, about the finger's centre-bound direction `f_c`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProbeFrame {
    /// Toward `f_c x a`, `a` the palm axis least aligned with `f_c` ([`super::probe_direction`]; hx); the
    /// order 0, 180, 90, 270 deg then depends on how the hand is held.
    PalmAxes,
    /// Every probed finger's azimuth 0 toward gravity: the first probe tilts the force down, toward the
    /// table, the second up, then the two horizontal sides ([`super::probe_direction_toward`]).
    Gravity,
    /// The thumb's probes toward gravity, the other fingers' on the palm axes. Why: a probe's
    /// tangential push must be held by the other contacts. Against a probed finger those are the thumb and
    /// two fingers; against the thumb they are the three fingers opposite it, pressing along their normals,
    /// whose friction is no larger than the thumb's, so a thumb tilted up or sideways pushes the object
    /// before it slips. The table takes a push downward. Measured: docs/explore.md, Probes toward the table.
    ThumbGravity,
}

/// Which fingers the probes push.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProbeFingers {
    /// No probes (the paper): a finger that does not slip in stage 1 keeps its centre-bound direction as
    /// its normal.
    Off,
    /// The fingers that did not slip in stage 1, not the thumb (hx).
    Fingers,
    /// Those and the thumb (judged relative to the other fingers; a probed thumb gets its normal only).
    FingersAndThumb,
}

impl ProbeFingers {
    /// Whether any finger is probed.
    pub fn any(self) -> bool {
        self != ProbeFingers::Off
    }

    /// Whether the thumb is probed.
    pub fn thumb(self) -> bool {
        self == ProbeFingers::FingersAndThumb
    }
}

/// The order of the probes and of the stage-2 search of the stage-1 slippers (the rest of stage 2 comes
/// after both).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ProbeOrder {
    /// The probes first, tilted by `tilt_factor` times the stage-1 slip angle (on obj1 1.7 times the cone,
    /// which pushes the object).
    ProbesFirst,
    /// The stage-1 slippers are searched first, and a probe is tilted by at most the cone they measured
    /// (the median of their smallest slipping angles) plus `margin` (hx).
    ConeFirst {
        /// Margin over the measured cone half-angle (rad, >= 0); hx 4 deg = 0.0698 rad.
        margin: f64,
    },
}

/// Stage 2 (Alg. 2, eq. 3-4): the binary search of each slipping finger's cone edge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stage2 {
    /// How the fingers are visited.
    pub mode: SearchMode,
    /// Longest hold of one stage-2 (and probe) trial (s, > 0, above `slip.settle_s`); 0.75 s.
    pub trial_hold_s: f64,
    /// Binary-search trials per finger (eq. 4; 1..=30); the paper's 5.
    pub search_steps: usize,
    /// The motion guard (extension, hx 1.5 mm): a force trial (stage 1, probe, stage 2) ends when an anchor
    /// has moved more than this from its reference reading (m, > 0). The anchors press inside their cones
    /// and move with the object, so their absolute motion is the object's: a trial whose forces push the
    /// object is ended before the object is pushed off; the searched fingers that did not slip by then
    /// count as not slipped. The end is an event, so re-estimation follows it. `null`: no guard (the paper).
    pub motion_limit: Option<f64>,
    /// Repeat a stage-2 trial ended by the motion guard, once, for its searched fingers that had not
    /// slipped (extension, false in every preset: on the simulator it changes nothing but the time). Their
    /// outcome in the guarded trial is void, the repeat decides (event fields `repeat_guarded` on the trial
    /// and `repeat` on the repeat).
    pub repeat_guarded: bool,
    /// The fewest anchors a parallel trial leaves with the rigid anchor reference (1..=3; hx 2, the paper
    /// and core 1): the non-thumb fingers are searched in groups of at most `n - min_anchors`
    /// (the stage-2 groups, `src/explore/stage2.rs`). One anchor, the thumb, fits only the
    /// object's translation.
    pub min_anchors: usize,
}

/// The regrasps back to the contacts between trials (position control while pressing along the normals).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Regrasp {
    /// Where a regrasp goes.
    pub target: RegraspTarget,
    /// A regrasp ends when every contact is this close to its goal (m, > 0); 0.5 mm.
    pub tolerance: f64,
    /// Longest regrasp (s, > 0); 0.4 s.
    pub timeout_s: f64,
    /// Speed of the regrasp set points toward their goals (m/s, > 0); 20 mm/s, so a slipped finger is not
    /// yanked back (which drags the object).
    pub speed: f64,
    /// Recentring (extension; hx 5 mm, half of `safety.max_object_displacement`; `null` in the paper and
    /// core presets): a regrasp to the initial contacts that starts with the object farther than this from
    /// its start pose (marker; the thumb's contact without one) first moves the grasp as it is back by the
    /// object's translation, so the contacts that hold carry the object back. Each trial's residual
    /// wrench moves the object a little and a thumb-relative regrasp keeps that drift: over many trials it
    /// reaches the displacement bound and stops the exploration. Half the bound leaves a trial's drift
    /// (a few mm on the generated objects) room before the bound.
    pub recentre_beyond: Option<f64>,
}

/// The goal of a regrasp. After a thumb probe or a stage-2 trial that searched the thumb, the regrasp
/// always goes to the contacts before the trial, moved with its anchors (the thumb has slid).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RegraspTarget {
    /// The initial contacts, relative to the thumb (the paper, hx).
    InitialRelativeToThumb,
    /// The initial contacts at their absolute positions (extension): the contacts that held carry the
    /// object back to its start pose, so the drift of a trial does not accumulate.
    InitialAbsolute,
    /// After a probe or stage-2 trial, the contacts before the trial, moved with the trial's anchors
    /// (extension); other regrasps as `initial_relative_to_thumb`.
    BeforeTrial,
}

/// The force magnitudes of eq. 6: the net wrench of the contact forces is minimised within bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Balance {
    /// Lower bound of the force magnitudes (N, > 0); 1 N.
    pub force_min: f64,
    /// Upper bound of the force magnitudes (N, >= `force_min`); 4 N.
    pub force_max: f64,
    /// Lower bound for a finger pressing along its estimated normal (N, > 0, capped at `force_min`; hx
    /// 0.6 N, the paper's = `force_min`): such a finger only has to stay in touch, and a small force limits
    /// the couple its off-centre normal force puts on the object (see
    /// [`math::balance_bounded`](super::math::balance_bounded)).
    pub force_min_normal: f64,
    /// How the torque rows of the wrench residual are weighed.
    pub torque: TorqueWeight,
}

/// The weight of the torque in the wrench residual of eq. 6.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TorqueWeight {
    /// N m against N (the paper). A torque residual of 0.03 N m then costs as much as 0.03 N of net force,
    /// so when no exact balance exists the optimum leaves a couple that turns the object.
    Unweighted,
    /// The torque as a force at the contacts' RMS lever arm (extension, hx).
    LeverArm,
}

/// When the exploration stops, and the recovery of a finger that lost touch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Safety {
    /// The exploration stops if the object moves more than this from its start pose (m, > 0); 10 mm.
    pub max_object_displacement: f64,
    /// A finger counts as having lost touch once it has been out of touch for longer than this (s, >= 0);
    /// 0.05 s.
    pub touch_grace_s: f64,
    /// Recovery of a finger that lost touch (s, > 0; extension, hx 0.5 s; `null`: the exploration stops,
    /// the paper): the force trial or regrasp under way ends, and the finger re-approaches the surface along
    /// its normal estimate (the other contacts held in place) from its last touching point, for at most
    /// this long, then, if touch has not come back, along its centre-bound direction for as long again;
    /// the exploration stops only if touch does not come back. On inclined or curved faces a
    /// probed or switched finger slides off its contact, but the surface is still where its normal says, at
    /// most the object's displacement bound away; 0.5 s at `regrasp.speed` (20 mm/s) covers that 10 mm.
    pub recover_timeout_s: Option<f64>,
}

/// A named set of parameters (`hx explore --preset`, a params file's `preset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// hx's procedure: the paper's with hx's extensions ([`ExploreParams::default`]).
    Hx,
    /// The paper's Alg. 1-2 without hx's extensions ([`ExploreParams::paper`]).
    Paper,
    /// hx's core procedure ([`ExploreParams::core`]).
    Core,
}

impl Preset {
    /// Every preset.
    pub const ALL: [Preset; 3] = [Preset::Hx, Preset::Paper, Preset::Core];

    /// `hx`, `paper` or `core`.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Hx => "hx",
            Preset::Paper => "paper",
            Preset::Core => "core",
        }
    }

    /// The preset's parameters.
    pub fn params(self) -> ExploreParams {
        match self {
            Preset::Hx => ExploreParams::default(),
            Preset::Paper => ExploreParams::paper(),
            Preset::Core => ExploreParams::core(),
        }
    }
}

impl Default for ExploreParams {
    /// hx's procedure (preset `hx`).
    fn default() -> Self {
        ExploreParams {
            slip: SlipJudging {
                threshold: DEFAULT_SLIP_THRESHOLD,
                settle_s: 0.0,
                reference: SlipReference::Anchors,
                holding_check: false,
                anchor_check: true,
                coulomb_check: true,
                refine: true,
                friction_rule: FrictionRule::SensedStart,
                normal_rule: NormalRule::Sensed,
            },
            stage1: Stage1 {
                hold_s: 3.0,
                mode: Stage1Mode::SingleTrial,
                after_slip_s: Some(0.75),
            },
            probes: Probes {
                fingers: ProbeFingers::FingersAndThumb,
                order: ProbeOrder::ConeFirst {
                    margin: 4f64.to_radians(),
                },
                tilt_max: 60f64.to_radians(),
                tilt_factor: 1.0,
                azimuths: 4,
                frame: ProbeFrame::PalmAxes,
            },
            stage2: Stage2 {
                mode: SearchMode::Parallel,
                trial_hold_s: 0.75,
                search_steps: 5,
                motion_limit: Some(1.5e-3),
                repeat_guarded: false,
                min_anchors: 2,
            },
            regrasp: Regrasp {
                target: RegraspTarget::InitialRelativeToThumb,
                tolerance: 0.5e-3,
                timeout_s: 0.4,
                speed: 0.02,
                recentre_beyond: Some(5e-3),
            },
            balance: Balance {
                force_min: 1.0,
                force_max: 4.0,
                force_min_normal: 0.6,
                torque: TorqueWeight::LeverArm,
            },
            safety: Safety {
                max_object_displacement: 10e-3,
                touch_grace_s: 0.05,
                recover_timeout_s: Some(0.5),
            },
        }
    }
}

impl ExploreParams {
    /// The paper's procedure (Alg. 1-2) without hx's extensions: one stage-1 trial, slips relative to the
    /// thumb, no probes (the fingers that do not slip in stage 1 keep their centre-bound direction).
    pub fn paper() -> ExploreParams {
        let mut p = ExploreParams::core();
        p.stage1.mode = Stage1Mode::SingleTrial;
        p.slip.reference = SlipReference::Thumb;
        p.probes.fingers = ProbeFingers::Off;
        p.slip.holding_check = false;
        p.slip.anchor_check = false;
        p.regrasp.target = RegraspTarget::InitialRelativeToThumb;
        p.regrasp.recentre_beyond = None;
        p.slip.refine = false;
        p.safety.recover_timeout_s = None;
        p
    }

    /// hx's core procedure (`hx explore --preset core`): the paper's with the rigid anchor reference, the
    /// probes and the refined slips, but eq. 6 unweighted with one lower bound, no Coulomb check, probes
    /// tilted by the stage-1 slip angle before stage 2, stage 1 held its whole 3 s, no motion guard and the
    /// commanded friction rule.
    pub fn core() -> ExploreParams {
        let mut p = ExploreParams::default();
        p.balance.force_min_normal = 1.0;
        p.balance.torque = TorqueWeight::Unweighted;
        p.slip.coulomb_check = false;
        p.slip.anchor_check = false;
        p.probes.order = ProbeOrder::ProbesFirst;
        p.stage1.after_slip_s = None;
        p.stage2.motion_limit = None;
        p.slip.friction_rule = FrictionRule::Commanded;
        p.slip.normal_rule = NormalRule::Commanded;
        p.probes.fingers = ProbeFingers::Fingers;
        p.stage2.min_anchors = 1;
        p.regrasp.recentre_beyond = None;
        p
    }

    /// The parameters that decide the model from the observations.
    pub fn judge(&self) -> JudgeParams {
        JudgeParams {
            slip_threshold: self.slip.threshold,
            settle_s: self.slip.settle_s,
            friction: self.slip.friction_rule,
            sensed_normal: self.slip.normal_rule == NormalRule::Sensed,
        }
    }

    /// Whether the stage-1 slippers are searched before the probes (probes on, [`ProbeOrder::ConeFirst`]).
    pub fn cone_first(&self) -> bool {
        self.probes.fingers.any() && matches!(self.probes.order, ProbeOrder::ConeFirst { .. })
    }

    /// Checks every parameter; errors name the field as `group.field` and the source as "exploration
    /// parameters".
    pub fn validate(&self) -> Result<()> {
        self.validate_in("exploration parameters")
    }

    /// [`Self::validate`] with `src` (a file) naming the source in errors.
    pub fn validate_in(&self, src: &str) -> Result<()> {
        let cone_margin = match self.probes.order {
            ProbeOrder::ProbesFirst => None,
            ProbeOrder::ConeFirst { margin } => Some(margin),
        };
        let positive = "a positive finite number";
        let optional = [
            ("slip.threshold", Some(self.slip.threshold), positive),
            ("stage1.hold_s", Some(self.stage1.hold_s), positive),
            ("stage1.after_slip_s", self.stage1.after_slip_s, positive),
            (
                "stage2.trial_hold_s",
                Some(self.stage2.trial_hold_s),
                positive,
            ),
            (
                "stage2.motion_limit",
                self.stage2.motion_limit,
                "a positive finite distance",
            ),
            (
                "probes.tilt_factor",
                Some(self.probes.tilt_factor),
                positive,
            ),
            ("regrasp.tolerance", Some(self.regrasp.tolerance), positive),
            ("regrasp.timeout_s", Some(self.regrasp.timeout_s), positive),
            ("regrasp.speed", Some(self.regrasp.speed), positive),
            (
                "regrasp.recentre_beyond",
                self.regrasp.recentre_beyond,
                "a positive finite distance",
            ),
            ("balance.force_min", Some(self.balance.force_min), positive),
            ("balance.force_max", Some(self.balance.force_max), positive),
            (
                "balance.force_min_normal",
                Some(self.balance.force_min_normal),
                positive,
            ),
            (
                "safety.max_object_displacement",
                Some(self.safety.max_object_displacement),
                positive,
            ),
            (
                "safety.recover_timeout_s",
                self.safety.recover_timeout_s,
                positive,
            ),
        ];
        // optional parameters are checked when set
        for (f, v, expected) in optional {
            if let Some(v) = v.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(Error::invalid_found(src, f, expected, v));
            }
        }
        let non_negative = [
            (
                "slip.settle_s",
                Some(self.slip.settle_s),
                "a finite number >= 0",
            ),
            (
                "safety.touch_grace_s",
                Some(self.safety.touch_grace_s),
                "a finite number >= 0",
            ),
            (
                "probes.order.cone_first.margin",
                cone_margin,
                "a finite angle >= 0",
            ),
        ];
        for (f, v, expected) in non_negative {
            if let Some(v) = v.filter(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(Error::invalid_found(src, f, expected, v));
            }
        }
        if self.balance.force_max < self.balance.force_min {
            return Err(Error::invalid_found(
                src,
                "balance.force_max",
                format!("at least balance.force_min ({})", self.balance.force_min),
                self.balance.force_max,
            ));
        }
        let counts = [
            ("stage2.search_steps", self.stage2.search_steps, 30),
            ("stage2.min_anchors", self.stage2.min_anchors, 3),
            (
                "probes.azimuths",
                self.probes.azimuths,
                PROBE_AZIMUTHS.len(),
            ),
        ];
        for (field, v, max) in counts {
            if v == 0 || v > max {
                return Err(Error::invalid_found(src, field, format!("1..={max}"), v));
            }
        }
        let tilt_max = self.probes.tilt_max;
        if !(tilt_max.is_finite() && tilt_max > 0.0 && tilt_max < std::f64::consts::FRAC_PI_2) {
            return Err(Error::invalid_found(
                src,
                "probes.tilt_max",
                "an angle in (0, pi/2) rad",
                tilt_max,
            ));
        }
        if self.slip.settle_s >= self.stage2.trial_hold_s {
            return Err(Error::invalid_found(
                src,
                "slip.settle_s",
                format!(
                    "less than stage2.trial_hold_s ({} s)",
                    self.stage2.trial_hold_s
                ),
                self.slip.settle_s,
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
        assert_eq!(p.slip.threshold, 1.3e-3);
        assert_eq!(p.stage1.hold_s, 3.0);
        assert_eq!(p.stage2.search_steps, 5);
        p.validate().unwrap();
        for q in Preset::ALL {
            q.params().validate().unwrap();
        }
        let mut bad = p.clone();
        bad.balance.force_min = 0.0;
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("balance.force_min"), "{e}");
        let mut bad = p;
        bad.slip.settle_s = 1.0;
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("slip.settle_s"), "{e}");
    }
}
