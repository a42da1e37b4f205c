//! Per-tick hand kinematics (FK of every link + the four tip Jacobians + gravity torques) and one-finger IK.

use criterion::{criterion_group, criterion_main, Criterion};
use hx::hand::HandModel;
use nalgebra::{DVector, Isometry3, Matrix3xX, Point3, Vector3};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let h = HandModel::allegro().expect("embedded Allegro hand");
    let q = h.mid_range_q();
    let mut poses = vec![Isometry3::identity(); h.tree.links.len()];
    let mut jac: Vec<Matrix3xX<f64>> = (0..h.fingers.len())
        .map(|_| Matrix3xX::zeros(h.dof()))
        .collect();
    let mut ug = vec![0.0; h.dof()];
    let g = Vector3::new(0.0, 0.0, -9.81);

    c.bench_function("hand/fk_all_links_and_4_tip_jacobians", |b| {
        b.iter(|| {
            h.fk_into(black_box(&q), &mut poses);
            for (f, j) in jac.iter_mut().enumerate() {
                h.tip_jacobian_into(&poses, f, j);
            }
            black_box(&jac);
        })
    });
    c.bench_function("hand/fk_jacobians_and_gravity_torques", |b| {
        b.iter(|| {
            h.fk_into(black_box(&q), &mut poses);
            for (f, j) in jac.iter_mut().enumerate() {
                h.tip_jacobian_into(&poses, f, j);
            }
            h.tree.gravity_torques_into(&poses, &g, &mut ug);
            black_box((&jac, &ug));
        })
    });
    // IK of the index finger from mid-range to a reachable target 2-3 cm away (a pre-grasp step).
    let mut q_goal = q.clone();
    q_goal[0] = 0.3;
    q_goal[1] = 1.2;
    q_goal[2] = 0.2;
    q_goal[3] = 0.9;
    let target: Point3<f64> = h.tip_positions(&q_goal)[0];
    c.bench_function("hand/ik_index_finger_cold", |b| {
        b.iter(|| black_box(h.ik_finger(0, black_box(&target), &q).expect("ik")))
    });
    // Warm start: the target moved 1 mm since the last solution (a control-loop tip target).
    let warm: DVector<f64> = h.ik_finger(0, &target, &q).expect("ik").q;
    let near = target + Vector3::new(0.001, 0.0, 0.0);
    c.bench_function("hand/ik_index_finger_warm_1mm", |b| {
        b.iter(|| black_box(h.ik_finger(0, black_box(&near), &warm).expect("ik")))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
