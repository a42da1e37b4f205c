//! The kinematic tree of a hand, loaded from a URDF (urdf-rs) and validated.
//!
//! Links and joints keep their URDF names. Joints are stored in topological order (every joint after the joint
//! of its parent link), so a single forward pass computes every link pose. The *actuated* joints (revolute,
//! continuous, prismatic) are numbered in the order they appear in the URDF file: that order is the order of
//! every joint vector `q` and of the Jacobian columns.

use crate::error::{Error, Result};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// Kind of a joint (URDF `type`). Floating, planar and spherical joints are rejected at load time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, within limits (rad).
    Revolute,
    /// Rotation about the axis without limits (rad).
    Continuous,
    /// Translation along the axis, within limits (m).
    Prismatic,
    /// Rigid attachment (not actuated, no entry in `q`).
    Fixed,
}

impl JointKind {
    /// URDF spelling of the type.
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        }
    }

    /// True for the joint types that have a coordinate in `q`.
    pub fn is_actuated(self) -> bool {
        !matches!(self, JointKind::Fixed)
    }
}

/// One joint of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// URDF joint name.
    pub name: String,
    /// Joint type.
    pub kind: JointKind,
    /// Index of the parent link in [`KinematicTree::links`].
    pub parent: usize,
    /// Index of the child link in [`KinematicTree::links`].
    pub child: usize,
    /// Pose of the joint frame in the parent link frame (URDF `<origin xyz rpy>`).
    pub origin: Isometry3<f64>,
    /// The origin's roll-pitch-yaw as written in the URDF (rad).
    pub origin_rpy: [f64; 3],
    /// Unit joint axis in the joint frame (= child link frame). Meaningless for fixed joints.
    pub axis: Unit<Vector3<f64>>,
    /// Lower limit (rad or m); `-inf` for continuous joints.
    pub lower: f64,
    /// Upper limit (rad or m); `+inf` for continuous joints.
    pub upper: f64,
    /// Effort limit (N m or N), 0 if the URDF gives none.
    pub effort: f64,
    /// Velocity limit (rad/s or m/s), 0 if the URDF gives none.
    pub velocity: f64,
    /// Viscous damping (URDF `<dynamics damping>`), 0 if absent.
    pub damping: f64,
    /// Index into the joint vector `q`, for actuated joints.
    pub actuated: Option<usize>,
}

/// A collision or visual shape (URDF `<geometry>`), in its own frame [`Geometry::origin`].
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Box with full edge lengths (m), centred on its frame.
    Box {
        /// Full edge lengths along x, y, z (m).
        size: Vector3<f64>,
    },
    /// Cylinder along the z axis of its frame, centred on it.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Full length (m).
        length: f64,
    },
    /// Capsule along the z axis of its frame: a cylinder of `length` capped by two hemispheres.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length of the cylindrical part (m).
        length: f64,
    },
    /// Sphere centred on its frame.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A mesh file (e.g. `package://...`): kept for reference, not loaded. The simulator approximates it or
    /// says it cannot simulate it.
    Mesh {
        /// The URI as written in the URDF.
        filename: String,
        /// Scale along x, y, z.
        scale: Vector3<f64>,
    },
}

/// A shape placed in a link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// Pose of the shape frame in the link frame.
    pub origin: Isometry3<f64>,
    /// The shape.
    pub shape: Shape,
}

/// Mass properties of a link (URDF `<inertial>`), expressed in the link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Inertial {
    /// Mass (kg), >= 0.
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: Point3<f64>,
    /// Inertia tensor about the centre of mass, axes of the link frame (kg m^2).
    pub inertia: Matrix3<f64>,
}

/// One link of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// URDF link name.
    pub name: String,
    /// The joint whose child this link is (`None` for the root).
    pub parent_joint: Option<usize>,
    /// Joints whose parent this link is.
    pub child_joints: Vec<usize>,
    /// Mass properties.
    pub inertial: Inertial,
    /// Collision shapes.
    pub collisions: Vec<Geometry>,
    /// Visual shapes.
    pub visuals: Vec<Geometry>,
    /// Actuated joints between the root and this link, as indices into `q`, root to link.
    pub chain: Vec<usize>,
}

/// A validated kinematic tree.
#[derive(Debug, Clone, PartialEq)]
pub struct KinematicTree {
    /// Robot name (URDF `<robot name>`).
    pub name: String,
    /// Where the tree came from (file path or `embedded:...`), used in error messages.
    pub source: String,
    /// Links, in URDF order.
    pub links: Vec<Link>,
    /// Joints, in topological order (parents first).
    pub joints: Vec<Joint>,
    /// Index of the root link (the palm frame).
    pub root: usize,
    /// For each actuated joint index `i` (position in `q`), its index in [`KinematicTree::joints`].
    pub actuated: Vec<usize>,
    link_index: HashMap<String, usize>,
    joint_index: HashMap<String, usize>,
}

fn iso_from_pose(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [r, p, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    )
}

fn check_pose(src: &str, field: &str, pose: &urdf_rs::Pose) -> Result<()> {
    crate::error::check_finite(src, &format!("{field}.origin.xyz"), &pose.xyz.0)?;
    crate::error::check_finite(src, &format!("{field}.origin.rpy"), &pose.rpy.0)
}

fn convert_geometry(
    src: &str,
    field: &str,
    origin: &urdf_rs::Pose,
    g: &urdf_rs::Geometry,
) -> Result<Geometry> {
    check_pose(src, field, origin)?;
    let positive = |name: &str, v: f64| -> Result<()> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(Error::invalid_found(
                src,
                format!("{field}.geometry.{name}"),
                "a finite non-negative length (m)",
                v,
            ))
        }
    };
    let shape = match g {
        urdf_rs::Geometry::Box { size } => {
            for (i, s) in size.0.iter().enumerate() {
                positive(&format!("box.size[{i}]"), *s)?;
            }
            Shape::Box {
                size: Vector3::from(size.0),
            }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            positive("cylinder.radius", *radius)?;
            positive("cylinder.length", *length)?;
            Shape::Cylinder {
                radius: *radius,
                length: *length,
            }
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            positive("capsule.radius", *radius)?;
            positive("capsule.length", *length)?;
            Shape::Capsule {
                radius: *radius,
                length: *length,
            }
        }
        urdf_rs::Geometry::Sphere { radius } => {
            positive("sphere.radius", *radius)?;
            Shape::Sphere { radius: *radius }
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.map(|s| s.0).unwrap_or([1.0, 1.0, 1.0]);
            crate::error::check_finite(src, &format!("{field}.geometry.mesh.scale"), &scale)?;
            Shape::Mesh {
                filename: filename.clone(),
                scale: Vector3::from(scale),
            }
        }
    };
    Ok(Geometry {
        origin: iso_from_pose(origin),
        shape,
    })
}

/// Deepest element nesting hx lets urdf-rs parse (a URDF needs 5: robot, joint, limit...).
pub const MAX_URDF_DEPTH: usize = 64;

/// Deepest element nesting of XML text: `<a>` opens, `</a>` and `/>` close; comments, declarations,
/// processing instructions and quoted attribute values are skipped. Linear, no allocation.
pub fn xml_depth(text: &str) -> usize {
    let b = text.as_bytes();
    let (mut depth, mut max, mut i) = (0usize, 0usize, 0usize);
    let find = |from: usize, pat: &[u8]| {
        b[from.min(b.len())..]
            .windows(pat.len())
            .position(|w| w == pat)
            .map_or(b.len(), |p| from + p + pat.len())
    };
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        if b[i..].starts_with(b"<!--") {
            i = find(i + 4, b"-->");
        } else if b[i..].starts_with(b"<![CDATA[") {
            i = find(i + 9, b"]]>");
        } else if b[i..].starts_with(b"<?") || b[i..].starts_with(b"<!") {
            i = find(i + 2, b">");
        } else if b[i..].starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = find(i + 2, b">");
        } else {
            // An opening tag: scan to its '>' outside quotes; `/>` closes it at once.
            let mut j = i + 1;
            let mut quote = None;
            let mut selfclose = false;
            while j < b.len() {
                let c = b[j];
                match quote {
                    Some(q) if c == q => quote = None,
                    Some(_) => {}
                    None if c == b'"' || c == b'\'' => quote = Some(c),
                    None if c == b'>' => {
                        selfclose = j > i + 1 && b[j - 1] == b'/';
                        break;
                    }
                    None => {}
                }
                j += 1;
            }
            max = max.max(depth + 1);
            if !selfclose {
                depth += 1;
            }
            i = j + 1;
        }
    }
    max
}

impl KinematicTree {
    /// Loads and validates a URDF file (plain URDF XML; xacro is not expanded).
    pub fn from_urdf_file(path: &Path) -> Result<KinematicTree> {
        let bytes = crate::output::read_input(path, crate::output::InputKind::Urdf)?;
        let text = String::from_utf8(bytes).map_err(|_| {
            Error::invalid(path.display().to_string(), "file", "UTF-8 encoded URDF XML")
        })?;
        Self::from_urdf_str(&text, &path.display().to_string())
    }

    /// Parses and validates URDF XML text; `source` names it in error messages (e.g. the file path).
    pub fn from_urdf_str(text: &str, source: &str) -> Result<KinematicTree> {
        // urdf-rs recurses per nested element: a deep document would overflow the stack.
        let depth = xml_depth(text);
        if depth > MAX_URDF_DEPTH {
            return Err(Error::invalid_found(
                source,
                "robot",
                format!("XML nested at most {MAX_URDF_DEPTH} elements deep"),
                format!("{depth} levels"),
            ));
        }
        let robot = urdf_rs::read_from_string(text).map_err(|e| {
            Error::invalid_found(
                source,
                "robot",
                "well-formed URDF XML (<robot> with <link>s and <joint>s)",
                e,
            )
        })?;
        Self::from_robot(&robot, source)
    }

    /// Builds and validates the tree from a parsed urdf-rs robot.
    ///
    /// Checks: unique link and joint names, known parent and child links, one parent per link, exactly one
    /// root, no loops, supported joint types, finite numbers everywhere, non-zero axes, ordered limits,
    /// non-negative masses and inertia diagonals.
    pub fn from_robot(robot: &urdf_rs::Robot, source: &str) -> Result<KinematicTree> {
        let src = source;
        if robot.links.is_empty() {
            return Err(Error::invalid(src, "robot.link", "at least one <link>"));
        }
        let mut link_index = HashMap::new();
        let mut links = Vec::with_capacity(robot.links.len());
        for l in &robot.links {
            if l.name.is_empty() {
                return Err(Error::invalid(src, "link.name", "a non-empty link name"));
            }
            if link_index.insert(l.name.clone(), links.len()).is_some() {
                return Err(Error::invalid_found(
                    src,
                    "link.name",
                    "unique link names",
                    &l.name,
                ));
            }
            links.push(convert_link(src, l)?);
        }
        // Joints, in file order first.
        let mut raw: Vec<Joint> = Vec::with_capacity(robot.joints.len());
        let mut seen_joints: HashMap<&str, ()> = HashMap::new();
        for j in &robot.joints {
            if j.name.is_empty() {
                return Err(Error::invalid(src, "joint.name", "a non-empty joint name"));
            }
            if seen_joints.insert(j.name.as_str(), ()).is_some() {
                return Err(Error::invalid_found(
                    src,
                    "joint.name",
                    "unique joint names",
                    &j.name,
                ));
            }
            raw.push(convert_joint(src, j, &link_index)?);
        }
        let root = find_root(src, &links, &raw)?;

        // Topological order by depth-first traversal from the root (children in file order).
        let order = depth_first_order(src, &links, &raw, root)?;

        // Actuated numbering in file order.
        let mut actuated_file: Vec<usize> = Vec::new();
        let mut q_index = vec![None; raw.len()];
        for (k, j) in raw.iter().enumerate() {
            if j.kind.is_actuated() {
                q_index[k] = Some(actuated_file.len());
                actuated_file.push(k);
            }
        }
        let mut new_pos = vec![0usize; raw.len()];
        for (pos, &k) in order.iter().enumerate() {
            new_pos[k] = pos;
        }
        let mut joints: Vec<Joint> = order
            .iter()
            .map(|&k| {
                let mut j = raw[k].clone();
                j.actuated = q_index[k];
                j
            })
            .collect();
        let actuated: Vec<usize> = actuated_file.iter().map(|&k| new_pos[k]).collect();
        let mut joint_index = HashMap::new();
        for (pos, j) in joints.iter_mut().enumerate() {
            joint_index.insert(j.name.clone(), pos);
            links[j.child].parent_joint = Some(pos);
            links[j.parent].child_joints.push(pos);
        }
        // Chains: joints are in topological order, so a parent's chain is final before its children's.
        for j in &joints {
            let mut chain = links[j.parent].chain.clone();
            if let Some(a) = j.actuated {
                chain.push(a);
            }
            links[j.child].chain = chain;
        }
        Ok(KinematicTree {
            name: robot.name.clone(),
            source: source.to_string(),
            links,
            joints,
            root,
            actuated,
            link_index,
            joint_index,
        })
    }

    /// Number of actuated joints (length of `q`).
    pub fn dof(&self) -> usize {
        self.actuated.len()
    }

    /// Index of a link by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.link_index.get(name).copied()
    }

    /// Index (into [`KinematicTree::joints`]) of a joint by name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joint_index.get(name).copied()
    }

    /// Position in `q` of an actuated joint, by name.
    pub fn q_index(&self, name: &str) -> Option<usize> {
        self.joint_index(name).and_then(|k| self.joints[k].actuated)
    }

    /// The actuated joint `i` (position `i` in `q`).
    pub fn actuated_joint(&self, i: usize) -> &Joint {
        &self.joints[self.actuated[i]]
    }

    /// Actuated joint names, in `q` order.
    pub fn joint_names(&self) -> Vec<String> {
        self.actuated
            .iter()
            .map(|&k| self.joints[k].name.clone())
            .collect()
    }

    /// `(lower, upper)` limits of each actuated joint, in `q` order (infinite for continuous joints).
    pub fn joint_limits(&self) -> Vec<(f64, f64)> {
        self.actuated
            .iter()
            .map(|&k| (self.joints[k].lower, self.joints[k].upper))
            .collect()
    }

    /// Middle of each joint's range (0 for continuous joints).
    pub fn mid_range_q(&self) -> nalgebra::DVector<f64> {
        nalgebra::DVector::from_iterator(
            self.dof(),
            self.joint_limits().into_iter().map(|(lo, hi)| {
                if lo.is_finite() && hi.is_finite() {
                    0.5 * (lo + hi)
                } else {
                    0.0
                }
            }),
        )
    }

    /// Links that are no joint's parent (the default fingertips), in URDF order.
    pub fn leaf_links(&self) -> Vec<usize> {
        (0..self.links.len())
            .filter(|&l| l != self.root && self.links[l].child_joints.is_empty())
            .collect()
    }

    /// Whether any collision shape of any link is a mesh.
    pub fn has_mesh_collisions(&self) -> bool {
        self.links.iter().any(|l| {
            l.collisions
                .iter()
                .any(|g| matches!(g.shape, Shape::Mesh { .. }))
        })
    }
}

/// One `<link>` of the URDF, checked (finite, non-negative mass and inertia diagonal), in hx's types.
fn convert_link(src: &str, l: &urdf_rs::Link) -> Result<Link> {
    let field = format!("link[{}]", l.name);
    let inr = &l.inertial;
    check_pose(src, &format!("{field}.inertial"), &inr.origin)?;
    crate::error::check_finite(src, &format!("{field}.inertial.mass"), &[inr.mass.value])?;
    if inr.mass.value < 0.0 {
        return Err(Error::invalid_found(
            src,
            format!("{field}.inertial.mass"),
            "a non-negative mass (kg)",
            inr.mass.value,
        ));
    }
    let i = &inr.inertia;
    let vals = [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    crate::error::check_finite(src, &format!("{field}.inertial.inertia"), &vals)?;
    for (name, v) in [("ixx", i.ixx), ("iyy", i.iyy), ("izz", i.izz)] {
        if v < 0.0 {
            return Err(Error::invalid_found(
                src,
                format!("{field}.inertial.inertia.{name}"),
                "a non-negative moment of inertia (kg m^2)",
                v,
            ));
        }
    }
    let frame = iso_from_pose(&inr.origin);
    let ilocal = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let r = frame.rotation.to_rotation_matrix();
    let inertia = r.matrix() * ilocal * r.matrix().transpose();
    let mut collisions = Vec::with_capacity(l.collision.len());
    for (k, c) in l.collision.iter().enumerate() {
        collisions.push(convert_geometry(
            src,
            &format!("{field}.collision[{k}]"),
            &c.origin,
            &c.geometry,
        )?);
    }
    let mut visuals = Vec::with_capacity(l.visual.len());
    for (k, v) in l.visual.iter().enumerate() {
        visuals.push(convert_geometry(
            src,
            &format!("{field}.visual[{k}]"),
            &v.origin,
            &v.geometry,
        )?);
    }
    Ok(Link {
        name: l.name.clone(),
        parent_joint: None,
        child_joints: Vec::new(),
        inertial: Inertial {
            mass: inr.mass.value,
            com: Point3::from(frame.translation.vector),
            inertia,
        },
        collisions,
        visuals,
        chain: Vec::new(),
    })
}

/// One `<joint>` of the URDF, checked (known distinct links, supported type, finite numbers, non-zero axis,
/// limits), in hx's types; `actuated` is numbered later.
fn convert_joint(
    src: &str,
    j: &urdf_rs::Joint,
    link_index: &HashMap<String, usize>,
) -> Result<Joint> {
    let field = format!("joint[{}]", j.name);
    let kind = match j.joint_type {
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        ref other => {
            return Err(Error::invalid_found(
                src,
                format!("{field}.type"),
                "revolute, continuous, prismatic or fixed",
                format!("{other:?}").to_lowercase(),
            ))
        }
    };
    let parent = *link_index.get(&j.parent.link).ok_or_else(|| {
        Error::invalid_found(
            src,
            format!("{field}.parent"),
            "the name of a link defined in the file",
            &j.parent.link,
        )
    })?;
    let child = *link_index.get(&j.child.link).ok_or_else(|| {
        Error::invalid_found(
            src,
            format!("{field}.child"),
            "the name of a link defined in the file",
            &j.child.link,
        )
    })?;
    if parent == child {
        return Err(Error::invalid_found(
            src,
            format!("{field}.child"),
            "a child link different from the parent link (a joint onto itself is a loop)",
            &j.child.link,
        ));
    }
    check_pose(src, &field, &j.origin)?;
    let axis_v = Vector3::from(j.axis.xyz.0);
    let axis = if kind.is_actuated() {
        crate::error::check_finite(src, &format!("{field}.axis.xyz"), &j.axis.xyz.0)?;
        if axis_v.norm() < 1e-9 {
            return Err(Error::invalid_found(
                src,
                format!("{field}.axis.xyz"),
                "a non-zero axis",
                format!("{:?}", j.axis.xyz.0),
            ));
        }
        Unit::new_normalize(axis_v)
    } else {
        Vector3::x_axis()
    };
    let (lower, upper) = joint_range(src, &field, kind, &j.limit)?;
    let effort = if j.limit.effort.is_finite() {
        j.limit.effort
    } else {
        0.0
    };
    let velocity = if j.limit.velocity.is_finite() {
        j.limit.velocity
    } else {
        0.0
    };
    if kind.is_actuated() {
        for (name, v) in [("effort", j.limit.effort), ("velocity", j.limit.velocity)] {
            if !v.is_finite() || v < 0.0 {
                return Err(Error::invalid_found(
                    src,
                    format!("{field}.limit.{name}"),
                    "a finite non-negative number",
                    v,
                ));
            }
        }
    }
    let damping = j.dynamics.as_ref().map(|d| d.damping).unwrap_or(0.0);
    crate::error::check_finite(src, &format!("{field}.dynamics.damping"), &[damping])?;
    let friction = j.dynamics.as_ref().map(|d| d.friction).unwrap_or(0.0);
    crate::error::check_finite(src, &format!("{field}.dynamics.friction"), &[friction])?;
    Ok(Joint {
        name: j.name.clone(),
        kind,
        parent,
        child,
        origin: iso_from_pose(&j.origin),
        origin_rpy: j.origin.rpy.0,
        axis,
        lower,
        upper,
        effort,
        velocity,
        damping,
        actuated: None,
    })
}

/// The position range of a joint: required, finite and ordered for revolute and prismatic joints.
fn joint_range(
    src: &str,
    field: &str,
    kind: JointKind,
    limit: &urdf_rs::JointLimit,
) -> Result<(f64, f64)> {
    match kind {
        JointKind::Continuous => Ok((f64::NEG_INFINITY, f64::INFINITY)),
        JointKind::Fixed => Ok((0.0, 0.0)),
        _ => {
            let (lo, hi) = (limit.lower, limit.upper);
            // urdf-rs reads a missing <limit> as all zeros (a required `velocity` makes an all-zero
            // explicit limit the only other way to get it, and that one locks the joint too).
            if *limit == urdf_rs::JointLimit::default() {
                return Err(Error::invalid(
                    src,
                    format!("{field}.limit"),
                    "a <limit lower upper effort velocity> element (revolute and prismatic joints need one)",
                ));
            }
            crate::error::check_finite(src, &format!("{field}.limit.lower"), &[lo])?;
            crate::error::check_finite(src, &format!("{field}.limit.upper"), &[hi])?;
            if lo > hi {
                return Err(Error::invalid_found(
                    src,
                    format!("{field}.limit"),
                    "lower <= upper",
                    format!("lower {lo} > upper {hi}"),
                ));
            }
            Ok((lo, hi))
        }
    }
}

/// The one root link of the joints' tree: every link the child of one joint at most, exactly one link of none.
fn find_root(src: &str, links: &[Link], raw: &[Joint]) -> Result<usize> {
    let mut parent_of: Vec<Option<usize>> = vec![None; links.len()];
    for (k, j) in raw.iter().enumerate() {
        if let Some(prev) = parent_of[j.child] {
            return Err(Error::invalid_found(
                src,
                format!("joint[{}].child", j.name),
                format!(
                    "a link that is the child of one joint only (a tree without loops); `{}` is already the child of joint `{}`",
                    links[j.child].name, raw[prev].name
                ),
                &links[j.child].name,
            ));
        }
        parent_of[j.child] = Some(k);
    }
    let roots: Vec<usize> = (0..links.len())
        .filter(|&l| parent_of[l].is_none())
        .collect();
    if roots.is_empty() {
        return Err(Error::invalid(
            src,
            "joint",
            "a tree with one root link; every link is some joint's child, so the joints form a loop",
        ));
    }
    if roots.len() > 1 {
        let names: Vec<&str> = roots.iter().map(|&l| links[l].name.as_str()).collect();
        return Err(Error::invalid_found(
            src,
            "link",
            "exactly one root link (a link that is no joint's child); connect the others by joints",
            format!("{} roots: {}", names.len(), names.join(", ")),
        ));
    }
    Ok(roots[0])
}

/// The joints in topological order, by depth-first traversal from the root (children in file order); an error
/// names the joints not reached (a loop).
fn depth_first_order(src: &str, links: &[Link], raw: &[Joint], root: usize) -> Result<Vec<usize>> {
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    for (k, j) in raw.iter().enumerate() {
        children[j.parent].push(k);
    }
    let mut order: Vec<usize> = Vec::with_capacity(raw.len());
    let mut stack: Vec<usize> = children[root].iter().rev().copied().collect();
    while let Some(k) = stack.pop() {
        order.push(k);
        stack.extend(children[raw[k].child].iter().rev().copied());
    }
    if order.len() != raw.len() {
        let mut reached = vec![false; raw.len()];
        for &k in &order {
            reached[k] = true;
        }
        let in_loop: Vec<&str> = raw
            .iter()
            .enumerate()
            .filter(|(k, _)| !reached[*k])
            .map(|(_, j)| j.name.as_str())
            .collect();
        return Err(Error::invalid_found(
            src,
            "joint",
            "a tree without loops (every link reachable from the root)",
            format!("joints in a loop: {}", in_loop.join(", ")),
        ));
    }
    Ok(order)
}
