//! The simulated hand: [`SimHand`] implements [`Hand`] on the rapier world (`docs/sim.md`).
//!
//! Fidelity `fingertips`: each fingertip is a rotation-locked dynamic sphere (the hand's tip radius) driven by
//! Cartesian forces; the palm is carried by a virtual arm. The kinematics still come from the URDF model: the
//! pre-grasp and the encoder readings use its IK (joint values follow the tips at 100 Hz), joint targets are
//! mapped to tip targets by its FK and joint torques to tip forces by `f = (J J^T)^-1 J tau`.

use super::articulated::ArticulatedRig;
use super::conv::{point_from_rapier, vec_from_rapier, vec_to_rapier};
use super::noise::Noise;
use super::object::{mid_range, ObjectSpec};
use super::world::{PhysicsSettings, World};
use crate::error::{Error, Result};
use crate::hand::{Command, Hand, HandLayout, HandModel, HandSensors, Observation};
use nalgebra::{
    DVector, Isometry3, Matrix3, Matrix3xX, Point3, Rotation3, Translation3, UnitQuaternion,
    Vector3,
};
use rapier3d::prelude::*;

/// How the hand is simulated. The articulated hand is the default; the fingertips fidelity is for fast sweeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Fidelity {
    /// The hand as rapier multibodies from the URDF, one per finger (`docs/sim.md`).
    #[default]
    Articulated,
    /// Rotation-locked fingertip spheres driven by Cartesian forces.
    Fingertips,
}

impl std::str::FromStr for Fidelity {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "articulated" => Ok(Fidelity::Articulated),
            "fingertips" => Ok(Fidelity::Fingertips),
            _ => Err(Error::invalid_found(
                "--fidelity",
                "fidelity",
                "articulated or fingertips",
                s,
            )),
        }
    }
}

impl Fidelity {
    /// Its name on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Fidelity::Articulated => "articulated",
            Fidelity::Fingertips => "fingertips",
        }
    }
}

/// Sensor and controller settings of the simulated hand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Physics settings (dt is the control period too).
    pub physics: PhysicsSettings,
    /// Force sensor noise, standard deviation per axis (N).
    pub force_noise: f64,
    /// Touch threshold on the measured force magnitude (N).
    pub touch_threshold: f64,
    /// Encoder noise, standard deviation (rad).
    pub encoder_noise: f64,
    /// Fingertip position noise, standard deviation per axis (m) (the encoders' effect through FK).
    pub tip_noise: f64,
    /// Marker tracker rate (Hz).
    pub marker_rate: f64,
    /// Marker position noise, standard deviation per axis (m).
    pub marker_position_noise: f64,
    /// Marker rotation noise, standard deviation per axis (rad).
    pub marker_rotation_noise: f64,
    /// Cartesian stiffness of the tip position controller (N/m), both fidelities (articulated: through `J^T`).
    pub tip_stiffness: f64,
    /// Cartesian damping of the tip position controller (N s/m), both fidelities (articulated: through `J^T`).
    pub tip_damping: f64,
    /// Damping of a free tip (joint friction seen at the tip, N s/m).
    pub tip_free_damping: f64,
    /// Effective mass of a finger at its tip (kg).
    pub tip_mass: f64,
    /// Largest arm speed (m/s).
    pub arm_speed: f64,
    /// Grasp force toward the centre held after the pre-grasp (N per finger).
    pub hold_force: f64,
    /// Joint position controller stiffness, articulated fidelity, for `joint_targets` (tip targets use
    /// `tip_stiffness`) (N m/rad). 10 N m/rad gives a tip stiffness
    /// of the order of the fingertips fidelity's Cartesian 1000 N/m at the finger's ~0.1 m reach (5 N m/rad let
    /// a lifted obj1 sag 1.3 mm in the grasp; 10: 0.7 mm).
    pub joint_stiffness: f64,
    /// Joint position controller damping, articulated fidelity, for `joint_targets` (N m s/rad).
    pub joint_damping: f64,
    /// Joint damping without joint targets (force control, or tip targets), articulated fidelity (N m s/rad).
    pub joint_free_damping: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            physics: PhysicsSettings::default(),
            force_noise: 0.01,
            touch_threshold: 0.1,
            encoder_noise: 2e-4,
            tip_noise: 5e-5,
            marker_rate: 30.0,
            marker_position_noise: 5e-4,
            marker_rotation_noise: 0.5f64.to_radians(),
            tip_stiffness: 1000.0,
            tip_damping: 8.0,
            tip_free_damping: 0.2,
            tip_mass: 0.03,
            arm_speed: 0.05,
            hold_force: 1.0,
            joint_stiffness: 10.0,
            joint_damping: 0.1,
            joint_free_damping: 0.005,
        }
    }
}

impl SimConfig {
    /// The default settings of a fidelity: [`SimConfig::default`], with [`PhysicsSettings::articulated`] for the
    /// articulated hand.
    pub fn for_fidelity(fidelity: Fidelity) -> SimConfig {
        match fidelity {
            Fidelity::Fingertips => SimConfig::default(),
            Fidelity::Articulated => SimConfig {
                physics: PhysicsSettings::articulated(),
                ..SimConfig::default()
            },
        }
    }
}

/// How far above the pre-grasp pose the articulated hand starts at least (m): it preshapes there, then descends.
const PRESHAPE_RAISE: f64 = 0.05;
/// Clearance kept between the articulated hand and the object's top while it preshapes (m).
const PRESHAPE_CLEARANCE: f64 = 0.01;
/// Gap between tip and grasp point of the articulated hand's approach (m): it descends with its tips this far
/// out (the links above a tip curl inward, over the object), then closes.
const APPROACH_GAP: f64 = 0.02;

/// Lowest point (world z) of any hand collider for joints `q` with the palm at `palm`, by bounding spheres.
fn lowest_hand_point(model: &HandModel, palm: &Isometry3<f64>, q: &DVector<f64>) -> f64 {
    use crate::hand::model::Shape;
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
/// the pre-grasp joints; a finger that cannot reach it keeps its pre-grasp joints).
fn approach_q(
    model: &HandModel,
    object: &ObjectSpec,
    palm_obj: &Isometry3<f64>,
    q_pre: &DVector<f64>,
) -> Result<DVector<f64>> {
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
    Ok(q)
}

struct Tip {
    body: RigidBodyHandle,
    collider: ColliderHandle,
}

/// The simulated hand + table + object. Implements [`Hand`]; ground truth is on this type only.
pub struct SimHand {
    model: HandModel,
    object: ObjectSpec,
    fidelity: Fidelity,
    cfg: SimConfig,
    world: World,
    layout: HandLayout,
    tips: Vec<Tip>,
    rig: Option<ArticulatedRig>,
    /// Joint position targets resolved from the command (articulated).
    q_targets: Option<DVector<f64>>,
    /// Tip-centre goals of the articulated hand's tip position control (palm frame): the forward kinematics of
    /// the IK solution of the command's `tip_targets` (`None`: no tip targets, joint position control if any).
    tip_goals: Option<Vec<Point3<f64>>>,
    /// Extra joint torques from the command.
    extra_tau: DVector<f64>,
    /// Palm pose in the world at arm height 0.
    palm0: Isometry3<f64>,
    arm: f64,
    arm_target: f64,
    step: u64,
    noise: Noise,
    cmd: Command,
    /// Tip targets (palm frame) resolved from the command.
    targets: Option<Vec<Point3<f64>>>,
    /// Per finger, the vector from the contact point to the tip-sphere centre (palm frame, noise-free), as last
    /// sensed while touching (zero before the first touch): turns contact-point targets into centre targets,
    /// and a free finger reports its contact point with it, so that a finger whose touch flag drops for a
    /// moment is neither commanded a tip radius into the object nor seen to jump (docs/sim.md).
    held_offsets: Vec<Vector3<f64>>,
    /// Tip forces (palm frame) resolved from the command.
    forces: Vec<Vector3<f64>>,
    q: DVector<f64>,
    qd: DVector<f64>,
    true_forces: Vec<Vector3<f64>>,
    normals: Vec<Option<Vector3<f64>>>,
    obs: Observation,
    q_pre: DVector<f64>,
    /// Joints the closing starts from: the pre-grasp ones, or the wider approach preshape (articulated).
    q_approach: DVector<f64>,
    /// Height above the pre-grasp pose the articulated hand starts and preshapes at (m).
    raise: f64,
    /// Where an outside hand moves the object next (world), if one holds it (a teacher's).
    object_held: Option<Isometry3<f64>>,
    /// External forces on the fingertips (world, N), e.g. a teacher's hand guiding the fingers.
    tip_external: Option<Vec<Vector3<f64>>>,
}

/// Palm axes in the object frame for the pre-grasp: palm z (fingers) along object x (toward the finger side),
/// palm y along object y, palm x (the palm's normal) down.
fn palm_rotation_in_object() -> UnitQuaternion<f64> {
    let m = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// Smallest clearance (m, negative when penetrating) between the object and the hand's collision shapes other
/// than the fingertip links' for joints `q`, the palm at `palm` (object frame); shapes sampled at points with
/// their radius (cylinders and capsules along their axes, boxes at their corners and centre).
fn link_clearance(
    model: &HandModel,
    object: &ObjectSpec,
    palm: &Isometry3<f64>,
    q: &DVector<f64>,
) -> f64 {
    use crate::hand::model::Shape;
    let poses = model.fk(q);
    let mut clear = f64::INFINITY;
    for (l, link) in model.tree.links.iter().enumerate() {
        if model.fingers.iter().any(|f| f.tip_link == l) {
            continue;
        }
        for g in &link.collisions {
            let pose = palm * poses[l] * g.origin;
            let mut pts: Vec<(Point3<f64>, f64)> = Vec::new();
            match &g.shape {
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
            for (p, r) in pts {
                clear = clear.min(object.signed_distance(&p).0 - r);
            }
        }
    }
    clear
}

/// Finds where the palm must be (object frame) so that IK reaches every pre-grasp point, and the joint values.
/// With `clear_links` (the articulated hand, whose finger links collide), a placement whose links other than
/// the tips stay clear of the object with the tips at the grasp points (up to 5 mm of clearance counts) is
/// preferred to a smaller IK error.
fn plan_pregrasp(
    model: &HandModel,
    object: &ObjectSpec,
    gap: f64,
    clear_links: bool,
) -> Result<(Isometry3<f64>, DVector<f64>)> {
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
    let mut best: Option<(f64, Isometry3<f64>, DVector<f64>, f64)> = None;
    let opts = crate::hand::IkOptions {
        restarts: false,
        max_iterations: 60,
        ..Default::default()
    };
    for ix in 0..10 {
        for iz in 0..12 {
            let p = Vector3::new(0.03 + 0.01 * ix as f64, 0.0, 0.02 + 0.01 * iz as f64);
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
            let clearance = if clear_links && err <= 0.004 {
                // the links with the tips on the grasp points (where the closing ends)
                let mut qc = q.clone();
                for k in 0..4 {
                    let u = (object.grasp_points[k] - c).normalize();
                    let target = palm.inverse_transform_point(&(object.grasp_points[k] + u * r));
                    qc = model.ik_finger_with(k, &target, &qc, &opts)?.q;
                }
                link_clearance(model, object, &palm, &qc).min(0.005)
            } else {
                0.0
            };
            let better = match &best {
                None => true,
                Some(b) if clear_links => (err > 0.004, -clearance, err) < (b.0 > 0.004, -b.3, b.0),
                Some(b) => err < b.0,
            };
            if better {
                best = Some((err, palm, q, clearance));
            }
        }
    }
    let (err, palm, mut q, _) =
        best.ok_or_else(|| Error::failed("pre-grasp: no palm placement tried"))?;
    // polish with restarts
    let mut total = 0.0;
    for k in 0..4 {
        let u = (object.grasp_points[k] - c).normalize();
        let target = palm.inverse_transform_point(&(object.grasp_points[k] + u * (r + gap)));
        let res = model.ik_finger(k, &target, &q)?;
        total += res.error;
        q = res.q;
    }
    if total.min(err) > 0.004 {
        return Err(Error::failed(format!(
            "pre-grasp: the hand cannot reach the grasp points of {} (IK error {:.1} mm)",
            object.name,
            total * 1e3
        )));
    }
    Ok((palm, q))
}

impl SimHand {
    /// The Allegro hand (embedded model) with `object` on the table, the fidelity's default settings
    /// ([`SimConfig::for_fidelity`]).
    pub fn new(object: ObjectSpec, fidelity: Fidelity, seed: u64) -> Result<SimHand> {
        SimHand::with_model(
            HandModel::allegro()?,
            object,
            fidelity,
            seed,
            SimConfig::for_fidelity(fidelity),
        )
    }

    /// Any hand model, any settings. The hand starts open above the object at the pre-grasp pose.
    pub fn with_model(
        model: HandModel,
        object: ObjectSpec,
        fidelity: Fidelity,
        seed: u64,
        cfg: SimConfig,
    ) -> Result<SimHand> {
        let mut world = World::new(&object, cfg.physics)?;
        let (palm_obj, q_pre) =
            plan_pregrasp(&model, &object, 0.008, fidelity == Fidelity::Articulated)?;
        let palm0 = object.world_pose() * palm_obj;
        let tip_pos = model.tip_positions(&q_pre);
        let mut tips = Vec::new();
        let mut rig = None;
        let mut q_approach = q_pre.clone();
        let mut raise = 0.0;
        if fidelity == Fidelity::Articulated {
            q_approach = approach_q(&model, &object, &palm_obj, &q_pre)?;
            // start high enough that no link reaches the object's top while preshaping (joint targets ramp
            // linearly from 0 to the approach preshape)
            let top = world.pw.colliders[world.object_collider]
                .compute_aabb()
                .maxs
                .z as f64;
            let n = model.dof();
            let low = (0..=20)
                .map(|i| {
                    let q = &q_approach * (i as f64 / 20.0);
                    lowest_hand_point(&model, &palm0, &q)
                })
                .fold(
                    lowest_hand_point(&model, &palm0, &DVector::zeros(n)),
                    f64::min,
                );
            raise = PRESHAPE_RAISE.max(top + PRESHAPE_CLEARANCE - low);
            let raised = Translation3::new(0.0, 0.0, raise) * palm0;
            rig = Some(ArticulatedRig::build(&mut world, &model, &raised)?);
        }
        for p in tip_pos.iter().filter(|_| rig.is_none()) {
            let w = palm0 * p;
            let (body, collider) = world.add_tip(&w, model.tip_radius, cfg.tip_mass);
            tips.push(Tip { body, collider });
        }
        let layout = model.layout(cfg.physics.dt);
        let n = model.dof();
        let nf = model.fingers.len();
        let obs = Observation {
            t: 0.0,
            q: q_pre.clone(),
            qd: DVector::zeros(n),
            tips: tip_pos.clone(),
            forces: vec![Vector3::zeros(); nf],
            touch: vec![false; nf],
            marker: None,
        };
        let mut hand = SimHand {
            model,
            object,
            fidelity,
            cfg,
            world,
            layout,
            tips,
            rig,
            q_targets: None,
            tip_goals: None,
            extra_tau: DVector::zeros(n),
            palm0,
            arm: 0.0,
            arm_target: 0.0,
            step: 0,
            noise: Noise::new(seed),
            cmd: Command::default(),
            targets: Some(tip_pos),
            held_offsets: vec![Vector3::zeros(); nf],
            forces: vec![Vector3::zeros(); nf],
            q: q_pre.clone(),
            qd: DVector::zeros(n),
            true_forces: vec![Vector3::zeros(); nf],
            normals: vec![None; nf],
            obs,
            q_pre,
            q_approach,
            raise,
            object_held: None,
            tip_external: None,
        };
        hand.cmd.gravity_compensation = true;
        if hand.rig.is_some() {
            hand.arm = hand.raise;
            hand.arm_target = hand.raise;
            hand.targets = None;
            hand.q = DVector::zeros(n);
        } else {
            hand.cmd.tip_targets = hand.targets.clone();
        }
        hand.sense();
        Ok(hand)
    }

    /// Pre-grasp: from the open pose (tips 8 mm outside the grasp points, along the direction from the
    /// grasp-point centre) closes each finger toward that centre until it touches, then holds every finger
    /// with [`SimConfig::hold_force`] toward the centre of the tips (position targets at the contacts).
    /// Fails if a finger has not touched after 1.5 s.
    pub fn pregrasp(&mut self) -> Result<()> {
        self.pregrasp_with(|_| Ok(()))
    }

    /// [`SimHand::pregrasp`], calling `each_step` after every simulated step (e.g. to log it).
    pub fn pregrasp_with<F>(&mut self, mut each_step: F) -> Result<()>
    where
        F: FnMut(&SimHand) -> Result<()>,
    {
        let nf = self.model.fingers.len();
        if self.rig.is_some() {
            // preshape above the object (joint targets ramped over 0.3 s, then 0.1 s to settle), descend to the
            // pre-grasp pose (at the arm's speed, then 0.3 s to settle)
            let ramp = 300;
            let descend = (self.raise / self.cfg.arm_speed / self.layout.dt).ceil() as usize + 300;
            for i in 1..=(ramp + 100 + descend) {
                let s = (i as f64 / ramp as f64).min(1.0);
                self.command_centres(&Command {
                    joint_targets: Some(&self.q_approach * s),
                    arm_height: Some(if i > ramp + 100 { 0.0 } else { self.raise }),
                    gravity_compensation: true,
                    ..Default::default()
                })?;
                self.advance()?;
                each_step(self)?;
            }
        }
        let start: Vec<Point3<f64>> = self.model.tip_positions(&self.q_approach);
        let centre = mid_range(&start);
        let dirs: Vec<Vector3<f64>> = start.iter().map(|p| (centre - p).normalize()).collect();
        let mut touched: Vec<Option<Point3<f64>>> = vec![None; nf];
        let speed = 0.03;
        let close_force = 0.3;
        let t0 = self.obs.t;
        loop {
            let t = self.obs.t - t0;
            if touched.iter().all(|x| x.is_some()) {
                break;
            }
            if t > 1.5 {
                let missing: Vec<&str> = (0..nf)
                    .filter(|k| touched[*k].is_none())
                    .map(|k| self.layout.fingers[k].as_str())
                    .collect();
                return Err(Error::failed(format!(
                    "pre-grasp of {}: no touch after 1.5 s for {}",
                    self.object.name,
                    missing.join(", ")
                )));
            }
            let mut targets = Vec::with_capacity(nf);
            let mut forces = Vec::with_capacity(nf);
            for k in 0..nf {
                if touched[k].is_none() && self.obs.touch[k] {
                    touched[k] = Some(self.true_tip_centres()[k]);
                }
                match touched[k] {
                    Some(p) => {
                        targets.push(p);
                        forces.push(dirs[k] * close_force);
                    }
                    None => {
                        targets.push(start[k] + dirs[k] * (speed * t).min(0.03));
                        forces.push(Vector3::zeros());
                    }
                }
            }
            self.command_centres(&Command {
                tip_targets: Some(targets),
                tip_forces: Some(forces),
                gravity_compensation: true,
                ..Default::default()
            })?;
            self.advance()?;
            each_step(self)?;
        }
        // settle and ramp the grasp force up
        let ramp = 100;
        for i in 0..=ramp {
            let tips = self.true_tip_centres();
            let c = mid_range(&tips);
            let f = self.cfg.hold_force * i as f64 / ramp as f64;
            let forces = tips
                .iter()
                .map(|p| (c - p).normalize() * f.max(close_force))
                .collect();
            let targets = touched
                .iter()
                .map(|p| p.unwrap_or(Point3::origin()))
                .collect();
            self.command_centres(&Command {
                tip_targets: Some(targets),
                tip_forces: Some(forces),
                gravity_compensation: true,
                ..Default::default()
            })?;
            self.advance()?;
            each_step(self)?;
        }
        Ok(())
    }

    /// Joint values of the planned pre-grasp (open, 8 mm outside the grasp points).
    pub fn pregrasp_q(&self) -> &DVector<f64> {
        &self.q_pre
    }

    /// The hand model in use.
    pub fn model(&self) -> &HandModel {
        &self.model
    }

    /// The object on the table.
    pub fn object(&self) -> &ObjectSpec {
        &self.object
    }

    /// The fidelity.
    pub fn fidelity(&self) -> Fidelity {
        self.fidelity
    }

    /// The settings.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// Palm pose in the world now.
    pub fn palm_pose(&self) -> Isometry3<f64> {
        match &self.rig {
            Some(r) => r.palm_pose(&self.world),
            None => Translation3::new(0.0, 0.0, self.arm) * self.palm0,
        }
    }

    fn tip_centres_world(&self) -> Vec<Point3<f64>> {
        match &self.rig {
            Some(r) => r.tip_centres(&self.world, &self.model),
            None => self
                .tips
                .iter()
                .map(|t| point_from_rapier(self.world.pw.bodies[t.body].translation()))
                .collect(),
        }
    }

    fn tip_collider(&self, k: usize) -> ColliderHandle {
        match &self.rig {
            Some(r) => r.tip_colliders[k],
            None => self.tips[k].collider,
        }
    }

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

    /// Ground truth: fingertip sphere centres (palm frame).
    pub fn true_tip_centres(&self) -> Vec<Point3<f64>> {
        let inv = self.palm_pose().inverse();
        self.tip_centres_world().iter().map(|p| inv * p).collect()
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.obs.t
    }

    /// The rapier world (read only), e.g. for tests.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Holds the object from outside the hand and moves it to `pose` (world) over the next step, until changed;
    /// `None` lets it go (it is dynamic again, at rest). The object is then kinematic: an infinitely stiff
    /// teacher's grip, which contacts cannot push (a teacher's hand in a kinesthetic demonstration, `hx record`).
    pub fn hold_object(&mut self, pose: Option<Isometry3<f64>>) -> Result<()> {
        if let Some(p) = &pose {
            let v = p.translation.vector;
            let q = p.rotation.coords;
            crate::error::check_finite(
                "held object",
                "pose",
                &[v.x, v.y, v.z, q.x, q.y, q.z, q.w],
            )?;
        }
        let body = &mut self.world.pw.bodies[self.world.object];
        match (&pose, self.object_held.is_some()) {
            (Some(_), false) => body.set_body_type(RigidBodyType::KinematicPositionBased, true),
            (None, true) => {
                body.set_body_type(RigidBodyType::Dynamic, true);
                body.set_linvel(Default::default(), true);
                body.set_angvel(Default::default(), true);
            }
            _ => {}
        }
        self.object_held = pose;
        Ok(())
    }

    /// Applies external forces to the fingertips (world, N, one per finger; at the tip-sphere centre) from the
    /// next step on, until changed; `None` removes them. This is a teacher's hand guiding the fingers in a
    /// kinesthetic demonstration (`hx record`): not an actuator, the hand's sensors and commands are unchanged.
    pub fn set_tip_external_forces(&mut self, forces: Option<Vec<Vector3<f64>>>) -> Result<()> {
        if let Some(f) = &forces {
            check_len(
                "tip external forces",
                "forces",
                f.len(),
                self.model.fingers.len(),
            )?;
            for (k, v) in f.iter().enumerate() {
                crate::error::check_finite(
                    "tip external forces",
                    &format!("forces[{k}]"),
                    v.as_slice(),
                )?;
            }
        }
        self.tip_external = forces;
        Ok(())
    }

    /// Ground truth, articulated fidelity: where each finger's base is relative to the palm (world, m). The
    /// fingers are multibodies of their own, each on an arm of its own driven like the palm's (`docs/sim.md`):
    /// zero for a rigid hand, a few um under grasp loads. Empty for the fingertips fidelity.
    pub fn finger_base_offsets(&self) -> Vec<Vector3<f64>> {
        match &self.rig {
            Some(r) => r.base_offsets(&self.world),
            None => Vec::new(),
        }
    }

    /// Ground truth: fingertip sphere centres and velocities (world).
    pub fn true_tip_states_world(&self) -> Vec<(Point3<f64>, Vector3<f64>)> {
        let centres = self.tip_centres_world();
        let vel: Vec<Vector3<f64>> = match &self.rig {
            Some(r) => r.tip_velocities(&self.world, &self.model),
            None => self
                .tips
                .iter()
                .map(|t| vec_from_rapier(self.world.pw.bodies[t.body].linvel()))
                .collect(),
        };
        centres.into_iter().zip(vel).collect()
    }

    fn resolve_command(&mut self) -> Result<()> {
        let nf = self.model.fingers.len();
        let n = self.model.dof();
        let c = &self.cmd;
        let mut forces = vec![Vector3::zeros(); nf];
        if let Some(f) = &c.tip_forces {
            check_len("command", "tip_forces", f.len(), nf)?;
            for (k, v) in f.iter().enumerate() {
                crate::error::check_finite("command", &format!("tip_forces[{k}]"), v.as_slice())?;
                forces[k] += v;
            }
        }
        let mut extra_tau = DVector::zeros(n);
        if let (Some(tau), true) = (&c.joint_torques, self.rig.is_some()) {
            check_len("command", "joint_torques", tau.len(), n)?;
            crate::error::check_finite("command", "joint_torques", tau.as_slice())?;
            extra_tau = tau.clone();
        } else if let Some(tau) = &c.joint_torques {
            check_len("command", "joint_torques", tau.len(), n)?;
            crate::error::check_finite("command", "joint_torques", tau.as_slice())?;
            // f = (J J^T)^-1 J tau: the tip force whose J^T image is closest to tau.
            let poses = self.model.fk(&self.q);
            let mut j = Matrix3xX::zeros(n);
            for (k, f) in forces.iter_mut().enumerate() {
                self.model.tip_jacobian_into(&poses, k, &mut j);
                let jjt = &j * j.transpose() + Matrix3::identity() * 1e-9;
                if let Some(inv) = jjt.try_inverse() {
                    *f += inv * (&j * tau);
                }
            }
        }
        let mut targets = None;
        let mut q_targets = None;
        let mut tip_goals = None;
        if let Some(qt) = &c.joint_targets {
            check_len("command", "joint_targets", qt.len(), n)?;
            crate::error::check_finite("command", "joint_targets", qt.as_slice())?;
            targets = Some(self.model.tip_positions(qt));
            q_targets = Some(qt.clone());
        }
        if let Some(t) = &c.tip_targets {
            check_len("command", "tip_targets", t.len(), nf)?;
            for (k, p) in t.iter().enumerate() {
                crate::error::check_finite(
                    "command",
                    &format!("tip_targets[{k}]"),
                    p.coords.as_slice(),
                )?;
            }
            targets = Some(t.clone());
            if self.rig.is_some() {
                // per-finger IK, warm-started from the current joint values
                let opts = crate::hand::IkOptions {
                    restarts: false,
                    max_iterations: 30,
                    ..Default::default()
                };
                let mut q = q_targets.unwrap_or_else(|| self.q.clone());
                for (k, p) in t.iter().enumerate() {
                    q = self.model.ik_finger_with(k, p, &q, &opts)?.q;
                }
                tip_goals = Some(self.model.tip_positions(&q));
                q_targets = Some(q);
            }
        }
        if let Some(h) = c.arm_height {
            crate::error::check_finite("command", "arm_height", &[h])?;
            self.arm_target = h;
        }
        self.forces = forces;
        self.targets = targets;
        self.q_targets = q_targets;
        self.tip_goals = tip_goals;
        self.extra_tau = extra_tau;
        Ok(())
    }

    fn apply_actuation(&mut self) {
        let dt = self.cfg.physics.dt;
        if let Some(p) = &self.object_held {
            self.world.pw.bodies[self.world.object]
                .set_next_kinematic_position(super::conv::pose_to_rapier(p));
        }
        // the arm: rate-limited toward its target
        let da =
            (self.arm_target - self.arm).clamp(-self.cfg.arm_speed * dt, self.cfg.arm_speed * dt);
        let arm_v = da / dt;
        self.arm += da;
        if self.rig.is_some() {
            self.actuate_articulated();
            return;
        }
        let palm = self.palm_pose();
        let rot = palm.rotation;
        let g = Vector3::new(0.0, 0.0, -9.81);
        for (k, tip) in self.tips.iter().enumerate() {
            let body = &self.world.pw.bodies[tip.body];
            let p = point_from_rapier(body.translation());
            let v = vec_from_rapier(body.linvel());
            let v_rel = v - Vector3::new(0.0, 0.0, arm_v);
            let mut f = rot * self.forces[k];
            match &self.targets {
                Some(t) => {
                    f += (palm * t[k] - p) * self.cfg.tip_stiffness - v_rel * self.cfg.tip_damping;
                }
                None => f -= v_rel * self.cfg.tip_free_damping,
            }
            if !self.cmd.gravity_compensation {
                f += g * self.cfg.tip_mass;
            }
            if let Some(ext) = &self.tip_external {
                f += ext[k];
            }
            let body = &mut self.world.pw.bodies[tip.body];
            body.reset_forces(false);
            body.add_force(vec_to_rapier(&f), false);
        }
    }

    fn actuate_articulated(&mut self) {
        let Some(rig) = &self.rig else { return };
        let n = self.model.dof();
        rig.set_arm(&mut self.world, self.arm - self.raise);
        // tip targets: Cartesian impedance (below), the joint motors as without targets (their free damping);
        // joint targets alone: the joint motors' PD
        let motor_targets = match &self.tip_goals {
            Some(_) => None,
            None => self.q_targets.as_ref(),
        };
        rig.set_motors(
            &mut self.world,
            motor_targets,
            self.cfg.joint_stiffness,
            self.cfg.joint_damping,
            self.cfg.joint_free_damping,
        );
        let palm = self.palm_pose();
        let mut tau = self.extra_tau.clone();
        if self.cmd.gravity_compensation {
            let g = palm.rotation.inverse() * Vector3::new(0.0, 0.0, -9.81);
            tau += self.model.gravity_torques(&self.q, &g);
        }
        let poses = self.model.fk(&self.q);
        let mut j = nalgebra::Matrix6xX::zeros(n);
        if let Some(goals) = &self.tip_goals {
            // the fingertips fidelity's Cartesian impedance at the tip centre, J^T (K (x(q_t) - x(q)) - D v):
            // the same tip force for the same position error whatever the finger's posture (a joint-space PD
            // is, at the tip, k (J J^T)^-1: anisotropic, and a target moved along the surface pulled the tip off it)
            let centres = self.model.tip_positions_from_poses(&poses);
            for (k, (g, c)) in goals.iter().zip(&centres).enumerate() {
                self.model.jacobian_at_palm_point_into(
                    &poses,
                    self.model.fingers[k].tip_link,
                    c,
                    &mut j,
                );
                let jv = j.fixed_rows::<3>(0);
                // the tip centre's velocity relative to the palm
                let v = jv * &self.qd;
                let f = (g - c) * self.cfg.tip_stiffness - v * self.cfg.tip_damping;
                tau += jv.transpose() * f;
            }
        }
        for (k, f) in self.forces.iter().enumerate() {
            if f.norm() == 0.0 {
                continue;
            }
            // J^T f with the Jacobian at the contact point (the tip centre when not in contact)
            let point = self.obs.tips[k];
            self.model.jacobian_at_palm_point_into(
                &poses,
                self.model.fingers[k].tip_link,
                &point,
                &mut j,
            );
            tau += j.fixed_rows::<3>(0).transpose() * f;
        }
        if let Some(ext) = &self.tip_external {
            // an external force at a tip-sphere centre acts on the joints through J^T
            let centres = rig.tip_centres(&self.world, &self.model);
            let inv = palm.inverse();
            for (k, f) in ext.iter().enumerate() {
                self.model.jacobian_at_palm_point_into(
                    &poses,
                    self.model.fingers[k].tip_link,
                    &(inv * centres[k]),
                    &mut j,
                );
                tau += j.fixed_rows::<3>(0).transpose() * (inv.rotation * f);
            }
        }
        rig.apply_torques(&mut self.world, &tau);
    }

    fn sense(&mut self) {
        let dt = self.cfg.physics.dt;
        let palm = self.palm_pose();
        let inv = palm.inverse();
        let nf = self.model.fingers.len();
        let r = self.model.tip_radius;
        let centres_world = self.tip_centres_world();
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
            let mut p = centres_world[k];
            if let (true, Some(n)) = (touching, c.normal) {
                p -= n * r;
                self.held_offsets[k] = inv.rotation * (n * r);
            } else {
                // a finger out of touch reports the point of its sphere that last touched, the same point its
                // contact-point targets are taken for (`Hand::command`), not its centre: no tip-radius jump in
                // the contact point when the touch flag drops (both fidelities; zero before the first touch)
                p -= palm.rotation * self.held_offsets[k];
            }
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
        if let Some(rig) = &self.rig {
            let (q, qd) = rig.joint_state(&self.world);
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

fn check_len(source: &str, field: &str, found: usize, expected: usize) -> Result<()> {
    if found != expected {
        return Err(Error::invalid_found(
            source,
            field,
            format!("{expected} entries"),
            found,
        ));
    }
    Ok(())
}

impl HandSensors for SimHand {
    fn layout(&self) -> &HandLayout {
        &self.layout
    }

    fn observe(&self) -> Observation {
        self.obs.clone()
    }

    fn advance(&mut self) -> Result<bool> {
        self.apply_actuation();
        self.world.step();
        self.step += 1;
        self.sense();
        Ok(true)
    }
}

impl SimHand {
    /// Like [`Hand::command`], but `tip_targets` are tip-sphere centres (palm frame), not contact points.
    pub(crate) fn command_centres(&mut self, command: &Command) -> Result<()> {
        let old = std::mem::replace(&mut self.cmd, command.clone());
        if let Err(e) = self.resolve_command() {
            self.cmd = old;
            self.resolve_command()?;
            return Err(e);
        }
        Ok(())
    }
}

impl Hand for SimHand {
    /// `tip_targets` are contact points, as [`HandSensors::observe`] reports them: a touching finger's target is
    /// moved by its current contact-to-centre offset (the tip radius along the contact normal) to the
    /// tip-sphere centre the simulator tracks. A free finger's contact point is the point of its sphere that
    /// last touched (its last touching offset is kept; its centre before the first touch), in both fidelities.
    fn command(&mut self, command: &Command) -> Result<()> {
        let mut c = command.clone();
        let offsets = &self.held_offsets;
        if let Some(t) = &mut c.tip_targets {
            if t.len() == offsets.len() {
                for (p, off) in t.iter_mut().zip(offsets) {
                    *p += off;
                }
            }
        }
        self.command_centres(&c)
    }
}
