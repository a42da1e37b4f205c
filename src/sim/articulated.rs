//! The articulated hand: rapier multibodies built from the URDF model. Each subtree hanging from the palm (a
//! finger) is a multibody of its own: a fixed anchor carries a motorised prismatic "arm" joint (vertical), which
//! carries a massless copy of the palm (the finger's base), which carries the finger (revolute joints with
//! limits, the URDF's inertias and primitive collision shapes). The palm itself (its mass and colliders) is one
//! more anchor -> arm -> palm multibody. All arm joints get the same target and the same mass-scaled gains, so
//! the palm and the finger bases move together (they differ by a few um under grasp loads, see
//! `ArticulatedRig::base_offsets` and `docs/sim.md`): the same kinematics as one tree, at a fraction of the
//! cost (rapier's dense multibody dynamics is cubic in the degrees of freedom of each multibody: four 5-DOF
//! fingers instead of one 17-DOF hand). Position control uses the joint motors (implicit PD); torques (J^T f,
//! gravity compensation, extra torques) are applied as `+tau` on the child link and `-tau` on the parent.

use super::conv::{pose_from_rapier, pose_to_rapier, vec_from_rapier, vec_to_rapier};
use super::world::{hand_groups, World};
use crate::error::{Error, Result};
use crate::hand::HandModel;
use crate::hand::{JointKind, Shape};
use nalgebra::{DVector, Isometry3, Matrix3, Point3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

/// One actuated joint in the multibody.
pub(crate) struct ActJoint {
    pub handle: MultibodyJointHandle,
    pub parent: RigidBodyHandle,
    pub child: RigidBodyHandle,
    /// Joint frame in the parent body (x = joint axis).
    pub frame1: Isometry3<f64>,
    /// Joint frame in the child body.
    pub frame2: Isometry3<f64>,
    pub prismatic: bool,
    /// Lower and upper limit (rad or m), `None` for an unlimited joint.
    pub limits: Option<(f64, f64)>,
    /// rapier's own damping of the joint (its default, N m s/rad or N s/m).
    pub damping: f32,
}

impl ActJoint {
    /// The joint's degree of freedom in rapier's joint frame.
    fn axis(&self) -> JointAxis {
        if self.prismatic {
            JointAxis::LinX
        } else {
            JointAxis::AngX
        }
    }
}

/// Distance from a joint limit (rad or m) within which the limit takes part in a step whatever the joint's
/// velocity (see [`limit_is_near`]).
const LIMIT_MARGIN: f64 = 0.02;

/// Whether a joint at `q` moving at `qd` can reach a limit of `(lower, upper)` within the step `dt`, with a
/// margin: `LIMIT_MARGIN` plus four times the distance `qd` covers in the step. A rapier limit constraint
/// acts only on a joint beyond its limit (its impulse bounds are zero inside them), so leaving out the ones
/// that cannot act in the step changes nothing but the solver's work (every limit of every joint is a
/// constraint of its multibody, with a mass-matrix solve, every substep).
fn limit_is_near(q: f64, qd: f64, (lower, upper): (f64, f64), dt: f64) -> bool {
    let m = LIMIT_MARGIN + 4.0 * qd.abs() * dt;
    q < lower + m || q > upper - m
}

/// The multibody hand.
pub(crate) struct ArticulatedRig {
    pub palm: RigidBodyHandle,
    /// The arm joints: the palm's first, then one per finger base.
    pub arms: Vec<MultibodyJointHandle>,
    /// The finger bases (massless copies of the palm, each the root link of a finger's multibody).
    pub bases: Vec<RigidBodyHandle>,
    /// Actuated joints in `q` order.
    pub joints: Vec<ActJoint>,
    /// Body of each tree link (root = palm); a link on a fixed joint shares its parent's body.
    pub link_bodies: Vec<RigidBodyHandle>,
    /// Pose of each tree link in its body (identity unless merged into its parent by a fixed joint).
    pub link_offsets: Vec<Isometry3<f64>>,
    /// The fingertip collider of each finger.
    pub tip_colliders: Vec<ColliderHandle>,
    /// The body on each arm (the palm, then the finger bases) and the weight its arm carries (N): the arm
    /// motors get it as a feed-forward force, so that no arm sags under its load (each by its own weight).
    pub arm_loads: Vec<(RigidBodyHandle, f64)>,
}

/// Stiffness of the arm motors per unit of the moved mass (1/s^2, rapier's `AccelerationBased` model: the
/// same dynamics for the palm and every finger base whatever their masses). Stiff, like a position-controlled
/// robot arm: a 0.5 N vertical load on a finger (0.14 kg) moves its base 0.4 um from the palm. Measured
/// (`held_object_lifts_articulated`): the bases stay within 28 um of the palm in the pre-grasp (the preshape
/// swings the fingers; 46 um at 1e6) and within 3.1 um in the hold and the 5 cm lift.
pub(crate) const ARM_STIFFNESS: f32 = 1e7;
/// Damping of the arm motors per unit of the moved mass (1/s; critical: 2 sqrt(ARM_STIFFNESS)).
pub(crate) const ARM_DAMPING: f32 = 6.3e3;

fn rotation_x_to(a: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), a).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    })
}

pub(super) fn shape_of(model: &HandModel, link: usize, s: &Shape) -> Result<SharedShape> {
    Ok(match s {
        Shape::Box { size } => SharedShape::cuboid(size.x as f32 / 2.0, size.y as f32 / 2.0, size.z as f32 / 2.0),
        Shape::Cylinder { radius, length } => {
            // parry's cylinder is along y: wrap it in a compound rotated onto z
            let rot = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
            SharedShape::compound(vec![(
                pose_to_rapier(&rot),
                SharedShape::cylinder(*length as f32 / 2.0, *radius as f32),
            )])
        }
        Shape::Capsule { radius, length } => SharedShape::capsule_z(*length as f32 / 2.0, *radius as f32),
        Shape::Sphere { radius } => SharedShape::ball(*radius as f32),
        Shape::Mesh { filename, .. } => {
            return Err(Error::invalid_found(
                &model.tree.source,
                format!("link {} collision", model.tree.links[link].name),
                "a primitive collision shape (box, cylinder, capsule, sphere): the simulator does not load meshes",
                filename,
            ))
        }
    })
}

impl ArticulatedRig {
    /// Builds the hand with the palm at `palm` (world) and every joint at 0, clamped into its limits (a joint
    /// started outside them, the Allegro thumb's joint_12.0 at 0 < 0.263 rad, is snapped into them by the limit
    /// constraint in the first steps, a kick that jolts its finger's base: 16 mm for 5 ms, measured).
    pub fn build(
        world: &mut World,
        model: &HandModel,
        palm: &Isometry3<f64>,
    ) -> Result<ArticulatedRig> {
        let tree = &model.tree;
        let q0 = DVector::from_iterator(
            model.dof(),
            tree.joint_limits()
                .iter()
                .map(|(lo, hi)| 0f64.max(*lo).min(*hi)),
        );
        let merge = Merge::of(model);
        // with the dome, each tip link (the force sensor) rides on the dome's spring: its mass goes to the
        // sphere's body instead of its finger link's
        let domed = world.settings.tip_contact.compliance().is_some();
        let tip_links: Vec<usize> = model.fingers.iter().map(|f| f.tip_link).collect();
        let riding = if domed { tip_links.as_slice() } else { &[] };
        let mprops = merge.mass_properties(model, riding);
        let pw = &mut world.pw;
        let link_bodies = insert_link_bodies(pw, model, &merge, &mprops, palm, &q0);
        let first_collider = insert_colliders(pw, model, &merge, &link_bodies)?;
        let palm_body = link_bodies[tree.root];
        let bases = insert_arms(pw, model, &merge, palm_body, palm)?;
        let joints = insert_finger_joints(pw, model, &merge, &link_bodies, &bases)?;
        snap_into_limits(pw, &joints, &q0);
        let mut weights = vec![0.0; bases.bases.len() + 1];
        for (l, mp) in mprops.iter().enumerate() {
            if let (true, Some(mp)) = (merge.owner[l] == l, mp) {
                weights[bases.group[l]] += mp.mass() as f64 * (-pw.gravity.z as f64);
            }
        }
        for &l in riding {
            weights[bases.group[l]] += tree.links[l].inertial.mass * (-pw.gravity.z as f64);
        }
        let arm_loads = std::iter::once(palm_body)
            .chain(bases.bases.iter().copied())
            .zip(weights)
            .collect();
        let mut tip_colliders = Vec::new();
        for f in &model.fingers {
            let c = first_collider[f.tip_link].ok_or_else(|| {
                Error::invalid(
                    &tree.source,
                    format!("link {} collision", tree.links[f.tip_link].name),
                    "a collision shape on every fingertip link (the force sensor)",
                )
            })?;
            tip_colliders.push(c);
        }
        for (c, &l) in tip_colliders.iter_mut().zip(&tip_links) {
            *c = world.make_fingertip(*c, Some(tree.links[l].inertial.mass))?;
        }
        Ok(ArticulatedRig {
            palm: palm_body,
            arms: bases.arms,
            bases: bases.bases,
            arm_loads,
            joints,
            link_bodies,
            link_offsets: merge.offset,
            tip_colliders,
        })
    }

    /// Palm pose (world).
    pub fn palm_pose(&self, world: &World) -> Isometry3<f64> {
        pose_from_rapier(world.pw.bodies[self.palm].position())
    }

    /// Joint positions and velocities from the body poses.
    pub fn joint_state(&self, world: &World) -> (DVector<f64>, DVector<f64>) {
        let n = self.joints.len();
        let mut q = DVector::zeros(n);
        let mut qd = DVector::zeros(n);
        for (i, j) in self.joints.iter().enumerate() {
            let p = &world.pw.bodies[j.parent];
            let c = &world.pw.bodies[j.child];
            let f1 = pose_from_rapier(p.position()) * j.frame1;
            let f2 = pose_from_rapier(c.position()) * j.frame2;
            let rel = f1.inverse() * f2;
            let axis_w = f1.rotation * Vector3::x();
            if j.prismatic {
                q[i] = rel.translation.vector.x;
                qd[i] = (vec_from_rapier(c.linvel()) - vec_from_rapier(p.linvel())).dot(&axis_w);
            } else {
                let (ax, ang) = rel
                    .rotation
                    .axis_angle()
                    .map(|(a, g)| (a.into_inner(), g))
                    .unwrap_or((Vector3::x(), 0.0));
                q[i] = ang * ax.x.signum();
                qd[i] = (vec_from_rapier(c.angvel()) - vec_from_rapier(p.angvel())).dot(&axis_w);
            }
        }
        (q, qd)
    }

    /// Sets each joint for the next step: with `targets`, a motor to its target with gains `kp`, `kd`; without,
    /// free, with viscous damping `kd_free` on top of rapier's own joint damping, both implicit in the
    /// multibody's mass matrix (no motor constraint for the solver). The joint limits take part in the step
    /// only when the joint can reach them in it (`limit_is_near`).
    pub fn set_motors(
        &self,
        world: &mut World,
        targets: Option<&DVector<f64>>,
        kp: f64,
        kd: f64,
        kd_free: f64,
    ) {
        let dt = world.settings.dt;
        for (i, j) in self.joints.iter().enumerate() {
            let Some((mb, link)) = world.pw.multibody_joints.get_mut(j.handle) else {
                continue;
            };
            let axis = j.axis();
            let Some((id, q)) = mb
                .link(link)
                .map(|l| (l.assembly_id(), l.joint().coords()[axis as usize]))
            else {
                continue;
            };
            let qd = mb.generalized_velocity()[id];
            mb.damping_mut()[id] = j.damping
                + if targets.is_none() {
                    kd_free as f32
                } else {
                    0.0
                };
            let Some(l) = mb.link_mut(link) else {
                continue;
            };
            let near = j
                .limits
                .is_some_and(|lim| limit_is_near(q as f64, qd as f64, lim, dt));
            l.joint.data.limit_axes.set(axis.into(), near);
            match targets {
                Some(t) => {
                    l.joint
                        .data
                        .set_motor_position(axis, t[i] as f32, kp as f32, kd as f32);
                }
                None => l.joint.data.motor_axes.remove(axis.into()),
            }
        }
    }

    /// Sets the arm motors' target (m): the same for the palm and every finger base.
    pub fn set_arm(&self, world: &mut World, height: f64) {
        for arm in &self.arms {
            if let Some((mb, link)) = world.pw.multibody_joints.get_mut(*arm) {
                if let Some(l) = mb.link_mut(link) {
                    l.joint.data.set_motor_position(
                        JointAxis::LinX,
                        height as f32,
                        ARM_STIFFNESS,
                        ARM_DAMPING,
                    );
                }
            }
        }
    }

    /// Position of each finger base relative to the palm (world, m): zero for one rigid hand, a few um here.
    pub fn base_offsets(&self, world: &World) -> Vec<Vector3<f64>> {
        let p = vec_from_rapier(world.pw.bodies[self.palm].translation());
        self.bases
            .iter()
            .map(|b| vec_from_rapier(world.pw.bodies[*b].translation()) - p)
            .collect()
    }

    /// Applies joint torques: `+tau` about the joint axis on the child, `-tau` on the parent (after resetting
    /// every link's forces), and each arm's weight feed-forward.
    pub fn apply_torques(&self, world: &mut World, tau: &DVector<f64>) {
        for b in self.link_bodies.iter().chain(&self.bases) {
            // reset_forces clears forces only: torques persist too until cleared
            world.pw.bodies[*b].reset_forces(false);
            world.pw.bodies[*b].reset_torques(false);
        }
        for (b, w) in &self.arm_loads {
            world.pw.bodies[*b].add_force(Vector::new(0.0, 0.0, *w as f32), false);
        }
        for (i, j) in self.joints.iter().enumerate() {
            let p = pose_from_rapier(world.pw.bodies[j.parent].position());
            let axis_w = (p * j.frame1).rotation * Vector3::x();
            let v = vec_to_rapier(&(axis_w * tau[i]));
            if j.prismatic {
                world.pw.bodies[j.child].add_force(v, false);
                world.pw.bodies[j.parent].add_force(-v, false);
            } else {
                world.pw.bodies[j.child].add_torque(v, false);
                world.pw.bodies[j.parent].add_torque(-v, false);
            }
        }
    }

    /// Centre of each fingertip link (world).
    pub fn tip_centres(&self, world: &World, model: &HandModel) -> Vec<Point3<f64>> {
        model
            .fingers
            .iter()
            .map(|f| {
                let b = &world.pw.bodies[self.link_bodies[f.tip_link]];
                Point3::from(
                    (pose_from_rapier(b.position()) * self.link_offsets[f.tip_link])
                        .translation
                        .vector,
                )
            })
            .collect()
    }

    /// Velocity of each fingertip link's centre (world).
    pub fn tip_velocities(&self, world: &World, model: &HandModel) -> Vec<Vector3<f64>> {
        model
            .fingers
            .iter()
            .map(|f| {
                let b = &world.pw.bodies[self.link_bodies[f.tip_link]];
                let c = pose_to_rapier(&self.link_offsets[f.tip_link]).translation;
                vec_from_rapier(b.velocity_at_point(b.position().transform_point(c)))
            })
            .collect()
    }
}

/// Which rapier body each tree link belongs to. A link hanging from its parent by a fixed joint is rigidly
/// part of it: it joins its parent's body (its mass, inertia and colliders added there) instead of being a
/// multibody link of its own. Same physics, fewer links (every multibody link costs a 6 x ndofs Jacobian term
/// in the mass matrix, every substep).
struct Merge {
    /// The link owning each link's body (itself unless merged).
    owner: Vec<usize>,
    /// Pose of each link in its owner's body.
    offset: Vec<Isometry3<f64>>,
    /// The links, parents before children (breadth first from the root).
    order: Vec<usize>,
}

impl Merge {
    fn of(model: &HandModel) -> Merge {
        let tree = &model.tree;
        let nl = tree.links.len();
        let mut owner: Vec<usize> = (0..nl).collect();
        let mut offset = vec![Isometry3::identity(); nl];
        let mut order = vec![tree.root];
        let mut k = 0;
        while k < order.len() {
            for &j in &tree.links[order[k]].child_joints {
                let joint = &tree.joints[j];
                let c = joint.child;
                if joint.kind == JointKind::Fixed {
                    owner[c] = owner[order[k]];
                    offset[c] = offset[order[k]] * joint.origin;
                }
                order.push(c);
            }
            k += 1;
        }
        Merge {
            owner,
            offset,
            order,
        }
    }

    /// Mass properties of each owner body (the sum over the links merged into it, but the links `riding`),
    /// `None` for merged links.
    fn mass_properties(&self, model: &HandModel, riding: &[usize]) -> Vec<Option<MassProperties>> {
        let tree = &model.tree;
        let mut mprops: Vec<Option<MassProperties>> = vec![None; tree.links.len()];
        for (i, link) in tree.links.iter().enumerate() {
            if riding.contains(&i) {
                continue;
            }
            let iner = &link.inertial;
            let mass = if iner.mass > 0.0 { iner.mass } else { 1e-3 };
            let mut inertia = iner.inertia;
            // keep the smallest principal inertia sane for the solver
            inertia += Matrix3::identity() * 1e-8;
            // inertia about the com in the owner body's axes
            let r = self.offset[i].rotation.to_rotation_matrix();
            let m = r.matrix() * inertia * r.matrix().transpose();
            let mat = rapier3d::math::Matrix::from_cols_array(&[
                m[(0, 0)] as f32,
                m[(1, 0)] as f32,
                m[(2, 0)] as f32,
                m[(0, 1)] as f32,
                m[(1, 1)] as f32,
                m[(2, 1)] as f32,
                m[(0, 2)] as f32,
                m[(1, 2)] as f32,
                m[(2, 2)] as f32,
            ]);
            let mp = MassProperties::with_inertia_matrix(
                vec_to_rapier(&(self.offset[i] * iner.com).coords),
                mass as f32,
                mat,
            );
            let o = self.owner[i];
            mprops[o] = Some(match mprops[o] {
                Some(acc) => acc + mp,
                None => mp,
            });
        }
        mprops
    }
}

/// One dynamic body per owner link at its pose for joints `q0` (palm at `palm`); merged links get their
/// owner's body.
fn insert_link_bodies(
    pw: &mut PhysicsWorld,
    model: &HandModel,
    merge: &Merge,
    mprops: &[Option<MassProperties>],
    palm: &Isometry3<f64>,
    q0: &DVector<f64>,
) -> Vec<RigidBodyHandle> {
    let poses = model.fk(q0);
    let mut link_bodies = vec![RigidBodyHandle::invalid(); model.tree.links.len()];
    for &i in &merge.order {
        if merge.owner[i] != i {
            link_bodies[i] = link_bodies[merge.owner[i]];
            continue;
        }
        let mut b = RigidBodyBuilder::dynamic()
            .pose(pose_to_rapier(&(palm * poses[i])))
            .gravity_scale(1.0)
            .can_sleep(false);
        if let Some(mp) = mprops[i] {
            b = b.additional_mass_properties(mp);
        }
        link_bodies[i] = pw.insert_body(b);
    }
    link_bodies
}

/// The links' collision shapes on their bodies; returns each link's first collider.
fn insert_colliders(
    pw: &mut PhysicsWorld,
    model: &HandModel,
    merge: &Merge,
    link_bodies: &[RigidBodyHandle],
) -> Result<Vec<Option<ColliderHandle>>> {
    let mut first_collider: Vec<Option<ColliderHandle>> = vec![None; model.tree.links.len()];
    for (i, link) in model.tree.links.iter().enumerate() {
        for g in &link.collisions {
            let shape = shape_of(model, i, &g.shape)?;
            let c = pw.insert_collider(
                ColliderBuilder::new(shape)
                    .position(pose_to_rapier(&(merge.offset[i] * g.origin)))
                    .density(0.0)
                    .friction(super::world::HIGH_FRICTION)
                    .friction_combine_rule(CoefficientCombineRule::Min)
                    .collision_groups(hand_groups()),
                Some(link_bodies[i]),
            );
            first_collider[i].get_or_insert(c);
        }
    }
    Ok(first_collider)
}

/// The arms and the finger bases.
struct Bases {
    /// The arm joints: the palm's, then one per finger base.
    arms: Vec<MultibodyJointHandle>,
    /// The finger bases.
    bases: Vec<RigidBodyHandle>,
    /// The body each finger's first joint hangs from (its base; the link's own body for other links).
    parent_body: Vec<RigidBodyHandle>,
    /// The multibody of each link (0: the palm's, k: finger k's), for the weight each arm carries.
    group: Vec<usize>,
}

/// A vertical motorised prismatic arm joint (`frame`: x up) from a new fixed anchor at `palm` to `body`.
fn insert_arm(
    pw: &mut PhysicsWorld,
    palm: &Isometry3<f64>,
    frame: &Isometry3<f64>,
    body: RigidBodyHandle,
) -> Result<MultibodyJointHandle> {
    let anchor = pw.insert_body(RigidBodyBuilder::fixed().pose(pose_to_rapier(palm)));
    let arm_joint = GenericJointBuilder::new(JointAxesMask::LOCKED_PRISMATIC_AXES)
        .local_frame1(pose_to_rapier(frame))
        .local_frame2(pose_to_rapier(frame))
        .motor_model(JointAxis::LinX, MotorModel::AccelerationBased)
        .motor_position(JointAxis::LinX, 0.0, ARM_STIFFNESS, ARM_DAMPING)
        .build();
    pw.insert_multibody_joint(anchor, body, arm_joint)
        .ok_or_else(|| Error::failed("simulator: the arm joint could not be created"))
}

/// The arms: a vertical prismatic joint from a fixed anchor (one per multibody: two multibodies sharing an
/// anchor would be merged into one) to the palm, and to each finger's base. Every joint whose parent is
/// (merged into) the palm starts a finger: its base is a massless body at the palm's pose, on an arm of its own.
fn insert_arms(
    pw: &mut PhysicsWorld,
    model: &HandModel,
    merge: &Merge,
    palm_body: RigidBodyHandle,
    palm: &Isometry3<f64>,
) -> Result<Bases> {
    let tree = &model.tree;
    let nl = tree.links.len();
    let up = palm.rotation.inverse() * Vector3::z();
    let frame = Isometry3::from_parts(Default::default(), rotation_x_to(&up));
    let mut b = Bases {
        arms: vec![insert_arm(pw, palm, &frame, palm_body)?],
        bases: Vec::new(),
        parent_body: vec![RigidBodyHandle::invalid(); nl],
        group: vec![0usize; nl],
    };
    for &l in merge.order.iter().skip(1) {
        let Some(ji) = tree.links[l].parent_joint else {
            continue;
        };
        let j = &tree.joints[ji];
        if merge.owner[l] == l && merge.owner[j.parent] == tree.root {
            let base = pw.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(pose_to_rapier(palm))
                    .can_sleep(false),
            );
            b.arms.push(insert_arm(pw, palm, &frame, base)?);
            b.bases.push(base);
            b.parent_body[l] = base;
            b.group[l] = b.bases.len();
        } else {
            b.group[l] = b.group[merge.owner[j.parent]];
        }
    }
    Ok(b)
}

/// The fingers' joints, parents before children (revolute joints with limits and a motor); returns the
/// actuated ones in `q` order.
fn insert_finger_joints(
    pw: &mut PhysicsWorld,
    model: &HandModel,
    merge: &Merge,
    link_bodies: &[RigidBodyHandle],
    bases: &Bases,
) -> Result<Vec<ActJoint>> {
    let tree = &model.tree;
    let mut act: Vec<Option<ActJoint>> = (0..model.dof()).map(|_| None).collect();
    for &l in merge.order.iter().skip(1) {
        let Some(ji) = tree.links[l].parent_joint else {
            continue;
        };
        let j = &tree.joints[ji];
        if merge.owner[l] != l {
            continue; // merged into its parent
        }
        let ra = rotation_x_to(&j.axis);
        let frame1 =
            merge.offset[j.parent] * j.origin * Isometry3::from_parts(Default::default(), ra);
        let frame2 = Isometry3::from_parts(Default::default(), ra);
        let parent = if merge.owner[j.parent] == tree.root {
            bases.parent_body[l]
        } else {
            link_bodies[j.parent]
        };
        let handle = pw
            .insert_multibody_joint(parent, link_bodies[l], finger_joint(j, &frame1, &frame2))
            .ok_or_else(|| {
                Error::failed(format!("simulator: joint {} could not be created", j.name))
            })?;
        if let Some(a) = j.actuated {
            let damping = match pw.multibody_joints.get(handle) {
                Some((mb, link)) => mb.link(link).map_or(0.0, |l| mb.damping()[l.assembly_id()]),
                None => 0.0,
            };
            act[a] = Some(ActJoint {
                handle,
                parent,
                child: link_bodies[l],
                frame1,
                frame2,
                prismatic: j.kind == JointKind::Prismatic,
                limits: limited(j).then_some((j.lower, j.upper)),
                damping,
            });
        }
    }
    act.into_iter()
        .enumerate()
        .map(|(i, a)| {
            a.ok_or_else(|| Error::failed(format!("simulator: actuated joint {i} not in the tree")))
        })
        .collect()
}

/// The rapier joint of one URDF joint (x of both frames = the joint axis): its limits and a free motor.
fn finger_joint(
    j: &crate::hand::Joint,
    frame1: &Isometry3<f64>,
    frame2: &Isometry3<f64>,
) -> GenericJoint {
    let mask = match j.kind {
        JointKind::Revolute | JointKind::Continuous => JointAxesMask::LOCKED_REVOLUTE_AXES,
        JointKind::Prismatic => JointAxesMask::LOCKED_PRISMATIC_AXES,
        JointKind::Fixed => JointAxesMask::LOCKED_FIXED_AXES,
    };
    let mut b = GenericJointBuilder::new(mask)
        .local_frame1(pose_to_rapier(frame1))
        .local_frame2(pose_to_rapier(frame2));
    let axis = if j.kind == JointKind::Prismatic {
        JointAxis::LinX
    } else {
        JointAxis::AngX
    };
    if limited(j) {
        b = b.limits(axis, [j.lower as f32, j.upper as f32]);
    }
    if j.kind != JointKind::Fixed {
        b = b
            .motor_model(axis, MotorModel::ForceBased)
            .motor_position(axis, 0.0, 0.0, 0.0);
    }
    b.build()
}

/// Whether a URDF joint has limits in the simulator (a revolute or prismatic joint with finite ones).
fn limited(j: &crate::hand::Joint) -> bool {
    matches!(j.kind, JointKind::Revolute | JointKind::Prismatic)
        && j.lower.is_finite()
        && j.upper.is_finite()
}

/// Joints that start outside their limits (`q0[i] != 0`) are moved to `q0` before the first step.
fn snap_into_limits(pw: &mut PhysicsWorld, joints: &[ActJoint], q0: &DVector<f64>) {
    for (i, a) in joints.iter().enumerate() {
        if q0[i] == 0.0 {
            continue;
        }
        if let Some((mb, link)) = pw.multibody_joints.get_mut(a.handle) {
            // the root (the anchor) and the degrees of freedom are only set up by a first forward
            // kinematics that reads the root's pose from its body
            mb.forward_kinematics(&pw.bodies, true);
            let Some(id) = mb.link(link).map(|l| l.assembly_id()) else {
                continue;
            };
            let mut disp = vec![0.0f32; mb.ndofs()];
            disp[id] = q0[i] as f32;
            mb.apply_displacements(&disp);
            mb.forward_kinematics(&pw.bodies, false);
            mb.update_rigid_bodies(&mut pw.bodies, true);
        }
    }
}
