//! DMP benchmarks: learning 9 DMPs from a 16 s demo at 100 Hz (bar <= 5 ms), rollout at 1 kHz (bar <= 5 ms).
//!
//! Each is measured twice: wall time (criterion's default) and the benchmark thread's CPU time
//! (`/proc/thread-self/schedstat`, ns), which stays meaningful on a machine shared with other jobs.

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{criterion_group, criterion_main, Criterion};
use hx::dmp::{Encoding, LearnOptions, PoseDmp, Task};
use std::hint::black_box;

/// CPU time of the current thread, ns (falls back to 0 where schedstat is unavailable).
struct CpuTime(WallTime);

fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(0)
}

impl Measurement for CpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        thread_cpu_ns().saturating_sub(i)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        self.0.formatter()
    }
}

fn bench<M: Measurement + 'static>(c: &mut Criterion<M>, suffix: &str) {
    let demo = Task::embedded("task2").unwrap().sample(100.0);
    for enc in [Encoding::Axes, Encoding::Quaternion] {
        let opt = LearnOptions {
            encoding: enc,
            ..Default::default()
        };
        c.bench_function(&format!("learn_{}_16s_100hz{suffix}", enc.name()), |b| {
            b.iter(|| PoseDmp::learn(black_box(&demo), &opt).unwrap())
        });
        let dmp = PoseDmp::learn(&demo, &opt).unwrap();
        c.bench_function(&format!("rollout_{}_16s_1khz{suffix}", enc.name()), |b| {
            b.iter(|| dmp.rollout(black_box(&dmp.start), &dmp.goal, 16.0, 1000.0))
        });
    }
}

fn wall(c: &mut Criterion) {
    bench(c, "");
}

fn cpu(c: &mut Criterion<CpuTime>) {
    bench(c, "_cpu");
}

criterion_group!(wall_time, wall);
criterion_group! {
    name = cpu_time;
    config = Criterion::default().with_measurement(CpuTime(WallTime));
    targets = cpu
}
criterion_main!(wall_time, cpu_time);
