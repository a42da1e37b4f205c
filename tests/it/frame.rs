//! Virtual object frame (eq. 1): invariance, mid-range vs mean, errors.

use hx::frame::{mean, orientation, virtual_frame, Centre};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

fn allegro_like() -> Vec<Point3<f64>> {
    // index, middle, ring (one side), thumb (other side), around an object centred at (0, 0, 0.1)
    vec![
        Point3::new(0.035, 0.03, 0.10),
        Point3::new(0.035, 0.0, 0.105),
        Point3::new(0.035, -0.03, 0.10),
        Point3::new(-0.035, 0.0, 0.095),
    ]
}

fn point() -> impl Strategy<Value = Point3<f64>> {
    (-0.1f64..0.1, -0.1f64..0.1, -0.1f64..0.1).prop_map(|(x, y, z)| Point3::new(x, y, z))
}

fn rigid() -> impl Strategy<Value = Isometry3<f64>> {
    (point(), -3.0f64..3.0, -3.0f64..3.0, -3.0f64..3.0).prop_map(|(t, a, b, c)| {
        Isometry3::from_parts(
            Translation3::from(t.coords),
            UnitQuaternion::from_euler_angles(a, b, c),
        )
    })
}

proptest! {
    #[test]
    fn frame_moves_rigidly_with_the_contacts(t in rigid(), jitter in prop::collection::vec(point(), 4)) {
        let contacts: Vec<_> = allegro_like().iter().zip(&jitter).map(|(p, j)| p + j.coords * 0.1).collect();
        for centre in [Centre::MidRange, Centre::Mean] {
            let f = virtual_frame(&contacts, centre).unwrap();
            let moved: Vec<_> = contacts.iter().map(|p| t * p).collect();
            let g = virtual_frame(&moved, centre).unwrap();
            let expect = t * f;
            prop_assert!((g.translation.vector - expect.translation.vector).norm() < 1e-7);
            prop_assert!(g.rotation.angle_to(&expect.rotation) < 1e-9);
        }
    }

    #[test]
    fn general_form_agrees_with_four_contact_form(jitter in prop::collection::vec(point(), 4)) {
        let p: Vec<_> = allegro_like().iter().zip(&jitter).map(|(p, j)| p + j.coords * 0.1).collect();
        let r = orientation(&p).unwrap();
        let d1 = p[0] - p[2];
        let d2 = p[1] - p[3];
        let z = d1.cross(&d2).normalize();
        let x = (d1.normalize() + d2.normalize()).normalize();
        prop_assert!((r.matrix().column(2) - z).norm() < 1e-9);
        prop_assert!((r.matrix().column(0) - x).norm() < 1e-9);
    }

    #[test]
    fn orientation_is_orthonormal_for_any_polygon(pts in prop::collection::vec(point(), 3..7)) {
        if let Ok(r) = orientation(&pts) {
            let m = r.matrix();
            prop_assert!((m.transpose() * m - nalgebra::Matrix3::identity()).norm() < 1e-9);
            prop_assert!((m.determinant() - 1.0).abs() < 1e-9);
        }
    }
}

#[test]
fn mid_range_is_not_biased_toward_the_three_fingers() {
    // A 7 cm box centred at the origin: three fingers on the +x face, the thumb on the -x face.
    let c = allegro_like();
    let centre = Vector3::new(0.0, 0.0, 0.1);
    let mid = virtual_frame(&c, Centre::MidRange)
        .unwrap()
        .translation
        .vector;
    let avg = mean(&c).coords;
    // The mean sits 3/4 of the way toward the fingers: x = (3*0.035 - 0.035)/4 = 0.0175.
    assert!((avg.x - 0.0175).abs() < 1e-12, "mean x = {}", avg.x);
    assert!(
        (mid - centre).norm() < 0.004,
        "mid-range {mid:?} should be near the centre"
    );
    assert!((avg - centre).norm() > 4.0 * (mid - centre).norm());
}

#[test]
fn three_contacts_give_a_frame() {
    let p = [
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(0.05, 0.0, 0.0),
        Point3::new(0.0, 0.05, 0.0),
    ];
    let f = virtual_frame(&p, Centre::Mean).unwrap();
    let z = f.rotation * Vector3::z();
    assert!(
        (z - Vector3::z()).norm() < 1e-12,
        "counter-clockwise contacts give +z"
    );
}

#[test]
fn bad_contacts_are_clear_errors() {
    let e = virtual_frame(&allegro_like()[..2], Centre::MidRange).unwrap_err();
    assert!(e.to_string().contains("at least 3"), "{e}");
    assert_eq!(e.exit_code(), 2);

    let mut c = allegro_like();
    c[2] = c[0];
    let e = virtual_frame(&c, Centre::MidRange).unwrap_err();
    assert!(e.to_string().contains("contacts[0], contacts[2]"), "{e}");

    let line: Vec<_> = (0..4)
        .map(|i| Point3::new(0.01 * i as f64, 0.0, 0.0))
        .collect();
    let e = virtual_frame(&line, Centre::MidRange).unwrap_err();
    assert!(e.to_string().contains("collinear"), "{e}");

    let mut c = allegro_like();
    c[1].y = f64::NAN;
    let e = virtual_frame(&c, Centre::MidRange).unwrap_err();
    assert!(e.to_string().contains("contacts[1]"), "{e}");
    assert!(e.to_string().contains("finite"), "{e}");
}
