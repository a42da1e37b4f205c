//! Exploration of an object on the simulated hand (`hx::sim::SimHand`): pre-grasp, the whole procedure with
//! the simulator's ground truth, the log.

use super::logio::write_log;
use super::model::{ContactModel, GroundTruth};
use super::run::{explore_into, ExploreParams, Progress};
use super::trace::Trace;
use crate::error::Result;
use crate::hand::HandSensors;
use crate::log::RunInfo;
use crate::sim::object::ObjectSpec;
use crate::sim::{Fidelity, SimHand};
use std::path::PathBuf;

/// What to explore and how.
#[derive(Debug, Clone)]
pub struct SimExploreOptions {
    /// Built-in object name (`obj1`..`obj3`) or object file.
    pub object: String,
    /// Simulator fidelity.
    pub fidelity: Fidelity,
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
}

/// Loads the object, pre-grasps it, explores it with the simulator's truth (true normals at the initial
/// contacts, inward; true mu) and writes the log if asked. Setup failures (bad object, failed pre-grasp, log
/// not writable) are the outer error; a stopped exploration is in [`SimExploration::model`].
pub fn explore_simulated(
    opts: &SimExploreOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<SimExploration> {
    let object = crate::sim::variation::vary(&ObjectSpec::load(&opts.object)?, opts.seed);
    let name = object.name.clone();
    let mut hand = SimHand::new(object, opts.fidelity, opts.seed)?;
    hand.pregrasp()?;
    progress(&Progress {
        stage: "explore".into(),
        message: format!("pre-grasp of {name} done at t = {:.3} s", hand.observe().t),
    });
    let truth = hand
        .true_normals()
        .into_iter()
        .collect::<Option<Vec<_>>>()
        .map(|ns| GroundTruth {
            normals: ns
                .iter()
                .map(|n| {
                    let n = -n.normalize();
                    [n.x, n.y, n.z]
                })
                .collect(),
            mu: hand.true_mu(),
        });
    let params = opts.params.clone();
    let mut trace = Trace::default();
    let model = explore_into(
        &mut hand,
        &params,
        &name,
        truth.as_ref(),
        &mut trace,
        progress,
    );
    if let Some(path) = &opts.log {
        let mut info = RunInfo::new(&opts.command_line);
        info.seed = Some(opts.seed);
        info.inputs.insert("object".into(), opts.object.clone());
        info.extra.insert("object".into(), name.clone());
        info.extra
            .insert("fidelity".into(), opts.fidelity.as_str().into());
        info.extra
            .insert("true_mu".into(), format!("{}", hand.true_mu()));
        info.extra.insert(
            "outcome".into(),
            if model.is_ok() { "explored" } else { "stopped" }.into(),
        );
        write_log(path, &trace, &info)?;
    }
    Ok(SimExploration { model, trace })
}
