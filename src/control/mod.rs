//! The hybrid force/position manipulation controller (paper Sec. IV-E, eq. 8): `u_c = u_f + u_p + u_g`.
//!
//! - `u_f = J_h^T h_c`: the grasp forces `h_c` come every control tick from the GFO (eq. 7, [`GraspForces::Gfo`])
//!   informed by the contact model — normals and friction found by exploration, carried along with the
//!   virtual object frame, the object's weight as external wrench once lifted — or from the virtual springs
//!   (eq. 9, [`GraspForces::Vsf`]) for the baseline. The hand maps them to torques (`Command::tip_forces`).
//! - `u_p`: position control of the fingertip trajectories obtained by moving the initial fingertip offsets
//!   with the desired object trajectory ([`tip_targets`]; the no-slip/no-roll assumption) and per-finger IK in
//!   the hand (`Command::tip_targets`).
//! - `u_g`: gravity compensation of the fingers (`Command::gravity_compensation`).
//!
//! The pure law is here; [`manipulate`] drives any [`crate::hand::Hand`] through lift and task and logs the
//! run.

mod manipulation;

pub use manipulation::{
    manipulate, task_name, ManipulateParams, Method, Outcome, DEFAULT_GFO_BOUNDS,
    DEFAULT_VSF_SQUEEZE_PER_WEIGHT, OUTCOME_METADATA, SOLVE_TIME_BINS_S,
};

use crate::error::{Error, Result};
use crate::explore::ContactModel;
use crate::grasp::{Contact, GfoBounds, GfoFallback, GfoSolver, GfoStatus, VirtualSprings};
use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6,
};

/// Fingertip targets that keep the contacts fixed on the object (no slip, no roll): each contact keeps its
/// offset in the object frame, `p_i(t) = X_des(t) X_s^-1 p_i(s)`.
pub fn tip_targets(
    frame_start: &Isometry3<f64>,
    tips_start: &[Point3<f64>],
    frame_desired: &Isometry3<f64>,
) -> Vec<Point3<f64>> {
    let carry = frame_desired * frame_start.inverse();
    tips_start.iter().map(|p| carry * p).collect()
}

/// The rigid motion that best carries the points `from` onto `to` in the least-squares sense (Kabsch 1976,
/// Arun et al. 1987; docs/control.md eq. C1): `min_{R, t} sum_i ||R from_i + t - to_i||^2`, solved by the SVD
/// of the cross-covariance `H = sum_i (from_i - from_c)(to_i - to_c)^T = U S V^T`, `R = V diag(1, 1, d) U^T`
/// with `d = sign det(V U^T)` (a rotation, never a reflection), `t = to_c - R from_c`. `None` for empty or
/// mismatched inputs.
pub fn rigid_fit(from: &[Point3<f64>], to: &[Point3<f64>]) -> Option<Isometry3<f64>> {
    if from.is_empty() || from.len() != to.len() {
        return None;
    }
    let n = from.len() as f64;
    let cf = from.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let ct = to.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let mut h = Matrix3::zeros();
    for (a, b) in from.iter().zip(to) {
        h += (a.coords - cf) * (b.coords - ct).transpose();
    }
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let v = v_t.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let r = v * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    let rot = UnitQuaternion::from_matrix(&r);
    let t = ct - rot * cf;
    Some(Isometry3::from_parts(Translation3::from(t), rot))
}

/// The position controller's fingertip targets restricted to a rigid motion of the grasp (docs/control.md
/// eq. C2): `p_i* = T p_i` with `T` the rigid fit (eq. C1) of the measured contacts `tips` onto the desired
/// ones `targets`. The difference `targets - p*` is the part of the position error that no rigid motion of
/// the held object can remove — a change of the fingers' relative placement, i.e. of the internal (squeezing)
/// forces, which are the GFO's to decide (hybrid control: position control in the motion subspace
/// `range(G^T)`, force control in the internal one). Falls back to `targets` if the fit fails.
pub fn rigid_targets(tips: &[Point3<f64>], targets: &[Point3<f64>]) -> Vec<Point3<f64>> {
    match rigid_fit(tips, targets) {
        Some(t) => tips.iter().map(|p| t * p).collect(),
        None => targets.to_vec(),
    }
}

/// Joint-limit margin of [`limit_to_workspace`] (rad): targets stop this short of a limit.
pub const JOINT_LIMIT_MARGIN: f64 = 0.01;

/// Restricts a rigid motion of the grasp to what the fingers' joint ranges allow (docs/control.md eq. C3).
///
/// The motion is the twist `xi = [v; w]` about the tips' centroid `c` that carries the measured contacts
/// `tips` to `targets` (a rigid set, [`rigid_targets`]), each contact displacing by `d_i = v + w x (p_i - c)`
/// and each finger's joints by `dq_i = J_i^+ d_i` (the finger's contact-point Jacobian at the joint values
/// `q`, damped pseudo-inverse). Every joint must stay inside `[lo + m, hi - m]` (`m` =
/// [`JOINT_LIMIT_MARGIN`]; a joint already past it may not move further out): linear constraints
/// `A xi <= b`. The returned targets are `p_i + d_i(xi*)` for the `xi*` closest to the desired twist in the
/// tips' displacements, `min sum_i ||d_i(xi) - d_i(xi_des)||^2 s.t. A xi <= b` (a small active-set solve).
/// A finger at the end of its range then holds the grasp where it can reach: the others stop moving in the
/// directions it cannot follow, instead of carrying the object away from it.
pub fn limit_to_workspace(
    model: &crate::hand::HandModel,
    q: &nalgebra::DVector<f64>,
    tips: &[Point3<f64>],
    targets: &[Point3<f64>],
) -> Vec<Point3<f64>> {
    use nalgebra::{DMatrix, DVector, Matrix3x6, Matrix6, Matrix6xX, Vector6};
    let n = tips.len();
    if n == 0 || n != targets.len() || n != model.fingers.len() || q.len() != model.dof() {
        return targets.to_vec();
    }
    let c = tips.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n as f64;
    // G_i: twist -> displacement of contact i, d_i = G_i xi
    let g: Vec<Matrix3x6<f64>> = tips
        .iter()
        .map(|p| {
            let r = p.coords - c;
            let mut m = Matrix3x6::zeros();
            m.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&Matrix3::identity());
            m.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&(-r.cross_matrix()));
            m
        })
        .collect();
    let mut metric = Matrix6::zeros();
    let mut rhs = Vector6::zeros();
    for (gi, (p, t)) in g.iter().zip(tips.iter().zip(targets)) {
        metric += gi.transpose() * gi;
        rhs += gi.transpose() * (t - p);
    }
    let Some(metric_inv) = (metric + Matrix6::identity() * 1e-12).try_inverse() else {
        return targets.to_vec();
    };
    let xi_des = metric_inv * rhs;
    // constraints a^T xi <= b, one per joint and direction
    let limits = model.joint_limits();
    let poses = model.fk(q);
    let mut jac = Matrix6xX::zeros(model.dof());
    let mut rows: Vec<(Vector6<f64>, f64)> = Vec::new();
    for (k, finger) in model.fingers.iter().enumerate() {
        model.jacobian_at_palm_point_into(&poses, finger.tip_link, &tips[k], &mut jac);
        let nj = finger.joints.len();
        let mut jf = DMatrix::zeros(3, nj);
        for (col, &j) in finger.joints.iter().enumerate() {
            for row in 0..3 {
                jf[(row, col)] = jac[(row, j)];
            }
        }
        // damped pseudo-inverse J^T (J J^T + lambda^2 I)^-1, lambda = 1 mm
        let jjt = &jf * jf.transpose() + DMatrix::identity(3, 3) * 1e-6;
        let Some(inv) = jjt.try_inverse() else {
            continue;
        };
        let pinv = jf.transpose() * inv; // nj x 3
        for (row, &j) in finger.joints.iter().enumerate() {
            let (lo, hi) = limits[j];
            if !(lo.is_finite() && hi.is_finite()) {
                continue;
            }
            let pr = Vector3::new(pinv[(row, 0)], pinv[(row, 1)], pinv[(row, 2)]);
            let a: Vector6<f64> = g[k].transpose() * pr; // dq_j = a^T xi
            rows.push((a, (hi - JOINT_LIMIT_MARGIN - q[j]).max(0.0)));
            rows.push((-a, (q[j] - lo - JOINT_LIMIT_MARGIN).max(0.0)));
        }
    }
    // active set: project xi_des onto the active constraints in the metric, add the most violated one,
    // drop those with a negative multiplier
    let mut active: Vec<usize> = Vec::new();
    let mut xi = xi_des;
    for _ in 0..4 * rows.len().max(1) {
        let (xi_new, lambda) = if active.is_empty() {
            (xi_des, DVector::zeros(0))
        } else {
            let m = active.len();
            let mut a = DMatrix::zeros(m, 6);
            let mut b = DVector::zeros(m);
            for (r, &i) in active.iter().enumerate() {
                for col in 0..6 {
                    a[(r, col)] = rows[i].0[col];
                }
                b[r] = rows[i].1;
            }
            let mi = DMatrix::from_iterator(6, 6, metric_inv.iter().copied());
            let s = &a * &mi * a.transpose() + DMatrix::identity(m, m) * 1e-15;
            let Some(s_inv) = s.try_inverse() else {
                break;
            };
            let xd = DVector::from_iterator(6, xi_des.iter().copied());
            let lambda = s_inv * (&a * &xd - b);
            let x = xd - &mi * a.transpose() * &lambda;
            (Vector6::from_iterator(x.iter().copied()), lambda)
        };
        xi = xi_new;
        if let Some(r) = (0..lambda.len()).find(|&r| lambda[r] < 0.0) {
            active.remove(r);
            continue;
        }
        let worst = rows
            .iter()
            .enumerate()
            .filter(|(i, _)| !active.contains(i))
            .map(|(i, (a, b))| (i, a.dot(&xi) - b))
            .filter(|&(_, v)| v > 1e-12)
            .max_by(|x, y| x.1.total_cmp(&y.1));
        match worst {
            Some((i, _)) => active.push(i),
            None => break,
        }
    }
    if active.is_empty() {
        return targets.to_vec();
    }
    // the restricted twist applied as a rigid motion about the centroid (exact, not linearised)
    let rot = UnitQuaternion::from_scaled_axis(Vector3::new(xi[3], xi[4], xi[5]));
    let v = Vector3::new(xi[0], xi[1], xi[2]);
    tips.iter()
        .map(|p| Point3::from(c + v + rot * (p.coords - c)))
        .collect()
}

/// Normals carried along with the object frame: `n_i(t) = R_o(t) n_i^o` for normals `n_i^o` expressed in the
/// object (virtual) frame.
pub fn carry_normals(
    frame_now: &Rotation3<f64>,
    normals_object: &[Vector3<f64>],
) -> Vec<Vector3<f64>> {
    normals_object.iter().map(|n| frame_now * n).collect()
}

/// The external wrench of the object's weight at the virtual frame origin (the centre of mass is unknown):
/// `[m g; 0]`, `g` the gravity vector in the palm frame (m/s^2).
pub fn weight_wrench(mass: f64, gravity_palm: &Vector3<f64>) -> Vector6<f64> {
    let f = gravity_palm * mass;
    Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0)
}

/// How the method's fingertip position targets come from the trajectory's (docs/control.md, "Position
/// targets").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TargetMode {
    /// Every fingertip follows its own trajectory target (the paper, Sec. IV-E): the contacts' offsets in
    /// the object frame at the task's start carried along the desired trajectory, and the held contacts
    /// before it. A finger that slid or rolled is pulled back toward its place on the object.
    #[default]
    Trajectory,
    /// Only the rigid-motion part of the targets (eq. C2), within the fingers' joint ranges (eq. C3, where
    /// the hand has a kinematic model): a finger that slid is not pulled back, and no position error changes
    /// the squeeze the GFO decided.
    RigidMotion,
}

impl TargetMode {
    /// The mode's name on the command line and in run logs.
    pub fn name(self) -> &'static str {
        match self {
            TargetMode::Trajectory => "trajectory",
            TargetMode::RigidMotion => "rigid-motion",
        }
    }
}

/// Grasp forces of one tick and how they were obtained.
#[derive(Debug, Clone, PartialEq)]
pub struct TickForces {
    /// Force per finger on the object (N, palm frame).
    pub forces: Vec<Vector3<f64>>,
    /// `solved`, `infeasible-relaxed`, `failed-relaxed` (least-violation fallback), `infeasible-fallback`,
    /// `failed-fallback` (centre-bound fallback; see `hx::grasp::GfoFallback`), `over-budget-last-good` (the
    /// GFO's iteration budget ran out: the last good forces, `hx::grasp::GfoBudget`), `over-budget-centre-bound`
    /// (it ran out before any good solve: the centre-bound forces) or `vsf`.
    pub status: &'static str,
    /// Solver time (s), 0 for the VSF.
    pub solve_time_s: f64,
}

/// Where the grasp forces come from.
pub enum GraspForces {
    /// The method: GFO informed by the explored contact model.
    Gfo {
        /// The solver, its structure reused every tick.
        solver: Box<GfoSolver>,
        /// Inward normals in the object (virtual) frame of the exploration.
        normals_object: Vec<Vector3<f64>>,
        /// Friction coefficient per contact.
        mu: Vec<f64>,
        /// Force bounds.
        bounds: GfoBounds,
    },
    /// The baseline: virtual springs toward the virtual frame origin.
    Vsf(VirtualSprings),
}

/// Friction coefficient used for a contact whose model has none (no finger slipped in stage 1).
pub const DEFAULT_MU: f64 = 0.3;

impl GraspForces {
    /// The friction cones the method's forces assume, in the palm frame of the virtual frame `frame`: inward
    /// normal and mu per finger (none for the baseline, which knows no cones).
    pub fn estimated_cones(&self, frame: &Isometry3<f64>) -> Vec<Option<(Vector3<f64>, f64)>> {
        match self {
            GraspForces::Gfo {
                normals_object, mu, ..
            } => normals_object
                .iter()
                .zip(mu)
                .map(|(n, m)| Some((frame.rotation * n, *m)))
                .collect(),
            GraspForces::Vsf(_) => Vec::new(),
        }
    }

    /// The method's forces from a contact model with `fingers` fingers.
    pub fn from_model(
        model: &ContactModel,
        source: &str,
        fingers: &[String],
        bounds: GfoBounds,
    ) -> Result<Self> {
        if model.fingers.len() != fingers.len() {
            return Err(Error::invalid_found(
                source,
                "fingers",
                format!("{} fingers, one per finger of the hand", fingers.len()),
                model.fingers.len(),
            ));
        }
        for (i, (m, name)) in model.fingers.iter().zip(fingers).enumerate() {
            if &m.name != name {
                return Err(Error::invalid_found(
                    source,
                    format!("fingers[{i}].name"),
                    format!("\"{name}\" (the hand's finger order)"),
                    format!("\"{}\"", m.name),
                ));
            }
        }
        let normals_object = model
            .fingers
            .iter()
            .map(|f| Vector3::from(f.normal_object).normalize())
            .collect();
        // One surface, one mu (the paper's uniform-surface assumption): every contact takes the overall
        // estimate, the lower median of the per-finger ones (`hx::explore::overall_mu`). Where a finger's
        // cone edge was not reached the model gives a measured lower bound (`mu_lower_bound`): the true mu is
        // at least that, so an estimate below it is raised to it and, with no estimate, the bound is used
        // (the smallest mu the exploration showed, so the GFO's cones are never wider than measured).
        let overall = match (model.mu, model.mu_lower_bound) {
            (Some(m), Some(b)) => m.max(b),
            (Some(m), None) => m,
            (None, Some(b)) => b,
            (None, None) => DEFAULT_MU,
        };
        let mu = vec![overall; fingers.len()];
        Ok(GraspForces::Gfo {
            solver: Box::new(GfoSolver::new(fingers.len())?),
            normals_object,
            mu,
            bounds,
        })
    }

    /// The fingertip targets the position controller (`u_p`) tracks this tick, from the trajectory's
    /// `targets` and the measured contacts `tips` ([`TargetMode`]): the trajectory's targets unchanged, or,
    /// for the GFO with [`TargetMode::RigidMotion`], only their rigid-motion part ([`rigid_targets`],
    /// docs/control.md eq. C2). The VSF always takes the trajectory's: the springs' forces are not balanced in
    /// general, and the baseline's grasp is balanced by the hand's position stiffness, as the paper's.
    pub fn position_targets(
        &self,
        mode: TargetMode,
        tips: &[Point3<f64>],
        targets: &[Point3<f64>],
    ) -> Vec<Point3<f64>> {
        match (self, mode) {
            (GraspForces::Gfo { .. }, TargetMode::RigidMotion) => rigid_targets(tips, targets),
            _ => targets.to_vec(),
        }
    }

    /// The forces for the current contacts `tips`, virtual frame `frame` and external wrench `w_ext`.
    pub fn forces(
        &mut self,
        tips: &[Point3<f64>],
        frame: &Isometry3<f64>,
        w_ext: &Vector6<f64>,
    ) -> Result<TickForces> {
        let origin = frame.translation.vector;
        match self {
            GraspForces::Gfo {
                solver,
                normals_object,
                mu,
                bounds,
            } => {
                let r = frame.rotation.to_rotation_matrix();
                let normals = carry_normals(&r, normals_object);
                let contacts: Vec<Contact> = tips
                    .iter()
                    .zip(normals.iter().zip(mu.iter()))
                    .map(|(p, (n, m))| Contact::new(p.coords - origin, *n, *m))
                    .collect();
                let res = solver.solve(&contacts, bounds, w_ext)?;
                let status = match (res.status, res.fallback_kind) {
                    (GfoStatus::Solved, _) => "solved",
                    (_, Some(GfoFallback::LastGood)) => "over-budget-last-good",
                    (_, Some(GfoFallback::CentreBound)) if res.over_budget => {
                        "over-budget-centre-bound"
                    }
                    (GfoStatus::Infeasible, Some(GfoFallback::LeastViolation)) => {
                        "infeasible-relaxed"
                    }
                    (GfoStatus::Infeasible, _) => "infeasible-fallback",
                    (GfoStatus::Failed, Some(GfoFallback::LeastViolation)) => "failed-relaxed",
                    (GfoStatus::Failed, _) => "failed-fallback",
                };
                Ok(TickForces {
                    forces: res.forces,
                    status,
                    solve_time_s: res.solve_time.as_secs_f64(),
                })
            }
            GraspForces::Vsf(springs) => {
                let pts: Vec<Vector3<f64>> = tips.iter().map(|p| p.coords).collect();
                Ok(TickForces {
                    forces: springs.forces(&pts, &origin)?,
                    status: "vsf",
                    solve_time_s: 0.0,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tip_targets_move_rigidly_with_the_object() {
        let x0 =
            Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.1), UnitQuaternion::identity());
        let tips = vec![Point3::new(0.03, 0.0, 0.1), Point3::new(-0.03, 0.0, 0.1)];
        let xd = Isometry3::from_parts(
            Translation3::new(0.0, 0.01, 0.12),
            UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2),
        );
        let t = tip_targets(&x0, &tips, &xd);
        assert!((t[0] - Point3::new(0.0, 0.04, 0.12)).norm() < 1e-12);
        assert!((t[1] - Point3::new(0.0, -0.02, 0.12)).norm() < 1e-12);
        // distances between contacts are kept
        assert!(((t[0] - t[1]).norm() - 0.06).abs() < 1e-12);
    }

    fn four_tips() -> Vec<Point3<f64>> {
        vec![
            Point3::new(0.05, 0.03, 0.06),
            Point3::new(0.05, 0.0, 0.065),
            Point3::new(0.05, -0.03, 0.06),
            Point3::new(0.05, 0.0, -0.01),
        ]
    }

    #[test]
    fn rigid_fit_recovers_a_rigid_motion_and_never_reflects() {
        let tips = four_tips();
        let x = Isometry3::from_parts(
            Translation3::new(0.004, -0.01, 0.015),
            UnitQuaternion::from_euler_angles(0.1, -0.3, 0.45),
        );
        let moved: Vec<Point3<f64>> = tips.iter().map(|p| x * p).collect();
        let fit = rigid_fit(&tips, &moved).unwrap();
        assert!((fit.translation.vector - x.translation.vector).norm() < 1e-12);
        assert!(fit.rotation.angle_to(&x.rotation) < 1e-12);
        // a mirror image is fitted by a rotation (det +1), not reproduced
        let mirrored: Vec<Point3<f64>> = tips.iter().map(|p| Point3::new(-p.x, p.y, p.z)).collect();
        let fit = rigid_fit(&tips, &mirrored).unwrap();
        assert!((fit.rotation.to_rotation_matrix().matrix().determinant() - 1.0).abs() < 1e-12);
        assert!(rigid_fit(&tips, &tips[..3]).is_none());
        assert!(rigid_fit(&[], &[]).is_none());
    }

    #[test]
    fn rigid_targets_keep_the_motion_and_drop_the_squeeze() {
        let tips = four_tips();
        let x = Isometry3::from_parts(
            Translation3::new(0.0, -0.002, 0.003),
            UnitQuaternion::from_euler_angles(0.0, 0.05, 0.02),
        );
        // the trajectory moves the grasp rigidly and, on top, asks the index 3 mm closer to the thumb: a
        // change of the squeeze
        let mut targets: Vec<Point3<f64>> = tips.iter().map(|p| x * p).collect();
        targets[0] += Vector3::new(0.0, 0.0, -0.003);
        let out = rigid_targets(&tips, &targets);
        // the fingers keep their relative placement (no squeeze from position control) ...
        for i in 0..4 {
            for j in 0..4 {
                let d0 = (tips[i] - tips[j]).norm();
                assert!(((out[i] - out[j]).norm() - d0).abs() < 1e-12);
            }
        }
        // ... and still follow the motion: a pure rigid motion passes unchanged
        let rigid: Vec<Point3<f64>> = tips.iter().map(|p| x * p).collect();
        for (a, b) in rigid_targets(&tips, &rigid).iter().zip(&rigid) {
            assert!((a - b).norm() < 1e-12);
        }
        // the internal part was removed: the result is closer to the rigid motion than the raw targets
        let dist = |a: &[Point3<f64>]| -> f64 {
            a.iter()
                .zip(&rigid)
                .map(|(p, q)| (p - q).norm_squared())
                .sum()
        };
        assert!(dist(&out) < 0.5 * dist(&targets));
    }

    #[test]
    fn only_the_rigid_motion_mode_hands_the_squeeze_to_the_force_law() {
        let tips = four_tips();
        let mut targets = tips.clone();
        targets[0] += Vector3::new(0.0, 0.0, -0.003);
        let gfo = GraspForces::Gfo {
            solver: Box::new(GfoSolver::new(4).unwrap()),
            normals_object: vec![Vector3::z(); 4],
            mu: vec![0.5; 4],
            bounds: GfoBounds {
                f_min: 1.0,
                f_max: 10.0,
            },
        };
        let out = gfo.position_targets(TargetMode::RigidMotion, &tips, &targets);
        let d = |a: &[Point3<f64>]| (a[0] - a[3]).norm();
        assert!(
            (d(&out) - d(&tips)).abs() < 1e-12,
            "GFO, rigid motion: index-thumb distance kept"
        );
        assert_eq!(
            gfo.position_targets(TargetMode::Trajectory, &tips, &targets),
            targets,
            "GFO, trajectory: the trajectory's targets, the index pulled 3 mm"
        );
        let pts: Vec<Vector3<f64>> = tips.iter().map(|p| p.coords).collect();
        let vsf = GraspForces::Vsf(
            VirtualSprings::with_squeeze(&pts, &Vector3::new(0.05, 0.0, 0.03), 1.0).unwrap(),
        );
        for mode in [TargetMode::Trajectory, TargetMode::RigidMotion] {
            assert_eq!(
                vsf.position_targets(mode, &tips, &targets),
                targets,
                "VSF: the trajectory's targets in either mode"
            );
        }
    }

    #[test]
    fn a_finger_at_its_joint_limit_stops_the_motion_it_cannot_follow() {
        let model = crate::hand::HandModel::allegro().unwrap();
        let mut q = model.mid_range_q();
        let abduction = model.fingers[0].joints[0];
        let (lo, _) = model.joint_limits()[abduction];
        q[abduction] = lo + 0.5 * JOINT_LIMIT_MARGIN; // the index at the end of its abduction range
        let tips = model.tip_positions(&q);
        // the index tip's velocity per unit of abduction
        let dir = model.tip_jacobian(&q, 0).column(abduction).normalize();
        // the index's motion along that direction (toward the limit when negative)
        let along = |out: &[Point3<f64>]| (out[0] - tips[0]).dot(&dir);
        // the whole grasp asked 2 mm further toward the limit: the index cannot follow, nothing moves that way
        let toward: Vec<Point3<f64>> = tips.iter().map(|p| p - dir * 0.002).collect();
        let out = limit_to_workspace(&model, &q, &tips, &toward);
        // (to first order: the constraints are linear in the twist, the motion applied is exact, a 5 um
        // second-order remainder here against the 0.01 rad ~ 1 mm margin)
        assert!(
            along(&out) > -1e-5,
            "index moved {:.2e} m toward its limit",
            -along(&out)
        );
        // the rest of the grasp moves with it, rigidly
        for i in 0..4 {
            for j in 0..4 {
                let d0 = (tips[i] - tips[j]).norm();
                assert!(((out[i] - out[j]).norm() - d0).abs() < 1e-12);
            }
        }
        let dist =
            |a: &[Point3<f64>]| -> f64 { a.iter().zip(&toward).map(|(p, q)| (p - q).norm()).sum() };
        assert!(
            dist(&out) < dist(&tips),
            "it still moves toward the targets where it can"
        );
        // away from the limit (every other joint mid-range) the motion passes unchanged
        let away: Vec<Point3<f64>> = tips.iter().map(|p| p + dir * 0.002).collect();
        for (o, t) in limit_to_workspace(&model, &q, &tips, &away)
            .iter()
            .zip(&away)
        {
            assert!((o - t).norm() < 1e-9);
        }
    }

    #[test]
    fn weight_wrench_is_a_pure_force() {
        let w = weight_wrench(0.1, &Vector3::new(0.0, 0.0, -9.81));
        assert!((w[2] + 0.981).abs() < 1e-12);
        assert_eq!(w.fixed_rows::<3>(3).norm(), 0.0);
    }
}
