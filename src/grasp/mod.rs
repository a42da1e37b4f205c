//! Grasp forces: grasp matrix, grasping force optimisation (paper eq. 7), force balancing (eq. 6) and the
//! virtual spring framework (eq. 9).
//!
//! Conventions (all SI, palm frame axes): contact positions are relative to the object frame origin; forces
//! are those the fingertips apply ON the object; normals point into the object; the wrench is
//! `[sum f; sum p x f]` ([`grasp_matrix`]). See `docs/grasp.md`.

mod balance;
mod gfo;
mod matrix;
pub mod problem;
mod vsf;

pub use balance::{balance, BalanceResult, BALANCE_REGULARISER};
pub use gfo::{
    gfo_residuals, Contact, GfoBounds, GfoBudget, GfoFallback, GfoResiduals, GfoResult, GfoSolver,
    GfoStatus, GFO_MAX_ITERATIONS, GFO_TOLERANCE,
};
pub use matrix::{grasp_matrix, net_wrench, normal_basis, normal_tangential, skew};
pub use vsf::{VirtualSprings, DEFAULT_SQUEEZE_PER_WEIGHT, REST_LENGTH_RATIO};
