//! What the simulated hand senses every step (encoders, fingertip force sensors with their noise, touch,
//! the marker tracker) and the ground truth it knows besides (for logs and reports only).

use super::conv::point_from_rapier;
use super::hand::SimHand;
use crate::hand::Observation;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

impl SimHand {
    /// Ground truth: object pose in the world.
    pub fn true_object_pose_world(&self) -> Isometry3<f64> {
        self.world.object_pose()
    }

    /// Ground truth: object pose in the palm frame.
    pub fn true_object_pose(&self) -> Isometry3<f64> {
        self.palm_pose().inverse() * self.world.object_pose()
    }

    /// Ground truth: outward object normals at the current contacts (palm frame), `None` where not in contact.
    pub fn true_normals(&self) -> Vec<Option<Vector3<f64>>> {
        let r = self.palm_pose().rotation;
        self.normals
            .iter()
            .map(|n| n.map(|n| r.inverse() * n))
            .collect()
    }

    /// Ground truth: the object's friction coefficient.
    pub fn true_mu(&self) -> f64 {
        self.object.mu
    }

    /// Ground truth: noise-free contact forces the fingers apply to the object (palm frame, N).
    pub fn true_forces(&self) -> Vec<Vector3<f64>> {
        let r = self.palm_pose().rotation;
        self.true_forces.iter().map(|f| r.inverse() * f).collect()
    }

    /// Ground truth: fingertip sphere centres (palm frame), kinematic: with the dome, the spheres' rest positions.
    pub fn true_tip_centres(&self) -> Vec<Point3<f64>> {
        let inv = self.palm_pose().inverse();
        self.tip_centres_world().iter().map(|p| inv * p).collect()
    }

    pub(super) fn sense(&mut self) {
        let dt = self.cfg.physics.dt;
        let palm = self.palm_pose();
        let inv = palm.inverse();
        let nf = self.model.fingers.len();
        let r = self.model.tip_radius;
        let mut centres_world = self.tip_centres_world();
        if self.cfg.physics.tip_contact.compliance().is_some() {
            // the dome's give: the sphere sits its spring's deflection from the kinematic tip, and the OMD
            // measures that deflection (its force reading is the deflection times the dome's stiffness), so
            // the contact point is the sphere's
            for (k, c) in centres_world.iter_mut().enumerate() {
                *c = point_from_rapier(self.world.pw.colliders[self.tip_collider(k)].translation());
            }
        }
        let mut tips = Vec::with_capacity(nf);
        let mut forces = Vec::with_capacity(nf);
        let mut touch = Vec::with_capacity(nf);
        #[allow(clippy::needless_range_loop)]
        for k in 0..nf {
            let c = self.world.contact(self.tip_collider(k));
            self.true_forces[k] = c.force;
            self.normals[k] = c.normal;
            let f_palm = inv.rotation * c.force
                + Vector3::new(
                    self.noise.normal(self.cfg.force_noise),
                    self.noise.normal(self.cfg.force_noise),
                    self.noise.normal(self.cfg.force_noise),
                );
            let touching = f_palm.norm() > self.cfg.touch_threshold;
            let mut p = centres_world[k];
            if let (true, Some(n)) = (touching, c.normal) {
                p -= n * r;
                self.held_offsets[k] = inv.rotation * (n * r);
            } else {
                // a finger out of touch reports the point of its sphere that last touched, the same point its
                // contact-point targets are taken for (`Hand::command`), not its centre: no tip-radius jump in
                // the contact point when the touch flag drops (both fidelities; zero before the first touch)
                p -= palm.rotation * self.held_offsets[k];
            }
            let noise = Vector3::new(
                self.noise.normal(self.cfg.tip_noise),
                self.noise.normal(self.cfg.tip_noise),
                self.noise.normal(self.cfg.tip_noise),
            );
            tips.push(inv * p + noise);
            forces.push(f_palm);
            touch.push(touching);
        }
        // encoders: the joints follow the tips by IK at 100 Hz
        let every = ((0.01 / dt).round() as u64).max(1);
        if let Some((q, qd)) = self.fingers.joint_state(&self.world) {
            self.q = q;
            self.qd = qd;
        } else if self.step.is_multiple_of(every) && self.step > 0 {
            let opts = crate::hand::IkOptions {
                restarts: false,
                max_iterations: 3,
                tolerance: 1e-5,
                ..Default::default()
            };
            let mut q = self.q.clone();
            for (k, cw) in centres_world.iter().enumerate() {
                if let Ok(res) = self.model.ik_finger_with(k, &(inv * cw), &q, &opts) {
                    q = res.q;
                }
            }
            self.qd = (&q - &self.q) / (every as f64 * dt);
            self.q = q;
        }
        let q_meas = self
            .q
            .map(|x| x + self.noise.normal(self.cfg.encoder_noise));
        // marker tracker
        let marker_every = ((1.0 / self.cfg.marker_rate / dt).round() as u64).max(1);
        let mut marker = self.obs.marker;
        if self.step.is_multiple_of(marker_every) {
            let truth = inv * self.world.object_pose();
            let dp = Vector3::new(
                self.noise.normal(self.cfg.marker_position_noise),
                self.noise.normal(self.cfg.marker_position_noise),
                self.noise.normal(self.cfg.marker_position_noise),
            );
            let dr = Vector3::new(
                self.noise.normal(self.cfg.marker_rotation_noise),
                self.noise.normal(self.cfg.marker_rotation_noise),
                self.noise.normal(self.cfg.marker_rotation_noise),
            );
            marker = Some(Isometry3::from_parts(
                Translation3::from(truth.translation.vector + dp),
                UnitQuaternion::new(dr) * truth.rotation,
            ));
        }
        self.obs = Observation {
            t: self.step as f64 * dt,
            q: q_meas,
            qd: self.qd.clone(),
            tips,
            forces,
            touch,
            marker,
        };
    }
}
