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
//! (a third faster); any outcome other than a checked solution or a strict `PrimalInfeasible` certificate is
//! retried once with refinement on, and the retry's outcome is the one reported. (A certificate is not
//! retried: on obj2's boundary grasp 32 of 11 953 such retries ended `failed` instead, with the same fallback
//! forces, and the retry was a third of the solver time on infeasible ticks.) The least-violation problem
//! below is solved the same way: fast first, refined only if the fast solve is not checked.
//!
//! **Tolerances.** Clarabel stops at a feasibility residual of 1e-8 (scaled units, two orders below the
//! independent check; 1e-6 for the least-violation problem, whose residual is its objective:
//! [`budget::LEAST_VIOLATION_TOL_FEAS`]) and a duality gap of 1e-7, absolute or relative: the objective is
//! optimal to about 1e-7 of itself, the order of [`GFO_TOLERANCE`] for forces of a few newtons. Its steps go at most 0.97 of the
//! way to the cone boundary (clarabel's default is 0.99). Together these take fewer iterations than a gap of 1e-8
//! with the default step, on the exact solves and more on the least-violation ones (docs/grasp.md); the
//! forces differ from those by about as much as either differs from a solve to 1e-11.
//!
//! **Infeasible streaks.** A grasp at the feasibility boundary stays infeasible for many consecutive ticks
//! (obj2, task 2: 9 324 of 18 302). After a call that found eq. 7 infeasible and whose least-violation forces
//! leave a wrench residual above [`CLEARLY_INFEASIBLE`] (1e-3, a thousand times [`GFO_TOLERANCE`]), the next
//! call solves the least-violation problem first: if its residual is again above that bound, no forces inside
//! the cones and bounds balance the wrench, eq. 7 is infeasible without its own solve, and the call returns
//! [`GfoStatus::Infeasible`] with those least-violation forces (`solver_status` `LeastViolationResidual`).
//! Otherwise the call goes on as usual, and the least-violation solve it made is the fallback's if eq. 7 is
//! not solved (never solved twice). The forces and statuses are a fresh solver's (tested); the exact solve of
//! each infeasible tick in a streak is saved.
//!
//! **Fallback.** When not solved the result carries flagged fallback forces (`fallback: true`, never the
//! optimum), normally the *least-violation* forces ([`GfoFallback::LeastViolation`]): the same cones and
//! bounds, with eq. 7b moved into the objective,
//!
//! ```text
//! minimise  ||G h + w_ext|| + eps sum_i ||f_i||   subject to 7c, 7d      (eps = 1e-3, scaled units)
//! ```
//!
//! (`(t, G R y + w_ext)` a 7-D second-order cone, objective `t + eps sum s_i`). It is always feasible when
//! `f_min <= f_max`, so the forces stay inside the estimated friction cones and bounds and balance the wrench
//! as well as those allow; as the residual is an exact penalty, a feasible problem would give eq. 7's optimum
//! back, so the forces change continuously across the feasibility boundary. This is what the paper's solver
//! did (Sec. V-B: ALGLIB's augmented Lagrangian "may allow some violation of constraints"), made explicit:
//! hx gives up the balance, never the cones. Only if that solve fails too are the forces the *centre-bound*
//! ones ([`GfoFallback::CentreBound`]): pointing from each contact toward the object frame origin (along
//! `n_i` for a contact at the origin), their magnitudes balanced by [`super::balance`] within
//! `[b_low, b_up]`. The residuals
//! reported are always those of the forces returned.
//!
//! **Budget.** A call's work is bounded by a [`GfoBudget`]: at most `max_iterations` interior-point iterations
//! over all its attempts (the exact solve, its retry and the least-violation ones; each attempt gets what is
//! left as clarabel's `max_iter`), and optionally a wall-clock `time_limit` (clarabel's `time_limit`, and no
//! attempt starts after it). The worst-case time of a call is then a property of the solver (iterations times
//! the time of one iteration), not of the data. The iteration bound alone keeps a run deterministic; the time
//! limit makes the outcome depend on the machine and is off by default. A call whose budget runs out before it
//! has a checked solution or least-violation forces returns [`GfoStatus::Failed`] with `over_budget` set and the
//! *last good* forces ([`GfoFallback::LastGood`]: those of the last call that returned the optimum or the
//! least-violation forces, their residuals checked against this call's contacts), or the centre-bound ones
//! before any good call.

use super::matrix::{net_wrench, normal_basis, normal_tangential, skew};
use crate::error::{check_finite, Error, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{Matrix3, Vector3, Vector6};
use std::time::{Duration, Instant};

mod budget;
use budget::{fallback_forces, settings, Remaining};
pub use budget::{GfoBudget, GfoFallback, GFO_MAX_ITERATIONS};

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
    /// Which fallback `forces` are (None when solved).
    pub fallback_kind: Option<GfoFallback>,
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
    /// Clarabel's own status word (e.g. `Solved`, `PrimalInfeasible`; `OverBudget` for an attempt skipped
    /// because the budget was spent).
    pub solver_status: String,
    /// The budget ran out before a checked solution or least-violation forces (module doc, "Budget").
    pub over_budget: bool,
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
    /// Eq. 7 as stated.
    exact: Core,
    /// The least-violation problem of the fallback (module doc), set up at the first fallback.
    relaxed: Core,
    budget: GfoBudget,
    /// Forces of the last call that returned the optimum or the least-violation forces.
    last_good: Option<Vec<Vector3<f64>>>,
    /// The last call found eq. 7 infeasible and the least-violation forces leave a wrench residual above
    /// [`CLEARLY_INFEASIBLE`]: the next call tries the relaxation first.
    last_infeasible: bool,
}

/// Wrench residual (N, N m) of the least-violation optimum above which eq. 7 is infeasible beyond doubt:
/// no forces inside the cones and bounds balance the wrench to within it, while a solution of eq. 7 must
/// balance it to [`GFO_TOLERANCE`].
pub const CLEARLY_INFEASIBLE: f64 = 1e-3;

/// One clarabel problem of fixed structure: the exact GFO or its least-violation relaxation.
struct Core {
    relaxed: bool,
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
            .field("setups", &self.exact.setups)
            .field("relaxed_setups", &self.relaxed.setups)
            .finish()
    }
}

/// Weight of `sum ||f_i||` against the wrench residual in the least-violation problem: small enough that the
/// residual is an exact penalty (a feasible problem gives back eq. 7's optimum), large enough to pick the
/// smallest forces among equally good compromises.
const RELAXED_FORCE_WEIGHT: f64 = 1e-3;

impl GfoSolver {
    /// A solver for `n >= 1` contacts. The clarabel problem is set up at the first call of
    /// [`GfoSolver::solve`] and only updated afterwards.
    pub fn new(n: usize) -> Result<Self> {
        if n == 0 {
            return Err(Error::invalid("GFO", "contacts", "at least one contact"));
        }
        Ok(GfoSolver {
            n,
            exact: Core::new(n, false),
            relaxed: Core::new(n, true),
            budget: GfoBudget::default(),
            last_good: None,
            last_infeasible: false,
        })
    }

    /// The solver with `budget` for every call instead of the default one; errors for `max_iterations = 0`.
    pub fn with_budget(mut self, budget: GfoBudget) -> Result<Self> {
        if budget.max_iterations == 0 {
            return Err(Error::invalid_found(
                "GFO",
                "max_iterations",
                "at least one iteration",
                0,
            ));
        }
        self.budget = budget;
        Ok(self)
    }

    /// The budget of every call.
    pub fn budget(&self) -> GfoBudget {
        self.budget
    }

    /// Number of contacts this solver is built for.
    pub fn contacts(&self) -> usize {
        self.n
    }

    /// How many times the clarabel problem of eq. 7 was set up (1 after any number of successful calls).
    pub fn setups(&self) -> u32 {
        self.exact.setups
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
        self.exact.fill(contacts, &bases, ls, w_ext, bounds, fs);
        let mut left = Remaining {
            iterations: self.budget.max_iterations,
            deadline: self.budget.time_limit.map(|d| start + d),
            exhausted: false,
        };

        // After an infeasible call (a grasp at the feasibility boundary stays infeasible for many ticks):
        // the least-violation problem first; a residual above CLEARLY_INFEASIBLE proves eq. 7 infeasible,
        // and its forces are the answer without the exact solve (module doc, "Infeasible streaks").
        // the least-violation solve of this call's data, when it was tried first and proved nothing
        let mut relaxed_first = None;
        if self.last_infeasible {
            self.relaxed.fill(contacts, &bases, ls, w_ext, bounds, fs);
            let (r, it) = self
                .relaxed
                .fast_then_refined(contacts, bounds, w_ext, &bases, fs, &mut left);
            if r.status == GfoStatus::Solved && r.residuals.wrench > CLEARLY_INFEASIBLE {
                self.last_good = Some(r.forces.clone());
                let objective = r.forces.iter().map(|f| f.norm()).sum();
                return Ok(GfoResult {
                    status: GfoStatus::Infeasible,
                    fallback: true,
                    fallback_kind: Some(GfoFallback::LeastViolation),
                    forces: r.forces,
                    objective,
                    residuals: r.residuals,
                    solve_time: start.elapsed(),
                    iterations: it,
                    solver_status: "LeastViolationResidual".to_string(),
                    over_budget: false,
                });
            }
            self.last_infeasible = false;
            relaxed_first = Some((r, it));
        }

        // Fast attempt without iterative refinement; anything but a checked solution is retried once
        // with refinement on, so that "infeasible" and "failed" come from the careful solve.
        let (
            Attempt {
                status,
                solver_status,
                mut forces,
                mut residuals,
                ..
            },
            mut iterations,
        ) = self
            .exact
            .fast_then_refined(contacts, bounds, w_ext, &bases, fs, &mut left);
        iterations += relaxed_first.as_ref().map_or(0, |(_, it)| *it);
        let mut fallback_kind = None;
        let mut over_budget = false;
        if status != GfoStatus::Solved {
            // The least-violation forces: inside every cone and bound, the wrench balanced as well as
            // they allow (module doc); the centre-bound forces only if that solve fails too.
            // (the one solved first in a streak is this call's, and is not solved again)
            let r = match relaxed_first {
                Some((r, _)) => r,
                None => {
                    self.relaxed.fill(contacts, &bases, ls, w_ext, bounds, fs);
                    let (r, it) = self
                        .relaxed
                        .fast_then_refined(contacts, bounds, w_ext, &bases, fs, &mut left);
                    iterations += it;
                    r
                }
            };
            if r.status == GfoStatus::Solved {
                self.last_infeasible =
                    status == GfoStatus::Infeasible && r.residuals.wrench > CLEARLY_INFEASIBLE;
                forces = r.forces;
                residuals = r.residuals;
                fallback_kind = Some(GfoFallback::LeastViolation);
            } else if let (true, Some(last)) = (left.exhausted, &self.last_good) {
                over_budget = true;
                forces = last.clone();
                residuals = gfo_residuals(contacts, bounds, w_ext, &forces);
                fallback_kind = Some(GfoFallback::LastGood);
            } else {
                over_budget = left.exhausted;
                forces = fallback_forces(contacts, &normals, bounds)?;
                residuals = gfo_residuals(contacts, bounds, w_ext, &forces);
                fallback_kind = Some(GfoFallback::CentreBound);
            }
        }
        if !over_budget && fallback_kind != Some(GfoFallback::CentreBound) {
            self.last_good = Some(forces.clone());
        }
        let objective = forces.iter().map(|f| f.norm()).sum();
        Ok(GfoResult {
            status,
            fallback: fallback_kind.is_some(),
            fallback_kind,
            forces,
            objective,
            residuals,
            solve_time: start.elapsed(),
            iterations,
            solver_status,
            over_budget,
        })
    }
}

impl Core {
    fn new(n: usize, relaxed: bool) -> Self {
        let (colptr, rowval) = pattern(n, relaxed);
        let nnz = rowval.len();
        Core {
            relaxed,
            solver: None,
            colptr,
            rowval,
            a_vals: vec![0.0; nnz],
            b: vec![0.0; rows(n, relaxed)],
            setups: 0,
        }
    }

    /// A solve without iterative refinement, retried once with it unless it gave a checked solution or a
    /// strict certificate of primal infeasibility (module doc); returns the last attempt and the iterations
    /// of both.
    fn fast_then_refined(
        &mut self,
        contacts: &[Contact],
        bounds: &GfoBounds,
        w_ext: &Vector6<f64>,
        bases: &[Matrix3<f64>],
        fs: f64,
        left: &mut Remaining,
    ) -> (Attempt, u32) {
        let a = self.attempt(false, contacts, bounds, w_ext, bases, fs, left);
        if a.status == GfoStatus::Solved || a.certified || left.exhausted {
            let iterations = a.iterations;
            return (a, iterations);
        }
        let b = self.attempt(true, contacts, bounds, w_ext, bases, fs, left);
        let iterations = a.iterations + b.iterations;
        (b, iterations)
    }

    /// One clarabel solve (refinement on or off) with the status mapping and the residual check. For the
    /// least-violation problem "solved" means its optimum meets the cones and bounds (the wrench residual
    /// is what it minimises, not a constraint). Skipped (status failed, `OverBudget`) when `left` is spent.
    #[allow(clippy::too_many_arguments)]
    fn attempt(
        &mut self,
        refine: bool,
        contacts: &[Contact],
        bounds: &GfoBounds,
        w_ext: &Vector6<f64>,
        bases: &[Matrix3<f64>],
        fs: f64,
        left: &mut Remaining,
    ) -> Attempt {
        let n = bases.len();
        let relaxed = self.relaxed;
        let Some(limits) = left.take() else {
            return Attempt::failed("OverBudget");
        };
        let Some(solver) = self.run(settings(refine, relaxed, limits)) else {
            return Attempt::failed("SetupFailed");
        };
        let raw = solver.solution.status;
        left.spend(solver.solution.iterations, raw);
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
            certified: raw == SolverStatus::PrimalInfeasible,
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
            let r = &a.residuals;
            let worst = if relaxed {
                r.cone.max(r.lower).max(r.upper)
            } else {
                r.max()
            };
            if !finite || worst > GFO_TOLERANCE {
                a.status = GfoStatus::Failed;
            }
        }
        a
    }

    /// Writes the values of the constraint matrix (same order as [`pattern`]) and the right-hand side.
    fn fill(
        &mut self,
        contacts: &[Contact],
        bases: &[Matrix3<f64>],
        ls: f64,
        w_ext: &Vector6<f64>,
        bounds: &GfoBounds,
        fs: f64,
    ) {
        let n = bases.len();
        // Exact: zero cone `G R y = -w`. Relaxed: second-order cone `(t, G R y + w)`, whose slack is
        // `b - A x`, hence the opposite signs.
        let sign = if self.relaxed { -1.0 } else { 1.0 };
        let off = usize::from(self.relaxed);
        let v = &mut self.a_vals;
        let mut k = 0;
        for (c, r) in contacts.iter().zip(bases) {
            let tr = skew(&(c.p / ls)) * r;
            for col in 0..3 {
                for row in 0..3 {
                    v[k] = sign * r[(row, col)];
                    k += 1;
                }
                for row in 0..3 {
                    v[k] = sign * tr[(row, col)];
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
        if self.relaxed {
            v[k] = -1.0; // the residual cone's head: t
            k += 1;
        }
        debug_assert_eq!(k, v.len());
        let b = &mut self.b;
        if self.relaxed {
            b[0] = 0.0;
        }
        for k in 0..3 {
            b[off + k] = -sign * w_ext[k] / fs;
            b[off + 3 + k] = -sign * w_ext[3 + k] / (fs * ls);
        }
        for i in 0..n {
            b[off + 6 + i] = -bounds.f_min / fs;
            b[off + 6 + n + i] = bounds.f_max / fs;
        }
    }

    /// Sets up clarabel (first call) or updates its data, then solves with `settings`. None if setup failed.
    fn run(&mut self, settings: DefaultSettings<f64>) -> Option<&DefaultSolver<f64>> {
        let n = (self.colptr.len() - 1 - usize::from(self.relaxed)) / 4;
        let cols = self.colptr.len() - 1;
        let mut ok = false;
        if let Some(s) = self.solver.as_mut() {
            ok = s.update_A(&self.a_vals).is_ok() && s.update_b(&self.b).is_ok();
            let now = s.settings();
            if ok
                && (now.iterative_refinement_enable != settings.iterative_refinement_enable
                    || now.max_iter != settings.max_iter
                    || now.time_limit != settings.time_limit)
            {
                ok = s.update_settings(settings.clone()).is_ok();
            }
        }
        if !ok {
            let a = CscMatrix::new(
                rows(n, self.relaxed),
                cols,
                self.colptr.clone(),
                self.rowval.clone(),
                self.a_vals.clone(),
            );
            let p = CscMatrix::zeros((cols, cols));
            let mut q = vec![0.0; cols];
            let w = if self.relaxed {
                RELAXED_FORCE_WEIGHT
            } else {
                1.0
            };
            q[3 * n..4 * n].iter_mut().for_each(|v| *v = w);
            let mut cones = vec![if self.relaxed {
                SupportedConeT::SecondOrderConeT(7)
            } else {
                SupportedConeT::ZeroConeT(6)
            }];
            if self.relaxed {
                q[4 * n] = 1.0;
            }
            cones.push(SupportedConeT::NonnegativeConeT(2 * n));
            cones.extend((0..n).map(|_| SupportedConeT::SecondOrderConeT(3)));
            cones.extend((0..n).map(|_| SupportedConeT::SecondOrderConeT(4)));
            self.solver = DefaultSolver::new(&p, &q, &a, &self.b, &cones, settings).ok();
            self.setups += 1;
        }
        let s = self.solver.as_mut()?;
        s.solve();
        Some(s)
    }
}

/// The outcome of one solve attempt.
struct Attempt {
    status: GfoStatus,
    solver_status: String,
    /// Clarabel returned a strict certificate of primal infeasibility (not "almost").
    certified: bool,
    forces: Vec<Vector3<f64>>,
    residuals: GfoResiduals,
    iterations: u32,
}

impl Attempt {
    /// An attempt that did not run (`why`: `SetupFailed`, `OverBudget`).
    fn failed(why: &str) -> Self {
        Attempt {
            status: GfoStatus::Failed,
            solver_status: why.to_string(),
            certified: false,
            forces: Vec::new(),
            residuals: GfoResiduals::default(),
            iterations: 0,
        }
    }
}

/// Number of constraint rows: 6 (wrench; 7 with the residual's head when relaxed) + 2n (bounds) + 3n
/// (friction cones) + 4n (epigraph cones).
fn rows(n: usize, relaxed: bool) -> usize {
    6 + usize::from(relaxed) + 9 * n
}

/// CSC pattern of the constraint matrix (columns `y_i0..y_i2` per contact, then `s_i`, then `t` when
/// relaxed), zeros included.
fn pattern(n: usize, relaxed: bool) -> (Vec<usize>, Vec<usize>) {
    let off = usize::from(relaxed);
    let fric = off + 6 + 2 * n;
    let epi = fric + 3 * n;
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    for i in 0..n {
        for k in 0..3 {
            rowval.extend(off..off + 6);
            if k == 0 {
                rowval.push(off + 6 + i);
            }
            rowval.push(fric + 3 * i + k);
            rowval.push(epi + 4 * i + 1 + k);
            colptr.push(rowval.len());
        }
    }
    for i in 0..n {
        rowval.push(off + 6 + n + i);
        rowval.push(epi + 4 * i);
        colptr.push(rowval.len());
    }
    if relaxed {
        rowval.push(0);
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

#[cfg(test)]
mod tests;
