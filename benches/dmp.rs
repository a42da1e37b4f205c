//! DMP benchmarks: learning 9 DMPs from a 16 s demo at 100 Hz (bar <= 5 ms), rollout at 1 kHz (bar <= 5 ms).

use criterion::{criterion_group, criterion_main, Criterion};
use hx::dmp::{Encoding, LearnOptions, PoseDmp, Task};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let demo = Task::embedded("task2").unwrap().sample(100.0);
    for enc in [Encoding::Axes, Encoding::Quaternion] {
        let opt = LearnOptions {
            encoding: enc,
            ..Default::default()
        };
        c.bench_function(&format!("learn_{}_16s_100hz", enc.name()), |b| {
            b.iter(|| PoseDmp::learn(black_box(&demo), &opt).unwrap())
        });
        let dmp = PoseDmp::learn(&demo, &opt).unwrap();
        c.bench_function(&format!("rollout_{}_16s_1khz", enc.name()), |b| {
            b.iter(|| dmp.rollout(black_box(&dmp.start), &dmp.goal, 16.0, 1000.0))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
