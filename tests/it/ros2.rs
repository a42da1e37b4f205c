//! The ROS 2 profile of every log hx writes (`hx sim`, `hx record`, `hx explore`, `hx manipulate`): each
//! channel's `ros2msg` schema obeys the rules of Foxglove's message-definition parser, every message decodes
//! through hx's reader, and (`make test`, ignored by a plain `cargo test`: it needs Python) rosbags reads every
//! channel and mcap-ros2-support decodes every message (tests/tools/check_ros2.py).

use assert_cmd::Command;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn hx() -> Command {
    Command::cargo_bin("hx").unwrap()
}

fn ok(out: std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// One short log of each command that writes logs, written once per test binary.
fn logs() -> &'static Vec<PathBuf> {
    static LOGS: OnceLock<(tempfile::TempDir, Vec<PathBuf>)> = OnceLock::new();
    &LOGS
        .get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let d = dir.path();
            let sim = d.join("sim.mcap");
            ok(hx()
                .args(["sim", "--object", "obj2", "--seconds", "0.3", "--log"])
                .arg(&sim)
                .output()
                .unwrap());
            // a 2 s task (task1's 16 s log has the same channels and schemas, only more messages)
            let task = d.join("short.json");
            std::fs::write(&task, super::common::SHORT_TASK).unwrap();
            let rec = d.join("record.mcap");
            ok(hx()
                .arg("record")
                .arg("--task")
                .arg(&task)
                .args(["--object", "obj1", "-o"])
                .arg(&rec)
                .output()
                .unwrap());
            let contact = d.join("contact.json");
            let ex = d.join("explore.mcap");
            ok(hx()
                .args(["explore", "--object", "obj1", "--seed", "1"])
                .args(["--fidelity", "fingertips", "-o"])
                .arg(&contact)
                .arg("--log")
                .arg(&ex)
                .output()
                .unwrap());
            let dmp = d.join("task2.dmp.json");
            ok(hx()
                .args(["learn", "task:task2", "-o"])
                .arg(&dmp)
                .output()
                .unwrap());
            let run = d.join("run.mcap");
            ok(hx()
                .args([
                    "manipulate",
                    "--object",
                    "obj1",
                    "--seed",
                    "1",
                    "--duration",
                    "0.5",
                ])
                .arg("--contact")
                .arg(&contact)
                .arg("-o")
                .arg(&run)
                .arg("--dmp")
                .arg(&dmp)
                .output()
                .unwrap());
            let files = vec![sim, rec, ex, run];
            (dir, files)
        })
        .1
}

const PRIMITIVES: [&str; 17] = [
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring", "time", "duration",
];

fn is_lower_name(s: &str) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_ascii_lowercase())
        && s.chars()
            .all(|x| x.is_ascii_lowercase() || x.is_ascii_digit() || x == '_')
}

fn is_constant_name(s: &str) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_ascii_uppercase())
        && s.chars()
            .all(|x| x.is_ascii_uppercase() || x.is_ascii_digit() || x == '_')
}

fn is_type_name(s: &str) -> bool {
    // `pkg/Type` or `pkg/msg/Type`: a lower-case package, a CamelCase type
    let parts: Vec<&str> = s.split('/').collect();
    let ty = parts.last().copied().unwrap_or("");
    let pkg_ok = match parts.as_slice() {
        [p, _] => is_lower_name(p),
        [p, "msg", _] => is_lower_name(p),
        _ => false,
    };
    pkg_ok
        && ty.chars().next().is_some_and(|c| c.is_ascii_uppercase())
        && ty.chars().all(|c| c.is_ascii_alphanumeric())
}

fn normalise(s: &str) -> String {
    s.replacen("/msg/", "/", 1)
}

/// The rules of Foxglove's ROS 2 message-definition parser (`@foxglove/rosmsg`, ros2 mode), as a checker:
/// sections separated by lines of `=`, every section after the first named by `MSG: pkg/Type`, each line a
/// comment, a field `type name [default]` or a constant `type NAME=value`; types primitive (with `[]`,
/// `[N]`, `[<=N]` arrays and `string<=N` bounds) or `pkg/Type` defined in one of the sections; field names
/// lower snake case, constant names upper case, of primitive type; no field twice. Returns the problems.
fn foxglove_rules(name: &str, text: &str) -> Vec<String> {
    let mut problems = Vec::new();
    if !is_type_name(name) || !name.contains("/msg/") {
        problems.push(format!("schema name {name:?} is not pkg/msg/Type"));
    }
    let mut sections: Vec<(String, Vec<&str>)> = vec![(normalise(name), Vec::new())];
    for line in text.lines() {
        let l = line.trim();
        if !l.is_empty() && l.chars().all(|c| c == '=') {
            sections.push((String::new(), Vec::new()));
            continue;
        }
        let cur = sections.last_mut().unwrap();
        if cur.0.is_empty() && cur.1.is_empty() {
            match l.strip_prefix("MSG: ") {
                Some(n) if is_type_name(n.trim()) => cur.0 = normalise(n.trim()),
                _ => problems.push(format!("a section starts with {l:?}, not `MSG: pkg/Type`")),
            }
            continue;
        }
        cur.1.push(line);
    }
    let defined: BTreeSet<String> = sections.iter().map(|s| s.0.clone()).collect();
    if defined.len() != sections.len() {
        problems.push("a type is defined twice".into());
    }
    for (sec, lines) in &sections {
        let pkg = sec.split('/').next().unwrap_or("");
        let mut names = BTreeSet::new();
        for raw in lines {
            let l = raw.split('#').next().unwrap_or("").trim();
            if l.is_empty() {
                continue;
            }
            let (ty, rest) = match l.split_once(char::is_whitespace) {
                Some(x) => x,
                None => {
                    problems.push(format!("{sec}: {l:?} is not `type name`"));
                    continue;
                }
            };
            let rest = rest.trim();
            let (base, _array) = match ty.find('[') {
                Some(i) => {
                    let a = &ty[i..];
                    let inner = &a[1..a.len() - 1];
                    let ok = a.ends_with(']')
                        && (inner.is_empty()
                            || inner.parse::<u64>().is_ok()
                            || inner
                                .strip_prefix("<=")
                                .is_some_and(|n| n.parse::<u64>().is_ok()));
                    if !ok {
                        problems.push(format!("{sec}: bad array type {ty:?}"));
                    }
                    (&ty[..i], true)
                }
                None => (ty, false),
            };
            let base = base.split("<=").next().unwrap_or(base);
            let primitive = PRIMITIVES.contains(&base);
            if !primitive {
                let full = if base.contains('/') {
                    normalise(base)
                } else {
                    format!("{pkg}/{base}")
                };
                if !defined.contains(&full) {
                    problems.push(format!("{sec}: type {base} is not defined in the schema"));
                }
            }
            if let Some((cname, value)) = rest.split_once('=') {
                let cname = cname.trim();
                if !is_constant_name(cname) || !primitive || value.trim().is_empty() {
                    problems.push(format!("{sec}: bad constant {l:?}"));
                }
                if !names.insert(cname.to_string()) {
                    problems.push(format!("{sec}: {cname} twice"));
                }
                continue;
            }
            let fname = rest.split_whitespace().next().unwrap_or("");
            if !is_lower_name(fname) {
                problems.push(format!(
                    "{sec}: field name {fname:?} is not lower snake case"
                ));
            }
            if !names.insert(fname.to_string()) {
                problems.push(format!("{sec}: field {fname} twice"));
            }
        }
    }
    problems
}

#[test]
fn the_rule_checker_rejects_what_the_foxglove_parser_rejects() {
    let good = "std_msgs/Header header\nfloat64[] x\nint32 A=1\n================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
    assert!(foxglove_rules("hx_msgs/msg/X", good).is_empty());
    for (bad, why) in [
        ("geometry_msgs/Point p\n", "undefined type"),
        ("float64 Bad\n", "field case"),
        ("float64 x\nfloat64 x\n", "duplicate"),
        ("float64[x] v\n", "array size"),
        ("float64\n", "no name"),
        ("string[] a=1\n", "constant of array type"),
    ] {
        assert!(!foxglove_rules("hx_msgs/msg/X", bad).is_empty(), "{why}");
    }
    assert!(!foxglove_rules("hx_msgs/X", "float64 x\n").is_empty());
}

#[test]
fn every_channel_of_every_log_is_ros2_with_schemas_foxglove_parses() {
    let mut schemas: BTreeMap<String, String> = BTreeMap::new();
    for path in logs() {
        let r = hx::log::LogReader::open(path).unwrap();
        assert_eq!(r.profile, "ros2", "{}", path.display());
        assert!(!r.channels.is_empty());
        for c in &r.channels {
            assert_eq!(c.message_encoding, "cdr", "{} {}", path.display(), c.topic);
            assert_eq!(
                c.schema_encoding,
                "ros2msg",
                "{} {}",
                path.display(),
                c.topic
            );
            let p = foxglove_rules(&c.schema_name, &c.schema_text);
            assert!(p.is_empty(), "{} {}: {p:?}", path.display(), c.topic);
            schemas.insert(c.schema_name.clone(), c.topic.clone());
        }
        // every stamped message names its frame: check the stamped channels decode with a frame id
        assert_eq!(r.log_fingers().unwrap().len(), 4);
    }
    for standard in [
        "sensor_msgs/msg/JointState",
        "geometry_msgs/msg/PoseStamped",
        "geometry_msgs/msg/WrenchStamped",
        "tf2_msgs/msg/TFMessage",
        "visualization_msgs/msg/MarkerArray",
        "hx_msgs/msg/Fingertips",
        "hx_msgs/msg/TipCommand",
        "hx_msgs/msg/Event",
    ] {
        assert!(schemas.contains_key(standard), "{standard}: {schemas:?}");
    }
}

#[test]
fn every_message_decodes_with_frames_and_stamps() {
    use hx::log::ros2::{JointState, PoseStamped, TfMessage, WrenchStamped};
    for path in logs() {
        let r = hx::log::LogReader::open(path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        for c in &r.channels {
            let n = match c.schema_name.as_str() {
                "geometry_msgs/msg/PoseStamped" => {
                    let m = r.read_ros::<PoseStamped>(&c.topic).unwrap();
                    assert!(m.iter().all(|(ns, x)| x.header.frame_id.0 == "palm_link"
                        && x.header.stamp.nanos() as u64 == *ns));
                    m.len()
                }
                "geometry_msgs/msg/WrenchStamped" => {
                    let m = r.read_ros::<WrenchStamped>(&c.topic).unwrap();
                    assert!(m.iter().all(|(_, x)| x.header.frame_id.0 == "palm_link"));
                    m.len()
                }
                "sensor_msgs/msg/JointState" => {
                    let m = r.read_ros::<JointState>(&c.topic).unwrap();
                    assert!(m
                        .iter()
                        .all(|(_, x)| x.name.len() == 16 && x.position.len() == 16));
                    if name == "sim.mcap" || name == "run.mcap" {
                        // the articulated hand: the applied joint torques
                        assert!(m.iter().all(|(_, x)| x.effort.len() == 16));
                        assert!(m.iter().any(|(_, x)| x.effort.iter().any(|e| *e != 0.0)));
                    }
                    m.len()
                }
                "tf2_msgs/msg/TFMessage" => {
                    let m = r.read_ros::<TfMessage>(&c.topic).unwrap();
                    if c.topic == "/tf" {
                        assert!(!m.is_empty(), "{name}");
                        let frames: BTreeSet<(String, String)> = m[0]
                            .1
                            .transforms
                            .iter()
                            .map(|x| (x.header.frame_id.0.clone(), x.child_frame_id.0.clone()))
                            .collect();
                        if name != "explore.mcap" {
                            for (p, ch) in [
                                ("world", "palm_link"),
                                ("palm_link", "link_0.0"),
                                ("palm_link", "object"),
                                ("palm_link", "virtual_frame"),
                            ] {
                                assert!(
                                    frames.contains(&(p.to_string(), ch.to_string())),
                                    "{name}: {p} -> {ch} in {frames:?}"
                                );
                            }
                        }
                        assert!(!frames.contains(&("link_3.0".into(), "link_3.0_tip".into())));
                        // /tf at the display rate, not every tick, and one message per display tick
                        // (the hand's frames and the cones' together: a viewer that keeps the last /tf
                        // message before a seek has them all)
                        let span = (r.end_ns.unwrap() - r.start_ns.unwrap()) as f64 * 1e-9;
                        let stamps: BTreeSet<u64> = m.iter().map(|(ns, _)| *ns).collect();
                        assert!((stamps.len() as f64) <= span * hx::log::frames::TF_RATE + 2.0);
                        assert_eq!(m.len(), stamps.len(), "{name}: one /tf message per stamp");
                    }
                    if c.topic == "/tf_static" && name != "explore.mcap" {
                        assert_eq!(m.len(), 1, "{name}: the fixed joints once");
                        assert!(m[0]
                            .1
                            .transforms
                            .iter()
                            .any(|x| x.header.frame_id.0 == "link_3.0"
                                && x.child_frame_id.0 == "link_3.0_tip"));
                    }
                    m.len()
                }
                _ => {
                    let mut k = 0;
                    r.for_each_raw(&c.topic, |_, _| {
                        k += 1;
                        Ok(())
                    })
                    .unwrap();
                    k
                }
            };
            assert_eq!(n as u64, c.count, "{name} {}", c.topic);
        }
        // and hx's own messages read back from the ROS 2 channels
        let tips = r.read::<hx::log::msg::Fingertips>("/hand/tips").unwrap();
        assert!(!tips.is_empty());
        assert!(tips
            .iter()
            .all(|(_, m)| m.force.len() == 4 && m.position.len() == 4));
    }
}

/// A run log of `hx manipulate` carries the scene: the object's hull once on `/scene/object` (a triangle list
/// in the `object` frame), on `/scene` at the display rate the 4 contact points and the measured and
/// commanded force arrows in the palm frame, and the true and estimated friction cones on `/scene/cones`, each
/// in its own frame that `/tf` places at the contact at every display tick.
#[test]
fn a_run_log_has_the_scene_with_hull_contacts_forces_and_cones() {
    use hx::log::ros2::MarkerArray;
    let run = logs().iter().find(|p| p.ends_with("run.mcap")).unwrap();
    let r = hx::log::LogReader::open(run).unwrap();
    let object = r.read_ros::<MarkerArray>("/scene/object").unwrap();
    assert_eq!(object.len(), 1, "the shape once");
    let hull = &object[0].1.markers;
    assert!(!hull.is_empty());
    assert!(hull.iter().all(|m| m.header.frame_id.0 == "object"));
    let tris = hull
        .iter()
        .find(|m| m.kind == 11)
        .expect("a TRIANGLE_LIST hull");
    assert!(tris.points.len() >= 12 && tris.points.len() % 3 == 0);

    let scene = r.read_ros::<MarkerArray>("/scene").unwrap();
    let tf = r.read_ros::<hx::log::ros2::TfMessage>("/tf").unwrap();
    assert!(scene.len() > 5);
    assert_eq!(scene.len(), tf.len(), "the scene at the rate of /tf");
    // each display tick's /tf message holds the hand's frames and the cones' frames
    for (_, m) in &tf {
        let children: BTreeSet<&str> = m
            .transforms
            .iter()
            .map(|x| x.child_frame_id.0.as_str())
            .collect();
        assert!(children.contains("link_0.0") && children.contains("cone_true_index"));
    }
    for (ns, m) in &scene {
        let contacts = m.markers.iter().find(|x| x.ns.0 == "contacts").unwrap();
        assert_eq!(contacts.points.len(), 4);
        assert_eq!(contacts.colors.len(), 4);
        for x in &m.markers {
            assert_eq!(x.header.frame_id.0, "palm_link");
            assert_eq!(x.header.stamp.nanos() as u64, *ns);
            assert!(!x.ns.0.starts_with("cone_"), "cones are on /scene/cones");
        }
        for kind in ["force_measured", "force_commanded"] {
            let arrows: Vec<_> = m.markers.iter().filter(|x| x.ns.0 == kind).collect();
            assert_eq!(arrows.len(), 4, "{kind}");
            // an arrow ends at its contact point
            for a in arrows {
                let p = &contacts.points[a.id as usize];
                assert_eq!(a.kind, 0);
                assert_eq!(
                    (a.points[1].x, a.points[1].y, a.points[1].z),
                    (p.x, p.y, p.z)
                );
            }
        }
    }
    // the cones' geometry when it changes, far fewer messages than display ticks; each cone in its own
    // frame, which /tf places in the palm frame at the cone's stamp and at every display tick after it
    // (in the same message as the hand's frames)
    let cones = r.read_ros::<MarkerArray>("/scene/cones").unwrap();
    assert!(
        !cones.is_empty() && cones.len() < scene.len() / 4,
        "{}",
        cones.len()
    );
    let mut ns_seen = BTreeSet::new();
    for (ns, m) in &cones {
        for x in m.markers.iter().filter(|x| x.action == 0) {
            ns_seen.insert(x.ns.0.clone());
            assert_eq!(x.kind, 11);
            assert!(x.frame_locked);
            assert_eq!(x.points.len() % 3, 0);
            let frame = &x.header.frame_id.0;
            assert!(frame.starts_with(&format!("{}_", x.ns.0)), "{frame}");
            let placed = tf.iter().any(|(t, m)| {
                t == ns
                    && m.transforms
                        .iter()
                        .any(|x| &x.child_frame_id.0 == frame && x.header.frame_id.0 == "palm_link")
            });
            assert!(placed, "{frame} at {ns}");
        }
    }
    for ns in ["cone_true", "cone_estimated"] {
        assert!(ns_seen.contains(ns), "{ns}: {ns_seen:?}");
    }
}

/// The URDF's root link is the palm frame of the logs.
#[test]
fn the_urdf_root_is_the_palm_frame() {
    let m = hx::hand::HandModel::allegro().unwrap();
    let root = m
        .tree
        .links
        .iter()
        .find(|l| l.parent_joint.is_none())
        .unwrap();
    assert_eq!(root.name, hx::log::frames::PALM);
}

/// rosbags and mcap-ros2-support read every channel and message of every log. Needs the Python packages:
/// `make test` creates the venv and runs this with `HX_ROS2_PYTHON` set; without it the test fails.
#[test]
#[ignore = "needs Python with rosbags and mcap-ros2-support: `make test-ros2` (part of `make test`)"]
fn official_ros2_readers_read_every_channel() {
    let python = std::env::var("HX_ROS2_PYTHON").expect(
        "HX_ROS2_PYTHON must name a Python with rosbags, mcap and mcap-ros2-support (make venv-ros2)",
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tools/check_ros2.py");
    let out = std::process::Command::new(python)
        .arg(script)
        .args(logs())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        text.matches("rosbags and mcap-ros2-support read all")
            .count(),
        4,
        "{text}"
    );
}
