//! The hand: the [`Hand`] interface every stage drives, and (in submodules) the URDF kinematics.

mod iface;

pub use iface::{Command, Hand, HandLayout, HandSensors, Observation};
