//! Objects the hx files never described: files without grasp points (the pre-grasp finds them).

use hx::hand::HandSensors;
use hx::sim::object::{GraspSource, ObjectSpec};
use hx::sim::{Fidelity, SimHand};

/// An object file without `grasp_points` around `parts`.
fn without_grasp_points(name: &str, mu: f64, parts: serde_json::Value) -> ObjectSpec {
    let text = serde_json::json!({
        "version": 1, "name": name, "mass": 0.1, "mu": mu, "parts": parts,
        "placement": {"x": 0.0, "y": 0.0, "yaw": 0.3}
    })
    .to_string();
    ObjectSpec::from_json_str(name, &text).unwrap()
}

/// A regular `n`-gon prism (circumradius `r`, height `h`) turned by `turn` about its axis, as hull points.
fn prism(n: usize, r: f64, h: f64, turn: f64) -> serde_json::Value {
    let mut pts = Vec::new();
    for i in 0..n {
        let a = turn + std::f64::consts::TAU * i as f64 / n as f64;
        for z in [-h / 2.0, h / 2.0] {
            pts.push([r * a.cos(), r * a.sin(), z]);
        }
    }
    serde_json::json!([{"type": "hull", "points": pts}])
}

/// Pre-grasps `o` on the default (articulated) hand: every finger touches, the object stays within 5 mm (a
/// finger on a facet outside its friction cone pushes a light object a little, as on a real table).
fn assert_pregrasps(o: ObjectSpec) {
    let name = o.name.clone();
    assert_eq!(o.grasp_source, GraspSource::Found);
    let mut h = SimHand::new(o, Fidelity::Articulated, 1).unwrap();
    let start = h.true_object_pose_world();
    h.pregrasp().unwrap_or_else(|e| panic!("{name}: {e}"));
    let moved = (h.true_object_pose_world().translation.vector - start.translation.vector).norm();
    eprintln!(
        "{name}: the pre-grasp moved the object {:.2} mm",
        moved * 1e3
    );
    assert!(
        moved < 5e-3,
        "{name}: the pre-grasp moved the object {moved} m"
    );
    let obs = h.observe();
    assert!(obs.touch.iter().all(|t| *t), "{name}: {:?}", obs.touch);
    assert!(h.true_normals().iter().all(|n| n.is_some()), "{name}");
}

#[test]
fn box_without_grasp_points_is_pregrasped() {
    assert_pregrasps(without_grasp_points(
        "box",
        0.5,
        serde_json::json!([{"type": "box", "half_extents": [0.03, 0.04, 0.035]}]),
    ));
}

#[test]
fn cylinder_without_grasp_points_is_pregrasped() {
    assert_pregrasps(without_grasp_points(
        "cylinder",
        0.8,
        serde_json::json!([{"type": "cylinder", "radius": 0.035, "half_height": 0.04}]),
    ));
}

#[test]
fn prism_without_grasp_points_is_pregrasped() {
    assert_pregrasps(without_grasp_points(
        "hexagonal prism",
        0.3,
        prism(6, 0.04, 0.07, 0.2),
    ));
}

/// A file with grasp points keeps them: the pre-grasp's contacts are within a tip's reach of the given points.
#[test]
fn file_grasp_points_are_still_used() {
    let o = ObjectSpec::load("obj2").unwrap();
    assert_eq!(o.grasp_source, GraspSource::File);
    assert_eq!(o.grasp_points[0], nalgebra::Point3::new(0.036, 0.025, 0.0));
    let pose = o.world_pose();
    let want: Vec<_> = o.grasp_points.iter().map(|p| pose * p).collect();
    let mut h = SimHand::new(o, Fidelity::Fingertips, 1).unwrap();
    h.pregrasp().unwrap();
    let palm = h.palm_pose();
    for (k, tip) in h.observe().tips.iter().enumerate() {
        let d = (palm * tip - want[k]).norm();
        assert!(d < 0.01, "finger {k}: contact {d} m from its grasp point");
    }
}

// ---- triangle meshes ----

/// The 12 triangles of an axis-aligned box from `lo` to `hi` (outward winding).
fn box_triangles(lo: [f64; 3], hi: [f64; 3]) -> Vec<[[f64; 3]; 3]> {
    let c = |i: usize| {
        [
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        ]
    };
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    quads
        .iter()
        .flat_map(|q| [[c(q[0]), c(q[1]), c(q[2])], [c(q[0]), c(q[2]), c(q[3])]])
        .collect()
}

fn ascii_stl(tris: &[[[f64; 3]; 3]]) -> String {
    let mut s = String::from("solid test\n");
    for t in tris {
        s.push_str(" facet normal 0 0 0\n  outer loop\n");
        for v in t {
            s.push_str(&format!("   vertex {} {} {}\n", v[0], v[1], v[2]));
        }
        s.push_str("  endloop\n endfacet\n");
    }
    s.push_str("endsolid test\n");
    s
}

fn binary_stl(tris: &[[[f64; 3]; 3]]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]);
        for v in t {
            for x in v {
                b.extend_from_slice(&(*x as f32).to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

fn sidecar(dir: &std::path::Path, stem: &str, scale: &str) {
    std::fs::write(
        dir.join(format!("{stem}.object.json")),
        format!(r#"{{"version": 1, "mass": 0.12, "mu": 0.6, "scale": "{scale}"}}"#),
    )
    .unwrap();
}

/// A box mesh in mm far from its origin, as ASCII STL, binary STL and OBJ: the same object, centred on its hull
/// and standing on the table, pre-grasped.
#[test]
fn meshes_load_centred_and_pregrasp() {
    let dir = tempfile::tempdir().unwrap();
    let tris = box_triangles([500.0, -300.0, 100.0], [560.0, -230.0, 170.0]);
    std::fs::write(dir.path().join("a.stl"), ascii_stl(&tris)).unwrap();
    std::fs::write(dir.path().join("b.stl"), binary_stl(&tris)).unwrap();
    let mut obj = String::new();
    // OBJ: the 8 corners and 6 quads (split into fans by the reader)
    let (lo, hi) = ([500.0, -300.0, 100.0], [560.0, -230.0, 170.0]);
    for i in 0..8 {
        obj.push_str(&format!(
            "v {} {} {}\n",
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] }
        ));
    }
    obj.push_str("f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2/1 4/1 8/1 6/1\n");
    std::fs::write(dir.path().join("c.obj"), obj).unwrap();
    let mut first: Option<ObjectSpec> = None;
    for (stem, ext) in [("a", "stl"), ("b", "stl"), ("c", "obj")] {
        sidecar(dir.path(), stem, "mm");
        let path = dir.path().join(format!("{stem}.{ext}"));
        let o = ObjectSpec::load(path.to_str().unwrap()).unwrap();
        assert_eq!(o.name, stem);
        assert_eq!(o.grasp_source, GraspSource::Found);
        let (lo, hi) = hx::sim::object::bounds(&o.parts);
        // centred on the hull's centroid, 60 x 70 x 70 mm
        for j in 0..3 {
            assert!((lo[j] + hi[j]).abs() < 1e-4, "{stem}: {lo} {hi}");
        }
        assert!(((hi - lo) - nalgebra::Vector3::new(0.06, 0.07, 0.07)).norm() < 1e-4);
        assert!((o.world_pose().translation.z - 0.035).abs() < 1e-4);
        if let Some(f) = &first {
            for k in 0..4 {
                assert!(
                    (o.grasp_points[k] - f.grasp_points[k]).norm() < 1e-4,
                    "{stem}"
                );
            }
        } else {
            first = Some(o);
        }
    }
    let o = first.unwrap();
    let mut h = SimHand::new(o, Fidelity::Articulated, 1).unwrap();
    h.pregrasp().unwrap();
    assert!(h.observe().touch.iter().all(|t| *t));
}

/// Bad meshes exit 2 from the `hx` binary with the file and the reason.
#[test]
fn bad_meshes_exit_2_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = box_triangles([0.0, 0.0, 0.0], [60.0, 60.0, 60.0]);
    let mut open = good.clone();
    open.pop();
    let mut nan = good.clone();
    nan[3][1][2] = f64::NAN;
    let flat = box_triangles([0.0, 0.0, 0.0], [60.0, 60.0, 0.0001]);
    let cases: Vec<(&str, Vec<u8>, &str, &str)> = vec![
        ("open", ascii_stl(&open).into_bytes(), "mm", "watertight"),
        ("nan", binary_stl(&nan), "mm", "finite"),
        ("flat", ascii_stl(&flat).into_bytes(), "mm", "volume"),
        ("huge", ascii_stl(&good).into_bytes(), "m", "30-110 mm"),
        (
            "tiny",
            ascii_stl(&box_triangles([0.0; 3], [20.0, 20.0, 30.0])).into_bytes(),
            "mm",
            "30-110 mm",
        ),
        ("nosidecar", ascii_stl(&good).into_bytes(), "", "sidecar"),
    ];
    let mut many = vec![0u8; 80];
    many.extend_from_slice(&200_001u32.to_le_bytes());
    many.resize(84 + 50 * 200_001, 0);
    for (stem, bytes, scale, reason) in
        cases
            .into_iter()
            .chain([("many", many, "mm", "200000 triangles")])
    {
        let path = d.join(format!("{stem}.stl"));
        std::fs::write(&path, bytes).unwrap();
        if !scale.is_empty() {
            sidecar(d, stem, scale);
        }
        let out = assert_cmd::Command::cargo_bin("hx")
            .unwrap()
            .args([
                "sim",
                "--seconds",
                "0.01",
                "--object",
                path.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stem}: {err}");
        assert!(
            err.contains(&format!("{stem}.stl")) && err.contains(reason),
            "{stem}: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{stem}: {err}");
    }
}

// ---- object families ----

/// One object of every family (seed 11) pre-grasps: all four fingers touch.
#[test]
fn one_object_of_every_family_pregrasps() {
    use hx::sim::family::{generate, Selection, FAMILIES};
    let objects = generate(Selection::All, FAMILIES.len(), 11).unwrap();
    for (g, o) in objects {
        assert!(g.json.get("grasp_points").is_none(), "{}", g.file);
        assert_pregrasps(o);
    }
}

/// `hx objects generate`: one line per file on stdout, byte-identical files for the same seed, every file
/// readable by `--object`; `--json` gives a summary; a bad family exits 2.
#[test]
fn objects_generate_writes_deterministic_valid_files() {
    let dir = tempfile::tempdir().unwrap();
    let run = |sub: &str, extra: &[&str]| {
        let out_dir = dir.path().join(sub);
        let mut args = vec![
            "objects", "generate", "--family", "all", "--count", "8", "--seed", "5",
        ];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["-o", out_dir.to_str().unwrap()]);
        let out = assert_cmd::Command::cargo_bin("hx")
            .unwrap()
            .args(&args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (out_dir, String::from_utf8(out.stdout).unwrap())
    };
    let (a, text) = run("a", &[]);
    let (b, json) = run("b", &["--json"]);
    assert_eq!(text.lines().count(), 8, "{text}");
    assert!(text.lines().all(|l| l.starts_with("wrote ")), "{text}");
    let summary: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(summary["objects"].as_array().unwrap().len(), 8);
    let mut names: Vec<_> = std::fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(names.len(), 8);
    assert_eq!(names[0], "compound-006.json");
    for n in &names {
        let x = std::fs::read(a.join(n)).unwrap();
        assert_eq!(x, std::fs::read(b.join(n)).unwrap(), "{n:?}");
        ObjectSpec::load(a.join(n).to_str().unwrap()).unwrap();
    }
    let out = assert_cmd::Command::cargo_bin("hx")
        .unwrap()
        .args([
            "objects",
            "generate",
            "--family",
            "cube",
            "-o",
            dir.path().to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("tilted-box"));
}
