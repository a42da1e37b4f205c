//! Exploration of an object on the simulated hand: the scene, the pre-grasp, the whole procedure (whose
//! contact model records the simulator's ground truth), the log.

use super::contact::TipContactModel;
use super::hand::Fidelity;
use super::scene::{Scene, SceneOptions};
use crate::error::Result;
use crate::explore::{explore_into, write_log, ContactModel, ExploreParams, Progress, Trace};
use crate::hand::HandSensors;
use crate::log::msg::Stage;
use nalgebra::Vector3;
use std::path::PathBuf;

/// What to explore and how.
#[derive(Debug, Clone)]
pub struct SimExploreOptions {
    /// Built-in object name (`obj1`..`obj3`) or object file.
    pub object: String,
    /// Simulator fidelity.
    pub fidelity: Fidelity,
    /// The fingertips' contact model.
    pub tip_contact: TipContactModel,
    /// Which point of each fingertip the hand reports as its position.
    pub tip_position: super::TipPosition,
    /// Noise seed.
    pub seed: u64,
    /// Exploration parameters.
    pub params: ExploreParams,
    /// Log to write (also when the exploration stops on a safety check).
    pub log: Option<PathBuf>,
    /// The command line, for the log's run info.
    pub command_line: String,
}

/// The outcome: the model (or why the exploration stopped) and the trace.
pub struct SimExploration {
    /// The contact model, or the error that stopped the exploration (the model is then not written).
    pub model: Result<ContactModel>,
    /// Everything observed and decided.
    pub trace: Trace,
    /// Gravity in the palm frame during the exploration (m/s^2; the palm does not move).
    pub gravity_palm: Option<Vector3<f64>>,
}

/// Sets up the scene, pre-grasps, explores (the hand's ground truth, true normals at the initial contacts and
/// true mu, goes into the model) and writes the log if asked. Setup failures (bad object, failed pre-grasp,
/// log not writable) are the outer error; a stopped exploration is in [`SimExploration::model`].
pub fn explore_simulated(
    opts: &SimExploreOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<SimExploration> {
    let mut scene = Scene::grasped(
        &SceneOptions::trial(&opts.object, opts.fidelity, opts.seed)
            .with_tip_contact(opts.tip_contact)
            .with_tip_position(opts.tip_position),
    )?;
    let name = scene.object.name.clone();
    progress(&Progress {
        stage: Stage::Explore,
        message: format!(
            "pre-grasp of {name} done at t = {:.3} s",
            scene.hand.observe().t
        ),
    });
    let gravity_palm = scene.hand.gravity_palm();
    let mut trace = Trace::default();
    let model = explore_into(&mut scene.hand, &opts.params, &name, &mut trace, progress);
    if let Some(path) = &opts.log {
        let mut info = scene.run_info(&opts.command_line);
        info.extra.insert(
            "outcome".into(),
            if model.is_ok() { "explored" } else { "stopped" }.into(),
        );
        write_log(path, &trace, &info)?;
    }
    Ok(SimExploration {
        model,
        trace,
        gravity_palm,
    })
}
