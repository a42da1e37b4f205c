//! Unit tests of the GFO solver.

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
    assert_eq!(r.fallback_kind, Some(GfoFallback::LeastViolation));
    assert_eq!(r.forces.len(), 2);
    // The least-violation fallback keeps the cones and bounds and gives up the balance: each force is
    // at the edge of its cone with f_n = f_min (the smallest net force), the pair's tangential parts
    // cancel and their normal parts add up to 2 f_min sin(25 deg) upward, less what friction removes.
    assert!(r.residuals.cone <= GFO_TOLERANCE, "{r:?}");
    assert!(r.residuals.lower <= GFO_TOLERANCE && r.residuals.upper <= GFO_TOLERANCE);
    let (c, sn) = (t.cos(), t.sin());
    let up = 2.0 * (sn - 0.05 * c); // f_n = 1 N, friction along the surface pulling down
    assert!(
        (r.residuals.wrench - up).abs() < 1e-6,
        "{} vs {up}",
        r.residuals.wrench
    );
    assert!(r
        .forces
        .iter()
        .all(|f| (f.norm() - (1.0f64 + 0.05 * 0.05).sqrt()).abs() < 1e-6));
}

#[test]
fn least_violation_of_a_feasible_problem_is_the_optimum() {
    // The residual is an exact penalty: on a feasible problem the relaxed core returns eq. 7's optimum.
    let (mu, w) = (0.4, 6.0);
    let b = GfoBounds {
        f_min: 1.0,
        f_max: 20.0,
    };
    let wext = Vector6::new(0.0, 0.0, -w, 0.0, 0.0, 0.0);
    let cs = opposed(mu);
    let mut s = GfoSolver::new(2).unwrap();
    let exact = s.solve(&cs, &b, &wext).unwrap();
    assert_eq!(exact.status, GfoStatus::Solved);
    let normals: Vec<Vector3<f64>> = cs.iter().map(|c| c.n.normalize()).collect();
    let bases: Vec<Matrix3<f64>> = normals.iter().map(normal_basis).collect();
    let (ls, fs) = (0.04, w / 2.0);
    s.relaxed.fill(&cs, &bases, ls, &wext, &b, fs);
    let mut left = Remaining {
        iterations: GFO_MAX_ITERATIONS,
        deadline: None,
        exhausted: false,
    };
    let r = s
        .relaxed
        .attempt(true, &cs, &b, &wext, &bases, fs, &mut left);
    assert_eq!(r.status, GfoStatus::Solved);
    assert!(r.residuals.max() < 1e-6, "{:?}", r.residuals);
    for (a, e) in r.forces.iter().zip(&exact.forces) {
        assert!((a - e).norm() < 1e-5, "{a} vs {e}");
    }
}

/// Two contacts 8 cm apart, 1 cm offset in height, normals inclined 25 deg upward, friction `mu`.
fn inclined_pair(mu: f64) -> Vec<Contact> {
    let t = 25f64.to_radians();
    vec![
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
    ]
}

/// The same problem solved by `reused` and by a fresh solver (no load).
fn reused_and_fresh(
    reused: &mut GfoSolver,
    cs: &[Contact],
    b: &GfoBounds,
) -> (GfoResult, GfoResult) {
    let a = reused.solve(cs, b, &Vector6::zeros()).unwrap();
    let f = GfoSolver::new(cs.len())
        .unwrap()
        .solve(cs, b, &Vector6::zeros())
        .unwrap();
    (a, f)
}

#[test]
fn reused_solver_matches_a_fresh_one() {
    let mut reused = GfoSolver::new(2).unwrap();
    let b = GfoBounds {
        f_min: 1.0,
        f_max: 10.0,
    };
    for mu in [0.05, 0.6, 0.3, 0.9] {
        let cs = inclined_pair(mu);
        let (a, f) = reused_and_fresh(&mut reused, &cs, &b);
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

#[test]
fn iteration_budget_bounds_a_call_and_falls_back_to_the_last_good_forces() {
    let b = GfoBounds {
        f_min: 1.5,
        f_max: 10.0,
    };
    let w = Vector6::new(0.0, 0.0, -2.0, 0.0, 0.0, 0.0);
    // one iteration: no call can finish; before any good call the forces are the centre-bound ones
    let mut s = GfoSolver::new(2)
        .unwrap()
        .with_budget(GfoBudget {
            max_iterations: 1,
            time_limit: None,
        })
        .unwrap();
    let r = s.solve(&opposed(0.5), &b, &w).unwrap();
    assert_eq!(r.status, GfoStatus::Failed, "{r:?}");
    assert!(r.over_budget && r.fallback);
    assert_eq!(r.fallback_kind, Some(GfoFallback::CentreBound));
    assert!(r.iterations <= 1, "{}", r.iterations);
    // a solver with the default budget solves it; cut to one iteration it returns those forces again
    let mut s = GfoSolver::new(2).unwrap();
    let good = s.solve(&opposed(0.5), &b, &w).unwrap();
    assert_eq!(good.status, GfoStatus::Solved, "{good:?}");
    assert!(!good.over_budget);
    assert!(good.iterations <= GFO_MAX_ITERATIONS);
    let mut s = s
        .with_budget(GfoBudget {
            max_iterations: 1,
            time_limit: None,
        })
        .unwrap();
    let r = s.solve(&opposed(0.5), &b, &w).unwrap();
    assert!(r.over_budget, "{r:?}");
    assert_eq!(r.fallback_kind, Some(GfoFallback::LastGood));
    assert_eq!(r.forces, good.forces);
    assert!(r.residuals.max() <= GFO_TOLERANCE, "{:?}", r.residuals);
}

#[test]
fn zero_iteration_budget_is_an_error() {
    let e = GfoSolver::new(2).unwrap().with_budget(GfoBudget {
        max_iterations: 0,
        time_limit: None,
    });
    assert!(e.is_err());
}

#[test]
fn a_spent_time_limit_skips_every_attempt() {
    let mut s = GfoSolver::new(2)
        .unwrap()
        .with_budget(GfoBudget {
            max_iterations: GFO_MAX_ITERATIONS,
            time_limit: Some(Duration::ZERO),
        })
        .unwrap();
    let b = GfoBounds {
        f_min: 1.5,
        f_max: 10.0,
    };
    let r = s.solve(&opposed(0.5), &b, &Vector6::zeros()).unwrap();
    assert!(r.over_budget, "{r:?}");
    assert_eq!(r.iterations, 0);
    assert_eq!(r.solver_status, "OverBudget");
}

/// An infeasible streak: after an infeasible call the least-violation problem is solved first, and where it
/// proves eq. 7 infeasible (wrench residual above CLEARLY_INFEASIBLE) the exact solve is skipped. Every
/// answer is the one a fresh solver gives; only the work differs.
#[test]
fn an_infeasible_streak_skips_the_exact_solve_with_the_same_answers() {
    let b = GfoBounds {
        f_min: 1.0,
        f_max: 10.0,
    };
    let mut reused = GfoSolver::new(2).unwrap();
    // infeasible, infeasible (the streak), feasible (the relaxation first finds no proof), infeasible
    for (k, mu) in [0.05, 0.06, 0.9, 0.05].into_iter().enumerate() {
        let cs = inclined_pair(mu);
        let (a, f) = reused_and_fresh(&mut reused, &cs, &b);
        assert_eq!(
            (a.status, a.fallback_kind),
            (f.status, f.fallback_kind),
            "call {k}"
        );
        assert_eq!(a.forces, f.forces, "call {k}");
        if k == 1 {
            assert_eq!(a.solver_status, "LeastViolationResidual");
            assert!(a.residuals.wrench > CLEARLY_INFEASIBLE, "{a:?}");
            assert!(
                a.iterations < f.iterations,
                "{} vs {}",
                a.iterations,
                f.iterations
            );
        } else {
            assert_eq!(a.solver_status, f.solver_status, "call {k}");
        }
        let expected = if k == 2 {
            GfoStatus::Solved
        } else {
            GfoStatus::Infeasible
        };
        assert_eq!(a.status, expected, "call {k}");
    }
}

/// A grasp the GFO cannot balance by far (`data/gfo/far-infeasible.json`, from a method run of the benchmark
/// suite: cylinder-016 of seed 20261225, three fingers opposite the thumb at the friction bound mu >= 0.032,
/// 3 N each, the 0.152 kg object's weight along +x): the least-violation problem, solved first in the streak,
/// is solved in one attempt, without the refined retry that its fast solve needed at eq. 7's feasibility
/// tolerance ([`LEAST_VIOLATION_TOL_FEAS`]).
#[test]
fn a_far_infeasible_grasp_is_answered_by_one_least_violation_attempt() {
    let p = crate::grasp::problem::parse(
        "far-infeasible.json",
        include_str!("../../../data/gfo/far-infeasible.json"),
    )
    .unwrap();
    let mut s = GfoSolver::new(p.contacts.len()).unwrap();
    let first = s.solve(&p.contacts, &p.bounds, &p.wrench).unwrap();
    assert_eq!(first.status, GfoStatus::Infeasible);
    let r = s.solve(&p.contacts, &p.bounds, &p.wrench).unwrap();
    assert_eq!(r.solver_status, "LeastViolationResidual", "{r:?}");
    assert!(r.residuals.wrench > CLEARLY_INFEASIBLE, "{r:?}");
    assert!(
        r.residuals
            .cone
            .max(r.residuals.lower)
            .max(r.residuals.upper)
            <= GFO_TOLERANCE
    );
    // 9 iterations; 27 at 1e-8 (the fast attempt's 16 ending `InsufficientProgress`, then the refined retry)
    assert!(r.iterations <= 15, "{} iterations", r.iterations);
}
