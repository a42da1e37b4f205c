//! The hand: the [`Hand`] interface every stage drives, and (in submodules) the URDF kinematics.

mod iface;

pub mod config;
pub mod hand_model;
pub mod kinematics;
pub mod report;
pub mod tree;

pub use config::{FingerSpec, HandConfig};
pub use hand_model::{Finger, HandModel};
pub use iface::{
    Command, Hand, HandLayout, HandSensors, JointLimits, Kinematics, Observation,
    TipTargetConvention,
};
pub use kinematics::{IkOptions, IkResult};
pub use tree::{Geometry, Inertial, Joint, JointKind, KinematicTree, Link, Shape};
