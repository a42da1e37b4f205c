//! The simulated world (rapier3d): table, object, hand, sensors. See `docs/sim.md`.
//!
//! - [`object`]: objects as data (convex parts, mass, friction, placement, grasp points, true normals).
//! - [`mesh`]: triangle meshes (STL, OBJ) with their sidecar JSON, decomposed into convex parts.
//! - [`family`]: seeded object families for tests and benchmarks (`hx objects generate`).
//! - [`noise`]: the deterministic seeded noise generator.
//! - [`contact`]: the fingertip contact model (a rigid point, or the OMD dome's patch with torsional friction).
//! - [`conv`]: the one conversion layer between nalgebra (`f64`) and rapier's glam types (`f32`).
//! - [`bench`](mod@bench): `hx benchmark`, the simulated exploration and manipulation of an object suite.
//! - [`scene`]: the one set-up of a simulated experiment (object, variation, hand, pre-grasp, run info), from
//!   which `hx sim` ([`run_sim`]), `hx record` ([`record`](fn@record)), `hx explore`
//!   ([`explore_simulated`]) and `hx manipulate` ([`run_simulated`]) start.

mod actuation;
pub mod articulated;
pub mod bench;
mod config;
pub mod contact;
pub mod conv;
mod explore;
pub mod family;
mod fingers;
pub mod hand;
mod hold;
mod manipulate;
pub mod mesh;
pub mod noise;
pub mod object;
mod placement;
pub mod record;
pub mod scene;
mod sense;
pub mod setup;
pub mod variation;
pub mod world;

pub use contact::{DomeCompliance, PatchContact, TipContact, TipContactModel};
pub use explore::{explore_simulated, SimExploration, SimExploreOptions};
pub use hand::{Fidelity, SimConfig, SimHand};
pub use hold::{run_sim, SimRunOptions, SimSummary};
pub use manipulate::{run_simulated, SimulatedRun};
pub use noise::Noise;
pub use object::{GraspSource, ObjectSpec, Part, Placement};
pub use record::{record, RecordOptions, RecordSummary};
pub use scene::{ObjectVariation, Scene, SceneOptions};
pub use sense::TipPosition;
pub use world::{PhysicsSettings, World};
