//! Pose DMPs of the virtual object frame: the paper's 9 DMPs (position + x and z axes, re-orthonormalised
//! on rollout) or 3 position DMPs + one quaternion DMP (Ude et al. 2014); learning, rollout, errors.

use super::demo::{rotation_from_axes, Demo};
use super::dynamics::{self, Basis, Constants, MAX_STEP};
use crate::{Error, Result};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// How the orientation is encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Encoding {
    /// The paper's 9 DMPs: position, x axis and z axis of the rotation matrix (Sec. IV-C).
    Axes,
    /// 3 position DMPs and one quaternion DMP (Ude et al. 2014).
    Quaternion,
}

impl Encoding {
    /// Dimension of the DMP state `y` as stored (9 for axes, 7 = position + quaternion x y z w).
    pub fn state_dims(self) -> usize {
        match self {
            Encoding::Axes => 9,
            Encoding::Quaternion => 7,
        }
    }
    /// Number of forcing terms (weight rows): 9 for axes, 6 = 3 position + 3 angular for quaternion.
    pub fn forcing_dims(self) -> usize {
        match self {
            Encoding::Axes => 9,
            Encoding::Quaternion => 6,
        }
    }
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Encoding::Axes => "axes",
            Encoding::Quaternion => "quaternion",
        }
    }
}

impl std::str::FromStr for Encoding {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "axes" => Ok(Encoding::Axes),
            "quaternion" => Ok(Encoding::Quaternion),
            _ => Err(format!("expected `axes` or `quaternion`, found `{s}`")),
        }
    }
}

/// A learned pose DMP (the pure-math part of a model file).
#[derive(Clone, Debug, PartialEq)]
pub struct PoseDmp {
    /// Orientation encoding.
    pub encoding: Encoding,
    /// Formulation constants.
    pub constants: Constants,
    /// Basis functions (count `N`).
    pub basis: Basis,
    /// Forcing weights, one row of `N` per forcing dimension.
    pub weights: Vec<Vec<f64>>,
    /// Demonstrated duration (the default `tau`), seconds.
    pub duration: f64,
    /// Demonstrated start pose.
    pub start: Isometry3<f64>,
    /// Demonstrated goal pose.
    pub goal: Isometry3<f64>,
}

/// Orthogonality drift of the raw 9-DMP axes before re-orthonormalisation (max over a rollout).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Drift {
    /// max |x . z|.
    pub max_dot: f64,
    /// max | |x| - 1 |.
    pub max_x_norm: f64,
    /// max | |z| - 1 |.
    pub max_z_norm: f64,
}

impl Drift {
    fn update(&mut self, x: &Vector3<f64>, z: &Vector3<f64>) {
        self.max_dot = self.max_dot.max(x.dot(z).abs());
        self.max_x_norm = self.max_x_norm.max((x.norm() - 1.0).abs());
        self.max_z_norm = self.max_z_norm.max((z.norm() - 1.0).abs());
    }
}

/// A rollout: output times (from 0), poses, and for the axes encoding the orthogonality drift.
#[derive(Clone, Debug, PartialEq)]
pub struct Rollout {
    /// Times, seconds from the start.
    pub t: Vec<f64>,
    /// Poses (orthonormal rotations).
    pub poses: Vec<Isometry3<f64>>,
    /// Drift of the raw axes (axes encoding only).
    pub drift: Option<Drift>,
}

impl Rollout {
    /// The rollout as a [`Demo`].
    pub fn to_demo(&self) -> Demo {
        Demo {
            t: self.t.clone(),
            poses: self.poses.clone(),
        }
    }
}

/// The pose-error measures of a reproduction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseErrors {
    /// Position RMSE, metres.
    pub position_rmse: f64,
    /// Orientation RMSE (rotation angle of `q_ref^-1 q`), radians.
    pub orientation_rmse: f64,
    /// Largest position error, metres.
    pub position_max: f64,
    /// Largest orientation error, radians.
    pub orientation_max: f64,
}

/// Position and orientation errors between two equally long pose sequences.
pub fn pose_errors(reference: &[Isometry3<f64>], poses: &[Isometry3<f64>]) -> PoseErrors {
    let n = reference.len().min(poses.len()).max(1) as f64;
    let (mut sp, mut so, mut mp, mut mo) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (a, b) in reference.iter().zip(poses) {
        let dp = (a.translation.vector - b.translation.vector).norm();
        let dr = a.rotation.angle_to(&b.rotation);
        sp += dp * dp;
        so += dr * dr;
        mp = mp.max(dp);
        mo = mo.max(dr);
    }
    PoseErrors {
        position_rmse: (sp / n).sqrt(),
        orientation_rmse: (so / n).sqrt(),
        position_max: mp,
        orientation_max: mo,
    }
}

/// Orientation error of the quaternion DMP (Ude et al. 2014): `e = 2 log(g * q^-1)`, the rotation vector of
/// `g q^-1` (shortest rotation, so the sign of either quaternion does not matter).
pub fn quat_error(g: &UnitQuaternion<f64>, q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let r = g.quaternion() * q.quaternion().conjugate();
    let (w, v) = if r.w < 0.0 {
        (-r.w, -r.imag())
    } else {
        (r.w, r.imag())
    };
    let n = v.norm();
    if n < 1e-12 {
        // 2 atan2(n, w) / n -> 2 / w as n -> 0
        v * (2.0 / w.max(1e-300))
    } else {
        v * (2.0 * n.atan2(w) / n)
    }
}

/// One step of orientation integration on SO(3) (Ude et al. 2014): `q <- exp(dt/2 * omega) * q`, with
/// `omega` the angular velocity in the palm frame. The product is renormalised, so the result is a unit
/// quaternion to machine precision whatever the number of steps.
pub fn quat_step(q: &UnitQuaternion<f64>, omega: &Vector3<f64>, dt: f64) -> UnitQuaternion<f64> {
    let th = omega.norm() * dt;
    let half = 0.5 * th;
    let (c, k) = if th < 1e-9 {
        (1.0 - half * half * 0.5, 0.5 * dt)
    } else {
        (half.cos(), half.sin() / omega.norm())
    };
    let d = nalgebra::Quaternion::new(c, omega.x * k, omega.y * k, omega.z * k);
    UnitQuaternion::new_normalize(d * q.quaternion())
}

/// Angular velocities of a quaternion sequence, palm frame: `omega_k = 2 log(q_{k+1} q_{k-1}^-1) /
/// (t_{k+1} - t_{k-1})` inside, one-sided at the ends.
pub fn angular_velocities(t: &[f64], q: &[UnitQuaternion<f64>]) -> Vec<Vector3<f64>> {
    let n = q.len();
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            if a == b {
                Vector3::zeros()
            } else {
                quat_error(&q[b], &q[a]) / (t[b] - t[a])
            }
        })
        .collect()
}

/// The 9-DMP state of a pose: position, x axis, z axis (first and third rotation-matrix columns).
pub fn axes_state(p: &Isometry3<f64>) -> [f64; 9] {
    let m = p.rotation.to_rotation_matrix();
    let (x, z) = (m.matrix().column(0), m.matrix().column(2));
    let v = p.translation.vector;
    [v.x, v.y, v.z, x[0], x[1], x[2], z[0], z[1], z[2]]
}

/// Options of learning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LearnOptions {
    /// Orientation encoding.
    pub encoding: Encoding,
    /// Basis functions per dimension.
    pub basis: usize,
    /// Constants.
    pub constants: Constants,
}

/// Default number of basis functions per dimension (for a 16 s demo: one per 0.4 s).
pub const DEFAULT_BASIS: usize = 40;

impl Default for LearnOptions {
    fn default() -> Self {
        LearnOptions {
            encoding: Encoding::Quaternion,
            basis: DEFAULT_BASIS,
            constants: Constants::default(),
        }
    }
}

impl PoseDmp {
    /// Learns a pose DMP from one demonstration by ridge regression (docs/dmp.md, eq. 4-5). The demo must
    /// be valid ([`Demo::validate`]); `tau` is its duration, `y0` its first and `g` its last pose.
    pub fn learn(demo: &Demo, opt: &LearnOptions) -> Result<PoseDmp> {
        demo.validate("demonstration")?;
        if !(2..=dynamics::MAX_BASIS).contains(&opt.basis) {
            return Err(Error::invalid_found(
                "options",
                "basis",
                format!("2 to {} basis functions", dynamics::MAX_BASIS),
                opt.basis,
            ));
        }
        opt.constants.validate("options")?;
        let c = opt.constants;
        let d = demo.rebased();
        let tau = d.duration();
        let n = d.t.len();
        if n.saturating_mul(opt.basis) > dynamics::MAX_REGRESSORS {
            return Err(Error::invalid_found(
                "options",
                "basis",
                format!(
                    "demonstration samples x basis functions at most {:e} (a lower --rate or fewer basis functions)",
                    dynamics::MAX_REGRESSORS as f64
                ),
                format!("{n} x {}", opt.basis),
            ));
        }
        let basis = Basis::new(&c, opt.basis);
        let nb = basis.len();
        let mut phi = vec![vec![0.0; nb]; n];
        let ranges: Vec<std::ops::Range<usize>> =
            d.t.iter()
                .zip(phi.iter_mut())
                .map(|(&t, r)| basis.regressors(dynamics::phase(&c, t, tau), r))
                .collect();
        let fdims = opt.encoding.forcing_dims();
        let mut targets = vec![vec![0.0; fdims]; n];
        // Cartesian dimensions: 3 (position) or 9 (position + axes).
        let cart = if opt.encoding == Encoding::Axes { 9 } else { 3 };
        let states: Vec<[f64; 9]> = d.poses.iter().map(axes_state).collect();
        for i in 0..cart {
            let y: Vec<f64> = states.iter().map(|s| s[i]).collect();
            let (yd, ydd) = dynamics::derivatives(&d.t, &y);
            let g = y[n - 1];
            for k in 0..n {
                targets[k][i] = dynamics::target(&c, g - y[k], yd[k], ydd[k], tau);
            }
        }
        if opt.encoding == Encoding::Quaternion {
            let q: Vec<UnitQuaternion<f64>> = d.poses.iter().map(|p| p.rotation).collect();
            let w = angular_velocities(&d.t, &q);
            let g = q[n - 1];
            for j in 0..3 {
                let wj: Vec<f64> = w.iter().map(|v| v[j]).collect();
                let (wd, _) = dynamics::derivatives(&d.t, &wj);
                for k in 0..n {
                    let e = quat_error(&g, &q[k])[j];
                    targets[k][3 + j] = dynamics::target(&c, e, wj[k], wd[k], tau);
                }
            }
        }
        let weights = dynamics::ridge_fit(&c, &phi, &ranges, &targets, nb);
        Ok(PoseDmp {
            encoding: opt.encoding,
            constants: c,
            basis,
            weights,
            duration: tau,
            start: d.poses[0],
            goal: d.poses[n - 1],
        })
    }

    /// Learns from several demonstrations averaged in phase ([`super::demo::average_in_phase`], sampled at
    /// the densest demo's sample count).
    pub fn learn_many(demos: &[Demo], opt: &LearnOptions) -> Result<PoseDmp> {
        for (i, d) in demos.iter().enumerate() {
            d.validate(&format!("demonstration {i}"))?;
        }
        let samples = demos.iter().map(|d| d.t.len()).max().unwrap_or(0);
        let avg = super::demo::average_in_phase(demos, samples)?;
        PoseDmp::learn(&avg, opt)
    }

    /// Rolls the DMP out from `start` to `goal` over `duration` seconds at `rate` Hz (samples at `k / rate`
    /// plus the end). Semi-implicit Euler with an inner step `<= 1 ms` (docs/dmp.md, eq. 6).
    pub fn rollout(
        &self,
        start: &Isometry3<f64>,
        goal: &Isometry3<f64>,
        duration: f64,
        rate: f64,
    ) -> Rollout {
        let (times, _) = dynamics::sample_times(duration, rate, MAX_STEP);
        self.rollout_at(start, goal, duration, &times)
    }

    /// Rolls out with the demonstrated start, goal and duration at the demo's own sample times (`times`, from 0).
    pub fn reproduce(&self, times: &[f64]) -> Rollout {
        self.rollout_at(&self.start, &self.goal, self.duration, times)
    }

    /// Rollout sampled at arbitrary increasing `times` (from 0, seconds); between samples the state is
    /// integrated with equal inner steps no longer than 1 ms.
    pub fn rollout_at(
        &self,
        start: &Isometry3<f64>,
        goal: &Isometry3<f64>,
        duration: f64,
        times: &[f64],
    ) -> Rollout {
        let c = &self.constants;
        let tau = duration;
        let nb = self.basis.len();
        let mut phi = vec![0.0; nb];
        let axes = self.encoding == Encoding::Axes;
        let cart = if axes { 9 } else { 3 };
        let s0 = axes_state(start);
        let sg = axes_state(goal);
        let mut y = [0.0; 9];
        y[..cart].copy_from_slice(&s0[..cart]);
        let mut z = [0.0; 9];
        let mut q = start.rotation;
        let qg = goal.rotation;
        let mut eta = Vector3::zeros();
        let mut drift = Drift::default();
        let mut poses = Vec::with_capacity(times.len());
        let mut t = 0.0;
        let index_rate = (nb - 1) as f64 / tau;
        // the phase: in closed form whenever the inner step h changes (at the start, and for a shorter last
        // interval), otherwise carried from step to step by the exact per-step factor exp(-alpha_s h / tau)
        let mut s = 1.0;
        let (mut last_h, mut decay) = (f64::NAN, 1.0);
        for &target_t in times {
            let span = target_t - t;
            if span > 0.0 {
                let steps = (span / MAX_STEP - 1e-9).ceil().max(1.0) as usize;
                let h = span / steps as f64;
                if h != last_h {
                    decay = (-c.alpha_s * h / tau).exp();
                    s = dynamics::phase(c, t, tau);
                    last_h = h;
                }
                for _ in 0..steps {
                    let act = self.basis.regressors_near(s, t * index_rate, &mut phi);
                    s *= decay;
                    for i in 0..cart {
                        let f = dynamics::forcing(&phi, &self.weights[i], act.clone());
                        z[i] += h / tau * dynamics::transform(c, sg[i] - y[i], z[i], f);
                        y[i] += h / tau * z[i];
                    }
                    if !axes {
                        let e = quat_error(&qg, &q);
                        for j in 0..3 {
                            let f = dynamics::forcing(&phi, &self.weights[3 + j], act.clone());
                            eta[j] += h / tau * dynamics::transform(c, e[j], eta[j], f);
                        }
                        q = quat_step(&q, &(eta / tau), h);
                    }
                    t += h;
                }
                t = target_t;
            }
            let p = Translation3::new(y[0], y[1], y[2]);
            let rot = if axes {
                let x = Vector3::new(y[3], y[4], y[5]);
                let zz = Vector3::new(y[6], y[7], y[8]);
                drift.update(&x, &zz);
                rotation_from_axes(&x, &zz).unwrap_or(q)
            } else {
                q
            };
            poses.push(Isometry3::from_parts(p, rot));
        }
        Rollout {
            t: times.to_vec(),
            poses,
            drift: axes.then_some(drift),
        }
    }
}

/// Composes a palm-frame offset with a pose: translation added, rotation pre-multiplied
/// (`p = p_s + dp`, `R = dR R_s`). Task keyframes and `--goal-offset` use this convention.
pub fn apply_offset(start: &Isometry3<f64>, offset: &Isometry3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(start.translation.vector + offset.translation.vector),
        offset.rotation * start.rotation,
    )
}

/// The palm-frame offset from `a` to `b` (inverse of [`apply_offset`]).
pub fn offset_between(a: &Isometry3<f64>, b: &Isometry3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(b.translation.vector - a.translation.vector),
        b.rotation * a.rotation.inverse(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_step_stays_unit() {
        let mut q = UnitQuaternion::identity();
        for k in 0..10000 {
            q = quat_step(&q, &Vector3::new(0.3, -1.0, 2.0 + k as f64 * 1e-3), 1e-3);
        }
        assert!((q.quaternion().norm() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn hand_coded_log_and_exp_match_nalgebra() {
        for (a, b) in [(0.4, -0.3), (2.9, 0.2), (1e-14, 0.0), (3.1, 3.0)] {
            let g = UnitQuaternion::from_euler_angles(a, b, 0.3);
            let q = UnitQuaternion::from_euler_angles(0.1, -b, a);
            let e = quat_error(&g, &q);
            assert!(
                (e - (g * q.inverse()).scaled_axis()).norm() < 1e-12,
                "{a} {b}"
            );
            let w = Vector3::new(a, b, -0.5);
            let s = quat_step(&q, &w, 0.01);
            assert!(s.angle_to(&(UnitQuaternion::from_scaled_axis(w * 0.01) * q)) < 1e-12);
        }
    }

    #[test]
    fn quat_error_is_sign_independent() {
        let g = UnitQuaternion::from_euler_angles(0.4, 0.1, -0.2);
        let q = UnitQuaternion::from_euler_angles(0.1, 0.0, 0.1);
        let neg = UnitQuaternion::new_unchecked(-q.into_inner());
        assert!((quat_error(&g, &q) - quat_error(&g, &neg)).norm() < 1e-12);
        let e = quat_error(&g, &q);
        assert!((UnitQuaternion::from_scaled_axis(e) * q).angle_to(&g) < 1e-12);
    }

    #[test]
    fn offsets_invert() {
        let a = Isometry3::from_parts(
            Translation3::new(0.1, 0.0, 0.2),
            UnitQuaternion::from_euler_angles(0.3, 0.0, 0.1),
        );
        let b = Isometry3::from_parts(
            Translation3::new(0.0, 0.05, 0.2),
            UnitQuaternion::from_euler_angles(-0.2, 0.4, 0.0),
        );
        let o = offset_between(&a, &b);
        let r = apply_offset(&a, &o);
        assert!((r.translation.vector - b.translation.vector).norm() < 1e-15);
        assert!(r.rotation.angle_to(&b.rotation) < 1e-12);
    }
}
