//! Benchmarks of `hx::grasp`: GFO with the solver structure reused (3, 4, 5 contacts; aligned and
//! 25-degree-inclined normals; a streak of infeasible ticks), force balancing and virtual springs.

use criterion::{criterion_group, criterion_main, Criterion};
use hx::grasp::{balance, Contact, GfoBounds, GfoSolver, GfoStatus, VirtualSprings};
use nalgebra::{Vector3, Vector6};
use std::hint::black_box;
use std::time::Duration;

/// A thumb at +x opposing `n - 1` fingers at -x spread along y; normals inward, tilted up by `tilt_deg`.
/// `shift` moves the fingers slightly so that consecutive solves get different data.
fn layout(n: usize, tilt_deg: f64, mu: f64, shift: f64) -> Vec<Contact> {
    let t = tilt_deg.to_radians();
    let mut cs = vec![Contact::new(
        Vector3::new(0.03, 0.0, 0.005),
        Vector3::new(-t.cos(), 0.0, t.sin()),
        mu,
    )];
    for k in 0..n - 1 {
        let y = if n == 2 {
            0.0
        } else {
            -0.025 + 0.05 * k as f64 / (n - 2) as f64
        };
        cs.push(Contact::new(
            Vector3::new(-0.03, y + shift, -0.002 * k as f64),
            Vector3::new(t.cos(), 0.0, t.sin()),
            mu,
        ));
    }
    cs
}

fn bench_gfo(c: &mut Criterion) {
    let mut g = c.benchmark_group("gfo");
    g.warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2));
    let bounds = GfoBounds {
        f_min: 1.0,
        f_max: 10.0,
    };
    let w = Vector6::new(0.0, 0.0, -1.962, 0.0, 0.0, 0.0);
    for n in [3, 4, 5] {
        for (name, tilt) in [("aligned", 0.0), ("inclined25", 25.0)] {
            let problems = [layout(n, tilt, 0.8, 0.0), layout(n, tilt, 0.8, 0.001)];
            let mut solver = GfoSolver::new(n).expect("solver");
            for p in &problems {
                let r = solver.solve(p, &bounds, &w).expect("solve");
                assert_eq!(r.status, GfoStatus::Solved, "{name} {n}: {r:?}");
            }
            let mut k = 0;
            g.bench_function(format!("{n}_{name}_reused"), |b| {
                b.iter(|| {
                    k ^= 1;
                    black_box(
                        solver
                            .solve(black_box(&problems[k]), &bounds, &w)
                            .expect("solve"),
                    )
                })
            });
        }
    }
    // an infeasible streak far from balance (data/gfo/far-infeasible.json, a tick of a method run of the
    // benchmark suite): every call after the first answers with the least-violation forces alone
    let far = hx::grasp::problem::parse(
        "far-infeasible.json",
        include_str!("../data/gfo/far-infeasible.json"),
    )
    .expect("problem");
    let mut solver = GfoSolver::new(far.contacts.len()).expect("solver");
    let r = solver
        .solve(&far.contacts, &far.bounds, &far.wrench)
        .expect("solve");
    assert_eq!(r.status, GfoStatus::Infeasible, "{r:?}");
    g.bench_function("4_far_infeasible_streak", |b| {
        b.iter(|| {
            black_box(
                solver
                    .solve(black_box(&far.contacts), &far.bounds, &far.wrench)
                    .expect("solve"),
            )
        })
    });
    let problem = layout(4, 0.0, 0.8, 0.0);
    g.bench_function("4_aligned_fresh", |b| {
        b.iter(|| {
            black_box(
                GfoSolver::new(4)
                    .expect("solver")
                    .solve(black_box(&problem), &bounds, &w)
                    .expect("solve"),
            )
        })
    });
    g.finish();
}

fn bench_balance_vsf(c: &mut Criterion) {
    let mut g = c.benchmark_group("grasp_small");
    g.warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2));
    let cs = layout(4, 25.0, 0.8, 0.0);
    let ps: Vec<Vector3<f64>> = cs.iter().map(|c| c.p).collect();
    // Directions as during exploration: some rotated away from the normal.
    let dirs: Vec<Vector3<f64>> = cs
        .iter()
        .enumerate()
        .map(|(i, c)| c.n + Vector3::new(0.0, 0.1 * i as f64, -0.05))
        .collect();
    g.bench_function("balance_4", |b| {
        b.iter(|| black_box(balance(black_box(&dirs), black_box(&ps), 1.0, 10.0).expect("balance")))
    });
    let origin = Vector3::zeros();
    let springs = VirtualSprings::at_first_touch(&ps, &origin, 2.0).expect("springs");
    let moved: Vec<Vector3<f64>> = ps.iter().map(|p| p * 0.95).collect();
    g.bench_function("vsf_4", |b| {
        b.iter(|| black_box(springs.forces(black_box(&moved), &origin).expect("forces")))
    });
    g.finish();
}

criterion_group!(benches, bench_gfo, bench_balance_vsf);
criterion_main!(benches);
