//! The simulated hand's fingers in the physics world, one type per fidelity behind [`Fingers`]:
//!
//! - [`FreeTips`] (fingertips fidelity): each fingertip a rotation-locked dynamic sphere driven by Cartesian
//!   springs toward its target, the palm carried by a virtual arm;
//! - [`ArticulatedFingers`] (articulated fidelity): the URDF's links as rapier multibodies
//!   ([`ArticulatedRig`]), driven through their joints.
//!
//! [`super::SimHand`] holds one of them and asks it for what differs (palm pose, tip centres and velocities,
//! colliders, joint state); the actuation of each is in `actuation.rs`.

use super::articulated::ArticulatedRig;
use super::config::Fidelity;
use super::conv::{point_from_rapier, vec_from_rapier};
use super::world::World;
use crate::hand::HandModel;
use nalgebra::{DVector, Isometry3, Point3, Translation3, Vector3};
use rapier3d::prelude::*;

/// One free fingertip sphere.
pub(super) struct Tip {
    pub(super) body: RigidBodyHandle,
    pub(super) collider: ColliderHandle,
}

/// The fingertips fidelity: free tip spheres on Cartesian springs.
pub(super) struct FreeTips {
    pub(super) tips: Vec<Tip>,
    /// Palm pose in the world at arm height 0.
    pub(super) palm0: Isometry3<f64>,
    /// Tip targets (palm frame) resolved from the command.
    pub(super) targets: Option<Vec<Point3<f64>>>,
}

/// The articulated fidelity: the hand's links as multibodies, and the joint-space set points resolved from the
/// command.
pub(super) struct ArticulatedFingers {
    pub(super) rig: ArticulatedRig,
    /// Height above the pre-grasp pose the hand starts and preshapes at (m).
    pub(super) raise: f64,
    /// Joint position targets resolved from the command.
    pub(super) q_targets: Option<DVector<f64>>,
    /// Tip-centre goals of the tip position control (palm frame): the forward kinematics of the IK solution of
    /// the command's `tip_targets` (`None`: no tip targets, joint position control if any).
    pub(super) tip_goals: Option<Vec<Point3<f64>>>,
    /// Extra joint torques from the command.
    pub(super) extra_tau: DVector<f64>,
    /// The joint torques applied in the last step (zero before the first).
    pub(super) applied_tau: DVector<f64>,
}

/// The simulated fingers, by fidelity.
pub(super) enum Fingers {
    Tips(FreeTips),
    Articulated(ArticulatedFingers),
}

impl Fingers {
    /// Which fidelity these fingers are.
    pub(super) fn fidelity(&self) -> Fidelity {
        match self {
            Fingers::Tips(_) => Fidelity::Fingertips,
            Fingers::Articulated(_) => Fidelity::Articulated,
        }
    }

    /// Whether the fingers move through joints (the articulated fidelity).
    pub(super) fn is_articulated(&self) -> bool {
        matches!(self, Fingers::Articulated(_))
    }

    /// How far above the pre-grasp pose the hand starts (m; zero for the free tips, which start there).
    pub(super) fn raise(&self) -> f64 {
        match self {
            Fingers::Tips(_) => 0.0,
            Fingers::Articulated(a) => a.raise,
        }
    }

    /// Palm pose in the world with the arm at height `arm`.
    pub(super) fn palm_pose(&self, world: &World, arm: f64) -> Isometry3<f64> {
        match self {
            Fingers::Articulated(a) => a.rig.palm_pose(world),
            Fingers::Tips(t) => Translation3::new(0.0, 0.0, arm) * t.palm0,
        }
    }

    /// Tip-sphere centres (world).
    pub(super) fn tip_centres_world(&self, world: &World, model: &HandModel) -> Vec<Point3<f64>> {
        match self {
            Fingers::Articulated(a) => a.rig.tip_centres(world, model),
            Fingers::Tips(t) => t
                .tips
                .iter()
                .map(|tip| point_from_rapier(world.pw.bodies[tip.body].translation()))
                .collect(),
        }
    }

    /// Tip-sphere centre velocities (world).
    pub(super) fn tip_velocities_world(
        &self,
        world: &World,
        model: &HandModel,
    ) -> Vec<Vector3<f64>> {
        match self {
            Fingers::Articulated(a) => a.rig.tip_velocities(world, model),
            Fingers::Tips(t) => t
                .tips
                .iter()
                .map(|tip| vec_from_rapier(world.pw.bodies[tip.body].linvel()))
                .collect(),
        }
    }

    /// The collider of finger `k`'s tip sphere.
    pub(super) fn tip_collider(&self, k: usize) -> ColliderHandle {
        match self {
            Fingers::Articulated(a) => a.rig.tip_colliders[k],
            Fingers::Tips(t) => t.tips[k].collider,
        }
    }

    /// The hand link (index into the model's tree) whose body carries `collider`, if it is the hand's: the
    /// first link on that body (links on fixed joints share their parent's). `None` for the free tips.
    pub(super) fn link_of_collider(
        &self,
        world: &World,
        collider: ColliderHandle,
    ) -> Option<usize> {
        let Fingers::Articulated(a) = self else {
            return None;
        };
        let body = world.pw.colliders.get(collider)?.parent()?;
        a.rig.link_bodies.iter().position(|b| *b == body)
    }

    /// Where each finger's base is relative to the palm (world, m); empty for the free tips, which have none.
    pub(super) fn base_offsets(&self, world: &World) -> Vec<Vector3<f64>> {
        match self {
            Fingers::Articulated(a) => a.rig.base_offsets(world),
            Fingers::Tips(_) => Vec::new(),
        }
    }

    /// The joints' positions and velocities as the simulator has them (articulated); `None` for the free
    /// tips, whose joint values are IK reconstructions.
    pub(super) fn joint_state(&self, world: &World) -> Option<(DVector<f64>, DVector<f64>)> {
        match self {
            Fingers::Articulated(a) => Some(a.rig.joint_state(world)),
            Fingers::Tips(_) => None,
        }
    }
}
