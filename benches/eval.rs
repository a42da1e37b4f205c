//! `hx evaluate`'s library path on the experiment's size: 120 run logs of 16 s (poses at 100 Hz, fingertips
//! at 1 kHz, 4 fingers), read in parallel, evaluated, Table I and figures written. Bar: <= 5 s.
//!
//! The logs are generated once into `$HX_EVAL_BENCH_DIR` (default: a temporary folder) so the binary can be
//! timed on the same files: `HX_EVAL_BENCH_DIR=/tmp/logs cargo bench --bench eval`, then
//! `time hx evaluate /tmp/logs/*.mcap --out /tmp/results`.

use criterion::{criterion_group, criterion_main, Criterion};
use hx::eval::{RunData, RunLabel};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::path::PathBuf;

/// Tiny deterministic generator (SplitMix64) for the runs' variations.
struct SplitMix(u64);
impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn run(object: usize, task: usize, method: &str, seed: u64) -> RunData {
    let mut rng = SplitMix(seed * 1000 + (object * 10 + task) as u64 + method.len() as u64);
    let err = if method == "baseline" { 0.25 } else { 0.18 };
    let t: Vec<f64> = (0..1600).map(|k| k as f64 * 0.01).collect();
    let desired: Vec<Isometry3<f64>> = t
        .iter()
        .map(|&tk| {
            Isometry3::from_parts(
                Translation3::new(0.08, 0.01 * tk.sin(), 0.05 + 0.001 * tk),
                UnitQuaternion::from_euler_angles(0.3 * (tk / 16.0), 0.1 * tk.sin(), 0.0),
            )
        })
        .collect();
    let actual = desired
        .iter()
        .map(|d| {
            let jitter = UnitQuaternion::from_euler_angles(err * rng.next(), err * rng.next(), 0.0);
            let mut a = Isometry3::from_parts(d.translation, d.rotation * jitter);
            a.translation.vector += Vector3::new(0.005 * rng.next(), 0.0, 0.0);
            a
        })
        .collect();
    let tip_t: Vec<f64> = (0..16000).map(|k| k as f64 * 0.001).collect();
    let tip_forces = tip_t
        .iter()
        .map(|_| {
            (0..4)
                .map(|_| {
                    let f = 2.0 + 2.0 * rng.next() - if rng.next() < err * 0.3 { 2.0 } else { 0.0 };
                    Vector3::new(0.1 * rng.next(), 0.1, f)
                })
                .collect()
        })
        .collect();
    RunData {
        label: RunLabel {
            source: String::new(),
            object: format!("obj{object}"),
            task: format!("task{task}"),
            method: method.to_string(),
            seed: Some(seed),
            failed: false,
            failure_reason: None,
        },
        t,
        desired,
        actual,
        tip_t,
        tip_forces,
    }
}

fn logs() -> (Option<tempfile::TempDir>, Vec<PathBuf>) {
    let (tmp, dir) = match std::env::var_os("HX_EVAL_BENCH_DIR") {
        Some(d) => (None, PathBuf::from(d)),
        None => {
            let t = tempfile::tempdir().expect("temporary folder");
            let p = t.path().to_path_buf();
            (Some(t), p)
        }
    };
    let mut files = Vec::new();
    for object in 1..=3 {
        for task in 1..=2 {
            for method in ["baseline", "exploration"] {
                for seed in 0..10 {
                    let p = dir.join(format!("obj{object}-task{task}-{method}-{seed}.mcap"));
                    if !p.exists() {
                        hx::eval::write_run_log(&p, &run(object, task, method, seed))
                            .expect("write log");
                    }
                    files.push(p);
                }
            }
        }
    }
    (tmp, files)
}

fn bench(c: &mut Criterion) {
    let (_keep, files) = logs();
    let out = tempfile::tempdir().expect("temporary folder");
    let mut g = c.benchmark_group("evaluate");
    g.sample_size(10);
    g.bench_function("120 logs x 16 s", |b| {
        b.iter(|| {
            let ev = hx::eval::evaluate_logs(&files, 0.5, &|| {});
            assert!(ev.skipped.is_empty());
            hx::eval::write_outputs(&ev, out.path(), &Default::default()).expect("outputs");
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
