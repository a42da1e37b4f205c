//! The simulated world (rapier3d): table, object, hand, sensors. See `docs/sim.md`.
//!
//! - [`object`]: objects as data (convex parts, mass, friction, placement, grasp points, true normals).
//! - [`noise`]: the deterministic seeded noise generator.
//! - [`conv`]: the one conversion layer between nalgebra (`f64`) and rapier's glam types (`f32`).

pub mod conv;
pub mod family;
pub mod mesh;
pub mod noise;
pub mod object;

pub use noise::Noise;
pub use object::{GraspSource, ObjectSpec, Part, Placement};
pub mod articulated;
pub mod hand;
pub mod world;

pub use hand::{Fidelity, SimConfig, SimHand};
pub use world::{PhysicsSettings, World};
pub mod run;
pub mod variation;

pub use run::{run_sim, SimRunOptions, SimSummary};
