//! The OMD dome contact (`TipContact::Dome`): the patch on a compliant mount. The physics bars of the rigid
//! tips hold with it (slip onset at the cone, twist, J^T read-back, lift, determinism), and the sphere gives
//! way by the dome's Hertz spring.

use super::sim::{
    articulated_jt_press_with, assert_sharp_cone, hold_and_lift_with, pinch_twist,
    run_hold_contact, slab, test_tip,
};
use hx::hand::{HandModel, HandSensors};
use hx::sim::contact::{
    hertz_indentation, patch_twist_capacity, DOME_POISSON_RATIO, DOME_YOUNGS_MODULUS,
};
use hx::sim::conv::{point_from_rapier, vec_to_rapier};
use hx::sim::object::ObjectSpec;
use hx::sim::{
    DomeCompliance, Fidelity, PatchContact, PhysicsSettings, SimConfig, SimHand, TipContact,
    TipContactModel, World,
};
use nalgebra::{Point3, Vector3};

const R: f64 = 0.012;

fn dome() -> TipContact {
    TipContactModel::Dome.for_tip(R)
}

fn patch() -> TipContact {
    TipContact::Patch(PatchContact::omd_dome(R))
}

/// A tip pressed on a fixed-mass slab with `force` (N) straight down for 0.4 s: the sphere's offset from the
/// tip body along the press (m) and the force it reads on the slab (N), both averaged over the last 0.1 s.
fn dome_press(force: f64) -> (f64, f64) {
    let object = slab(0.5);
    let settings = PhysicsSettings {
        tip_contact: dome(),
        ..PhysicsSettings::default()
    };
    let mut w = World::new(&object, settings).unwrap();
    let (tip, col) = test_tip(&mut w, &Point3::new(0.0, 0.0, 0.04 + R - 1e-5), R, 0.03);
    let (mut offset, mut read, mut n) = (0.0, 0.0, 0);
    for i in 0..400 {
        let b = &mut w.pw.bodies[tip];
        b.reset_forces(false);
        b.add_force(vec_to_rapier(&Vector3::new(0.0, 0.0, -force)), false);
        w.step();
        if i >= 300 {
            let body = point_from_rapier(w.pw.bodies[tip].translation());
            let sphere = point_from_rapier(w.pw.colliders[col].translation());
            offset += sphere.z - body.z;
            read += -w.contact(col).force.z;
            n += 1;
        }
    }
    (offset / n as f64, read / n as f64)
}

/// The sphere gives way by force / stiffness and passes the press on to the slab: at the reference force (1 N)
/// that is Hertz's indentation; at 5 N five times it (the spring is linear).
#[test]
fn dome_gives_way_by_its_spring_and_passes_the_press_on() {
    let k = DomeCompliance::omd_dome(R).stiffness;
    let hertz = hertz_indentation(1.0, R, DOME_YOUNGS_MODULUS, DOME_POISSON_RATIO);
    assert!((1.0 / k - hertz).abs() < 1e-12 * hertz.max(1.0));
    for force in [1.0, 5.0] {
        let (offset, read) = dome_press(force);
        eprintln!(
            "dome, {force} N press: sphere {:.4} mm above the tip body (F/k {:.4} mm), read back {read:.4} N",
            offset * 1e3,
            force / k * 1e3
        );
        assert!(
            (offset - force / k).abs() < 0.03 * force / k,
            "{force} N: sphere offset {offset} m, spring says {} m",
            force / k
        );
        assert!(
            (read - force).abs() < 0.02 * force,
            "{force} N: read back {read} N"
        );
    }
}

/// The dome tip (on a body that hardly turns, [`test_tip`]) pressed on the slab (friction `mu`) with 5 N:
/// along the normal for 0.2 s, then tilted to `alpha` over 0.2 s, held there 0.1 s. Returns how far the
/// sphere slid along the slab in the 0.5 s after that, and the mean force it read on the slab over them.
/// (The tilt is ramped: a step tilt makes the spring's force on the sphere overshoot the pushed force, as a
/// spring on a mass does, and the overshoot is outside the cone for a tilt just inside it.)
fn dome_cone_press(settings: PhysicsSettings, mu: f64, alpha: f64) -> (f64, Vector3<f64>) {
    let object = slab(mu);
    let mut w = World::new(&object, settings).unwrap();
    let (tip, col) = test_tip(&mut w, &Point3::new(0.0, 0.0, 0.04 + R - 1e-5), R, 0.03);
    let sphere = |w: &World| {
        point_from_rapier(w.pw.colliders[col].translation()) - w.object_pose().translation.vector
    };
    let (mut start, mut sum) = (Point3::origin(), Vector3::zeros());
    for i in 0..1000 {
        let a = alpha * ((i as f64 - 200.0) / 200.0).clamp(0.0, 1.0);
        let b = &mut w.pw.bodies[tip];
        b.reset_forces(false);
        b.add_force(
            vec_to_rapier(&(Vector3::new(a.sin(), 0.0, -a.cos()) * 5.0)),
            false,
        );
        w.step();
        if i == 499 {
            start = sphere(&w);
        }
        if i >= 500 {
            sum += w.contact(col).force;
        }
    }
    let d = sphere(&w) - start;
    ((d.x * d.x + d.y * d.y).sqrt(), sum / 500.0)
}

/// The dome keeps the cone as sharp as the rigid tips, with the fingertips fidelity's settings and the
/// articulated hand's: 0.5 deg inside arctan(mu) the sphere holds, 0.5 deg outside it slides.
#[test]
fn dome_tip_starts_to_slide_at_the_friction_cone() {
    assert_sharp_cone(dome(), dome_cone_press);
}

/// The dome's patch holds a twist below its torsional friction and lets go above it, as the rigid patch does.
#[test]
fn dome_holds_a_twist_below_its_torsional_friction() {
    let p = PatchContact::omd_dome(R);
    let capacity = 2.0 * patch_twist_capacity(&p, 0.5, 2.0);
    let last = |v: Vec<f64>| v.last().copied().unwrap().abs();
    let half = last(pinch_twist(dome(), 0.5 * capacity));
    let over = last(pinch_twist(dome(), 1.5 * capacity));
    eprintln!(
        "dome, {:.3} mN m: turned {:.4} deg at half of it, {:.2} deg at 1.5 times",
        capacity * 1e3,
        half.to_degrees(),
        over.to_degrees()
    );
    assert!(
        half < 0.2f64.to_radians(),
        "turned {half} rad below the capacity"
    );
    assert!(
        over > 20f64.to_radians(),
        "turned only {over} rad above the capacity"
    );
}

/// J^T f through the dome's spring reads back as the commanded force on the articulated hand.
#[test]
fn articulated_jt_press_reads_back_dome() {
    articulated_jt_press_with(false, dome());
}

/// The articulated hand holds and lifts obj1 on the dome as on the rigid tips.
#[test]
fn held_object_lifts_articulated_dome() {
    hold_and_lift_with("obj1", Fidelity::Articulated, dome());
}

/// The dome is deterministic on the articulated hand (pre-grasp and hold: the same seed gives the same
/// readings, bit for bit) and reads differently from the rigid patch.
#[test]
fn same_seed_same_results_dome() {
    let fidelity = Fidelity::Articulated;
    let a = run_hold_contact(fidelity, dome(), 3, 0.2);
    let b = run_hold_contact(fidelity, dome(), 3, 0.2);
    let c = run_hold_contact(fidelity, dome(), 4, 0.2);
    let rigid = run_hold_contact(fidelity, patch(), 3, 0.2);
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_ne!(a, rigid, "the dome's spring changed nothing");
}

/// The fingertips fidelity's free spheres cannot carry the dome (it hangs from a finger link): the hand is
/// refused with the reason, and `hx sim` exits 2 naming it.
#[test]
fn the_fingertips_hand_refuses_the_dome() {
    let mut cfg = SimConfig::for_fidelity(Fidelity::Fingertips);
    cfg.physics.tip_contact = dome();
    let model = HandModel::allegro().unwrap();
    let err = SimHand::with_model(
        model,
        ObjectSpec::load("obj1").unwrap(),
        Fidelity::Fingertips,
        1,
        cfg,
    )
    .err()
    .expect("the fingertips hand took the dome");
    assert!(err.to_string().contains("dome"), "{err}");
    let out = assert_cmd::Command::cargo_bin("hx")
        .unwrap()
        .args([
            "sim",
            "--object",
            "obj1",
            "--seconds",
            "0.1",
            "--fidelity",
            "fingertips",
        ])
        .args(["--tip-contact", "dome"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("dome") && stderr.lines().count() == 1,
        "{stderr}"
    );
}

/// The OMD measures its dome's deflection (its force reading is the deflection times the stiffness), so the
/// dome's reported contact point is the sphere's, not the kinematic tip's: over 0.1 s of the pre-grasp's hold
/// on obj1 the mean reported point of each finger sits its force over the spring from the kinematic point,
/// along the normal, within 0.05 mm.
#[test]
fn the_dome_s_contact_point_is_the_sphere_s() {
    let mut cfg = SimConfig::for_fidelity(Fidelity::Articulated);
    cfg.physics.tip_contact = dome();
    let k = dome().compliance().unwrap().stiffness;
    let model = HandModel::allegro().unwrap();
    let r = model.tip_radius;
    let obj = ObjectSpec::load("obj1").unwrap();
    let mut h = SimHand::with_model(model, obj, Fidelity::Articulated, 1, cfg).unwrap();
    h.pregrasp().unwrap();
    let mut offsets = [Vector3::zeros(); 4];
    let mut expected = [Vector3::zeros(); 4];
    for _ in 0..100 {
        h.advance().unwrap();
        let o = h.observe();
        let normals = h.true_normals();
        let rest = h.true_tip_centres();
        for f in 0..4 {
            let n = normals[f].expect("in touch");
            offsets[f] += (o.tips[f] - (rest[f] - n * r)) / 100.0;
            expected[f] += n * ((-o.forces[f].dot(&n)).max(0.0) / k) / 100.0;
        }
    }
    for f in 0..4 {
        eprintln!(
            "finger {f}: reported point {:.4} mm from the kinematic one, force over the spring {:.4} mm",
            offsets[f].norm() * 1e3,
            expected[f].norm() * 1e3
        );
        assert!(
            expected[f].norm() > 1e-4,
            "finger {f}: pressed only {:?}",
            expected[f]
        );
        assert!(
            (offsets[f] - expected[f]).norm() < 5e-5,
            "finger {f}: reported {:?} from the kinematic point, the spring says {:?}",
            offsets[f],
            expected[f]
        );
    }
}
