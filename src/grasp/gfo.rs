//! Grasping force optimisation (paper Sec. IV-D, eq. 7) as a second-order cone program solved by clarabel,
//! with the solver's symbolic structure kept between calls for the control loop.
//!
//! # The problem as solved
//!
//! For contacts `i = 1..n` at `p_i` (relative to the object frame origin) with unit inward normals `n_i`
//! (pointing into the object: the direction of a pushing finger force) and friction coefficients `mu_i`:
//!
//! ```text
//! minimise    sum_i ||f_i||                                   (7a)
//! subject to  G h = -w_ext                                    (7b; w_ext = 0 is the paper's case)
//!             ||f_i - (f_i.n_i) n_i|| <= mu_i (f_i.n_i)        (7c, exact Coulomb cone)
//!             f_i.n_i >= b_low,   ||f_i|| <= b_up              (7d, see below)
//! ```
//!
//! `w_ext` is an external wrench acting on the object (e.g. gravity `[0, 0, -m g, 0, 0, 0]` at the frame
//! origin) that the contact forces must resist. Eq. 7c is written with a strict `<` and a ratio in the paper;
//! the closed cone (`<=`, multiplied out) is what an optimiser can attain and is the standard Coulomb model.
//!
//! **Lower bound.** Eq. 7d's `||f_i|| >= b_low` is non-convex (the outside of a ball). hx imposes the convex
//! normal-force bound `f_i.n_i >= b_low` instead. Inside the friction cone `||f_i|| >= f_i.n_i`, so every
//! solution satisfies the paper's bound too; the replacement is a (slightly conservative) inner
//! approximation: it asks at least `b_low` of *normal* force, which is what presses the finger on the object.
//!
//! **Conic form.** Each force is written in its contact basis `f_i = R_i y_i`, `R_i = [n_i t1_i t2_i]`
//! ([`super::normal_basis`]), with an epigraph variable `s_i`; the variables are `x = [y_1..y_n, s_1..s_n]`:
//! the zero cone holds `G R y = -w_ext`; a nonnegative cone holds `y_i0 >= b_low` and `s_i <= b_up`;
//! `(mu_i y_i0, y_i1, y_i2)` is a 3-D second-order cone (the exact friction cone) and `(s_i, y_i)` a 4-D one
//! (`s_i >= ||f_i||`, rotations keep norms). The objective is `sum s_i`. `s_i <= b_up` together with
//! `s_i >= ||f_i||` is exactly `||f_i|| <= b_up`. Lengths are scaled by the largest `||p_i||` and forces by
//! the expected force size (the larger of `b_low` and the external load per contact, at most `b_up`) so that
//! the data is of order one.
//!
//! **Structure reuse.** [`GfoSolver`] is built for a number of contacts; the sparsity pattern of the
//! constraint matrix (dense 6 x 3 blocks of `G R`, explicit zeros kept) depends only on `n`, so the clarabel
//! solver is set up once (presolve off, zeros kept, clarabel's own equilibration off so that a result never
//! depends on earlier calls) and each later call only overwrites the values (`update_A`, `update_b`).
//!
//! **Status and fallback.** [`GfoStatus::Solved`] is returned only when clarabel reports `Solved` or
//! `AlmostSolved` *and* the forces, checked independently, meet every constraint to [`GFO_TOLERANCE`];
//! `PrimalInfeasible`/`AlmostPrimalInfeasible` (a certificate of infeasibility) give
//! [`GfoStatus::Infeasible`]; anything else (iteration limit, numerical trouble, residuals too large) gives
//! [`GfoStatus::Failed`]. Each call first solves without clarabel's iterative refinement of the KKT solves
//! (a third faster); any outcome other than a checked solution is retried once with refinement on, and the
//! retry's outcome is the one reported. When not solved the result carries the flagged fallback (`fallback: true`): forces
//! pointing from each contact toward the object frame origin ("centre-bound", along `n_i` for a contact at
//! the origin), their magnitudes balanced by [`super::balance`] within `[b_low, b_up]`. The residuals
//! reported are always those of the forces returned.

use super::balance::balance;
use super::matrix::{net_wrench, normal_basis, normal_tangential, skew};
use crate::error::{check_finite, Error, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{Matrix3, Vector3, Vector6};
use std::time::{Duration, Instant};

/// Largest constraint residual (N or N m) a result may have to be reported [`GfoStatus::Solved`].
pub const GFO_TOLERANCE: f64 = 1e-6;

/// A hard point contact with friction.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Contact {
    /// Position relative to the object frame origin (m).
    pub p: Vector3<f64>,
    /// Inward surface normal (into the object). Need not be unit; must be nonzero.
    pub n: Vector3<f64>,
    /// Coulomb friction coefficient (> 0).
    pub mu: f64,
}

impl Contact {
    /// A contact at `p` with inward normal `n` and friction coefficient `mu`.
    pub fn new(p: Vector3<f64>, n: Vector3<f64>, mu: f64) -> Self {
        Contact { p, n, mu }
    }
}

/// Force bounds of eq. 7d (newtons): `f_i.n_i >= f_min` (the convex form of `||f_i|| >= b_low`, see the
/// module doc) and `||f_i|| <= f_max`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GfoBounds {
    /// Lower bound `b_low` on each normal force (N, >= 0).
    pub f_min: f64,
    /// Upper bound `b_up` on each force magnitude (N, > 0, >= f_min).
    pub f_max: f64,
}

/// How a GFO call ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum GfoStatus {
    /// Optimal forces meeting every constraint to [`GFO_TOLERANCE`].
    Solved,
    /// The solver certified that no forces satisfy the constraints.
    Infeasible,
    /// The solver stopped without a solution or certificate (or its answer failed the residual check).
    Failed,
}

impl std::fmt::Display for GfoStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            GfoStatus::Solved => "solved",
            GfoStatus::Infeasible => "infeasible",
            GfoStatus::Failed => "failed",
        })
    }
}

/// Constraint violations of a set of forces (all >= 0; 0 means satisfied).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct GfoResiduals {
    /// Largest component of `G h + w_ext` (N or N m).
    pub wrench: f64,
    /// Largest friction cone violation `max(0, ||f_t|| - mu f_n)` (N).
    pub cone: f64,
    /// Largest lower-bound violation `max(0, f_min - f_n)` (N).
    pub lower: f64,
    /// Largest upper-bound violation `max(0, ||f|| - f_max)` (N).
    pub upper: f64,
}

impl GfoResiduals {
    /// The largest of the four residuals.
    pub fn max(&self) -> f64 {
        self.wrench.max(self.cone).max(self.lower).max(self.upper)
    }
}

/// The outcome of [`GfoSolver::solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct GfoResult {
    /// Solved, infeasible or failed.
    pub status: GfoStatus,
    /// True when `forces` are the fallback forces (status not solved), never the optimum.
    pub fallback: bool,
    /// One force per contact (N), applied on the object.
    pub forces: Vec<Vector3<f64>>,
    /// `sum ||f_i||` of `forces` (N).
    pub objective: f64,
    /// Constraint violations of `forces`.
    pub residuals: GfoResiduals,
    /// Wall time of the whole call (data update, solve, checks, fallback).
    pub solve_time: Duration,
    /// Interior-point iterations (of both attempts when the careful retry ran, see the module doc).
    pub iterations: u32,
    /// Clarabel's own status word (e.g. `Solved`, `PrimalInfeasible`).
    pub solver_status: String,
}

/// Constraint violations of `forces` for the GFO problem (eq. 7 as solved, see the module doc).
/// Normals are normalised here; `forces` has one entry per contact.
pub fn gfo_residuals(
    contacts: &[Contact],
    bounds: &GfoBounds,
    w_ext: &Vector6<f64>,
    forces: &[Vector3<f64>],
) -> GfoResiduals {
    let ps: Vec<Vector3<f64>> = contacts.iter().map(|c| c.p).collect();
    let w = net_wrench(&ps, forces) + w_ext;
    let mut r = GfoResiduals {
        wrench: w.amax(),
        ..Default::default()
    };
    for (c, f) in contacts.iter().zip(forces) {
        let n = c.n.normalize();
        let (fn_, ft) = normal_tangential(f, &n);
        r.cone = r.cone.max(ft - c.mu * fn_);
        r.lower = r.lower.max(bounds.f_min - fn_);
        r.upper = r.upper.max(f.norm() - bounds.f_max);
    }
    r
}

/// GFO solver for a fixed number of contacts, reusing clarabel's structure between calls (module doc).
pub struct GfoSolver {
    n: usize,
    solver: Option<DefaultSolver<f64>>,
    colptr: Vec<usize>,
    rowval: Vec<usize>,
    a_vals: Vec<f64>,
    b: Vec<f64>,
    setups: u32,
}

impl std::fmt::Debug for GfoSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GfoSolver")
            .field("contacts", &self.n)
            .field("setups", &self.setups)
            .finish()
    }
}

impl GfoSolver {
    /// A solver for `n >= 1` contacts. The clarabel problem is set up at the first call of
    /// [`GfoSolver::solve`] and only updated afterwards.
    pub fn new(n: usize) -> Result<Self> {
        if n == 0 {
            return Err(Error::invalid("GFO", "contacts", "at least one contact"));
        }
        let (colptr, rowval) = pattern(n);
        let nnz = rowval.len();
        Ok(GfoSolver {
            n,
            solver: None,
            colptr,
            rowval,
            a_vals: vec![0.0; nnz],
            b: vec![0.0; rows(n)],
            setups: 0,
        })
    }

    /// Number of contacts this solver is built for.
    pub fn contacts(&self) -> usize {
        self.n
    }

    /// How many times the clarabel problem was set up (1 after any number of successful calls).
    pub fn setups(&self) -> u32 {
        self.setups
    }

    /// Solves the GFO (eq. 7, see the module doc) for `contacts` (exactly [`GfoSolver::contacts`] of them),
    /// `bounds` and the external wrench `w_ext` to resist. Errors only for invalid input (wrong count,
    /// non-finite values, zero normals, `mu <= 0`, bad bounds); infeasibility is a status, not an error.
    pub fn solve(
        &mut self,
        contacts: &[Contact],
        bounds: &GfoBounds,
        w_ext: &Vector6<f64>,
    ) -> Result<GfoResult> {
        let start = Instant::now();
        let n = self.n;
        validate(contacts, bounds, w_ext, n)?;
        let normals: Vec<Vector3<f64>> = contacts.iter().map(|c| c.n.normalize()).collect();
        let bases: Vec<Matrix3<f64>> = normals.iter().map(normal_basis).collect();

        // Scaling: lengths by the largest contact distance; forces by the expected force size (the
        // larger of f_min and the load per contact), at most f_max (f_max itself when both are zero).
        let ls = contacts
            .iter()
            .map(|c| c.p.norm())
            .fold(0.0, f64::max)
            .max(1e-6);
        let load =
            (w_ext.fixed_rows::<3>(0).norm() + w_ext.fixed_rows::<3>(3).norm() / ls) / n as f64;
        let typical = bounds.f_min.max(load);
        let fs = if typical > 0.0 {
            typical.min(bounds.f_max)
        } else {
            bounds.f_max
        };
        self.fill(contacts, &bases, ls);
        let b = &mut self.b;
        for k in 0..3 {
            b[k] = -w_ext[k] / fs;
            b[3 + k] = -w_ext[3 + k] / (fs * ls);
        }
        for i in 0..n {
            b[6 + i] = -bounds.f_min / fs;
            b[6 + n + i] = bounds.f_max / fs;
        }

        // Fast attempt without iterative refinement; anything but a checked solution is retried once
        // with refinement on, so that "infeasible" and "failed" come from the careful solve.
        let mut iterations = 0;
        let mut attempt = None;
        for refine in [false, true] {
            let a = self.attempt(refine, contacts, bounds, w_ext, &bases, fs);
            iterations += a.iterations;
            let done = a.status == GfoStatus::Solved;
            attempt = Some(a);
            if done {
                break;
            }
        }
        let Attempt {
            status,
            solver_status,
            mut forces,
            mut residuals,
            ..
        } = attempt.unwrap_or_else(Attempt::setup_failed);
        let fallback = status != GfoStatus::Solved;
        if fallback {
            forces = fallback_forces(contacts, &normals, bounds)?;
            residuals = gfo_residuals(contacts, bounds, w_ext, &forces);
        }
        let objective = forces.iter().map(|f| f.norm()).sum();
        Ok(GfoResult {
            status,
            fallback,
            forces,
            objective,
            residuals,
            solve_time: start.elapsed(),
            iterations,
            solver_status,
        })
    }

    /// One clarabel solve (refinement on or off) with the status mapping and the residual check.
    fn attempt(
        &mut self,
        refine: bool,
        contacts: &[Contact],
        bounds: &GfoBounds,
        w_ext: &Vector6<f64>,
        bases: &[Matrix3<f64>],
        fs: f64,
    ) -> Attempt {
        let n = self.n;
        let Some(solver) = self.run(refine) else {
            return Attempt::setup_failed();
        };
        let raw = solver.solution.status;
        let x = &solver.solution.x;
        let mut a = Attempt {
            status: match raw {
                SolverStatus::Solved | SolverStatus::AlmostSolved => GfoStatus::Solved,
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                    GfoStatus::Infeasible
                }
                _ => GfoStatus::Failed,
            },
            solver_status: format!("{raw:?}"),
            forces: Vec::new(),
            residuals: GfoResiduals::default(),
            iterations: solver.solution.iterations,
        };
        if a.status == GfoStatus::Solved {
            a.forces = (0..n)
                .map(|i| bases[i] * Vector3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2]) * fs)
                .collect();
            a.residuals = gfo_residuals(contacts, bounds, w_ext, &a.forces);
            let finite = a.forces.iter().all(|f| f.iter().all(|v| v.is_finite()));
            if !finite || a.residuals.max() > GFO_TOLERANCE {
                a.status = GfoStatus::Failed;
            }
        }
        a
    }

    /// Writes the values of the constraint matrix (same order as [`pattern`]).
    fn fill(&mut self, contacts: &[Contact], bases: &[Matrix3<f64>], ls: f64) {
        let n = self.n;
        let v = &mut self.a_vals;
        let mut k = 0;
        for (c, r) in contacts.iter().zip(bases) {
            let tr = skew(&(c.p / ls)) * r;
            for col in 0..3 {
                for row in 0..3 {
                    v[k] = r[(row, col)];
                    k += 1;
                }
                for row in 0..3 {
                    v[k] = tr[(row, col)];
                    k += 1;
                }
                if col == 0 {
                    v[k] = -1.0; // lower bound row
                    k += 1;
                    v[k] = -c.mu; // friction cone, normal entry
                } else {
                    v[k] = -1.0; // friction cone, tangential entry
                }
                k += 1;
                v[k] = -1.0; // epigraph cone
                k += 1;
            }
        }
        for _ in 0..n {
            v[k] = 1.0; // s_i <= b_up (scaled)
            v[k + 1] = -1.0; // epigraph cone head
            k += 2;
        }
        debug_assert_eq!(k, v.len());
    }

    /// Sets up clarabel (first call) or updates its data, then solves with iterative refinement on or
    /// off. None if setup failed.
    fn run(&mut self, refine: bool) -> Option<&DefaultSolver<f64>> {
        let n = self.n;
        let mut ok = false;
        if let Some(s) = self.solver.as_mut() {
            ok = s.update_A(&self.a_vals).is_ok() && s.update_b(&self.b).is_ok();
            if ok && s.settings().iterative_refinement_enable != refine {
                ok = s.update_settings(settings(refine)).is_ok();
            }
        }
        if !ok {
            let a = CscMatrix::new(
                rows(n),
                4 * n,
                self.colptr.clone(),
                self.rowval.clone(),
                self.a_vals.clone(),
            );
            let p = CscMatrix::zeros((4 * n, 4 * n));
            let mut q = vec![0.0; 4 * n];
            q[3 * n..].iter_mut().for_each(|v| *v = 1.0);
            let mut cones = vec![
                SupportedConeT::ZeroConeT(6),
                SupportedConeT::NonnegativeConeT(2 * n),
            ];
            cones.extend((0..n).map(|_| SupportedConeT::SecondOrderConeT(3)));
            cones.extend((0..n).map(|_| SupportedConeT::SecondOrderConeT(4)));
            self.solver = DefaultSolver::new(&p, &q, &a, &self.b, &cones, settings(refine)).ok();
            self.setups += 1;
        }
        let s = self.solver.as_mut()?;
        s.solve();
        Some(s)
    }
}

/// Clarabel settings: quiet, tight tolerances, structure kept fixed for data updates; iterative refinement
/// of the KKT solves only on the careful retry (it costs about a third of the solve time).
fn settings(refine: bool) -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        max_iter: 100,
        tol_feas: 1e-8,
        tol_gap_abs: 1e-8,
        tol_gap_rel: 1e-8,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        equilibrate_enable: false,
        iterative_refinement_enable: refine,
        ..DefaultSettings::default()
    }
}

/// The outcome of one solve attempt.
struct Attempt {
    status: GfoStatus,
    solver_status: String,
    forces: Vec<Vector3<f64>>,
    residuals: GfoResiduals,
    iterations: u32,
}

impl Attempt {
    fn setup_failed() -> Self {
        Attempt {
            status: GfoStatus::Failed,
            solver_status: "SetupFailed".to_string(),
            forces: Vec::new(),
            residuals: GfoResiduals::default(),
            iterations: 0,
        }
    }
}

/// Number of constraint rows: 6 (wrench) + 2n (bounds) + 3n (friction cones) + 4n (epigraph cones).
fn rows(n: usize) -> usize {
    6 + 9 * n
}

/// CSC pattern of the constraint matrix (columns `y_i0..y_i2` per contact, then `s_i`), zeros included.
fn pattern(n: usize) -> (Vec<usize>, Vec<usize>) {
    let fric = 6 + 2 * n;
    let epi = fric + 3 * n;
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    for i in 0..n {
        for k in 0..3 {
            rowval.extend(0..6);
            if k == 0 {
                rowval.push(6 + i);
            }
            rowval.push(fric + 3 * i + k);
            rowval.push(epi + 4 * i + 1 + k);
            colptr.push(rowval.len());
        }
    }
    for i in 0..n {
        rowval.push(6 + n + i);
        rowval.push(epi + 4 * i);
        colptr.push(rowval.len());
    }
    (colptr, rowval)
}

fn validate(
    contacts: &[Contact],
    bounds: &GfoBounds,
    w_ext: &Vector6<f64>,
    n: usize,
) -> Result<()> {
    const SRC: &str = "GFO";
    if contacts.len() != n {
        return Err(Error::invalid_found(
            SRC,
            "contacts",
            format!("{n} contacts (the solver's size)"),
            contacts.len(),
        ));
    }
    for (i, c) in contacts.iter().enumerate() {
        // Field names are formatted only on error: this runs every control tick.
        if !(c.p.iter().chain(c.n.iter()).all(|v| v.is_finite()) && c.mu.is_finite()) {
            check_finite(SRC, &format!("contacts[{i}].p"), c.p.as_slice())?;
            check_finite(SRC, &format!("contacts[{i}].n"), c.n.as_slice())?;
            check_finite(SRC, &format!("contacts[{i}].mu"), &[c.mu])?;
        }
        if c.n.norm() < 1e-12 {
            return Err(Error::invalid(
                SRC,
                format!("contacts[{i}].n"),
                "a nonzero normal",
            ));
        }
        if c.mu <= 0.0 {
            return Err(Error::invalid_found(
                SRC,
                format!("contacts[{i}].mu"),
                "a friction coefficient > 0",
                c.mu,
            ));
        }
    }
    check_finite(SRC, "f_min", &[bounds.f_min])?;
    check_finite(SRC, "f_max", &[bounds.f_max])?;
    if bounds.f_min < 0.0 || bounds.f_max <= 0.0 || bounds.f_min > bounds.f_max {
        return Err(Error::invalid_found(
            SRC,
            "f_min, f_max",
            "0 <= f_min <= f_max and f_max > 0",
            format!("f_min = {}, f_max = {}", bounds.f_min, bounds.f_max),
        ));
    }
    check_finite(SRC, "wrench", w_ext.as_slice())
}

/// The fallback forces (module doc): centre-bound directions, magnitudes balanced within the bounds.
fn fallback_forces(
    contacts: &[Contact],
    normals: &[Vector3<f64>],
    bounds: &GfoBounds,
) -> Result<Vec<Vector3<f64>>> {
    let dirs: Vec<Vector3<f64>> = contacts
        .iter()
        .zip(normals)
        .map(|(c, n)| if c.p.norm() > 1e-9 { -c.p } else { *n })
        .collect();
    let ps: Vec<Vector3<f64>> = contacts.iter().map(|c| c.p).collect();
    Ok(balance(&dirs, &ps, bounds.f_min, bounds.f_max)?.forces)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opposed(mu: f64) -> Vec<Contact> {
        vec![
            Contact::new(Vector3::new(0.04, 0.0, 0.0), -Vector3::x(), mu),
            Contact::new(Vector3::new(-0.04, 0.0, 0.0), Vector3::x(), mu),
        ]
    }

    #[test]
    fn opposed_pair_without_load_squeezes_at_f_min() {
        let mut s = GfoSolver::new(2).unwrap();
        let b = GfoBounds {
            f_min: 1.5,
            f_max: 10.0,
        };
        let r = s.solve(&opposed(0.5), &b, &Vector6::zeros()).unwrap();
        assert_eq!(r.status, GfoStatus::Solved, "{r:?}");
        assert!(!r.fallback);
        assert!((r.objective - 3.0).abs() < 1e-6, "{}", r.objective);
        assert!((r.forces[0] - Vector3::new(-1.5, 0.0, 0.0)).norm() < 1e-6);
        assert!(r.residuals.max() <= GFO_TOLERANCE);
    }

    #[test]
    fn opposed_pair_holding_weight_matches_the_analytic_optimum() {
        // Weight W along -z: each contact carries W/2 by friction: F = max(b_low, W / (2 mu)).
        let (mu, w, b_low) = (0.4, 6.0, 1.0);
        let mut s = GfoSolver::new(2).unwrap();
        let b = GfoBounds {
            f_min: b_low,
            f_max: 20.0,
        };
        let wext = Vector6::new(0.0, 0.0, -w, 0.0, 0.0, 0.0);
        let r = s.solve(&opposed(mu), &b, &wext).unwrap();
        assert_eq!(r.status, GfoStatus::Solved, "{r:?}");
        let fnorm = (w / (2.0 * mu)).max(b_low);
        let expected = 2.0 * (fnorm * fnorm + (w / 2.0) * (w / 2.0)).sqrt();
        assert!(
            (r.objective - expected).abs() < 1e-5,
            "{} vs {expected}",
            r.objective
        );
        assert!((r.forces[0].z - w / 2.0).abs() < 1e-5);
    }

    #[test]
    fn loose_upper_bound_does_not_cost_accuracy() {
        // f_max far above the forces needed (a proptest regression when forces were scaled by f_max).
        let (mu, w) = (0.1, 4.423935912927953);
        let cs = vec![
            Contact::new(Vector3::new(0.01, 0.0, 0.0), -Vector3::x(), mu),
            Contact::new(Vector3::new(-0.01, 0.0, 0.0), Vector3::x(), mu),
        ];
        let b = GfoBounds {
            f_min: 0.1,
            f_max: 1000.0,
        };
        let wext = Vector6::new(0.0, 0.0, -w, 0.0, 0.0, 0.0);
        let r = GfoSolver::new(2).unwrap().solve(&cs, &b, &wext).unwrap();
        assert_eq!(r.status, GfoStatus::Solved, "{r:?}");
        let f = w / (2.0 * mu);
        let expected = 2.0 * (f * f + w * w / 4.0).sqrt();
        assert!(
            (r.objective - expected).abs() < 1e-6 * expected,
            "{} vs {expected}",
            r.objective
        );
    }

    #[test]
    fn low_friction_with_inclined_normals_is_infeasible_and_flagged() {
        let t = 25f64.to_radians();
        let cs = vec![
            Contact::new(
                Vector3::new(0.04, 0.0, 0.0),
                Vector3::new(-t.cos(), 0.0, t.sin()),
                0.05,
            ),
            Contact::new(
                Vector3::new(-0.04, 0.0, 0.0),
                Vector3::new(t.cos(), 0.0, t.sin()),
                0.05,
            ),
        ];
        let mut s = GfoSolver::new(2).unwrap();
        let b = GfoBounds {
            f_min: 1.0,
            f_max: 10.0,
        };
        let r = s.solve(&cs, &b, &Vector6::zeros()).unwrap();
        assert_eq!(r.status, GfoStatus::Infeasible, "{r:?}");
        assert!(r.fallback);
        assert_eq!(r.forces.len(), 2);
        // The fallback is centre-bound and balanced (the pair cancels exactly) but violates the cones.
        assert!(r.residuals.wrench < 1e-6);
        assert!(r.residuals.cone > 0.0);
    }

    #[test]
    fn reused_solver_matches_a_fresh_one() {
        let t = 25f64.to_radians();
        let mut reused = GfoSolver::new(2).unwrap();
        let b = GfoBounds {
            f_min: 1.0,
            f_max: 10.0,
        };
        for mu in [0.05, 0.6, 0.3, 0.9] {
            let cs = vec![
                Contact::new(
                    Vector3::new(0.04, 0.0, 0.01),
                    Vector3::new(-t.cos(), 0.0, t.sin()),
                    mu,
                ),
                Contact::new(
                    Vector3::new(-0.04, 0.0, 0.0),
                    Vector3::new(t.cos(), 0.0, t.sin()),
                    mu,
                ),
            ];
            let a = reused.solve(&cs, &b, &Vector6::zeros()).unwrap();
            let f = GfoSolver::new(2)
                .unwrap()
                .solve(&cs, &b, &Vector6::zeros())
                .unwrap();
            assert_eq!(a.status, f.status);
            assert_eq!(a.forces, f.forces);
        }
        assert_eq!(reused.setups(), 1);
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut s = GfoSolver::new(2).unwrap();
        let b = GfoBounds {
            f_min: 1.0,
            f_max: 10.0,
        };
        let mut cs = opposed(0.5);
        assert!(s.solve(&cs[..1], &b, &Vector6::zeros()).is_err());
        cs[1].n = Vector3::zeros();
        assert!(s.solve(&cs, &b, &Vector6::zeros()).is_err());
        let cs = opposed(0.0);
        assert!(s.solve(&cs, &b, &Vector6::zeros()).is_err());
        let bad = GfoBounds {
            f_min: 3.0,
            f_max: 2.0,
        };
        assert!(s.solve(&opposed(0.5), &bad, &Vector6::zeros()).is_err());
        assert!(GfoSolver::new(0).is_err());
    }
}
