use super::*;

fn base() -> serde_json::Value {
    serde_json::json!({
        "version": 1, "name": "cube", "mass": 0.1, "mu": 0.5,
        "parts": [{"type": "box", "half_extents": [0.03, 0.03, 0.03]}],
        "placement": {"x": 0.0, "y": 0.0},
        "grasp_points": {"index": [0.03, 0.02, 0.0], "middle": [0.03, 0.0, 0.0],
                         "ring": [0.03, -0.02, 0.0], "thumb": [-0.03, 0.0, 0.0]}
    })
}

fn parse(v: &serde_json::Value) -> Result<ObjectSpec> {
    ObjectSpec::from_json_str("test.json", &v.to_string())
}

#[test]
fn builtins_load_with_normals_and_deviations() {
    for name in builtin_names() {
        let o = ObjectSpec::load(name).unwrap();
        let dev = o.centre_force_deviation();
        let cone = o.mu.atan();
        // something to explore: at least one finger outside the cone, every deviation within reach of the
        // exploration's probes (tilted up to `probes.tilt_max`, 60 deg)
        assert!(
            dev.iter().any(|d| *d > cone + 2f64.to_radians()),
            "{name}: {dev:?} vs cone {cone}"
        );
        assert!(
            dev.iter().all(|d| *d < 60f64.to_radians()),
            "{name}: {dev:?}"
        );
        for n in o.normals {
            assert!((n.norm() - 1.0).abs() < 1e-9);
        }
        // resting on the table
        let pose = o.world_pose();
        let lowest = o
            .parts
            .iter()
            .map(|p| p.min_z(&pose))
            .fold(f64::INFINITY, f64::min);
        assert!(lowest.abs() < 1e-12);
    }
}

#[test]
fn box_normals_from_geometry() {
    let o = parse(&base()).unwrap();
    assert!((o.normals[0] - Vector3::x()).norm() < 1e-12);
    assert!((o.normals[3] + Vector3::x()).norm() < 1e-12);
    assert!((o.world_pose().translation.z - 0.03).abs() < 1e-12);
}

#[test]
fn bad_objects_are_named_errors() {
    let mut v = base();
    v["mass"] = serde_json::json!(-1.0);
    let e = parse(&v).unwrap_err().to_string();
    assert!(e.contains("mass") && e.contains("positive"), "{e}");

    let mut v = base();
    v.as_object_mut().unwrap().remove("mu");
    let e = parse(&v).unwrap_err();
    assert!(e.to_string().contains("mu"), "{e}");
    assert_eq!(e.exit_code(), 2);

    let mut v = base();
    v["grasp_points"]["ring"] = serde_json::json!([0.04, -0.02, 0.0]);
    let e = parse(&v).unwrap_err().to_string();
    assert!(
        e.contains("grasp_points.ring") && e.contains("surface"),
        "{e}"
    );

    let mut v = base();
    v["parts"] = serde_json::json!([{"type": "hull", "points": [[0,0,0],[0.05,0,0],[0,0.05,0],[0.05,0.05,0.0002]]}]);
    let e = parse(&v).unwrap_err().to_string();
    assert!(
        e.contains("parts[0].points") && e.contains("coplanar"),
        "{e}"
    );

    let text = base().to_string().replace("0.1,", "NaN,");
    assert!(ObjectSpec::from_json_str("t.json", &text).is_err());
    let mut v = base();
    v["version"] = serde_json::json!(2);
    assert!(parse(&v).unwrap_err().to_string().contains("version"));
    assert!(ObjectSpec::load("no-such-object").is_err());
}

#[test]
fn grasp_points_found_on_the_geometry_without_the_field() {
    let mut v = base();
    v.as_object_mut().unwrap().remove("grasp_points");
    let o = parse(&v).unwrap();
    assert_eq!(o.grasp_source, GraspSource::Found);
    // a 6 cm cube centred at the origin: fingers on the +x face at +-30 deg, thumb on the -x face, mid-height
    let t = std::f64::consts::FRAC_PI_6.tan() * 0.03;
    let want = [
        Point3::new(0.03, t, 0.0),
        Point3::new(0.03, 0.0, 0.0),
        Point3::new(0.03, -t, 0.0),
        Point3::new(-0.03, 0.0, 0.0),
    ];
    for (k, w) in want.iter().enumerate() {
        assert!(
            (o.grasp_points[k] - w).norm() < 1e-6,
            "{k}: {}",
            o.grasp_points[k]
        );
    }
    assert!((o.normals[0] - Vector3::x()).norm() < 1e-12);
    assert!((o.normals[3] + Vector3::x()).norm() < 1e-12);
    // the file's points when given
    assert_eq!(parse(&base()).unwrap().grasp_source, GraspSource::File);
}

#[test]
fn found_points_on_an_off_centre_cylinder_and_bounds() {
    let mut v = base();
    v.as_object_mut().unwrap().remove("grasp_points");
    v["parts"] = serde_json::json!([{"type": "cylinder", "radius": 0.035, "half_height": 0.04,
        "position": [0.2, -0.1, 0.5]}]);
    let o = parse(&v).unwrap();
    let (lo, hi) = bounds(&o.parts);
    assert!(
        (lo - Point3::new(0.165, -0.135, 0.46)).norm() < 1e-12,
        "{lo}"
    );
    assert!(
        (hi - Point3::new(0.235, -0.065, 0.54)).norm() < 1e-12,
        "{hi}"
    );
    for (k, a) in FINGER_AZIMUTHS.iter().enumerate() {
        let want = Point3::new(0.2 + 0.035 * a.cos(), -0.1 + 0.035 * a.sin(), 0.5);
        assert!((o.grasp_points[k] - want).norm() < 1e-6, "{k}");
        assert!((o.normals[k] - Vector3::new(a.cos(), a.sin(), 0.0)).norm() < 1e-6);
    }
}

#[test]
fn objects_the_pre_grasp_cannot_take_are_named_errors() {
    let mut v = base();
    v.as_object_mut().unwrap().remove("grasp_points");
    v["parts"] = serde_json::json!([{"type": "box", "half_extents": [0.1, 0.03, 0.03]}]);
    let e = parse(&v).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    let e = e.to_string();
    assert!(
        e.contains("test.json") && e.contains("wide") && e.contains("200.0 mm"),
        "{e}"
    );
    v["parts"] = serde_json::json!([{"type": "box", "half_extents": [0.03, 0.03, 0.005]}]);
    let e = parse(&v).unwrap_err().to_string();
    assert!(e.contains("high") && e.contains("10.0 mm"), "{e}");
    v["parts"] = serde_json::json!([{"type": "box", "half_extents": [0.012, 0.012, 0.03]}]);
    let e = parse(&v).unwrap_err().to_string();
    assert!(e.contains("wide") || e.contains("too small"), "{e}");
}

#[test]
fn cylinder_part_distance() {
    let mut v = base();
    v["parts"] = serde_json::json!([{"type": "cylinder", "radius": 0.03, "half_height": 0.03}]);
    v["grasp_points"] = serde_json::json!({"index": [0.03, 0.0, 0.0], "middle": [0.0, 0.03, 0.0],
        "ring": [0.0, -0.03, 0.0], "thumb": [-0.03, 0.0, 0.0]});
    let o = parse(&v).unwrap();
    assert!((o.normals[1] - Vector3::y()).norm() < 1e-12);
    let (d, n) = o.signed_distance(&Point3::new(0.0, 0.0, 0.04));
    assert!((d - 0.01).abs() < 1e-12 && (n - Vector3::z()).norm() < 1e-12);
}
