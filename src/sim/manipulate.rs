//! A manipulation run on the simulated hand (`hx manipulate`): the scene, the pre-grasp, the method's or the
//! baseline's grasp forces, then [`crate::control::manipulate`] through lift and task, with the run log.

use super::contact::TipContactModel;
use super::hand::Fidelity;
use super::scene::{Scene, SceneOptions};
use crate::control::{manipulate, task_name, GraspForces, ManipulateParams, Method, Outcome};
use crate::error::Result;
use crate::frame::{virtual_frame, Centre};
use crate::hand::HandSensors;
use crate::log::LogWriter;
use nalgebra::Vector3;

/// Everything a simulated run needs (`hx manipulate`).
#[derive(Debug, Clone)]
pub struct SimulatedRun {
    /// The DMP model file.
    pub dmp: std::path::PathBuf,
    /// Task name for the log (default: the DMP file name without `.dmp.json`).
    pub task: Option<String>,
    /// Object name or file.
    pub object: String,
    /// Method.
    pub method: Method,
    /// Seed.
    pub seed: u64,
    /// Simulator fidelity.
    pub fidelity: Fidelity,
    /// The fingertips' contact model.
    pub tip_contact: TipContactModel,
    /// Which point of each fingertip the hand reports as its position.
    pub tip_position: super::TipPosition,
    /// GFO force bounds.
    pub bounds: crate::grasp::GfoBounds,
    /// Baseline: initial spring force per finger as a multiple of the object weight (the paper's hand-tuned
    /// stiffness "depending on the object weight").
    pub vsf_squeeze_per_weight: f64,
    /// Run settings (`mass` is the object's; gravity comes from the hand).
    pub params: ManipulateParams,
    /// The run log to write.
    pub output: std::path::PathBuf,
    /// Its format (version 2, ROS 2, unless asked for the version-1 JSON logs of older tools).
    pub log_format: crate::log::LogFormat,
    /// The command line, for the log's metadata.
    pub command: String,
}

/// Runs a manipulation on the simulated hand: pre-grasp, the given method's forces, lift, task; writes the
/// run log (even for a failed run) and returns its outcome.
pub fn run_simulated(run: &SimulatedRun) -> Result<Outcome> {
    let (_, dmp, _) = crate::dmp::ModelFile::read(&run.dmp)?;
    let mut scene = Scene::new(
        &SceneOptions::trial(&run.object, run.fidelity, run.seed)
            .with_tip_contact(run.tip_contact)
            .with_tip_position(run.tip_position),
    )?;
    let contact = match &run.method {
        Method::Exploration(p) => Some((p.clone(), crate::explore::ContactModel::load(p)?)),
        Method::Baseline => None,
    };
    let task = run.task.clone().unwrap_or_else(|| task_name(&run.dmp));
    let mut info = scene.run_info(&run.command);
    info.inputs
        .insert("dmp".into(), run.dmp.display().to_string());
    if let Some((p, _)) = &contact {
        info.inputs
            .insert("contact".into(), p.display().to_string());
    }
    for (k, v) in [("task", task), ("method", run.method.name().to_string())] {
        info.extra.insert(k.to_string(), v);
    }
    if contact.is_some() {
        info.extra
            .insert("targets".into(), run.params.targets.name().to_string());
    }
    let mass = scene.object.mass;
    let hand = &mut scene.hand;
    hand.pregrasp()?;
    let fingers = hand.layout().fingers.clone();
    let mut forces = match &contact {
        Some((p, model)) => {
            GraspForces::from_model(model, &p.display().to_string(), &fingers, run.bounds)?
        }
        None => {
            let obs = hand.observe();
            let frame = virtual_frame(&obs.tips, Centre::MidRange)?;
            let pts: Vec<Vector3<f64>> = obs.tips.iter().map(|p| p.coords).collect();
            GraspForces::Vsf(crate::grasp::VirtualSprings::with_squeeze(
                &pts,
                &frame.translation.vector,
                run.vsf_squeeze_per_weight * mass * super::world::GRAVITY,
            )?)
        }
    };
    let mut params = run.params.clone();
    params.mass = mass;
    let mut log = LogWriter::create_in(&run.output, &info, 0, run.log_format)?;
    if run.log_format == crate::log::LogFormat::Ros2 {
        let ch = log.ros_channel::<crate::log::ros2::MarkerArray>(crate::log::msg::SCENE_OBJECT)?;
        let t0 = hand.observe().t;
        log.write_ros(
            ch,
            t0,
            &crate::log::scene::object_markers(t0, &scene.object.parts),
        )?;
    }
    let outcome = manipulate(hand, &mut forces, &dmp, &params, &mut log)?;
    log.finish()?;
    Ok(outcome)
}
