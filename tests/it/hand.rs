//! Hand description and kinematics: FK against hand computations, Jacobians and gravity torques against
//! finite differences, IK round trips, URDF/config validation, and the `hx hand` CLI.

// The published Allegro origin uses the literal 1.5708, not pi/2.
#![allow(clippy::approx_constant)]

use assert_cmd::Command;
use hx::hand::{HandModel, KinematicTree, Shape};
use nalgebra::{DVector, Matrix3, Point3, UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};

/// SplitMix64: deterministic test randomness.
struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn random_q(h: &HandModel, rng: &mut Rng, margin: f64) -> DVector<f64> {
    DVector::from_iterator(
        h.dof(),
        h.joint_limits().into_iter().map(|(lo, hi)| {
            let (lo, hi) = if lo.is_finite() {
                (lo, hi)
            } else {
                (-3.0, 3.0)
            };
            let m = margin * (hi - lo);
            rng.uniform(lo + m, hi - m)
        }),
    )
}

fn allegro() -> HandModel {
    HandModel::allegro().expect("embedded Allegro loads")
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/hands")
        .join(name)
}

fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

// ---------------------------------------------------------------- forward kinematics

#[test]
fn fk_fingers_at_zero_match_the_table_of_origins() {
    let h = allegro();
    let tips = h.tip_positions(&DVector::zeros(16));
    let len = 0.0164 + 0.054 + 0.0384 + 0.0267;
    let a = 5f64.to_radians();
    let index = Point3::new(0.0, 0.0435 + len * a.sin(), -0.001542 + len * a.cos());
    let middle = Point3::new(0.0, 0.0, 0.0007 + len);
    let ring = Point3::new(0.0, -0.0435 - len * a.sin(), -0.001542 + len * a.cos());
    for (got, want) in tips.iter().zip([index, middle, ring]) {
        assert!((got - want).norm() < 1e-9, "{got} vs {want}");
    }
}

#[test]
fn fk_bent_index_matches_hand_computation() {
    let h = allegro();
    let (q0, q1, q2, q3) = (0.3, 0.5, 0.7, 0.4);
    let mut q = h.mid_range_q();
    q[0] = q0;
    q[1] = q1;
    q[2] = q2;
    q[3] = q3;
    // In the frame of link_0.0, joints 1-3 bend about y: u(a) = (sin a, 0, cos a).
    let u = |a: f64| Vector3::new(a.sin(), 0.0, a.cos());
    let in_base = Vector3::new(0.0, 0.0, 0.0164)
        + 0.054 * u(q1)
        + 0.0384 * u(q1 + q2)
        + 0.0267 * u(q1 + q2 + q3);
    let r = rot_x(-5f64.to_radians()) * rot_z(q0);
    let want = Vector3::new(0.0, 0.0435, -0.001542) + r * in_base;
    let poses = h.fk(&q);
    let tip = poses[h.fingers[0].tip_link];
    assert!(
        (tip.translation.vector - want).norm() < 1e-9,
        "{} vs {want}",
        tip.translation.vector
    );
    // Tip orientation: R_x(-5 deg) R_z(q0) R_y(q1 + q2 + q3).
    let want_r = r * rot_y(q1 + q2 + q3);
    let got_r = tip.rotation.to_rotation_matrix().into_inner();
    assert!((got_r - want_r).norm() < 1e-9);
}

#[test]
fn fk_thumb_matches_hand_computation() {
    let h = allegro();
    let mut q = DVector::zeros(16);
    let (t12, t13, t14, t15) = (0.9, 0.4, 0.6, 0.5);
    q[12] = t12;
    q[13] = t13;
    q[14] = t14;
    q[15] = t15;
    // joint_12.0: origin rpy (0, -1.658, -1.5708) = R_z(yaw) R_y(pitch) R_x(roll), axis -x.
    let r12 = rot_z(-1.5708) * rot_y(-1.658) * rot_x(-t12);
    let r13 = r12 * rot_z(t13);
    let r14 = r13 * rot_y(t14);
    let r15 = r14 * rot_y(t15);
    let want = Vector3::new(-0.0182, 0.019333, -0.045987)
        + r12 * Vector3::new(-0.027, 0.005, 0.0399)
        + r13 * Vector3::new(0.0, 0.0, 0.0177)
        + r14 * Vector3::new(0.0, 0.0, 0.0514)
        + r15 * Vector3::new(0.0, 0.0, 0.0423);
    let tips = h.tip_positions(&q);
    assert!(
        (tips[3].coords - want).norm() < 1e-9,
        "{} vs {want}",
        tips[3]
    );
}

// ---------------------------------------------------------------- Jacobians

/// Rotation vector of a small rotation, from its skew part (accurate to O(angle^3); `acos`-based logs lose
/// half the digits near the identity).
fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let s = (r - r.transpose()) * 0.5;
    Vector3::new(s[(2, 1)], s[(0, 2)], s[(1, 0)])
}

#[test]
fn tip_jacobians_match_finite_differences_at_random_configurations() {
    let h = allegro();
    let mut rng = Rng(7);
    let eps = 1e-6;
    for _ in 0..20 {
        let q = random_q(&h, &mut rng, 0.0);
        for f in 0..h.fingers.len() {
            let j = h.tip_jacobian(&q, f);
            for c in 0..h.dof() {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[c] += eps;
                qm[c] -= eps;
                let d = (h.tip_positions(&qp)[f] - h.tip_positions(&qm)[f]) / (2.0 * eps);
                let err = (d - j.column(c)).norm();
                assert!(err <= 1e-6, "finger {f} joint {c}: |dJ| = {err}");
                if !h.fingers[f].joints.contains(&c) {
                    assert_eq!(j.column(c).norm(), 0.0);
                }
            }
        }
    }
}

#[test]
fn full_jacobian_at_interior_link_points_matches_finite_differences() {
    let h = allegro();
    let mut rng = Rng(11);
    let eps = 1e-6;
    let links = [
        "link_1.0",
        "link_6.0",
        "link_10.0",
        "link_12.0",
        "link_14.0",
        "link_15.0_tip",
    ];
    for _ in 0..10 {
        let q = random_q(&h, &mut rng, 0.0);
        for name in links {
            let l = h.tree.link_index(name).unwrap();
            let p = Point3::new(
                rng.uniform(-0.01, 0.01),
                rng.uniform(-0.01, 0.01),
                rng.uniform(0.0, 0.04),
            );
            let j = h.jacobian(&q, l, &p);
            for c in 0..h.dof() {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[c] += eps;
                qm[c] -= eps;
                let (pp, pm) = (h.fk(&qp)[l], h.fk(&qm)[l]);
                let dv = ((pp * p) - (pm * p)) / (2.0 * eps);
                let rp = pp.rotation.to_rotation_matrix().into_inner();
                let rm = pm.rotation.to_rotation_matrix().into_inner();
                let dw = rotation_log(&(rp * rm.transpose())) / (2.0 * eps);
                let lin = j.fixed_view::<3, 1>(0, c).into_owned();
                let ang = j.fixed_view::<3, 1>(3, c).into_owned();
                assert!(
                    (dv - lin).norm() <= 1e-6,
                    "{name} joint {c} linear {}",
                    (dv - lin).norm()
                );
                assert!(
                    (dw - ang).norm() <= 1e-6,
                    "{name} joint {c} angular {}",
                    (dw - ang).norm()
                );
            }
        }
    }
}

const MIXED_URDF: &str = r#"<?xml version="1.0"?>
<robot name="mixed">
  <link name="base"/>
  <link name="slider"><inertial><origin xyz="0.01 0 0.02" rpy="0.1 0.2 0.3"/><mass value="0.2"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="2e-4" iyz="0" izz="3e-4"/></inertial></link>
  <link name="spinner"><inertial><origin xyz="0 0.03 0.01"/><mass value="0.1"/>
    <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <link name="arm"><inertial><origin xyz="0.02 0 0.05"/><mass value="0.05"/>
    <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <link name="tip"><inertial><mass value="0.01"/>
    <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="slider"/>
    <origin xyz="0.1 0 0" rpy="0.3 -0.2 0.5"/><axis xyz="1 2 -1"/>
    <limit lower="-0.05" upper="0.05" effort="10" velocity="1"/></joint>
  <joint name="spin" type="continuous"><parent link="slider"/><child link="spinner"/>
    <origin xyz="0 0.02 0.03" rpy="0 0.4 0"/><axis xyz="0.3 -0.5 0.8"/></joint>
  <joint name="hinge" type="revolute"><parent link="spinner"/><child link="arm"/>
    <origin xyz="0.01 0.04 0" rpy="-0.7 0 1.1"/><axis xyz="0 1 1"/>
    <limit lower="-1" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="tipj" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0 0 0.07"/></joint>
</robot>"#;

#[test]
fn prismatic_continuous_and_oblique_axes_jacobian_and_gravity_match_finite_differences() {
    let tree = KinematicTree::from_urdf_str(MIXED_URDF, "mixed.urdf").unwrap();
    let h = HandModel::with_tips(tree, None).unwrap();
    assert_eq!(h.joint_names(), vec!["slide", "spin", "hinge"]);
    assert_eq!(h.fingers.len(), 1);
    assert_eq!(h.fingers[0].name, "tip");
    assert_eq!(h.fingers[0].joints, vec![0, 1, 2]);
    let lim = h.joint_limits();
    assert!(lim[1].0.is_infinite() && lim[1].1.is_infinite());
    let mut rng = Rng(3);
    let g = Vector3::new(0.5, -2.0, -9.81);
    let eps = 1e-6;
    for _ in 0..20 {
        let q = random_q(&h, &mut rng, 0.0);
        let j = h.tip_jacobian(&q, 0);
        let ug = h.gravity_torques(&q, &g);
        for c in 0..3 {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[c] += eps;
            qm[c] -= eps;
            let d = (h.tip_positions(&qp)[0] - h.tip_positions(&qm)[0]) / (2.0 * eps);
            assert!((d - j.column(c)).norm() <= 1e-6);
            let dv = (h.tree.potential_energy(qp.as_slice(), &g)
                - h.tree.potential_energy(qm.as_slice(), &g))
                / (2.0 * eps);
            assert!(
                (dv - ug[c]).abs() <= 1e-6,
                "joint {c}: dV/dq {dv} vs u_g {}",
                ug[c]
            );
        }
    }
}

// ---------------------------------------------------------------- gravity

#[test]
fn gravity_torques_are_the_gradient_of_the_potential_energy() {
    let h = allegro();
    let mut rng = Rng(5);
    let eps = 1e-6;
    for k in 0..10 {
        let q = random_q(&h, &mut rng, 0.0);
        let g = if k % 2 == 0 {
            Vector3::new(0.0, 0.0, -9.81)
        } else {
            Vector3::new(-6.0, 3.0, -7.0)
        };
        let ug = h.gravity_torques(&q, &g);
        let mut largest: f64 = 0.0;
        for c in 0..16 {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[c] += eps;
            qm[c] -= eps;
            let dv = (h.tree.potential_energy(qp.as_slice(), &g)
                - h.tree.potential_energy(qm.as_slice(), &g))
                / (2.0 * eps);
            assert!((dv - ug[c]).abs() <= 1e-7, "joint {c}: {dv} vs {}", ug[c]);
            largest = largest.max(ug[c].abs());
        }
        // Not trivially zero: a bent Allegro finger in gravity needs millinewton-metres.
        assert!(largest > 1e-3, "largest u_g {largest}");
    }
}

#[test]
fn gravity_torque_of_a_horizontal_finger_is_the_weight_times_the_lever() {
    // Palm pointing sideways (gravity along -x of the palm), middle finger straight along +z: joint_5.0
    // (axis y) carries the weight of links 5, 6, 7 and the tip at their centres of mass.
    let h = allegro();
    let mut q = h.mid_range_q();
    for i in 4..8 {
        q[i] = 0.0;
    }
    let g = Vector3::new(-9.81, 0.0, 0.0);
    let ug = h.gravity_torques(&q, &g);
    // Levers from joint_5.0 (z = 0.0007 + 0.0164) along z: link_5 com 0.027, link_6 0.054 + 0.0192,
    // link_7 0.054 + 0.0384 + 0.01335, tip 0.054 + 0.0384 + 0.0267.
    let moment = 0.065 * 0.027
        + 0.0355 * (0.054 + 0.0192)
        + 0.0096 * (0.054 + 0.0384 + 0.01335)
        + 0.0168 * (0.054 + 0.0384 + 0.0267);
    // Gravity -x at lever +z about +y gives a torque of -m g l (r x F = z x -x = -y); u_g cancels it.
    let want = 9.81 * moment;
    assert!((ug[5] - want).abs() < 1e-9, "{} vs {want}", ug[5]);
}

// ---------------------------------------------------------------- IK

#[test]
fn ik_round_trips_within_a_tenth_of_a_millimetre() {
    let h = allegro();
    let mut rng = Rng(42);
    let q_start = h.mid_range_q();
    let mut worst: f64 = 0.0;
    let mut iterations = 0;
    for f in 0..4 {
        for _ in 0..30 {
            let q_true = random_q(&h, &mut rng, 0.02);
            let target = h.tip_positions(&q_true)[f];
            let r = h.ik_finger(f, &target, &q_start).unwrap();
            let reached = h.tip_positions(&r.q)[f];
            let e = (reached - target).norm();
            assert!(
                e < 1e-4,
                "finger {f}: error {e} m after {} iterations",
                r.iterations
            );
            assert!((e - r.error).abs() < 1e-12);
            for (i, (lo, hi)) in h.joint_limits().into_iter().enumerate() {
                assert!(r.q[i] >= lo && r.q[i] <= hi, "joint {i} out of limits");
                if !h.fingers[f].joints.contains(&i) {
                    assert_eq!(r.q[i], q_start[i], "other fingers' joints must not move");
                }
            }
            worst = worst.max(e);
            iterations += r.iterations;
        }
    }
    assert!(worst < 1e-4);
    eprintln!(
        "IK: worst error {worst:.3e} m, mean iterations {:.1}",
        iterations as f64 / 120.0
    );
    assert!(
        iterations < 30 * 120,
        "IK needs too many iterations: {iterations} for 120 solves"
    );
}

#[test]
fn ik_of_an_unreachable_target_reports_no_convergence_and_stays_in_limits() {
    let h = allegro();
    let q0 = h.mid_range_q();
    let r = h.ik_finger(0, &Point3::new(0.5, 0.0, 0.0), &q0).unwrap();
    assert!(!r.converged);
    assert!(r.error > 0.3);
    for (i, (lo, hi)) in h.joint_limits().into_iter().enumerate() {
        assert!(r.q[i] >= lo && r.q[i] <= hi);
    }
    assert!(h.ik_finger(9, &Point3::origin(), &q0).is_err());
    assert!(h
        .ik_finger(0, &Point3::new(f64::NAN, 0.0, 0.0), &q0)
        .is_err());
}

// ---------------------------------------------------------------- loading and validation

fn load_err(text: &str) -> String {
    let e = KinematicTree::from_urdf_str(text, "bad.urdf").unwrap_err();
    assert_eq!(e.exit_code(), 2);
    e.to_string()
}

const TWO_LINKS: &str = r#"<robot name="r"><link name="a"/><link name="b"/>
<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;

#[test]
fn malformed_urdfs_give_errors_naming_file_joint_and_link() {
    assert!(KinematicTree::from_urdf_str(TWO_LINKS, "ok.urdf").is_ok());
    let m = load_err("<robot name='r'><link name='a'></robot>");
    assert!(m.contains("bad.urdf") && m.contains("URDF"), "{m}");
    let m = load_err(&TWO_LINKS.replace(r#"<child link="b"/>"#, r#"<child link="nope"/>"#));
    assert!(m.contains("joint[j].child") && m.contains("nope"), "{m}");
    let m = load_err(&TWO_LINKS.replace(r#"<parent link="a"/>"#, r#"<parent link="ghost"/>"#));
    assert!(m.contains("joint[j].parent") && m.contains("ghost"), "{m}");
    let m = load_err(&TWO_LINKS.replace(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="NaN 0 1"/>"#));
    assert!(
        m.contains("joint[j].axis.xyz") && m.contains("finite"),
        "{m}"
    );
    let m = load_err(&TWO_LINKS.replace(
        r#"<axis xyz="0 0 1"/>"#,
        r#"<axis xyz="0 0 1"/><origin xyz="0 nan 0"/>"#,
    ));
    assert!(m.contains("joint[j].origin.xyz[1]"), "{m}");
    let m = load_err(&TWO_LINKS.replace(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 0"/>"#));
    assert!(m.contains("non-zero axis"), "{m}");
    let m = load_err(&TWO_LINKS.replace(r#"lower="-1" upper="1""#, r#"lower="1" upper="-1""#));
    assert!(m.contains("joint[j].limit"), "{m}");
    let m = load_err(&TWO_LINKS.replace(r#"type="revolute""#, r#"type="floating""#));
    assert!(m.contains("joint[j].type") && m.contains("floating"), "{m}");
    let m = load_err(&TWO_LINKS.replace(
        r#"<link name="b"/>"#,
        r#"<link name="b"><inertial><mass value="-0.1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>"#,
    ));
    assert!(
        m.contains("link[b].inertial.mass") && m.contains("non-negative"),
        "{m}"
    );
    let m =
        load_err(&TWO_LINKS.replace(r#"<link name="b"/>"#, r#"<link name="b"/><link name="b"/>"#));
    assert!(m.contains("unique link names"), "{m}");
}

#[test]
fn loops_and_multiple_roots_are_rejected() {
    // a -> b, and c <-> d form a loop disconnected from the root a.
    let looped = r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
      <joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
      <joint name="j2" type="fixed"><parent link="c"/><child link="d"/></joint>
      <joint name="j3" type="fixed"><parent link="d"/><child link="c"/></joint></robot>"#;
    let m = load_err(looped);
    assert!(
        m.contains("loop") && m.contains("j2") && m.contains("j3"),
        "{m}"
    );
    // A link with two parents closes a loop through the root.
    let two_parents = r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
      <joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
      <joint name="j2" type="fixed"><parent link="b"/><child link="c"/></joint>
      <joint name="j3" type="fixed"><parent link="a"/><child link="c"/></joint></robot>"#;
    let m = load_err(two_parents);
    assert!(m.contains("joint[j3].child") && m.contains("j2"), "{m}");
    let all_loop = r#"<robot name="r"><link name="a"/><link name="b"/>
      <joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
      <joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#;
    assert!(load_err(all_loop).contains("loop"));
    let roots = r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
      <joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#;
    let m = load_err(roots);
    assert!(
        m.contains("root") && m.contains("a") && m.contains("c"),
        "{m}"
    );
}

const MESH_URDF: &str = r#"<robot name="meshy">
  <link name="palm"><visual><geometry><mesh filename="package://hand/meshes/palm.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://hand/meshes/palm.stl" scale="0.001 0.001 0.001"/></geometry></collision></link>
  <link name="f1"><collision><origin xyz="0 0 0.02"/><geometry><mesh filename="package://hand/meshes/f.dae"/></geometry></collision></link>
  <link name="f1_tip"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <link name="f2"/>
  <joint name="a" type="revolute"><parent link="palm"/><child link="f1"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/></joint>
  <joint name="a_tip" type="fixed"><parent link="f1"/><child link="f1_tip"/><origin xyz="0 0 0.05"/></joint>
  <joint name="b" type="revolute"><parent link="palm"/><child link="f2"/><origin xyz="0 0.03 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/></joint>
</robot>"#;

#[test]
fn a_mesh_urdf_loads_for_kinematics_with_leaf_links_as_fingertips() {
    let tree = KinematicTree::from_urdf_str(MESH_URDF, "meshy.urdf").unwrap();
    assert!(tree.has_mesh_collisions());
    let palm = &tree.links[tree.root];
    assert_eq!(palm.name, "palm");
    match &palm.collisions[0].shape {
        Shape::Mesh { filename, scale } => {
            assert_eq!(filename, "package://hand/meshes/palm.stl");
            assert!((scale - Vector3::repeat(0.001)).norm() < 1e-15);
        }
        other => panic!("expected a mesh, got {other:?}"),
    }
    let h = HandModel::with_tips(tree, None).unwrap();
    let tips: Vec<String> = h.tip_link_names();
    assert_eq!(tips, vec!["f1_tip", "f2"]);
    assert_eq!(h.tip_radius, 0.01, "tip radius from the tip's sphere");
    let mut q = DVector::zeros(2);
    q[0] = std::f64::consts::FRAC_PI_2;
    let p = h.tip_positions(&q);
    assert!(
        (p[0] - Point3::new(0.05, 0.0, 0.0)).norm() < 1e-12,
        "{}",
        p[0]
    );
    assert!((p[1] - Point3::new(0.0, 0.03, 0.0)).norm() < 1e-12);
}

#[test]
fn config_errors_name_the_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("x.hand.json");
    let urdf = data("allegro_right.urdf");
    let write = |text: &str| std::fs::write(&cfg, text).unwrap();
    write(
        r#"{"version":1,"fingers":[{"name":"a","tip_link":"link_99_tip"}],"thumb":"a","tip_radius":0.01}"#,
    );
    let e = HandModel::load(&urdf, Some(&cfg)).unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("x.hand.json") && m.contains("fingers[0].tip_link") && m.contains("link_99_tip"),
        "{m}"
    );
    assert_eq!(e.exit_code(), 2);
    write(
        r#"{"version":2,"fingers":[{"name":"a","tip_link":"link_3.0_tip"}],"thumb":"a","tip_radius":0.01}"#,
    );
    assert!(HandModel::load(&urdf, Some(&cfg))
        .unwrap_err()
        .to_string()
        .contains("version"));
    write(
        r#"{"version":1,"fingers":[{"name":"a","tip_link":"link_3.0_tip"}],"thumb":"b","tip_radius":0.01}"#,
    );
    assert!(HandModel::load(&urdf, Some(&cfg))
        .unwrap_err()
        .to_string()
        .contains("thumb"));
    write(
        r#"{"version":1,"fingers":[{"name":"a","tip_link":"palm_link"}],"thumb":"a","tip_radius":0.01}"#,
    );
    assert!(HandModel::load(&urdf, Some(&cfg))
        .unwrap_err()
        .to_string()
        .contains("actuated joint"));
    write(r#"{"version":1,"fingers":[],"thumb":"a","tip_radius":0.01,"extra":1}"#);
    assert!(HandModel::load(&urdf, Some(&cfg)).is_err());
    // The shipped config loads from disk and equals the embedded hand.
    let from_disk = HandModel::from_config_file(&data("allegro_right.hand.json")).unwrap();
    let embedded = allegro();
    assert_eq!(from_disk.fingers, embedded.fingers);
    assert_eq!(from_disk.tree.joints, embedded.tree.joints);
}

#[test]
fn allegro_description_has_the_published_masses_limits_and_shapes() {
    let h = allegro();
    let t = &h.tree;
    assert_eq!(t.links[t.root].name, "palm_link");
    let mass = |n: &str| t.links[t.link_index(n).unwrap()].inertial.mass;
    assert_eq!(mass("palm_link"), 0.4154);
    assert_eq!(mass("link_1.0"), 0.065);
    assert_eq!(mass("link_14.0"), 0.038);
    assert_eq!(mass("link_15.0_tip"), 0.0168);
    let (lo, hi) = h.joint_limits()[12];
    assert_eq!((lo, hi), (0.263, 1.396));
    assert!(
        h.mid_range_q()[12] > lo,
        "q = 0 is outside joint_12.0: mid-range is used instead"
    );
    for tip in h.tip_link_names() {
        let l = &t.links[t.link_index(&tip).unwrap()];
        assert!(matches!(l.collisions[0].shape, Shape::Sphere { radius } if radius == 0.012));
    }
    assert!(!t.has_mesh_collisions());
    let rot = UnitQuaternion::from_euler_angles(0.0, -1.658, -1.5708);
    let j12 = &t.joints[t.joint_index("joint_12.0").unwrap()];
    assert!(j12.origin.rotation.angle_to(&rot) < 1e-12);
    assert_eq!(j12.axis.into_inner(), Vector3::new(-1.0, 0.0, 0.0));
}

// ---------------------------------------------------------------- CLI

fn hx() -> Command {
    Command::cargo_bin("hx").unwrap()
}

#[test]
fn cli_info_and_fk_json() {
    let out = hx().args(["hand", "info"]).assert().success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(text.contains("joint_12.0") && text.contains("link_15.0_tip") && text.contains("deg"));
    let out = hx().args(["hand", "info", "--json"]).assert().success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(v["actuated"].as_array().unwrap().len(), 16);
    assert_eq!(v["fingers"][3]["tip_link"], "link_15.0_tip");

    let dir = tempfile::tempdir().unwrap();
    let qf = dir.path().join("q.json");
    std::fs::write(&qf, r#"{"joint_1.0": 0.5, "joint_13.0": 0.2}"#).unwrap();
    let out = hx()
        .args(["hand", "fk", "--json", "--q"])
        .arg(&qf)
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let h = allegro();
    let mut q = h.mid_range_q();
    q[1] = 0.5;
    q[13] = 0.2;
    let tips = h.tip_positions(&q);
    let tips_json = v["tips"].as_array().unwrap();
    assert_eq!(tips_json.len(), 4);
    for (t, p) in tips_json.iter().zip(&tips) {
        for k in 0..3 {
            assert!((t["position"][k].as_f64().unwrap() - p[k]).abs() < 1e-12);
        }
        assert_eq!(t["jacobian_linear"].as_array().unwrap().len(), 3);
        assert_eq!(t["jacobian_linear"][0].as_array().unwrap().len(), 16);
    }
    let out = hx().args(["hand", "fk", "--q"]).arg(&qf).assert().success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(text.contains("mm") && text.contains("quaternion"));
}

#[test]
fn cli_exit_codes_for_bad_joint_files_and_urdfs() {
    let dir = tempfile::tempdir().unwrap();
    let qf = dir.path().join("q.json");
    std::fs::write(&qf, r#"{"joint_1.0": 0.5, "joint_99": 0.1, "elbow": 0}"#).unwrap();
    let out = hx().args(["hand", "fk", "--q"]).arg(&qf).assert().code(2);
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("joint_99") && err.contains("elbow") && err.contains("q.json"),
        "{err}"
    );

    std::fs::write(&qf, r#"{"joint_1.0": 2.5}"#).unwrap();
    let out = hx().args(["hand", "fk", "--q"]).arg(&qf).assert().code(2);
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("joint_1.0") && err.contains("allow-out-of-range"),
        "{err}"
    );
    let out = hx()
        .args(["hand", "fk", "--json", "--allow-out-of-range", "--q"])
        .arg(&qf)
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(v["out_of_range"][0], "joint_1.0");

    std::fs::write(&qf, r#"{"joint_1.0": "x"}"#).unwrap();
    hx().args(["hand", "fk", "--q"]).arg(&qf).assert().code(2);

    let bad = dir.path().join("bad.urdf");
    std::fs::write(
        &bad,
        TWO_LINKS.replace(r#"<child link="b"/>"#, r#"<child link="zz"/>"#),
    )
    .unwrap();
    let out = hx()
        .args(["hand", "--urdf"])
        .arg(&bad)
        .arg("info")
        .assert()
        .code(2);
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("bad.urdf") && err.contains("zz"), "{err}");
    hx().args(["hand", "--urdf", "/nonexistent/hand.urdf", "info"])
        .assert()
        .code(2);

    let mesh = dir.path().join("mesh.urdf");
    std::fs::write(&mesh, MESH_URDF).unwrap();
    let out = hx()
        .args(["hand", "--urdf"])
        .arg(&mesh)
        .args(["--tips", "f1_tip", "info", "--json"])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(v["fingers"].as_array().unwrap().len(), 1);
    assert_eq!(v["mesh_collision_links"][0], "palm");
    hx().args(["hand", "--urdf"])
        .arg(&mesh)
        .args(["--tips", "nope", "info"])
        .assert()
        .code(2);
    hx().args(["hand", "--tips", "link_3.0_tip", "info"])
        .assert()
        .code(2);
    hx().args(["hand", "--config"])
        .arg(data("allegro_right.hand.json"))
        .args(["fk"])
        .assert()
        .success();
}
