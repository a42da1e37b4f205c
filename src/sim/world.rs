//! The rapier world: a fixed table, the dynamic object and the measured settings without which rapier reports
//! false slips (`docs/sim.md`, design note `rapier-findings.md`), and fingertip force sensing from the contact
//! impulses.

use super::contact::{orthonormal_vector, DomeCompliance, PatchHooks, TipContact, PATCH_TAG};
use super::conv::{
    point_from_rapier, pose_from_rapier, pose_to_rapier, vec_from_rapier, vec_to_rapier,
};
use super::object::{ObjectSpec, Part};
use crate::error::{Error, Result};
use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d::prelude::*;

/// Collision group of the table.
pub const GROUP_TABLE: Group = Group::GROUP_1;
/// Collision group of the object.
pub const GROUP_OBJECT: Group = Group::GROUP_2;
/// Collision group of the hand (its links never collide with each other).
pub const GROUP_HAND: Group = Group::GROUP_3;

/// Friction given to the table and the hand: with the `Min` combine rule a contact takes the object's mu.
pub(crate) const HIGH_FRICTION: f32 = 10.0;
/// Gravitational acceleration along world -z (m/s^2), in the world and in the controllers' gravity models.
pub(crate) const GRAVITY: f64 = 9.81;
/// Restitution of the object's contacts.
pub(crate) const OBJECT_RESTITUTION: f32 = 0.0;

/// Physics settings (the measured ones by default; the default is the fingertips fidelity's: 4 substeps of 1 PGS
/// iteration, 2 mm prediction distance, one-part objects as their part's shape, `docs/sim.md` "Speed").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicsSettings {
    /// Time step (s).
    pub dt: f64,
    /// Contact natural frequency between dynamic bodies (Hz).
    pub contact_hz: f64,
    /// Contact natural frequency against fixed bodies (Hz).
    pub static_contact_hz: f64,
    /// Contact damping ratio.
    pub damping_ratio: f64,
    /// Solver iterations (rapier's `num_solver_iterations`: substeps of the TGS solver).
    pub solver_iterations: usize,
    /// PGS iterations inside each substep (rapier's `num_internal_pgs_iterations`).
    pub pgs_iterations: usize,
    /// Distance below which the narrow phase creates (speculative) contact points (m; rapier's
    /// `normalized_prediction_distance` with `length_unit = 1`). A contact at distance d > 0 only limits the
    /// approach speed to d / dt, so it needs to exceed what bodies travel in one step, not more.
    pub prediction_distance: f64,
    /// An object of a single convex part gets that shape itself, not a compound of one part.
    pub single_part_shape: bool,
    /// How the fingertips touch ([`TipContact`]): a rigid point (the default) or the OMD dome's patch.
    pub tip_contact: TipContact,
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        PhysicsSettings {
            dt: 1e-3,
            contact_hz: 300.0,
            static_contact_hz: 600.0,
            damping_ratio: 10.0,
            solver_iterations: 4,
            pgs_iterations: 1,
            prediction_distance: 0.002,
            single_part_shape: true,
            tip_contact: TipContact::Point,
        }
    }
}

impl PhysicsSettings {
    /// The articulated hand's settings: the same 4 solver iterations per step, as 2 substeps of 2 PGS
    /// iterations. Every substep recomputes the multibody's dense mass matrix (rapier's cost driver for a
    /// 16-joint hand), so this halves it; measured: a tip pressed 0.5 deg inside the cone creeps 0.01-0.03 mm in
    /// 0.5 s (0.003-0.008 mm with 4 substeps), starts to slide 0.5 deg outside, and a J^T press reads back
    /// within 1.2 mN (`tests/it/sim.rs`); one substep of 4 PGS iterations creeps 0.12 mm (mu 0.8), too much. The
    /// fingertips fidelity's 2 mm prediction distance (rapier's 2 cm made speculative contacts for every finger
    /// link near the object: 26 % of the step time); one-part compounds kept (their own shape was not faster).
    pub fn articulated() -> PhysicsSettings {
        PhysicsSettings {
            solver_iterations: 2,
            pgs_iterations: 2,
            prediction_distance: 0.002,
            single_part_shape: false,
            ..PhysicsSettings::default()
        }
    }

    /// A reference setting of the fingertips fidelity for comparisons: 4 substeps of 1 PGS iteration (as the
    /// default), rapier's 2 cm prediction distance, one-part compounds.
    pub fn fingertips_v1() -> PhysicsSettings {
        PhysicsSettings {
            solver_iterations: 4,
            pgs_iterations: 1,
            prediction_distance: 0.02,
            single_part_shape: false,
            ..PhysicsSettings::default()
        }
    }
}

/// The contact between one finger collider and the object, as the solver saw it in the last step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactReading {
    /// Force the finger applies to the object (world, N).
    pub force: Vector3<f64>,
    /// Outward object normal at the contact (world, unit), `None` without contact.
    pub normal: Option<Vector3<f64>>,
    /// Deepest contact point on the finger collider (world), `None` without contact.
    pub point: Option<Point3<f64>>,
}

/// Table + object in a rapier world with the measured settings; the hand adds its bodies to [`World::pw`].
pub struct World {
    /// The rapier world (bodies, colliders, joints, pipelines).
    pub pw: PhysicsWorld,
    /// The table collider (fixed, top at z = 0).
    pub table: ColliderHandle,
    /// The object body.
    pub object: RigidBodyHandle,
    /// The object collider (a compound of its convex parts).
    pub object_collider: ColliderHandle,
    /// Settings in use.
    pub settings: PhysicsSettings,
    /// The patch contact's hook, with [`TipContact::Patch`].
    hooks: Option<PatchHooks>,
    /// Each fingertip collider's copies on its patch ring (`(tip, copies)`), with [`TipContact::Patch`].
    patch_copies: Vec<(ColliderHandle, Vec<ColliderHandle>)>,
    /// The domes' springs, with [`TipContact::Dome`].
    domes: Vec<DomeSpring>,
}

/// A dome's spring between a fingertip sphere's body and the body it hangs from.
struct DomeSpring {
    parent: RigidBodyHandle,
    body: RigidBodyHandle,
    /// The sphere.
    collider: ColliderHandle,
    /// The sphere's prismatic joint.
    joint: MultibodyJointHandle,
    /// The sphere's rest pose in the parent body.
    anchor: Pose,
    /// N/m.
    stiffness: f64,
}

/// Collision groups of a hand collider: touches table and object, never other hand links.
pub fn hand_groups() -> InteractionGroups {
    InteractionGroups::new(
        GROUP_HAND,
        GROUP_TABLE | GROUP_OBJECT,
        InteractionTestMode::And,
    )
}

/// The rapier shape of an object: a compound of its convex parts (object frame); with `single_part_shape`, an
/// object of one part is that part's shape placed at its pose (rapier collides a compound part by part: one
/// more level of dispatch and bounding volumes per contact pair, measured ~10 % of a fingertips step on obj2).
pub fn object_shape(object: &ObjectSpec, single_part_shape: bool) -> Result<(Pose, SharedShape)> {
    let mut shapes = object_parts(object)?;
    if single_part_shape && shapes.len() == 1 {
        return Ok(shapes.remove(0));
    }
    Ok((Pose::IDENTITY, SharedShape::compound(shapes)))
}

/// The convex parts of an object as rapier shapes with their poses (object frame).
fn object_parts(object: &ObjectSpec) -> Result<Vec<(Pose, SharedShape)>> {
    let mut shapes = Vec::new();
    for (i, part) in object.parts.iter().enumerate() {
        let s = match part {
            Part::Box { half_extents, pose } => (
                pose_to_rapier(pose),
                SharedShape::cuboid(
                    half_extents.x as f32,
                    half_extents.y as f32,
                    half_extents.z as f32,
                ),
            ),
            Part::Cylinder {
                radius,
                half_height,
                pose,
            } => {
                // parry's cylinder axis is y; ours is z.
                let to_z = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
                (
                    pose_to_rapier(&(pose * to_z)),
                    SharedShape::cylinder(*half_height as f32, *radius as f32),
                )
            }
            Part::Hull { points, .. } => {
                let pts: Vec<Vector> = points.iter().map(|p| vec_to_rapier(&p.coords)).collect();
                let hull = SharedShape::convex_hull(&pts).ok_or_else(|| {
                    Error::invalid(
                        &object.source,
                        format!("parts[{i}].points"),
                        "points spanning a convex volume",
                    )
                })?;
                (Pose::IDENTITY, hull)
            }
        };
        shapes.push(s);
    }
    Ok(shapes)
}

impl World {
    /// A world with the table and the object placed on it (at rest, its lowest point on the table top).
    pub fn new(object: &ObjectSpec, settings: PhysicsSettings) -> Result<World> {
        let mut pw = PhysicsWorld::new();
        pw.gravity = Vector::new(0.0, 0.0, -(GRAVITY as f32));
        let ip = &mut pw.integration_parameters;
        ip.dt = settings.dt as f32;
        ip.friction_model = FrictionModel::Coulomb;
        ip.contact_softness = SpringCoefficients {
            natural_frequency: settings.contact_hz as f32,
            damping_ratio: settings.damping_ratio as f32,
        };
        ip.static_contact_softness = SpringCoefficients {
            natural_frequency: settings.static_contact_hz as f32,
            damping_ratio: settings.damping_ratio as f32,
        };
        ip.contact_recycling = false;
        ip.length_unit = 1.0;
        ip.num_solver_iterations = settings.solver_iterations;
        ip.num_internal_pgs_iterations = settings.pgs_iterations;
        ip.normalized_prediction_distance = settings.prediction_distance as f32;

        let table_body =
            pw.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.02)));
        let table = pw.insert_collider(
            ColliderBuilder::cuboid(0.5, 0.5, 0.02)
                .friction(HIGH_FRICTION)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .collision_groups(InteractionGroups::new(
                    GROUP_TABLE,
                    GROUP_OBJECT | GROUP_HAND,
                    InteractionTestMode::And,
                )),
            Some(table_body),
        );
        let pose = object.world_pose();
        let (shape_pose, shape) = object_shape(object, settings.single_part_shape)?;
        let body = pw.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(pose_to_rapier(&pose))
                .can_sleep(false)
                .ccd_enabled(false),
        );
        let object_collider = pw.insert_collider(
            ColliderBuilder::new(shape)
                .position(shape_pose)
                .mass(object.mass as f32)
                .friction(object.mu as f32)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .restitution(OBJECT_RESTITUTION)
                .collision_groups(InteractionGroups::new(
                    GROUP_OBJECT,
                    GROUP_TABLE | GROUP_HAND,
                    InteractionTestMode::And,
                )),
            Some(body),
        );
        let hooks = settings
            .tip_contact
            .patch()
            .map(|patch| PatchHooks { patch });
        Ok(World {
            pw,
            table,
            object: body,
            object_collider,
            settings,
            hooks,
            patch_copies: Vec::new(),
            domes: Vec::new(),
        })
    }

    /// True pose of the object (world).
    pub fn object_pose(&self) -> Isometry3<f64> {
        pose_from_rapier(self.pw.bodies[self.object].position())
    }

    /// Adds a fingertip: a rotation-locked dynamic sphere without gravity (gravity compensated), centre
    /// `centre` (world), in the hand's collision group, taking the object's friction. Fails with the dome
    /// contact, which needs an articulated finger ([`World::make_fingertip`]).
    pub fn add_tip(
        &mut self,
        centre: &Point3<f64>,
        radius: f64,
        mass: f64,
    ) -> Result<(RigidBodyHandle, ColliderHandle)> {
        let body = self.pw.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(vec_to_rapier(&centre.coords))
                .lock_rotations()
                .gravity_scale(0.0)
                .can_sleep(false),
        );
        let collider = self.pw.insert_collider(
            ColliderBuilder::ball(radius as f32)
                .mass(mass as f32)
                .friction(HIGH_FRICTION)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .collision_groups(hand_groups()),
            Some(body),
        );
        let collider = self.make_fingertip(collider, None)?;
        Ok((body, collider))
    }

    /// Makes `collider` a fingertip of the settings' [`TipContact`] and returns the fingertip's collider. With a
    /// dome, the sphere first moves onto a body of its own on the dome's spring (`World::mount_dome`; the
    /// returned handle is the moved sphere's). With a patch (the patch and the dome), the collider becomes
    /// ring point 0 and gets `points - 1` massless copies on its body (ring points 1..), all with rapier's
    /// contact-modification hook (`src/sim/contact.rs`). A point contact leaves it as it is.
    ///
    /// `sensor_mass` (kg) is what the dome's sphere carries, where the hand model gives it (the tip link's
    /// mass, taken off its finger link; the spring critically damped for it); `None`: the settings'
    /// [`DomeCompliance::mass`].
    pub fn make_fingertip(
        &mut self,
        collider: ColliderHandle,
        sensor_mass: Option<f64>,
    ) -> Result<ColliderHandle> {
        let collider = match self.settings.tip_contact.compliance() {
            Some(dome) => {
                let dome = sensor_mass.map_or(dome, |m| dome.with_mass(m));
                self.mount_dome(collider, &dome)?
            }
            None => collider,
        };
        let Some(patch) = self.settings.tip_contact.patch() else {
            return Ok(collider);
        };
        let Some(parent) = self.pw.colliders[collider].parent() else {
            return Ok(collider);
        };
        let hooks = ActiveHooks::MODIFY_SOLVER_CONTACTS;
        let tip = &mut self.pw.colliders[collider];
        tip.set_active_hooks(tip.active_hooks() | hooks);
        tip.user_data = PATCH_TAG;
        let template = tip.clone();
        let copies = (1..patch.points.max(1))
            .map(|k| {
                let mut c = template.clone();
                c.set_mass(0.0);
                c.user_data = PATCH_TAG | k as u128;
                self.pw.insert_collider(c, Some(parent))
            })
            .collect();
        self.patch_copies.push((collider, copies));
        Ok(collider)
    }

    /// Puts a fingertip's sphere on a body of its own (mass `dome.mass`, the parent's gravity scale), placed
    /// where the collider is and hanging from the collider's body
    /// by a prismatic multibody joint: the sphere is one more link of its finger's multibody (a body not yet
    /// in one becomes its root), free to move along one axis through its centre, its rotation that of its
    /// finger. The axis follows the contact normal ([`World::step`] turns it onto the normal of the sphere's
    /// contact with the object before each step), so the sphere gives way along the normal; in the contact
    /// plane it is held rigidly. The dome's spring acts on the joint's coordinate ([`World::step`] applies
    /// `-k x` on the sphere and `+k x` on its body at the sphere's rest point, from the positions at the
    /// step's start) and its damping is the multibody's own joint damping, implicit in the mass matrix.
    ///
    /// Measured and not kept: the dome's own mass (about 2 g) on the spring. The ring's four contacts on a
    /// sphere that light do not share the normal load in rapier's solver, and the patch loses its twist: at
    /// half the patch's torsional friction a pinched cube turned up to 72 deg in 0.6 s with 2 g on the
    /// spring, 47 deg with 10 g, 0.06 deg with the sensor's 16.8 g and 0.02 deg with 30 g (hence the tip
    /// link rides on the spring, [`super::contact::DOME_MASS`]). Three free translations (the dome's shear
    /// too) lost the twist the same way at 2 g.
    ///
    /// The sphere is a massless copy of the collider; the collider itself stays on its body for its mass and
    /// touches nothing any more (no collision group). Returns the copy's handle. A rotation-locked body (the
    /// fingertips fidelity's free tips) cannot carry a multibody link: an error.
    fn mount_dome(
        &mut self,
        collider: ColliderHandle,
        dome: &DomeCompliance,
    ) -> Result<ColliderHandle> {
        let refuse = |why: &str| {
            Error::invalid(
                "fingertip contact",
                "dome",
                format!("a fingertip on an articulated finger ({why}); use the patch contact here"),
            )
        };
        let c = &self.pw.colliders[collider];
        let (Some(parent), Some(anchor)) = (c.parent(), c.position_wrt_parent().copied()) else {
            return Err(refuse("this collider has no body"));
        };
        if !(self.pw.bodies[parent].locked_axes() & LockedAxes::ROTATION_LOCKED).is_empty() {
            return Err(refuse("the free fingertip spheres do not turn"));
        }
        let pose = *c.position();
        let mut sphere = c.clone();
        self.pw.colliders[collider].set_collision_groups(InteractionGroups::none());
        sphere.set_mass(0.0);
        sphere.set_position_wrt_parent(Pose::IDENTITY);
        let m = dome.mass as f32;
        // a solid sphere's inertia, of the shape's bounding sphere (the sphere turns with its finger)
        let radius = sphere.shape().compute_local_bounding_sphere().radius;
        let inertia = 0.4 * m * radius * radius;
        let gravity_scale = self.pw.bodies[parent].gravity_scale();
        let body = self.pw.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(pose)
                .gravity_scale(gravity_scale)
                .can_sleep(false)
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    m,
                    Vector::splat(inertia),
                )),
        );
        let handle = self.pw.insert_collider(sphere, Some(body));
        let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_PRISMATIC_AXES)
            .local_frame1(anchor)
            .local_frame2(Pose::IDENTITY)
            .contacts_enabled(false);
        let joint = self
            .pw
            .insert_multibody_joint(parent, body, joint)
            .ok_or_else(|| refuse("rapier refused the sphere's joint"))?;
        if let Some((mb, link)) = self.pw.multibody_joints.get_mut(joint) {
            if let Some(id) = mb.link(link).map(|l| l.assembly_id()) {
                mb.damping_mut()[id] = dome.damping as f32;
            }
        }
        self.domes.push(DomeSpring {
            parent,
            body,
            collider: handle,
            joint,
            anchor,
            stiffness: dome.stiffness,
        });
        Ok(handle)
    }

    /// Readies each dome for the next step: its joint's axis turned onto the normal of its sphere's contact
    /// with the object (kept while out of contact), and its spring force set, `-k x` on the sphere's body (its
    /// forces reset first) and `+k x` on its parent at the sphere's rest point, `x` the sphere's offset from
    /// that point. The parent's forces are its driver's to reset every step (`ArticulatedRig::apply_torques`
    /// does).
    fn ready_domes(&mut self) {
        for i in 0..self.domes.len() {
            let normal = self.contact(self.domes[i].collider).normal;
            let d = &self.domes[i];
            let parent = *self.pw.bodies[d.parent].position();
            if let Some(n) = normal {
                // the axis in the joint's rest frame (the anchor's)
                let n_rest = (parent.rotation * d.anchor.rotation).inverse() * vec_to_rapier(&n);
                let turn = Rotation::from_rotation_arc(Vector::X, n_rest.normalize());
                if let Some((mb, link)) = self.pw.multibody_joints.get_mut(d.joint) {
                    if let Some(l) = mb.link_mut(link) {
                        l.joint.data.local_frame1 =
                            Pose::from_parts(d.anchor.translation, d.anchor.rotation * turn);
                        l.joint.data.local_frame2 = Pose::from_parts(Vector::ZERO, turn);
                    }
                }
            }
            let rest = (parent * d.anchor).translation;
            let x = self.pw.bodies[d.body].translation() - rest;
            let f = -x * d.stiffness as f32;
            let b = &mut self.pw.bodies[d.body];
            b.reset_forces(false);
            b.add_force(f, false);
            self.pw.bodies[d.parent].add_force_at_point(-f, rest, false);
        }
    }

    /// The colliders a fingertip touches with: itself, and its patch ring's copies.
    fn fingertip_colliders(
        &self,
        collider: ColliderHandle,
    ) -> impl Iterator<Item = ColliderHandle> + '_ {
        let copies = self
            .patch_copies
            .iter()
            .find(|(tip, _)| *tip == collider)
            .map(|(_, c)| c.as_slice())
            .unwrap_or(&[]);
        std::iter::once(collider).chain(copies.iter().copied())
    }

    /// Advances one time step (the domes' springs set first).
    pub fn step(&mut self) {
        self.ready_domes();
        match &self.hooks {
            Some(hooks) => self.pw.step_with_events(hooks, &()),
            None => self.pw.step(),
        }
    }

    /// The contact between a hand collider and the object in the last step: force the hand collider applies to
    /// the object (from the solver impulses / dt), outward object normal, deepest point on the hand collider.
    /// A fingertip's patch copies ([`World::make_fingertip`]) count as the fingertip: their forces add up, and
    /// their points are the sphere's own (the hook moves only the solver's copy of them).
    pub fn contact(&self, hand_collider: ColliderHandle) -> ContactReading {
        let mut out = ContactReading {
            force: Vector3::zeros(),
            normal: None,
            point: None,
        };
        let inv_dt = 1.0 / self.settings.dt;
        let mut deepest = f32::INFINITY;
        let mut n_sum = Vector3::zeros();
        for collider in self.fingertip_colliders(hand_collider) {
            let Some(pair) = self
                .pw
                .narrow_phase
                .contact_pair(collider, self.object_collider)
            else {
                continue;
            };
            let hand_is_1 = pair.collider1 == collider;
            for m in pair.solver_manifolds() {
                let n = m.data.normal; // world, out of collider1
                                       // The solver's basis: force direction on body 1 d = -n, t1 = d.orthonormal_vector(), t2 = d x t1.
                let d = -n;
                let t1 = orthonormal_vector(d);
                let t2 = d.cross(t1);
                for c in &m.points {
                    let j = d * c.data.impulse
                        + t1 * c.data.tangent_impulse.x
                        + t2 * c.data.tangent_impulse.y;
                    // j is the impulse on collider1's body; the object gets -j if the hand is collider1.
                    let on_object = if hand_is_1 { -j } else { j };
                    out.force += vec_from_rapier(on_object) * inv_dt;
                    if c.dist < deepest && c.data.impulse > 0.0 {
                        deepest = c.dist;
                        let local = if hand_is_1 { c.local_p1 } else { c.local_p2 };
                        let coll = &self.pw.colliders[collider];
                        out.point = Some(point_from_rapier(coll.position().transform_point(local)));
                    }
                }
                if m.points.iter().any(|c| c.data.impulse > 0.0) {
                    n_sum += vec_from_rapier(if hand_is_1 { -n } else { n });
                }
            }
        }
        out.normal = n_sum.try_normalize(1e-9);
        out
    }
}
