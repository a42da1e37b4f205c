//! The observation stream of an exploration (what the log's channels hold) and the pure slip judgements on
//! it (eq. 5 per reading, [`slip_at`], [`reading_slips`]), shared by the online procedure and
//! [`super::estimate`].

use super::math;
pub use crate::log::msg::{Event, Fingertips, Pose, TipCommand};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// The whole observation stream of an exploration: the log's records, as the log writes and reads them
/// ([`crate::log::msg`]).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Trace {
    /// `/hand/tips`: contact points (palm frame, m), sensed forces (N), touch flags.
    pub tips: Vec<Fingertips>,
    /// `/hand/command`: commanded forces; status `force` or `regrasp` (position control back to the
    /// contacts plus these forces).
    pub commands: Vec<TipCommand>,
    /// `/object/marker`: the marker tracker's object poses.
    pub markers: Vec<Pose>,
    /// `/events`: `explore` `start` / `end` / `abort` / `ground_truth`, `trial_start`, `trial_end`, `slip`,
    /// `regrasp_start`, `regrasp_end` (docs/explore.md).
    pub events: Vec<Event>,
}

/// The parameters that decide a model from a trace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JudgeParams {
    /// Slip threshold a_slip (m).
    pub slip_threshold: f64,
    /// Settling time after a trial starts before the slip reference is taken (s).
    pub settle_s: f64,
    /// Where a finger's cone angle comes from: the smallest commanded angle that slipped (the paper), or
    /// the sensed force of its slipping stage-2 trials (`sensed_slip_angle`, [`slide_start_angle`]).
    pub friction: super::FrictionRule,
    /// Eq. 2 with the mean sensed force over the slide ([`slip_normal`]) instead of the commanded direction.
    pub sensed_normal: bool,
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
    tips: &[Fingertips],
    i: usize,
    t_from: f64,
    t_slip: f64,
    normal: &Vector3<f64>,
) -> Option<f64> {
    sensed_force_sum(tips, i, t_from, t_slip).map(|f| math::angle_between(&f, normal))
}

/// Readings of a slide used by [`slide_start_angle`]: at least this many past a quarter of the slip threshold.
pub const SLIDE_START_MIN_READINGS: usize = 5;

/// The cone half-angle (rad) of finger `i`'s slide between the slip reference at `t_ref` and the detection at
/// `t_slip`, at the start of the slide: the least-squares line of the angle between each touching reading's
/// sensed force and `normal` against the finger's displacement from the reference (relative to the rigid
/// motion of the `anchors`, [`math::rigid_residual`]), taken at zero displacement. Only readings displaced
/// by at least a quarter of `a_slip` count (below it the contact may still be turning from the trial's
/// previous force toward the cone; a quarter of 1.3 mm is three standard deviations of the tip noise in a
/// displacement); with fewer than `SLIDE_START_MIN_READINGS` of them, or no spread in displacement, it is
/// the window mean of `sensed_slip_angle`.
///
/// Why (extension, hx): `normal` is the contact's normal at its initial point, and the cone is measured
/// about it. On a curved face the normal turns as the contact slides: on a convex surface of radius `R` a
/// slide `s` turns the inward normal by `s / R` away from the slide, so the sliding force, which stays on
/// the cone about the local normal, is `s / R` inside the cone about the initial one. The window mean
/// before the detection (about 1 mm into the slide) then reads the cone low by ~2 deg on a 30 mm cylinder
/// (mu 0.07 low at mu 0.9), and more where the slide crosses an edge. The angle at zero displacement is the
/// cone about the initial normal; on a flat face the line is level and both agree.
pub fn slide_start_angle(
    tips: &[Fingertips],
    i: usize,
    anchors: &[usize],
    (t_ref, t_slip): (f64, f64),
    normal: &Vector3<f64>,
    a_slip: f64,
) -> Option<f64> {
    let reference = tips
        .iter()
        .find(|s| s.t >= t_ref && touching_all(s, i, anchors));
    let points: Vec<(f64, f64)> = reference
        .map(|r| {
            tips.iter()
                .filter(|s| s.t > r.t && s.t <= t_slip)
                .filter_map(|s| {
                    let d = anchored_displacement(r, s, i, anchors)?.norm();
                    let f = v3(s.force.get(i)?);
                    (d >= a_slip / 4.0 && f.norm() > 0.0)
                        .then(|| (d, math::angle_between(&f, normal)))
                })
                .collect()
        })
        .unwrap_or_default();
    let start = (points.len() >= SLIDE_START_MIN_READINGS)
        .then(|| math::line_intercept(&points))
        .flatten();
    match start {
        Some(a) => Some(a.clamp(0.0, std::f64::consts::FRAC_PI_2)),
        None => sensed_slip_angle(tips, i, t_ref, t_slip, normal),
    }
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
    reference: &Fingertips,
    sample: &Fingertips,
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
    reference: &Fingertips,
    sample: &Fingertips,
    finger: usize,
    anchors: &[usize],
    a_slip: f64,
) -> Option<Vector3<f64>> {
    anchored_displacement(reference, sample, finger, anchors).filter(|d| math::is_slip(d, a_slip))
}

/// The displacement of `finger` from `reference` to `sample` beyond the object's rigid motion fitted to the
/// `anchors` ([`math::rigid_residual`]); `None` unless the finger and every anchor touch at both readings (a
/// reading without touch has no contact point: the hand reports the tip centre, a tip radius off).
fn anchored_displacement(
    reference: &Fingertips,
    sample: &Fingertips,
    finger: usize,
    anchors: &[usize],
) -> Option<Vector3<f64>> {
    if !touching_all(reference, finger, anchors) || !touching_all(sample, finger, anchors) {
        return None;
    }
    let p0: Vec<Point3<f64>> = reference.position.iter().map(pt).collect();
    let p1: Vec<Point3<f64>> = sample.position.iter().map(pt).collect();
    Some(math::rigid_residual(&p0, &p1, finger, anchors))
}

/// `finger` and every one of the `anchors` touch at reading `s`.
fn touching_all(s: &Fingertips, finger: usize, anchors: &[usize]) -> bool {
    let touching = |j: usize| s.touch.get(j).copied().unwrap_or(false);
    touching(finger) && anchors.iter().all(|&j| touching(j))
}

/// Finger `j` touches at both readings (a reading without touch has no contact point).
fn touching_both(reference: &Fingertips, sample: &Fingertips, j: usize) -> bool {
    let touching = |s: &Fingertips| s.touch.get(j).copied().unwrap_or(false);
    touching(reference) && touching(sample)
}

/// The extensions' checks of a slip (each off in the paper's test; [`reading_slips`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct SlipChecks<'a> {
    /// A stage-1 slip must also show relative to the rigid motion of the anchors and of the other judged
    /// fingers that have not slipped so far in the trial (they hold the object too): a rotation of the
    /// object after one finger's slip moves the far fingers relative to the thumb, not relative to the
    /// fingers still holding.
    pub holding: bool,
    /// An apparent slip that one anchor's own slip explains is not a slip ([`anchor_slip`]).
    pub anchor: bool,
    /// Each finger's force direction in the trial: a displacement is a slip only if it goes along the
    /// force's side, `d . f_i > 0` ([`coulomb_consistent`]). Under Coulomb friction a finger slides along
    /// the tangential part of its force, whatever the normal; an apparent displacement against it comes from
    /// the object's motion (e.g. its rotation after another finger's slip).
    pub coulomb: Option<&'a [Vector3<f64>]>,
}

/// The slips of one reading of a trial (shared by the online procedure and [`super::estimate`]): for each
/// judged finger not yet slipped (`slipped[i]` false) and still judged (`judged(i)`), its displacement relative
/// to the anchors ([`slip_relative`]) if it slipped and passes the `checks`. The decisions use the slipped
/// set as it was before this reading (order-independent).
#[allow(clippy::too_many_arguments)]
pub fn reading_slips(
    reference: &Fingertips,
    sample: &Fingertips,
    searched: &[usize],
    anchors: &[usize],
    slipped: &[bool],
    judged: &dyn Fn(usize) -> bool,
    a_slip: f64,
    checks: &SlipChecks,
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
        if let Some(f) = checks.coulomb.and_then(|f| f.get(i)) {
            if !coulomb_consistent(f, &d) {
                continue;
            }
        }
        if checks.anchor {
            let peers: Vec<usize> = still.iter().copied().filter(|&j| j != i).collect();
            if anchor_slip(reference, sample, i, anchors, &peers, a_slip).is_some() {
                continue;
            }
        }
        if checks.holding {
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

/// The anchor whose own slip explains finger `finger`'s apparent slip, if one does (an extension of eq. 5):
/// an anchor `a` such that, against the rigid motion fitted to the rest of the reference group (the other
/// anchors and the `peers`, the judged fingers still holding; [`math::rigid_residual`]), `finger` has moved
/// by at most `a_slip` and `a` by more. The slip reference assumes that the anchors hold; an anchor that
/// slides (the thumb in stage 1 under a force outside its cone, or one of a probe's three anchors) moves
/// every judged finger relative to it by its own slide, and eq. 2 then turns a vector along the anchor's
/// surface into the judged finger's normal (on the suite of docs/benchmark.md, about a quarter of the normal
/// estimates more than 10 deg off). The rest of the group must be in touch at both readings and hold at least
/// one finger; the object's motion is then the one that the judged finger and the rest agree on.
pub fn anchor_slip(
    reference: &Fingertips,
    sample: &Fingertips,
    finger: usize,
    anchors: &[usize],
    peers: &[usize],
    a_slip: f64,
) -> Option<usize> {
    let touching = |j: usize| {
        touching_both(reference, sample, j)
            && j < reference.position.len()
            && j < sample.position.len()
    };
    if !touching(finger) {
        return None;
    }
    let p0: Vec<Point3<f64>> = reference.position.iter().map(pt).collect();
    let p1: Vec<Point3<f64>> = sample.position.iter().map(pt).collect();
    anchors.iter().copied().find(|&a| {
        let rest: Vec<usize> = anchors
            .iter()
            .chain(peers)
            .copied()
            .filter(|&j| j != a && j != finger && touching(j))
            .collect();
        touching(a)
            && !rest.is_empty()
            && !math::is_slip(&math::rigid_residual(&p0, &p1, finger, &rest), a_slip)
            && math::is_slip(&math::rigid_residual(&p0, &p1, a, &rest), a_slip)
    })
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
    tips: &[Fingertips],
    t_ref: f64,
    t_slip: f64,
    finger: usize,
    anchors: &[usize],
    d: &Vector3<f64>,
) -> Vector3<f64> {
    let win: Vec<&Fingertips> = tips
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
pub fn is_reference(s: &Fingertips, t_start: f64, settle_s: f64) -> bool {
    is_reference_time(s.t, t_start, settle_s) && s.touch.iter().all(|&t| t)
}

/// True when an anchor in touch at `sample` is farther than `limit` (m) from its position at `reference`:
/// the anchors press inside their cones and move with the object, so this is the object moving (the
/// absolute tip motion, not relative to the thumb; a reading without touch is not judged).
pub fn anchors_moved(
    reference: &Fingertips,
    sample: &Fingertips,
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

/// A finger's slip in a trial: its slip vector (m, palm frame), the time of the reading that passed the
/// threshold and the time of the trial's reference reading (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slip {
    /// The slip vector (refined over the slide with `slip.refine`).
    pub d: Vector3<f64>,
    /// When the slip was detected.
    pub t: f64,
    /// The trial's reference reading.
    pub t_ref: f64,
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

/// The sum of the sensed forces of finger `i` over the touching readings in
/// `[max(t_from, t_slip - SENSED_WINDOW_S), t_slip]` (the direction of their mean); `None` without such a
/// reading or if it is zero.
pub fn sensed_force_sum(
    tips: &[Fingertips],
    i: usize,
    t_from: f64,
    t_slip: f64,
) -> Option<Vector3<f64>> {
    let t0 = t_from.max(t_slip - SENSED_WINDOW_S);
    let (sum, count) = tips
        .iter()
        .filter(|s| s.t >= t0 && s.t <= t_slip && s.touch.get(i).copied().unwrap_or(false))
        .fold((Vector3::zeros(), 0usize), |(a, c), s| {
            (a + v3(&s.force[i]), c + 1)
        });
    (count > 0 && sum.norm() > 0.0).then_some(sum)
}

/// The outcome of a slip, `(slip vector, normal)`, by eq. 2 with the commanded direction `commanded` (the
/// paper) or, with `sensed`, with the mean sensed force over the slide (`sensed_force_sum`).
///
/// The paper's form takes the commanded force `f_ci`; it is exact only if the finger slides along the
/// tangential part of its command. A finger that is not a pure force source (impedance, balancing, joint
/// damping) slides up to tens of degrees off it, and eq. 2 turns a slide `phi` off the command into a normal
/// error of about `atan(tan(theta) sin(phi))`, `theta` the command's angle to the normal: a probe tilted
/// 60 deg makes that error 1.7 times `sin(phi)`. The sliding contact's own force is the physically right
/// input: under Coulomb friction it lies in the plane of the normal and the slide (kinetic friction opposes
/// the slide), so `f - (f . s) s` is the normal whatever the command, with an error of about
/// `atan(tan(alpha_mu) sin(phi))` only, `alpha_mu` the cone's half-angle. Falls back to the commanded
/// direction without a touching reading in the window.
pub fn slip_normal(
    tips: &[Fingertips],
    i: usize,
    commanded: &Vector3<f64>,
    slip: Option<Slip>,
    sensed: bool,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let s = slip?;
    let force = if sensed {
        sensed_force_sum(tips, i, s.t_ref, s.t).unwrap_or(*commanded)
    } else {
        *commanded
    };
    math::normal_from_slip(&force, &s.d).map(|n| (s.d, n))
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
    /// Cone angles from the sensed force at slips, by either sensed rule (absent in older logs: false, the
    /// commanded angle).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensed_friction: Option<bool>,
    /// The friction rule (absent in older logs: `sensed` or `commanded` as `sensed_friction` says).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction_rule: Option<super::FrictionRule>,
    /// Normals (eq. 2) from the sensed force over the slide (absent in older logs: false, the commanded
    /// direction).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensed_normal: Option<bool>,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Finger 0 slides along x on a convex face of radius `r` (its force on the cone about the local
    /// normal, `alpha - s / r` from the initial normal z) after a stick phase whose force still turns
    /// toward the cone; fingers 1-3 hold still. Readings every 1 ms.
    fn curved_slide(alpha: f64, r: f64, slide_readings: usize) -> Vec<Fingertips> {
        let reading = |t: f64, x: f64, a: f64| Fingertips {
            t,
            position: vec![
                [x, 0.0, 0.0],
                [0.0, 0.03, 0.0],
                [0.0, -0.03, 0.0],
                [-0.05, 0.0, 0.0],
            ],
            force: vec![
                [a.sin(), 0.0, a.cos()],
                [0.0, 0.0, 1.0],
                [0.0, 0.0, 1.0],
                [0.0, 0.0, -1.0],
            ],
            touch: vec![true; 4],
        };
        let mut tips: Vec<Fingertips> = (0..10)
            .map(|k| reading(k as f64 * 1e-3, 0.0, alpha * k as f64 / 10.0))
            .collect();
        for k in 0..slide_readings {
            let s = (k + 1) as f64 * 1.4e-3 / slide_readings as f64;
            tips.push(reading((10 + k) as f64 * 1e-3, s, alpha - s / r));
        }
        tips
    }

    #[test]
    fn slide_start_angle_reads_the_cone_about_the_initial_normal_on_a_curved_face() {
        let (alpha, r) = (40f64.to_radians(), 0.03);
        let tips = curved_slide(alpha, r, 40);
        let t_slip = tips.last().unwrap().t;
        let n = Vector3::z();
        let start = slide_start_angle(&tips, 0, &[1, 2, 3], (0.0, t_slip), &n, 1.3e-3).unwrap();
        assert!((start - alpha).abs() < 1e-9, "{} deg", start.to_degrees());
        // the window mean reads the cone low by the normal's turn over the slide (~2 deg here)
        let mean = sensed_slip_angle(&tips, 0, 0.0, t_slip, &n).unwrap();
        assert!(
            mean < alpha - 1f64.to_radians(),
            "{} deg",
            mean.to_degrees()
        );
        // on a flat face (r -> infinity) both read the cone
        let flat = curved_slide(alpha, 1e9, 40);
        let a = slide_start_angle(&flat, 0, &[1, 2, 3], (0.0, t_slip), &n, 1.3e-3).unwrap();
        assert!((a - alpha).abs() < 1e-6);
    }

    #[test]
    fn slide_start_angle_falls_back_to_the_window_mean_on_a_short_slide() {
        let tips = curved_slide(35f64.to_radians(), 0.03, 3);
        let t_slip = tips.last().unwrap().t;
        let n = Vector3::z();
        assert_eq!(
            slide_start_angle(&tips, 0, &[1, 2, 3], (0.0, t_slip), &n, 1.3e-3),
            sensed_slip_angle(&tips, 0, 0.0, t_slip, &n)
        );
    }
}
