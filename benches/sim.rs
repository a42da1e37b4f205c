//! Real-time factor of the simulated hand at dt = 1 ms: time for 1000 steps (1 s simulated) after a
//! pre-grasp, holding obj2. Real-time factor = 1 s / measured time. `*_v1_settings`: the fingertips fidelity with
//! its settings before the speed work (`PhysicsSettings::fingertips_v1`), to compare back to back.

use criterion::{criterion_group, criterion_main, Criterion};
use hx::hand::HandModel;
use hx::hand::HandSensors;
use hx::sim::object::ObjectSpec;
use hx::sim::{Fidelity, PhysicsSettings, SimConfig, SimHand};

fn bench_fidelity(c: &mut Criterion, fidelity: Fidelity) {
    bench_hold(c, fidelity, SimConfig::for_fidelity(fidelity), "");
}

/// `settings` (a name suffix) other than the fidelity's defaults, e.g. the fingertips fidelity's old ones.
fn bench_hold(c: &mut Criterion, fidelity: Fidelity, cfg: SimConfig, settings: &str) {
    let obj = ObjectSpec::load("obj2").expect("obj2");
    let model = HandModel::allegro().expect("allegro");
    let mut hand = match SimHand::with_model(model, obj, fidelity, 1, cfg) {
        Ok(h) => h,
        Err(e) => {
            eprintln!("{}: not benchmarked: {e}", fidelity.as_str());
            return;
        }
    };
    hand.pregrasp().expect("pre-grasp");
    let touching = hand.observe().touch.iter().filter(|&&t| t).count();
    assert_eq!(
        touching,
        4,
        "{}: the hold must touch the object",
        fidelity.as_str()
    );
    // both fidelities: the pre-grasp's own hold (hold force toward the centre, targets at the contacts), what
    // `hx sim` holds. Re-commanding the true centres as `tip_targets` (contact points), as this bench once did,
    // moves the targets a tip radius outward: the fingertips bench then measured a hand touching nothing.
    let mut g = c.benchmark_group("sim");
    g.sample_size(10);
    g.bench_function(
        format!("{}{settings}_1s_sim_dt1ms", fidelity.as_str()),
        |b| {
            b.iter(|| {
                for _ in 0..1000 {
                    hand.advance().expect("step");
                }
            })
        },
    );
    g.finish();
}

/// rapier alone on the fingertips scene (table, obj2, four tip spheres where the pre-grasp left them), pressed
/// toward their centre with 1 N each and held by a Cartesian PD written inline: the floor under
/// `fingertips_1s_sim_dt1ms` (everything above it is hx overhead).
fn bench_rapier_fingertips(c: &mut Criterion, settings: PhysicsSettings, name: &str) {
    use hx::sim::conv::{point_from_rapier, vec_to_rapier};
    use hx::sim::World;
    let obj = ObjectSpec::load("obj2").expect("obj2");
    let mut hand = SimHand::new(obj.clone(), Fidelity::Fingertips, 1).expect("hand");
    hand.pregrasp().expect("pre-grasp");
    let centres: Vec<_> = hand.true_tip_states_world().iter().map(|s| s.0).collect();
    let mut w = World::new(&obj, settings).expect("world");
    let tips: Vec<_> = centres
        .iter()
        .map(|p| w.add_tip(p, hand.model().tip_radius, 0.03).expect("tip").0)
        .collect();
    let mid = hx::sim::object::mid_range(&centres);
    let mut g = c.benchmark_group("sim");
    g.sample_size(10);
    g.bench_function(format!("rapier_fingertips{name}_1s_sim_dt1ms"), |b| {
        b.iter(|| {
            for _ in 0..1000 {
                for (k, t) in tips.iter().enumerate() {
                    let body = &mut w.pw.bodies[*t];
                    let p = point_from_rapier(body.translation());
                    let f = (mid - p).normalize() + (centres[k] - p) * 1000.0;
                    body.reset_forces(false);
                    body.add_force(vec_to_rapier(&f), false);
                }
                w.step();
            }
        })
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_rapier_fingertips(c, PhysicsSettings::default(), "");
    bench_rapier_fingertips(c, PhysicsSettings::fingertips_v1(), "_v1_settings");
    bench_fidelity(c, Fidelity::Fingertips);
    let v1 = SimConfig {
        physics: PhysicsSettings::fingertips_v1(),
        ..SimConfig::default()
    };
    bench_hold(c, Fidelity::Fingertips, v1, "_v1_settings");
    bench_fidelity(c, Fidelity::Articulated);
}

criterion_group!(sim, benches);
criterion_main!(sim);
