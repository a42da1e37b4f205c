//! The contact model file (`contact.json`, version 2; version 1 is still read): what the exploration found,
//! validated when read.

use crate::error::{check_finite, Error, Result};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Version of the contact model format written by this build.
pub const CONTACT_MODEL_VERSION: u32 = 2;

/// The versions [`ContactModel::load`] reads: 1 (no friction lower bounds) and 2.
pub const CONTACT_MODEL_VERSIONS_READ: [u32; 2] = [1, 2];

/// The result of an exploration: per-contact normals and friction, and how they were found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactModel {
    /// Format version ([`CONTACT_MODEL_VERSION`]).
    pub version: u32,
    /// Object id (e.g. `obj2`), as given by the caller.
    pub object: String,
    /// The hand that explored.
    pub hand: HandInfo,
    /// The virtual object frame at the start (eq. 1), palm frame: the "object frame" of the contact points.
    pub object_frame: FramePose,
    /// One entry per finger, in the hand's finger order.
    pub fingers: Vec<FingerModel>,
    /// Overall friction coefficient of the (assumed uniform) surface: the (lower) median of the per-finger
    /// estimates (see [`overall_mu`](super::overall_mu)); `None` when no finger slipped in stage 1.
    pub mu: Option<f64>,
    /// How `mu` was made from the per-finger estimates (`"median"`).
    pub mu_rule: String,
    /// A lower bound of the friction coefficient where a finger's cone edge was not reached (version 2):
    /// the largest of the fingers' `mu_lower_bound`s (one surface, one mu); absent when no finger has one.
    /// Measured, not estimated: it holds whatever the normals are (see
    /// [`FingerModel::mu_lower_bound`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_lower_bound: Option<f64>,
    /// Exploration parameters that decide the result.
    pub params: ModelParams,
    /// Sim (or robot) time spent.
    pub duration: Durations,
    /// Number of force trials (stage 1 counts one).
    pub trials: usize,
    /// How far the object moved during the exploration.
    pub object_displacement: Displacement,
    /// The truth, when the caller knows it (a simulator).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground_truth: Option<GroundTruth>,
    /// Errors against the truth, when it is known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub errors: Option<ModelErrors>,
}

/// The hand's fingers and thumb.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandInfo {
    /// Finger names, in order.
    pub fingers: Vec<String>,
    /// Index of the thumb (slip reference).
    pub thumb: usize,
}

/// A pose in the palm frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FramePose {
    /// Origin (m).
    pub position: [f64; 3],
    /// Orientation quaternion `[x, y, z, w]`.
    pub orientation: [f64; 4],
}

/// The probe that slipped a finger that did not slip in stage 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeModel {
    /// The tilted force direction that slipped (unit, palm frame); the reference of the stage-2 search.
    pub direction: [f64; 3],
    /// Its angle from the centre-bound direction (rad).
    pub tilt: f64,
    /// The slip vector, relative to the probe's anchors (m, palm frame).
    pub slip_vector: [f64; 3],
}

/// One stage-2 visit: the force/normal angle tried and whether the finger slipped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchStep {
    /// Angle between the commanded force and the normal estimate (rad).
    pub angle: f64,
    /// Slip detected (eq. 5).
    pub slipped: bool,
    /// Angle between the sensed force and the normal estimate (rad) for a slip: at the slide's start
    /// (`slide_start_angle`, rule `sensed-start-median`) or in the 50 ms before the slip detection
    /// (`sensed_slip_angle`, `sensed-median`; docs/explore.md Friction); absent in older files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensed_angle: Option<f64>,
}

/// What the exploration found at one contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingerModel {
    /// Finger name.
    pub name: String,
    /// Initial contact point in the object frame (m).
    pub contact_object: [f64; 3],
    /// Initial contact point in the palm frame (m).
    pub contact_palm: [f64; 3],
    /// Initial (centre-bound) force direction, unit, palm frame.
    pub initial_force_direction: [f64; 3],
    /// The finger slipped under the initial force (stage 1).
    pub slipped_stage1: bool,
    /// Thumb-relative slip vector of stage 1 (m, palm frame), if it slipped.
    #[serde(default)]
    pub slip_vector: Option<[f64; 3]>,
    /// Surface normal estimate, unit, palm frame, pointing INTO the object (the way the finger presses).
    pub normal: [f64; 3],
    /// The same normal in the object frame.
    pub normal_object: [f64; 3],
    /// The probe that gave the normal of a finger that did not slip in stage 1 (an extension of the
    /// paper, see docs/explore.md); absent when the finger was not probed or its probes did not slip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probe: Option<ProbeModel>,
    /// Stage-2 search history, in order.
    pub search: Vec<SearchStep>,
    /// Cone half-angle estimate (rad). By `params.alpha_rule`: `"commanded-min"` (the paper) the smallest
    /// slipping commanded-force/normal angle, the stage-1 one included; `"sensed-start-median"` and
    /// `"sensed-median"` the lower median of the stage-2 slips' `sensed_angle`, none for a finger without
    /// one (its stage-1 or probe angle only bounds the cone from above).
    #[serde(default)]
    pub alpha_mu: Option<f64>,
    /// This finger's friction estimate `tan(alpha_mu)`.
    #[serde(default)]
    pub mu: Option<f64>,
    /// For a finger without a cone estimate (`mu` null) that held under two or more force directions (the
    /// mean sensed force at the end of each stage-1, probe or stage-2 trial it did not slip in): `tan` of
    /// half the largest angle between two of them (version 2; absent otherwise). The contact force of a
    /// contact that holds is inside the cone, and of two directions `a` apart one is at least `a / 2` from
    /// the normal, so the cone's half-angle exceeds `a / 2` whatever the normal is: `mu >= mu_lower_bound`,
    /// with no point estimate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_lower_bound: Option<f64>,
}

/// Parameters that decide the model (recorded so a reader knows how it was made).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelParams {
    /// Slip threshold a_slip (m).
    pub slip_threshold: f64,
    /// Settling time after a force change before the slip reference is taken (s).
    pub settle_s: f64,
    /// Stage-2 search mode: `"sequential"` or `"parallel"`.
    pub mode: String,
    /// Binary-search steps per finger.
    pub search_steps: usize,
    /// How `alpha_mu` was made: `"commanded-min"` (the paper; the default when absent), `"sensed-median"` or
    /// `"sensed-start-median"` ([`FrictionRule::alpha_rule`](super::FrictionRule::alpha_rule)).
    #[serde(default = "commanded_min")]
    pub alpha_rule: String,
    /// The force of eq. 2 that made the normals: `"commanded"` (the paper; the default when absent) or
    /// `"sensed"` (the mean sensed force over the slide).
    #[serde(default = "commanded")]
    pub normal_rule: String,
}

fn commanded_min() -> String {
    "commanded-min".into()
}

fn commanded() -> String {
    "commanded".into()
}

/// Time spent (s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Durations {
    /// Whole exploration.
    pub total_s: f64,
    /// Stage 1 (centre-bound grasp and the regrasp along the normals).
    pub stage1_s: f64,
    /// Stage 2 (search trials, their regrasps, the final regrasp).
    pub stage2_s: f64,
    /// Probes of the fingers that did not slip in stage 1, with their regrasps (0 without probes).
    #[serde(default)]
    pub probe_s: f64,
}

/// Object motion during the exploration, relative to its pose at the start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Displacement {
    /// Largest translation (m).
    pub max_m: f64,
    /// Translation at the end (m).
    pub final_m: f64,
    /// Largest rotation (rad); 0 when measured from the thumb.
    pub max_rotation_rad: f64,
    /// `"marker"` (object tracker) or `"thumb"` (thumb tip, when no marker was seen).
    pub source: String,
}

/// The truth a simulator knows, given by the caller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundTruth {
    /// True surface normal at each initial contact, unit, palm frame at the start, pointing INTO the object.
    pub normals: Vec<[f64; 3]>,
    /// True friction coefficient.
    pub mu: f64,
}

/// Errors of the model against the truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelErrors {
    /// Angle between estimated and true normal, per finger (deg).
    pub normal_deg: Vec<f64>,
    /// Median of `normal_deg` (deg).
    pub normal_deg_median: f64,
    /// Largest of `normal_deg` (deg).
    pub normal_deg_max: f64,
    /// `|mu - mu_true|` of each finger's own estimate (None where the finger was not searched).
    pub finger_mu_abs: Vec<Option<f64>>,
    /// `|mu - mu_true|` of the overall estimate, if there is one.
    pub mu_abs: Option<f64>,
}

fn unit_check(src: &str, field: &str, v: &[f64; 3]) -> Result<()> {
    check_finite(src, field, v)?;
    let n = Vector3::from(*v).norm();
    if (n - 1.0).abs() > 1e-6 {
        return Err(Error::invalid_found(
            src,
            field,
            "a unit vector",
            format!("norm {n}"),
        ));
    }
    Ok(())
}

impl GroundTruth {
    /// Checks the truth against the number of fingers.
    pub fn validate(&self, src: &str, fingers: usize) -> Result<()> {
        if self.normals.len() != fingers {
            return Err(Error::invalid_found(
                src,
                "ground_truth.normals",
                format!("one normal per finger ({fingers})"),
                self.normals.len(),
            ));
        }
        for (i, n) in self.normals.iter().enumerate() {
            unit_check(src, &format!("ground_truth.normals[{i}]"), n)?;
        }
        check_finite(src, "ground_truth.mu", &[self.mu])?;
        if self.mu < 0.0 {
            return Err(Error::invalid_found(
                src,
                "ground_truth.mu",
                "mu >= 0",
                self.mu,
            ));
        }
        Ok(())
    }

    /// The errors of `model` against this truth.
    pub fn errors(&self, fingers: &[FingerModel], mu: Option<f64>) -> ModelErrors {
        let normal_deg: Vec<f64> = fingers
            .iter()
            .zip(&self.normals)
            .map(|(f, n)| {
                super::math::angle_between(&Vector3::from(f.normal), &Vector3::from(*n))
                    .to_degrees()
            })
            .collect();
        let mut sorted = normal_deg.clone();
        sorted.sort_by(f64::total_cmp);
        let k = sorted.len();
        let median = if k == 0 {
            0.0
        } else if k % 2 == 1 {
            sorted[k / 2]
        } else {
            (sorted[k / 2 - 1] + sorted[k / 2]) / 2.0
        };
        ModelErrors {
            normal_deg_median: median,
            normal_deg_max: sorted.last().copied().unwrap_or(0.0),
            normal_deg,
            finger_mu_abs: fingers
                .iter()
                .map(|f| f.mu.map(|m| (m - self.mu).abs()))
                .collect(),
            mu_abs: mu.map(|m| (m - self.mu).abs()),
        }
    }
}

impl ContactModel {
    /// A human-readable summary (angles in degrees, lengths in mm, labelled).
    pub fn summary(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "contact model of `{}`: {} fingers, slip threshold {:.2} mm, {} search",
            self.object,
            self.fingers.len(),
            self.params.slip_threshold * 1e3,
            self.params.mode
        );
        for (i, f) in self.fingers.iter().enumerate() {
            let err = self
                .errors
                .as_ref()
                .map(|e| format!(", normal error {:.2} deg", e.normal_deg[i]))
                .unwrap_or_default();
            let n = f.normal;
            let _ = writeln!(
                s,
                "  {:<8} slipped in stage 1: {:<10}  normal [{:+.3}, {:+.3}, {:+.3}]  alpha_mu {}  mu {}{}",
                f.name,
                if f.slipped_stage1 {
                    "yes"
                } else if f.probe.is_some() {
                    "no, probed"
                } else {
                    "no"
                },
                n[0],
                n[1],
                n[2],
                f.alpha_mu
                    .map(|a| format!("{:.2} deg", a.to_degrees()))
                    .unwrap_or_else(|| "-".into()),
                f.mu.map(|m| format!("{m:.3}")).unwrap_or_else(|| f
                    .mu_lower_bound
                    .map(|b| format!(">= {b:.3}"))
                    .unwrap_or_else(|| "-".into())),
                err
            );
        }
        let _ = writeln!(
            s,
            "  mu = {} ({}){}",
            self.mu
                .map(|m| format!("{m:.3}"))
                .unwrap_or_else(|| match self.mu_lower_bound {
                    Some(b) => format!("unidentified, >= {b:.3}"),
                    None => "unknown (no slip)".into(),
                }),
            self.mu_rule,
            self.errors
                .as_ref()
                .and_then(|e| e.mu_abs)
                .map(|e| format!(", error {e:.3}"))
                .unwrap_or_default()
        );
        let _ = writeln!(
            s,
            "  time {:.2} s (stage 1 {:.2} s, probes {:.2} s, stage 2 {:.2} s), {} trials; object moved up to {:.2} mm ({})",
            self.duration.total_s,
            self.duration.stage1_s,
            self.duration.probe_s,
            self.duration.stage2_s,
            self.trials,
            self.object_displacement.max_m * 1e3,
            self.object_displacement.source
        );
        s
    }

    /// Reads and validates a contact model file; errors name the file and the field.
    pub fn load(path: &Path) -> Result<ContactModel> {
        let m: ContactModel =
            crate::output::read_json_of(path, crate::kind::FileKind::ContactModel)?;
        m.validate(&path.display().to_string())?;
        Ok(m)
    }

    /// Validates and writes the model atomically (pretty JSON).
    pub fn save(&self, path: &Path) -> Result<()> {
        self.validate(&path.display().to_string())?;
        crate::output::write_json_atomic(path, self)
    }

    /// Checks every invariant of the format; `src` names the file in errors.
    pub fn validate(&self, src: &str) -> Result<()> {
        if !CONTACT_MODEL_VERSIONS_READ.contains(&self.version) {
            return Err(Error::invalid_found(src, "version", "1 or 2", self.version));
        }
        if self.version < 2
            && (self.mu_lower_bound.is_some()
                || self.fingers.iter().any(|f| f.mu_lower_bound.is_some()))
        {
            return Err(Error::invalid_found(
                src,
                "mu_lower_bound",
                "no friction lower bounds in a version-1 file",
                "a bound",
            ));
        }
        let n = self.hand.fingers.len();
        if n < 2 {
            return Err(Error::invalid_found(
                src,
                "hand.fingers",
                "at least 2 fingers",
                n,
            ));
        }
        if self.hand.thumb >= n {
            return Err(Error::invalid_found(
                src,
                "hand.thumb",
                format!("a finger index below {n}"),
                self.hand.thumb,
            ));
        }
        if self.fingers.len() != n {
            return Err(Error::invalid_found(
                src,
                "fingers",
                format!("one entry per finger of hand.fingers ({n})"),
                self.fingers.len(),
            ));
        }
        check_finite(src, "object_frame.position", &self.object_frame.position)?;
        check_finite(
            src,
            "object_frame.orientation",
            &self.object_frame.orientation,
        )?;
        let qn = nalgebra::Vector4::from(self.object_frame.orientation).norm();
        if (qn - 1.0).abs() > 1e-6 {
            return Err(Error::invalid_found(
                src,
                "object_frame.orientation",
                "a unit quaternion [x, y, z, w]",
                format!("norm {qn}"),
            ));
        }
        for (i, f) in self.fingers.iter().enumerate() {
            f.validate(src, i, &self.hand.fingers[i])?;
        }
        if let Some(m) = self.mu {
            check_mu(src, "mu", m)?;
        }
        if let Some(m) = self.mu_lower_bound {
            check_mu(src, "mu_lower_bound", m)?;
        }
        self.params.validate(src)?;
        let d = &self.duration;
        check_finite(
            src,
            "duration",
            &[d.total_s, d.stage1_s, d.stage2_s, d.probe_s],
        )?;
        let o = &self.object_displacement;
        check_finite(
            src,
            "object_displacement",
            &[o.max_m, o.final_m, o.max_rotation_rad],
        )?;
        if let Some(gt) = &self.ground_truth {
            gt.validate(src, n)?;
        }
        if let Some(e) = &self.errors {
            check_finite(src, "errors.normal_deg", &e.normal_deg)?;
            if e.normal_deg.len() != n || e.finger_mu_abs.len() != n {
                return Err(Error::invalid_found(
                    src,
                    "errors",
                    format!("one entry per finger ({n})"),
                    e.normal_deg.len(),
                ));
            }
        }
        Ok(())
    }
}

impl FingerModel {
    /// Checks one finger's entry, `fingers[i]`, whose name must be `expected_name` (hand.fingers[i]).
    fn validate(&self, src: &str, i: usize, expected_name: &str) -> Result<()> {
        let f = self;
        let p = |s: &str| format!("fingers[{i}].{s}");
        if f.name != expected_name {
            return Err(Error::invalid_found(
                src,
                p("name"),
                format!("`{}` (hand.fingers[{i}])", expected_name),
                &f.name,
            ));
        }
        check_finite(src, &p("contact_object"), &f.contact_object)?;
        check_finite(src, &p("contact_palm"), &f.contact_palm)?;
        unit_check(
            src,
            &p("initial_force_direction"),
            &f.initial_force_direction,
        )?;
        unit_check(src, &p("normal"), &f.normal)?;
        unit_check(src, &p("normal_object"), &f.normal_object)?;
        if let Some(s) = &f.slip_vector {
            check_finite(src, &p("slip_vector"), s)?;
        }
        if let Some(pr) = &f.probe {
            unit_check(src, &p("probe.direction"), &pr.direction)?;
            check_finite(src, &p("probe.slip_vector"), &pr.slip_vector)?;
            if !(0.0..=std::f64::consts::PI).contains(&pr.tilt) {
                return Err(Error::invalid_found(
                    src,
                    p("probe.tilt"),
                    "an angle in [0, pi] rad",
                    pr.tilt,
                ));
            }
        }
        for (k, s) in f.search.iter().enumerate() {
            let angles = [("angle", Some(s.angle)), ("sensed_angle", s.sensed_angle)];
            for (name, a) in angles {
                let Some(a) = a else { continue };
                let field = p(&format!("search[{k}].{name}"));
                check_finite(src, &field, &[a])?;
                if !(0.0..=std::f64::consts::PI).contains(&a) {
                    return Err(Error::invalid_found(
                        src,
                        field,
                        "an angle in [0, pi] rad",
                        a,
                    ));
                }
            }
        }
        if let Some(a) = f.alpha_mu {
            check_finite(src, &p("alpha_mu"), &[a])?;
            if !(0.0..std::f64::consts::FRAC_PI_2).contains(&a) {
                return Err(Error::invalid_found(
                    src,
                    p("alpha_mu"),
                    "an angle in [0, pi/2) rad",
                    a,
                ));
            }
        }
        if let Some(m) = f.mu {
            check_mu(src, &p("mu"), m)?;
        }
        if let Some(m) = f.mu_lower_bound {
            check_mu(src, &p("mu_lower_bound"), m)?;
            if f.mu.is_some() {
                return Err(Error::invalid_found(
                    src,
                    p("mu_lower_bound"),
                    "a bound only for a finger without a mu estimate",
                    m,
                ));
            }
        }
        Ok(())
    }
}

impl ModelParams {
    /// Checks the estimation parameters.
    fn validate(&self, src: &str) -> Result<()> {
        check_finite(src, "params.slip_threshold", &[self.slip_threshold])?;
        if self.slip_threshold <= 0.0 {
            return Err(Error::invalid_found(
                src,
                "params.slip_threshold",
                "a positive distance (m)",
                self.slip_threshold,
            ));
        }
        check_finite(src, "params.settle_s", &[self.settle_s])?;
        let names: [(&str, &String, &[&str]); 3] = [
            (
                "params.alpha_rule",
                &self.alpha_rule,
                &["commanded-min", "sensed-median", "sensed-start-median"],
            ),
            ("params.mode", &self.mode, &["sequential", "parallel"]),
            (
                "params.normal_rule",
                &self.normal_rule,
                &["commanded", "sensed"],
            ),
        ];
        for (field, value, allowed) in names {
            if !allowed.contains(&value.as_str()) {
                let expected: Vec<String> = allowed.iter().map(|a| format!("`{a}`")).collect();
                return Err(Error::invalid_found(
                    src,
                    field,
                    format!("one of {}", expected.join(", ")),
                    value,
                ));
            }
        }
        Ok(())
    }
}

fn check_mu(src: &str, field: &str, m: f64) -> Result<()> {
    check_finite(src, field, &[m])?;
    if m < 0.0 {
        return Err(Error::invalid_found(src, field, "mu >= 0", m));
    }
    Ok(())
}
