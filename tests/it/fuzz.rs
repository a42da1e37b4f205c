//! Mutation fuzz of every reader through the hx binary (stable Rust, no cargo-fuzz).
//!
//! Seeds: data/ (GFO problems, tasks, hand URDF and config, objects), demos/task1.mcap, and fresh small hx
//! outputs (a demonstration log, a run log, a rosbag2, a learned model). Mutations, from proptest's seeded
//! ChaCha generator (deterministic per `HX_FUZZ_SEED`, default 0): structural JSON mutations (a node
//! replaced by an extreme number, a wrong type, an empty or deep container, an object turned into an
//! array, a key removed), truncations, bit flips, MCAP record-length, string-length and opcode fields,
//! deep XML and non-finite XML attributes. Each mutant runs in the hx binary with a wall-clock timeout
//! and, on Linux, a 4 GiB address-space cap (`ulimit -v`).
//!
//! Fails on exit 101 (panic), 134 (abort), any other death by signal, a timeout, exit 0 on an MCAP mutant
//! (every byte of an hx-written MCAP is covered by a CRC or checked structure), and exit 0 with a
//! non-finite number in a written model or trajectory. Budget: `HX_FUZZ_SECONDS` (default 60; `make fuzz`
//! runs 600). Failing mutants are kept in `HX_FUZZ_KEEP` (default: target/fuzz-failures) to reproduce.

use assert_cmd::Command;
use proptest::prelude::Rng;
use proptest::test_runner::{RngAlgorithm, TestRng};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What kind of file a seed is, and so which mutations and commands apply.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Mcap,
    Json,
    Xml,
}

/// A seed file and the commands that read it (`{}` stands for the mutant's path, `{out}` for an output).
struct Seed {
    name: String,
    kind: Kind,
    bytes: Vec<u8>,
    ext: &'static str,
    commands: Vec<Vec<&'static str>>,
    /// Whether a written output must be checked finite (model, trajectory).
    check_output: bool,
}

fn rng(seed: u64) -> TestRng {
    let mut s = [0u8; 32];
    s[..8].copy_from_slice(&seed.to_le_bytes());
    s[8..16].copy_from_slice(b"hx-fuzz!");
    TestRng::from_seed(RngAlgorithm::ChaCha, &s)
}

fn below(r: &mut TestRng, n: usize) -> usize {
    (r.next_u64() % n.max(1) as u64) as usize
}

/// Replaces a random node of `v` (depth-first, each node equally likely among the visited) with a mutation.
fn mutate_json(r: &mut TestRng, v: &mut serde_json::Value) {
    use serde_json::{json, Value};
    fn count(v: &Value) -> usize {
        1 + match v {
            Value::Array(a) => a.iter().map(count).sum(),
            Value::Object(o) => o.values().map(count).sum(),
            _ => 0,
        }
    }
    fn nth<'a>(v: &'a mut Value, k: &mut usize) -> Option<&'a mut Value> {
        if *k == 0 {
            return Some(v);
        }
        *k -= 1;
        match v {
            Value::Array(a) => a.iter_mut().find_map(|c| nth(c, k)),
            Value::Object(o) => o.values_mut().find_map(|c| nth(c, k)),
            _ => None,
        }
    }
    let n = count(v);
    let mut k = below(r, n);
    let Some(node) = nth(v, &mut k) else { return };
    let deep = {
        let mut d = json!(1);
        for _ in 0..200 {
            d = json!([d]);
        }
        d
    };
    let choice = below(r, 16);
    *node = match choice {
        0 => json!(1e308),
        1 => json!(-1e308),
        2 => json!(0),
        3 => json!(-1),
        4 => json!(1e20),
        5 => json!(""),
        6 => json!("\u{1b}[2J\n"),
        7 => json!([]),
        8 => json!({}),
        9 => Value::Null,
        10 => json!(true),
        11 => deep,
        12 => match node.take() {
            Value::Object(o) => Value::Array(o.into_iter().map(|(_, v)| v).collect()),
            Value::Array(mut a) if !a.is_empty() => {
                let x = a[0].clone();
                a.push(x);
                Value::Array(a)
            }
            other => json!([other]),
        },
        13 => match node.take() {
            Value::Object(mut o) => {
                if let Some(key) = o.keys().nth(below(r, o.len())).cloned() {
                    o.remove(&key);
                }
                Value::Object(o)
            }
            Value::Array(mut a) => {
                a.truncate(below(r, a.len()));
                Value::Array(a)
            }
            other => other,
        },
        14 => match node.take() {
            Value::Number(x) => json!(x.as_f64().unwrap_or(0.0) * 1e200),
            other => other,
        },
        _ => json!(u64::MAX),
    };
}

/// Top-level records `(offset, opcode, body length)` of a valid MCAP.
fn records(b: &[u8]) -> Vec<(usize, u8, usize)> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos + 9 <= b.len().saturating_sub(8) {
        let len = u64::from_le_bytes(b[pos + 1..pos + 9].try_into().unwrap()) as usize;
        out.push((pos, b[pos], len));
        pos = pos.saturating_add(9).saturating_add(len);
    }
    out
}

fn mutate_mcap(r: &mut TestRng, b: &mut Vec<u8>) {
    let recs = records(b);
    match below(r, 6) {
        0 => {
            let n = b.len();
            b.truncate(below(r, n));
        }
        1 | 2 => {
            for _ in 0..=below(r, 3) {
                let k = below(r, b.len());
                b[k] ^= 1 << below(r, 8);
            }
        }
        3 => {
            let (at, _, len) = recs[below(r, recs.len())];
            let v: u64 = match below(r, 5) {
                0 => u64::MAX,
                1 => 0,
                2 => len as u64 + 1,
                3 => len.saturating_sub(1) as u64,
                _ => 1 << 40,
            };
            b[at + 1..at + 9].copy_from_slice(&v.to_le_bytes());
        }
        4 => {
            // A string or array length field: the first u32 after a schema's id, a channel's two ids, or
            // at the start of a metadata record, else a random u32 inside some record.
            let (at, op, len) = recs[below(r, recs.len())];
            let off = match op {
                0x03 => at + 9 + 2,
                0x04 => at + 9 + 4,
                0x0C => at + 9,
                _ => at + 9 + below(r, len.saturating_sub(4)),
            };
            if off + 4 <= b.len() {
                // Not 0 in a data end or footer: a zero CRC there means "not available" (MCAP spec) and
                // nothing else covers it, so the file would still be valid.
                let choices: &[u32] = if op == 0x0F || op == 0x02 {
                    &[u32::MAX, 1 << 31]
                } else {
                    &[u32::MAX, 1 << 31, 0]
                };
                let v = choices[below(r, choices.len())];
                b[off..off + 4].copy_from_slice(&v.to_le_bytes());
            }
        }
        _ => {
            let (at, _, _) = recs[below(r, recs.len())];
            b[at] = [0x00, 0x10, 0xFF, 0x06, 0x05][below(r, 5)];
        }
    }
}

fn mutate_xml(r: &mut TestRng, b: &mut Vec<u8>) {
    let text = String::from_utf8_lossy(b).into_owned();
    let out = match below(r, 5) {
        0 => {
            let n = b.len();
            b.truncate(below(r, n));
            return;
        }
        1 => {
            let k = below(r, b.len());
            b[k] ^= 1 << below(r, 8);
            return;
        }
        2 => {
            let n = [100, 20_000][below(r, 2)];
            text.replacen(
                "</robot>",
                &format!("{}{}</robot>", "<a>".repeat(n), "</a>".repeat(n)),
                1,
            )
        }
        3 => {
            // One numeric attribute value replaced by a non-finite or huge one.
            let quotes: Vec<usize> = text.match_indices("=\"").map(|(i, _)| i + 2).collect();
            let Some(&start) = quotes.get(below(r, quotes.len())) else {
                return;
            };
            let end = text[start..].find('"').map_or(text.len(), |e| start + e);
            let v = ["inf", "-inf", "nan", "1e308", "infinity", ""][below(r, 6)];
            format!("{}{v}{}", &text[..start], &text[end..])
        }
        _ => {
            // One element removed (e.g. a joint's <limit>).
            let opens: Vec<usize> = text.match_indices("<limit").map(|(i, _)| i).collect();
            let Some(&start) = opens.get(below(r, opens.len())) else {
                return;
            };
            let end = text[start..]
                .find("/>")
                .map_or(text.len(), |e| start + e + 2);
            format!("{}{}", &text[..start], &text[end..])
        }
    };
    *b = out.into_bytes();
}

fn mutate(r: &mut TestRng, s: &Seed) -> Vec<u8> {
    let mut b = s.bytes.clone();
    match s.kind {
        Kind::Mcap => mutate_mcap(r, &mut b),
        Kind::Xml => mutate_xml(r, &mut b),
        Kind::Json => match below(r, 5) {
            0 => {
                let n = b.len();
                b.truncate(below(r, n));
            }
            1 => {
                let k = below(r, b.len());
                b[k] ^= 1 << below(r, 8);
            }
            _ => {
                let mut v: serde_json::Value = serde_json::from_slice(&b).unwrap();
                for _ in 0..=below(r, 2) {
                    mutate_json(r, &mut v);
                }
                b = serde_json::to_vec(&v).unwrap();
            }
        },
    }
    b
}

fn hx_bin() -> PathBuf {
    assert_cmd::cargo::cargo_bin("hx")
}

/// Fresh small hx outputs as seeds, written into `dir`.
fn fresh_seeds(dir: &Path) -> Vec<(String, PathBuf)> {
    let mut out = Vec::new();
    let model = dir.join("task1.dmp.json");
    let o = Command::new(hx_bin())
        .args(["learn", "task:task1", "-o"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out.push(("model".to_string(), model));
    // A small demonstration log (/frame/virtual) from task1.
    let demo = hx::dmp::Task::resolve("task1").unwrap().sample(50.0);
    let p = dir.join("demo.mcap");
    let mut w = hx::log::LogWriter::create_json(&p, &hx::log::RunInfo::new("fuzz demo")).unwrap();
    let ch = w
        .channel::<hx::log::msg::Pose>(hx::dmp::source::FRAME_TOPIC)
        .unwrap();
    for (k, &t) in demo.t.iter().enumerate() {
        w.write(ch, t, &hx::log::msg::Pose::from_isometry(t, &demo.poses[k]))
            .unwrap();
    }
    w.finish().unwrap();
    out.push(("demo-log".to_string(), p));
    // A small run log (the evaluate contract).
    let n = 200;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let poses: Vec<_> = t
        .iter()
        .map(|&tk| nalgebra::Isometry3::translation(0.1 + 0.01 * tk, 0.0, 0.05))
        .collect();
    let run = hx::eval::RunData {
        label: hx::eval::RunLabel {
            source: "run".into(),
            object: "obj1".into(),
            task: "task1".into(),
            method: "exploration".into(),
            seed: Some(1),
            failed: false,
            failure_reason: None,
        },
        t: t.clone(),
        desired: poses.clone(),
        actual: poses,
        tip_t: t.clone(),
        tip_forces: t
            .iter()
            .map(|_| vec![nalgebra::Vector3::new(0.0, 0.0, 1.0); 4])
            .collect(),
    };
    let p = dir.join("run.mcap");
    hx::eval::write_run_log(&p, &run).unwrap();
    out.push(("run-log".to_string(), p));
    // A small rosbag2 with Allegro joint states.
    let p = dir.join("bag.mcap");
    {
        use hx::dmp::ros;
        let f = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
        let mut w = mcap::WriteOptions::new().profile("ros2").create(f).unwrap();
        let s = w
            .add_schema(ros::JOINT_STATE_SCHEMA, "ros2msg", b"")
            .unwrap();
        let c = w
            .add_channel(
                s,
                hx::dmp::source::ROS_JOINT_STATES_TOPIC,
                "cdr",
                &BTreeMap::new(),
            )
            .unwrap();
        for i in 0..250u32 {
            let m = ros::JointState {
                name: ros::allegro_joint_names()
                    .into_iter()
                    .map(ros::RosString)
                    .collect(),
                position: (0..16).map(|j| 0.2 + 0.001 * (i + j) as f64).collect(),
                ..Default::default()
            };
            let t = 1_000_000_000u64 + u64::from(i) * 10_000_000;
            crate::common::write_at(&mut w, c, i, t, &ros::encode(&m).unwrap());
        }
        w.finish().unwrap();
    }
    out.push(("rosbag".to_string(), p));
    out
}

fn seeds(dir: &Path) -> Vec<Seed> {
    let mcap_cmds = vec![
        vec!["inspect", "{}"],
        vec!["learn", "{}", "-o", "{out}"],
        vec!["explore", "--log", "{}"],
        vec!["evaluate", "--out", "{dir}", "{}"],
    ];
    let mut out = Vec::new();
    let read = |p: &Path| std::fs::read(p).unwrap();
    for (name, p) in fresh_seeds(dir) {
        if name == "model" {
            out.push(Seed {
                name,
                kind: Kind::Json,
                bytes: read(&p),
                ext: "dmp.json",
                commands: vec![vec!["reproduce", "{}", "-o", "{out}"]],
                check_output: true,
            });
        } else {
            out.push(Seed {
                name,
                kind: Kind::Mcap,
                bytes: read(&p),
                ext: "mcap",
                commands: mcap_cmds.clone(),
                check_output: true,
            });
        }
    }
    out.push(Seed {
        name: "demos/task1.mcap".into(),
        kind: Kind::Mcap,
        bytes: read(Path::new("demos/task1.mcap")),
        ext: "mcap",
        commands: vec![vec!["inspect", "{}"], vec!["learn", "{}", "-o", "{out}"]],
        check_output: true,
    });
    for p in ["data/gfo/box4.json", "data/gfo/inclined.json"] {
        out.push(Seed {
            name: p.into(),
            kind: Kind::Json,
            bytes: read(Path::new(p)),
            ext: "json",
            commands: vec![vec!["gfo", "{}"]],
            check_output: false,
        });
    }
    for p in ["data/tasks/task1.json", "data/tasks/task2.json"] {
        out.push(Seed {
            name: p.into(),
            kind: Kind::Json,
            bytes: read(Path::new(p)),
            ext: "json",
            commands: vec![vec!["learn", "{}", "-o", "{out}"]],
            check_output: true,
        });
    }
    out.push(Seed {
        name: "data/hands/allegro_right.urdf".into(),
        kind: Kind::Xml,
        bytes: read(Path::new("data/hands/allegro_right.urdf")),
        ext: "urdf",
        commands: vec![vec!["hand", "--urdf", "{}", "info"]],
        check_output: false,
    });
    out.push(Seed {
        name: "data/hands/allegro_right.hand.json".into(),
        kind: Kind::Json,
        bytes: read(Path::new("data/hands/allegro_right.hand.json")),
        ext: "hand.json",
        commands: vec![vec!["hand", "--config", "{}", "info"]],
        check_output: false,
    });
    out.push(Seed {
        name: "data/objects/obj1.json".into(),
        kind: Kind::Json,
        bytes: read(Path::new("data/objects/obj1.json")),
        ext: "json",
        commands: vec![vec!["sim", "--seconds", "0.05", "--object", "{}"]],
        check_output: false,
    });
    out
}

/// Whether a JSON output holds a non-finite number (serde_json writes NaN and infinities as `null`).
fn has_null(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Null => true,
        serde_json::Value::Array(a) => a.iter().any(has_null),
        serde_json::Value::Object(o) => o.values().any(has_null),
        _ => false,
    }
}

#[test]
fn fuzz_every_reader() {
    let budget: u64 = std::env::var("HX_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    let seed0: u64 = std::env::var("HX_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let keep = std::env::var_os("HX_FUZZ_KEEP")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/fuzz-failures"));
    let per_case = Duration::from_secs(30);
    let dir = tempfile::tempdir().unwrap();
    let seeds = seeds(dir.path());
    let cases: Vec<(usize, usize)> = seeds
        .iter()
        .enumerate()
        .flat_map(|(i, s)| (0..s.commands.len()).map(move |c| (i, c)))
        .collect();
    let t0 = Instant::now();
    let mut histogram: BTreeMap<String, usize> = BTreeMap::new();
    let mut failures: Vec<String> = Vec::new();
    let mut n = 0u64;
    while t0.elapsed().as_secs() < budget {
        let (si, ci) = cases[(n as usize) % cases.len()];
        let s = &seeds[si];
        let mut r = rng(seed0.wrapping_mul(1_000_003).wrapping_add(n));
        let bytes = mutate(&mut r, s);
        n += 1;
        if bytes == s.bytes {
            continue;
        }
        let case_dir = dir.path().join(format!("case{}", n % 4));
        let _ = std::fs::remove_dir_all(&case_dir);
        std::fs::create_dir_all(&case_dir).unwrap();
        let input = case_dir.join(format!("mutant.{}", s.ext));
        std::fs::write(&input, &bytes).unwrap();
        let output = case_dir.join(if s.commands[ci][0] == "reproduce" {
            "out.traj.json"
        } else {
            "out.dmp.json"
        });
        let args: Vec<String> = s.commands[ci]
            .iter()
            .map(|a| match *a {
                "{}" => input.display().to_string(),
                "{out}" => output.display().to_string(),
                "{dir}" => case_dir.join("results").display().to_string(),
                other => other.to_string(),
            })
            .collect();
        let mut c = if cfg!(target_os = "linux") {
            let mut c = Command::new("sh");
            c.arg("-c")
                .arg("ulimit -v 4194304 && exec \"$0\" \"$@\"")
                .arg(hx_bin());
            c
        } else {
            Command::new(hx_bin())
        };
        c.args(&args).timeout(per_case);
        let started = Instant::now();
        let o = c.output().unwrap();
        let took = started.elapsed();
        let code = o.status.code();
        #[cfg(unix)]
        let signal = std::os::unix::process::ExitStatusExt::signal(&o.status);
        #[cfg(not(unix))]
        let signal: Option<i32> = None;
        let label = match (code, signal) {
            (Some(c), _) => format!("exit {c}"),
            (None, Some(s)) if took >= per_case => format!("timeout (signal {s})"),
            (None, Some(s)) => format!("signal {s}"),
            (None, None) => "unknown".to_string(),
        };
        *histogram.entry(label.clone()).or_insert(0) += 1;
        let mut bad = match code {
            Some(101) | Some(134) | None => Some(label.clone()),
            Some(0) if s.kind == Kind::Mcap => Some("exit 0 on a corrupted MCAP".to_string()),
            _ => None,
        };
        if code == Some(0) && s.check_output && output.exists() {
            let v: serde_json::Value =
                serde_json::from_slice(&std::fs::read(&output).unwrap()).unwrap();
            if has_null(&v) {
                bad = Some("exit 0 with a non-finite number in the output".to_string());
            }
        }
        if let Some(why) = bad {
            std::fs::create_dir_all(&keep).unwrap();
            let kept = keep.join(format!(
                "{n}-{}",
                input.file_name().unwrap().to_string_lossy()
            ));
            std::fs::write(&kept, &bytes).unwrap();
            failures.push(format!(
                "{why}: seed {} mutant #{n} (kept as {}): hx {} : {}",
                s.name,
                kept.display(),
                s.commands[ci].join(" "),
                String::from_utf8_lossy(&o.stderr)
                    .lines()
                    .next()
                    .unwrap_or("")
            ));
        }
    }
    eprintln!(
        "fuzz: {n} mutants over {} command variants in {:.0} s (HX_FUZZ_SEED {seed0}); exit codes: {histogram:?}",
        cases.len(),
        t0.elapsed().as_secs_f64()
    );
    assert!(n > 0, "no mutant ran");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
