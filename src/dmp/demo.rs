//! Demonstrations: the virtual object frame's trajectory, its validation, resampling, averaging in phase,
//! and the DMPBBO trajectory text reader.

use crate::{Error, Result};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use std::path::Path;

/// Shortest accepted demonstration, seconds.
pub const MIN_DURATION: f64 = 2.0;
/// Width of the box filter with which dense demos are thinned to the learning rate (s): 0.1 s. A recorded
/// 1 kHz demo's virtual frame carries about 0.1 mm of sensor noise per sample; thinned to 100 Hz by point
/// sampling (or a 10 ms box), the DMP learned from `hx record`'s demos reproduced them with 6.3 mm position
/// RMSE (the start transient), with a 40 ms box 1.4 mm, with 0.1 s 0.15 mm. The tasks' motions are below
/// 1 Hz, where a 0.1 s box attenuates by less than 2 %.
pub const THIN_WINDOW_S: f64 = 0.1;
/// Fewest accepted samples.
pub const MIN_SAMPLES: usize = 10;

/// A demonstration: times (s, strictly increasing) and poses of the virtual object frame (palm frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Demo {
    /// Sample times, seconds.
    pub t: Vec<f64>,
    /// Object-frame poses at those times.
    pub poses: Vec<Isometry3<f64>>,
}

impl Demo {
    /// Builds a demo from `(t, pose)` samples (e.g. the `/frame/virtual` messages of an hx log) and validates it.
    pub fn from_samples(source: &str, samples: Vec<(f64, Isometry3<f64>)>) -> Result<Demo> {
        let (t, poses) = samples.into_iter().unzip();
        let d = Demo { t, poses };
        d.validate(source)?;
        Ok(d)
    }

    /// Checks a demonstration: equal lengths, at least [`MIN_SAMPLES`] samples and [`MIN_DURATION`] seconds,
    /// finite values, strictly increasing time. `source` names the file in the error.
    pub fn validate(&self, source: &str) -> Result<()> {
        if self.t.len() != self.poses.len() {
            return Err(Error::invalid_found(
                source,
                "poses",
                format!("one pose per time stamp ({})", self.t.len()),
                self.poses.len(),
            ));
        }
        if self.t.len() < MIN_SAMPLES {
            return Err(Error::invalid_found(
                source,
                "samples",
                format!("at least {MIN_SAMPLES} samples"),
                self.t.len(),
            ));
        }
        for (k, (t, p)) in self.t.iter().zip(&self.poses).enumerate() {
            crate::error::check_finite(source, &format!("t[{k}]"), &[*t])?;
            let v = p.translation.vector;
            let q = p.rotation.coords;
            crate::error::check_finite(
                source,
                &format!("pose[{k}]"),
                &[v.x, v.y, v.z, q.x, q.y, q.z, q.w],
            )?;
            if k > 0 && *t <= self.t[k - 1] {
                return Err(Error::invalid_found(
                    source,
                    format!("t[{k}]"),
                    format!("strictly increasing time (after {})", self.t[k - 1]),
                    t,
                ));
            }
        }
        let dur = self.duration();
        if dur < MIN_DURATION {
            return Err(Error::invalid_found(
                source,
                "duration",
                format!("at least {MIN_DURATION} s"),
                format!("{dur} s"),
            ));
        }
        Ok(())
    }

    /// Duration `t_last - t_first`, seconds (0 when empty).
    pub fn duration(&self) -> f64 {
        match (self.t.first(), self.t.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Pose at time `t` (seconds since the first sample), interpolated (linear translation, slerp rotation),
    /// clamped at the ends.
    pub fn pose_at(&self, t: f64) -> Isometry3<f64> {
        let t0 = self.t[0];
        let tt = t + t0;
        let n = self.t.len();
        if tt <= t0 {
            return self.poses[0];
        }
        if tt >= self.t[n - 1] {
            return self.poses[n - 1];
        }
        let k = self.t.partition_point(|&x| x <= tt).clamp(1, n - 1);
        let u = (tt - self.t[k - 1]) / (self.t[k] - self.t[k - 1]);
        interpolate(&self.poses[k - 1], &self.poses[k], u)
    }

    /// Resampled at `rate` Hz from time 0 (times restart at 0); the last sample is the demo's last pose.
    /// Only used to thin dense demos: sparser demos should be used as recorded.
    pub fn resample(&self, rate: f64) -> Demo {
        let dur = self.duration();
        let n = (dur * rate + 1e-9).floor() as usize;
        let mut t: Vec<f64> = (0..=n).map(|k| k as f64 / rate).collect();
        if dur - t[n] > 1e-9 {
            t.push(dur);
        } else {
            t[n] = dur;
        }
        let poses = t.iter().map(|&x| self.pose_at(x)).collect();
        Demo { t, poses }
    }

    /// Thinned to `rate` Hz from time 0 (times restart at 0) with a box filter: each output sample is the mean
    /// of the input samples within `window / 2` (at least half an output period) of it (positions averaged,
    /// quaternions sign-aligned, summed and normalised), the window truncated at the ends. This is how a dense
    /// recorded demo (1 kHz, with sensor noise) is brought to the learning rate: point sampling keeps all of
    /// the noise, whose second differences then swamp the forcing term (see [`THIN_WINDOW_S`]).
    pub fn thin(&self, rate: f64, window: f64) -> Demo {
        let r = self.resample(rate);
        let t0 = self.t[0];
        let half = (0.5 * window).max(0.5 / rate);
        let mut lo = 0usize;
        let poses = r
            .t
            .iter()
            .zip(&r.poses)
            .map(|(&tk, centre)| {
                let (a, b) = (t0 + tk - half, t0 + tk + half);
                while lo < self.t.len() && self.t[lo] < a - 1e-12 {
                    lo += 1;
                }
                let q0 = centre.rotation.coords;
                let (mut p, mut q, mut n) = (Vector3::zeros(), nalgebra::Vector4::zeros(), 0usize);
                for (ti, pose) in self.t[lo..].iter().zip(&self.poses[lo..]) {
                    if *ti > b + 1e-12 {
                        break;
                    }
                    p += pose.translation.vector;
                    let c = pose.rotation.coords;
                    q += if c.dot(&q0) < 0.0 { -c } else { c };
                    n += 1;
                }
                if n == 0 {
                    return *centre;
                }
                Isometry3::from_parts(
                    Translation3::from(p / n as f64),
                    UnitQuaternion::from_quaternion(Quaternion::from(q)),
                )
            })
            .collect();
        Demo { t: r.t, poses }
    }

    /// The demo with times restarting at 0.
    pub fn rebased(&self) -> Demo {
        let t0 = self.t.first().copied().unwrap_or(0.0);
        Demo {
            t: self.t.iter().map(|t| t - t0).collect(),
            poses: self.poses.clone(),
        }
    }

    /// Sample rate estimate: `(n - 1) / duration`, Hz.
    pub fn rate(&self) -> f64 {
        (self.t.len().max(2) - 1) as f64 / self.duration().max(1e-12)
    }
}

/// Linear translation and slerp rotation between two poses, `u` in [0, 1].
pub fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, u: f64) -> Isometry3<f64> {
    let p = a.translation.vector.lerp(&b.translation.vector, u);
    let q = a
        .rotation
        .try_slerp(&b.rotation, u, 1e-12)
        .unwrap_or(a.rotation);
    Isometry3::from_parts(Translation3::from(p), q)
}

/// Averages several demonstrations in phase: each is sampled at `samples` equally spaced phases
/// `u = t / T_i` in [0, 1]; positions are averaged, rotations averaged in the tangent space of the first
/// demo's rotation (`q = q_1 exp(mean log(q_1^-1 q_i))`); the duration is the mean duration.
pub fn average_in_phase(demos: &[Demo], samples: usize) -> Result<Demo> {
    if demos.is_empty() {
        return Err(Error::invalid(
            "demonstrations",
            "demos",
            "at least one demonstration",
        ));
    }
    let samples = samples.max(MIN_SAMPLES);
    let dur = demos.iter().map(|d| d.duration()).sum::<f64>() / demos.len() as f64;
    let mut t = Vec::with_capacity(samples);
    let mut poses = Vec::with_capacity(samples);
    for k in 0..samples {
        let u = k as f64 / (samples - 1) as f64;
        let ps: Vec<Isometry3<f64>> = demos.iter().map(|d| d.pose_at(u * d.duration())).collect();
        let p = ps
            .iter()
            .fold(Vector3::zeros(), |a, x| a + x.translation.vector)
            / ps.len() as f64;
        let q1 = ps[0].rotation;
        let mean_log = ps.iter().fold(Vector3::zeros(), |a, x| {
            a + (q1.inverse() * x.rotation).scaled_axis()
        }) / ps.len() as f64;
        t.push(u * dur);
        poses.push(Isometry3::from_parts(
            Translation3::from(p),
            q1 * UnitQuaternion::from_scaled_axis(mean_log),
        ));
    }
    Ok(Demo { t, poses })
}

/// Rotation from an x axis and a z axis: x normalised, z made orthogonal to it by Gram-Schmidt and
/// normalised, `y = z x x`. `None` when an axis is (nearly) zero or the two are (nearly) parallel.
pub fn rotation_from_axes(x: &Vector3<f64>, z: &Vector3<f64>) -> Option<UnitQuaternion<f64>> {
    let xn = x.norm();
    if xn.is_nan() || xn <= 1e-9 {
        return None;
    }
    let xh = x / xn;
    let zo = z - xh * xh.dot(z);
    let zn = zo.norm();
    if zn.is_nan() || zn <= 1e-9 {
        return None;
    }
    let zh = zo / zn;
    let yh = zh.cross(&xh);
    let m = nalgebra::Matrix3::from_columns(&[xh, yh, zh]);
    Some(UnitQuaternion::from_rotation_matrix(
        &nalgebra::Rotation3::from_matrix_unchecked(m),
    ))
}

/// Reads a DMPBBO trajectory text file (see [`parse_dmpbbo`]).
pub fn read_dmpbbo(path: &Path) -> Result<Demo> {
    let bytes = crate::output::read_file(path)?;
    let text = String::from_utf8(bytes)
        .map_err(|_| Error::invalid(path.display().to_string(), "text", "UTF-8 text"))?;
    parse_dmpbbo(&text, &path.display().to_string())
}

/// Parses a DMPBBO trajectory text (`Trajectory::saveToFile`): one row per sample, whitespace separated,
/// `t y(D) yd(D) ydd(D)`, so `1 + 3 D` columns, with D = 3 (position; orientation identity), D = 7
/// (position + quaternion x y z w) or D = 9 (position + x axis + z axis of the rotation matrix). Blank lines
/// and lines starting with `#` are skipped. `yd` and `ydd` must be finite but are not used: velocities are
/// re-derived from the poses as for every other demo source.
pub fn parse_dmpbbo(text: &str, source: &str) -> Result<Demo> {
    let mut t = Vec::new();
    let mut poses = Vec::new();
    let mut cols_seen: Option<usize> = None;
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let field = format!("line {}", ln + 1);
        let vals: Vec<f64> = line
            .split_whitespace()
            .map(|s| s.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| Error::invalid_found(source, &field, "numbers", line))?;
        let cols = vals.len();
        let d = match cols {
            10 => 3,
            22 => 7,
            28 => 9,
            _ => {
                return Err(Error::invalid_found(
                    source,
                    &field,
                    "1 + 3 D columns with D = 3 (position), 7 (position + quaternion) or 9 (position + x and z axes), i.e. 10, 22 or 28",
                    format!("{cols} columns"),
                ))
            }
        };
        if let Some(c) = cols_seen {
            if c != cols {
                return Err(Error::invalid_found(
                    source,
                    &field,
                    format!("{c} columns like the rows before"),
                    cols,
                ));
            }
        }
        cols_seen = Some(cols);
        crate::error::check_finite(source, &field, &vals)?;
        let y = &vals[1..1 + d];
        let p = Vector3::new(y[0], y[1], y[2]);
        let q = match d {
            3 => UnitQuaternion::identity(),
            7 => {
                let q = Quaternion::new(y[6], y[3], y[4], y[5]);
                let n = q.norm();
                if !(0.9..=1.1).contains(&n) {
                    return Err(Error::invalid_found(
                        source,
                        format!("{field}: quaternion"),
                        "a unit quaternion (norm within 10 % of 1)",
                        format!("norm {n}"),
                    ));
                }
                UnitQuaternion::from_quaternion(q)
            }
            _ => rotation_from_axes(
                &Vector3::new(y[3], y[4], y[5]),
                &Vector3::new(y[6], y[7], y[8]),
            )
            .ok_or_else(|| {
                Error::invalid(
                    source,
                    format!("{field}: axes"),
                    "non-zero, non-parallel x and z axes",
                )
            })?,
        };
        t.push(vals[0]);
        poses.push(Isometry3::from_parts(Translation3::from(p), q));
    }
    let d = Demo { t, poses };
    d.validate(source)?;
    Ok(d)
}

/// Writes a demo as DMPBBO text with D = 7 (position + quaternion), derivatives by central differences.
pub fn format_dmpbbo(demo: &Demo) -> String {
    let n = demo.t.len();
    let cols: Vec<Vec<f64>> = (0..7)
        .map(|i| {
            demo.poses
                .iter()
                .map(|p| {
                    if i < 3 {
                        p.translation.vector[i]
                    } else {
                        p.rotation.coords[i - 3]
                    }
                })
                .collect()
        })
        .collect();
    let ders: Vec<(Vec<f64>, Vec<f64>)> = cols
        .iter()
        .map(|c| super::dynamics::derivatives(&demo.t, c))
        .collect();
    let mut s = String::new();
    for k in 0..n {
        let mut row = vec![demo.t[k]];
        row.extend(cols.iter().map(|c| c[k]));
        row.extend(ders.iter().map(|d| d.0[k]));
        row.extend(ders.iter().map(|d| d.1[k]));
        let line: Vec<String> = row.iter().map(|v| format!("{v:.17e}")).collect();
        s.push_str(&line.join(" "));
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line_demo(n: usize, dt: f64) -> Demo {
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let poses = t
            .iter()
            .map(|&t| {
                Isometry3::from_parts(
                    Translation3::new(0.01 * t, 0.0, 0.0),
                    UnitQuaternion::from_euler_angles(0.1 * t, 0.0, 0.0),
                )
            })
            .collect();
        Demo { t, poses }
    }

    #[test]
    fn validation_errors_name_the_problem() {
        let d = line_demo(5, 1.0);
        let e = d.validate("x.txt").unwrap_err().to_string();
        assert!(e.contains("at least 10 samples"), "{e}");
        let d = line_demo(20, 0.01);
        let e = d.validate("x.txt").unwrap_err().to_string();
        assert!(e.contains("at least 2 s"), "{e}");
        let mut d = line_demo(30, 0.1);
        d.t[7] = d.t[6];
        let e = d.validate("x.txt").unwrap_err().to_string();
        assert!(
            e.contains("t[7]") && e.contains("strictly increasing"),
            "{e}"
        );
        let mut d = line_demo(30, 0.1);
        d.t[3] = f64::NAN;
        let e = d.validate("x.txt").unwrap_err().to_string();
        assert!(e.contains("t[3]") && e.contains("finite"), "{e}");
        assert!(line_demo(30, 0.1).validate("x").is_ok());
    }

    #[test]
    fn dmpbbo_round_trip_and_columns() {
        let d = line_demo(40, 0.1);
        let text = format_dmpbbo(&d);
        let r = parse_dmpbbo(&text, "t.txt").unwrap();
        assert_eq!(r.t.len(), 40);
        for (a, b) in r.poses.iter().zip(&d.poses) {
            assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
            assert!(a.rotation.angle_to(&b.rotation) < 1e-9);
        }
        let e = parse_dmpbbo("0 1 2 3 4\n", "t.txt")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1") && e.contains("10, 22 or 28"), "{e}");
        let mut bad = text.clone();
        bad.push_str(&"nan ".repeat(22));
        let e = parse_dmpbbo(&bad, "t.txt").unwrap_err().to_string();
        assert!(e.contains("line 41") && e.contains("finite"), "{e}");
    }

    #[test]
    fn axes_rows_are_orthonormalised() {
        let q =
            rotation_from_axes(&Vector3::new(2.0, 0.0, 0.0), &Vector3::new(0.3, 0.0, 1.0)).unwrap();
        assert!(q.angle_to(&UnitQuaternion::identity()) < 1e-12);
        assert!(rotation_from_axes(&Vector3::x(), &Vector3::x()).is_none());
    }

    #[test]
    fn resample_and_average() {
        let d = line_demo(2001, 0.001);
        let r = d.resample(100.0);
        assert_eq!(r.t.len(), 201);
        assert!(
            (r.poses[200].translation.vector - d.poses[2000].translation.vector).norm() < 1e-15
        );
        let a = average_in_phase(&[d.clone(), d.resample(50.0)], 101).unwrap();
        assert_eq!(a.t.len(), 101);
        assert!((a.poses[50].translation.x - 0.01).abs() < 1e-12);
        assert!(average_in_phase(&[], 10).is_err());
    }
}
