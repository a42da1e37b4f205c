//! Per-run metrics: contact loss (paper eq. 10) and the tracking errors e_rot, e_pos (eq. 11).
//!
//! # From sums over samples to time averages
//! Eq. 10 and 11 sum over time samples and divide by the duration `T`. The samples of a real log are not
//! exactly uniform (a dropped marker frame, a late tick), so every sample is weighted by the time it stands
//! for, zero-order hold: sample `k` holds until sample `k + 1`; the last sample holds for the mean sampling
//! period of its series. With uniform sampling every weight is equal and the weighted mean is exactly the
//! paper's sum divided by the number of samples. See [`hold_weights`].
//!
//! # The evaluation window
//! The window is the time span of the desired object trajectory (`t`, i.e. the `/object/desired` samples):
//! fingertip samples outside `[t[0], t[last]]` (pre-grasp, lift) do not count.

use crate::error::{check_finite, Error, Result};
use nalgebra::{Isometry3, Vector3};

/// Default touch threshold `a_f` of eq. 10 (N): a fingertip force sensor reading of more than 0.5 N means
/// touch. 0.5 N is ~10x the noise of an OptoForce OMD sensor and well below the 2-10 N grasp forces.
pub const DEFAULT_TOUCH_THRESHOLD: f64 = 0.5;

/// The method of a run: the paper's haptic exploration + GFO, or the virtual-spring baseline.
pub const METHODS: [&str; 2] = ["baseline", "exploration"];

/// The time series of one manipulation run, as the metrics need them. SI units, palm frame.
#[derive(Debug, Clone, PartialEq)]
pub struct RunData {
    /// Which run this is and how it ended.
    pub label: RunLabel,
    /// Sample times of the desired trajectory (s since run start), non-decreasing.
    pub t: Vec<f64>,
    /// Desired object pose at each `t`.
    pub desired: Vec<Isometry3<f64>>,
    /// Actual (marker-tracked) object pose at each `t`: the latest marker sample at or before `t[k]`, or the
    /// first marker sample while none has arrived yet (see [`sample_previous`]).
    pub actual: Vec<Isometry3<f64>>,
    /// Sample times of the fingertip force readings (s since run start), non-decreasing.
    pub tip_t: Vec<f64>,
    /// Fingertip force sensor readings (N) at each `tip_t`, one vector per finger, same finger count
    /// throughout.
    pub tip_forces: Vec<Vec<Vector3<f64>>>,
}

/// What identifies a run and how it ended: shared by the data read from a log ([`RunData`]) and the
/// evaluated run ([`super::RunRecord`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RunLabel {
    /// Where the run came from (the log file), for messages and the per-run table.
    pub source: String,
    /// Object name (e.g. `obj1`).
    pub object: String,
    /// Task name (e.g. `task2`).
    pub task: String,
    /// `"exploration"` or `"baseline"`.
    pub method: String,
    /// Seed of the run's variations, if recorded.
    pub seed: Option<u64>,
    /// The run failed (object lost); failed runs are counted, not averaged (paper Sec. V-E).
    pub failed: bool,
    /// Why the run failed, if it did and the log says.
    pub failure_reason: Option<String>,
}

/// The metrics of one run, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunMetrics {
    /// Contact loss (eq. 10 as a loss): `1 - (time in touch) / (n T)`, a fraction in [0, 1].
    pub contact_loss: f64,
    /// Mean angle between the actual and desired object x axes (rad), eq. 11.
    pub e_rot: f64,
    /// Mean Euclidean distance between actual and desired object positions (m), eq. 11.
    pub e_pos: f64,
    /// Duration of the evaluation window (s).
    pub duration: f64,
    /// Number of pose samples used.
    pub pose_samples: usize,
    /// Number of fingertip samples used (inside the window).
    pub tip_samples: usize,
}

/// Zero-order-hold weights of samples at times `t` (non-decreasing): `w[k] = t[k+1] - t[k]`, the last sample
/// gets the mean period `(t[last] - t[0]) / (len - 1)`. If all times coincide (or there is one sample), all
/// weights are 1. Uniform sampling gives equal weights, so a weighted mean is the plain sample mean.
pub fn hold_weights(t: &[f64]) -> Vec<f64> {
    let n = t.len();
    if n == 0 {
        return Vec::new();
    }
    let span = t[n - 1] - t[0];
    if n == 1 || span <= 0.0 {
        return vec![1.0; n];
    }
    let mut w: Vec<f64> = t.windows(2).map(|p| p[1] - p[0]).collect();
    w.push(span / (n - 1) as f64);
    w
}

/// Weighted mean `sum(w v) / sum(w)`; `None` for no samples.
fn weighted_mean(w: &[f64], v: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut s, mut sw) = (0.0, 0.0);
    for (wk, vk) in w.iter().zip(v) {
        s += wk * vk;
        sw += wk;
    }
    (sw > 0.0).then(|| s / sw)
}

/// Heaviside of eq. 10 as a strict inequality: a finger touches when `||f|| > a_f`.
pub fn in_touch(f: &Vector3<f64>, a_f: f64) -> bool {
    f.norm() > a_f
}

/// Contact loss, eq. 10 turned into a loss: `1 - sum_k w_k sum_i H(||f_ik|| - a_f) / (n sum_k w_k)`, a
/// fraction in [0, 1] (x100 for percent). `t` and `forces` are the fingertip samples (zero-order-hold
/// weights, [`hold_weights`]); `n` is the number of fingers. `None` without samples or fingers.
pub fn contact_loss(t: &[f64], forces: &[Vec<Vector3<f64>>], a_f: f64) -> Option<f64> {
    let n = forces.first()?.len();
    if n == 0 || t.len() != forces.len() {
        return None;
    }
    let w = hold_weights(t);
    let touch = weighted_mean(
        &w,
        forces
            .iter()
            .map(|fs| fs.iter().filter(|f| in_touch(f, a_f)).count() as f64 / n as f64),
    )?;
    Some((1.0 - touch).clamp(0.0, 1.0))
}

/// Angle (rad) between the unit x axes of two object poses (eq. 11, orientation part): `atan2(|a x b|, a.b)`,
/// accurate near 0 and pi.
pub fn x_axis_angle(actual: &Isometry3<f64>, desired: &Isometry3<f64>) -> f64 {
    let a = actual.rotation * Vector3::x();
    let b = desired.rotation * Vector3::x();
    a.cross(&b).norm().atan2(a.dot(&b))
}

/// Euclidean distance (m) between the positions of two poses (eq. 11, position part).
pub fn position_distance(actual: &Isometry3<f64>, desired: &Isometry3<f64>) -> f64 {
    (actual.translation.vector - desired.translation.vector).norm()
}

/// e_rot, eq. 11: time average of [`x_axis_angle`] over samples at `t` (rad). `None` without samples.
pub fn rotation_error(
    t: &[f64],
    desired: &[Isometry3<f64>],
    actual: &[Isometry3<f64>],
) -> Option<f64> {
    time_average(t, desired, actual, x_axis_angle)
}

/// e_pos, eq. 11: time average of [`position_distance`] over samples at `t` (m). `None` without samples.
pub fn position_error(
    t: &[f64],
    desired: &[Isometry3<f64>],
    actual: &[Isometry3<f64>],
) -> Option<f64> {
    time_average(t, desired, actual, position_distance)
}

/// Time average (eq. 11) of `error(actual, desired)` over the samples at `t`, each held until the next.
fn time_average(
    t: &[f64],
    desired: &[Isometry3<f64>],
    actual: &[Isometry3<f64>],
    error: fn(&Isometry3<f64>, &Isometry3<f64>) -> f64,
) -> Option<f64> {
    weighted_mean(
        &hold_weights(t),
        actual.iter().zip(desired).map(|(a, d)| error(a, d)),
    )
}

/// For each query time, the index of the latest sample at or before it (`sample_t` non-decreasing), or 0
/// while no sample has arrived yet (the nearest one then is the first). Empty if there are no samples.
pub fn sample_previous(query_t: &[f64], sample_t: &[f64]) -> Vec<usize> {
    if sample_t.is_empty() {
        return Vec::new();
    }
    query_t
        .iter()
        .map(|&q| sample_t.partition_point(|&s| s <= q).saturating_sub(1))
        .collect()
}

fn check_sorted(source: &str, field: &str, t: &[f64]) -> Result<()> {
    check_finite(source, field, t)?;
    if let Some(k) = t.windows(2).position(|p| p[1] < p[0]) {
        return Err(Error::invalid_found(
            source,
            format!("{field}[{}]", k + 1),
            "non-decreasing sample times",
            format!("{} after {}", t[k + 1], t[k]),
        ));
    }
    Ok(())
}

fn check_pose(source: &str, field: &str, k: usize, p: &Isometry3<f64>) -> Result<()> {
    let v = p.translation.vector;
    let q = p.rotation.coords;
    check_finite(
        source,
        &format!("{field}[{k}]"),
        &[v.x, v.y, v.z, q.x, q.y, q.z, q.w],
    )
}

impl RunData {
    /// Checks lengths, time order and finiteness; names `source` and the field on error.
    pub fn validate(&self) -> Result<()> {
        let s = self.label.source.as_str();
        if !METHODS.contains(&self.label.method.as_str()) {
            return Err(Error::invalid_found(
                s,
                "method",
                "\"exploration\" or \"baseline\"",
                format!("{:?}", self.label.method),
            ));
        }
        check_sorted(s, "/object/desired t", &self.t)?;
        check_sorted(s, "/hand/tips t", &self.tip_t)?;
        for (name, v) in [
            ("/object/desired", &self.desired),
            ("/object/marker", &self.actual),
        ] {
            if v.len() != self.t.len() {
                return Err(Error::invalid_found(
                    s,
                    name,
                    format!("one pose per desired sample ({})", self.t.len()),
                    v.len(),
                ));
            }
            for (k, p) in v.iter().enumerate() {
                check_pose(s, name, k, p)?;
            }
        }
        if self.tip_forces.len() != self.tip_t.len() {
            return Err(Error::invalid_found(
                s,
                "/hand/tips force",
                format!("one reading per tip sample ({})", self.tip_t.len()),
                self.tip_forces.len(),
            ));
        }
        let n = self.tip_forces.first().map_or(0, Vec::len);
        for (k, fs) in self.tip_forces.iter().enumerate() {
            if fs.len() != n || n == 0 {
                return Err(Error::invalid_found(
                    s,
                    format!("/hand/tips[{k}].force"),
                    format!("the same non-zero finger count in every sample ({n})"),
                    fs.len(),
                ));
            }
            for (i, f) in fs.iter().enumerate() {
                if !f.iter().all(|x| x.is_finite()) {
                    check_finite(s, &format!("/hand/tips[{k}].force[{i}]"), f.as_slice())?;
                }
            }
        }
        Ok(())
    }

    /// Computes contact loss, e_rot and e_pos over the evaluation window (the span of `t`); `a_f` is the
    /// touch threshold (N). Errors (naming the source) on invalid data, no pose samples, or no fingertip
    /// sample inside the window.
    pub fn metrics(&self, a_f: f64) -> Result<RunMetrics> {
        self.validate()?;
        let s = self.label.source.as_str();
        if self.t.is_empty() {
            return Err(Error::invalid(
                s,
                "/object/desired",
                "at least one desired pose sample",
            ));
        }
        let (t0, t1) = (self.t[0], self.t[self.t.len() - 1]);
        let lo = self.tip_t.partition_point(|&x| x < t0);
        let hi = self.tip_t.partition_point(|&x| x <= t1);
        let contact_loss = contact_loss(&self.tip_t[lo..hi], &self.tip_forces[lo..hi], a_f)
            .ok_or_else(|| {
                Error::invalid_found(
                    s,
                    "/hand/tips",
                    format!(
                        "fingertip samples within the desired trajectory's span [{t0}, {t1}] s"
                    ),
                    "none",
                )
            })?;
        let e_rot = rotation_error(&self.t, &self.desired, &self.actual).unwrap_or(0.0);
        let e_pos = position_error(&self.t, &self.desired, &self.actual).unwrap_or(0.0);
        Ok(RunMetrics {
            contact_loss,
            e_rot,
            e_pos,
            duration: t1 - t0,
            pose_samples: self.t.len(),
            tip_samples: hi - lo,
        })
    }
}

/// Orientation of each pose relative to `reference`, as a rotation vector in the palm frame (rad):
/// `log(R_k R_ref^T)`; its components are the rotations about the palm x, y and z axes (Fig. 8's measure).
pub fn relative_rotation_vectors(
    poses: &[Isometry3<f64>],
    reference: &Isometry3<f64>,
) -> Vec<Vector3<f64>> {
    poses
        .iter()
        .map(|p| (p.rotation * reference.rotation.inverse()).scaled_axis())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn hold_weights_uniform_and_not() {
        assert_eq!(hold_weights(&[0.0, 1.0, 2.0]), vec![1.0, 1.0, 1.0]);
        assert_eq!(hold_weights(&[0.0, 1.0, 3.0]), vec![1.0, 2.0, 1.5]);
        assert_eq!(hold_weights(&[2.0]), vec![1.0]);
        assert!(hold_weights(&[]).is_empty());
    }

    #[test]
    fn touch_is_strict() {
        assert!(!in_touch(&Vector3::new(0.5, 0.0, 0.0), 0.5));
        assert!(in_touch(&Vector3::new(0.5001, 0.0, 0.0), 0.5));
    }

    #[test]
    fn previous_sample_lookup() {
        let s = [0.0, 0.1, 0.2];
        assert_eq!(
            sample_previous(&[-1.0, 0.0, 0.05, 0.1, 0.25], &s),
            vec![0, 0, 0, 1, 2]
        );
        assert!(sample_previous(&[0.0], &[]).is_empty());
    }

    #[test]
    fn x_axis_angle_ignores_roll_about_x() {
        let d = Isometry3::identity();
        let roll = Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.7),
        );
        assert!(x_axis_angle(&roll, &d).abs() < 1e-12);
        let yaw = Isometry3::from_parts(
            Translation3::new(0.0, 0.03, 0.04),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3),
        );
        assert!((x_axis_angle(&yaw, &d) - 0.3).abs() < 1e-12);
        assert!((position_distance(&yaw, &d) - 0.05).abs() < 1e-12);
    }
}
