//! Real-time factor of the simulated hand at dt = 1 ms: time for 1000 steps (1 s simulated) after a
//! pre-grasp, holding obj2. Real-time factor = 1 s / measured time.

use criterion::{criterion_group, criterion_main, Criterion};
use hx::hand::{Hand, HandSensors};
use hx::sim::object::ObjectSpec;
use hx::sim::{Fidelity, SimHand};

fn bench_fidelity(c: &mut Criterion, fidelity: Fidelity) {
    let obj = ObjectSpec::load("obj2").expect("obj2");
    let mut hand = match SimHand::new(obj, fidelity, 1) {
        Ok(h) => h,
        Err(e) => {
            eprintln!("{}: not benchmarked: {e}", fidelity.as_str());
            return;
        }
    };
    hand.pregrasp().expect("pre-grasp");
    let cmd = hx::hand::Command {
        tip_targets: Some(hand.true_tip_centres()),
        tip_forces: Some(hand.observe().forces.clone()),
        gravity_compensation: true,
        ..Default::default()
    };
    hand.command(&cmd).expect("command");
    let mut g = c.benchmark_group("sim");
    g.sample_size(10);
    g.bench_function(format!("{}_1s_sim_dt1ms", fidelity.as_str()), |b| {
        b.iter(|| {
            for _ in 0..1000 {
                hand.advance().expect("step");
            }
        })
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_fidelity(c, Fidelity::Fingertips);
    bench_fidelity(c, Fidelity::Articulated);
}

criterion_group!(sim, benches);
criterion_main!(sim);
