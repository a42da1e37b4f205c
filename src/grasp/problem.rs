//! GFO problem files (`hx gfo PROBLEM.json`): reading, validation, solving and the report.
//!
//! Format (version 1; a missing `"version"` is read as version 1, since the first files had none):
//!
//! ```json
//! {"version": 1,
//!  "contacts": [{"p": [0.04, 0, 0], "n": [-1, 0, 0], "mu": 0.6}, {"p": [-0.04, 0, 0], "n": [1, 0, 0]}],
//!  "mu": 0.5, "f_min": 1.0, "f_max": 10.0, "wrench": [0, 0, -2.0, 0, 0, 0]}
//! ```
//!
//! `p`: contact position relative to the object frame origin (m); `n`: inward surface normal (into the
//! object; need not be unit, nonzero); `mu`: per-contact friction coefficient (> 0), defaults to the top-level
//! `mu`; `f_min`/`f_max`: force bounds (N, `0 <= f_min <= f_max`, `f_max > 0`); `wrench`: optional external
//! wrench `[fx, fy, fz, tx, ty, tz]` (N, N m) on the object that the contacts resist (default zero).
//! At least 2 contacts, pairwise at least 1 micrometre apart. Unknown fields are rejected.

use super::gfo::{Contact, GfoBounds, GfoFallback, GfoResiduals, GfoResult, GfoSolver, GfoStatus};
use super::matrix::normal_tangential;
use crate::error::{check_finite, Error, Result};
use nalgebra::{Vector3, Vector6};
use std::path::Path;

/// The problem file format version this module reads and writes.
pub const PROBLEM_VERSION: u64 = 1;

/// Smallest allowed distance (m) between two contacts of a problem file.
const MIN_CONTACT_SEPARATION: f64 = 1e-6;

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProblem {
    version: Option<u64>,
    contacts: Option<Vec<RawContact>>,
    mu: Option<f64>,
    f_min: Option<f64>,
    f_max: Option<f64>,
    wrench: Option<Vec<f64>>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawContact {
    p: Option<Vec<f64>>,
    n: Option<Vec<f64>>,
    mu: Option<f64>,
}

/// A validated GFO problem.
#[derive(Debug, Clone, PartialEq)]
pub struct GfoProblem {
    /// The contacts, normals normalised, each with its friction coefficient resolved.
    pub contacts: Vec<Contact>,
    /// Force bounds.
    pub bounds: GfoBounds,
    /// External wrench on the object to resist (N, N m).
    pub wrench: Vector6<f64>,
}

impl GfoProblem {
    /// Solves the problem with a fresh [`GfoSolver`].
    pub fn solve(&self) -> Result<GfoResult> {
        GfoSolver::new(self.contacts.len())?.solve(&self.contacts, &self.bounds, &self.wrench)
    }
}

/// Reads and validates a problem file; errors name the file and the field.
pub fn load(path: &Path) -> Result<GfoProblem> {
    let raw: RawProblem = crate::output::read_json_of(path, crate::kind::FileKind::GfoProblem)?;
    validate(&path.display().to_string(), raw)
}

/// Parses and validates problem JSON text; `source_name` names it in errors.
pub fn parse(source_name: &str, text: &str) -> Result<GfoProblem> {
    let raw: RawProblem = serde_json::from_str(text).map_err(|e| Error::Json {
        path: source_name.into(),
        message: e.to_string(),
    })?;
    validate(source_name, raw)
}

fn vec3(src: &str, field: &str, v: Option<Vec<f64>>) -> Result<Vector3<f64>> {
    let v = v.ok_or_else(|| Error::invalid(src, field, "a 3-vector [x, y, z]"))?;
    if v.len() != 3 {
        return Err(Error::invalid_found(
            src,
            field,
            "a 3-vector [x, y, z]",
            format!("{} numbers", v.len()),
        ));
    }
    check_finite(src, field, &v)?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

fn validate(src: &str, raw: RawProblem) -> Result<GfoProblem> {
    if let Some(v) = raw.version {
        if v != PROBLEM_VERSION {
            return Err(Error::invalid_found(src, "version", "1 (or absent)", v));
        }
    }
    let default_mu = raw.mu;
    if let Some(mu) = default_mu {
        check_mu(src, "mu", mu)?;
    }
    let raw_contacts = raw
        .contacts
        .ok_or_else(|| Error::invalid(src, "contacts", "a list of at least 2 contacts"))?;
    if raw_contacts.len() < 2 {
        return Err(Error::invalid_found(
            src,
            "contacts",
            "at least 2 contacts",
            raw_contacts.len(),
        ));
    }
    let mut contacts = Vec::with_capacity(raw_contacts.len());
    for (i, c) in raw_contacts.into_iter().enumerate() {
        let p = vec3(src, &format!("contacts[{i}].p"), c.p)?;
        let n = vec3(src, &format!("contacts[{i}].n"), c.n)?;
        let norm = n.norm();
        if !(norm.is_finite() && norm >= 1e-12) {
            return Err(Error::invalid_found(
                src,
                format!("contacts[{i}].n"),
                "a nonzero normal of finite length",
                format!("[{}, {}, {}]", n.x, n.y, n.z),
            ));
        }
        let mu = match (c.mu, default_mu) {
            (Some(m), _) => {
                check_mu(src, &format!("contacts[{i}].mu"), m)?;
                m
            }
            (None, Some(m)) => m,
            (None, None) => {
                return Err(Error::invalid(
                    src,
                    format!("contacts[{i}].mu"),
                    "a friction coefficient > 0 (here or as the top-level `mu`)",
                ))
            }
        };
        for (j, other) in contacts.iter().enumerate() {
            let o: &Contact = other;
            if (o.p - p).norm() < MIN_CONTACT_SEPARATION {
                return Err(Error::invalid(
                    src,
                    format!("contacts[{i}].p"),
                    format!("a position distinct from contacts[{j}].p (coincident contacts)"),
                ));
            }
        }
        contacts.push(Contact::new(p, n / norm, mu));
    }
    let f_min = raw
        .f_min
        .ok_or_else(|| Error::invalid(src, "f_min", "a lower force bound (N)"))?;
    let f_max = raw
        .f_max
        .ok_or_else(|| Error::invalid(src, "f_max", "an upper force bound (N)"))?;
    check_finite(src, "f_min", &[f_min])?;
    check_finite(src, "f_max", &[f_max])?;
    if f_min < 0.0 {
        return Err(Error::invalid_found(
            src,
            "f_min",
            "a force >= 0 (N)",
            f_min,
        ));
    }
    if f_max <= 0.0 {
        return Err(Error::invalid_found(src, "f_max", "a force > 0 (N)", f_max));
    }
    if f_min > f_max {
        return Err(Error::invalid_found(
            src,
            "f_min",
            format!("at most f_max ({f_max})"),
            f_min,
        ));
    }
    let wrench = match raw.wrench {
        None => Vector6::zeros(),
        Some(w) => {
            if w.len() != 6 {
                return Err(Error::invalid_found(
                    src,
                    "wrench",
                    "6 numbers [fx, fy, fz, tx, ty, tz]",
                    format!("{} numbers", w.len()),
                ));
            }
            check_finite(src, "wrench", &w)?;
            Vector6::from_column_slice(&w)
        }
    };
    Ok(GfoProblem {
        contacts,
        bounds: GfoBounds { f_min, f_max },
        wrench,
    })
}

fn check_mu(src: &str, field: &str, mu: f64) -> Result<()> {
    check_finite(src, field, &[mu])?;
    if mu <= 0.0 {
        return Err(Error::invalid_found(
            src,
            field,
            "a friction coefficient > 0",
            mu,
        ));
    }
    Ok(())
}

/// One contact's line of the report.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ContactReport {
    /// Position (m).
    pub p: Vector3<f64>,
    /// Unit inward normal.
    pub n: Vector3<f64>,
    /// Friction coefficient.
    pub mu: f64,
    /// Force on the object (N).
    pub force: Vector3<f64>,
    /// `||f||` (N).
    pub magnitude: f64,
    /// Normal part `f.n` (N).
    pub normal: f64,
    /// Tangential part `||f - (f.n) n||` (N).
    pub tangential: f64,
}

/// The `hx gfo` report (its `--json` output).
#[derive(Debug, Clone, serde::Serialize)]
pub struct GfoReport {
    /// Report format version (1).
    pub version: u64,
    /// `solved`, `infeasible` or `failed`.
    pub status: GfoStatus,
    /// True when the forces are the fallback, not an optimum.
    pub fallback: bool,
    /// Which fallback (`least-violation` or `centre-bound`), null when solved.
    pub fallback_kind: Option<GfoFallback>,
    /// Clarabel's status word.
    pub solver_status: String,
    /// `sum ||f_i||` (N).
    pub objective: f64,
    /// Constraint violations of the forces.
    pub residuals: GfoResiduals,
    /// Wall time of the solve (s).
    pub solve_time_s: f64,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Force bounds used.
    pub bounds: GfoBounds,
    /// External wrench resisted.
    pub wrench: Vector6<f64>,
    /// Per-contact results.
    pub contacts: Vec<ContactReport>,
}

/// Builds the report of a solved (or fallen-back) problem.
pub fn report(problem: &GfoProblem, result: &GfoResult) -> GfoReport {
    let contacts = problem
        .contacts
        .iter()
        .zip(&result.forces)
        .map(|(c, f)| {
            let (normal, tangential) = normal_tangential(f, &c.n);
            ContactReport {
                p: c.p,
                n: c.n,
                mu: c.mu,
                force: *f,
                magnitude: f.norm(),
                normal,
                tangential,
            }
        })
        .collect();
    GfoReport {
        version: PROBLEM_VERSION,
        status: result.status,
        fallback: result.fallback,
        fallback_kind: result.fallback_kind,
        solver_status: result.solver_status.clone(),
        objective: result.objective,
        residuals: result.residuals,
        solve_time_s: result.solve_time.as_secs_f64(),
        iterations: result.iterations,
        bounds: problem.bounds,
        wrench: problem.wrench,
        contacts,
    }
}

impl GfoReport {
    /// Human-readable table (forces in N, solve time in microseconds, labelled).
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "status: {}{} (clarabel: {}, {} iterations, {:.1} us)",
            self.status,
            match self.fallback_kind {
                Some(GfoFallback::LeastViolation) =>
                    " -- FALLBACK forces (least violation: inside the cones and bounds, wrench not balanced), not an optimum",
                Some(GfoFallback::CentreBound) =>
                    " -- FALLBACK forces (centre-bound, balanced), not an optimum",
                Some(GfoFallback::LastGood) =>
                    " -- FALLBACK forces (the last good ones: the iteration budget ran out), not an optimum",
                None => "",
            },
            self.solver_status,
            self.iterations,
            self.solve_time_s * 1e6
        );
        let _ = writeln!(
            s,
            "{:>3}  {:>9} {:>9} {:>9}  {:>8}  {:>8}  {:>8}  {:>6}  {:>5}",
            "#", "fx (N)", "fy (N)", "fz (N)", "|f| (N)", "fn (N)", "|ft| (N)", "ft/fn", "mu"
        );
        for (i, c) in self.contacts.iter().enumerate() {
            let ratio = if c.normal > 0.0 {
                c.tangential / c.normal
            } else {
                f64::INFINITY
            };
            let _ = writeln!(
                s,
                "{:>3}  {:>9.4} {:>9.4} {:>9.4}  {:>8.4}  {:>8.4}  {:>8.4}  {:>6.3}  {:>5.3}",
                i,
                c.force.x,
                c.force.y,
                c.force.z,
                c.magnitude,
                c.normal,
                c.tangential,
                ratio,
                c.mu
            );
        }
        let _ = writeln!(s, "objective sum |f|: {:.6} N", self.objective);
        let _ = writeln!(
            s,
            "residuals: wrench {:.2e} (N, N m), cone {:.2e} N, lower bound {:.2e} N, upper bound {:.2e} N",
            self.residuals.wrench, self.residuals.cone, self.residuals.lower, self.residuals.upper
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = r#"{"contacts":[{"p":[0.04,0,0],"n":[-2,0,0]},{"p":[-0.04,0,0],"n":[1,0,0],"mu":0.8}],
        "mu":0.5,"f_min":1.0,"f_max":10.0}"#;

    #[test]
    fn reads_a_problem_without_version_as_version_1() {
        let p = parse("t.json", OK).unwrap();
        assert_eq!(p.contacts.len(), 2);
        assert_eq!(p.contacts[0].n, -Vector3::x());
        assert_eq!(p.contacts[0].mu, 0.5);
        assert_eq!(p.contacts[1].mu, 0.8);
        assert_eq!(p.wrench, Vector6::zeros());
        let r = p.solve().unwrap();
        assert_eq!(r.status, GfoStatus::Solved);
        let rep = report(&p, &r);
        assert!((rep.contacts[0].normal - 1.0).abs() < 1e-6);
        assert!(rep.to_text().contains("solved"));
    }

    fn err(text: &str) -> String {
        let e = parse("t.json", text).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        e.to_string()
    }

    #[test]
    fn malformed_problems_name_the_field() {
        assert!(err(&OK.replace("\"f_min\":1.0,", "")).contains("f_min"));
        assert!(err(&OK.replace("[-2,0,0]", "[0,0,0]")).contains("contacts[0].n"));
        assert!(err(&OK.replace("\"mu\":0.5,", "")).contains("contacts[0].mu"));
        assert!(err(&OK.replace("\"mu\":0.8", "\"mu\":0")).contains("contacts[1].mu"));
        assert!(err(&OK.replace("10.0", "0.5")).contains("f_min"));
        assert!(err(&OK.replace("[0.04,0,0]", "[0.04,0]")).contains("contacts[0].p"));
        assert!(err(&OK.replace("[-0.04,0,0]", "[0.04,0,0]")).contains("coincident"));
        assert!(err(&OK.replace("\"mu\":0.5", "\"version\":2,\"mu\":0.5")).contains("version"));
        assert!(err(&OK.replace("\"mu\":0.5", "\"wrench\":[1,2],\"mu\":0.5")).contains("wrench"));
        assert!(err(&OK.replace("\"mu\":0.5", "\"mu\":NaN")).contains("t.json"));
        assert!(err(&OK.replace("\"mu\":0.5", "\"muu\":0.5")).contains("muu"));
        let one = r#"{"contacts":[{"p":[0,0,0],"n":[1,0,0]}],"mu":0.5,"f_min":1,"f_max":2}"#;
        assert!(err(one).contains("at least 2 contacts"));
    }
}
