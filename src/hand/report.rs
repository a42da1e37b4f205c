//! What `hx hand info` and `hx hand fk` print: plain data built from a [`HandModel`], serialised as JSON (SI
//! units) or formatted for people (mm and degrees, labelled).

use super::hand_model::HandModel;
use super::tree::{JointKind, Shape};
use crate::error::{Error, Result};
use nalgebra::{DVector, Matrix6xX, Point3};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Version of the JSON written by `hx hand info --json` and `hx hand fk --json`.
pub const HAND_REPORT_VERSION: u32 = 1;

/// Picks the hand from the CLI sources: a config file (with its URDF, or with `urdf` overriding it), a URDF
/// with explicit fingertip links (`tips`) or its leaf links, or, with none of these, the embedded Allegro hand.
/// `tips` together with a config is an error (the config already names the tips).
pub fn load_hand(
    urdf: Option<&Path>,
    config: Option<&Path>,
    tips: Option<&[String]>,
) -> Result<HandModel> {
    match (urdf, config, tips) {
        (_, Some(_), Some(_)) => Err(Error::invalid(
            "command line",
            "--tips",
            "either --tips or --config (the config file names the fingertips), not both",
        )),
        (Some(u), Some(c), None) => HandModel::load(u, Some(c)),
        (None, Some(c), None) => HandModel::from_config_file(c),
        (Some(u), None, t) => {
            let tree = super::tree::KinematicTree::from_urdf_file(u)?;
            HandModel::with_tips(tree, t)
        }
        (None, None, Some(_)) => Err(Error::invalid(
            "command line",
            "--tips",
            "--urdf PATH as well (the fingertips of the embedded Allegro hand are fixed by its config)",
        )),
        (None, None, None) => HandModel::allegro(),
    }
}

/// One joint in the info report.
#[derive(Debug, Clone, Serialize)]
pub struct JointInfo {
    /// Joint name.
    pub name: String,
    /// URDF type.
    #[serde(rename = "type")]
    pub kind: String,
    /// Position in `q` (actuated joints only).
    pub q_index: Option<usize>,
    /// Parent link.
    pub parent: String,
    /// Child link.
    pub child: String,
    /// Unit axis in the joint frame.
    pub axis: [f64; 3],
    /// Origin translation in the parent frame (m).
    pub origin_xyz: [f64; 3],
    /// Origin rotation in the parent frame, roll-pitch-yaw (rad).
    pub origin_rpy: [f64; 3],
    /// Lower limit (rad or m), `null` when unlimited.
    pub lower: Option<f64>,
    /// Upper limit (rad or m), `null` when unlimited.
    pub upper: Option<f64>,
    /// Effort limit (N m or N).
    pub effort: f64,
    /// Velocity limit (rad/s or m/s).
    pub velocity: f64,
}

/// One finger in the reports.
#[derive(Debug, Clone, Serialize)]
pub struct FingerInfo {
    /// Finger name.
    pub name: String,
    /// Tip link.
    pub tip_link: String,
    /// Its actuated joints, root to tip.
    pub joints: Vec<String>,
}

/// `hx hand info`.
#[derive(Debug, Clone, Serialize)]
pub struct InfoReport {
    /// Format version.
    pub version: u32,
    /// Robot name.
    pub robot: String,
    /// Where the URDF came from.
    pub source: String,
    /// Root (palm) link.
    pub root_link: String,
    /// Number of links.
    pub links: usize,
    /// Actuated joint names, `q` order.
    pub actuated: Vec<String>,
    /// Every joint.
    pub joints: Vec<JointInfo>,
    /// Fingers.
    pub fingers: Vec<FingerInfo>,
    /// Thumb finger name.
    pub thumb: String,
    /// Fingertip radius (m).
    pub tip_radius: f64,
    /// Total mass (kg).
    pub total_mass: f64,
    /// Links with mesh collision shapes (not simulated as such).
    pub mesh_collision_links: Vec<String>,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn finger_infos(h: &HandModel) -> Vec<FingerInfo> {
    let names = h.joint_names();
    h.fingers
        .iter()
        .map(|f| FingerInfo {
            name: f.name.clone(),
            tip_link: h.tree.links[f.tip_link].name.clone(),
            joints: f.joints.iter().map(|&a| names[a].clone()).collect(),
        })
        .collect()
}

/// Builds the info report.
pub fn info_report(h: &HandModel) -> InfoReport {
    let t = &h.tree;
    let joints = t
        .joints
        .iter()
        .map(|j| JointInfo {
            name: j.name.clone(),
            kind: j.kind.as_str().to_string(),
            q_index: j.actuated,
            parent: t.links[j.parent].name.clone(),
            child: t.links[j.child].name.clone(),
            axis: [j.axis.x, j.axis.y, j.axis.z],
            origin_xyz: j.origin.translation.vector.into(),
            origin_rpy: j.origin_rpy,
            lower: if j.kind == JointKind::Fixed {
                None
            } else {
                finite(j.lower)
            },
            upper: if j.kind == JointKind::Fixed {
                None
            } else {
                finite(j.upper)
            },
            effort: j.effort,
            velocity: j.velocity,
        })
        .collect();
    InfoReport {
        version: HAND_REPORT_VERSION,
        robot: t.name.clone(),
        source: t.source.clone(),
        root_link: t.links[t.root].name.clone(),
        links: t.links.len(),
        actuated: h.joint_names(),
        joints,
        fingers: finger_infos(h),
        thumb: h.fingers[h.thumb].name.clone(),
        tip_radius: h.tip_radius,
        total_mass: t.links.iter().map(|l| l.inertial.mass).sum(),
        mesh_collision_links: t
            .links
            .iter()
            .filter(|l| {
                l.collisions
                    .iter()
                    .any(|g| matches!(g.shape, Shape::Mesh { .. }))
            })
            .map(|l| l.name.clone())
            .collect(),
    }
}

/// Formats the info report for people (lengths in mm, angles in degrees, labelled).
pub fn info_text(r: &InfoReport) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "robot {} ({})", r.robot, r.source);
    let _ = writeln!(
        s,
        "root link {}; {} links; {} actuated joints; total mass {:.4} kg",
        r.root_link,
        r.links,
        r.actuated.len(),
        r.total_mass
    );
    let _ = writeln!(
        s,
        "\njoints (limits in deg for revolute, mm for prismatic; origin in mm / deg):"
    );
    for j in &r.joints {
        let (scale, unit) = if j.kind == "prismatic" {
            (1e3, "mm")
        } else {
            (1f64.to_degrees(), "deg")
        };
        let lim = match (j.lower, j.upper) {
            _ if j.kind == "fixed" => "fixed".to_string(),
            (Some(lo), Some(hi)) => format!("[{:8.2}, {:8.2}] {unit}", lo * scale, hi * scale),
            _ => "unlimited".to_string(),
        };
        let _ = writeln!(
            s,
            "  {:<3} {:<16} {:<10} {:<14} -> {:<16} axis ({:+.3} {:+.3} {:+.3})  {}  origin ({:.2} {:.2} {:.2}) mm rpy ({:.2} {:.2} {:.2}) deg",
            j.q_index.map(|i| i.to_string()).unwrap_or_else(|| "-".into()),
            j.name,
            j.kind,
            j.parent,
            j.child,
            j.axis[0],
            j.axis[1],
            j.axis[2],
            lim,
            j.origin_xyz[0] * 1e3,
            j.origin_xyz[1] * 1e3,
            j.origin_xyz[2] * 1e3,
            j.origin_rpy[0].to_degrees(),
            j.origin_rpy[1].to_degrees(),
            j.origin_rpy[2].to_degrees(),
        );
    }
    let _ = writeln!(s, "\nfingertips (tip radius {:.1} mm):", r.tip_radius * 1e3);
    for f in &r.fingers {
        let thumb = if f.name == r.thumb { " (thumb)" } else { "" };
        let _ = writeln!(
            s,
            "  {:<10} {:<16} joints {}{thumb}",
            f.name,
            f.tip_link,
            f.joints.join(", ")
        );
    }
    if !r.mesh_collision_links.is_empty() {
        let _ = writeln!(
            s,
            "\nmesh collision shapes (kinematics only; not simulated as meshes): {}",
            r.mesh_collision_links.join(", ")
        );
    }
    s
}

/// Pose and Jacobian of one fingertip.
#[derive(Debug, Clone, Serialize)]
pub struct TipFk {
    /// Finger name.
    pub finger: String,
    /// Tip link.
    pub link: String,
    /// Tip centre, palm frame (m).
    pub position: [f64; 3],
    /// Tip link orientation, roll-pitch-yaw (rad), palm frame.
    pub rpy: [f64; 3],
    /// Tip link orientation, quaternion `[x, y, z, w]`, palm frame.
    pub quaternion_xyzw: [f64; 4],
    /// Linear rows of the tip Jacobian (3 x N, m/rad or m/m), columns named by `FkReport::joints`.
    pub jacobian_linear: Vec<Vec<f64>>,
    /// Angular rows of the tip Jacobian (3 x N, rad/rad).
    pub jacobian_angular: Vec<Vec<f64>>,
}

/// `hx hand fk`.
#[derive(Debug, Clone, Serialize)]
pub struct FkReport {
    /// Format version.
    pub version: u32,
    /// Actuated joint names: the order of `q` and of the Jacobian columns.
    pub joints: Vec<String>,
    /// Joint configuration used (rad or m).
    pub q: Vec<f64>,
    /// Joints outside their limits (only with `--allow-out-of-range`).
    pub out_of_range: Vec<String>,
    /// Fingertips in finger order.
    pub tips: Vec<TipFk>,
}

/// Reads a joint configuration file (JSON object joint name -> value) for `h`, see
/// [`HandModel::q_from_map`]; `None` gives the middle of every range.
pub fn read_q(
    h: &HandModel,
    path: Option<&Path>,
    allow_out_of_range: bool,
) -> Result<DVector<f64>> {
    match path {
        None => Ok(h.mid_range_q()),
        Some(p) => {
            let map: BTreeMap<String, f64> = crate::output::read_json(p)?;
            h.q_from_map(&map, allow_out_of_range, &p.display().to_string())
        }
    }
}

/// Builds the FK report at `q`.
pub fn fk_report(h: &HandModel, q: &DVector<f64>) -> FkReport {
    let poses = h.fk(q);
    let names = h.joint_names();
    let limits = h.joint_limits();
    let mut jac = Matrix6xX::zeros(h.dof());
    let tips = h
        .fingers
        .iter()
        .map(|f| {
            let pose = poses[f.tip_link];
            let p = Point3::from(pose.translation.vector);
            h.jacobian_at_palm_point_into(&poses, f.tip_link, &p, &mut jac);
            let (r, pi, y) = pose.rotation.euler_angles();
            let qv = pose.rotation.coords;
            let row = |i: usize| jac.row(i).iter().copied().collect::<Vec<f64>>();
            TipFk {
                finger: f.name.clone(),
                link: h.tree.links[f.tip_link].name.clone(),
                position: p.coords.into(),
                rpy: [r, pi, y],
                quaternion_xyzw: [qv.x, qv.y, qv.z, qv.w],
                jacobian_linear: (0..3).map(row).collect(),
                jacobian_angular: (3..6).map(row).collect(),
            }
        })
        .collect();
    FkReport {
        version: HAND_REPORT_VERSION,
        joints: names.clone(),
        q: q.iter().copied().collect(),
        out_of_range: (0..h.dof())
            .filter(|&i| q[i] < limits[i].0 || q[i] > limits[i].1)
            .map(|i| names[i].clone())
            .collect(),
        tips,
    }
}

/// Formats the FK report for people: positions in mm, angles in degrees, Jacobian columns of each finger's
/// joints in mm/rad (linear) and rad/rad (angular); the other columns are zero.
pub fn fk_text(h: &HandModel, r: &FkReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "joint configuration (deg for revolute, mm for prismatic):"
    );
    for (i, name) in r.joints.iter().enumerate() {
        let j = h.tree.actuated_joint(i);
        let (v, unit) = if j.kind == JointKind::Prismatic {
            (r.q[i] * 1e3, "mm")
        } else {
            (r.q[i].to_degrees(), "deg")
        };
        let flag = if r.out_of_range.contains(name) {
            "  OUT OF RANGE"
        } else {
            ""
        };
        let _ = writeln!(s, "  {name:<16} {v:9.3} {unit}{flag}");
    }
    for (t, f) in r.tips.iter().zip(&h.fingers) {
        let _ = writeln!(s, "\n{} ({}):", t.finger, t.link);
        let _ = writeln!(
            s,
            "  position  ({:9.3} {:9.3} {:9.3}) mm, palm frame",
            t.position[0] * 1e3,
            t.position[1] * 1e3,
            t.position[2] * 1e3
        );
        let _ = writeln!(
            s,
            "  rpy       ({:9.3} {:9.3} {:9.3}) deg",
            t.rpy[0].to_degrees(),
            t.rpy[1].to_degrees(),
            t.rpy[2].to_degrees()
        );
        let _ = writeln!(
            s,
            "  quaternion (x y z w) ({:.6} {:.6} {:.6} {:.6})",
            t.quaternion_xyzw[0], t.quaternion_xyzw[1], t.quaternion_xyzw[2], t.quaternion_xyzw[3]
        );
        let _ = writeln!(
            s,
            "  Jacobian at the tip, palm frame (linear mm/rad, angular rad/rad; other joints' columns are 0):"
        );
        let _ = write!(s, "    {:<4}", "");
        for &a in &f.joints {
            let _ = write!(s, " {:>11}", r.joints[a]);
        }
        let _ = writeln!(s);
        for (row, label) in ["vx", "vy", "vz"].iter().enumerate() {
            let _ = write!(s, "    {label:<4}");
            for &a in &f.joints {
                let _ = write!(s, " {:11.3}", t.jacobian_linear[row][a] * 1e3);
            }
            let _ = writeln!(s);
        }
        for (row, label) in ["wx", "wy", "wz"].iter().enumerate() {
            let _ = write!(s, "    {label:<4}");
            for &a in &f.joints {
                let _ = write!(s, " {:11.4}", t.jacobian_angular[row][a]);
            }
            let _ = writeln!(s);
        }
    }
    s
}
