//! The virtual spring framework baseline (paper Sec. IV-F, eq. 9): each fingertip is tied to the virtual
//! object frame origin by a linear spring.
//!
//! Force on the object at contact `i` (eq. 9 with its direction made explicit; the paper writes only the
//! magnitude): `f_i = K_i (||v_fi|| - L_i) v_fi / ||v_fi||`, `v_fi = p_o - p_ci`, i.e. a stretched spring
//! (`||v_fi|| > L_i`) pushes the fingertip toward the frame origin. A compressed spring (`||v_fi|| < L_i`)
//! gives an outward force, as Hooke's law says; callers that cannot pull may clip it.
//!
//! Rest lengths are set at first touch, `L_i = 0.9 ||v_fi||` (paper). Default stiffness rule (the paper's
//! "hand-tuned value depending on the object weight", made explicit): every spring gets the stiffness that
//! makes its force at first touch equal to [`DEFAULT_SQUEEZE_PER_WEIGHT`] times the object weight `W`,
//! `K_i = DEFAULT_SQUEEZE_PER_WEIGHT * W / (0.1 ||v_fi||)`. With 4 fingers and mu >= 0.5 the friction then
//! available (`4 * 0.5 * W = 2 W`) holds the weight with a safety factor of about 2.

use crate::error::{check_finite, Error, Result};
use nalgebra::Vector3;

/// Rest length as a fraction of the first-touch distance to the frame origin (paper Sec. IV-F).
pub const REST_LENGTH_RATIO: f64 = 0.9;

/// Default first-touch squeeze force per finger, in multiples of the object weight (see the module doc).
pub const DEFAULT_SQUEEZE_PER_WEIGHT: f64 = 1.0;

/// Below this distance (m) from the frame origin a contact has no spring direction.
const MIN_DISTANCE: f64 = 1e-9;

/// Virtual springs from the fingertips to the virtual object frame origin (eq. 9).
#[derive(Debug, Clone, PartialEq)]
pub struct VirtualSprings {
    /// Rest length `L_i` of each spring (m).
    pub rest_lengths: Vec<f64>,
    /// Stiffness `K_i` of each spring (N/m).
    pub stiffness: Vec<f64>,
}

impl VirtualSprings {
    /// Springs at first touch (eq. 9): `L_i = 0.9 ||v_fi||` and the default stiffness rule for an object of
    /// weight `object_weight` (newtons, > 0), see the module doc. `contacts` and `origin` in the same frame.
    pub fn at_first_touch(
        contacts: &[Vector3<f64>],
        origin: &Vector3<f64>,
        object_weight: f64,
    ) -> Result<Self> {
        check_finite("virtual springs", "object_weight", &[object_weight])?;
        if object_weight <= 0.0 {
            return Err(Error::invalid_found(
                "virtual springs",
                "object_weight",
                "a positive weight (N)",
                object_weight,
            ));
        }
        Self::with_squeeze(contacts, origin, DEFAULT_SQUEEZE_PER_WEIGHT * object_weight)
    }

    /// Springs at first touch whose force at first touch is `squeeze` newtons each (> 0):
    /// `L_i = 0.9 ||v_fi||`, `K_i = squeeze / (0.1 ||v_fi||)`.
    pub fn with_squeeze(
        contacts: &[Vector3<f64>],
        origin: &Vector3<f64>,
        squeeze: f64,
    ) -> Result<Self> {
        const SRC: &str = "virtual springs";
        check_finite(SRC, "squeeze", &[squeeze])?;
        check_finite(SRC, "origin", origin.as_slice())?;
        if squeeze <= 0.0 {
            return Err(Error::invalid_found(
                SRC,
                "squeeze",
                "a positive force (N)",
                squeeze,
            ));
        }
        if contacts.is_empty() {
            return Err(Error::invalid(SRC, "contacts", "at least one contact"));
        }
        let mut rest_lengths = Vec::with_capacity(contacts.len());
        let mut stiffness = Vec::with_capacity(contacts.len());
        for (i, p) in contacts.iter().enumerate() {
            check_finite(SRC, &format!("contacts[{i}]"), p.as_slice())?;
            let d = (origin - p).norm();
            if d < MIN_DISTANCE {
                return Err(Error::invalid_found(
                    SRC,
                    format!("contacts[{i}]"),
                    "a contact away from the virtual frame origin",
                    format!("distance {d:e} m"),
                ));
            }
            rest_lengths.push(REST_LENGTH_RATIO * d);
            stiffness.push(squeeze / ((1.0 - REST_LENGTH_RATIO) * d));
        }
        Ok(VirtualSprings {
            rest_lengths,
            stiffness,
        })
    }

    /// Spring forces on the object (eq. 9): `f_i = K_i (||v_fi|| - L_i) v_fi / ||v_fi||`,
    /// `v_fi = origin - contacts[i]`. A contact at the origin gets zero force (no direction).
    /// `contacts` must have one entry per spring.
    pub fn forces(
        &self,
        contacts: &[Vector3<f64>],
        origin: &Vector3<f64>,
    ) -> Result<Vec<Vector3<f64>>> {
        if contacts.len() != self.rest_lengths.len() {
            return Err(Error::invalid_found(
                "virtual springs",
                "contacts",
                format!("{} contacts (one per spring)", self.rest_lengths.len()),
                contacts.len(),
            ));
        }
        Ok(contacts
            .iter()
            .zip(self.rest_lengths.iter().zip(&self.stiffness))
            .map(|(p, (l, k))| {
                let v = origin - p;
                let d = v.norm();
                if d < MIN_DISTANCE {
                    Vector3::zeros()
                } else {
                    v * (k * (d - l) / d)
                }
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_touch_force_is_the_weight_multiple_toward_the_origin() {
        let o = Vector3::new(0.0, 0.0, 0.1);
        let ps = [Vector3::new(0.05, 0.0, 0.1), Vector3::new(0.0, -0.02, 0.1)];
        let s = VirtualSprings::at_first_touch(&ps, &o, 2.0).unwrap();
        assert!((s.rest_lengths[0] - 0.045).abs() < 1e-15);
        assert!((s.rest_lengths[1] - 0.018).abs() < 1e-15);
        let f = s.forces(&ps, &o).unwrap();
        for (fi, p) in f.iter().zip(&ps) {
            assert!((fi.norm() - 2.0 * DEFAULT_SQUEEZE_PER_WEIGHT).abs() < 1e-12);
            // Points from the contact toward the origin.
            assert!(fi.normalize().dot(&(o - p).normalize()) > 1.0 - 1e-12);
        }
    }

    #[test]
    fn hooke_law_is_linear_in_the_stretch() {
        let o = Vector3::zeros();
        let ps = [Vector3::new(0.1, 0.0, 0.0)];
        let s = VirtualSprings::with_squeeze(&ps, &o, 1.0).unwrap();
        // K = 1 / 0.01 = 100 N/m, L = 0.09 m.
        assert!((s.stiffness[0] - 100.0).abs() < 1e-9);
        let f = s.forces(&[Vector3::new(0.12, 0.0, 0.0)], &o).unwrap();
        assert!((f[0].x - (-100.0 * 0.03)).abs() < 1e-12);
        let f = s.forces(&[Vector3::new(0.08, 0.0, 0.0)], &o).unwrap();
        assert!(
            (f[0].x - 1.0).abs() < 1e-12,
            "compressed spring pushes outward"
        );
        let f = s.forces(&[Vector3::new(0.09, 0.0, 0.0)], &o).unwrap();
        assert!(f[0].norm() < 1e-12, "at rest length no force");
    }

    #[test]
    fn bad_input_is_rejected() {
        let o = Vector3::zeros();
        assert!(VirtualSprings::at_first_touch(&[o], &o, 1.0).is_err());
        assert!(VirtualSprings::at_first_touch(&[Vector3::x()], &o, 0.0).is_err());
        assert!(VirtualSprings::at_first_touch(&[], &o, 1.0).is_err());
        let s = VirtualSprings::at_first_touch(&[Vector3::x()], &o, 1.0).unwrap();
        assert!(s.forces(&[], &o).is_err());
    }
}
