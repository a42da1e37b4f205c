//! The work bound of a GFO call and what it returns when eq. 7 is not solved: the iteration and time budget
//! ([`GfoBudget`], what is left of it per attempt), clarabel's settings under it, and the fallback kinds with
//! the centre-bound fallback forces (the module doc of `gfo`, "Budget" and "Fallback").

use super::{Contact, GfoBounds};
use crate::error::Result;
use crate::grasp::balance::balance;
use clarabel::solver::{DefaultSettings, SolverStatus};
use nalgebra::Vector3;
use std::time::{Duration, Instant};

/// Interior-point iterations a call may use over all its attempts by default ([`GfoBudget`]): clarabel's former
/// per-attempt limit, now for the whole call. Measured on the infeasible family of `tests/it/grasp.rs` (2-5
/// contacts tilted 10-40 deg in 2 deg steps, mu = 0.05-0.95 tan(tilt), 640 problems solved in turn by one solver
/// per contact count): the exact attempt plus the least-violation ones take up to 47 iterations (52 with
/// clarabel's default step fraction and a gap tolerance of 1e-8). The isolated problem proptest found to take
/// 105 with those settings (4 contacts tilted 23.764 deg) takes 27 (`tests/it/grasp.rs`).
pub const GFO_MAX_ITERATIONS: u32 = 100;

/// Work bound of one GFO call (module doc, "Budget").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GfoBudget {
    /// Interior-point iterations over all the call's attempts (>= 1).
    pub max_iterations: u32,
    /// Wall-clock limit of a call; `None` for none (the results then depend on the inputs only).
    pub time_limit: Option<Duration>,
}

impl Default for GfoBudget {
    fn default() -> Self {
        GfoBudget {
            max_iterations: GFO_MAX_ITERATIONS,
            time_limit: None,
        }
    }
}

/// What is left of a call's budget.
pub(super) struct Remaining {
    pub(super) iterations: u32,
    pub(super) deadline: Option<Instant>,
    /// An attempt was cut short or skipped for want of budget.
    pub(super) exhausted: bool,
}

impl Remaining {
    /// The attempt's iteration limit and time limit (s), `None` when nothing is left.
    pub(super) fn take(&mut self) -> Option<(u32, f64)> {
        let time = match self.deadline {
            Some(d) => d.saturating_duration_since(Instant::now()).as_secs_f64(),
            None => f64::INFINITY,
        };
        if self.iterations == 0 || time <= 0.0 {
            self.exhausted = true;
            return None;
        }
        Some((self.iterations, time))
    }

    /// Books an attempt's iterations and whether it stopped at a limit.
    pub(super) fn spend(&mut self, iterations: u32, status: SolverStatus) {
        self.iterations = self.iterations.saturating_sub(iterations);
        if matches!(status, SolverStatus::MaxIterations | SolverStatus::MaxTime) {
            self.exhausted = true;
        }
    }
}

/// The forces returned when eq. 7 is not solved (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum GfoFallback {
    /// Inside every friction cone and force bound, with the smallest net wrench those allow.
    LeastViolation,
    /// Centre-bound directions, magnitudes balanced within the bounds (when the least-violation solve
    /// fails too).
    CentreBound,
    /// The forces of the last call that returned the optimum or the least-violation forces (when this call's
    /// budget ran out first).
    LastGood,
}

impl std::fmt::Display for GfoFallback {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            GfoFallback::LeastViolation => "least-violation",
            GfoFallback::CentreBound => "centre-bound",
            GfoFallback::LastGood => "last-good",
        })
    }
}

/// Clarabel settings: quiet, structure kept fixed for data updates; iterative refinement of the KKT solves
/// only on the careful retry (it costs about a third of the solve time); the iteration and time limits (s)
/// what is left of the call's budget.
///
/// Tolerances (scaled units): feasibility [`EXACT_TOL_FEAS`] for eq. 7 and [`LEAST_VIOLATION_TOL_FEAS`] for the
/// least-violation problem (`relaxed`); duality gap 1e-7 absolute or relative, so the objective is optimal to
/// about 1e-7 of itself (1e-6 N for 10 N of total force, the size of the check). The step is at most
/// [`MAX_STEP_FRACTION`] of the way to the cone boundary.
pub(super) fn settings(
    refine: bool,
    relaxed: bool,
    (max_iter, time_limit): (u32, f64),
) -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        max_iter,
        time_limit,
        tol_feas: if relaxed {
            LEAST_VIOLATION_TOL_FEAS
        } else {
            EXACT_TOL_FEAS
        },
        tol_gap_abs: 1e-7,
        tol_gap_rel: 1e-7,
        max_step_fraction: MAX_STEP_FRACTION,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        equilibrate_enable: false,
        iterative_refinement_enable: refine,
        ..DefaultSettings::default()
    }
}

/// Feasibility tolerance of eq. 7 (scaled units): two orders below the independent check
/// ([`super::GFO_TOLERANCE`]) that its forces must pass.
const EXACT_TOL_FEAS: f64 = 1e-8;

/// Feasibility tolerance of the least-violation problem (scaled units). Its forces pass the same independent
/// check of the cones and bounds as eq. 7's (to [`super::GFO_TOLERANCE`]), and its wrench residual is its
/// objective, not a constraint, so its feasibility residual is held to the check's size rather than two orders
/// below it. At 1e-8, the solve without iterative refinement stopped on `InsufficientProgress` in 6 303 of the
/// 17 368 least-violation calls of a method run (cylinder-016 of the suite of seed 20261225, exploration seed
/// 0, task 2, the GFO at the friction bound `mu >= 0.032`) and was solved again with refinement: 16.6
/// iterations per call, against 10.1 at 1e-6 (the calls replayed by one solver at 9ce9494 on the 2-core
/// machine; 233 -> 130 us per call, the forces within 0.55 mN of each other; on obj2's 17 570 least-violation calls of task 2 the
/// iterations and forces are the same at both).
pub(super) const LEAST_VIOLATION_TOL_FEAS: f64 = 1e-6;

/// Largest fraction of the step to the cone boundary an interior-point iteration takes (clarabel's default is
/// 0.99). Measured on the GFO problems of `hx manipulate` task 2 as run at 075196c (obj1-obj3, seed 1; obj2
/// seed 2; each run's problems solved again in turn by one solver), with the gap tolerance of [`settings`]:
/// 0.97 takes the fewest iterations per call (mean, 0.99 -> 0.97: obj1 7.86 -> 7.05, obj2 12.99 -> 9.77, obj3
/// 10.26 -> 9.68, obj2 seed 2 12.98 -> 9.53; 0.96 and 0.98 take more on obj1 or obj2).
const MAX_STEP_FRACTION: f64 = 0.97;

/// The fallback forces (module doc): centre-bound directions, magnitudes balanced within the bounds.
pub(super) fn fallback_forces(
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
