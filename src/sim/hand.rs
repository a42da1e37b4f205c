//! The simulated hand: [`SimHand`] implements [`Hand`] on the rapier world (`docs/sim.md`).
//!
//! Fidelity `fingertips`: each fingertip is a rotation-locked dynamic sphere (the hand's tip radius) driven by
//! Cartesian forces; the palm is carried by a virtual arm. The kinematics still come from the URDF model: the
//! pre-grasp and the encoder readings use its IK (joint values follow the tips at 100 Hz), joint targets are
//! mapped to tip targets by its FK and joint torques to tip forces by `f = (J J^T)^-1 J tau`.

use super::actuation::check_len;
use super::articulated::ArticulatedRig;
pub use super::config::{Fidelity, SimConfig};
use super::fingers::{ArticulatedFingers, Fingers, FreeTips, Tip};
use super::noise::Noise;
use super::object::{mid_range, ObjectSpec};
use super::placement::{approach_q, lowest_hand_point, plan_pregrasp};
use super::world::World;
use crate::error::{Error, Result};
use crate::hand::{
    Command, Hand, HandLayout, HandModel, HandSensors, JointLimits, Kinematics, Observation,
};
use nalgebra::{DVector, Isometry3, Point3, Translation3, Vector3};
use rapier3d::prelude::*;

/// The pre-grasp's closing force (N) along each finger's approach direction once it touches, and the least
/// force of the settling ramp.
const PREGRASP_CLOSE_FORCE: f64 = 0.3;

/// The pre-grasp's closing speed of a finger (m/s).
const PREGRASP_CLOSE_SPEED: f64 = 0.03;

/// How many times the pre-grasp closes again the fingers that its settling left out of touch.
pub const PREGRASP_RECLOSE_ROUNDS: usize = 2;

/// How far above the pre-grasp pose the articulated hand starts at least (m): it preshapes there, then descends.
const PRESHAPE_RAISE: f64 = 0.05;
/// Clearance kept between the articulated hand and the object's top while it preshapes (m).
const PRESHAPE_CLEARANCE: f64 = 0.01;
/// The simulated hand + table + object. Implements [`Hand`]; ground truth is on this type only.
pub struct SimHand {
    pub(super) model: HandModel,
    pub(super) object: ObjectSpec,
    pub(super) cfg: SimConfig,
    pub(super) world: World,
    pub(super) layout: HandLayout,
    /// The fingers in the world, by fidelity.
    pub(super) fingers: Fingers,
    /// Height of the virtual arm carrying the palm (m, 0 at the pre-grasp pose), and its target.
    pub(super) arm: f64,
    pub(super) arm_target: f64,
    pub(super) step: u64,
    pub(super) noise: Noise,
    pub(super) cmd: Command,
    /// Per finger, the vector from the contact point to the tip-sphere centre (palm frame, noise-free), as last
    /// sensed while touching (zero before the first touch): turns contact-point targets into centre targets,
    /// and a free finger reports its contact point with it, so that a finger whose touch flag drops for a
    /// moment is neither commanded a tip radius into the object nor seen to jump (docs/sim.md).
    pub(super) held_offsets: Vec<Vector3<f64>>,
    /// Tip forces (palm frame) resolved from the command.
    pub(super) forces: Vec<Vector3<f64>>,
    pub(super) q: DVector<f64>,
    pub(super) qd: DVector<f64>,
    pub(super) true_forces: Vec<Vector3<f64>>,
    pub(super) normals: Vec<Option<Vector3<f64>>>,
    pub(super) obs: Observation,
    pub(super) q_pre: DVector<f64>,
    /// Joints the closing starts from: the pre-grasp ones, or the wider approach preshape (articulated).
    pub(super) q_approach: DVector<f64>,
    /// Where an outside hand moves the object next (world), if one holds it (a teacher's).
    pub(super) object_held: Option<Isometry3<f64>>,
    /// External forces on the fingertips (world, N), e.g. a teacher's hand guiding the fingers.
    pub(super) tip_external: Option<Vec<Vector3<f64>>>,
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
        // the object's shape for the articulated hand's link checks, built once
        let obj = match fidelity {
            Fidelity::Articulated => Some(super::world::object_shape(&object, false)?),
            Fidelity::Fingertips => None,
        };
        let (palm_obj, q_pre) = plan_pregrasp(&model, &object, 0.008, obj.as_ref())?;
        let palm0 = object.world_pose() * palm_obj;
        let tip_pos = model.tip_positions(&q_pre);
        let n = model.dof();
        let mut q_approach = q_pre.clone();
        let fingers = if let Some(obj) = &obj {
            q_approach = approach_q(&model, &object, obj, &palm_obj, &q_pre)?.0;
            // start high enough that no link reaches the object's top while preshaping (joint targets ramp
            // linearly from 0 to the approach preshape)
            let top = world.pw.colliders[world.object_collider]
                .compute_aabb()
                .maxs
                .z as f64;
            let low = (0..=20)
                .map(|i| {
                    let q = &q_approach * (i as f64 / 20.0);
                    lowest_hand_point(&model, &palm0, &q)
                })
                .fold(
                    lowest_hand_point(&model, &palm0, &DVector::zeros(n)),
                    f64::min,
                );
            let raise = PRESHAPE_RAISE.max(top + PRESHAPE_CLEARANCE - low);
            let raised = Translation3::new(0.0, 0.0, raise) * palm0;
            Fingers::Articulated(ArticulatedFingers {
                rig: ArticulatedRig::build(&mut world, &model, &raised)?,
                raise,
                q_targets: None,
                tip_goals: None,
                extra_tau: DVector::zeros(n),
                applied_tau: DVector::zeros(n),
            })
        } else {
            let tips = tip_pos
                .iter()
                .map(|p| {
                    let (body, collider) =
                        world.add_tip(&(palm0 * p), model.tip_radius, cfg.tip_mass)?;
                    Ok(Tip { body, collider })
                })
                .collect::<Result<_>>()?;
            Fingers::Tips(FreeTips {
                tips,
                palm0,
                targets: Some(tip_pos.clone()),
            })
        };
        let layout = model.layout(cfg.physics.dt);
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
            cfg,
            world,
            layout,
            fingers,
            arm: 0.0,
            arm_target: 0.0,
            step: 0,
            noise: Noise::new(seed),
            cmd: Command::default(),
            held_offsets: vec![Vector3::zeros(); nf],
            forces: vec![Vector3::zeros(); nf],
            q: q_pre.clone(),
            qd: DVector::zeros(n),
            true_forces: vec![Vector3::zeros(); nf],
            normals: vec![None; nf],
            obs,
            q_pre,
            q_approach,
            object_held: None,
            tip_external: None,
        };
        hand.cmd.gravity_compensation = true;
        match &hand.fingers {
            Fingers::Articulated(a) => {
                hand.arm = a.raise;
                hand.arm_target = a.raise;
                hand.q = DVector::zeros(n);
            }
            Fingers::Tips(t) => hand.cmd.tip_targets = t.targets.clone(),
        }
        hand.sense();
        Ok(hand)
    }

    /// Pre-grasp: from the open pose (tips 8 mm outside the grasp points, along the direction from the
    /// grasp-point centre) closes each finger toward that centre until it touches, then holds every finger
    /// with [`SimConfig::hold_force`] toward the centre of the tips (position targets at the contacts). A finger
    /// that the settling leaves out of touch closes again from where it is (up to
    /// [`PREGRASP_RECLOSE_ROUNDS`] times). Fails if a finger has not touched after 1.5 s of closing.
    pub fn pregrasp(&mut self) -> Result<()> {
        self.pregrasp_with(|_| Ok(()))
    }

    /// [`SimHand::pregrasp`], calling `each_step` after every simulated step (e.g. to log it).
    pub fn pregrasp_with<F>(&mut self, mut each_step: F) -> Result<()>
    where
        F: FnMut(&SimHand) -> Result<()>,
    {
        let nf = self.model.fingers.len();
        if self.fingers.is_articulated() {
            let raise = self.fingers.raise();
            // preshape above the object (joint targets ramped over 0.3 s, then 0.1 s to settle), descend to the
            // pre-grasp pose (at the arm's speed, then 0.3 s to settle)
            let ramp = 300;
            let descend = (raise / self.cfg.arm_speed / self.layout.dt).ceil() as usize + 300;
            for i in 1..=(ramp + 100 + descend) {
                let s = (i as f64 / ramp as f64).min(1.0);
                self.command_centres(&Command {
                    joint_targets: Some(&self.q_approach * s),
                    arm_height: Some(if i > ramp + 100 { 0.0 } else { raise }),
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
        self.close_until_touch(&start, &dirs, &mut touched, &mut each_step)?;
        self.settle_grasp(&touched, &dirs, &mut each_step)?;
        // a finger the settling left out of touch (the object shifted under the others) closes again
        // from where it is, and the grasp settles again
        for _ in 0..PREGRASP_RECLOSE_ROUNDS {
            if self.obs.touch.iter().all(|&t| t) {
                break;
            }
            let here = self.true_tip_centres();
            for k in 0..nf {
                touched[k] = if self.obs.touch[k] {
                    Some(here[k])
                } else {
                    None
                };
            }
            self.close_until_touch(&here, &dirs, &mut touched, &mut each_step)?;
            self.settle_grasp(&touched, &dirs, &mut each_step)?;
        }
        Ok(())
    }

    /// The pre-grasp's closing: every finger not `touched` yet moves from `start` along `dirs` (at
    /// 3 cm/s, at most 3 cm) until it touches, and is then held at its touch point pressing 0.3 N along its
    /// direction. Fails if a finger has not touched after 1.5 s.
    fn close_until_touch<F>(
        &mut self,
        start: &[Point3<f64>],
        dirs: &[Vector3<f64>],
        touched: &mut [Option<Point3<f64>>],
        each_step: &mut F,
    ) -> Result<()>
    where
        F: FnMut(&SimHand) -> Result<()>,
    {
        let nf = self.model.fingers.len();
        let speed = PREGRASP_CLOSE_SPEED;
        let t0 = self.obs.t;
        loop {
            let t = self.obs.t - t0;
            if touched.iter().all(|x| x.is_some()) {
                return Ok(());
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
                        forces.push(dirs[k] * PREGRASP_CLOSE_FORCE);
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
    }

    /// The pre-grasp's settling: 0.1 s ramping every finger's force toward the centre of the tips up to
    /// [`SimConfig::hold_force`], position targets at the `touched` points. A finger that loses touch while
    /// the grasp settles (the object shifted under the others) keeps closing along its direction in `dirs`
    /// at the closing speed from its target until it touches again, so the settling does not hold it off the
    /// object.
    fn settle_grasp<F>(
        &mut self,
        touched: &[Option<Point3<f64>>],
        dirs: &[Vector3<f64>],
        each_step: &mut F,
    ) -> Result<()>
    where
        F: FnMut(&SimHand) -> Result<()>,
    {
        let ramp = 100;
        let step = PREGRASP_CLOSE_SPEED * self.layout.dt;
        let mut targets: Vec<Point3<f64>> = touched
            .iter()
            .map(|p| p.unwrap_or(Point3::origin()))
            .collect();
        for i in 0..=ramp {
            let tips = self.true_tip_centres();
            let c = mid_range(&tips);
            let f = self.cfg.hold_force * i as f64 / ramp as f64;
            let forces = tips
                .iter()
                .map(|p| (c - p).normalize() * f.max(PREGRASP_CLOSE_FORCE))
                .collect();
            for (k, t) in targets.iter_mut().enumerate() {
                if touched[k].is_some() && !self.obs.touch[k] {
                    *t += dirs[k] * step;
                }
            }
            self.command_centres(&Command {
                tip_targets: Some(targets.clone()),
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
        self.fingers.fidelity()
    }

    /// The settings.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// Palm pose in the world now.
    pub fn palm_pose(&self) -> Isometry3<f64> {
        self.fingers.palm_pose(&self.world, self.arm)
    }

    pub(super) fn tip_centres_world(&self) -> Vec<Point3<f64>> {
        self.fingers.tip_centres_world(&self.world, &self.model)
    }

    pub(super) fn tip_collider(&self, k: usize) -> ColliderHandle {
        self.fingers.tip_collider(k)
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
        self.fingers.base_offsets(&self.world)
    }

    /// Ground truth: fingertip sphere centres and velocities (world).
    pub fn true_tip_states_world(&self) -> Vec<(Point3<f64>, Vector3<f64>)> {
        let centres = self.tip_centres_world();
        let vel = self.fingers.tip_velocities_world(&self.world, &self.model);
        centres.into_iter().zip(vel).collect()
    }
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

    /// The URDF's model. Its joint ranges bind on the articulated fidelity; the fingertips fidelity's tips are
    /// free bodies (its joint values are IK reconstructions), so there they are informative only.
    fn kinematics(&self) -> Option<Kinematics<'_>> {
        let limits = match self.fidelity() {
            Fidelity::Articulated => JointLimits::Physical,
            Fidelity::Fingertips => JointLimits::Informative,
        };
        Some(Kinematics {
            model: &self.model,
            limits,
        })
    }

    fn gravity_palm(&self) -> Option<Vector3<f64>> {
        Some(self.palm_pose().rotation.inverse() * Vector3::new(0.0, 0.0, -super::world::GRAVITY))
    }

    fn palm_pose_world(&self) -> Option<Isometry3<f64>> {
        Some(self.palm_pose())
    }

    fn joint_efforts(&self) -> Option<DVector<f64>> {
        match &self.fingers {
            Fingers::Articulated(a) => Some(a.applied_tau.clone()),
            Fingers::Tips(_) => None,
        }
    }

    fn true_object_pose(&self) -> Option<Isometry3<f64>> {
        Some(SimHand::true_object_pose(self))
    }

    fn true_contact_normals(&self) -> Option<Vec<Option<Vector3<f64>>>> {
        Some(self.true_normals())
    }

    fn true_mu(&self) -> Option<f64> {
        Some(SimHand::true_mu(self))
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
    /// With [`super::TipPosition::Fingertip`] the offset is the first touch's, touching or not.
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
