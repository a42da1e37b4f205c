//! Physics and simulated-hand tests (short sim durations).

use hx::hand::HandModel;
use hx::hand::{Command, Hand, HandSensors};
use hx::sim::contact::patch_twist_capacity;
use hx::sim::conv::{point_from_rapier, vec_to_rapier};
use hx::sim::object::ObjectSpec;
use hx::sim::world::hand_groups;
use hx::sim::{Fidelity, PatchContact, PhysicsSettings, SimConfig, SimHand, TipContact, World};
use nalgebra::{Point3, Vector3};
use rapier3d::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, MassProperties, RigidBodyBuilder,
    RigidBodyHandle,
};

/// A 20 x 20 x 4 cm, 0.5 kg slab with friction `mu`, its top face at z = 0.04 m.
pub(super) fn slab(mu: f64) -> ObjectSpec {
    let text = serde_json::json!({
        "version": 1, "name": "slab", "mass": 0.5, "mu": mu,
        "parts": [{"type": "box", "half_extents": [0.1, 0.1, 0.02]}],
        "placement": {"x": 0.0, "y": 0.0},
        "grasp_points": {"index": [0.0, 0.0, 0.02], "middle": [0.05, 0.0, 0.02],
                         "ring": [-0.05, 0.0, 0.02], "thumb": [0.0, 0.05, 0.02]}
    })
    .to_string();
    ObjectSpec::from_json_str("slab", &text).unwrap()
}

/// Presses a tip (r = 12 mm) on the slab's top face with 5 N at `alpha` from the normal for `seconds`;
/// returns (tangential displacement of the tip relative to the slab (m), mean measured force on the slab).
fn press(mu: f64, alpha: f64, seconds: f64) -> (f64, Vector3<f64>) {
    press_with(PhysicsSettings::default(), mu, alpha, seconds)
}

/// A fingertip of radius `r` and mass `mass` at `centre` (world) for the settings' contact: the world's free,
/// rotation-locked tip sphere, or, for the dome (which hangs from a finger link), a sphere on a body that can
/// turn but hardly does (1000 kg m^2 about every axis: a stand-in for a finger's last link) with the dome mounted
/// on it. Returns the body to push and the fingertip's collider.
pub(super) fn test_tip(
    w: &mut World,
    centre: &Point3<f64>,
    r: f64,
    mass: f64,
) -> (RigidBodyHandle, ColliderHandle) {
    if w.settings.tip_contact.compliance().is_none() {
        return w.add_tip(centre, r, mass).unwrap();
    }
    let body = w.pw.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(vec_to_rapier(&centre.coords))
            .gravity_scale(0.0)
            .can_sleep(false)
            .additional_mass_properties(MassProperties::new(
                rapier3d::math::Vector::ZERO,
                0.0,
                rapier3d::math::Vector::splat(1000.0),
            )),
    );
    let collider = w.pw.insert_collider(
        ColliderBuilder::ball(r as f32)
            .mass(mass as f32)
            .friction(10.0)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(hand_groups()),
        Some(body),
    );
    (body, w.make_fingertip(collider, None).unwrap())
}

/// [`press`] with `settings`. The displacement is the tip sphere's (its collider's): with the dome, the sphere
/// sits on its spring, away from the tip body the force pushes.
fn press_with(settings: PhysicsSettings, mu: f64, alpha: f64, seconds: f64) -> (f64, Vector3<f64>) {
    let r = 0.012;
    let mut w = World::new(&slab(mu), settings).unwrap();
    let top = 0.04;
    let (tip, col) = test_tip(&mut w, &Point3::new(0.0, 0.0, top + r - 1e-5), r, 0.03);
    let f = Vector3::new(alpha.sin(), 0.0, -alpha.cos()) * 5.0;
    // settle with a pure normal press, then tilt the force
    let mut start = None;
    let steps = (seconds / 1e-3) as usize;
    let mut sum = Vector3::zeros();
    let mut n = 0;
    for i in 0..(200 + steps) {
        let fi = if i < 200 {
            Vector3::new(0.0, 0.0, -5.0)
        } else {
            f
        };
        let b = &mut w.pw.bodies[tip];
        b.reset_forces(false);
        b.add_force(vec_to_rapier(&fi), false);
        w.step();
        if i == 199 {
            start = Some(
                point_from_rapier(w.pw.colliders[col].translation())
                    - w.object_pose().translation.vector,
            );
        }
        if i >= 300 {
            sum += w.contact(col).force;
            n += 1;
        }
    }
    let end =
        point_from_rapier(w.pw.colliders[col].translation()) - w.object_pose().translation.vector;
    let d = end - start.unwrap();
    ((d.x * d.x + d.y * d.y).sqrt(), sum / n.max(1) as f64)
}

#[test]
fn tip_starts_to_slide_at_the_friction_cone() {
    for mu in [0.3f64, 0.5, 0.8] {
        let cone = mu.atan();
        let (inside, _) = press(mu, cone - 0.5f64.to_radians(), 0.5);
        let (outside, _) = press(mu, cone + 0.5f64.to_radians(), 0.5);
        assert!(inside < 1e-4, "mu {mu}: slid {inside} m inside the cone");
        assert!(
            outside > 2e-3,
            "mu {mu}: slid only {outside} m outside the cone"
        );
    }
}

/// The articulated hand's solver settings (2 substeps of 2 PGS iterations) keep the cone as sharp.
#[test]
fn tip_starts_to_slide_at_the_friction_cone_articulated_settings() {
    for mu in [0.3f64, 0.5, 0.8] {
        let cone = mu.atan();
        let s = PhysicsSettings::articulated();
        let (inside, _) = press_with(s, mu, cone - 0.5f64.to_radians(), 0.5);
        let (outside, _) = press_with(s, mu, cone + 0.5f64.to_radians(), 0.5);
        assert!(inside < 1e-4, "mu {mu}: slid {inside} m inside the cone");
        assert!(
            outside > 2e-3,
            "mu {mu}: slid only {outside} m outside the cone"
        );
    }
}

/// The OMD dome's patch contact (`TipContact::Patch`) of a 12 mm tip.
fn patch() -> TipContact {
    TipContact::Patch(PatchContact::omd_dome(0.012))
}

/// Asserts that contact `tip` keeps the friction cone sharp, with the fingertips fidelity's settings and the
/// articulated hand's, at mu 0.3, 0.5 and 0.8: pressed with 5 N 0.5 deg inside arctan(mu) the tip slides
/// < 0.1 mm in 0.5 s, 0.5 deg outside > 2 mm, and its forces add up to the pressing force within 0.1 N.
/// `press(settings, mu, alpha)` presses and returns the slide (m) and the mean force read on the object.
pub(super) fn assert_sharp_cone(
    tip: TipContact,
    press: impl Fn(PhysicsSettings, f64, f64) -> (f64, Vector3<f64>),
) {
    for base in [PhysicsSettings::default(), PhysicsSettings::articulated()] {
        let s = PhysicsSettings {
            tip_contact: tip,
            ..base
        };
        for mu in [0.3f64, 0.5, 0.8] {
            let cone = mu.atan();
            let (inside, f) = press(s, mu, cone - 0.5f64.to_radians());
            let (outside, _) = press(s, mu, cone + 0.5f64.to_radians());
            eprintln!(
                "{}, {} substeps x {} PGS, mu {mu}: 0.5 deg inside the cone slid {:.2e} m in 0.5 s, outside {:.2e} m",
                tip.describe(), s.solver_iterations, s.pgs_iterations, inside, outside
            );
            assert!(inside < 1e-4, "mu {mu}: slid {inside} m inside the cone");
            assert!(
                outside > 2e-3,
                "mu {mu}: slid only {outside} m outside the cone"
            );
            let a = cone - 0.5f64.to_radians();
            let want = Vector3::new(a.sin(), 0.0, -a.cos()) * 5.0;
            assert!(
                (f - want).norm() < 0.1,
                "mu {mu}: read back {f:?}, pressed {want:?}"
            );
        }
    }
}

/// The patch keeps the cone as sharp as the point contact (a ring of contacts with one normal slides as one
/// contact does; the ring's forces add up to the pressing force).
#[test]
fn patch_tip_starts_to_slide_at_the_friction_cone() {
    assert_sharp_cone(patch(), |s, mu, alpha| press_with(s, mu, alpha, 0.5));
}

/// A 4 cm cube (0.1 kg, mu 0.5) without gravity, pinched between two tips pressing 2 N each along x, with a
/// torque `torque` about x (the contacts' normal) on the cube from 0.3 s. Returns the cube's rotation about x
/// (rad) over time, one value per 10 ms after 0.3 s, for 0.6 s.
pub(super) fn pinch_twist(tip_contact: TipContact, torque: f64) -> Vec<f64> {
    let settings = PhysicsSettings {
        tip_contact,
        ..PhysicsSettings::default()
    };
    let text = serde_json::json!({
        "version": 1, "name": "cube", "mass": 0.1, "mu": 0.5,
        "parts": [{"type": "box", "half_extents": [0.02, 0.02, 0.02]}],
        "placement": {"x": 0.0, "y": 0.0},
        "grasp_points": {"index": [0.02, 0.0, 0.0], "middle": [0.02, 0.01, 0.0],
                         "ring": [0.02, -0.01, 0.0], "thumb": [-0.02, 0.0, 0.0]}
    })
    .to_string();
    let cube = ObjectSpec::from_json_str("cube", &text).unwrap();
    let mut w = World::new(&cube, settings).unwrap();
    w.pw.gravity = vec_to_rapier(&Vector3::zeros());
    let c = Vector3::new(0.0, 0.0, 0.1);
    w.pw.bodies[w.object].set_translation(vec_to_rapier(&c), true);
    let r = 0.012;
    let mut tips = Vec::new();
    for side in [1.0, -1.0] {
        let p = Point3::from(c + Vector3::x() * side * (0.02 + r - 1e-5));
        let (tip, _) = test_tip(&mut w, &p, r, 0.03);
        tips.push((tip, side));
    }
    let mut angles = Vec::new();
    for i in 0..900 {
        for (tip, side) in &tips {
            let b = &mut w.pw.bodies[*tip];
            b.reset_forces(false);
            b.add_force(vec_to_rapier(&(Vector3::x() * -side * 2.0)), false);
        }
        let tau = if i < 300 { 0.0 } else { torque };
        let o = &mut w.pw.bodies[w.object];
        o.reset_torques(false);
        o.add_torque(vec_to_rapier(&(Vector3::x() * tau)), false);
        w.step();
        if i >= 300 && i % 10 == 0 {
            angles.push(w.object_pose().rotation.scaled_axis().x);
        }
    }
    angles
}

/// The point contact lets a pinched object spin about the pinch axis under any torque; the patch holds it below
/// its torsional friction (mu N radius per tip) and lets it spin above.
#[test]
fn patch_holds_a_twist_the_point_contact_does_not() {
    let p = PatchContact::omd_dome(0.012);
    let capacity = 2.0 * patch_twist_capacity(&p, 0.5, 2.0);
    let last = |a: Vec<f64>| a.last().copied().unwrap().abs();
    let point_half = last(pinch_twist(TipContact::Point, 0.5 * capacity));
    let patch_half = last(pinch_twist(TipContact::Patch(p), 0.5 * capacity));
    let patch_over = last(pinch_twist(TipContact::Patch(p), 1.5 * capacity));
    eprintln!(
        "twist {:.3} mN m held by the patch: point contact turned {:.2} deg at half of it, patch {:.4} deg; \
         patch at 1.5 times: {:.2} deg",
        capacity * 1e3,
        point_half.to_degrees(),
        patch_half.to_degrees(),
        patch_over.to_degrees()
    );
    assert!(
        point_half > 20f64.to_radians(),
        "point contact turned only {point_half} rad"
    );
    assert!(
        patch_half < 0.2f64.to_radians(),
        "patch turned {patch_half} rad below its capacity"
    );
    assert!(
        patch_over > 20f64.to_radians(),
        "patch turned only {patch_over} rad above its capacity"
    );
}

/// The patch breaks loose within 10 % of its torsional friction, mu N radius per tip: it holds 0.9 times that
/// torque (turns < 1 deg in 0.6 s: a creep of the ring's points of < 20 um; measured 0.22 deg) and spins at 1.1
/// times (> 20 deg).
#[test]
fn patch_breaks_loose_at_its_torsional_friction() {
    let p = PatchContact::omd_dome(0.012);
    let capacity = 2.0 * patch_twist_capacity(&p, 0.5, 2.0);
    let turned = |f: f64| {
        pinch_twist(TipContact::Patch(p), f * capacity)
            .last()
            .copied()
            .unwrap()
            .abs()
    };
    let (below, above) = (turned(0.9), turned(1.1));
    eprintln!(
        "patch, {:.3} mN m torsional friction: turned {:.4} deg at 0.9 times, {:.2} deg at 1.1 times",
        capacity * 1e3,
        below.to_degrees(),
        above.to_degrees()
    );
    assert!(below < 1f64.to_radians(), "turned {below} rad at 0.9 times");
    assert!(
        above > 20f64.to_radians(),
        "turned only {above} rad at 1.1 times"
    );
}

/// Largest penetration (m) of a free tip (r = 12 mm) thrown straight down at the slab's top face at `speed`
/// (m/s), over 0.1 s.
fn thrown_tip_penetration(settings: PhysicsSettings, speed: f64) -> f64 {
    let r = 0.012;
    let mut w = World::new(&slab(0.5), settings).unwrap();
    let top = 0.04;
    let (tip, _) = w
        .add_tip(&Point3::new(0.0, 0.0, top + r + 0.01), r, 0.03)
        .unwrap();
    w.pw.bodies[tip].set_linvel(vec_to_rapier(&Vector3::new(0.0, 0.0, -speed)), true);
    let mut deepest: f64 = 0.0;
    for _ in 0..100 {
        w.step();
        let gap = point_from_rapier(w.pw.bodies[tip].translation()).z
            - r
            - (w.object_pose().translation.z + 0.02);
        deepest = deepest.max(-gap);
    }
    deepest
}

/// The 2 mm prediction distance (speculative contacts) is more than a body travels in a 1 ms step at 1.5 m/s:
/// a tip thrown at that speed stops at the surface instead of sinking into it first.
#[test]
fn thrown_tip_stops_at_the_surface() {
    for speed in [0.1, 0.5, 1.5] {
        let deepest = thrown_tip_penetration(PhysicsSettings::default(), speed);
        assert!(deepest < 2e-4, "{speed} m/s: penetrated {deepest} m");
    }
}

/// An object of one convex part is that shape (not a one-part compound) with the fingertips defaults, a compound
/// with the articulated settings, with the same mass and centre of mass either way; objects of several parts
/// stay compounds.
#[test]
fn single_part_object_is_its_part_shape() {
    use rapier3d::prelude::ShapeType;
    for (name, parts) in [("obj1", 1), ("obj2", 1), ("obj3", 5)] {
        let obj = ObjectSpec::load(name).unwrap();
        assert_eq!(obj.parts.len(), parts);
        let a = World::new(&obj, PhysicsSettings::default()).unwrap();
        let b = World::new(&obj, PhysicsSettings::articulated()).unwrap();
        let ta = a.pw.colliders[a.object_collider].shape().shape_type();
        let tb = b.pw.colliders[b.object_collider].shape().shape_type();
        assert_eq!(tb, ShapeType::Compound, "{name}");
        if parts == 1 {
            assert_eq!(ta, ShapeType::ConvexPolyhedron, "{name}");
        } else {
            assert_eq!(ta, ShapeType::Compound, "{name}");
        }
        let (ba, bb) = (&a.pw.bodies[a.object], &b.pw.bodies[b.object]);
        assert!((ba.mass() - bb.mass()).abs() < 1e-6, "{name}");
        let d = point_from_rapier(ba.center_of_mass()) - point_from_rapier(bb.center_of_mass());
        assert!(d.norm() < 1e-6, "{name}: centres of mass {d:?} apart");
    }
}

#[test]
fn press_reads_back_within_two_percent() {
    // straight 5 N press
    let (_, f) = press(0.5, 0.0, 0.3);
    assert!((f - Vector3::new(0.0, 0.0, -5.0)).norm() < 0.1, "{f:?}");
    // tilted inside the cone: tangential part read back too (checks the tangent basis and signs)
    let alpha = 20f64.to_radians();
    let (_, f) = press(0.5, alpha, 0.3);
    let want = Vector3::new(alpha.sin(), 0.0, -alpha.cos()) * 5.0;
    assert!((f - want).norm() < 0.1, "{f:?} vs {want:?}");
}

fn run_hold(seed: u64, seconds: f64) -> Vec<f64> {
    run_hold_with(Fidelity::Fingertips, seed, seconds)
}

fn run_hold_with(fidelity: Fidelity, seed: u64, seconds: f64) -> Vec<f64> {
    run_hold_contact(fidelity, TipContact::Point, seed, seconds)
}

pub(super) fn run_hold_contact(
    fidelity: Fidelity,
    tip: TipContact,
    seed: u64,
    seconds: f64,
) -> Vec<f64> {
    let obj = ObjectSpec::load("obj2").unwrap();
    let mut cfg = SimConfig::for_fidelity(fidelity);
    cfg.physics.tip_contact = tip;
    let mut h =
        SimHand::with_model(HandModel::allegro().unwrap(), obj, fidelity, seed, cfg).unwrap();
    h.pregrasp().unwrap();
    let mut out = Vec::new();
    for _ in 0..(seconds / 1e-3) as usize {
        h.advance().unwrap();
        let o = h.observe();
        out.extend(o.forces.iter().flat_map(|f| f.iter().copied()));
        out.extend(o.tips.iter().flat_map(|p| p.iter().copied()));
    }
    out
}

#[test]
fn same_seed_same_results() {
    let a = run_hold(3, 0.2);
    let b = run_hold(3, 0.2);
    let c = run_hold(4, 0.2);
    assert_eq!(a, b);
    assert_ne!(a, c);
}

/// The articulated hand (five multibodies: the palm's and one per finger) is deterministic too: pre-grasp and
/// hold, the same seed gives the same readings, bit for bit.
#[test]
fn same_seed_same_results_articulated() {
    let a = run_hold_with(Fidelity::Articulated, 3, 0.2);
    let b = run_hold_with(Fidelity::Articulated, 3, 0.2);
    let c = run_hold_with(Fidelity::Articulated, 4, 0.2);
    assert_eq!(a, b);
    assert_ne!(a, c);
}

/// The patch contact is deterministic on both hands (pre-grasp and hold: the same seed gives the same readings,
/// bit for bit) and changes what the hand reads.
#[test]
fn same_seed_same_results_patch() {
    for fidelity in [Fidelity::Fingertips, Fidelity::Articulated] {
        let a = run_hold_contact(fidelity, patch(), 3, 0.2);
        let b = run_hold_contact(fidelity, patch(), 3, 0.2);
        let c = run_hold_contact(fidelity, patch(), 4, 0.2);
        let point = run_hold_contact(fidelity, TipContact::Point, 3, 0.2);
        assert_eq!(a, b, "{fidelity:?}");
        assert_ne!(a, c, "{fidelity:?}");
        assert_ne!(a, point, "{fidelity:?}: the patch changed nothing");
    }
}

/// Forces along the true inward normals (inside every cone) with position targets at the contacts (the
/// observed contact points, as the `Hand` trait's `tip_targets` are).
fn inside_cone_command(h: &SimHand, f: f64) -> Command {
    let normals = h.true_normals();
    let forces = normals
        .iter()
        .map(|n| -n.expect("in contact") * f)
        .collect();
    Command {
        tip_forces: Some(forces),
        tip_targets: Some(h.observe().tips),
        gravity_compensation: true,
        ..Default::default()
    }
}

#[test]
fn pregrasp_touches_all_fingers() {
    for (name, fidelity) in [
        ("obj1", Fidelity::Fingertips),
        ("obj2", Fidelity::Fingertips),
        ("obj3", Fidelity::Fingertips),
        ("obj1", Fidelity::Articulated),
        ("obj2", Fidelity::Articulated),
        ("obj3", Fidelity::Articulated),
    ] {
        let mut h = SimHand::new(ObjectSpec::load(name).unwrap(), fidelity, 1).unwrap();
        let start = h.true_object_pose_world();
        h.pregrasp().unwrap();
        let moved =
            (h.true_object_pose_world().translation.vector - start.translation.vector).norm();
        eprintln!("{name} {fidelity:?}: the pre-grasp moved the object {moved} m");
        assert!(
            moved < 1e-3,
            "{name} {fidelity:?}: the pre-grasp moved the object {moved} m"
        );
        let o = h.observe();
        assert!(o.touch.iter().all(|t| *t), "{name}: {:?}", o.touch);
        assert!(h.true_normals().iter().all(|n| n.is_some()));
        assert!(o.marker.is_some());
        assert_eq!(o.q.len(), 16);
    }
}

/// A cylinder as wide as the hand spans (r 38.8 mm, 67 mm high, no grasp points: the hand finds its own), on
/// which the middle finger's links, preshaped 2 cm outside the contacts, would come down on the rim at the
/// placement chosen for the grasp alone: the descent pushed it 10.3 mm toward the thumb and the fingers then
/// closed 3 cm without a touch. The placement whose descent comes down clear is taken instead.
#[test]
fn pregrasp_descends_clear_of_a_wide_tall_cylinder() {
    let text = r#"{"version": 1, "name": "wide-cylinder", "mass": 0.105, "mu": 0.226,
        "parts": [{"type": "cylinder", "radius": 0.038786, "half_height": 0.033511, "position": [0, 0, 0]}],
        "placement": {"x": 0, "y": 0, "yaw": 0}}"#;
    let object = ObjectSpec::from_json_str("wide-cylinder", text).unwrap();
    let mut h = SimHand::new(object, Fidelity::Articulated, 0).unwrap();
    let start = h.true_object_pose_world();
    h.pregrasp().unwrap();
    let moved = (h.true_object_pose_world().translation.vector - start.translation.vector).norm();
    assert!(moved < 1e-3, "the pre-grasp moved the object {moved} m");
    assert!(h.observe().touch.iter().all(|t| *t));
}

/// Largest distance of a finger base from the palm (articulated: the fingers are multibodies of their own, each
/// on its own arm; 0 for the fingertips fidelity).
fn base_drift(h: &SimHand) -> f64 {
    h.finger_base_offsets()
        .iter()
        .map(|d| d.norm())
        .fold(0.0, f64::max)
}

/// Holds the object with 2 N along the true inward normals (inside every cone) and position targets at the contacts,
/// lifts it 5 cm and holds for 5 s in all: the object must move < 1 mm relative to the hand, no contact may
/// slip > 1.3 mm relative to the object. Articulated: the finger bases stay within 50 um of the palm in the
/// pre-grasp (the preshape swings the fingers) and within 20 um in the hold and the lift (its start and stop).
fn hold_and_lift(object: &str, fidelity: Fidelity) {
    hold_and_lift_with(object, fidelity, TipContact::Point);
}

/// [`hold_and_lift`] with the fingertip contact `tip`.
pub(super) fn hold_and_lift_with(object: &str, fidelity: Fidelity, tip: TipContact) {
    let mut cfg = SimConfig::for_fidelity(fidelity);
    cfg.physics.tip_contact = tip;
    let model = HandModel::allegro().unwrap();
    let mut h =
        SimHand::with_model(model, ObjectSpec::load(object).unwrap(), fidelity, 2, cfg).unwrap();
    let mut drift: f64 = 0.0;
    h.pregrasp_with(|h| {
        drift = drift.max(base_drift(h));
        Ok(())
    })
    .unwrap();
    let pregrasp_drift = drift;
    drift = 0.0;
    let cmd = inside_cone_command(&h, 2.0);
    h.command(&cmd).unwrap();
    for _ in 0..300 {
        h.advance().unwrap();
        drift = drift.max(base_drift(&h));
    }
    let obj0 = h.true_object_pose();
    let tips0: Vec<_> = h
        .observe()
        .tips
        .iter()
        .map(|p| obj0.inverse() * p)
        .collect();
    let z0 = h.true_object_pose_world().translation.z;
    let mut lift = cmd.clone();
    lift.arm_height = Some(0.05);
    h.command(&lift).unwrap();
    for _ in 0..5000 {
        h.advance().unwrap();
        drift = drift.max(base_drift(&h));
    }
    eprintln!("{fidelity:?}: finger bases from the palm: <= {pregrasp_drift} m in the pre-grasp, <= {drift} m in the hold and lift");
    assert!(
        pregrasp_drift < 5e-5 && drift < 2e-5,
        "{fidelity:?}: a finger base drifted {pregrasp_drift} m from the palm in the pre-grasp, {drift} m in the hold and lift"
    );
    let obj1 = h.true_object_pose();
    let moved = (obj1.translation.vector - obj0.translation.vector).norm();
    let lifted = h.true_object_pose_world().translation.z - z0;
    assert!(lifted > 0.045, "{fidelity:?}: lifted only {lifted} m");
    assert!(
        moved < 1e-3,
        "{fidelity:?}: object moved {moved} m relative to the hand"
    );
    eprintln!("{fidelity:?}: lifted {lifted} m, object {moved} m relative to the hand");
    for (k, p) in h.observe().tips.iter().enumerate() {
        let slip = (obj1.inverse() * p - tips0[k]).norm();
        eprintln!("{fidelity:?}: finger {k} slipped {slip} m");
        assert!(
            slip < 1.3e-3,
            "{fidelity:?}: finger {k} slipped {slip} m inside the cone"
        );
    }
}

#[test]
fn held_object_lifts_fingertips() {
    hold_and_lift("obj1", Fidelity::Fingertips);
}

/// obj1, like the fingertips test. (On obj2, a wedge whose faces lean inward, 2 N along the normals push it down
/// and friction must carry about mu times the normal force: the hand rises without it in both fidelities.)
#[test]
fn held_object_lifts_articulated() {
    hold_and_lift("obj1", Fidelity::Articulated);
}

/// Pure J^T f (no position targets), the middle finger 5 N along its true inward normal, the others 2 N along
/// theirs, the thumb's magnitude chosen so that the horizontal forces on the object balance (otherwise the net
/// push slides the object across the table and the fingers chase it: what the first version of this test
/// measured, 4.6 N at 6 deg). `fixed`: the object held still from outside (a press on a fixed surface).
fn articulated_jt_press(fixed: bool) {
    articulated_jt_press_with(fixed, TipContact::Point);
}

pub(super) fn articulated_jt_press_with(fixed: bool, tip: TipContact) {
    let mut cfg = SimConfig::for_fidelity(Fidelity::Articulated);
    cfg.physics.tip_contact = tip;
    let mut h = SimHand::with_model(
        HandModel::allegro().unwrap(),
        ObjectSpec::load("obj2").unwrap(),
        Fidelity::Articulated,
        1,
        cfg,
    )
    .unwrap();
    h.pregrasp().unwrap();
    let mut cmd = inside_cone_command(&h, 2.0);
    cmd.tip_targets = None;
    let n = h.true_normals()[1].unwrap();
    let forces = cmd.tip_forces.as_mut().unwrap();
    forces[1] = -n * 5.0;
    let up = h.palm_pose().rotation.inverse() * Vector3::z();
    let thumb = -h.true_normals()[3].unwrap();
    let e = (thumb - up * thumb.dot(&up)).normalize();
    let others: Vector3<f64> = forces[..3].iter().sum();
    forces[3] = thumb * (-others.dot(&e) / thumb.dot(&e));
    h.command(&cmd).unwrap();
    if fixed {
        h.hold_object(Some(h.true_object_pose_world())).unwrap();
    }
    let start = h.true_object_pose_world();
    let mut sum = Vector3::zeros();
    for i in 0..600 {
        h.advance().unwrap();
        if i >= 400 {
            sum += h.true_forces()[1];
        }
    }
    let f = sum / 200.0;
    eprintln!(
        "J^T press (fixed object: {fixed}, {tip:?}): read back {:.4} N, {:.2} mN from the 5 N command",
        f.norm(),
        (f - (-n * 5.0)).norm() * 1e3
    );
    // the object stays, but for the dome's give: the domes take up the forces' change from the pre-grasp's
    // hold (at most the 5 N press over the dome's spring)
    let give = tip.compliance().map_or(0.0, |d| 5.0 / d.stiffness);
    let moved = (h.true_object_pose_world().translation.vector - start.translation.vector).norm();
    assert!(moved < 1e-4 + give, "object moved {moved} m");
    assert!(
        (f - (-n * 5.0)).norm() < 0.1,
        "read back {f:?}, commanded {:?}",
        -n * 5.0
    );
}

#[test]
fn articulated_jt_press_reads_back() {
    articulated_jt_press(false);
}

#[test]
fn articulated_jt_press_on_a_fixed_object_reads_back() {
    articulated_jt_press(true);
}

/// The patch's ring of contacts reads back as one fingertip's force on the articulated hand too.
#[test]
fn articulated_jt_press_reads_back_patch() {
    articulated_jt_press_with(false, patch());
}

#[test]
fn cli_logs_are_byte_identical_and_bad_objects_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, seed: &str| {
        let p = dir.path().join(name);
        assert_cmd::Command::cargo_bin("hx")
            .unwrap()
            .args([
                "sim",
                "--object",
                "obj3",
                "--seconds",
                "0.1",
                "--fidelity",
                "fingertips",
                "--seed",
                seed,
            ])
            .arg("--log")
            .arg(&p)
            .assert()
            .success();
        std::fs::read(p).unwrap()
    };
    // the log path is part of the logged command line: write both runs to the same path
    let a = run("a.mcap", "5");
    let b = run("a.mcap", "5");
    assert!(a == b, "same seed, different logs");
    let r = hx::log::LogReader::open(&dir.path().join("a.mcap")).unwrap();
    let tips = r.read::<hx::log::msg::Fingertips>("/hand/tips").unwrap();
    assert!(tips.len() > 100 && tips.last().unwrap().1.touch.iter().all(|t| *t));
    assert!(r.has_topic("/tf") && r.has_topic("/object/marker") && r.has_topic("/frame/virtual"));
    // the contacts at every 1 ms step, the true pose and the virtual frame at a run log's 100 Hz
    for topic in ["/object/true", "/frame/virtual"] {
        let poses = r.read::<hx::log::msg::Pose>(topic).unwrap();
        let every = tips.len() as f64 / poses.len() as f64;
        assert!(
            (every - 10.0).abs() < 0.5,
            "{topic}: one pose per {every} steps"
        );
        assert!(
            poses
                .windows(2)
                .all(|w| ((w[1].1.t - w[0].1.t) - 0.01).abs() < 1e-6),
            "{topic} is not at 100 Hz"
        );
    }

    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, r#"{"version": 1, "name": "x", "mass": -1, "mu": 0.5, "parts": [], "placement": {"x": 0, "y": 0}, "grasp_points": {"index": [0,0,0], "middle": [0,0,0], "ring": [0,0,0], "thumb": [0,0,0]}}"#).unwrap();
    let out = assert_cmd::Command::cargo_bin("hx")
        .unwrap()
        .args(["sim", "--object"])
        .arg(&bad)
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("mass") && err.contains("bad.json"), "{err}");
}

/// Articulated: a finger lifted off the object on purpose (its contact-point target 3 mm out along its normal, no
/// force) leaves it and stays off. Its contact point is the point of its sphere that last touched, for the
/// observation and for the target alike: before, the touch flag dropping turned the reported point into the tip
/// centre (a 12 mm jump) and the target into a centre target a tip radius inside the object, and the finger
/// chattered against the object (what lost the object in `hx manipulate` once a finger's force faded).
#[test]
fn articulated_finger_lifted_off_stays_off_without_a_jump() {
    let mut h = SimHand::new(ObjectSpec::load("obj1").unwrap(), Fidelity::Articulated, 1).unwrap();
    h.pregrasp().unwrap();
    let mut cmd = inside_cone_command(&h, 2.0);
    h.command(&cmd).unwrap();
    for _ in 0..200 {
        h.advance().unwrap();
    }
    let ring = 2;
    let n = h.true_normals()[ring].unwrap(); // outward, palm frame
    let mut cmd2 = inside_cone_command(&h, 2.0);
    cmd2.tip_forces.as_mut().unwrap()[ring] = Vector3::zeros();
    let targets = cmd2.tip_targets.as_mut().unwrap();
    targets[ring] += n * 0.003;
    cmd = cmd2;
    let mut last = h.observe().tips[ring];
    let mut largest_step: f64 = 0.0;
    let mut touches_late = 0;
    for i in 0..500 {
        h.command(&cmd).unwrap();
        h.advance().unwrap();
        let o = h.observe();
        largest_step = largest_step.max((o.tips[ring] - last).norm());
        last = o.tips[ring];
        if i >= 300 && h.true_forces()[ring].norm() > 0.1 {
            touches_late += 1;
        }
    }
    assert!(
        !h.observe().touch[ring],
        "the lifted ring finger still touches"
    );
    assert_eq!(touches_late, 0, "the lifted finger kept hitting the object");
    assert!(
        largest_step < 2e-3,
        "the ring's contact point jumped {largest_step} m in one tick"
    );
}

/// The exploration's regrasp (hx issue #3), on obj1 held still: every finger presses 0.6 N along its inward
/// normal under force control, then gets contact-point targets that move 1 mm along the surface (direction `sign * n x z`) at
/// 20 mm/s, the forces kept. Returns the smallest normal force (N) any finger applies during the move and 50 ms
/// after it, and the smallest distance (m) a contact point moved along its target's path.
fn regrasp_along_the_surface(fidelity: Fidelity, sign: f64) -> (f64, f64) {
    let mut h = SimHand::new(ObjectSpec::load("obj1").unwrap(), fidelity, 1).unwrap();
    h.pregrasp().unwrap();
    // the object held still (these forces do not balance): only the fingers' response is measured
    h.hold_object(Some(h.true_object_pose_world())).unwrap();
    let normals: Vec<Vector3<f64>> = h.true_normals().iter().map(|n| n.unwrap()).collect();
    let forces: Vec<Vector3<f64>> = normals.iter().map(|n| -n * 0.6).collect();
    h.command(&Command {
        tip_forces: Some(forces.clone()),
        gravity_compensation: true,
        ..Default::default()
    })
    .unwrap();
    for _ in 0..300 {
        h.advance().unwrap();
    }
    let start = h.observe().tips;
    let mut least = f64::INFINITY;
    for i in 1..=100 {
        let s = (i as f64 * 2e-5).min(1e-3);
        let targets = start
            .iter()
            .zip(&normals)
            .map(|(p, n)| p + n.cross(&Vector3::z()).normalize() * (sign * s))
            .collect();
        h.command(&Command {
            tip_forces: Some(forces.clone()),
            tip_targets: Some(targets),
            gravity_compensation: true,
            ..Default::default()
        })
        .unwrap();
        h.advance().unwrap();
        for (f, n) in h.true_forces().iter().zip(&normals) {
            least = least.min(-f.dot(n));
        }
    }
    let o = h.observe();
    let moved = (0..start.len())
        .map(|k| (o.tips[k] - start[k]).dot(&(normals[k].cross(&Vector3::z()).normalize() * sign)))
        .fold(f64::INFINITY, f64::min);
    (least, moved)
}

/// Position targets moved along the surface keep the fingers pressing, in both fidelities: the tip position
/// control is the same Cartesian stiffness (`SimConfig::tip_stiffness`) on the articulated hand (before, its joint
/// PD pulled fingers off the surface: 0.6 N fell to ~0.2 N here, and to 0 in `hx explore` obj1 seed 1).
#[test]
fn regrasp_along_the_surface_keeps_pressing() {
    for fidelity in [Fidelity::Fingertips, Fidelity::Articulated] {
        for sign in [1.0, -1.0] {
            let (least, moved) = regrasp_along_the_surface(fidelity, sign);
            eprintln!("{fidelity:?} {sign}: smallest normal force {least} N, moved {moved} m");
            assert!(
                least > 0.2,
                "{fidelity:?}, targets moved {sign} mm: a finger's normal force fell to {least} N (0.6 N pressed)"
            );
            // the articulated hand, from its pre-grasp posture, follows by 0.12-0.14 mm within the 100 ms (the
            // fingertips hand by 0.58 mm); the cause of the articulated fingers' lag is not found
            let follows = match fidelity {
                Fidelity::Fingertips => 0.2e-3,
                Fidelity::Articulated => 0.1e-3,
            };
            assert!(
                moved > follows,
                "{fidelity:?}, targets moved {sign} mm: a contact point followed by only {moved} m"
            );
        }
    }
}

/// How far (m) a 40 mm box resting on a platform (mu = 1) travels while the platform's kinematic root is
/// moved 25 mm sideways in 0.5 s (1 ms steps), and where the platform ends up (x, m). `Root::Body`: the
/// platform is the kinematic body itself. `Root::Multibody`: the platform is a link of a multibody whose root is
/// the kinematic body, moved with `set_next_kinematic_translation`. `Root::Teleported`: the same multibody,
/// its root moved with `set_translation` and a forward kinematics that reads the root's pose every step.
#[derive(Clone, Copy, PartialEq)]
enum Root {
    Body,
    Multibody,
    Teleported,
}

fn carried_by_kinematic_root(root_kind: Root) -> (f64, f64) {
    use rapier3d::prelude::*;
    let mut pw = PhysicsWorld::new();
    pw.gravity = Vector::new(0.0, 0.0, -9.81);
    pw.integration_parameters.dt = 1e-3;
    let root = pw.insert_body(RigidBodyBuilder::kinematic_position_based());
    let platform = if root_kind == Root::Body {
        root
    } else {
        let link = pw.insert_body(RigidBodyBuilder::dynamic().can_sleep(false));
        let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .motor_model(JointAxis::AngX, MotorModel::AccelerationBased)
            .motor_position(JointAxis::AngX, 0.0, 1e6, 2e3)
            .build();
        pw.insert_multibody_joint(root, link, joint).unwrap();
        link
    };
    pw.insert_collider(
        ColliderBuilder::cuboid(0.2, 0.2, 0.01)
            .friction(1.0)
            .density(100.0),
        Some(platform),
    );
    let object = pw.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, 0.03))
            .can_sleep(false),
    );
    pw.insert_collider(
        ColliderBuilder::cuboid(0.02, 0.02, 0.02)
            .friction(1.0)
            .density(500.0),
        Some(object),
    );
    for _ in 0..200 {
        pw.step();
    }
    let x0 = pw.bodies[object].translation().x;
    for i in 1..=500 {
        let to = Vector::new(0.05 * i as f32 * 1e-3, 0.0, 0.0);
        if root_kind == Root::Teleported {
            pw.bodies[root].set_translation(to, true);
            let mb = pw
                .multibody_joints
                .rigid_body_link(platform)
                .unwrap()
                .multibody;
            let mb = pw.multibody_joints.get_multibody_mut(mb).unwrap();
            mb.forward_kinematics(&pw.bodies, true);
            mb.update_rigid_bodies(&mut pw.bodies, false);
        } else {
            pw.bodies[root].set_next_kinematic_translation(to);
        }
        pw.step();
    }
    (
        (pw.bodies[object].translation().x - x0) as f64,
        pw.bodies[platform].translation().x as f64,
    )
}

/// Why the articulated fingers hang from motorised arm joints rather than from kinematic roots (`docs/sim.md`,
/// "Speed"): in rapier 0.36.1 a kinematic multibody root is not moved by its kinematic target (the multibody
/// writes its links' poses, root included, back as the bodies' next poses every step), and a root moved by
/// hand carries its links' poses but not their contact velocities, so friction does not carry an object with
/// them. A kinematic rigid body carries it. If this test fails, rapier's handling of kinematic roots changed:
/// the finger roots could then drop their arm degree of freedom.
#[test]
fn kinematic_multibody_root_does_not_carry_its_links_contacts() {
    let (carried, at) = carried_by_kinematic_root(Root::Body);
    assert!(
        at > 0.0249 && carried > 0.9 * 0.025,
        "kinematic body: {carried} m, platform at {at} m"
    );
    let (carried, at) = carried_by_kinematic_root(Root::Multibody);
    assert!(
        at.abs() < 1e-3 && carried.abs() < 1e-3,
        "kinematic root: {carried} m, link at {at} m"
    );
    let (carried, at) = carried_by_kinematic_root(Root::Teleported);
    assert!(at > 0.0249, "teleported root: link at {at} m");
    assert!(
        carried.abs() < 0.1 * 0.025,
        "teleported root: object carried {carried} m of 0.025 m"
    );
}

/// `--tip-position fingertip` reaches the simulated hand (`SimConfig::tip_position`) and its log's run
/// information; the default reports the contact point, the tip radius from each sphere's centre.
/// `TipPosition::reported` is tested on its own in `hx::sim::sense`; its effect on explorations is measured
/// in docs/benchmark.md.
#[test]
fn the_fingertip_position_reaches_the_hand_and_the_log() {
    use hx::sim::{Scene, SceneOptions, TipPosition};
    let opts = SceneOptions::trial("obj1", Fidelity::Fingertips, 2);
    let s = Scene::grasped(&opts.clone().with_tip_position(TipPosition::Fingertip)).unwrap();
    assert_eq!(s.hand.config().tip_position, TipPosition::Fingertip);
    assert_eq!(s.run_info("x").extra["tip_position"], "fingertip");
    let d = Scene::grasped(&opts).unwrap();
    assert_eq!(d.hand.config().tip_position, TipPosition::ContactPoint);
    assert!(!d.run_info("x").extra.contains_key("tip_position"));
    let r = d.hand.model().tip_radius;
    let (o, c) = (d.hand.observe(), d.hand.true_tip_centres());
    for (k, (c, p)) in c.iter().zip(&o.tips).enumerate() {
        let off = (c - p).norm();
        assert!(
            (off - r).abs() < 3e-4,
            "finger {k}: contact point {off} m from the centre"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("f.mcap");
    assert_cmd::Command::cargo_bin("hx")
        .unwrap()
        .args(["sim", "--object", "obj1", "--seconds", "0.1"])
        .args([
            "--fidelity",
            "fingertips",
            "--tip-position",
            "fingertip",
            "--log",
        ])
        .arg(&log)
        .assert()
        .success();
    let rd = hx::log::LogReader::open(&log).unwrap();
    assert_eq!(
        rd.info().unwrap().unwrap().extra["tip_position"],
        "fingertip"
    );
}
