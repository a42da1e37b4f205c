//! Files: the `*.dmp.json` model, the reproduced trajectory JSON and pose JSON (`--start`, `--goal`).
//! Formats are documented in `docs/dmp.md`.

use super::demo::Demo;
use super::dynamics::{Basis, Constants};
use super::pose::{Encoding, PoseDmp};
use crate::{Error, Result};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Model file version.
pub const MODEL_VERSION: u32 = 1;
/// Trajectory file version.
pub const TRAJECTORY_VERSION: u32 = 1;

/// Largest magnitude of a forcing weight in a model file (learned weights of hx's demos are below 1e4).
pub const MAX_WEIGHT: f64 = 1e9;

/// A pose as JSON: `{"position": [x, y, z], "quaternion": [x, y, z, w]}` or `{"position": [..], "rpy": [r, p, y]}`
/// (metres, radians, `R = Rz(y) Ry(p) Rx(r)`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseJson {
    /// Position, metres.
    pub position: [f64; 3],
    /// Orientation quaternion x, y, z, w.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quaternion: Option<[f64; 4]>,
    /// Orientation roll, pitch, yaw, radians.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpy: Option<[f64; 3]>,
}

impl PoseJson {
    /// From a pose (quaternion form).
    pub fn from_isometry(p: &Isometry3<f64>) -> PoseJson {
        let v = p.translation.vector;
        let q = p.rotation.coords;
        PoseJson {
            position: [v.x, v.y, v.z],
            quaternion: Some([q.x, q.y, q.z, q.w]),
            rpy: None,
        }
    }

    /// Validates and converts (exactly one of `quaternion`, `rpy`; the quaternion within 1 % of unit norm,
    /// normalised).
    pub fn to_isometry(&self, source: &str, field: &str) -> Result<Isometry3<f64>> {
        crate::error::check_finite(source, &format!("{field}.position"), &self.position)?;
        let rot =
            match (&self.quaternion, &self.rpy) {
                (Some(q), None) => {
                    crate::error::check_finite(source, &format!("{field}.quaternion"), q)?;
                    let qq = Quaternion::new(q[3], q[0], q[1], q[2]);
                    let n = qq.norm();
                    if !(0.99..=1.01).contains(&n) {
                        return Err(Error::invalid_found(
                            source,
                            format!("{field}.quaternion"),
                            "a unit quaternion [x, y, z, w] (norm within 1 % of 1)",
                            format!("norm {n}"),
                        ));
                    }
                    UnitQuaternion::from_quaternion(qq)
                }
                (None, Some(r)) => {
                    crate::error::check_finite(source, &format!("{field}.rpy"), r)?;
                    UnitQuaternion::from_euler_angles(r[0], r[1], r[2])
                }
                _ => return Err(Error::invalid(
                    source,
                    field,
                    "exactly one of `quaternion` [x, y, z, w] or `rpy` [r, p, y] beside `position`",
                )),
            };
        Ok(Isometry3::from_parts(
            Translation3::new(self.position[0], self.position[1], self.position[2]),
            rot,
        ))
    }
}

/// Parses a pose given inline (text starting with `{`) or as a path to a JSON file; `what` names the
/// argument (e.g. `--goal`).
pub fn parse_pose_arg(arg: &str, what: &str) -> Result<Isometry3<f64>> {
    let (p, source): (PoseJson, String) = if arg.trim_start().starts_with('{') {
        let p = serde_json::from_str(arg).map_err(|e| Error::Json {
            path: what.into(),
            message: e.to_string(),
        })?;
        (p, what.to_string())
    } else {
        (crate::output::read_json(Path::new(arg))?, arg.to_string())
    };
    p.to_isometry(&source, what)
}

/// The demonstration stored in a model (for the reproduction error without the original file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoRecord {
    /// Where the demo came from (file, `task:NAME`).
    pub source: String,
    /// First pose.
    pub start: PoseJson,
    /// Last pose.
    pub goal: PoseJson,
    /// Sample times, seconds from 0.
    pub t: Vec<f64>,
    /// Positions, metres.
    pub position: Vec<[f64; 3]>,
    /// Quaternions x, y, z, w.
    pub quaternion: Vec<[f64; 4]>,
}

/// The `*.dmp.json` model file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Format version (1).
    pub version: u32,
    /// Always `hx.dmp`.
    pub kind: String,
    /// `axes` (9 DMPs) or `quaternion`.
    pub encoding: Encoding,
    /// Basis functions per dimension.
    pub basis: usize,
    /// Formulation constants.
    pub constants: Constants,
    /// Amplitude scaling of the forcing term: always `none` in version 1 (see docs/dmp.md).
    pub amplitude_scaling: String,
    /// Demonstrated duration (default tau), seconds.
    pub duration: f64,
    /// Start state y0: 9 numbers (position, x axis, z axis) or 7 (position, quaternion x y z w).
    pub y0: Vec<f64>,
    /// Goal state, same layout as `y0`.
    pub goal: Vec<f64>,
    /// Forcing weights: 9 rows (axes) or 6 rows (position, angular) of `basis` numbers.
    pub weights: Vec<Vec<f64>>,
    /// The demonstration.
    pub demo: DemoRecord,
}

fn state_of(enc: Encoding, p: &Isometry3<f64>) -> Vec<f64> {
    match enc {
        Encoding::Axes => super::pose::axes_state(p).to_vec(),
        Encoding::Quaternion => {
            let v = p.translation.vector;
            let q = p.rotation.coords;
            vec![v.x, v.y, v.z, q.x, q.y, q.z, q.w]
        }
    }
}

fn pose_of(enc: Encoding, y: &[f64], source: &str, field: &str) -> Result<Isometry3<f64>> {
    let p = Translation3::new(y[0], y[1], y[2]);
    let rot = match enc {
        Encoding::Axes => super::demo::rotation_from_axes(
            &Vector3::new(y[3], y[4], y[5]),
            &Vector3::new(y[6], y[7], y[8]),
        )
        .ok_or_else(|| Error::invalid(source, field, "non-zero, non-parallel x and z axes"))?,
        Encoding::Quaternion => {
            PoseJson {
                position: [y[0], y[1], y[2]],
                quaternion: Some([y[3], y[4], y[5], y[6]]),
                rpy: None,
            }
            .to_isometry(source, field)?
            .rotation
        }
    };
    Ok(Isometry3::from_parts(p, rot))
}

impl ModelFile {
    /// Builds the file contents from a learned DMP and the demo it was learned from.
    pub fn new(dmp: &PoseDmp, demo: &Demo, source: &str) -> ModelFile {
        let d = demo.rebased();
        ModelFile {
            version: MODEL_VERSION,
            kind: "hx.dmp".into(),
            encoding: dmp.encoding,
            basis: dmp.basis.len(),
            constants: dmp.constants,
            amplitude_scaling: "none".into(),
            duration: dmp.duration,
            y0: state_of(dmp.encoding, &dmp.start),
            goal: state_of(dmp.encoding, &dmp.goal),
            weights: dmp.weights.clone(),
            demo: DemoRecord {
                source: source.into(),
                start: PoseJson::from_isometry(&dmp.start),
                goal: PoseJson::from_isometry(&dmp.goal),
                t: d.t.clone(),
                position: d
                    .poses
                    .iter()
                    .map(|p| p.translation.vector.into())
                    .collect(),
                quaternion: d
                    .poses
                    .iter()
                    .map(|p| {
                        let q = p.rotation.coords;
                        [q.x, q.y, q.z, q.w]
                    })
                    .collect(),
            },
        }
    }

    /// Validates the contents (`source` names the file) and returns the DMP and the stored demo.
    pub fn to_dmp(&self, source: &str) -> Result<(PoseDmp, Demo)> {
        if self.version != MODEL_VERSION {
            return Err(Error::invalid_found(
                source,
                "version",
                format!("{MODEL_VERSION}"),
                self.version,
            ));
        }
        if self.kind != "hx.dmp" {
            return Err(Error::invalid_found(source, "kind", "`hx.dmp`", &self.kind));
        }
        if self.amplitude_scaling != "none" {
            return Err(Error::invalid_found(
                source,
                "amplitude_scaling",
                "`none`",
                &self.amplitude_scaling,
            ));
        }
        self.constants.validate(source)?;
        if !(2..=super::dynamics::MAX_BASIS).contains(&self.basis) {
            return Err(Error::invalid_found(
                source,
                "basis",
                format!("2 to {}", super::dynamics::MAX_BASIS),
                self.basis,
            ));
        }
        let max_t = super::dynamics::MAX_DURATION;
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= max_t) {
            return Err(Error::invalid_found(
                source,
                "duration",
                format!("a duration in (0, {max_t:e}] s"),
                self.duration,
            ));
        }
        let enc = self.encoding;
        for (field, v) in [("y0", &self.y0), ("goal", &self.goal)] {
            if v.len() != enc.state_dims() {
                return Err(Error::invalid_found(
                    source,
                    field,
                    format!(
                        "{} numbers for the {} encoding",
                        enc.state_dims(),
                        enc.name()
                    ),
                    v.len(),
                ));
            }
            crate::error::check_finite(source, field, v)?;
        }
        if self.weights.len() != enc.forcing_dims() {
            return Err(Error::invalid_found(
                source,
                "weights",
                format!(
                    "{} rows for the {} encoding",
                    enc.forcing_dims(),
                    enc.name()
                ),
                self.weights.len(),
            ));
        }
        for (i, row) in self.weights.iter().enumerate() {
            if row.len() != self.basis {
                return Err(Error::invalid_found(
                    source,
                    format!("weights[{i}]"),
                    format!("{} numbers (basis)", self.basis),
                    row.len(),
                ));
            }
            crate::error::check_finite(source, &format!("weights[{i}]"), row)?;
            if let Some((j, w)) = row.iter().enumerate().find(|(_, w)| w.abs() > MAX_WEIGHT) {
                return Err(Error::invalid_found(
                    source,
                    format!("weights[{i}][{j}]"),
                    format!("a forcing weight of magnitude at most {MAX_WEIGHT:e}"),
                    w,
                ));
            }
        }
        let start = pose_of(enc, &self.y0, source, "y0")?;
        let goal = pose_of(enc, &self.goal, source, "goal")?;
        let d = &self.demo;
        d.start.to_isometry(source, "demo.start")?;
        d.goal.to_isometry(source, "demo.goal")?;
        if d.position.len() != d.t.len() || d.quaternion.len() != d.t.len() {
            return Err(Error::invalid_found(
                source,
                "demo",
                format!("as many positions and quaternions as times ({})", d.t.len()),
                format!(
                    "{} positions, {} quaternions",
                    d.position.len(),
                    d.quaternion.len()
                ),
            ));
        }
        let mut poses = Vec::with_capacity(d.t.len());
        for (k, (p, q)) in d.position.iter().zip(&d.quaternion).enumerate() {
            poses.push(
                PoseJson {
                    position: *p,
                    quaternion: Some(*q),
                    rpy: None,
                }
                .to_isometry(source, &format!("demo[{k}]"))?,
            );
        }
        let demo = Demo {
            t: d.t.clone(),
            poses,
        };
        demo.validate(&format!("{source}: demo"))?;
        let dmp = PoseDmp {
            encoding: enc,
            constants: self.constants,
            basis: Basis::new(&self.constants, self.basis),
            weights: self.weights.clone(),
            duration: self.duration,
            start,
            goal,
        };
        Ok((dmp, demo))
    }

    /// Reads and validates a model file.
    pub fn read(path: &Path) -> Result<(ModelFile, PoseDmp, Demo)> {
        let m: ModelFile = crate::output::read_json_of(path, crate::kind::FileKind::DmpModel)?;
        let (dmp, demo) = m.to_dmp(&path.display().to_string())?;
        Ok((m, dmp, demo))
    }

    /// Writes the model atomically; a non-finite number (weights, start, goal, duration) is an
    /// [`Error::Failed`] naming it, and nothing is written.
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut quantities: Vec<(String, &[f64])> = vec![
            ("duration".into(), std::slice::from_ref(&self.duration)),
            ("y0".into(), &self.y0),
            ("goal".into(), &self.goal),
        ];
        for (i, w) in self.weights.iter().enumerate() {
            quantities.push((format!("weights[{i}]"), w));
        }
        for (what, v) in quantities {
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(Error::failed(format!(
                    "{}: the learned model's {what} is not finite ({x}); nothing written",
                    path.display()
                )));
            }
        }
        crate::output::write_json_atomic(path, self)
    }
}

/// Checks that a rollout is finite: the first non-finite sample is an [`Error::Failed`] naming its time
/// and quantity (`hx reproduce` fails with exit 1 and writes nothing).
pub fn check_rollout_finite(t: &[f64], poses: &[Isometry3<f64>]) -> Result<()> {
    for (k, p) in poses.iter().enumerate() {
        let bad = if !p.translation.vector.iter().all(|x| x.is_finite()) {
            Some("position")
        } else if !p.rotation.coords.iter().all(|x| x.is_finite()) {
            Some("orientation")
        } else {
            None
        };
        if let Some(what) = bad {
            return Err(Error::failed(format!(
                "the rollout's {what} is not finite at sample {k} (t = {} s): the model's constants or \
                 weights make the DMP diverge",
                t.get(k).copied().unwrap_or(f64::NAN)
            )));
        }
    }
    Ok(())
}

/// One trajectory sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySample {
    /// Time, seconds from the start.
    pub t: f64,
    /// Position, metres.
    pub position: [f64; 3],
    /// Quaternion x, y, z, w.
    pub quaternion: [f64; 4],
}

/// The trajectory file written by `hx reproduce -o`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryFile {
    /// Format version (1).
    pub version: u32,
    /// Always `hx.trajectory`.
    pub kind: String,
    /// The model it was reproduced from.
    pub model: String,
    /// Output rate, Hz.
    pub rate: f64,
    /// Duration, seconds.
    pub duration: f64,
    /// Samples.
    pub samples: Vec<TrajectorySample>,
}

impl TrajectoryFile {
    /// From a rollout.
    pub fn new(model: &str, rate: f64, t: &[f64], poses: &[Isometry3<f64>]) -> TrajectoryFile {
        TrajectoryFile {
            version: TRAJECTORY_VERSION,
            kind: "hx.trajectory".into(),
            model: model.into(),
            rate,
            duration: t.last().copied().unwrap_or(0.0),
            samples: t
                .iter()
                .zip(poses)
                .map(|(t, p)| {
                    let q = p.rotation.coords;
                    TrajectorySample {
                        t: *t,
                        position: p.translation.vector.into(),
                        quaternion: [q.x, q.y, q.z, q.w],
                    }
                })
                .collect(),
        }
    }

    /// Reads and validates a trajectory file as a [`Demo`].
    pub fn read(path: &Path) -> Result<Demo> {
        let src = path.display().to_string();
        let f: TrajectoryFile =
            crate::output::read_json_of(path, crate::kind::FileKind::Trajectory)?;
        if f.version != TRAJECTORY_VERSION {
            return Err(Error::invalid_found(&src, "version", "1", f.version));
        }
        let mut t = Vec::new();
        let mut poses = Vec::new();
        for (k, s) in f.samples.iter().enumerate() {
            t.push(s.t);
            poses.push(
                PoseJson {
                    position: s.position,
                    quaternion: Some(s.quaternion),
                    rpy: None,
                }
                .to_isometry(&src, &format!("samples[{k}]"))?,
            );
        }
        let d = Demo { t, poses };
        d.validate(&src)?;
        Ok(d)
    }
}
