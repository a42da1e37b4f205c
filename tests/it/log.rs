//! The MCAP log layer and `hx inspect`: round trips, ROS 2 bags, truncated and corrupted files.

use assert_cmd::Command;
use hx::log::msg::{self, Fingertips, FrameTransform, FrameTransforms, Pose};
use hx::log::{LogReader, LogWriter, RunInfo};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use std::collections::BTreeMap;
use std::path::Path;

fn run_info() -> RunInfo {
    let mut info = RunInfo::new("hx sim --object obj2 --seed 7");
    info.seed = Some(7);
    info.inputs
        .insert("object".into(), "data/objects/obj2.json".into());
    info.extra.insert("method".into(), "exploration".into());
    info
}

fn write_sample(path: &Path, n: usize) {
    let mut w = LogWriter::create_json(path, &run_info()).unwrap();
    let pose = w.channel::<Pose>(msg::OBJECT_TRUE).unwrap();
    let tips = w.channel::<Fingertips>(msg::TIPS).unwrap();
    let tf = w.channel::<FrameTransforms>(msg::TF).unwrap();
    for i in 0..n {
        let t = i as f64 * 1e-3;
        let iso = Isometry3::from_parts(
            Translation3::new(0.01 * t, 0.0, 0.1),
            UnitQuaternion::from_euler_angles(0.0, 0.0, t),
        );
        w.write(pose, t, &Pose::from_isometry(t, &iso)).unwrap();
        w.write(
            tips,
            t,
            &Fingertips {
                t,
                position: vec![[0.0, 0.01, 0.1]; 4],
                force: vec![[1.0, 0.0, 0.0]; 4],
                touch: vec![true; 4],
            },
        )
        .unwrap();
        if i % 10 == 0 {
            let fr = FrameTransforms {
                transforms: vec![FrameTransform::new(t, "world", "object", &iso)],
            };
            w.write(tf, t, &fr).unwrap();
        }
    }
    w.finish().unwrap();
}

#[test]
fn hx_log_round_trip_and_inspect() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("run.mcap");
    write_sample(&p, 250);
    let r = LogReader::open(&p).unwrap();
    assert_eq!(r.info().unwrap().unwrap(), run_info());
    let poses = r.read::<Pose>(msg::OBJECT_TRUE).unwrap();
    assert_eq!(poses.len(), 250);
    let (t, last) = &poses[249];
    assert!((t - 0.249).abs() < 1e-12);
    assert!((last.isometry().rotation.angle() - 0.249).abs() < 1e-12);
    let s = hx::inspect::summarise(&r);
    let counts: BTreeMap<_, _> = s
        .channels
        .iter()
        .map(|c| (c.topic.as_str(), c.messages))
        .collect();
    assert_eq!(counts[msg::OBJECT_TRUE], 250);
    assert_eq!(counts[msg::TIPS], 250);
    assert_eq!(counts[msg::TF], 25);
    assert_eq!(s.messages, 525);
    let tf = s.channels.iter().find(|c| c.topic == msg::TF).unwrap();
    assert_eq!(tf.schema_name, "foxglove.FrameTransforms");
    assert_eq!(tf.schema_encoding, "jsonschema");
    assert_eq!(tf.message_encoding, "json");
    assert!((s.duration_s - 0.249).abs() < 1e-9);
    assert!(s.library.starts_with("hx "));
    // no temporary file is left beside the log
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn same_content_gives_identical_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"));
    write_sample(&a, 300);
    write_sample(&b, 300);
    assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
}

#[test]
fn readers_name_missing_channels_and_wrong_schemas() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("run.mcap");
    write_sample(&p, 5);
    let r = LogReader::open(&p).unwrap();
    let e = r.read::<Pose>(msg::OBJECT_MARKER).unwrap_err().to_string();
    assert!(
        e.contains("run.mcap") && e.contains("/object/marker"),
        "{e}"
    );
    let e = r.read::<Pose>(msg::TIPS).unwrap_err().to_string();
    assert!(e.contains("hx.Pose") && e.contains("hx.Fingertips"), "{e}");
}

#[test]
fn dropped_writer_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("run.mcap");
    {
        let mut w = LogWriter::create_json(&p, &run_info()).unwrap();
        let c = w.channel::<Pose>("/x").unwrap();
        w.write(c, 0.0, &Pose::from_isometry(0.0, &Isometry3::identity()))
            .unwrap();
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn truncated_at_any_offset_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("run.mcap");
    write_sample(&p, 40);
    let bytes = std::fs::read(&p).unwrap();
    for cut in 0..bytes.len() {
        let r = LogReader::from_bytes(Path::new("cut.mcap"), bytes[..cut].to_vec());
        let e = r
            .err()
            .unwrap_or_else(|| panic!("truncated at {cut} of {} read as valid", bytes.len()));
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().starts_with("cut.mcap: "));
    }
}

#[test]
fn corrupted_bytes_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("run.mcap");
    write_sample(&p, 40);
    let bytes = std::fs::read(&p).unwrap();
    for i in (8..bytes.len() - 8).step_by(7) {
        let mut b = bytes.clone();
        b[i] ^= 0x5a;
        if let Ok(r) = LogReader::from_bytes(Path::new("bad.mcap"), b) {
            let _ = r.read::<Pose>(msg::OBJECT_TRUE);
            let _ = r.read::<Fingertips>(msg::TIPS);
        }
    }
}

/// sensor_msgs/msg/JointState with its std_msgs/Header, as ROS 2 serialises it (CDR, little endian).
#[derive(serde::Serialize)]
struct Time {
    sec: i32,
    nanosec: u32,
}
#[derive(serde::Serialize)]
struct Header {
    stamp: Time,
    frame_id: String,
}
#[derive(serde::Serialize)]
struct JointState {
    header: Header,
    name: Vec<String>,
    position: Vec<f64>,
    velocity: Vec<f64>,
    effort: Vec<f64>,
}

const JOINT_STATE_MSG: &str = "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

fn write_rosbag(path: &Path, n: u32) {
    write_rosbag_with(path, n, true)
}

fn write_rosbag_with(path: &Path, n: u32, summary: bool) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new()
        .emit_statistics(summary)
        .emit_summary_records(summary)
        .emit_message_indexes(summary)
        .emit_chunk_indexes(summary)
        .emit_summary_offsets(summary)
        .profile("ros2")
        .library("rosbag2 (test)")
        .create(f)
        .unwrap();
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
            &BTreeMap::new(),
        )
        .unwrap();
    for i in 0..n {
        let msg = JointState {
            header: Header {
                stamp: Time {
                    sec: 1_700_000_000 + (i / 100) as i32,
                    nanosec: (i % 100) * 10_000_000,
                },
                frame_id: String::new(),
            },
            name: (0..16).map(|j| format!("joint_{j}.0")).collect(),
            position: vec![0.1 * i as f64; 16],
            velocity: vec![0.0; 16],
            effort: vec![0.0; 16],
        };
        let data = cdr::serialize::<_, _, cdr::CdrLe>(&msg, cdr::Infinite).unwrap();
        let t = 1_700_000_000_000_000_000u64 + i as u64 * 10_000_000;
        crate::common::write_at(&mut w, ch, i, t, &data);
    }
    w.finish().unwrap();
}

#[test]
fn inspect_reads_ros2_bags() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bag.mcap");
    write_rosbag(&p, 300);
    let s = hx::inspect::inspect(&p).unwrap();
    assert_eq!(s.profile, "ros2");
    assert_eq!(s.channels.len(), 1);
    let c = &s.channels[0];
    assert_eq!(c.topic, "/allegroHand_0/joint_states");
    assert_eq!(c.message_encoding, "cdr");
    assert_eq!(c.schema_name, "sensor_msgs/msg/JointState");
    assert_eq!(c.schema_encoding, "ros2msg");
    assert_eq!(c.messages, 300);
    assert!((s.duration_s - 2.99).abs() < 1e-9);
    // hx's typed reader refuses a CDR channel of another type with a clear message
    let r = LogReader::open(&p).unwrap();
    let e = r
        .read::<Pose>("/allegroHand_0/joint_states")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bag.mcap")
            && e.contains("schema geometry_msgs/msg/PoseStamped")
            && e.contains("sensor_msgs/msg/JointState"),
        "{e}"
    );
}

#[test]
fn files_without_a_summary_are_scanned() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (
        dir.path().join("with.mcap"),
        dir.path().join("without.mcap"),
    );
    write_rosbag_with(&a, 120, true);
    write_rosbag_with(&b, 120, false);
    let (sa, sb) = (
        hx::inspect::inspect(&a).unwrap(),
        hx::inspect::inspect(&b).unwrap(),
    );
    assert_eq!(sa.channels, sb.channels);
    assert_eq!(
        (sa.start_ns, sa.end_ns, sa.messages),
        (sb.start_ns, sb.end_ns, sb.messages)
    );
    assert_eq!(sb.messages, 120);
}

#[test]
fn cli_inspect_text_json_and_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let hx_log = dir.path().join("run.mcap");
    let bag = dir.path().join("bag.mcap");
    write_sample(&hx_log, 20);
    write_rosbag(&bag, 10);
    let out = Command::cargo_bin("hx")
        .unwrap()
        .args(["inspect", "--json"])
        .arg(&hx_log)
        .arg(&bag)
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v[0]["messages"], 42);
    assert_eq!(v[1]["profile"], "ros2");
    assert_eq!(v[1]["channels"][0]["messages"], 10);

    let out = Command::cargo_bin("hx")
        .unwrap()
        .arg("inspect")
        .arg(&bag)
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("sensor_msgs/msg/JointState") && text.contains("profile:  ros2"),
        "{text}"
    );

    let bytes = std::fs::read(&hx_log).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let out = Command::cargo_bin("hx")
        .unwrap()
        .arg("inspect")
        .arg(&cut)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("cut.mcap"), "{err}");

    let out = Command::cargo_bin("hx")
        .unwrap()
        .args(["inspect", "/nonexistent/x.mcap"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = Command::cargo_bin("hx")
        .unwrap()
        .args(["inspect"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "missing argument is bad usage");
}
