//! Where the simulated hand goes before it closes on the object: the palm placement of the pre-grasp
//! ([`plan_pregrasp`], the articulated hand's [`choose_placement`]), the articulated hand's approach preshape and
//! the hand's lowest point while it preshapes (`docs/sim.md`).

use super::conv::{pose_to_rapier, vec_to_rapier};
use super::object::ObjectSpec;
use crate::error::{Error, Result};
use crate::hand::HandModel;
use nalgebra::{
    DVector, Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3,
};
use rapier3d::parry::query::{self, ShapeCastOptions};
use rapier3d::prelude::{Pose, SharedShape};

/// Gap between tip and grasp point of the articulated hand's approach (m): it descends with its tips this far
/// out (the links above a tip curl inward, over the object), then closes.
const APPROACH_GAP: f64 = 0.02;

/// Lowest point (world z) of any hand collider for joints `q` with the palm at `palm`, by bounding spheres.
pub(super) fn lowest_hand_point(model: &HandModel, palm: &Isometry3<f64>, q: &DVector<f64>) -> f64 {
    use crate::hand::Shape;
    let poses = model.fk(q);
    let mut low = f64::INFINITY;
    for (l, link) in model.tree.links.iter().enumerate() {
        for g in &link.collisions {
            let r = match &g.shape {
                Shape::Box { size } => size.norm() / 2.0,
                Shape::Cylinder { radius, length } => radius.hypot(length / 2.0),
                Shape::Capsule { radius, length } => radius + length / 2.0,
                Shape::Sphere { radius } => *radius,
                Shape::Mesh { .. } => 0.0,
            };
            low = low.min((palm * poses[l] * g.origin).translation.vector.z - r);
        }
    }
    low
}

/// The articulated hand's approach preshape: every finger's tip [`APPROACH_GAP`] outside its grasp point (IK from
/// the pre-grasp joints; a finger that cannot reach it keeps its pre-grasp joints), and each finger's
/// [`descent_clearances`] onto it (m).
pub(super) fn approach_q(
    model: &HandModel,
    object: &ObjectSpec,
    obj: &(Pose, SharedShape),
    palm_obj: &Isometry3<f64>,
    q_pre: &DVector<f64>,
) -> Result<(DVector<f64>, Vec<f64>)> {
    let c = object.grasp_centre();
    let r = model.tip_radius;
    let mut q = q_pre.clone();
    for k in 0..model.fingers.len().min(object.grasp_points.len()) {
        let u = (object.grasp_points[k] - c).normalize();
        let target =
            palm_obj.inverse_transform_point(&(object.grasp_points[k] + u * (r + APPROACH_GAP)));
        let res = model.ik_finger(k, &target, &q)?;
        if res.error < 1e-3 {
            q = res.q;
        }
    }
    let clearances = descent_clearances(model, object, obj, palm_obj, &q)?;
    Ok((q, clearances))
}

/// Clearance (m) between the object and the fingers that [`choose_with_clear_descent`] asks of the hand's
/// descent onto its approach preshape: none may touch the object on the way down.
const DESCENT_CLEARANCE: f64 = 0.0;

/// How each finger's collision shapes (its tip's included) come down onto joints `q`, the palm at `palm`
/// (object frame), in the hand's straight descent (the arm moves down along world z), against the object's
/// shape `obj` (object frame; [`super::world::object_shape`]): each shape cast by parry from above the object's
/// top down to its place. Returns per finger the smallest clearance (m): the distance left at the end where no
/// shape meets the object, else minus the descent's travel after the first shape meets it (how far it would
/// push).
fn descent_clearances(
    model: &HandModel,
    object: &ObjectSpec,
    obj: &(Pose, SharedShape),
    palm: &Isometry3<f64>,
    q: &DVector<f64>,
) -> Result<Vec<f64>> {
    let up = object.world_pose().rotation.inverse() * Vector3::z();
    let top = super::object::support(&object.parts, &up);
    let poses = model.fk(q);
    let unsupported = |e: query::Unsupported| {
        Error::failed(format!("pre-grasp of {}: descent check: {e}", object.name))
    };
    let mut clear = vec![f64::INFINITY; model.fingers.len()];
    for (l, link) in model.tree.links.iter().enumerate() {
        // the finger whose first joint moves this link (none: the palm's)
        let Some(k) = model
            .fingers
            .iter()
            .position(|f| f.joints.first().is_some_and(|j| link.chain.contains(j)))
        else {
            continue;
        };
        for g in &link.collisions {
            let shape = super::articulated::shape_of(model, l, &g.shape)?;
            let end = palm * poses[l] * g.origin;
            let reach = f64::from(shape.compute_local_bounding_sphere().radius);
            // from where the shape is above the object's top, down to its place
            let rise = (top + reach - end.translation.vector.dot(&up)).max(0.0) + 0.001;
            let start =
                Isometry3::from_parts((end.translation.vector + up * rise).into(), end.rotation);
            let hit = query::cast_shapes(
                &pose_to_rapier(&start),
                vec_to_rapier(&(-up * rise)),
                shape.as_ref(),
                &obj.0,
                vec_to_rapier(&Vector3::zeros()),
                obj.1.as_ref(),
                ShapeCastOptions::with_max_time_of_impact(1.0),
            )
            .map_err(unsupported)?;
            let c = match hit {
                Some(h) => -(1.0 - f64::from(h.time_of_impact)) * rise,
                None => f64::from(
                    query::distance(
                        &pose_to_rapier(&end),
                        shape.as_ref(),
                        &obj.0,
                        obj.1.as_ref(),
                    )
                    .map_err(unsupported)?
                    .distance,
                ),
            };
            clear[k] = clear[k].min(c);
        }
    }
    Ok(clear)
}

/// Palm axes in the object frame for the pre-grasp: palm z (fingers) along object x (toward the finger side),
/// palm y along object y, palm x (the palm's normal) down.
fn palm_rotation_in_object() -> UnitQuaternion<f64> {
    let m = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// Points sampling a collision shape at `pose`, each with the radius around it the shape fills: cylinders and
/// capsules at 5 points along their axes, boxes at their centre and corners, spheres at their centre (meshes:
/// none).
fn shape_samples(shape: &crate::hand::Shape, pose: &Isometry3<f64>) -> Vec<(Point3<f64>, f64)> {
    use crate::hand::Shape;
    let mut pts = Vec::new();
    match shape {
        Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => {
            for i in 0..=4 {
                let z = length * (i as f64 / 4.0 - 0.5);
                pts.push((pose * Point3::new(0.0, 0.0, z), *radius));
            }
        }
        Shape::Box { size } => {
            pts.push((pose * Point3::origin(), 0.0));
            for i in 0..8 {
                let c = Point3::new(
                    if i & 1 == 0 { -0.5 } else { 0.5 } * size.x,
                    if i & 2 == 0 { -0.5 } else { 0.5 } * size.y,
                    if i & 4 == 0 { -0.5 } else { 0.5 } * size.z,
                );
                pts.push((pose * c, 0.0));
            }
        }
        Shape::Sphere { radius } => pts.push((pose * Point3::origin(), *radius)),
        Shape::Mesh { .. } => {}
    }
    pts
}

/// Smallest clearance (m, negative when penetrating) between the object and the hand's collision shapes other
/// than the fingertip links' for joints `q`, the palm at `palm` (object frame), at their [`shape_samples`].
fn link_clearance(
    model: &HandModel,
    object: &ObjectSpec,
    palm: &Isometry3<f64>,
    q: &DVector<f64>,
) -> f64 {
    let poses = model.fk(q);
    let mut clear = f64::INFINITY;
    for (l, link) in model.tree.links.iter().enumerate() {
        if model.fingers.iter().any(|f| f.tip_link == l) {
            continue;
        }
        for g in &link.collisions {
            for (p, r) in shape_samples(&g.shape, &(palm * poses[l] * g.origin)) {
                clear = clear.min(object.signed_distance(&p).0 - r);
            }
        }
    }
    clear
}

/// Summed IK error (m) of the four pre-grasp points within which a placement reaches them.
const REACH_TOLERANCE: f64 = 0.004;

/// How much less clearance (m) than the clearest placement's a pre-grasp placement may leave between the
/// object and the finger links other than the tips, at the planned grasp.
const PREGRASP_CLEARANCE_SLACK: f64 = 0.0005;
/// Clearance (m) beyond which more does not make a placement better.
const PREGRASP_CLEARANCE_ENOUGH: f64 = 0.002;
/// Room (m) a pre-grasp placement leaves between the object's top and the palm's face, along the palm's
/// normal, for a task to move the object toward the palm (the built-in tasks move it up to 1.8 cm) without
/// the finger bases below the face (1 cm) meeting it.
const PREGRASP_HEADROOM: f64 = 0.03;

/// How far the palm's collision shapes reach along its normal (m, palm frame +x: toward the object).
fn palm_face(model: &HandModel) -> f64 {
    let Some(root) = model.tree.links.first() else {
        return 0.0;
    };
    root.collisions
        .iter()
        .flat_map(|g| shape_samples(&g.shape, &g.origin))
        .map(|(p, r)| p.x + r)
        .fold(0.0, f64::max)
}

/// The smallest distance of any joint from its nearer limit (rad, negative outside the range).
fn min_joint_margin(q: &DVector<f64>, limits: &[(f64, f64)]) -> f64 {
    q.iter()
        .zip(limits)
        .map(|(q, (lo, hi))| (q - lo).min(hi - q))
        .fold(f64::INFINITY, f64::min)
}

/// A palm placement tried by [`plan_pregrasp`]: IK error (m) of the pre-grasp points, palm pose (object
/// frame), pre-grasp joints, the room between the object's top and the palm's face (m), and at the planned
/// grasp (tips on the grasp points) the links' clearance (m) and the joints' [`min_joint_margin`] (rad).
#[derive(Clone)]
struct Placement {
    err: f64,
    headroom: f64,
    palm: Isometry3<f64>,
    q: DVector<f64>,
    clearance: f64,
    margin: f64,
}

/// The articulated hand's choice among reachable placements (IK error within 4 mm) that leave
/// [`PREGRASP_HEADROOM`] (all reachable ones if none does): those whose finger links other than the tips come
/// nearly as clear of the object as the clearest one does ([`PREGRASP_CLEARANCE_SLACK`], clearance counted up
/// to [`PREGRASP_CLEARANCE_ENOUGH`]), and among them the one whose joints are farthest inside their limits, so
/// that a task has room to move the object both ways.
fn choose_placement(placements: &[Placement]) -> Option<usize> {
    let with_headroom = placements
        .iter()
        .any(|p| p.err <= REACH_TOLERANCE && p.headroom >= PREGRASP_HEADROOM);
    let candidates = || {
        placements
            .iter()
            .enumerate()
            .filter(move |(_, p)| !with_headroom || p.headroom >= PREGRASP_HEADROOM)
    };
    let clearest = candidates()
        .filter(|(_, p)| p.err <= REACH_TOLERANCE)
        .map(|(_, p)| p.clearance.min(PREGRASP_CLEARANCE_ENOUGH))
        .fold(f64::NEG_INFINITY, f64::max);
    if clearest == f64::NEG_INFINITY {
        // nothing reachable: the smallest IK error, for the error message
        return candidates()
            .min_by(|a, b| a.1.err.total_cmp(&b.1.err))
            .map(|(i, _)| i);
    }
    candidates()
        .filter(|(_, p)| {
            p.err <= REACH_TOLERANCE
                && p.clearance.min(PREGRASP_CLEARANCE_ENOUGH) >= clearest - PREGRASP_CLEARANCE_SLACK
        })
        .max_by(|a, b| {
            a.1.margin
                .total_cmp(&b.1.margin)
                .then(b.1.err.total_cmp(&a.1.err))
        })
        .map(|(i, _)| i)
}

/// How many of [`choose_placement`]'s choices [`choose_with_clear_descent`] looks at, at most.
const DESCENT_TRIES: usize = 40;

/// [`choose_placement`]'s choice, unless the hand's descent onto its approach preshape ([`approach_q`]) would
/// meet the object (a finger's [`descent_clearances`] below [`DESCENT_CLEARANCE`]): then the choice among the
/// placements left with that one set aside, and so on, for at most [`DESCENT_TRIES`] choices; if none comes
/// down clear, the first choice.
fn choose_with_clear_descent(
    model: &HandModel,
    object: &ObjectSpec,
    obj: &(Pose, SharedShape),
    mut placements: Vec<Placement>,
) -> Result<Option<Placement>> {
    let Some(mut i) = choose_placement(&placements) else {
        return Ok(None);
    };
    if placements[i].err > REACH_TOLERANCE {
        return Ok(Some(placements.swap_remove(i)));
    }
    let first = placements[i].clone();
    for _ in 0..DESCENT_TRIES {
        let p = &placements[i];
        let (_, clearances) = approach_q(model, object, obj, &p.palm, &p.q)?;
        let clear = clearances.iter().copied().fold(f64::INFINITY, f64::min);
        if clear >= DESCENT_CLEARANCE {
            return Ok(Some(placements.swap_remove(i)));
        }
        placements.swap_remove(i);
        match choose_placement(&placements) {
            Some(j) if placements[j].err <= REACH_TOLERANCE => i = j,
            _ => break,
        }
    }
    Ok(Some(first))
}

/// Finds where the palm must be (object frame) so that IK reaches every pre-grasp point, and the joint values.
/// The placements tried put the grasp centre 3 cm or more below the palm along its normal and some cm along the
/// fingers: for the fingertips hand 3-12 cm and 2-13 cm in 1 cm steps, and it takes the smallest IK error; for
/// the articulated hand 3-12.5 cm and -2 to 7.5 cm in 5 mm steps. The articulated hand (`links`: its finger
/// links collide, with the object's shape ([`super::world::object_shape`]) in its descent check, and its joints
/// stop at their limits) takes [`choose_with_clear_descent`]'s.
pub(super) fn plan_pregrasp(
    model: &HandModel,
    object: &ObjectSpec,
    gap: f64,
    links: Option<&(Pose, SharedShape)>,
) -> Result<(Isometry3<f64>, DVector<f64>)> {
    let clear_links = links.is_some();
    if model.fingers.len() != 4 {
        return Err(Error::invalid_found(
            &model.tree.source,
            "fingers",
            "a hand with 4 fingers (index, middle, ring, thumb) to grasp an object's 4 grasp points",
            model.fingers.len(),
        ));
    }
    let rot = palm_rotation_in_object();
    let c = object.grasp_centre();
    let r = model.tip_radius;
    let limits = model.joint_limits();
    let opts = crate::hand::IkOptions {
        restarts: false,
        max_iterations: 60,
        ..Default::default()
    };
    // (steps along the palm normal, steps along the fingers, step, first offset along the fingers)
    let (nx, nz, step, z0) = if clear_links {
        (20, 20, 0.005, -0.02)
    } else {
        (10, 12, 0.01, 0.02)
    };
    // the object's top above the grasp centre, along the palm's normal (toward the palm)
    let up = rot * -Vector3::x();
    let top = super::object::support(&object.parts, &up) - c.coords.dot(&up);
    let face = palm_face(model);
    let mut placements = Vec::new();
    for ix in 0..nx {
        for iz in 0..nz {
            let p = Vector3::new(0.03 + step * ix as f64, 0.0, z0 + step * iz as f64);
            let palm = Isometry3::from_parts(Translation3::from(c.coords - rot * p), rot);
            let mut q = model.mid_range_q();
            let mut err = 0.0;
            for k in 0..4 {
                let u = (object.grasp_points[k] - c).normalize();
                let target =
                    palm.inverse_transform_point(&(object.grasp_points[k] + u * (r + gap)));
                let res = model.ik_finger_with(k, &target, &q, &opts)?;
                err += res.error;
                q = res.q;
            }
            let (clearance, margin) = if clear_links && err <= REACH_TOLERANCE {
                // the links and joints with the tips on the grasp points (where the closing ends)
                let mut qc = q.clone();
                for k in 0..4 {
                    let u = (object.grasp_points[k] - c).normalize();
                    let target = palm.inverse_transform_point(&(object.grasp_points[k] + u * r));
                    qc = model.ik_finger_with(k, &target, &qc, &opts)?.q;
                }
                (
                    link_clearance(model, object, &palm, &qc),
                    min_joint_margin(&qc, &limits),
                )
            } else {
                (0.0, 0.0)
            };
            placements.push(Placement {
                err,
                headroom: p.x - top - face,
                palm,
                q,
                clearance,
                margin,
            });
        }
    }
    let best = if let Some(obj) = links {
        choose_with_clear_descent(model, object, obj, placements)?
    } else {
        placements
            .into_iter()
            .min_by(|a, b| a.err.total_cmp(&b.err))
    };
    let Placement {
        err, palm, mut q, ..
    } = best.ok_or_else(|| Error::failed("pre-grasp: no palm placement tried"))?;
    // polish with restarts
    let mut total = 0.0;
    for k in 0..4 {
        let u = (object.grasp_points[k] - c).normalize();
        let target = palm.inverse_transform_point(&(object.grasp_points[k] + u * (r + gap)));
        let res = model.ik_finger(k, &target, &q)?;
        total += res.error;
        q = res.q;
    }
    if total.min(err) > REACH_TOLERANCE {
        return Err(Error::failed(format!(
            "pre-grasp: the hand cannot reach the grasp points of {} (IK error {:.1} mm)",
            object.name,
            total * 1e3
        )));
    }
    Ok((palm, q))
}
