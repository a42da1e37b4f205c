//! Tasks as data: a teacher's path of the object as keyframes of its pose relative to the start, smoothly
//! interpolated. `data/tasks/task1.json` and `task2.json` are embedded in the binary.

use super::demo::Demo;
use super::pose::apply_offset;
use crate::{Error, Result};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Current task file version.
pub const TASK_VERSION: u32 = 1;

/// One keyframe: time and the object pose relative to its start (palm-frame offset, see
/// [`super::pose::apply_offset`]): position offset (m) and roll-pitch-yaw (rad, `R = Rz(y) Ry(p) Rx(r)`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    /// Time, seconds from the start.
    pub t: f64,
    /// Position offset, metres.
    pub position: [f64; 3],
    /// Rotation offset as roll, pitch, yaw, radians.
    pub rpy: [f64; 3],
}

/// A task file (`data/tasks/*.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskFile {
    /// Format version (1).
    pub version: u32,
    /// Task name.
    pub name: String,
    /// What the teacher does.
    #[serde(default)]
    pub description: String,
    /// Duration, seconds (the last keyframe's time).
    pub duration: f64,
    /// Keyframes, first at t = 0 with a zero offset, strictly increasing times.
    pub keyframes: Vec<Keyframe>,
}

/// Most keyframes a task may have.
pub const MAX_KEYFRAMES: usize = 10_000;
/// Largest keyframe offset from the start, per component, metres (a hand moves objects by centimetres).
pub const MAX_OFFSET_M: f64 = 10.0;
/// Largest keyframe roll, pitch or yaw, radians.
pub const MAX_ANGLE_RAD: f64 = 4.0 * std::f64::consts::PI;

/// A loaded, validated task with its interpolant.
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    /// The file contents.
    pub file: TaskFile,
    times: Vec<f64>,
    /// Per keyframe: position offset and rotation vector (log map of the rotation offset).
    points: Vec<[f64; 6]>,
    /// Per keyframe: velocities of the six coordinates (Catmull-Rom tangents, zero at the ends).
    tangents: Vec<[f64; 6]>,
}

const TASK1: &str = include_str!("../../data/tasks/task1.json");
const TASK2: &str = include_str!("../../data/tasks/task2.json");

/// Names of the embedded tasks.
pub const EMBEDDED: [&str; 2] = ["task1", "task2"];

impl Task {
    /// Loads a task file.
    pub fn load(path: &Path) -> Result<Task> {
        let f: TaskFile = crate::output::read_json_of(path, crate::kind::FileKind::Task)?;
        Task::from_file(f, &path.display().to_string())
    }

    /// An embedded task by name (`task1`, `task2`).
    pub fn embedded(name: &str) -> Result<Task> {
        let text = match name {
            "task1" => TASK1,
            "task2" => TASK2,
            _ => {
                return Err(Error::invalid_found(
                    "task",
                    "name",
                    format!("one of {}", EMBEDDED.join(", ")),
                    name,
                ))
            }
        };
        Task::parse(text, &format!("embedded task {name}"))
    }

    /// Resolves a task by name (an embedded task, optionally written `task:NAME`) or by path to a JSON file.
    pub fn resolve(spec: &str) -> Result<Task> {
        let name = spec.strip_prefix("task:").unwrap_or(spec);
        if EMBEDDED.contains(&name) || spec.starts_with("task:") {
            Task::embedded(name)
        } else {
            let path = Path::new(spec);
            if !path.exists() {
                return Err(Error::invalid_found(
                    "--task",
                    "task",
                    format!("one of {} or an existing task file", EMBEDDED.join(", ")),
                    spec,
                ));
            }
            Task::load(path)
        }
    }

    /// Parses and validates task JSON text; `source` names it in errors.
    pub fn parse(text: &str, source: &str) -> Result<Task> {
        let f: TaskFile = serde_json::from_str(text).map_err(|e| Error::Json {
            path: source.into(),
            message: e.to_string(),
        })?;
        Task::from_file(f, source)
    }

    fn from_file(f: TaskFile, source: &str) -> Result<Task> {
        if f.version != TASK_VERSION {
            return Err(Error::invalid_found(
                source,
                "version",
                format!("{TASK_VERSION}"),
                f.version,
            ));
        }
        crate::error::check_finite(source, "duration", &[f.duration])?;
        if f.duration > super::dynamics::MAX_DURATION {
            return Err(Error::invalid_found(
                source,
                "duration",
                format!("at most {:e} s", super::dynamics::MAX_DURATION),
                f.duration,
            ));
        }
        if f.keyframes.len() > MAX_KEYFRAMES {
            return Err(Error::invalid_found(
                source,
                "keyframes",
                format!("at most {MAX_KEYFRAMES} keyframes"),
                f.keyframes.len(),
            ));
        }
        if f.keyframes.len() < 2 {
            return Err(Error::invalid_found(
                source,
                "keyframes",
                "at least 2 keyframes",
                f.keyframes.len(),
            ));
        }
        for (i, k) in f.keyframes.iter().enumerate() {
            crate::error::check_finite(source, &format!("keyframes[{i}].t"), &[k.t])?;
            crate::error::check_finite(source, &format!("keyframes[{i}].position"), &k.position)?;
            crate::error::check_finite(source, &format!("keyframes[{i}].rpy"), &k.rpy)?;
            for (what, v, max) in [
                ("position", &k.position, MAX_OFFSET_M),
                ("rpy", &k.rpy, MAX_ANGLE_RAD),
            ] {
                if let Some(x) = v.iter().find(|x| x.abs() > max) {
                    return Err(Error::invalid_found(
                        source,
                        format!("keyframes[{i}].{what}"),
                        format!("components of magnitude at most {max}"),
                        x,
                    ));
                }
            }
            if i > 0 && k.t <= f.keyframes[i - 1].t {
                return Err(Error::invalid_found(
                    source,
                    format!("keyframes[{i}].t"),
                    "strictly increasing keyframe times",
                    k.t,
                ));
            }
        }
        let first = &f.keyframes[0];
        if first.t != 0.0 || first.position != [0.0; 3] || first.rpy != [0.0; 3] {
            return Err(Error::invalid(
                source,
                "keyframes[0]",
                "t = 0 with zero position and rpy (poses are relative to the start)",
            ));
        }
        let last_t = f.keyframes[f.keyframes.len() - 1].t;
        if (last_t - f.duration).abs() > 1e-9 || f.duration < super::demo::MIN_DURATION {
            return Err(Error::invalid_found(
                source,
                "duration",
                format!(
                    "the last keyframe's time and at least {} s",
                    super::demo::MIN_DURATION
                ),
                f.duration,
            ));
        }
        let times: Vec<f64> = f.keyframes.iter().map(|k| k.t).collect();
        let points: Vec<[f64; 6]> = f
            .keyframes
            .iter()
            .map(|k| {
                let r =
                    UnitQuaternion::from_euler_angles(k.rpy[0], k.rpy[1], k.rpy[2]).scaled_axis();
                [k.position[0], k.position[1], k.position[2], r.x, r.y, r.z]
            })
            .collect();
        let n = points.len();
        let tangents = (0..n)
            .map(|i| {
                let mut v = [0.0; 6];
                if i > 0 && i + 1 < n {
                    for (j, vj) in v.iter_mut().enumerate() {
                        *vj = (points[i + 1][j] - points[i - 1][j]) / (times[i + 1] - times[i - 1]);
                    }
                }
                v
            })
            .collect();
        Ok(Task {
            file: f,
            times,
            points,
            tangents,
        })
    }

    /// Duration, seconds.
    pub fn duration(&self) -> f64 {
        self.file.duration
    }

    /// Object pose relative to its start at time `t` (palm-frame offset; clamped to [0, duration]).
    /// Between keyframes each of the six coordinates (position, rotation vector) follows a quintic
    /// Hermite segment with Catmull-Rom velocities and zero acceleration at the keyframes (zero velocity
    /// at the first and last): C2, minimum-jerk between two rests, and for a rotation about one fixed axis
    /// the same as slerp with that timing.
    pub fn pose_at(&self, t: f64) -> Isometry3<f64> {
        let t = t.clamp(0.0, self.duration());
        let n = self.times.len();
        let k = self.times.partition_point(|&x| x <= t).clamp(1, n - 1);
        let (t0, t1) = (self.times[k - 1], self.times[k]);
        let h = t1 - t0;
        let u = ((t - t0) / h).clamp(0.0, 1.0);
        // quintic Hermite basis with zero end accelerations
        let (u2, u3, u4, u5) = (u * u, u * u * u, u.powi(4), u.powi(5));
        let h00 = 1.0 - 10.0 * u3 + 15.0 * u4 - 6.0 * u5;
        let h01 = 10.0 * u3 - 15.0 * u4 + 6.0 * u5;
        let h10 = u - 6.0 * u3 + 8.0 * u4 - 3.0 * u5;
        let h11 = -4.0 * u3 + 7.0 * u4 - 3.0 * u5;
        let _ = u2;
        let mut c = [0.0; 6];
        for (j, cj) in c.iter_mut().enumerate() {
            *cj = h00 * self.points[k - 1][j]
                + h01 * self.points[k][j]
                + h * (h10 * self.tangents[k - 1][j] + h11 * self.tangents[k][j]);
        }
        Isometry3::from_parts(
            Translation3::new(c[0], c[1], c[2]),
            UnitQuaternion::from_scaled_axis(Vector3::new(c[3], c[4], c[5])),
        )
    }

    /// An ideal demonstration: the task sampled at `rate` Hz (plus the end) starting from `start`.
    pub fn sample_from(&self, start: &Isometry3<f64>, rate: f64) -> Demo {
        let (t, _) = super::dynamics::sample_times(self.duration(), rate, 1.0);
        let poses = t
            .iter()
            .map(|&t| apply_offset(start, &self.pose_at(t)))
            .collect();
        Demo { t, poses }
    }

    /// An ideal demonstration from the identity start pose, sampled at `rate` Hz.
    pub fn sample(&self, rate: f64) -> Demo {
        self.sample_from(&Isometry3::identity(), rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_tasks_load_and_hit_keyframes() {
        for name in EMBEDDED {
            let task = Task::embedded(name).unwrap();
            assert_eq!(task.duration(), 16.0);
            for k in &task.file.keyframes {
                let p = task.pose_at(k.t);
                let q = UnitQuaternion::from_euler_angles(k.rpy[0], k.rpy[1], k.rpy[2]);
                assert!((p.translation.vector - Vector3::from(k.position)).norm() < 1e-12);
                assert!(p.rotation.angle_to(&q) < 1e-12);
            }
            let d = task.sample(100.0);
            assert_eq!(d.t.len(), 1601);
            d.validate(name).unwrap();
        }
    }

    #[test]
    fn task_character() {
        // task 1: mostly translation (>= 1.5 cm, < 10 deg); task 2: mostly rotation (>= 20 deg, <= 2 cm).
        let t1 = Task::embedded("task1").unwrap().pose_at(16.0);
        let t2 = Task::embedded("task2").unwrap().pose_at(16.0);
        assert!(t1.translation.vector.norm() >= 0.015);
        assert!(t1.rotation.angle() < 10f64.to_radians());
        assert!(t2.translation.vector.norm() <= 0.02);
        assert!(t2.rotation.angle() >= 20f64.to_radians());
    }

    #[test]
    fn bad_task_files() {
        let e = Task::parse(
            r#"{"version":2,"name":"x","duration":16,"keyframes":[]}"#,
            "t.json",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("version"), "{e}");
        let e = Task::parse(
            r#"{"version":1,"name":"x","duration":16,"keyframes":[{"t":0,"position":[0,0,0],"rpy":[0,0,0]},{"t":0,"position":[0,0,0],"rpy":[0,0,0]}]}"#,
            "t.json",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("keyframes[1].t"), "{e}");
        let e = Task::parse(r#"{"version":1,"name":"x","duration":16}"#, "t.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("keyframes"), "{e}");
        assert!(Task::resolve("task:nope").is_err());
    }
}
