//! What the simulated hand senses every step (encoders, fingertip force sensors with their noise, touch,
//! the marker tracker) and the ground truth it knows besides (for logs and reports only).

use super::conv::point_from_rapier;
use super::hand::SimHand;
use crate::hand::Observation;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

/// The point of each fingertip the simulated hand reports as its position ([`Observation::tips`]), for every
/// reader of it: the explorer's slip test (eq. 5), the virtual frame, the manipulation's contact targets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum TipPosition {
    /// The true contact point: the tip sphere's point touching the object (its centre minus the tip radius
    /// along the true contact normal), as a hand with contact-location sensing would report it. A tip that
    /// rolls over an edge or onto the next facet reports a jump of the tip radius times the angle between
    /// the facets (5.5 mm between two faces of a 16-sided frustum), without sliding on the object.
    #[default]
    ContactPoint,
    /// Forward kinematics of the tip sphere's centre, shifted by a constant: the centre-to-contact vector
    /// (palm frame) at the finger's first touch, so that it starts at the contact point and moves as the
    /// centre moves. What a hand without contact-location sensing reports: the paper's Allegro with OMD
    /// sensors measures fingertip positions through its encoders (Sec. IV-B3: "fingertip displacement as the
    /// indicator of gross slips"). Rolling over an edge moves it only as far as the centre moves.
    Fingertip,
}

impl TipPosition {
    /// The reported position (world frame) of a fingertip whose sphere of radius `r` is centred at `centre`
    /// (world), touching along the outward object normal `contact` (world; `None` out of touch), with the palm
    /// at `palm`; `held` is the finger's centre-to-reported-point offset in the palm frame (zero before its
    /// first touch), updated here.
    ///
    /// A touching finger reports its contact point (`centre - r n`) and keeps that offset; a finger out of
    /// touch reports the point of its sphere that last touched, the same point its contact-point targets
    /// are taken for (`Hand::command`), not its centre: no tip-radius jump when the touch flag drops. With
    /// [`TipPosition::Fingertip`] the offset of the first touch is kept from then on, touching or not.
    pub fn reported(
        self,
        centre: &Point3<f64>,
        contact: Option<&Vector3<f64>>,
        r: f64,
        palm: &UnitQuaternion<f64>,
        held: &mut Vector3<f64>,
    ) -> Point3<f64> {
        let track = self == TipPosition::ContactPoint || *held == Vector3::zeros();
        match contact {
            Some(n) if track => {
                *held = palm.inverse() * (n * r);
                centre - n * r
            }
            _ => centre - palm * *held,
        }
    }

    /// Its name on the command line and in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            TipPosition::ContactPoint => "contact-point",
            TipPosition::Fingertip => "fingertip",
        }
    }
}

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
            let contact = c.normal.filter(|_| touching);
            let p = self.cfg.tip_position.reported(
                &centres_world[k],
                contact.as_ref(),
                r,
                &palm.rotation,
                &mut self.held_offsets[k],
            );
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

#[cfg(test)]
mod tests {
    use super::TipPosition;
    use nalgebra::{Point3, UnitQuaternion, Vector3};

    /// A tip of radius 14 mm touching a facet, then the next facet of a 16-sided prism (22.5 deg further
    /// round) without its centre moving, then lifted off: the contact point jumps by 2 r sin(11.25 deg) =
    /// 5.5 mm, the fingertip position not at all; out of touch both keep their last offset.
    #[test]
    fn a_tip_rolling_onto_the_next_facet_jumps_only_as_a_contact_point() {
        let r = 0.014;
        let palm = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
        let centre = Point3::new(0.1, 0.02, 0.05);
        let a = 22.5f64.to_radians();
        let n1 = Vector3::new(1.0, 0.0, 0.0);
        let n2 = Vector3::new(a.cos(), a.sin(), 0.0);
        for (mode, jump) in [
            (TipPosition::ContactPoint, 2.0 * r * (a / 2.0).sin()),
            (TipPosition::Fingertip, 0.0),
        ] {
            let mut held = Vector3::zeros();
            // before the first touch: the centre
            let free = mode.reported(&centre, None, r, &palm, &mut held);
            assert_eq!(free, centre);
            let p1 = mode.reported(&centre, Some(&n1), r, &palm, &mut held);
            assert!((p1 - (centre - n1 * r)).norm() < 1e-15);
            let p2 = mode.reported(&centre, Some(&n2), r, &palm, &mut held);
            assert!(
                ((p2 - p1).norm() - jump).abs() < 1e-12,
                "{mode:?}: {}",
                (p2 - p1).norm()
            );
            // lifted off, the centre moved 1 mm: the last offset, moved with the centre
            let moved = centre + Vector3::new(0.0, 0.0, 0.001);
            let p3 = mode.reported(&moved, None, r, &palm, &mut held);
            assert!((p3 - (p2 + Vector3::new(0.0, 0.0, 0.001))).norm() < 1e-12);
        }
    }
}
