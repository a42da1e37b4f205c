//! Integration tests of `hx::grasp`: property tests of the GFO and the force balancing (against clarabel),
//! analytic cases, and the `hx gfo` command line (exit codes 0, 1, 2).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use hx::grasp::{
    balance, grasp_matrix, normal_tangential, Contact, GfoBounds, GfoSolver, GfoStatus,
};
use nalgebra::{DVector, Rotation3, Unit, Vector3, Vector6};
use proptest::prelude::*;
use std::path::Path;

const TOL: f64 = 1e-6;

fn v3() -> impl Strategy<Value = Vector3<f64>> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

fn unit() -> impl Strategy<Value = Vector3<f64>> {
    v3().prop_filter("nonzero", |v| v.norm() > 0.1)
        .prop_map(|v| v.normalize())
}

/// Independent check of every GFO constraint, from the grasp matrix.
fn check_constraints(cs: &[Contact], b: &GfoBounds, w: &Vector6<f64>, forces: &[Vector3<f64>]) {
    let ps: Vec<Vector3<f64>> = cs.iter().map(|c| c.p).collect();
    let h = DVector::from_iterator(
        3 * forces.len(),
        forces.iter().flat_map(|f| f.iter().copied()),
    );
    let wrench = grasp_matrix(&ps) * h;
    for k in 0..6 {
        assert!(
            (wrench[k] + w[k]).abs() <= TOL,
            "wrench row {k}: {}",
            wrench[k] + w[k]
        );
    }
    for (i, (c, f)) in cs.iter().zip(forces).enumerate() {
        let n = c.n.normalize();
        let (fn_, ft) = normal_tangential(f, &n);
        assert!(
            ft <= c.mu * fn_ + TOL,
            "cone {i}: ft {ft} > mu fn {}",
            c.mu * fn_
        );
        assert!(fn_ >= b.f_min - TOL, "lower {i}: {fn_} < {}", b.f_min);
        assert!(
            f.norm() <= b.f_max + TOL,
            "upper {i}: {} > {}",
            f.norm(),
            b.f_max
        );
    }
}

/// Rotates `v` by `angle` about an axis perpendicular to it (chosen from `axis_seed`).
fn tilt(v: &Vector3<f64>, axis_seed: &Vector3<f64>, angle: f64) -> Vector3<f64> {
    let mut axis = v.cross(axis_seed);
    if axis.norm() < 1e-6 {
        axis = v.cross(&Vector3::new(0.3, -0.7, 0.2));
    }
    Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle) * v
}

/// The inclined family of `low_friction_inclined_normals_are_infeasible`: one contact at +x and `n - 1` at -x,
/// every normal tilted up by `tilt_deg`, mu = `frac` tan(tilt) (at least 0.01).
fn inclined(n: usize, tilt_deg: f64, frac: f64) -> Vec<Contact> {
    let t = tilt_deg.to_radians();
    let mu = (0.01f64).max(frac * t.tan());
    let mut cs = vec![Contact::new(
        Vector3::new(0.03, 0.0, 0.0),
        Vector3::new(-t.cos(), 0.0, t.sin()),
        mu,
    )];
    for k in 0..n - 1 {
        cs.push(Contact::new(
            Vector3::new(-0.03, 0.02 * k as f64 - 0.02, 0.0),
            Vector3::new(t.cos(), 0.0, t.sin()),
            mu,
        ));
    }
    cs
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, .. ProptestConfig::default() })]

    /// Random layouts: whatever the status, a solved result meets every constraint to 1e-6 and an
    /// unsolved one is flagged as the fallback.
    #[test]
    fn random_layouts_solved_gfo_meets_all_constraints(
        raw in prop::collection::vec((v3(), unit(), 0.0..0.6f64, 0.2..1.2f64), 2..=6),
        f_min in 0.1..2.0f64, ratio in 2.0..20.0f64,
        wf in v3(), wt in v3(), load in 0.0..1.0f64,
    ) {
        let cs: Vec<Contact> = raw.iter().map(|(p, seed, ang, mu)| {
            let p = p * 0.06;
            let inward = if p.norm() > 1e-3 { -p.normalize() } else { *seed };
            Contact::new(p, tilt(&inward, seed, *ang), *mu)
        }).collect();
        let b = GfoBounds { f_min, f_max: f_min * ratio };
        let w = Vector6::new(wf.x, wf.y, wf.z, 0.02 * wt.x, 0.02 * wt.y, 0.02 * wt.z) * load;
        let mut s = GfoSolver::new(cs.len()).unwrap();
        let r = s.solve(&cs, &b, &w).unwrap();
        prop_assert_eq!(r.forces.len(), cs.len());
        if r.status == GfoStatus::Solved {
            prop_assert!(!r.fallback);
            check_constraints(&cs, &b, &w, &r.forces);
        } else {
            prop_assert!(r.fallback);
        }
    }

    /// Antipodal pairs with normals tilted inside the cone are feasible by construction: always solved,
    /// constraints met, objective no worse than the constructed feasible point.
    #[test]
    fn antipodal_layouts_are_solved(
        pairs in prop::collection::vec((unit(), unit(), unit(), 0.01..0.06f64, 0.0..0.8f64, 0.0..0.8f64), 1..=3),
        mu in 0.2..1.2f64, f_min in 0.1..2.0f64, ratio in 2.0..20.0f64,
    ) {
        let mut cs = Vec::new();
        let mut feasible_objective = 0.0;
        for (u, s1, s2, r, a1, a2) in &pairs {
            let a = a1 * mu.atan();
            let b = a2 * mu.atan();
            cs.push(Contact::new(u * *r, tilt(&-u, s1, a), mu));
            cs.push(Contact::new(-u * *r, tilt(u, s2, b), mu));
            // Force along the pair line with normal part >= f_min at both ends.
            feasible_objective += 2.0 * f_min / a.cos().min(b.cos());
        }
        // Skip the rare draws with (nearly) coincident contacts.
        for i in 0..cs.len() {
            for j in 0..i {
                prop_assume!((cs[i].p - cs[j].p).norm() > 1e-3);
            }
        }
        let bd = GfoBounds { f_min, f_max: f_min * ratio };
        let w = Vector6::zeros();
        let r = GfoSolver::new(cs.len()).unwrap().solve(&cs, &bd, &w).unwrap();
        prop_assert_eq!(r.status, GfoStatus::Solved, "{:?}", r);
        check_constraints(&cs, &bd, &w, &r.forces);
        prop_assert!(r.objective <= feasible_objective + 1e-6);
    }

    /// Opposed parallel contacts holding a weight: the optimum is the analytic one,
    /// f = (-/+F, 0, W/2) with F = max(b_low, W / (2 mu)).
    #[test]
    fn opposed_parallel_contacts_give_the_analytic_optimum(
        a in 0.01..0.08f64, mu in 0.1..1.5f64, weight in 0.0..10.0f64, b_low in 0.1..3.0f64,
    ) {
        let cs = [
            Contact::new(Vector3::new(a, 0.0, 0.0), -Vector3::x(), mu),
            Contact::new(Vector3::new(-a, 0.0, 0.0), Vector3::x(), mu),
        ];
        let bd = GfoBounds { f_min: b_low, f_max: 1000.0 };
        let w = Vector6::new(0.0, 0.0, -weight, 0.0, 0.0, 0.0);
        let r = GfoSolver::new(2).unwrap().solve(&cs, &bd, &w).unwrap();
        prop_assert_eq!(r.status, GfoStatus::Solved);
        let big_f = b_low.max(weight / (2.0 * mu));
        let expected = 2.0 * (big_f * big_f + weight * weight / 4.0).sqrt();
        prop_assert!((r.objective - expected).abs() <= 1e-6 * (1.0 + expected), "{} vs {}", r.objective, expected);
        prop_assert!((r.forces[0] - Vector3::new(-big_f, 0.0, weight / 2.0)).norm() <= 1e-5);
        prop_assert!((r.forces[1] - Vector3::new(big_f, 0.0, weight / 2.0)).norm() <= 1e-5);
    }

    /// All normals tilted up by `tilt` with mu < tan(tilt): every force pushes up, nothing balances it:
    /// certified infeasible, never a solution.
    #[test]
    fn low_friction_inclined_normals_are_infeasible(
        n in 2usize..=5, tilt_deg in 10.0..40.0f64, frac in 0.0..0.9f64,
    ) {
        let cs = inclined(n, tilt_deg, frac);
        let bd = GfoBounds { f_min: 1.0, f_max: 10.0 };
        let r = GfoSolver::new(n).unwrap().solve(&cs, &bd, &Vector6::zeros()).unwrap();
        prop_assert_eq!(r.status, GfoStatus::Infeasible, "{:?}", r);
        prop_assert!(r.fallback);
        if r.over_budget {
            // a rare problem needs more iterations than a call's budget (one at 105, against a median of
            // 43 and at most 69 in the 441 problems around it): the documented over-budget fallback
            prop_assert_eq!(r.iterations, hx::grasp::GFO_MAX_ITERATIONS);
            prop_assert_eq!(r.fallback_kind, Some(hx::grasp::GfoFallback::CentreBound));
        } else {
            // The least-violation fallback: inside every cone and bound, only the balance given up.
            prop_assert_eq!(r.fallback_kind, Some(hx::grasp::GfoFallback::LeastViolation));
            prop_assert!(r.residuals.cone <= 1e-6 && r.residuals.lower <= 1e-6 && r.residuals.upper <= 1e-6, "{:?}", r.residuals);
            prop_assert!(r.residuals.wrench > 1e-3, "{:?}", r.residuals);
        }
    }

    /// A solver reused over a sequence of problems gives exactly what a fresh solver gives, and is set up
    /// only once.
    #[test]
    fn reused_solver_equals_fresh_solver(
        seq in prop::collection::vec(prop::collection::vec((v3(), unit(), 0.0..0.6f64), 3), 1..5),
        mu in 0.3..1.0f64,
    ) {
        let mut reused = GfoSolver::new(3).unwrap();
        let bd = GfoBounds { f_min: 0.5, f_max: 8.0 };
        let w = Vector6::new(0.0, 0.0, -1.0, 0.0, 0.0, 0.0);
        for raw in &seq {
            let cs: Vec<Contact> = raw.iter().map(|(p, seed, ang)| {
                let p = p * 0.05;
                let inward = if p.norm() > 1e-3 { -p.normalize() } else { *seed };
                Contact::new(p, tilt(&inward, seed, *ang), mu)
            }).collect();
            let a = reused.solve(&cs, &bd, &w).unwrap();
            let f = GfoSolver::new(3).unwrap().solve(&cs, &bd, &w).unwrap();
            prop_assert_eq!(a.status, f.status);
            prop_assert_eq!(a.forces, f.forces);
        }
        prop_assert_eq!(reused.setups(), 1);
    }

    /// Force balancing matches clarabel's solution of the (unregularised) eq. 6 QP in objective, stays in
    /// its bounds, and is never worse than all-at-c_low.
    #[test]
    fn balance_matches_clarabel(
        raw in prop::collection::vec((v3(), unit()), 2..=5),
        c_low in 0.1..2.0f64, ratio in 1.0..10.0f64,
    ) {
        let ps: Vec<Vector3<f64>> = raw.iter().map(|(p, _)| p * 0.05).collect();
        let ds: Vec<Vector3<f64>> = raw.iter().map(|(_, d)| *d).collect();
        let c_up = c_low * ratio;
        let r = balance(&ds, &ps, c_low, c_up).unwrap();
        for c in &r.coefficients {
            prop_assert!(*c >= c_low - 1e-12 && *c <= c_up + 1e-12);
        }
        let ours = 0.5 * r.wrench.norm_squared();
        let reference = clarabel_balance(&ds, &ps, c_low, c_up);
        let scale = c_up * c_up;
        prop_assert!(ours <= reference + 1e-7 * scale, "ours {} clarabel {}", ours, reference);
        let at_low: Vec<Vector3<f64>> = ds.iter().map(|d| d * c_low).collect();
        let w_low = hx::grasp::net_wrench(&ps, &at_low);
        prop_assert!(ours <= 0.5 * w_low.norm_squared() + 1e-12);
    }
}

/// Eq. 6 as a clarabel QP: minimise 1/2 c^T (A^T A) c, c_low <= c <= c_up. Returns the objective.
fn clarabel_balance(ds: &[Vector3<f64>], ps: &[Vector3<f64>], l: f64, u: f64) -> f64 {
    let n = ds.len();
    let cols: Vec<Vector6<f64>> = ds
        .iter()
        .zip(ps)
        .map(|(d, p)| {
            let t = p.cross(d);
            Vector6::new(d.x, d.y, d.z, t.x, t.y, t.z)
        })
        .collect();
    // Upper triangle of P, column by column.
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..n {
        for i in 0..=j {
            rowval.push(i);
            nzval.push(cols[i].dot(&cols[j]));
        }
        colptr.push(rowval.len());
    }
    let p = CscMatrix::new(n, n, colptr, rowval, nzval);
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..n {
        rowval.push(j);
        nzval.push(-1.0);
        rowval.push(n + j);
        nzval.push(1.0);
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(2 * n, n, colptr, rowval, nzval);
    let mut b = vec![-l; n];
    b.extend(std::iter::repeat_n(u, n));
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-12,
        tol_gap_rel: 1e-12,
        tol_feas: 1e-12,
        ..DefaultSettings::default()
    };
    let mut s = DefaultSolver::new(
        &p,
        &vec![0.0; n],
        &a,
        &b,
        &[SupportedConeT::NonnegativeConeT(2 * n)],
        settings,
    )
    .unwrap();
    s.solve();
    assert!(matches!(
        s.solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ));
    let c = &s.solution.x;
    let mut w = Vector6::zeros();
    for (ci, col) in c.iter().zip(&cols) {
        w += col * ci.clamp(l, u);
    }
    0.5 * w.norm_squared()
}

#[test]
fn thumb_against_two_fingers_squeezes_minimally() {
    // No load: thumb 2 b_low, fingers b_low each -> objective 4 b_low.
    let cs = [
        Contact::new(Vector3::new(0.04, 0.0, 0.0), -Vector3::x(), 0.5),
        Contact::new(Vector3::new(-0.04, 0.02, 0.0), Vector3::x(), 0.5),
        Contact::new(Vector3::new(-0.04, -0.02, 0.0), Vector3::x(), 0.5),
    ];
    let bd = GfoBounds {
        f_min: 1.25,
        f_max: 10.0,
    };
    let r = GfoSolver::new(3)
        .unwrap()
        .solve(&cs, &bd, &Vector6::zeros())
        .unwrap();
    assert_eq!(r.status, GfoStatus::Solved);
    assert!((r.objective - 5.0).abs() < 1e-6, "{}", r.objective);
    assert!((r.forces[0].x + 2.5).abs() < 1e-6);
}

#[test]
fn upper_bound_makes_a_heavy_load_infeasible() {
    let cs = [
        Contact::new(Vector3::new(0.04, 0.0, 0.0), -Vector3::x(), 0.5),
        Contact::new(Vector3::new(-0.04, 0.0, 0.0), Vector3::x(), 0.5),
    ];
    // Holding 30 N needs 15 N of friction each, i.e. 30 N normal: above f_max = 10 N.
    let bd = GfoBounds {
        f_min: 1.0,
        f_max: 10.0,
    };
    let w = Vector6::new(0.0, 0.0, -30.0, 0.0, 0.0, 0.0);
    let r = GfoSolver::new(2).unwrap().solve(&cs, &bd, &w).unwrap();
    assert_eq!(r.status, GfoStatus::Infeasible, "{r:?}");
    assert!(r.fallback);
}

// ---------------------------------------------------------------- CLI

fn hx() -> assert_cmd::Command {
    assert_cmd::cargo::cargo_bin_cmd!("hx")
}

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/gfo")
        .join(name)
        .display()
        .to_string()
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = hx().args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn cli_solves_the_example_problems() {
    let (code, out, err) = run(&["gfo", &data("box4.json")]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("status: solved"), "{out}");
    assert!(out.contains("objective"));
    let (code, out, _) = run(&["gfo", "--json", &data("inclined.json")]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "solved");
    assert_eq!(v["fallback"], false);
    assert_eq!(v["version"], 1);
    for k in ["wrench", "cone", "lower", "upper"] {
        assert!(v["residuals"][k].as_f64().unwrap() <= TOL, "{k}");
    }
    assert_eq!(v["contacts"].as_array().unwrap().len(), 4);
}

#[test]
fn cli_infeasible_exits_1_and_says_so() {
    let file = data("infeasible.json");
    let (code, out, err) = run(&["gfo", &file]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        err.contains("infeasible") && err.contains("infeasible.json"),
        "{err}"
    );
    assert!(out.contains("FALLBACK"), "{out}");
    let (code, out, _) = run(&["gfo", "--json", &file]);
    assert_eq!(code, 1);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "infeasible");
    assert_eq!(v["fallback"], true);
    assert_eq!(v["fallback_kind"], "least-violation");
}

#[test]
fn cli_malformed_problems_exit_2_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let good = r#"{"contacts":[{"p":[0.04,0,0],"n":[-1,0,0]},{"p":[-0.04,0,0],"n":[1,0,0]}],
        "mu":0.5,"f_min":1.0,"f_max":10.0}"#;
    let cases = [
        (
            "missing.json",
            good.replace("\"f_max\":10.0", "\"f_maxx\":10.0"),
            "f_max",
        ),
        ("nofmin.json", good.replace("\"f_min\":1.0,", ""), "f_min"),
        (
            "nan.json",
            good.replace("0.04,0,0]", "NaN,0,0]"),
            "nan.json",
        ),
        (
            "one.json",
            r#"{"contacts":[{"p":[0,0,0],"n":[1,0,0]}],"mu":0.5,"f_min":1,"f_max":2}"#.to_string(),
            "contacts",
        ),
        (
            "zero.json",
            good.replace("[-1,0,0]", "[0,0,0]"),
            "contacts[0].n",
        ),
        (
            "bounds.json",
            good.replace("\"f_min\":1.0", "\"f_min\":20.0"),
            "f_min",
        ),
        ("mu.json", good.replace("\"mu\":0.5", "\"mu\":-0.1"), "mu"),
        (
            "nomu.json",
            good.replace("\"mu\":0.5,", ""),
            "contacts[0].mu",
        ),
    ];
    for (name, text, field) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let (code, out, err) = run(&["gfo", path.to_str().unwrap()]);
        assert_eq!(code, 2, "{name}: {out}{err}");
        assert!(err.contains(name), "{name}: {err}");
        assert!(err.contains(field), "{name}: {err}");
        assert!(
            out.is_empty(),
            "{name}: nothing printed on bad input: {out}"
        );
    }
    let (code, _, err) = run(&["gfo", dir.path().join("absent.json").to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("absent.json"));
}

/// The infeasible problem of the inclined family proptest found to need more than a call's budget with the
/// former solver settings (105 iterations; gap tolerance 1e-8, step fraction 0.99): it takes 27 now. With a
/// budget of 10 the call stops there with the flagged centre-bound forces; with the default one the
/// least-violation forces come out, inside every cone and bound.
#[test]
fn an_infeasible_problem_past_the_iteration_budget_falls_back_flagged() {
    let n = 4;
    let cs = inclined(n, 23.764159887538003, 0.6027217244466727);
    let bd = GfoBounds {
        f_min: 1.0,
        f_max: 10.0,
    };
    let budget = hx::grasp::GfoBudget {
        max_iterations: 10,
        time_limit: None,
    };
    let r = GfoSolver::new(n)
        .unwrap()
        .with_budget(budget)
        .unwrap()
        .solve(&cs, &bd, &Vector6::zeros())
        .unwrap();
    assert_ne!(r.status, GfoStatus::Solved, "{r:?}");
    assert!(r.over_budget && r.fallback, "{r:?}");
    assert_eq!(r.iterations, 10);
    assert_eq!(r.fallback_kind, Some(hx::grasp::GfoFallback::CentreBound));
    let r = GfoSolver::new(n)
        .unwrap()
        .solve(&cs, &bd, &Vector6::zeros())
        .unwrap();
    assert_eq!(r.status, GfoStatus::Infeasible);
    assert!(!r.over_budget && r.iterations > 10 && r.iterations < hx::grasp::GFO_MAX_ITERATIONS);
    assert_eq!(
        r.fallback_kind,
        Some(hx::grasp::GfoFallback::LeastViolation)
    );
    assert!(r.residuals.cone <= 1e-6 && r.residuals.lower <= 1e-6 && r.residuals.upper <= 1e-6);
}
