//! How the simulated hand turns a [`crate::hand::Command`] into forces on its bodies: the command resolved
//! into tip forces, tip and joint targets (checked), then applied every step, on free tip spheres
//! (fingertips fidelity) or through the fingers' joints (articulated).

use super::conv::{point_from_rapier, vec_from_rapier, vec_to_rapier};
use super::fingers::Fingers;
use super::hand::SimHand;
use crate::error::{Error, Result};
use nalgebra::{DVector, Matrix3, Matrix3xX, Vector3};
use rapier3d::prelude::*;

impl SimHand {
    pub(super) fn resolve_command(&mut self) -> Result<()> {
        let nf = self.model.fingers.len();
        let n = self.model.dof();
        let articulated = self.fingers.is_articulated();
        let c = &self.cmd;
        let mut forces = vec![Vector3::zeros(); nf];
        if let Some(f) = &c.tip_forces {
            check_len("command", "tip_forces", f.len(), nf)?;
            for (k, v) in f.iter().enumerate() {
                crate::error::check_finite("command", &format!("tip_forces[{k}]"), v.as_slice())?;
                forces[k] += v;
            }
        }
        let mut extra_tau = DVector::zeros(n);
        if let (Some(tau), true) = (&c.joint_torques, articulated) {
            check_len("command", "joint_torques", tau.len(), n)?;
            crate::error::check_finite("command", "joint_torques", tau.as_slice())?;
            extra_tau = tau.clone();
        } else if let Some(tau) = &c.joint_torques {
            check_len("command", "joint_torques", tau.len(), n)?;
            crate::error::check_finite("command", "joint_torques", tau.as_slice())?;
            // f = (J J^T)^-1 J tau: the tip force whose J^T image is closest to tau.
            let poses = self.model.fk(&self.q);
            let mut j = Matrix3xX::zeros(n);
            for (k, f) in forces.iter_mut().enumerate() {
                self.model.tip_jacobian_into(&poses, k, &mut j);
                let jjt = &j * j.transpose() + Matrix3::identity() * 1e-9;
                if let Some(inv) = jjt.try_inverse() {
                    *f += inv * (&j * tau);
                }
            }
        }
        let mut targets = None;
        let mut q_targets = None;
        let mut tip_goals = None;
        if let Some(qt) = &c.joint_targets {
            check_len("command", "joint_targets", qt.len(), n)?;
            crate::error::check_finite("command", "joint_targets", qt.as_slice())?;
            targets = Some(self.model.tip_positions(qt));
            q_targets = Some(qt.clone());
        }
        if let Some(t) = &c.tip_targets {
            check_len("command", "tip_targets", t.len(), nf)?;
            for (k, p) in t.iter().enumerate() {
                crate::error::check_finite(
                    "command",
                    &format!("tip_targets[{k}]"),
                    p.coords.as_slice(),
                )?;
            }
            targets = Some(t.clone());
            if articulated {
                // per-finger IK, warm-started from the current joint values
                let opts = crate::hand::IkOptions {
                    restarts: false,
                    max_iterations: 30,
                    ..Default::default()
                };
                let mut q = q_targets.unwrap_or_else(|| self.q.clone());
                for (k, p) in t.iter().enumerate() {
                    q = self.model.ik_finger_with(k, p, &q, &opts)?.q;
                }
                tip_goals = Some(self.model.tip_positions(&q));
                q_targets = Some(q);
            }
        }
        if let Some(h) = c.arm_height {
            crate::error::check_finite("command", "arm_height", &[h])?;
            self.arm_target = h;
        }
        self.forces = forces;
        match &mut self.fingers {
            Fingers::Tips(t) => t.targets = targets,
            Fingers::Articulated(a) => {
                a.q_targets = q_targets;
                a.tip_goals = tip_goals;
                a.extra_tau = extra_tau;
            }
        }
        Ok(())
    }

    pub(super) fn apply_actuation(&mut self) {
        let dt = self.cfg.physics.dt;
        if let Some(p) = &self.object_held {
            self.world.pw.bodies[self.world.object]
                .set_next_kinematic_position(super::conv::pose_to_rapier(p));
        }
        // the arm: rate-limited toward its target
        let da =
            (self.arm_target - self.arm).clamp(-self.cfg.arm_speed * dt, self.cfg.arm_speed * dt);
        let arm_v = da / dt;
        self.arm += da;
        let Fingers::Tips(free) = &self.fingers else {
            self.actuate_articulated();
            return;
        };
        let palm = self.palm_pose();
        let rot = palm.rotation;
        let g = Vector3::new(0.0, 0.0, -super::world::GRAVITY);
        for (k, tip) in free.tips.iter().enumerate() {
            let body = &self.world.pw.bodies[tip.body];
            let p = point_from_rapier(body.translation());
            let v = vec_from_rapier(body.linvel());
            let v_rel = v - Vector3::new(0.0, 0.0, arm_v);
            let mut f = rot * self.forces[k];
            match &free.targets {
                Some(t) => {
                    f += (palm * t[k] - p) * self.cfg.tip_stiffness - v_rel * self.cfg.tip_damping;
                }
                None => f -= v_rel * self.cfg.tip_free_damping,
            }
            if !self.cmd.gravity_compensation {
                f += g * self.cfg.tip_mass;
            }
            if let Some(ext) = &self.tip_external {
                f += ext[k];
            }
            let body = &mut self.world.pw.bodies[tip.body];
            body.reset_forces(false);
            body.add_force(vec_to_rapier(&f), false);
        }
    }

    pub(super) fn actuate_articulated(&mut self) {
        let Fingers::Articulated(a) = &self.fingers else {
            return;
        };
        let rig = &a.rig;
        let n = self.model.dof();
        rig.set_arm(&mut self.world, self.arm - a.raise);
        // tip targets: Cartesian impedance (below), the joint motors as without targets (their free damping);
        // joint targets alone: the joint motors' PD
        let motor_targets = match &a.tip_goals {
            Some(_) => None,
            None => a.q_targets.as_ref(),
        };
        rig.set_motors(
            &mut self.world,
            motor_targets,
            self.cfg.joint_stiffness,
            self.cfg.joint_damping,
            self.cfg.joint_free_damping,
        );
        let palm = self.palm_pose();
        let mut tau = a.extra_tau.clone();
        // one forward kinematics of q for the step, shared by the gravity compensation and the Jacobians
        let poses = self.model.fk(&self.q);
        if self.cmd.gravity_compensation {
            let g = palm.rotation.inverse() * Vector3::new(0.0, 0.0, -super::world::GRAVITY);
            let mut tau_g = DVector::zeros(n);
            self.model
                .tree
                .gravity_torques_into(&poses, &g, tau_g.as_mut_slice());
            tau += tau_g;
        }
        let mut j = nalgebra::Matrix6xX::zeros(n);
        if let Some(goals) = &a.tip_goals {
            // the fingertips fidelity's Cartesian impedance at the tip centre, J^T (K (x(q_t) - x(q)) - D v):
            // the same tip force for the same position error whatever the finger's posture (a joint-space PD
            // is, at the tip, k (J J^T)^-1: anisotropic, and a target moved along the surface pulled the tip off it)
            let centres = self.model.tip_positions_from_poses(&poses);
            for (k, (g, c)) in goals.iter().zip(&centres).enumerate() {
                self.model.jacobian_at_palm_point_into(
                    &poses,
                    self.model.fingers[k].tip_link,
                    c,
                    &mut j,
                );
                let jv = j.fixed_rows::<3>(0);
                // the tip centre's velocity relative to the palm
                let v = jv * &self.qd;
                let f = (g - c) * self.cfg.tip_stiffness - v * self.cfg.tip_damping;
                tau += jv.transpose() * f;
            }
        }
        // the Jacobian at each finger's contact point (the tip centre when not in contact), computed once for
        // J^T f and the joint-limit avoidance
        let mut j_contact: Vec<Option<nalgebra::Matrix6xX<f64>>> =
            vec![None; self.model.fingers.len()];
        for (k, f) in self.forces.iter().enumerate() {
            if f.norm() == 0.0 {
                continue;
            }
            // J^T f with the Jacobian at the contact point
            let jk = self.contact_jacobian(&poses, k, &mut j_contact);
            tau += jk.fixed_rows::<3>(0).transpose() * f;
        }
        if self.cfg.null_space_stiffness > 0.0 {
            self.add_joint_limit_avoidance(&poses, &mut j_contact, &mut tau);
        }
        if let Some(ext) = &self.tip_external {
            // an external force at a tip-sphere centre acts on the joints through J^T
            let centres = rig.tip_centres(&self.world, &self.model);
            let inv = palm.inverse();
            for (k, f) in ext.iter().enumerate() {
                self.model.jacobian_at_palm_point_into(
                    &poses,
                    self.model.fingers[k].tip_link,
                    &(inv * centres[k]),
                    &mut j,
                );
                tau += j.fixed_rows::<3>(0).transpose() * (inv.rotation * f);
            }
        }
        rig.apply_torques(&mut self.world, &tau);
        if let Fingers::Articulated(a) = &mut self.fingers {
            a.applied_tau = tau;
        }
    }
}

impl SimHand {
    /// The 6 x n Jacobian of finger `k`'s tip link at its sensed contact point `obs.tips[k]` (the tip centre
    /// out of contact), from `poses`: computed on first use in the step and kept in `cache[k]`.
    fn contact_jacobian<'a>(
        &self,
        poses: &[nalgebra::Isometry3<f64>],
        k: usize,
        cache: &'a mut [Option<nalgebra::Matrix6xX<f64>>],
    ) -> &'a nalgebra::Matrix6xX<f64> {
        cache[k].get_or_insert_with(|| {
            let mut j = nalgebra::Matrix6xX::zeros(self.model.dof());
            self.model.jacobian_at_palm_point_into(
                poses,
                self.model.fingers[k].tip_link,
                &self.obs.tips[k],
                &mut j,
            );
            j
        })
    }

    /// Adds to `tau` each finger's joint-limit avoidance: `N (k (q_mid - q))`, with `N = I - J^T (J J^T)^-1 J`
    /// the null-space projector of the finger's 3 x n tip Jacobian `J` at its contact point (the tip centre
    /// out of contact) and `k` [`super::SimConfig::null_space_stiffness`]. `J N = 0`, so the term changes
    /// neither the tip force nor, at rest, the tip position: it only keeps a finger's redundant joint
    /// motion (4 joints for a 3-D tip position) away from the joint limits, which the tip forces alone leave
    /// to drift (Liegeois 1977, the gradient of a joint-range cost projected into the null space).
    fn add_joint_limit_avoidance(
        &self,
        poses: &[nalgebra::Isometry3<f64>],
        j_contact: &mut [Option<nalgebra::Matrix6xX<f64>>],
        tau: &mut DVector<f64>,
    ) {
        let k = self.cfg.null_space_stiffness;
        let tree = &self.model.tree;
        // the middle of joint i's range (a continuous joint: where it is, nothing to avoid)
        let mid = |i: usize| {
            let jt = &tree.joints[tree.actuated[i]];
            if jt.lower.is_finite() && jt.upper.is_finite() {
                0.5 * (jt.lower + jt.upper)
            } else {
                self.q[i]
            }
        };
        for (f, finger) in self.model.fingers.iter().enumerate() {
            let j = self.contact_jacobian(poses, f, j_contact);
            // t0 = k (q_mid - q) on the finger's joints; N t0 = t0 - J^T (J J^T)^-1 J t0
            let t0 = |i: usize| k * (mid(i) - self.q[i]);
            let mut jt0 = Vector3::zeros();
            let mut jjt = Matrix3::identity() * 1e-9;
            for &i in &finger.joints {
                let c = j.fixed_view::<3, 1>(0, i).into_owned();
                jt0 += c * t0(i);
                jjt += c * c.transpose();
            }
            let Some(inv) = jjt.try_inverse() else {
                continue;
            };
            let y = inv * jt0;
            for &i in &finger.joints {
                tau[i] += t0(i) - j.fixed_view::<3, 1>(0, i).dot(&y);
            }
        }
    }
}

pub(super) fn check_len(source: &str, field: &str, found: usize, expected: usize) -> Result<()> {
    if found != expected {
        return Err(Error::invalid_found(
            source,
            field,
            format!("{expected} entries"),
            found,
        ));
    }
    Ok(())
}
