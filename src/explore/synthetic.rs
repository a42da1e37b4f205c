//! A small quasi-static synthetic hand for tests and demos: point fingers on planar facets of a rigid object
//! with known normals and one Coulomb friction coefficient.
//!
//! Each period: a finger under position control (`tip_targets`) moves toward its target, kept on its facet,
//! at `position_speed`; a force-controlled finger stays if its force is inside the cone and slides along the
//! tangential part of its force at `slip_speed` otherwise (its direction optionally skewed by `slip_skew`
//! about the normal, to mimic imperfect slips; with `slip_mobility`, viscously: at most `slip_mobility` times
//! the force beyond the cone, like a damped finger); a force pulling away, or a contact leaving its facet, loses
//! touch. The object translates at `mobility * (|F| - table_friction)` along the net transmitted force `F`
//! when `|F|` exceeds the table's friction (fixed when `mobility = 0`).

use crate::error::Result;
use crate::hand::{Command, Hand, HandLayout, HandSensors, Observation};
use nalgebra::{
    DVector, Isometry3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3,
};

/// One planar facet under one finger, object frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Facet {
    /// Initial contact point (m).
    pub point: Point3<f64>,
    /// Outward unit normal.
    pub normal: Vector3<f64>,
    /// The contact is lost beyond this distance from `point` (m).
    pub half_size: f64,
}

/// The synthetic hand (see the module doc).
#[derive(Debug, Clone)]
pub struct PlaneHand {
    layout: HandLayout,
    /// Friction coefficient of every contact.
    pub mu: f64,
    /// Facets, one per finger.
    pub facets: Vec<Facet>,
    /// Sliding speed of a slipping finger (m/s).
    pub slip_speed: f64,
    /// Speed of position control (m/s).
    pub position_speed: f64,
    /// Rotation of the sliding direction about the normal (rad).
    pub slip_skew: f64,
    /// Viscous slides: a slipping finger's speed is at most this many m/s per newton of tangential force beyond
    /// the cone, `|f_t| - mu f_n` (`None`: always `slip_speed`).
    pub slip_mobility: Option<f64>,
    /// Object speed per newton of net force beyond the table friction (m/s/N); 0 = fixed object.
    pub mobility: f64,
    /// Net force the table holds without the object moving (N).
    pub table_friction: f64,
    pose: Isometry3<f64>,
    contacts: Vec<Point3<f64>>,
    touch: Vec<bool>,
    transmitted: Vec<Vector3<f64>>,
    command: Command,
    t: f64,
}

impl PlaneHand {
    /// A hand on `facets` (the last finger is the thumb), friction `mu`, object at `pose` in the palm frame.
    pub fn new(facets: Vec<Facet>, mu: f64, pose: Isometry3<f64>) -> PlaneHand {
        let n = facets.len();
        let mut fingers: Vec<String> = (0..n.saturating_sub(1))
            .map(|i| format!("finger{i}"))
            .collect();
        if n == 4 {
            fingers = vec!["index".into(), "middle".into(), "ring".into()];
        }
        fingers.push("thumb".into());
        PlaneHand {
            layout: HandLayout {
                tip_links: fingers.iter().map(|f| format!("{f}_tip")).collect(),
                fingers,
                thumb: n.saturating_sub(1),
                joints: vec![],
                dt: 0.002,
            },
            mu,
            contacts: facets.iter().map(|f| f.point).collect(),
            touch: vec![true; n],
            transmitted: vec![Vector3::zeros(); n],
            facets,
            slip_speed: 0.02,
            position_speed: 0.02,
            slip_skew: 0.0,
            slip_mobility: None,
            mobility: 0.0,
            table_friction: 0.5,
            pose,
            command: Command::default(),
            t: 0.0,
        }
    }

    /// Three fingers at y = +3 cm on facets tilted about the object's z axis by `tilts_deg` (index, middle,
    /// ring), the thumb at y = -3 cm on a facet facing it; friction `mu`; the object 8 cm from the palm, not
    /// turned (so the mid-range centre is the object's centre).
    pub fn tilted(tilts_deg: [f64; 3], mu: f64) -> PlaneHand {
        let mut facets = vec![];
        for (k, tilt) in tilts_deg.iter().enumerate() {
            let x = -0.025 + 0.025 * k as f64;
            let r = Rotation3::from_axis_angle(&Vector3::z_axis(), tilt.to_radians());
            facets.push(Facet {
                point: Point3::new(x, 0.03, 0.0),
                normal: r * Vector3::y(),
                half_size: 0.015,
            });
        }
        facets.push(Facet {
            point: Point3::new(0.0, -0.03, 0.0),
            normal: -Vector3::y(),
            half_size: 0.015,
        });
        let pose = Isometry3::from_parts(
            Translation3::new(0.08, 0.0, 0.05),
            UnitQuaternion::identity(),
        );
        PlaneHand::new(facets, mu, pose)
    }

    /// True inward unit normals at the contacts, palm frame (what the exploration estimates).
    pub fn true_normals(&self) -> Vec<Vector3<f64>> {
        self.facets
            .iter()
            .map(|f| -(self.pose.rotation * f.normal))
            .collect()
    }

    /// Turns the object (and the contacts with it) by roll, pitch, yaw (rad) about its origin.
    pub fn rotate(&mut self, roll: f64, pitch: f64, yaw: f64) {
        self.pose.rotation =
            UnitQuaternion::from_euler_angles(roll, pitch, yaw) * self.pose.rotation;
    }

    /// The object's pose (palm frame).
    pub fn pose(&self) -> Isometry3<f64> {
        self.pose
    }
}

impl HandSensors for PlaneHand {
    fn layout(&self) -> &HandLayout {
        &self.layout
    }

    fn observe(&self) -> Observation {
        Observation {
            t: self.t,
            q: DVector::zeros(0),
            qd: DVector::zeros(0),
            tips: self.contacts.iter().map(|c| self.pose * c).collect(),
            forces: self.transmitted.clone(),
            touch: self.touch.clone(),
            marker: Some(self.pose),
        }
    }

    fn advance(&mut self) -> Result<bool> {
        let dt = self.layout.dt;
        let rot = self.pose.rotation;
        let inv = rot.inverse();
        let n = self.facets.len();
        let mut net = Vector3::zeros();
        for i in 0..n {
            let facet = &self.facets[i];
            let f = self
                .command
                .tip_forces
                .as_ref()
                .and_then(|v| v.get(i))
                .map(|f| inv * f)
                .unwrap_or_else(Vector3::zeros);
            let f_n = -f.dot(&facet.normal); // pressing force
            let f_t = f + facet.normal * f_n;
            let target = self.command.tip_targets.as_ref().and_then(|v| v.get(i));
            let mut tr = Vector3::zeros();
            if let Some(tg) = target {
                let tg = self.pose.inverse() * tg;
                let mut d = tg - self.contacts[i];
                d -= facet.normal * d.dot(&facet.normal); // stay on the facet
                let step = d.norm().min(self.position_speed * dt);
                if let Some(u) = d.try_normalize(1e-15) {
                    self.contacts[i] += u * step;
                }
                if f_n > 0.0 {
                    tr = f;
                }
                self.touch[i] = f_n >= 0.0;
            } else if f_n <= 0.0 {
                self.touch[i] = f.norm() == 0.0 && self.touch[i];
            } else {
                self.touch[i] = true;
                if f_t.norm() > self.mu * f_n {
                    let axis = Unit::new_normalize(facet.normal);
                    let dir = Rotation3::from_axis_angle(&axis, self.slip_skew) * f_t.normalize();
                    let excess = f_t.norm() - self.mu * f_n;
                    let speed = self
                        .slip_mobility
                        .map_or(self.slip_speed, |m| self.slip_speed.min(m * excess));
                    self.contacts[i] += dir * speed * dt;
                    tr = -facet.normal * f_n + f_t.normalize() * self.mu * f_n;
                } else {
                    tr = f;
                }
            }
            if (self.contacts[i] - facet.point).norm() > facet.half_size {
                self.touch[i] = false;
                tr = Vector3::zeros();
            }
            self.transmitted[i] = rot * tr;
            net += tr;
        }
        let excess = net.norm() - self.table_friction;
        if self.mobility > 0.0 && excess > 0.0 {
            let v = rot * net.normalize() * (self.mobility * excess);
            self.pose.translation.vector += v * dt;
        }
        self.t += dt;
        Ok(true)
    }

    /// Outward normals of the facets at the contacts.
    fn true_contact_normals(&self) -> Option<Vec<Option<Vector3<f64>>>> {
        Some(self.true_normals().iter().map(|n| Some(-n)).collect())
    }

    fn true_mu(&self) -> Option<f64> {
        Some(self.mu)
    }
}

impl Hand for PlaneHand {
    fn command(&mut self, command: &Command) -> Result<()> {
        self.command = command.clone();
        Ok(())
    }
}
