use hx::hand::HandSensors;
use hx::sim::object::ObjectSpec;
use hx::sim::{Fidelity, SimHand};
fn main() {
    let obj = ObjectSpec::load(&std::env::args().nth(1).unwrap_or("obj2".into())).unwrap();
    let mut h = SimHand::new(obj, Fidelity::Articulated, 1).unwrap();
    println!(
        "qpre {:?}",
        h.pregrasp_q()
            .iter()
            .map(|x| (x * 100.0).round() / 100.0)
            .collect::<Vec<_>>()
    );
    let t = std::time::Instant::now();
    let r = h.pregrasp_with(|h| {
        let step = (h.time() * 1000.0).round() as u64;
        if step % 100 == 0 {
            let o = h.observe();
            let tc = h.true_tip_centres();
            println!(
                "q {:?}",
                o.q.iter()
                    .map(|x| (x * 100.0).round() / 100.0)
                    .collect::<Vec<_>>()
            );
            println!(
                "t {:.2} touch {:?} f {:?} tips {:?} obj {:?}",
                o.t,
                o.touch,
                o.forces
                    .iter()
                    .map(|f| (f.norm() * 100.0).round() / 100.0)
                    .collect::<Vec<_>>(),
                tc.iter()
                    .map(|p| [
                        (p.x * 1000.0).round(),
                        (p.y * 1000.0).round(),
                        (p.z * 1000.0).round()
                    ])
                    .collect::<Vec<_>>(),
                h.true_object_pose_world()
                    .translation
                    .vector
                    .iter()
                    .map(|x| (x * 1000.0).round())
                    .collect::<Vec<_>>()
            );
        }
        Ok(())
    });
    println!("{r:?} {:?}", t.elapsed());
    println!(
        "planned {:?}",
        h.model().tip_positions(&nalgebra::DVector::zeros(16)).len()
    );
}
