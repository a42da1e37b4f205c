//! `hx record`: simulated kinesthetic demonstrations, and the shipped demos `demos/task1.mcap`, `task2.mcap`.

use hx::dmp::pose::apply_offset;
use hx::dmp::source::SourceOptions;
use hx::dmp::{Encoding, LearnOptions};
use hx::log::{msg, LogReader};
use hx::sim::{record, RecordOptions};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use std::path::{Path, PathBuf};

/// A short task (4 s): up 6 mm while turning 12 deg about the palm x axis.
const SHORT_TASK: &str = r#"{
  "version": 1, "name": "short", "description": "test", "duration": 4.0,
  "keyframes": [
    { "t": 0.0, "position": [0.0, 0.0, 0.0],   "rpy": [0.0, 0.0, 0.0] },
    { "t": 2.0, "position": [0.0, 0.0, 0.003], "rpy": [0.1, 0.0, 0.0] },
    { "t": 4.0, "position": [0.0, 0.0, 0.006], "rpy": [0.2094, 0.0, 0.0] }
  ]
}"#;

fn short_task(dir: &Path) -> String {
    let p = dir.join("short.json");
    std::fs::write(&p, SHORT_TASK).unwrap();
    p.display().to_string()
}

fn opts(task: &str, out: PathBuf, seed: u64) -> RecordOptions {
    let mut o = RecordOptions::new(task, "obj1", out);
    o.seed = seed;
    o
}

/// [`opts`] on the fingertips hand, whose tips are its only colliders.
fn fingertips_opts(task: &str, out: PathBuf, seed: u64) -> RecordOptions {
    let mut o = opts(task, out, seed);
    o.fidelity = hx::sim::Fidelity::Fingertips;
    o
}

#[test]
fn records_a_demonstration_that_learns_within_1mm_1deg() {
    let dir = tempfile::tempdir().unwrap();
    let task = short_task(dir.path());
    let out = dir.path().join("short.mcap");
    let s = record(&fingertips_opts(&task, out.clone(), 3)).unwrap();
    println!("{s:?}");
    assert_eq!(s.samples, 4001);
    assert!((s.duration - 4.0).abs() < 1e-9);
    // the teacher moved the object along the path, and the fingers came along
    assert!((s.object_rotation.to_degrees() - 12.0).abs() < 0.2, "{s:?}");
    assert!((s.object_translation - 0.006).abs() < 2e-4, "{s:?}");
    assert!(s.frame_vs_object_position_max < 3e-3, "{s:?}");
    assert!(s.frame_vs_object_rotation_max < 2f64.to_radians(), "{s:?}");
    assert!(s.max_contact_slip < 3e-3, "{s:?}");
    // the fingertips fidelity's tips are the only hand colliders
    assert_eq!(s.max_link_force, 0.0, "{s:?}");
    assert_eq!(s.max_link_force_link, None, "{s:?}");
    assert_eq!(s.out_of_reach.len(), 4);
    // a short task inside the joint ranges: some joint came nearest its limit, and not to it
    let (margin, joint) = &s.min_joint_margin;
    assert!(*margin > 0.01 && *margin < 1.0, "{s:?}");
    assert!(joint.starts_with("joint_"), "{s:?}");

    // what the log holds: the demonstration channels at 1 kHz, the joint states at the driver's 333 Hz
    // (every third tick of 4001), the metadata
    let r = LogReader::open(&out).unwrap();
    for (topic, n) in [
        (msg::JOINT_STATES, 1334),
        (msg::TIPS, 4001),
        (msg::VIRTUAL_FRAME, 4001),
    ] {
        let c = r.channels.iter().find(|c| c.topic == topic).unwrap();
        assert_eq!(c.count, n, "{topic}");
    }
    let frames = r.read::<msg::Pose>(msg::VIRTUAL_FRAME).unwrap();
    assert!((frames[1].0 - frames[0].0 - 1e-3).abs() < 1e-9);
    let tips = r.read::<msg::Fingertips>(msg::TIPS).unwrap();
    assert!(tips.iter().all(|(_, m)| m.touch.iter().all(|&b| b)));
    let meta = r.metadata_record("hx.run").unwrap();
    assert_eq!(meta.get("kind").map(String::as_str), Some("demonstration"));
    assert_eq!(meta.get("task").map(String::as_str), Some("short"));

    // hx learn reads it (thinned to 100 Hz) and reproduces it
    let l = hx::dmp::learn_from_spec(
        out.to_str().unwrap(),
        &LearnOptions::default(),
        &SourceOptions::default(),
    )
    .unwrap();
    assert_eq!(l.demo.t.len(), 401);
    println!("{:?}", l.errors);
    assert!(l.errors.position_rmse <= 1e-3, "{:?}", l.errors);
    assert!(
        l.errors.orientation_rmse <= 1f64.to_radians(),
        "{:?}",
        l.errors
    );
}

#[test]
fn same_seed_same_bytes_and_bad_options_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let task = short_task(dir.path());
    let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"));
    record(&fingertips_opts(&task, a.clone(), 5)).unwrap();
    record(&fingertips_opts(&task, b.clone(), 5)).unwrap();
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());

    let bad = dir.path().join("bad.mcap");
    let mut o = opts(&task, bad.clone(), 0);
    o.finger_stiffness = -1.0;
    let e = record(&o).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("--finger-stiffness"), "{e}");
    let mut o = opts(&task, bad.clone(), 0);
    o.squeeze_per_weight = f64::NAN;
    assert_eq!(record(&o).unwrap_err().exit_code(), 2);
    let e = record(&opts("task9", bad.clone(), 0)).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("task9"), "{e}");
    assert!(!bad.exists());
    // no temporary files left behind
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// The built-in tasks on the articulated hand (the default), every built-in object, seed 0: the fingertips
/// follow the object, nothing is out of reach or at a limit, no link other than a tip presses on the object,
/// and every joint stays at least 5 deg inside its limits along the whole demonstration.
#[test]
fn articulated_demonstrations_stay_inside_the_hand() {
    let dir = tempfile::tempdir().unwrap();
    for object in ["obj1", "obj2", "obj3"] {
        for task in ["task1", "task2"] {
            let mut o = opts(task, dir.path().join(format!("{object}-{task}.mcap")), 0);
            o.object = object.into();
            let s = record(&o).unwrap();
            println!("{object} {task}: {s:?}");
            assert_eq!(s.causes(), Vec::<String>::new(), "{object} {task}: {s:?}");
            assert!(
                s.min_joint_margin.0 >= 5f64.to_radians(),
                "{object} {task}: {s:?}"
            );
            assert_eq!(s.max_link_force, 0.0, "{object} {task}: {s:?}");
            assert!(s.max_contact_slip < 3e-3, "{object} {task}: {s:?}");
            assert!(
                s.frame_vs_object_position_max < 4e-3,
                "{object} {task}: {s:?}"
            );
            assert!(
                s.frame_vs_object_rotation_max < 2f64.to_radians(),
                "{object} {task}: {s:?}"
            );
        }
    }
}

/// A turn of 12 deg about the palm's normal in 4 s on the articulated hand (obj1, seed 3) needs the fingers'
/// abduction, and the index's middle link comes against the turning object: the recording names that link.
#[test]
fn articulated_turn_about_the_palm_normal_names_the_link_that_presses() {
    let dir = tempfile::tempdir().unwrap();
    let task = short_task(dir.path());
    let s = record(&opts(&task, dir.path().join("a.mcap"), 3)).unwrap();
    println!("{s:?}");
    assert!(s.max_link_force > 10.0, "{s:?}");
    // the link that pressed is a finger link of the URDF, not a tip
    let link = s.max_link_force_link.clone().unwrap_or_default();
    assert!(
        link.starts_with("link_") && !link.ends_with("_tip"),
        "{s:?}"
    );
    let causes = s.causes();
    assert!(
        causes
            .iter()
            .any(|c| c.contains("links") && c.contains(&format!("({link})"))),
        "{causes:?}"
    );
}

#[test]
fn cli_record_bad_input_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.mcap");
    let o = assert_cmd::Command::cargo_bin("hx")
        .unwrap()
        .args(["record", "--task", "task2", "--object", "nope", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope"));
    assert!(!out.exists());
}

/// `hx learn demos/task2.mcap` works right after cloning: the shipped demos are hx demonstration logs of the
/// whole 16 s tasks, learned within the bar.
#[test]
fn shipped_demos_learn_within_1mm_1deg() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (task, turn_deg) in [("task1", None), ("task2", Some(22.2))] {
        let path = root.join("demos").join(format!("{task}.mcap"));
        let r = LogReader::open(&path).unwrap();
        let meta = r.metadata_record("hx.run").unwrap();
        assert_eq!(meta.get("kind").map(String::as_str), Some("demonstration"));
        assert_eq!(meta.get("task").map(String::as_str), Some(task));
        for enc in [Encoding::Quaternion, Encoding::Axes] {
            let opt = LearnOptions {
                encoding: enc,
                ..Default::default()
            };
            let l =
                hx::dmp::learn_from_spec(path.to_str().unwrap(), &opt, &SourceOptions::default())
                    .unwrap();
            println!("{task} {enc:?}: {:?}", l.errors);
            assert!((l.dmp.duration - 16.0).abs() < 1e-6);
            assert!(l.errors.position_rmse <= 1e-3, "{task}: {:?}", l.errors);
            assert!(l.errors.orientation_rmse <= 1f64.to_radians(), "{task}");
            // a new goal is reached within 0.2 mm / 0.1 deg at the end of the demo's duration (the demos recorded
            // on the articulated hand: 0.106 mm for task 1, quaternion encoding)
            let goal = apply_offset(
                &l.dmp.goal,
                &Isometry3::from_parts(
                    Translation3::new(0.005, -0.004, 0.003),
                    UnitQuaternion::from_euler_angles(0.1, -0.05, 0.08),
                ),
            );
            let r = l.dmp.rollout(&l.dmp.start, &goal, 16.0, 100.0);
            let end = r.poses.last().unwrap();
            let miss = (end.translation.vector - goal.translation.vector).norm();
            let turn = end.rotation.angle_to(&goal.rotation);
            assert!(miss < 2e-4, "{task} {enc:?}: {miss} m from the new goal");
            assert!(turn < 0.1f64.to_radians(), "{task} {enc:?}: {turn} rad");
        }
        let l = hx::dmp::learn_from_spec(
            path.to_str().unwrap(),
            &LearnOptions::default(),
            &SourceOptions::default(),
        )
        .unwrap();
        if let Some(d) = turn_deg {
            let turned = l
                .dmp
                .goal
                .rotation
                .angle_to(&l.dmp.start.rotation)
                .to_degrees();
            assert!((turned - d).abs() < 2.0, "{task} turned {turned} deg");
        }
    }
}
