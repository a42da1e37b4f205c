//! Dynamical movement primitives: learning a demonstrated object trajectory and reproducing it
//! (paper Sec. IV-C; Ijspeert et al. 2013; Ude et al. 2014 for the quaternion encoding).
//!
//! - [`dynamics`]: canonical system, basis, transformation system, ridge fit (one scalar DMP per dimension).
//! - [`pose`]: [`PoseDmp`] with the paper's 9-DMP axes encoding or the quaternion encoding; learn, rollout.
//! - [`demo`]: [`Demo`] (virtual-frame trajectory), validation, resampling, averaging, DMPBBO text reader.
//! - [`task`]: [`Task`] keyframe files (`data/tasks/*.json`, embedded) sampled as ideal demonstrations.
//! - [`model`]: the `*.dmp.json` model file, the trajectory file and pose JSON.
//! - [`ros`]: CDR decoders for ROS 2 `sensor_msgs/msg/JointState` and `geometry_msgs/msg/PoseArray`.
//!
//! The formulation, every constant and the file formats are in `docs/dmp.md`.

pub mod demo;
pub mod dynamics;
pub mod model;
pub mod pose;
pub mod ros;
pub mod task;

pub use demo::Demo;
pub use dynamics::Constants;
pub use model::{ModelFile, PoseJson, TrajectoryFile};
pub use pose::{Drift, Encoding, LearnOptions, PoseDmp, PoseErrors, Rollout};
pub use task::Task;
