//! Dynamical movement primitives: learning a demonstrated object trajectory and reproducing it
//! (paper Sec. IV-C; Ijspeert et al. 2013; Ude et al. 2014 for the quaternion encoding).
//!
//! - [`dynamics`]: canonical system, basis, transformation system, ridge fit (one scalar DMP per dimension).
//! - [`pose`]: [`PoseDmp`] with the paper's 9-DMP axes encoding or the quaternion encoding; learn, rollout.
//! - [`demo`]: [`Demo`] (virtual-frame trajectory), validation, resampling, averaging, DMPBBO text reader.
//! - [`task`]: [`Task`] keyframe files (`data/tasks/*.json`, embedded) sampled as ideal demonstrations.
//! - [`model`]: the `*.dmp.json` model file, the trajectory file and pose JSON.
//! - [`source`]: loading a demo from a task, a DMPBBO file, an hx log or a rosbag2 MCAP.
//! - [`ros`]: CDR decoders for ROS 2 `sensor_msgs/msg/JointState` and `geometry_msgs/msg/PoseArray`.
//!
//! The formulation, every constant and the file formats are in `docs/dmp.md`.

pub mod demo;
pub mod dynamics;
pub mod model;
pub mod pose;
pub mod ros;
pub mod source;
pub mod task;

pub use demo::Demo;
pub use dynamics::Constants;
pub use model::{ModelFile, PoseJson, TrajectoryFile};
pub use pose::{Drift, Encoding, LearnOptions, PoseDmp, PoseErrors, Rollout};
pub use task::Task;

use crate::{Error, Result};
use std::path::PathBuf;

/// The result of [`learn_from_spec`]: the DMP, the demo it was learned from (resampled, times from 0), and the
/// reproduction of that demo (same start, goal, duration, at the demo's sample times) with its errors.
#[derive(Clone, Debug)]
pub struct Learned {
    /// The learned DMP.
    pub dmp: PoseDmp,
    /// The demonstration as learned.
    pub demo: Demo,
    /// The reproduction at the demo's times.
    pub reproduction: Rollout,
    /// Reproduction errors against the demo.
    pub errors: PoseErrors,
}

/// Checks a rate or duration argument: finite and positive.
pub fn check_positive(source: &str, field: &str, v: f64) -> Result<()> {
    crate::error::check_positive(source, field, "a finite positive number", v)
}

/// Largest number of samples a rollout or a sampled task may have (a guard against absurd rates).
pub const MAX_SAMPLES: f64 = 1e7;

/// Checks that `duration` is at most [`dynamics::MAX_DURATION`] (so a rollout's fixed inner steps stay
/// bounded) and `duration * rate` within [`MAX_SAMPLES`], before anything is allocated or stepped.
pub fn check_samples(source: &str, duration: f64, rate: f64) -> Result<()> {
    if duration > dynamics::MAX_DURATION {
        return Err(Error::invalid_found(
            source,
            "--duration",
            format!("at most {:e} s", dynamics::MAX_DURATION),
            format!("{duration:e}"),
        ));
    }
    if duration * rate > MAX_SAMPLES {
        return Err(Error::invalid_found(
            source,
            "--rate",
            format!("at most {MAX_SAMPLES:e} samples (duration x rate)"),
            format!("{:.3e}", duration * rate),
        ));
    }
    Ok(())
}

/// Learns from one demonstration: loads `spec` ([`source::load_demo`]), thins it to `src.rate` when it is
/// denser, learns, and reproduces it.
pub fn learn_from_spec(
    spec: &str,
    opt: &LearnOptions,
    src: &source::SourceOptions,
) -> Result<Learned> {
    learn_from_specs(&[spec], opt, src)
}

/// Learns from one or more demonstrations (several are averaged in phase, [`demo::average_in_phase`], at
/// the largest sample count) and reproduces the (averaged) demonstration.
pub fn learn_from_specs(
    specs: &[&str],
    opt: &LearnOptions,
    src: &source::SourceOptions,
) -> Result<Learned> {
    check_positive("arguments", "--rate", src.rate)?;
    check_samples("arguments", 3600.0, src.rate)?;
    let mut demos = Vec::with_capacity(specs.len());
    for spec in specs {
        let raw = source::load_demo(spec, src)?;
        raw.validate(spec)?;
        demos.push(if raw.rate() > src.rate * 1.001 {
            raw.thin(src.rate, demo::THIN_WINDOW_S)
        } else {
            raw.rebased()
        });
    }
    let demo = match demos.len() {
        0 => {
            return Err(Error::invalid(
                "arguments",
                "DEMO",
                "at least one demonstration",
            ))
        }
        1 => demos.remove(0),
        _ => {
            let n = demos.iter().map(|d| d.t.len()).max().unwrap_or(0);
            demo::average_in_phase(&demos, n)?
        }
    };
    let dmp = PoseDmp::learn(&demo, opt)?;
    let reproduction = dmp.reproduce(&demo.t);
    let errors = pose::pose_errors(&demo.poses, &reproduction.poses);
    Ok(Learned {
        dmp,
        demo,
        reproduction,
        errors,
    })
}

/// Default model path for a demo spec: the task name or the file stem, plus `.dmp.json`, in the current
/// folder (`task:task2` -> `task2.dmp.json`, `demos/a.mcap` -> `a.dmp.json`).
pub fn default_model_path(spec: &str) -> PathBuf {
    let name = spec.strip_prefix("task:").unwrap_or(spec);
    let stem = std::path::Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "demo".into());
    PathBuf::from(format!("{stem}.dmp.json"))
}
