//! Bad input never crashes hx and corruption is never read as data (issue #19): corrupted MCAP logs built
//! here from valid ones, deep XML, oversized and non-regular inputs, non-finite models and tasks, signals.

use assert_cmd::Command;
use hx::eval::{RunData, RunLabel};
use hx::log::LogReader;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};

const MAGIC_LEN: usize = 8;

/// A run of `n` desired/marker samples at 100 Hz and 4 fingertips at 1 kHz.
fn run_data(n: usize) -> RunData {
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let desired: Vec<Isometry3<f64>> = t
        .iter()
        .map(|&tk| {
            Isometry3::from_parts(
                Translation3::new(0.1 + 0.01 * tk, 0.0, 0.05),
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.05 * tk),
            )
        })
        .collect();
    let actual = desired
        .iter()
        .map(|d| {
            let mut a = *d;
            a.translation.vector.y += 0.004;
            a
        })
        .collect();
    let tip_t: Vec<f64> = (0..n * 10).map(|k| k as f64 * 0.001).collect();
    let tip_forces = tip_t
        .iter()
        .map(|_| vec![Vector3::new(0.0, 0.0, 1.0); 4])
        .collect();
    RunData {
        label: RunLabel {
            source: "run.mcap".into(),
            object: "obj1".into(),
            task: "task1".into(),
            method: "exploration".into(),
            seed: Some(1),
            failed: false,
            failure_reason: None,
        },
        t,
        desired,
        actual,
        tip_t,
        tip_forces,
    }
}

/// Rewrites the valid MCAP `src` into `dst` with `compression` and `chunk_size`, keeping messages and
/// metadata (for uncompressed chunks and many chunks to corrupt).
fn rewrite(src: &Path, dst: &Path, compression: Option<mcap::Compression>, chunk_size: u64) {
    let bytes = std::fs::read(src).unwrap();
    let r = LogReader::open(src).unwrap();
    let f = std::io::BufWriter::new(std::fs::File::create(dst).unwrap());
    let mut w = mcap::WriteOptions::new()
        .compression(compression)
        .chunk_size(Some(chunk_size))
        .profile(r.profile.clone())
        .create(f)
        .unwrap();
    for (name, map) in &r.metadata {
        w.write_metadata(&mcap::records::Metadata {
            name: name.clone(),
            metadata: map.clone(),
        })
        .unwrap();
    }
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        w.write(&m.unwrap()).unwrap();
    }
    w.finish().unwrap();
}

/// Top-level records `(offset, opcode, body length)` of a valid file.
fn records(b: &[u8]) -> Vec<(usize, u8, usize)> {
    let mut out = Vec::new();
    let mut pos = MAGIC_LEN;
    while pos + 9 <= b.len() - MAGIC_LEN {
        let len = u64::from_le_bytes(b[pos + 1..pos + 9].try_into().unwrap()) as usize;
        out.push((pos, b[pos], len));
        pos += 9 + len;
    }
    out
}

/// Offset of the records inside the chunk record at `at` (uncompressed chunks).
fn chunk_records_start(b: &[u8], at: usize) -> usize {
    let body = at + 9;
    let clen = u32::from_le_bytes(b[body + 28..body + 32].try_into().unwrap()) as usize;
    body + 32 + clen + 8
}

/// Zeroes every CRC of a file (chunk CRCs, data section, summary): "not available" in the MCAP spec, so
/// the bounds of the reader itself are what a test exercises.
fn zero_crcs(b: &mut [u8]) {
    for (at, op, len) in records(b) {
        match op {
            0x06 => b[at + 9 + 24..at + 9 + 28].fill(0),
            0x0F => b[at + 9..at + 13].fill(0),
            0x02 => b[at + 9 + 16..at + 9 + len].fill(0),
            _ => {}
        }
    }
}

/// Records inside an uncompressed chunk: `(offset, opcode, body length)`.
fn chunk_inner(b: &[u8], at: usize, len: usize) -> Vec<(usize, u8, usize)> {
    let end = at + 9 + len;
    let mut pos = chunk_records_start(b, at);
    let mut out = Vec::new();
    while pos + 9 <= end {
        let l = u64::from_le_bytes(b[pos + 1..pos + 9].try_into().unwrap()) as usize;
        out.push((pos, b[pos], l));
        pos += 9 + l;
    }
    out
}

fn hx(args: &[&str], files: &[&Path]) -> std::process::Output {
    let mut c = Command::cargo_bin("hx").unwrap();
    c.args(args);
    for f in files {
        c.arg(f);
    }
    c.timeout(std::time::Duration::from_secs(120));
    c.output().unwrap()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The file is refused by every MCAP reader of the CLI with exit 2 (evaluate: non-zero, naming the file),
/// the message naming the file and a byte offset.
fn refused_by_every_reader(p: &Path, dir: &Path) {
    let name = p.file_name().unwrap().to_str().unwrap();
    let model = dir.join("m.dmp.json");
    let cases: Vec<(Vec<&str>, Vec<&Path>)> = vec![
        (vec!["inspect"], vec![p]),
        (vec!["learn", "-o", model.to_str().unwrap()], vec![p]),
        (vec!["explore", "--log"], vec![p]),
    ];
    for (args, files) in cases {
        let o = hx(&args, &files);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(name) && e.contains("at byte"), "{args:?}: {e}");
        assert_eq!(e.lines().count(), 1, "{args:?}: {e}");
    }
    assert!(!model.exists());
    let out = dir.join("results");
    let o = hx(&["evaluate", "--out", out.to_str().unwrap()], &[p]);
    let e = stderr(&o);
    assert!(matches!(o.status.code(), Some(1 | 2)), "evaluate: {e}");
    assert!(e.contains(name) && e.contains("at byte"), "evaluate: {e}");
    let err = hx::eval::read_run(p).unwrap_err();
    assert_eq!(err.exit_code(), 2);
}

fn run_log(dir: &Path) -> PathBuf {
    let p = dir.join("run.mcap");
    hx::eval::write_run_log(&p, &run_data(100)).unwrap();
    p
}

#[test]
fn message_index_length_of_2_pow_64_minus_1_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = std::fs::read(run_log(dir.path())).unwrap();
    let (at, _, _) = records(&b).into_iter().find(|r| r.1 == 0x07).unwrap();
    b[at + 1..at + 9].copy_from_slice(&u64::MAX.to_le_bytes());
    let p = dir.path().join("msgindex.mcap");
    std::fs::write(&p, &b).unwrap();
    refused_by_every_reader(&p, dir.path());
}

#[test]
fn bit_flips_inside_a_zstd_chunk_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read(run_log(dir.path())).unwrap();
    let (at, _, len) = records(&good).into_iter().find(|r| r.1 == 0x06).unwrap();
    let start = chunk_records_start(&good, at);
    let end = at + 9 + len;
    assert!(end - start > 100, "a compressed chunk");
    let p = dir.path().join("flip.mcap");
    // Every 97th byte of the compressed data, each of its 8 bits.
    for k in (start..end).step_by(97) {
        for bit in 0..8 {
            let mut b = good.clone();
            b[k] ^= 1 << bit;
            std::fs::write(&p, &b).unwrap();
            let e = hx::eval::read_run(&p).expect_err("a flipped bit is an error");
            assert!(e.to_string().contains("at byte"), "{e}");
        }
    }
    // The CLI too, with every CRC zeroed: the decompressor's own bound (a flip in the zstd frame's magic).
    let mut b = good.clone();
    b[start] ^= 0x10;
    zero_crcs(&mut b);
    std::fs::write(&p, &b).unwrap();
    let o = hx(&["inspect"], &[&p]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn string_lengths_of_0xffffffff_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("demo.mcap");
    // A demonstration (for learn) with a few small uncompressed chunks.
    let demo = hx::dmp::Task::resolve("task1").unwrap().sample(100.0);
    write_demo_log(&src, &demo);
    let plain = dir.path().join("plain.mcap");
    rewrite(&src, &plain, None, 4096);
    let good = std::fs::read(&plain).unwrap();
    let recs = records(&good);
    // (what, offset of the u32 length) for schema name, channel topic, metadata name.
    let mut targets: Vec<(&str, usize)> = Vec::new();
    let (c_at, _, c_len) = *recs.iter().find(|r| r.1 == 0x06).unwrap();
    for (at, op, _) in chunk_inner(&good, c_at, c_len) {
        match op {
            0x03 => targets.push(("chunk schema name", at + 9 + 2)),
            0x04 => targets.push(("chunk channel topic", at + 9 + 4)),
            _ => {}
        }
    }
    for &(at, op, _) in &recs {
        match op {
            0x03 => targets.push(("summary schema name", at + 9 + 2)),
            0x04 => targets.push(("summary channel topic", at + 9 + 4)),
            0x0C => targets.push(("metadata name", at + 9)),
            _ => {}
        }
    }
    let kinds: std::collections::BTreeSet<&str> = targets.iter().map(|t| t.0).collect();
    assert_eq!(kinds.len(), 5, "{targets:?}");
    for (what, off) in targets {
        let mut b = good.clone();
        b[off..off + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        zero_crcs(&mut b);
        let p = dir.path().join(format!("{}.mcap", what.replace(' ', "_")));
        std::fs::write(&p, &b).unwrap();
        refused_by_every_reader(&p, dir.path());
    }
}

/// Writes a demonstration log (`/frame/virtual`, hx.Pose) as `hx record` does.
fn write_demo_log(p: &Path, demo: &hx::dmp::Demo) {
    let mut w = hx::log::LogWriter::create_json(p, &hx::log::RunInfo::new("test demo")).unwrap();
    let ch = w
        .channel::<hx::log::msg::Pose>(hx::dmp::source::FRAME_TOPIC)
        .unwrap();
    for (k, &t) in demo.t.iter().enumerate() {
        w.write(ch, t, &hx::log::msg::Pose::from_isometry(t, &demo.poses[k]))
            .unwrap();
    }
    w.finish().unwrap();
}

#[test]
fn a_changed_digit_in_an_uncompressed_chunk_is_an_error_for_learn() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("demo.mcap");
    let demo = hx::dmp::Task::resolve("task1").unwrap().sample(100.0);
    write_demo_log(&src, &demo);
    let plain = dir.path().join("plain.mcap");
    rewrite(&src, &plain, None, 1 << 20);
    let model = dir.path().join("m.dmp.json");
    let o = hx(&["learn", "-o", model.to_str().unwrap()], &[&plain]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut b = std::fs::read(&plain).unwrap();
    let (at, _, len) = records(&b).into_iter().find(|r| r.1 == 0x06).unwrap();
    let (m_at, _, m_len) = chunk_inner(&b, at, len)
        .into_iter()
        .filter(|r| r.1 == 0x05)
        .nth(10)
        .unwrap();
    let digit = (m_at + 9..m_at + 9 + m_len)
        .find(|&k| b[k].is_ascii_digit() && b[k - 1] == b'.')
        .unwrap();
    b[digit] = if b[digit] == b'9' { b'1' } else { b[digit] + 1 };
    let p = dir.path().join("digit.mcap");
    let model2 = dir.path().join("m2.dmp.json");
    // The data section CRC sees it; with that CRC zeroed ("not available"), the chunk's CRC.
    for (zero_data_crc, says) in [
        (false, "data section CRC mismatch"),
        (true, "chunk CRC mismatch"),
    ] {
        if zero_data_crc {
            let (d_at, _, _) = records(&b).into_iter().find(|r| r.1 == 0x0F).unwrap();
            b[d_at + 9..d_at + 13].fill(0);
        }
        std::fs::write(&p, &b).unwrap();
        let o = hx(&["learn", "-o", model2.to_str().unwrap()], &[&p]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(says) && e.contains("digit.mcap"), "{e}");
        assert!(!model2.exists());
    }
}

#[test]
fn a_chunk_whose_opcode_is_zero_is_an_error_not_a_partial_score() {
    let dir = tempfile::tempdir().unwrap();
    let src = run_log(dir.path());
    let many = dir.path().join("many.mcap");
    rewrite(&src, &many, Some(mcap::Compression::Zstd), 8 << 10);
    assert!(hx::eval::read_run(&many).is_ok());
    let good = std::fs::read(&many).unwrap();
    let chunks: Vec<_> = records(&good).into_iter().filter(|r| r.1 == 0x06).collect();
    assert!(chunks.len() >= 3, "{} chunks", chunks.len());
    for zero_crc in [false, true] {
        let mut b = good.clone();
        b[chunks[chunks.len() / 2].0] = 0x00;
        if zero_crc {
            zero_crcs(&mut b);
        }
        let p = dir.path().join("zeroed.mcap");
        std::fs::write(&p, &b).unwrap();
        let e = hx::eval::read_run(&p).unwrap_err().to_string();
        assert!(e.contains("opcode 0x00"), "{e}");
        refused_by_every_reader(&p, dir.path());
    }
}

/// A rosbag2 MCAP with Allegro joint states on a channel of `schema` and `encoding`.
fn write_rosbag(path: &Path, schema: &str, encoding: &str) {
    use hx::dmp::ros;
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new().profile("ros2").create(f).unwrap();
    let s = w.add_schema(schema, "ros2msg", b"").unwrap();
    let ch = w
        .add_channel(
            s,
            hx::dmp::source::ROS_JOINT_STATES_TOPIC,
            encoding,
            &Default::default(),
        )
        .unwrap();
    for i in 0..300u32 {
        let m = ros::JointState {
            name: ros::allegro_joint_names()
                .into_iter()
                .map(ros::RosString)
                .collect(),
            position: (0..16).map(|j| 0.2 + 0.001 * (i + j) as f64).collect(),
            ..Default::default()
        };
        let data = ros::encode(&m).unwrap();
        let t = 1_000_000_000u64 + u64::from(i) * 10_000_000;
        crate::common::write_at(&mut w, ch, i, t, &data);
    }
    w.finish().unwrap();
}

#[test]
fn rosbag_channels_are_matched_by_schema_name_and_encoding() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.dmp.json");
    let ok = dir.path().join("ok.mcap");
    write_rosbag(&ok, "sensor_msgs/msg/JointState", "cdr");
    let o = hx(&["learn", "-o", model.to_str().unwrap()], &[&ok]);
    assert!(o.status.success(), "{}", stderr(&o));
    for (schema, enc) in [
        ("sensor_msgs/msg/JointStatex", "cdr"),
        ("sensor_msgs/msg/JointState", "json"),
    ] {
        let p = dir.path().join("bad.mcap");
        write_rosbag(&p, schema, enc);
        let m = dir.path().join("bad.dmp.json");
        let o = hx(&["learn", "-o", m.to_str().unwrap()], &[&p]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{schema} {enc}: {e}");
        assert!(
            e.contains("bad.mcap") && e.contains(schema) && e.contains(enc),
            "{e}"
        );
        assert!(!m.exists());
    }
}

#[test]
fn summary_and_data_crcs_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read(run_log(dir.path())).unwrap();
    let recs = records(&good);
    let p = dir.path().join("crc.mcap");
    // A byte of the summary's statistics (its channel count) changed: the summary CRC.
    let (s_at, _, _) = *recs.iter().find(|r| r.1 == 0x0B).unwrap();
    let mut b = good.clone();
    b[s_at + 9 + 10] ^= 1;
    std::fs::write(&p, &b).unwrap();
    let e = LogReader::open(&p).err().unwrap().to_string();
    assert!(e.contains("summary CRC mismatch"), "{e}");
    // The metadata record's value changed: the data section CRC.
    let (m_at, _, m_len) = *recs.iter().find(|r| r.1 == 0x0C).unwrap();
    let mut b = good.clone();
    let k = (m_at + 9..m_at + 9 + m_len)
        .rev()
        .find(|&k| b[k].is_ascii_lowercase())
        .unwrap();
    b[k] = if b[k] == b'a' { b'b' } else { b'a' };
    std::fs::write(&p, &b).unwrap();
    let e = LogReader::open(&p).err().unwrap().to_string();
    assert!(e.contains("data section CRC mismatch"), "{e}");
    // With the CRCs zeroed, the summary's statistics must still agree with the chunks.
    let mut b = good.clone();
    zero_crcs(&mut b);
    std::fs::write(&p, &b).unwrap();
    assert!(LogReader::open(&p).is_ok());
    let mc = s_at + 9;
    let n = u64::from_le_bytes(b[mc..mc + 8].try_into().unwrap());
    b[mc..mc + 8].copy_from_slice(&(n + 1).to_le_bytes());
    std::fs::write(&p, &b).unwrap();
    let e = LogReader::open(&p).err().unwrap().to_string();
    assert!(e.contains("statistics"), "{e}");
}

#[test]
fn deeply_nested_urdf_is_refused_not_a_stack_overflow() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("deep.urdf");
    let n = 20_000;
    let text = format!(
        "<robot name=\"r\">{}{}</robot>",
        "<link name=\"a\">".repeat(n),
        "</link>".repeat(n)
    );
    std::fs::write(&p, text).unwrap();
    let o = hx(&["hand", "--urdf", p.to_str().unwrap(), "info"], &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("deep.urdf") && e.contains("nested"), "{e}");
    assert_eq!(
        hx::hand::tree::xml_depth("<a><b/><c x='>'><d></d></c></a>"),
        3
    );
    assert_eq!(hx::hand::tree::xml_depth("<?xml?><!-- <a><a> --><r/>"), 1);
}

/// A learned model (task1, default options) as JSON, for mutating.
fn model_json(dir: &Path) -> (PathBuf, serde_json::Value) {
    let p = dir.join("task1.dmp.json");
    let o = hx(&["learn", "task:task1", "-o", p.to_str().unwrap()], &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    (p, v)
}

fn write_json(p: &Path, v: &serde_json::Value) {
    std::fs::write(p, serde_json::to_vec(v).unwrap()).unwrap();
}

#[test]
fn models_out_of_range_are_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let (_, good) = model_json(dir.path());
    let traj = dir.path().join("traj.json");
    for (field, value, names) in [
        (
            "/constants/alpha_s",
            serde_json::json!(1000.0),
            "constants.alpha_s",
        ),
        (
            "/constants/alpha_z",
            serde_json::json!(1e308),
            "constants.alpha_z",
        ),
        (
            "/constants/beta_z",
            serde_json::json!(0.0),
            "constants.beta_z",
        ),
        ("/duration", serde_json::json!(1e308), "`duration`"),
        ("/weights/0/3", serde_json::json!(1e300), "weights[0][3]"),
        ("/basis", serde_json::json!(100000), "`basis`"),
    ] {
        let mut v = good.clone();
        *v.pointer_mut(field).unwrap() = value;
        let p = dir.path().join("bad.dmp.json");
        write_json(&p, &v);
        let o = hx(&["reproduce", "-o", traj.to_str().unwrap()], &[&p]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{field}: {e}");
        assert!(
            e.contains("bad.dmp.json") && e.contains(names),
            "{field}: {e}"
        );
        assert!(!e.contains("--rate"), "{field}: {e}");
        assert!(!traj.exists());
    }
}

#[test]
fn durations_rates_and_basis_counts_are_capped_before_work() {
    let dir = tempfile::tempdir().unwrap();
    let (model, _) = model_json(dir.path());
    let traj = dir.path().join("traj.json");
    let t0 = std::time::Instant::now();
    let o = hx(
        &[
            "reproduce",
            "--duration",
            "1e12",
            "--rate",
            "1e-9",
            "-o",
            traj.to_str().unwrap(),
        ],
        &[&model],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("--duration"), "{e}");
    for basis in ["100000", "10000000"] {
        let m = dir.path().join("b.dmp.json");
        let o = hx(
            &[
                "learn",
                "task:task1",
                "--basis",
                basis,
                "-o",
                m.to_str().unwrap(),
            ],
            &[],
        );
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains("basis"), "{e}");
        assert!(!m.exists());
    }
    let log = dir.path().join("run.mcap");
    let o = hx(
        &[
            "manipulate",
            "--dmp",
            model.to_str().unwrap(),
            "--object",
            "obj1",
            "--baseline",
            "vsf",
            "--duration",
            "1e9",
            "-o",
            log.to_str().unwrap(),
        ],
        &[],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("--duration"), "{e}");
    assert!(!log.exists());
    assert!(no_temp_files(dir.path()));
    assert!(t0.elapsed().as_secs() < 60, "{:?}", t0.elapsed());
}

fn no_temp_files(dir: &Path) -> bool {
    std::fs::read_dir(dir)
        .unwrap()
        .all(|e| !e.unwrap().file_name().to_string_lossy().starts_with(".hx-"))
}

#[test]
fn task_keyframes_out_of_range_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut v: serde_json::Value =
        serde_json::from_slice(&std::fs::read("data/tasks/task1.json").unwrap()).unwrap();
    *v.pointer_mut("/keyframes/1/position/0").unwrap() = serde_json::json!(1e308);
    let p = dir.path().join("far.json");
    write_json(&p, &v);
    let m = dir.path().join("m.dmp.json");
    let o = hx(
        &["learn", p.to_str().unwrap(), "-o", m.to_str().unwrap()],
        &[],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("far.json") && e.contains("keyframes[1].position"),
        "{e}"
    );
    assert!(!m.exists());
}

#[cfg(unix)]
#[test]
fn oversized_device_and_directory_inputs_exit_2_with_one_os_error() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.json");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(10 << 30)
        .unwrap();
    let d = dir.path().to_str().unwrap().to_string();
    let zero_mcap = dir.path().join("zero.mcap");
    std::os::unix::fs::symlink("/dev/zero", &zero_mcap).unwrap();
    let m = dir.path().join("m.dmp.json");
    let ms = m.to_str().unwrap();
    let cases: Vec<Vec<&str>> = vec![
        vec!["gfo", big.to_str().unwrap()],
        vec!["gfo", "/dev/zero"],
        vec!["inspect", "/dev/zero"],
        vec!["evaluate", "--out", &d, "/dev/zero"],
        vec!["learn", zero_mcap.to_str().unwrap(), "-o", ms],
        vec!["hand", "--urdf", "/dev/zero", "info"],
        vec!["hand", "--config", "/dev/zero", "info"],
        vec!["gfo", &d],
        vec!["inspect", &d],
    ];
    for args in cases {
        let o = hx(&args, &[]);
        let e = stderr(&o);
        let code = o.status.code();
        if args[0] == "evaluate" {
            assert!(matches!(code, Some(1 | 2)), "{args:?}: {e}");
        } else {
            assert_eq!(code, Some(2), "{args:?}: {e}");
        }
        assert!(
            e.contains("too large") || e.contains("no MCAP magic") || e.contains("directory"),
            "{args:?}: {e}"
        );
        assert!(e.matches("os error").count() <= 1, "{args:?}: {e}");
    }
}

#[test]
fn urdf_joints_need_limits_and_finite_dynamics() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = |joint_inner: &str| {
        format!(
            r#"<robot name="r"><link name="a"/><link name="b"/>
<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{joint_inner}</joint></robot>"#
        )
    };
    let ok = r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#;
    for (inner, field) in [
        ("", "limit"),
        (
            r#"<limit lower="-1" upper="1" effort="inf" velocity="1"/>"#,
            "limit.effort",
        ),
        (
            r#"<limit lower="-1" upper="1" effort="1" velocity="infinity"/>"#,
            "limit.velocity",
        ),
        (
            &format!(r#"{ok}<dynamics damping="0" friction="inf"/>"#),
            "dynamics.friction",
        ),
    ] {
        let p = dir.path().join("j.urdf");
        std::fs::write(&p, urdf(inner)).unwrap();
        let o = hx(&["hand", "--urdf", p.to_str().unwrap(), "info"], &[]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{inner}: {e}");
        assert!(e.contains("j.urdf") && e.contains(field), "{inner}: {e}");
    }
    let p = dir.path().join("ok.urdf");
    std::fs::write(&p, urdf(ok)).unwrap();
    let o = hx(&["hand", "--urdf", p.to_str().unwrap(), "info"], &[]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn gfo_normal_that_overflows_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut v: serde_json::Value =
        serde_json::from_slice(&std::fs::read("data/gfo/box4.json").unwrap()).unwrap();
    *v.pointer_mut("/contacts/0/n").unwrap() = serde_json::json!([1e308, 1e308, 0]);
    let p = dir.path().join("huge-normal.json");
    write_json(&p, &v);
    let o = hx(&["gfo", p.to_str().unwrap()], &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("huge-normal.json") && e.contains("contacts[0].n"),
        "{e}"
    );
}

#[test]
fn control_characters_in_input_are_escaped_in_the_error_line() {
    let dir = tempfile::tempdir().unwrap();
    let (_, mut v) = model_json(dir.path());
    v["encoding"] = serde_json::json!("\u{1b}[2J\nquaternion");
    let p = dir.path().join("ctl.dmp.json");
    write_json(&p, &v);
    let o = hx(&["reproduce"], &[&p]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(!e.contains('\u{1b}') && e.contains("\\u{1b}"), "{e:?}");
    assert_eq!(e.trim_end().lines().count(), 1, "{e:?}");
}

/// JSON objects may be written as arrays of their field values in declaration order (serde's struct
/// form; docs/formats.md): the values are validated as usual, a wrong count is an error.
#[test]
fn json_objects_as_arrays_are_the_documented_positional_form() {
    let dir = tempfile::tempdir().unwrap();
    let (model, _) = model_json(dir.path());
    let run = |text: &str| {
        let g = dir.path().join("goal.json");
        std::fs::write(&g, text).unwrap();
        hx(&["reproduce", "--goal", g.to_str().unwrap()], &[&model])
    };
    let object = run(r#"{"position":[0.01,0,0.1],"quaternion":[0,0,0,1]}"#);
    let array = run(r#"[[0.01,0,0.1],[0,0,0,1],null]"#);
    assert!(object.status.success() && array.status.success());
    assert_eq!(object.stdout, array.stdout);
    let short = run(r#"[[0.01,0,0.1]]"#);
    assert_eq!(short.status.code(), Some(2), "{}", stderr(&short));
    let nan = run(r#"[[1e999,0,0.1],[0,0,0,1],null]"#);
    assert_eq!(nan.status.code(), Some(2), "{}", stderr(&nan));
}

#[cfg(unix)]
#[test]
fn sigterm_and_sigint_leave_no_temp_file_and_no_output() {
    for sig in ["-TERM", "-INT"] {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("x.mcap");
        let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("hx"))
            .args(["sim", "--seconds", "30", "--log"])
            .arg(&log)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // Wait until the log's temporary file exists (the run is under way), at most 20 s.
        let t0 = std::time::Instant::now();
        while no_temp_files(dir.path()) && t0.elapsed().as_secs() < 20 {
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        assert!(!no_temp_files(dir.path()), "the run never started its log");
        std::thread::sleep(std::time::Duration::from_millis(500));
        let k = std::process::Command::new("kill")
            .arg(sig)
            .arg(child.id().to_string())
            .status()
            .unwrap();
        assert!(k.success());
        let status = child.wait().unwrap();
        let code = if sig == "-TERM" { 143 } else { 130 };
        assert_eq!(status.code(), Some(code), "{sig}: {status:?}");
        assert!(no_temp_files(dir.path()), "{sig}: temp file left");
        assert!(!log.exists(), "{sig}: output written");
    }
}

#[test]
fn an_object_with_a_thousand_hull_points_is_refused_at_once() {
    // a hull of 1,000 points on a 3 cm sphere: once simulated for more than 60 s, now refused before any work
    let dir = tempfile::tempdir().unwrap();
    let mut v: serde_json::Value = serde_json::from_slice(
        &std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("data/objects/obj1.json"))
            .unwrap(),
    )
    .unwrap();
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let points: Vec<[f64; 3]> = (0..1000)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / 1000.0;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            [0.03 * r * a.cos(), 0.03 * r * a.sin(), 0.03 * z]
        })
        .collect();
    v["parts"] = serde_json::json!([{ "type": "hull", "points": points }]);
    v.as_object_mut().unwrap().remove("grasp_points");
    let p = dir.path().join("ball.json");
    write_json(&p, &v);
    let log = dir.path().join("sim.mcap");
    let t0 = std::time::Instant::now();
    let o = hx(
        &[
            "sim",
            "--object",
            p.to_str().unwrap(),
            "--seconds",
            "1",
            "--log",
            log.to_str().unwrap(),
        ],
        &[],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("ball.json") && e.contains("hull points"), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(!log.exists());
    assert!(t0.elapsed().as_secs() < 20, "{:?}", t0.elapsed());
}

#[test]
fn manipulate_refuses_a_model_out_of_range_before_running() {
    // a model with alpha_s = 1000 once made `hx manipulate` run for over 30 s on a 0.5 s task
    let dir = tempfile::tempdir().unwrap();
    let (_, good) = model_json(dir.path());
    let mut v = good.clone();
    *v.pointer_mut("/constants/alpha_s").unwrap() = serde_json::json!(1000.0);
    let p = dir.path().join("fast.dmp.json");
    write_json(&p, &v);
    let log = dir.path().join("run.mcap");
    let t0 = std::time::Instant::now();
    let o = hx(
        &[
            "manipulate",
            "--dmp",
            p.to_str().unwrap(),
            "--object",
            "obj1",
            "--baseline",
            "vsf",
            "-o",
            log.to_str().unwrap(),
        ],
        &[],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("fast.dmp.json") && e.contains("alpha_s"), "{e}");
    assert!(!log.exists());
    assert!(no_temp_files(dir.path()));
    assert!(t0.elapsed().as_secs() < 20, "{:?}", t0.elapsed());
}

/// A version-2 run log whose CDR is bad but whose MCAP is sound: the error names the file, the channel and
/// what is wrong, never a panic.
#[test]
fn corrupted_cdr_messages_are_errors_naming_file_channel_and_field() {
    use hx::log::ros2::{Header, PoseStamped, RosPose, RosTipCommand};
    use hx::log::{LogWriter, Resolution, RunChannels, RunInfo, Topics};
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, marker: &dyn Fn(&mut LogWriter, hx::log::ChannelId)| {
        let p = dir.path().join(name);
        let mut info = RunInfo::new("test");
        for (k, v) in [
            ("object", "obj1"),
            ("task", "task2"),
            ("method", "baseline"),
            ("outcome", "success"),
        ] {
            info.extra.insert(k.into(), v.into());
        }
        let mut w = LogWriter::create(&p, &info).unwrap();
        let fingers = vec!["index".to_string()];
        let mut ch =
            RunChannels::new(&mut w, &fingers, Topics::default(), Resolution::Exact).unwrap();
        let ok = hx::log::msg::Pose::from_isometry(0.0, &nalgebra::Isometry3::identity());
        ch.pose(&mut w, hx::log::PoseTopic::Desired, &ok).unwrap();
        ch.tips(
            &mut w,
            &hx::log::msg::Fingertips {
                t: 0.0,
                position: vec![[0.0; 3]],
                force: vec![[0.0, 0.0, 1.0]],
                touch: vec![true],
            },
        )
        .unwrap();
        let m = w.ros_channel::<PoseStamped>("/object/marker").unwrap();
        marker(&mut w, m);
        w.finish().unwrap();
        p
    };
    // a message of another type on the channel: too short for a PoseStamped
    let short = write("short.mcap", &|w, m| {
        w.write_ros(m, 0.0, &RosTipCommand::default()).unwrap()
    });
    let e = hx::eval::read_run(&short).unwrap_err().to_string();
    assert!(
        e.contains("short.mcap")
            && e.contains("channel /object/marker message #0")
            && e.contains("geometry_msgs/msg/PoseStamped")
            && !e.contains('\n'),
        "{e}"
    );
    // a NaN position
    let nan = write("nan.mcap", &|w, m| {
        let p = PoseStamped {
            header: Header::new(0.0, "palm_link"),
            pose: RosPose::new(&[f64::NAN, 0.0, 0.0], &[0.0, 0.0, 0.0, 1.0]),
        };
        w.write_ros(m, 0.0, &p).unwrap()
    });
    let e = hx::eval::read_run(&nan).unwrap_err().to_string();
    assert!(
        e.contains("nan.mcap") && e.contains("channel /object/marker message #0 pose"),
        "{e}"
    );
    // the CLI: exit non-zero, no panic
    for p in [&short, &nan] {
        let o = hx(&["evaluate", "--out"], &[&dir.path().join("ev"), p]);
        assert!(
            matches!(o.status.code(), Some(1) | Some(2)),
            "{}",
            stderr(&o)
        );
        assert!(!stderr(&o).contains("panicked"));
    }
}
