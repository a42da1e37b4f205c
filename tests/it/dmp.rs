//! DMP bar: reproduction accuracy, new goals, temporal scaling, orthonormality, model files, CDR layout, CLI.

use hx::dmp::pose::{apply_offset, pose_errors};
use hx::dmp::ros::{self, JointState, PoseArray, RosString};
use hx::dmp::{Demo, Encoding, LearnOptions, ModelFile, PoseDmp, Task};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

fn learn(task: &str, enc: Encoding) -> (PoseDmp, Demo) {
    let demo = Task::embedded(task).unwrap().sample(100.0);
    let opt = LearnOptions {
        encoding: enc,
        ..Default::default()
    };
    (PoseDmp::learn(&demo, &opt).unwrap(), demo)
}

const ENCODINGS: [Encoding; 2] = [Encoding::Axes, Encoding::Quaternion];

#[test]
fn reproduces_demonstration_within_1mm_1deg() {
    for task in ["task1", "task2"] {
        for enc in ENCODINGS {
            let (dmp, demo) = learn(task, enc);
            let r = dmp.reproduce(&demo.t);
            let e = pose_errors(&demo.poses, &r.poses);
            println!(
                "{task} {enc:?}: position RMSE {:.4} mm (max {:.4}), orientation RMSE {:.4} deg (max {:.4}), drift {:?}",
                e.position_rmse * 1e3,
                e.position_max * 1e3,
                e.orientation_rmse.to_degrees(),
                e.orientation_max.to_degrees(),
                r.drift
            );
            assert!(e.position_rmse <= 1e-3, "{task} {enc:?}: {e:?}");
            assert!(
                e.orientation_rmse <= 1f64.to_radians(),
                "{task} {enc:?}: {e:?}"
            );
        }
    }
}

fn pose(p: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

#[test]
fn new_start_and_goal_are_reached_within_0_1mm_0_1deg() {
    for task in ["task1", "task2"] {
        for enc in ENCODINGS {
            let (dmp, _) = learn(task, enc);
            let start = pose([0.01, -0.02, 0.09], [0.1, -0.05, 0.2]);
            let goal = apply_offset(&start, &pose([0.01, 0.02, 0.03], [0.3, -0.2, 0.15]));
            let r = dmp.rollout(&start, &goal, 16.0, 200.0);
            let end = r.poses.last().unwrap();
            let dp = (end.translation.vector - goal.translation.vector).norm();
            let dr = end.rotation.angle_to(&goal.rotation);
            println!(
                "{task} {enc:?}: new goal end error {:.5} mm {:.5} deg",
                dp * 1e3,
                dr.to_degrees()
            );
            assert!(dp <= 1e-4, "{task} {enc:?}: {dp}");
            assert!(dr <= 0.1f64.to_radians(), "{task} {enc:?}: {dr}");
            let first = &r.poses[0];
            assert!((first.translation.vector - start.translation.vector).norm() < 1e-6);
            assert!(first.rotation.angle_to(&start.rotation) < 1e-6);
        }
    }
}

#[test]
fn twice_the_duration_keeps_the_path_shape() {
    for task in ["task1", "task2"] {
        for enc in ENCODINGS {
            let (dmp, _) = learn(task, enc);
            let a = dmp.rollout(&dmp.start, &dmp.goal, 16.0, 100.0);
            let b = dmp.rollout(&dmp.start, &dmp.goal, 32.0, 100.0);
            // resample b in phase: sample k of a (t) matches t * 2 in b
            let bd = b.to_demo();
            let bs: Vec<Isometry3<f64>> = a.t.iter().map(|t| bd.pose_at(2.0 * t)).collect();
            let e = pose_errors(&a.poses, &bs);
            println!(
                "{task} {enc:?}: 2x duration path difference {:.5} mm max, {:.5} deg max",
                e.position_max * 1e3,
                e.orientation_max.to_degrees()
            );
            assert!(e.position_max <= 0.05e-3, "{e:?}");
            assert!(e.orientation_max <= 0.05f64.to_radians(), "{e:?}");
            // and it really is slower: halfway through b is where a is at a quarter
            assert_eq!(b.t.len(), 2 * a.t.len() - 1);
        }
    }
}

#[test]
fn quaternion_dmp_is_orthonormal_by_construction_axes_drift_is_reported() {
    let (dmp, _) = learn("task2", Encoding::Quaternion);
    // an extreme new goal (half a turn away) still yields unit quaternions
    let goal = pose([0.0, 0.0, 0.0], [2.5, 0.4, -1.0]);
    let r = dmp.rollout(&dmp.start, &goal, 16.0, 1000.0);
    assert!(r.drift.is_none());
    for p in &r.poses {
        assert!((p.rotation.quaternion().norm() - 1.0).abs() < 1e-12);
        let m = p.rotation.to_rotation_matrix();
        let err = (m.matrix().transpose() * m.matrix() - nalgebra::Matrix3::identity()).norm();
        assert!(err < 1e-12);
    }
    let (dmp, _) = learn("task2", Encoding::Axes);
    let r = dmp.rollout(&dmp.start, &dmp.goal, 16.0, 1000.0);
    let d = r.drift.unwrap();
    println!("task2 axes drift: {d:?}");
    // the raw axes of a 28 deg rotation drift (chord vs arc), but the output is orthonormal
    assert!(d.max_x_norm > 0.0 || d.max_z_norm > 0.0);
    assert!(d.max_dot < 0.05 && d.max_z_norm < 0.05);
    let near = apply_offset(&dmp.goal, &pose([0.0, 0.0, 0.005], [0.35, 0.0, 0.0]));
    let nd = dmp.rollout(&dmp.start, &near, 16.0, 1000.0).drift.unwrap();
    println!("task2 axes drift, goal 20 deg further: {nd:?}");
    // with the authors' 10 basis functions the fit is coarser and the drift larger
    let demo = Task::embedded("task2").unwrap().sample(100.0);
    let opt10 = LearnOptions {
        encoding: Encoding::Axes,
        basis: 10,
        ..Default::default()
    };
    let d10 = PoseDmp::learn(&demo, &opt10).unwrap();
    let r10 = d10.reproduce(&demo.t);
    let e10 = pose_errors(&demo.poses, &r10.poses);
    println!(
        "task2 axes, 10 basis functions: drift {:?}, position RMSE {:.4} mm, orientation RMSE {:.4} deg",
        r10.drift.unwrap(),
        e10.position_rmse * 1e3,
        e10.orientation_rmse.to_degrees()
    );
    let goal = pose([0.0, 0.0, 0.0], [2.5, 0.4, -1.0]);
    let far = dmp.rollout(&dmp.start, &goal, 16.0, 100.0);
    let fd = far.drift.unwrap();
    println!("task2 axes drift, goal 150 deg away: {fd:?}");
    assert!(fd.max_x_norm > d.max_x_norm);
    for p in &far.poses {
        assert!((p.rotation.quaternion().norm() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn several_demos_average_in_phase() {
    let task = Task::embedded("task1").unwrap();
    let a = task.sample(100.0);
    let mut b = task.sample(50.0);
    // a slower second demo, 18 s, shifted 2 mm in x
    for (t, p) in b.t.iter_mut().zip(b.poses.iter_mut()) {
        *t *= 18.0 / 16.0;
        p.translation.vector.x += 0.002;
    }
    let dmp = PoseDmp::learn_many(&[a, b], &LearnOptions::default()).unwrap();
    assert!((dmp.duration - 17.0).abs() < 1e-9);
    // the goal is the average of the two demos' goals: the task's end, 1 mm further in x
    let end = task.pose_at(16.0).translation.vector.x;
    assert!((dmp.goal.translation.vector.x - (end + 0.001)).abs() < 1e-9);
}

#[test]
fn model_file_round_trip_and_validation() {
    let dir = tempfile::tempdir().unwrap();
    for enc in ENCODINGS {
        let (dmp, demo) = learn("task2", enc);
        let path = dir.path().join(format!("{}.dmp.json", enc.name()));
        let m = ModelFile::new(&dmp, &demo, "task:task2");
        m.write(&path).unwrap();
        let (m2, dmp2, demo2) = ModelFile::read(&path).unwrap();
        assert_eq!(m2.encoding, enc);
        assert_eq!(dmp2.weights, dmp.weights);
        assert_eq!(demo2.t.len(), demo.t.len());
        let r1 = dmp.reproduce(&demo.t);
        let r2 = dmp2.reproduce(&demo2.t);
        let e = pose_errors(&r1.poses, &r2.poses);
        assert!(e.position_max < 1e-9 && e.orientation_max < 1e-9, "{e:?}");
        // bad files
        let text = std::fs::read_to_string(&path).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let mut bad = v.clone();
        bad["weights"][2] = serde_json::json!([1.0, 2.0]);
        std::fs::write(&path, bad.to_string()).unwrap();
        let e = ModelFile::read(&path).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("weights[2]"), "{e}");
        let mut bad = v.clone();
        bad.as_object_mut().unwrap().remove("goal");
        std::fs::write(&path, bad.to_string()).unwrap();
        let e = ModelFile::read(&path).unwrap_err().to_string();
        assert!(e.contains("goal"), "{e}");
        let mut bad = v.clone();
        bad["y0"] = serde_json::json!([0.0, 0.0]);
        std::fs::write(&path, bad.to_string()).unwrap();
        let e = ModelFile::read(&path).unwrap_err().to_string();
        assert!(e.contains("y0"), "{e}");
        let bad = text.replacen("\"duration\": 16.0", "\"duration\": NaN", 1);
        std::fs::write(&path, bad).unwrap();
        assert!(ModelFile::read(&path).is_err());
        let mut bad = v.clone();
        bad["version"] = serde_json::json!(7);
        std::fs::write(&path, bad.to_string()).unwrap();
        let e = ModelFile::read(&path).unwrap_err().to_string();
        assert!(e.contains("version"), "{e}");
    }
}

// ---- CDR: an independent hand-written encoder, checked byte for byte against the CDR layout ----

/// Minimal CDR little-endian writer: alignment relative to the body start (after the 4-byte header).
struct Cdr {
    buf: Vec<u8>,
}

impl Cdr {
    fn new() -> Cdr {
        Cdr {
            buf: vec![0x00, 0x01, 0x00, 0x00],
        }
    }
    fn align(&mut self, n: usize) {
        while !(self.buf.len() - 4).is_multiple_of(n) {
            self.buf.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u32(v.len() as u32);
        for x in v {
            self.f64(*x);
        }
    }
    fn header(&mut self, sec: i32, nanosec: u32, frame: &str) {
        self.i32(sec);
        self.u32(nanosec);
        self.string(frame);
    }
}

fn hand_joint_state(
    sec: i32,
    ns: u32,
    frame: &str,
    names: &[&str],
    p: &[f64],
    v: &[f64],
    e: &[f64],
) -> Vec<u8> {
    let mut w = Cdr::new();
    w.header(sec, ns, frame);
    w.u32(names.len() as u32);
    for n in names {
        w.string(n);
    }
    w.f64s(p);
    w.f64s(v);
    w.f64s(e);
    w.buf
}

#[test]
fn cdr_joint_state_layout_byte_for_byte() {
    // Hand-computed layout of a tiny JointState: header{stamp{7, 9}, "ab"}, name ["j"], position [1.5],
    // velocity [], effort [].
    let bytes = hand_joint_state(7, 9, "ab", &["j"], &[1.5], &[], &[]);
    #[rustfmt::skip]
    let expected: Vec<u8> = vec![
        0x00, 0x01, 0x00, 0x00,             // encapsulation: CDR little endian, options 0
        7, 0, 0, 0,                         // body 0: stamp.sec (int32)
        9, 0, 0, 0,                         // body 4: stamp.nanosec (uint32)
        3, 0, 0, 0, b'a', b'b', 0,          // body 8: frame_id: length 3 incl. NUL, "ab\0"
        0,                                  // body 15: pad to 4
        1, 0, 0, 0,                         // body 16: name: count 1
        2, 0, 0, 0, b'j', 0,                // body 20: "j\0"
        0, 0,                               // body 26: pad to 4
        1, 0, 0, 0,                         // body 28: position: count 1
        0, 0, 0, 0, 0, 0, 0xf8, 0x3f,       // body 32 (8-aligned, no pad): 1.5 as float64 LE
        0, 0, 0, 0,                         // body 40: velocity: count 0
        0, 0, 0, 0,                         // body 44: effort: count 0
    ];
    assert_eq!(bytes, expected);

    // a layout where every double needs 4 bytes of padding after its sequence count
    let b2 = hand_joint_state(1, 2, "abcd", &["joint_0.0"], &[0.25], &[-1.0], &[2.0]);
    // body: 0 sec, 4 ns, 8 len(5), 12 "abcd\0" (5) -> 17, pad to 20, count 20, 24 len(10), 28..38 name,
    // pad to 40, 40 count, 44 pad to 48, 48 double, 56 count, 60 pad, 64 double, 72 count, 76 pad, 80 double
    assert_eq!(b2.len(), 4 + 88);
    assert_eq!(&b2[4 + 40..4 + 44], &1u32.to_le_bytes());
    assert_eq!(&b2[4 + 44..4 + 48], &[0, 0, 0, 0]);
    assert_eq!(&b2[4 + 48..4 + 56], &0.25f64.to_le_bytes());
    assert_eq!(&b2[4 + 80..4 + 88], &2.0f64.to_le_bytes());

    // the decoder reads the hand-written bytes
    let names: Vec<String> = ros::allegro_joint_names();
    let nr: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let pos: Vec<f64> = (0..16).map(|i| 0.05 * i as f64).collect();
    let vel: Vec<f64> = (0..16).map(|i| -0.01 * i as f64).collect();
    let bytes = hand_joint_state(
        1_700_000_000,
        123_456_789,
        "palm_link",
        &nr,
        &pos,
        &vel,
        &[],
    );
    let m = ros::decode_joint_state(&bytes, "bag").unwrap();
    assert_eq!(m.header.stamp.sec, 1_700_000_000);
    assert_eq!(m.header.stamp.nanosec, 123_456_789);
    assert_eq!(m.header.frame_id.0, "palm_link");
    assert_eq!(m.name.len(), 16);
    assert_eq!(m.name[15].0, "joint_15.0");
    assert_eq!(m.position, pos);
    assert_eq!(m.velocity, vel);
    assert!(m.effort.is_empty());
    assert_eq!(ros::joint_positions(&m, &names, "bag").unwrap(), pos);
    // and the serde encoder (cdr crate) produces the same bytes as the hand encoder
    let js = JointState {
        header: m.header.clone(),
        name: names.iter().map(|n| RosString(n.clone())).collect(),
        position: pos.clone(),
        velocity: vel.clone(),
        effort: vec![],
    };
    assert_eq!(ros::encode(&js).unwrap(), bytes);
    // ROS 2 may append up to 3 bytes of trailing padding: still decodes
    let mut padded = bytes.clone();
    padded.extend_from_slice(&[0, 0]);
    assert!(ros::decode_joint_state(&padded, "bag").is_ok());
    // mismatched lengths are named
    let bad = hand_joint_state(0, 0, "", &["joint_0.0", "joint_1.0"], &[0.0], &[], &[]);
    let e = ros::decode_joint_state(&bad, "bag")
        .unwrap_err()
        .to_string();
    assert!(e.contains("position"), "{e}");
}

#[test]
fn cdr_pose_array_layout() {
    let mut w = Cdr::new();
    w.header(3, 4, "palm");
    w.u32(2);
    let vals = [
        [0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0],
        [-0.1, 0.0, 0.05, 0.0, 0.6, 0.0, 0.8],
    ];
    for v in &vals {
        for x in v {
            w.f64(*x);
        }
    }
    // body: 0 sec, 4 ns, 8 len 5, 12 "palm\0" -> 17, pad 20, count 20 -> 24, doubles from 24 (8-aligned)
    assert_eq!(w.buf.len(), 4 + 24 + 2 * 7 * 8);
    assert_eq!(&w.buf[4 + 17..4 + 20], &[0, 0, 0]);
    let m: PoseArray = ros::decode_pose_array(&w.buf, "bag").unwrap();
    assert_eq!(m.poses.len(), 2);
    assert_eq!(m.poses[1].orientation.y, 0.6);
    assert_eq!(m.poses[0].position.z, 0.3);
    assert_eq!(ros::encode(&m).unwrap(), w.buf);
}

// ---- CLI ----

fn hx() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("hx").unwrap()
}

#[test]
fn cli_learn_and_reproduce() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("task2.dmp.json");
    let out = hx()
        .args(["learn", "task:task2", "-o"])
        .arg(&model)
        .args(["--orientation", "axes"])
        .output()
        .unwrap();
    let so = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{so} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(so.contains("position RMSE") && so.contains("drift"), "{so}");
    let traj = dir.path().join("traj.json");
    let out = hx()
        .arg("reproduce")
        .arg(&model)
        .args([
            "--goal-offset",
            r#"{"position":[0,0,0.02],"rpy":[0.5,0,0]}"#,
            "--rate",
            "50",
            "-o",
        ])
        .arg(&traj)
        .output()
        .unwrap();
    let so = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{so} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(so.contains("final pose error"), "{so}");
    let d = hx::dmp::TrajectoryFile::read(&traj).unwrap();
    assert_eq!(d.t.len(), 801);
    let end = d.poses.last().unwrap();
    assert!((end.translation.z - 0.02).abs() < 1e-4);
    // a DMPBBO text demo learns too
    let txt = dir.path().join("demo.txt");
    std::fs::write(
        &txt,
        hx::dmp::demo::format_dmpbbo(&Task::embedded("task1").unwrap().sample(30.0)),
    )
    .unwrap();
    let out = hx()
        .arg("learn")
        .arg(&txt)
        .arg("-o")
        .arg(dir.path().join("t1.dmp.json"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn cli_bad_demos_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let short = dir.path().join("short.txt");
    std::fs::write(
        &short,
        hx::dmp::demo::format_dmpbbo(&Task::embedded("task1").unwrap().sample(30.0))
            .lines()
            .take(20)
            .collect::<Vec<_>>()
            .join("\n"),
    )
    .unwrap();
    let nan = dir.path().join("nan.txt");
    let mut text = hx::dmp::demo::format_dmpbbo(&Task::embedded("task1").unwrap().sample(30.0));
    text = text.replacen("0.00000000000000000e0 ", "NaN ", 1);
    std::fs::write(&nan, &text).unwrap();
    let back = dir.path().join("back.txt");
    let lines: Vec<&str> =
        hx::dmp::demo::format_dmpbbo(&Task::embedded("task1").unwrap().sample(30.0))
            .leak()
            .lines()
            .collect();
    let mut l2 = lines.clone();
    l2.swap(5, 6);
    std::fs::write(&back, l2.join("\n")).unwrap();
    for (f, what) in [
        (&short, "at least 2 s"),
        (&nan, "finite"),
        (&back, "strictly increasing"),
    ] {
        let out = hx()
            .arg("learn")
            .arg(f)
            .arg("-o")
            .arg(dir.path().join("x.dmp.json"))
            .output()
            .unwrap();
        let se = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{se}");
        assert!(se.contains(what), "{what}: {se}");
    }
    assert!(!dir.path().join("x.dmp.json").exists());
    let out = hx().args(["reproduce", "nope.dmp.json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = hx().args(["learn", "task:task9"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

// ---- MCAP demos ----

fn write_hx_demo(path: &std::path::Path, demo: &Demo) {
    use hx::log::{msg, LogWriter, RunInfo};
    let mut w = LogWriter::create_json(path, &RunInfo::new("test")).unwrap();
    let ch = w.channel::<msg::Pose>("/frame/virtual").unwrap();
    for (t, p) in demo.t.iter().zip(&demo.poses) {
        w.write(ch, *t, &msg::Pose::from_isometry(*t, p)).unwrap();
    }
    w.finish().unwrap();
}

#[test]
fn learns_from_hx_demo_log_at_1khz() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("task2.mcap");
    let start = pose([0.02, 0.0, 0.1], [0.0, 0.2, 0.0]);
    let demo = Task::embedded("task2").unwrap().sample_from(&start, 1000.0);
    write_hx_demo(&path, &demo);
    let l = hx::dmp::learn_from_spec(
        path.to_str().unwrap(),
        &LearnOptions::default(),
        &hx::dmp::source::SourceOptions::default(),
    )
    .unwrap();
    // thinned from 1 kHz to 100 Hz
    assert_eq!(l.demo.t.len(), 1601);
    assert!(l.errors.position_rmse <= 1e-3 && l.errors.orientation_rmse <= 1f64.to_radians());
    // the box filter of the thinning barely moves the start of a motion that starts at rest
    assert!((l.dmp.start.translation.vector - start.translation.vector).norm() < 1e-6);
    // a log without the topic, and a truncated log: exit 2, named
    let other = dir.path().join("other.mcap");
    {
        use hx::log::{msg, LogWriter, RunInfo};
        let mut w = LogWriter::create_json(&other, &RunInfo::new("test")).unwrap();
        let ch = w.channel::<msg::Pose>("/object/true").unwrap();
        w.write(ch, 0.0, &msg::Pose::from_isometry(0.0, &start))
            .unwrap();
        w.finish().unwrap();
    }
    let e = hx::dmp::source::load_demo(other.to_str().unwrap(), &Default::default()).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("/frame/virtual"), "{e}");
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = hx::dmp::source::load_demo(cut.to_str().unwrap(), &Default::default()).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    // a too-short log
    let short = Demo {
        t: demo.t[..1500].to_vec(),
        poses: demo.poses[..1500].to_vec(),
    };
    let sp = dir.path().join("short.mcap");
    write_hx_demo(&sp, &short);
    let e = hx::dmp::source::load_demo(sp.to_str().unwrap(), &Default::default()).unwrap_err();
    assert!(e.to_string().contains("at least 2 s"), "{e}");
}

const POSE_ARRAY_MSG: &str = "std_msgs/Header header\ngeometry_msgs/Pose[] poses\n";

#[test]
fn learns_from_rosbag2_fingertip_pose_arrays() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bag.mcap");
    let demo = Task::embedded("task1")
        .unwrap()
        .sample_from(&pose([0.0, 0.0, 0.1], [0.0; 3]), 30.0);
    // four fingertips rigidly attached to the object
    let tips = [
        nalgebra::Point3::new(0.03, 0.01, 0.0),
        nalgebra::Point3::new(0.0, 0.035, 0.01),
        nalgebra::Point3::new(-0.03, 0.0, -0.01),
        nalgebra::Point3::new(0.005, -0.04, 0.02),
    ];
    {
        let f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        let mut w = mcap::WriteOptions::new()
            .profile("ros2")
            .library("rosbag2 (test)")
            .create(f)
            .unwrap();
        let schema = w
            .add_schema(
                "geometry_msgs/msg/PoseArray",
                "ros2msg",
                POSE_ARRAY_MSG.as_bytes(),
            )
            .unwrap();
        let ch = w
            .add_channel(
                schema,
                "/allegroHand_0/pose_array",
                "cdr",
                &std::collections::BTreeMap::new(),
            )
            .unwrap();
        for (i, (t, p)) in demo.t.iter().zip(&demo.poses).enumerate() {
            let ns = 1_700_000_000_000_000_000u64 + (t * 1e9).round() as u64;
            let m = PoseArray {
                header: ros::Header {
                    stamp: ros::Time {
                        sec: (ns / 1_000_000_000) as i32,
                        nanosec: (ns % 1_000_000_000) as u32,
                    },
                    frame_id: RosString("palm_link".into()),
                },
                poses: tips
                    .iter()
                    .map(|c| {
                        let w = p * c;
                        ros::RosPose {
                            position: ros::Point {
                                x: w.x,
                                y: w.y,
                                z: w.z,
                            },
                            orientation: ros::RosQuaternion {
                                w: 1.0,
                                ..Default::default()
                            },
                        }
                    })
                    .collect(),
            };
            crate::common::write_at(&mut w, ch, i as u32, ns, &ros::encode(&m).unwrap());
        }
        w.finish().unwrap();
    }
    let d = hx::dmp::source::read_rosbag_fingertips(&path, "/allegroHand_0/pose_array").unwrap();
    assert_eq!(d.t.len(), demo.t.len());
    // the virtual frame moves rigidly with the object: its offset from the object pose is constant
    let off0 = demo.poses[0].inverse() * d.poses[0];
    for (a, b) in demo.poses.iter().zip(&d.poses) {
        let off = a.inverse() * b;
        assert!((off.translation.vector - off0.translation.vector).norm() < 1e-9);
        assert!(off.rotation.angle_to(&off0.rotation) < 1e-6);
    }
    let l = hx::dmp::learn_from_spec(
        path.to_str().unwrap(),
        &LearnOptions::default(),
        &Default::default(),
    )
    .unwrap();
    println!(
        "rosbag2 30 Hz demo: position RMSE {:.4} mm, orientation RMSE {:.4} deg",
        l.errors.position_rmse * 1e3,
        l.errors.orientation_rmse.to_degrees()
    );
    assert!(l.errors.position_rmse <= 1e-3 && l.errors.orientation_rmse <= 1f64.to_radians());
    // the wrong topic: named
    let e = hx::dmp::source::read_rosbag_fingertips(&path, "/nope")
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nope"), "{e}");
}

const JOINT_STATE_MSG: &str = "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n";

#[test]
fn rosbag2_joint_states_are_read_and_names_checked() {
    let dir = tempfile::tempdir().unwrap();
    let write = |path: &std::path::Path, names: &[String]| {
        let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
        let mut w = mcap::WriteOptions::new().profile("ros2").create(f).unwrap();
        let schema = w
            .add_schema(
                "sensor_msgs/msg/JointState",
                "ros2msg",
                JOINT_STATE_MSG.as_bytes(),
            )
            .unwrap();
        let ch = w
            .add_channel(
                schema,
                "/allegroHand_0/joint_states",
                "cdr",
                &std::collections::BTreeMap::new(),
            )
            .unwrap();
        let nr: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
        for i in 0..30u32 {
            let pos: Vec<f64> = (0..names.len())
                .map(|j| 0.01 * (i as f64 + j as f64))
                .collect();
            let bytes = hand_joint_state(i as i32, 0, "", &nr, &pos, &[], &[]);
            let t = i as u64 * 100_000_000;
            crate::common::write_at(&mut w, ch, i, t, &bytes);
        }
        w.finish().unwrap();
    };
    let good = dir.path().join("good.mcap");
    let mut names = ros::allegro_joint_names();
    names.reverse();
    write(&good, &names);
    let expected = ros::allegro_joint_names();
    let js =
        hx::dmp::source::read_rosbag_joint_states(&good, "/allegroHand_0/joint_states", &expected)
            .unwrap();
    assert_eq!(js.len(), 30);
    // reordered to joint_0.0 .. joint_15.0: joint_0.0 was last in the message (index 15)
    assert!((js[3].1[0] - 0.01 * (3.0 + 15.0)).abs() < 1e-12);
    assert!((js[3].0 - 0.3).abs() < 1e-12);
    // learn turns the joint states into fingertips (Allegro URDF) and the virtual frame
    let demo = hx::dmp::source::load_demo(good.to_str().unwrap(), &Default::default()).unwrap();
    assert_eq!(demo.t.len(), 30);
    let hand = hx::hand::HandModel::allegro().unwrap();
    let q3 = nalgebra::DVector::from_vec(js[3].1.clone());
    let f3 =
        hx::frame::virtual_frame(&hand.tip_positions(&q3), hx::frame::Centre::MidRange).unwrap();
    assert!((demo.poses[3].translation.vector - f3.translation.vector).norm() < 1e-12);
    // unknown names are listed by name
    let bad = dir.path().join("bad.mcap");
    let mut names = ros::allegro_joint_names();
    names[5] = "finger_x".into();
    write(&bad, &names);
    let e =
        hx::dmp::source::read_rosbag_joint_states(&bad, "/allegroHand_0/joint_states", &expected)
            .unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.to_string().contains("unknown joint names: finger_x"),
        "{e}"
    );
    let out = hx().arg("learn").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// A rosbag2 MCAP with Allegro joint states on each of `topics`, messages `from..to` at 10 Hz.
fn write_joint_bag(path: &std::path::Path, topics: &[&str], from: u32, to: u32) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new().profile("ros2").create(f).unwrap();
    let s = w
        .add_schema(ros::JOINT_STATE_SCHEMA, "ros2msg", b"")
        .unwrap();
    let chans: Vec<u16> = topics
        .iter()
        .map(|t| {
            w.add_channel(s, t, "cdr", &std::collections::BTreeMap::new())
                .unwrap()
        })
        .collect();
    let names = ros::allegro_joint_names();
    let nr: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    for i in from..to {
        let pos: Vec<f64> = (0..16).map(|j| 0.2 + 0.002 * (i + j) as f64).collect();
        let bytes = hand_joint_state(i as i32, 0, "", &nr, &pos, &[], &[]);
        let t = i as u64 * 100_000_000;
        for &ch in &chans {
            crate::common::write_at(&mut w, ch, i, t, &bytes);
        }
    }
    w.finish().unwrap();
}

#[test]
fn rosbag_channels_are_chosen_by_schema_and_directories_are_bags() {
    let dir = tempfile::tempdir().unwrap();
    // a JointState channel on another driver's topic is learned without flags
    let bag = dir.path().join("other.mcap");
    write_joint_bag(&bag, &["/allegroHand/joint_states"], 0, 40);
    let d = hx::dmp::source::load_demo(bag.to_str().unwrap(), &Default::default()).unwrap();
    assert_eq!(d.t.len(), 40);
    let out = hx()
        .args(["learn", bag.to_str().unwrap(), "-o"])
        .arg(dir.path().join("m.dmp.json"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // --topic at a JointState channel decodes it as JointState (the schema picks the decoder)
    let opt = hx::dmp::source::SourceOptions {
        topic: Some("/allegroHand/joint_states".into()),
        ..Default::default()
    };
    let d2 = hx::dmp::source::load_demo(bag.to_str().unwrap(), &opt).unwrap();
    assert_eq!(d2.t, d.t);
    // two JointState channels: named, and --topic chooses
    let two = dir.path().join("two.mcap");
    write_joint_bag(&two, &["/left/joint_states", "/right/joint_states"], 0, 30);
    let e = hx::dmp::source::load_demo(two.to_str().unwrap(), &Default::default()).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(
        msg.contains("two.mcap")
            && msg.contains("/left/joint_states")
            && msg.contains("/right/joint_states"),
        "{msg}"
    );
    let opt = hx::dmp::source::SourceOptions {
        topic: Some("/right/joint_states".into()),
        ..Default::default()
    };
    assert_eq!(
        hx::dmp::source::load_demo(two.to_str().unwrap(), &opt)
            .unwrap()
            .t
            .len(),
        30
    );
    // a rosbag2 directory split in two files is one demonstration, in split order
    let bagdir = dir.path().join("rec");
    std::fs::create_dir(&bagdir).unwrap();
    std::fs::write(
        bagdir.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n",
    )
    .unwrap();
    write_joint_bag(
        &bagdir.join("rec_1.mcap"),
        &["/allegroHand/joint_states"],
        20,
        40,
    );
    write_joint_bag(
        &bagdir.join("rec_0.mcap"),
        &["/allegroHand/joint_states"],
        0,
        20,
    );
    let files = hx::dmp::source::bag_files(&bagdir).unwrap();
    assert!(files[0].ends_with("rec_0.mcap") && files[1].ends_with("rec_1.mcap"));
    let dd = hx::dmp::source::load_demo(bagdir.to_str().unwrap(), &Default::default()).unwrap();
    assert_eq!(dd.t, d.t);
    for (a, b) in dd.poses.iter().zip(&d.poses) {
        assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
    }
    let out = hx()
        .arg("learn")
        .arg(&bagdir)
        .arg("-o")
        .arg(dir.path().join("d.dmp.json"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = hx().arg("inspect").arg(&bagdir).output().unwrap();
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter(|l| l.starts_with("file:"))
            .count(),
        2
    );
    // a directory that is not a bag, or a bag of another storage, is named
    let plain = dir.path().join("plain");
    std::fs::create_dir(&plain).unwrap();
    let e = hx::dmp::source::load_demo(plain.to_str().unwrap(), &Default::default()).unwrap_err();
    assert!(e.to_string().contains("metadata.yaml"), "{e}");
    std::fs::write(
        bagdir.join("metadata.yaml"),
        "  storage_identifier: sqlite3\n",
    )
    .unwrap();
    let e = hx::dmp::source::load_demo(bagdir.to_str().unwrap(), &Default::default()).unwrap_err();
    assert!(
        e.to_string().contains("sqlite3") && e.exit_code() == 2,
        "{e}"
    );
}
