//! A hand: a kinematic tree plus its fingers (tip links), thumb and tip radius.

use super::config::{FingerSpec, HandConfig};
use super::iface::HandLayout;
use super::kinematics::{IkOptions, IkResult};
use super::tree::{KinematicTree, Shape};
use crate::error::{Error, Result};
use nalgebra::{DVector, Isometry3, Matrix3xX, Matrix6xX, Point3, Vector3};
use std::collections::BTreeMap;
use std::path::Path;

/// The embedded Allegro right-hand URDF (`data/hands/allegro_right.urdf`).
pub const ALLEGRO_URDF: &str = include_str!("../../data/hands/allegro_right.urdf");
/// The embedded Allegro hand config (`data/hands/allegro_right.hand.json`).
pub const ALLEGRO_CONFIG: &str = include_str!("../../data/hands/allegro_right.hand.json");

/// One finger of a hand.
#[derive(Debug, Clone, PartialEq)]
pub struct Finger {
    /// Finger name.
    pub name: String,
    /// Index of the fingertip link in the tree's links; the tip point is this link's origin.
    pub tip_link: usize,
    /// Actuated joints (indices into `q`) between the root and the tip, root to tip.
    pub joints: Vec<usize>,
}

/// A hand model: kinematics, fingers, thumb, tip radius.
#[derive(Debug, Clone, PartialEq)]
pub struct HandModel {
    /// The kinematic tree (links, joints, mass properties, shapes).
    pub tree: KinematicTree,
    /// Fingers, in order.
    pub fingers: Vec<Finger>,
    /// Index into `fingers` of the opposing thumb.
    pub thumb: usize,
    /// Fingertip sphere radius (m).
    pub tip_radius: f64,
}

impl HandModel {
    /// The Allegro right hand from the data embedded in the binary (runs anywhere).
    pub fn allegro() -> Result<HandModel> {
        let tree =
            KinematicTree::from_urdf_str(ALLEGRO_URDF, "embedded:data/hands/allegro_right.urdf")?;
        let config = HandConfig::parse(
            ALLEGRO_CONFIG.as_bytes(),
            "embedded:data/hands/allegro_right.hand.json",
        )?;
        Self::from_tree_and_config(tree, &config, "embedded:data/hands/allegro_right.hand.json")
    }

    /// Loads a URDF and, if given, a hand config file (its `urdf` field is ignored: `urdf` wins). Without a
    /// config the URDF's leaf links are the fingertips (see [`HandModel::with_tips`]).
    pub fn load(urdf: &Path, config: Option<&Path>) -> Result<HandModel> {
        let tree = KinematicTree::from_urdf_file(urdf)?;
        match config {
            Some(c) => {
                let cfg = HandConfig::read(c)?;
                Self::from_tree_and_config(tree, &cfg, &c.display().to_string())
            }
            None => Self::with_tips(tree, None),
        }
    }

    /// Loads a hand config file and the URDF it names (relative to the config file's folder).
    pub fn from_config_file(config: &Path) -> Result<HandModel> {
        let cfg = HandConfig::read(config)?;
        let src = config.display().to_string();
        let urdf = cfg.urdf.as_ref().ok_or_else(|| {
            Error::invalid(
                &src,
                "urdf",
                "the URDF file name (or give the URDF separately with --urdf)",
            )
        })?;
        let dir = config.parent().unwrap_or(Path::new("."));
        let tree = KinematicTree::from_urdf_file(&dir.join(urdf))?;
        Self::from_tree_and_config(tree, &cfg, &src)
    }

    /// Builds a hand from a tree and a validated config; `source` names the config in errors.
    pub fn from_tree_and_config(
        tree: KinematicTree,
        config: &HandConfig,
        source: &str,
    ) -> Result<HandModel> {
        config.validate(source)?;
        let mut fingers = Vec::with_capacity(config.fingers.len());
        for (i, FingerSpec { name, tip_link }) in config.fingers.iter().enumerate() {
            fingers.push(make_finger(
                &tree,
                name,
                tip_link,
                source,
                &format!("fingers[{i}].tip_link"),
            )?);
        }
        let thumb = config
            .fingers
            .iter()
            .position(|f| f.name == config.thumb)
            .ok_or_else(|| {
                Error::invalid_found(source, "thumb", "one of the finger names", &config.thumb)
            })?;
        Ok(HandModel {
            tree,
            fingers,
            thumb,
            tip_radius: config.tip_radius,
        })
    }

    /// Builds a hand whose fingertips are the links `tips` (or, with `None`, the URDF's leaf links). Fingers
    /// are named after their tip links; the thumb is the last finger; the tip radius is that of a sphere
    /// collision shape centred on the first tip link, or 0.
    pub fn with_tips(tree: KinematicTree, tips: Option<&[String]>) -> Result<HandModel> {
        let src = tree.source.clone();
        let names: Vec<String> = match tips {
            Some(t) => t.to_vec(),
            None => tree
                .leaf_links()
                .into_iter()
                .map(|l| tree.links[l].name.clone())
                .collect(),
        };
        if names.is_empty() {
            return Err(Error::invalid(&src, "tips", "at least one fingertip link"));
        }
        let mut fingers = Vec::with_capacity(names.len());
        for (i, n) in names.iter().enumerate() {
            if names[..i].contains(n) {
                return Err(Error::invalid_found(
                    &src,
                    "tips",
                    "distinct fingertip links",
                    n,
                ));
            }
            fingers.push(make_finger(&tree, n, n, &src, "tips")?);
        }
        let tip_radius = tree.links[fingers[0].tip_link]
            .collisions
            .iter()
            .find_map(|g| match g.shape {
                Shape::Sphere { radius } if g.origin.translation.vector.norm() < 1e-9 => {
                    Some(radius)
                }
                _ => None,
            })
            .unwrap_or(0.0);
        let thumb = fingers.len() - 1;
        Ok(HandModel {
            tree,
            fingers,
            thumb,
            tip_radius,
        })
    }

    /// Number of actuated joints (length of `q`).
    pub fn dof(&self) -> usize {
        self.tree.dof()
    }

    /// Actuated joint names in `q` order (the names of the Jacobian columns).
    pub fn joint_names(&self) -> Vec<String> {
        self.tree.joint_names()
    }

    /// `(lower, upper)` of each actuated joint, `q` order.
    pub fn joint_limits(&self) -> Vec<(f64, f64)> {
        self.tree.joint_limits()
    }

    /// Middle of every joint's range (0 for continuous joints).
    pub fn mid_range_q(&self) -> DVector<f64> {
        self.tree.mid_range_q()
    }

    /// Finger index by name.
    pub fn finger_index(&self, name: &str) -> Option<usize> {
        self.fingers.iter().position(|f| f.name == name)
    }

    /// Fingertip link names, finger order.
    pub fn tip_link_names(&self) -> Vec<String> {
        self.fingers
            .iter()
            .map(|f| self.tree.links[f.tip_link].name.clone())
            .collect()
    }

    /// The [`HandLayout`] of this hand for a control period `dt` (s).
    pub fn layout(&self, dt: f64) -> HandLayout {
        HandLayout {
            fingers: self.fingers.iter().map(|f| f.name.clone()).collect(),
            tip_links: self.tip_link_names(),
            thumb: self.thumb,
            joints: self.joint_names(),
            dt,
        }
    }

    /// Pose of every link in the palm frame (index = link index in `tree.links`).
    pub fn fk(&self, q: &DVector<f64>) -> Vec<Isometry3<f64>> {
        self.tree.fk(q.as_slice())
    }

    /// Forward kinematics into a caller buffer (length `tree.links.len()`), no allocation.
    pub fn fk_into(&self, q: &DVector<f64>, poses: &mut [Isometry3<f64>]) {
        self.tree.fk_into(q.as_slice(), poses)
    }

    /// Fingertip centres (palm frame, m), finger order.
    pub fn tip_positions(&self, q: &DVector<f64>) -> Vec<Point3<f64>> {
        let poses = self.fk(q);
        self.tip_positions_from_poses(&poses)
    }

    /// Fingertip centres from link poses of [`HandModel::fk_into`].
    pub fn tip_positions_from_poses(&self, poses: &[Isometry3<f64>]) -> Vec<Point3<f64>> {
        self.fingers
            .iter()
            .map(|f| Point3::from(poses[f.tip_link].translation.vector))
            .collect()
    }

    /// Fingertip centres from link poses into a caller buffer (length = number of fingers), no allocation.
    pub fn tip_positions_into(&self, poses: &[Isometry3<f64>], out: &mut [Point3<f64>]) {
        for (o, f) in out.iter_mut().zip(&self.fingers) {
            *o = Point3::from(poses[f.tip_link].translation.vector);
        }
    }

    /// 3 x N linear Jacobian of finger `finger`'s tip centre (palm frame; columns = all actuated joints,
    /// zero for the joints of other fingers).
    pub fn tip_jacobian(&self, q: &DVector<f64>, finger: usize) -> Matrix3xX<f64> {
        let poses = self.fk(q);
        let mut out = Matrix3xX::zeros(self.dof());
        self.tip_jacobian_into(&poses, finger, &mut out);
        out
    }

    /// [`HandModel::tip_jacobian`] from link poses into a 3 x N buffer, no allocation.
    pub fn tip_jacobian_into(
        &self,
        poses: &[Isometry3<f64>],
        finger: usize,
        out: &mut Matrix3xX<f64>,
    ) {
        let l = self.fingers[finger].tip_link;
        let p = Point3::from(poses[l].translation.vector);
        self.tree.point_linear_jacobian_into(poses, l, &p, out);
    }

    /// 6 x N Jacobian `[linear; angular]` at `point` given in the frame of `link`, palm-frame aligned.
    pub fn jacobian(&self, q: &DVector<f64>, link: usize, point: &Point3<f64>) -> Matrix6xX<f64> {
        self.tree.jacobian(q.as_slice(), link, point)
    }

    /// 6 x N Jacobian at a palm-frame point `p` attached to `link` (e.g. a contact point), from link poses.
    pub fn jacobian_at_palm_point_into(
        &self,
        poses: &[Isometry3<f64>],
        link: usize,
        p: &Point3<f64>,
        out: &mut Matrix6xX<f64>,
    ) {
        self.tree.point_jacobian_into(poses, link, p, out)
    }

    /// Gravity-compensation torques u_g (paper eq. 8) for gravity `g` in the palm frame (m/s^2): the torques
    /// that cancel gravity on the fingers, `u_g = -sum J_com^T m g` (see
    /// [`KinematicTree::gravity_torques_into`]).
    pub fn gravity_torques(&self, q: &DVector<f64>, g: &Vector3<f64>) -> DVector<f64> {
        let poses = self.fk(q);
        let mut out = DVector::zeros(self.dof());
        self.tree
            .gravity_torques_into(&poses, g, out.as_mut_slice());
        out
    }

    /// Position IK of one fingertip with the default [`IkOptions`].
    pub fn ik_finger(
        &self,
        finger: usize,
        target: &Point3<f64>,
        q0: &DVector<f64>,
    ) -> Result<IkResult> {
        self.ik_finger_with(finger, target, q0, &IkOptions::default())
    }

    /// Position IK of one fingertip: moves only this finger's joints so that its tip centre reaches `target`
    /// (palm frame), starting from `q0`, within the joint limits. If the first start does not converge and
    /// `opts.restarts`, retries from the finger's mid-range configuration and from 1/4 and 3/4 of its ranges;
    /// returns the best result (check [`IkResult::converged`]). Errors on a bad finger index, a non-finite
    /// target or a `q0` of the wrong length.
    pub fn ik_finger_with(
        &self,
        finger: usize,
        target: &Point3<f64>,
        q0: &DVector<f64>,
        opts: &IkOptions,
    ) -> Result<IkResult> {
        let f = self.fingers.get(finger).ok_or_else(|| {
            Error::invalid_found(
                "ik",
                "finger",
                format!("a finger index below {}", self.fingers.len()),
                finger,
            )
        })?;
        crate::error::check_finite("ik", "target", target.coords.as_slice())?;
        if q0.len() != self.dof() {
            return Err(Error::invalid_found(
                "ik",
                "q0",
                format!("{} joint values", self.dof()),
                q0.len(),
            ));
        }
        crate::error::check_finite("ik", "q0", q0.as_slice())?;
        let origin = Point3::origin();
        let mut best =
            self.tree
                .ik_point(f.tip_link, &origin, &f.joints, target, q0.as_slice(), opts);
        if best.converged || !opts.restarts {
            return Ok(best);
        }
        let limits = self.joint_limits();
        for frac in [0.5, 0.25, 0.75] {
            let mut q = q0.clone();
            for &a in &f.joints {
                let (lo, hi) = limits[a];
                if lo.is_finite() && hi.is_finite() {
                    q[a] = lo + frac * (hi - lo);
                } else {
                    q[a] = (frac - 0.5) * std::f64::consts::PI;
                }
            }
            let r = self
                .tree
                .ik_point(f.tip_link, &origin, &f.joints, target, q.as_slice(), opts);
            let iterations = best.iterations + r.iterations;
            if r.error < best.error {
                best = r;
            }
            best.iterations = iterations;
            if best.converged {
                break;
            }
        }
        Ok(best)
    }

    /// Builds a joint vector from a map joint name -> value (rad or m), e.g. read from a JSON file `source`.
    /// Missing joints take the middle of their range. Unknown names are an error naming them all; so are
    /// non-finite values and, unless `allow_out_of_range`, values outside the limits.
    pub fn q_from_map(
        &self,
        map: &BTreeMap<String, f64>,
        allow_out_of_range: bool,
        source: &str,
    ) -> Result<DVector<f64>> {
        let unknown: Vec<&str> = map
            .keys()
            .filter(|k| self.tree.q_index(k).is_none())
            .map(|k| k.as_str())
            .collect();
        if !unknown.is_empty() {
            return Err(Error::invalid_found(
                source,
                unknown.join(", "),
                format!(
                    "names of actuated joints ({})",
                    self.joint_names().join(", ")
                ),
                format!("unknown joint name(s) {}", unknown.join(", ")),
            ));
        }
        let mut q = self.mid_range_q();
        let limits = self.joint_limits();
        for (name, &v) in map {
            let i = self.tree.q_index(name).unwrap_or(0);
            crate::error::check_finite(source, name, &[v])?;
            let (lo, hi) = limits[i];
            if !allow_out_of_range && (v < lo || v > hi) {
                return Err(Error::invalid_found(
                    source,
                    name,
                    format!("a value within the joint limits [{lo}, {hi}] (or pass --allow-out-of-range)"),
                    v,
                ));
            }
            q[i] = v;
        }
        Ok(q)
    }
}

fn make_finger(
    tree: &KinematicTree,
    name: &str,
    tip: &str,
    source: &str,
    field: &str,
) -> Result<Finger> {
    let l = tree.link_index(tip).ok_or_else(|| {
        Error::invalid_found(
            source,
            field,
            format!("the name of a link of the URDF {}", tree.source),
            tip,
        )
    })?;
    let joints = tree.links[l].chain.clone();
    if joints.is_empty() {
        return Err(Error::invalid_found(
            source,
            field,
            "a fingertip link moved by at least one actuated joint",
            tip,
        ));
    }
    Ok(Finger {
        name: name.to_string(),
        tip_link: l,
        joints,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allegro_loads_with_sixteen_joints_and_four_fingers() {
        let h = HandModel::allegro().unwrap();
        assert_eq!(h.dof(), 16);
        assert_eq!(h.fingers.len(), 4);
        assert_eq!(h.fingers[h.thumb].name, "thumb");
        let names = h.joint_names();
        for (i, n) in names.iter().enumerate() {
            assert_eq!(n, &format!("joint_{i}.0"));
        }
        for f in &h.fingers {
            assert_eq!(f.joints.len(), 4);
        }
        assert_eq!(h.tip_radius, 0.012);
    }

    #[test]
    fn index_tip_at_zero_matches_hand_computation() {
        let h = HandModel::allegro().unwrap();
        let q = DVector::zeros(16);
        let tips = h.tip_positions(&q);
        // Roll -5 deg about x turns +z into (0, sin 5deg, cos 5deg); the finger is 0.1355 m long.
        let a = 5f64.to_radians();
        let len = 0.0164 + 0.054 + 0.0384 + 0.0267;
        let expect = Point3::new(0.0, 0.0435 + len * a.sin(), -0.001542 + len * a.cos());
        assert!(
            (tips[0] - expect).norm() < 1e-9,
            "{:?} vs {:?}",
            tips[0],
            expect
        );
    }
}
