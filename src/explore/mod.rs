//! Haptic exploration (paper Sec. IV-B, Alg. 1-2, eq. 2-6): after the initial grasp, find each contact's
//! surface normal and the friction coefficient by touch alone, safely, and write the contact model.
//!
//! - [`math`]: the pure parts (slip detection eq. 5, normal eq. 2, search eq. 3-4, `mu = tan(alpha_mu)`).
//! - [`explore`] / [`explore_into`]: the procedure driving any [`crate::hand::Hand`] (stage 1 then stage 2,
//!   sequential or parallel search, regrasp between trials, balanced forces, safety stops).
//! - [`estimate`]: the pure function from an observation stream ([`Trace`]) to a [`ContactModel`]; the
//!   online model is built with it, and [`reestimate`] applies it to a recorded log.
//! - [`ContactModel`]: the versioned contact model file, validated on read.
//! - [`synthetic::PlaneHand`]: a small quasi-static test hand with known normals and friction.
//!
//! See `docs/explore.md` for the procedure, the parameters, the log channels and the file format.

mod estimate;
mod logio;
pub mod math;
mod model;
mod params;
mod params_file;
mod probe;
mod procedure;
mod regrasp;
mod stage1;
mod stage2;
pub mod synthetic;
mod trace;
mod trial;

pub use estimate::{estimate, overall_mu, reestimate_trace, ReestimateParams};
pub use logio::{read_log, reestimate, write_log, write_log_in};
pub use math::DEFAULT_SLIP_THRESHOLD;
pub use model::*;
pub use params::{
    parse_distance, Balance, ExploreParams, FrictionRule, NormalRule, Preset, ProbeFingers,
    ProbeFrame, ProbeOrder, Probes, Regrasp, RegraspTarget, Safety, SearchMode, SlipJudging,
    SlipReference, Stage1, Stage1Mode, Stage2, TorqueWeight,
};
pub use params_file::{
    params_file_json, parse_params, read_params, PARAMS_GROUPS, PARAMS_KIND, PARAMS_VERSION,
};
pub use probe::{probe_direction, probe_direction_toward};
pub use procedure::{explore, explore_into, Exploration, Progress};
pub use trace::{
    anchor_slip, anchors_moved, coulomb_consistent, is_reference, reading_slips, refined_slip,
    slide_start_angle, slip_at, slip_normal, slip_relative, stage1_outcome, JudgeParams, Slip,
    SlipChecks, Trace,
};
