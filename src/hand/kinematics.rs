//! Forward kinematics, point Jacobians, gravity torques and damped-least-squares IK on a [`KinematicTree`].
//!
//! Frames: every pose and vector is in the root-link (palm) frame. The Jacobian of a point `p` of a link is the
//! 6 x N matrix `[linear; angular]` with one column per actuated joint (in `q` order): for a revolute joint
//! with world axis `w` through `o`, the column is `[w x (p - o); w]`; for a prismatic one `[w; 0]`; joints
//! that do not move the link give zero columns. The `*_into` variants write into caller buffers and do not
//! allocate (for the 1 kHz control loop).

use super::tree::{JointKind, KinematicTree};
use nalgebra::{
    DMatrix, DVector, Isometry3, Matrix3, Matrix3xX, Matrix6xX, Point3, Translation3,
    UnitQuaternion, Vector3,
};

impl KinematicTree {
    /// Forward kinematics: writes the pose of every link (palm frame) into `poses` (length = number of links).
    ///
    /// `q` has one entry per actuated joint. Panics if the lengths do not match (a programming error: joint
    /// vectors read from files are checked at the edge, see `HandModel::q_from_map`).
    pub fn fk_into(&self, q: &[f64], poses: &mut [Isometry3<f64>]) {
        assert_eq!(q.len(), self.dof(), "joint vector length");
        assert_eq!(poses.len(), self.links.len(), "pose buffer length");
        poses[self.root] = Isometry3::identity();
        for ji in 0..self.joints.len() {
            self.joint_fk(ji, q, poses);
        }
    }

    /// Writes the pose of joint `ji`'s child link from its parent's pose in `poses`.
    fn joint_fk(&self, ji: usize, q: &[f64], poses: &mut [Isometry3<f64>]) {
        let j = &self.joints[ji];
        let frame = poses[j.parent] * j.origin;
        poses[j.child] = match (j.kind, j.actuated) {
            (JointKind::Revolute | JointKind::Continuous, Some(a)) => {
                frame * UnitQuaternion::from_axis_angle(&j.axis, q[a])
            }
            (JointKind::Prismatic, Some(a)) => {
                frame * Translation3::from(j.axis.into_inner() * q[a])
            }
            _ => frame,
        };
    }

    /// The joints from the root to `link` (root first, fixed joints included).
    fn path_to(&self, link: usize) -> Vec<usize> {
        let mut path = Vec::new();
        let mut l = link;
        while let Some(ji) = self.links[l].parent_joint {
            path.push(ji);
            l = self.joints[ji].parent;
        }
        path.reverse();
        path
    }

    /// Forward kinematics of the links on `path` only (from [`KinematicTree::path_to`]): the same poses as
    /// [`KinematicTree::fk_into`] for those links, bit for bit; the other entries are left as they are.
    fn fk_path_into(&self, path: &[usize], q: &[f64], poses: &mut [Isometry3<f64>]) {
        poses[self.root] = Isometry3::identity();
        for &ji in path {
            self.joint_fk(ji, q, poses);
        }
    }

    /// Forward kinematics of every link (palm frame), allocating the result.
    pub fn fk(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        let mut poses = vec![Isometry3::identity(); self.links.len()];
        self.fk_into(q, &mut poses);
        poses
    }

    /// 6 x N Jacobian `[linear; angular]` of the point `p` (palm frame) rigidly attached to `link`, given the
    /// link poses from [`KinematicTree::fk_into`]. `out` must be 6 x `dof()`; it is overwritten.
    pub fn point_jacobian_into(
        &self,
        poses: &[Isometry3<f64>],
        link: usize,
        p: &Point3<f64>,
        out: &mut Matrix6xX<f64>,
    ) {
        assert_eq!(out.ncols(), self.dof(), "Jacobian columns");
        out.fill(0.0);
        for &a in &self.links[link].chain {
            let (v, w) = self.joint_column(poses, a, p);
            let mut col = out.column_mut(a);
            col.fixed_rows_mut::<3>(0).copy_from(&v);
            col.fixed_rows_mut::<3>(3).copy_from(&w);
        }
    }

    /// Linear and angular velocity of the point `p` per unit rate of actuated joint `a`: `(w x r, w)` for a
    /// revolute or continuous joint, `(w, 0)` for a prismatic one (`w` its world-aligned axis).
    fn joint_column(
        &self,
        poses: &[Isometry3<f64>],
        a: usize,
        p: &Point3<f64>,
    ) -> (nalgebra::Vector3<f64>, nalgebra::Vector3<f64>) {
        let j = &self.joints[self.actuated[a]];
        let pose = &poses[j.child];
        let w = pose.rotation * j.axis.into_inner();
        match j.kind {
            JointKind::Prismatic => (w, nalgebra::Vector3::zeros()),
            _ => (w.cross(&(p.coords - pose.translation.vector)), w),
        }
    }

    /// 3 x N linear part of the point Jacobian (see [`KinematicTree::point_jacobian_into`]).
    pub fn point_linear_jacobian_into(
        &self,
        poses: &[Isometry3<f64>],
        link: usize,
        p: &Point3<f64>,
        out: &mut Matrix3xX<f64>,
    ) {
        assert_eq!(out.ncols(), self.dof(), "Jacobian columns");
        out.fill(0.0);
        for &a in &self.links[link].chain {
            let (v, _) = self.joint_column(poses, a, p);
            out.column_mut(a).copy_from(&v);
        }
    }

    /// 6 x N Jacobian at `point_in_link` (link frame) of `link` at configuration `q`.
    pub fn jacobian(&self, q: &[f64], link: usize, point_in_link: &Point3<f64>) -> Matrix6xX<f64> {
        let poses = self.fk(q);
        let p = poses[link] * point_in_link;
        let mut out = Matrix6xX::zeros(self.dof());
        self.point_jacobian_into(&poses, link, &p, &mut out);
        out
    }

    /// Gravity-compensation torques u_g (paper eq. 8) for gravity `g` (m/s^2, palm frame): the joint torques
    /// that cancel gravity on the links, `u_g = -sum_links J_com^T m g = dV/dq` with the potential energy
    /// `V(q) = -sum m g . p_com(q)`. (The generalised gravity force is `-u_g`; applying `u_g` holds the
    /// fingers still.) Writes into `out` (length `dof()`), given poses from [`KinematicTree::fk_into`].
    pub fn gravity_torques_into(
        &self,
        poses: &[Isometry3<f64>],
        g: &Vector3<f64>,
        out: &mut [f64],
    ) {
        assert_eq!(out.len(), self.dof(), "torque vector length");
        out.fill(0.0);
        for (l, link) in self.links.iter().enumerate() {
            let m = link.inertial.mass;
            if m == 0.0 || link.chain.is_empty() {
                continue;
            }
            let p = poses[l] * link.inertial.com;
            let mg = g * m;
            for &a in &link.chain {
                let j = &self.joints[self.actuated[a]];
                let pose = &poses[j.child];
                let w = pose.rotation * j.axis.into_inner();
                let v = match j.kind {
                    JointKind::Prismatic => w,
                    _ => w.cross(&(p.coords - pose.translation.vector)),
                };
                out[a] -= mg.dot(&v);
            }
        }
    }

    /// Potential energy of the links in gravity `g` (palm frame), `V = -sum m g . p_com` (J).
    pub fn potential_energy(&self, q: &[f64], g: &Vector3<f64>) -> f64 {
        let poses = self.fk(q);
        self.links
            .iter()
            .enumerate()
            .map(|(l, link)| -link.inertial.mass * g.dot(&(poses[l] * link.inertial.com).coords))
            .sum()
    }

    /// Clamps `q` into the joint limits, in place.
    pub fn clamp_to_limits(&self, q: &mut [f64]) {
        for (i, &k) in self.actuated.iter().enumerate() {
            let j = &self.joints[k];
            q[i] = q[i].clamp(j.lower, j.upper);
        }
    }

    /// Position-only damped-least-squares IK: moves the joints `joints` (indices into `q`) so that the point
    /// `point_in_link` of `link` reaches `target` (palm frame), starting from `q0`, within the joint limits.
    /// The other entries of `q0` are kept. See [`IkOptions`] for the algorithm.
    pub fn ik_point(
        &self,
        link: usize,
        point_in_link: &Point3<f64>,
        joints: &[usize],
        target: &Point3<f64>,
        q0: &[f64],
        opts: &IkOptions,
    ) -> IkResult {
        let k = joints.len();
        let mut q = q0.to_vec();
        self.clamp_to_limits(&mut q);
        let mut poses = vec![Isometry3::identity(); self.links.len()];
        let mut jfull = Matrix3xX::zeros(self.dof());
        let mut jm = DMatrix::<f64>::zeros(3, k);
        let mut trial = q.clone();
        let tip = |poses: &[Isometry3<f64>]| poses[link] * point_in_link;
        // only the links from the root to `link` matter (the tip and the Jacobian columns of its chain)
        let path = self.path_to(link);
        self.fk_path_into(&path, &q, &mut poses);
        let mut err: Vector3<f64> = target - tip(&poses);
        let mut e = err.norm();
        let mut lambda = opts.damping;
        let mut iterations = 0;
        let limits: Vec<(f64, f64)> = joints
            .iter()
            .map(|&a| {
                let j = self.actuated_joint(a);
                (j.lower, j.upper)
            })
            .collect();
        // the iterations' buffers (the products below are the same `gemm` as `&jm * jm.transpose()` and
        // `jm.transpose() * y`, into these instead of new matrices)
        let mut masked = vec![false; k];
        let mut dq = DVector::<f64>::zeros(k);
        let mut jmt = DMatrix::<f64>::zeros(k, 3);
        let mut jjt_full = DMatrix::<f64>::zeros(3, 3);
        while iterations < opts.max_iterations && e > opts.tolerance {
            iterations += 1;
            let p = tip(&poses);
            self.point_linear_jacobian_into(&poses, link, &p, &mut jfull);
            masked.fill(false);
            dq.fill(0.0);
            // Active set: a joint at a limit whose step would push it further out is taken out of the
            // Jacobian, and the step is recomputed for the others.
            for _ in 0..=k {
                for (c, &a) in joints.iter().enumerate() {
                    if masked[c] {
                        jm.column_mut(c).fill(0.0);
                    } else {
                        jm.column_mut(c).copy_from(&jfull.column(a));
                    }
                }
                jm.transpose_to(&mut jmt);
                jm.mul_to(&jmt, &mut jjt_full);
                let jjt: Matrix3<f64> = jjt_full.fixed_view::<3, 3>(0, 0).into_owned()
                    + Matrix3::identity() * (lambda * lambda);
                let y = match jjt.cholesky() {
                    Some(ch) => ch.solve(&err),
                    None => Vector3::zeros(),
                };
                jmt.mul_to(&y, &mut dq);
                let mut changed = false;
                for c in 0..k {
                    if masked[c] {
                        continue;
                    }
                    let qa = q[joints[c]];
                    let (lo, hi) = limits[c];
                    if (qa <= lo && dq[c] < 0.0) || (qa >= hi && dq[c] > 0.0) {
                        masked[c] = true;
                        changed = true;
                    }
                }
                if !changed {
                    break;
                }
            }
            let n = dq.amax();
            if n > opts.max_step {
                dq *= opts.max_step / n;
            }
            trial.copy_from_slice(&q);
            for (c, &a) in joints.iter().enumerate() {
                let (lo, hi) = limits[c];
                trial[a] = (q[a] + dq[c]).clamp(lo, hi);
            }
            self.fk_path_into(&path, &trial, &mut poses);
            let err_new = target - tip(&poses);
            let e_new = err_new.norm();
            if e_new < e {
                q.copy_from_slice(&trial);
                err = err_new;
                e = e_new;
                lambda = (lambda * 0.5).max(opts.damping_min);
            } else {
                self.fk_path_into(&path, &q, &mut poses);
                lambda *= 4.0;
                if lambda > opts.damping_max {
                    break;
                }
            }
        }
        IkResult {
            q: DVector::from_vec(q),
            error: e,
            iterations,
            converged: e <= opts.tolerance,
        }
    }
}

/// Settings of the damped-least-squares IK.
///
/// Each iteration solves `dq = J^T (J J^T + lambda^2 I)^-1 e` for the 3 x k position Jacobian `J` of the
/// finger's joints and the position error `e` (m). Joints at a limit whose step points outward are removed
/// from `J` (active set) and the step is recomputed; the step is scaled so that no joint moves more than
/// `max_step`, then clamped into the limits. A step that lowers the error is accepted and `lambda` halves
/// (down to `damping_min`); otherwise it is rejected and `lambda` grows 4x (Levenberg-Marquardt); the
/// iteration stops when the error is below `tolerance`, after `max_iterations`, or when `lambda` exceeds
/// `damping_max` (no descent left: a local minimum or an unreachable target).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Stop when the position error is below this (m).
    pub tolerance: f64,
    /// Iteration limit per start.
    pub max_iterations: usize,
    /// Initial damping lambda (m).
    pub damping: f64,
    /// Smallest damping (m).
    pub damping_min: f64,
    /// Largest damping before giving up (m).
    pub damping_max: f64,
    /// Largest joint step per iteration (rad or m).
    pub max_step: f64,
    /// Retry from a few fixed configurations of the finger when the first start does not converge.
    pub restarts: bool,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            tolerance: 1e-6,
            max_iterations: 100,
            damping: 1e-3,
            damping_min: 1e-5,
            damping_max: 10.0,
            max_step: 0.3,
            restarts: true,
        }
    }
}

/// Outcome of an IK solve.
#[derive(Debug, Clone, PartialEq)]
pub struct IkResult {
    /// Full joint vector (only the finger's joints changed), within the limits.
    pub q: DVector<f64>,
    /// Remaining distance to the target (m).
    pub error: f64,
    /// Iterations used (summed over restarts).
    pub iterations: usize,
    /// `error <= tolerance`.
    pub converged: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    const ARM: &str = r#"<robot name="arm"><link name="base"/><link name="l1"/><link name="l2"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/><origin xyz="0.1 0 0"/>
        <axis xyz="1 0 0"/><limit lower="0" upper="0.2" effort="1" velocity="1"/></joint></robot>"#;

    #[test]
    fn planar_arm_fk_and_jacobian_by_hand() {
        let t = KinematicTree::from_urdf_str(ARM, "arm").unwrap();
        let q = [std::f64::consts::FRAC_PI_2, 0.05];
        let poses = t.fk(&q);
        let l2 = t.link_index("l2").unwrap();
        // Rotated 90 deg about z: the arm (0.1 + 0.05 along x) points along +y.
        assert!((poses[l2].translation.vector - Vector3::new(0.0, 0.15, 0.0)).norm() < 1e-12);
        let j = t.jacobian(&q, l2, &Point3::origin());
        // d/dq1 = z x (0, 0.15, 0) = (-0.15, 0, 0); d/dq2 = the rotated x axis = +y.
        let expect = Matrix6xX::from_column_slice(&[
            -0.15, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0,
        ]);
        assert!((&j - expect).norm() < 1e-12, "{j}");
    }

    #[test]
    fn ik_respects_prismatic_limit_and_reports_the_closest_point() {
        let t = KinematicTree::from_urdf_str(ARM, "arm").unwrap();
        let l2 = t.link_index("l2").unwrap();
        // 0.5 m away along +x: the slider saturates at 0.2, the closest point is (0.3, 0, 0).
        let r = t.ik_point(
            l2,
            &Point3::origin(),
            &[0, 1],
            &Point3::new(0.5, 0.0, 0.0),
            &[0.3, 0.1],
            &IkOptions::default(),
        );
        assert!(!r.converged);
        assert!((r.q[1] - 0.2).abs() < 1e-12, "{}", r.q);
        assert!((r.error - 0.2).abs() < 1e-4, "{}", r.error);
    }

    #[test]
    fn path_fk_equals_full_fk_bit_for_bit_on_the_path() {
        let urdf = include_str!("../../data/hands/allegro_right.urdf");
        let t = KinematicTree::from_urdf_str(urdf, "allegro").unwrap();
        let q: Vec<f64> = (0..t.dof()).map(|i| 0.1 + 0.05 * i as f64).collect();
        let full = t.fk(&q);
        for tip in [
            "link_3.0_tip",
            "link_7.0_tip",
            "link_11.0_tip",
            "link_15.0_tip",
        ] {
            let link = t.link_index(tip).unwrap();
            let path = t.path_to(link);
            assert!(path.len() >= 4, "{tip}: {path:?}");
            let mut poses = vec![Isometry3::identity(); t.links.len()];
            t.fk_path_into(&path, &q, &mut poses);
            for &ji in &path {
                let c = t.joints[ji].child;
                assert_eq!(poses[c], full[c], "{tip}: link {c}");
            }
            // links off the path are not touched
            let other = t.links.len() - 1 - path.len();
            let untouched = poses
                .iter()
                .filter(|p| **p == Isometry3::identity())
                .count();
            assert!(untouched >= other, "{tip}: {untouched} < {other}");
        }
    }
}
