//! The command-line conventions (issue #16, point 3): `--json` summaries on stdout in SI units, `-q`,
//! enum options that list their values, errors naming the valid choices, and files of the wrong hx kind
//! named as such.

use assert_cmd::Command;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn hx(args: &[&str]) -> std::process::Output {
    let mut c = Command::cargo_bin("hx").unwrap();
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c.args(args);
    c.timeout(std::time::Duration::from_secs(300));
    c.output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Runs a `--json` command: it succeeds and its whole stdout is one JSON object of that command.
fn json_of(args: &[&str], command: &str) -> (Value, String) {
    let o = hx(args);
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    assert!(o.status.success(), "{args:?}: {err}");
    let v: Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}: {out}"));
    assert_eq!(v["command"], command, "{out}");
    assert_eq!(v["version"], 1, "{out}");
    (v, err)
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number: {v}"))
}

/// A folder shared by the tests of this file, with a DMP model (from demos/task2.mcap) and a contact model
/// (a fingertips exploration of obj1), each made once.
struct Fixture {
    _dir: tempfile::TempDir,
    dir: PathBuf,
    dmp: PathBuf,
    contact: PathBuf,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path().to_path_buf();
        let dmp = dir.join("task2.dmp.json");
        let contact = dir.join("contact.json");
        let o = hx(&["learn", "demos/task2.mcap", "-o", dmp.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let o = hx(&[
            "explore",
            "--object",
            "obj1",
            "--fidelity",
            "fingertips",
            "-q",
            "-o",
            contact.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        Fixture {
            _dir: d,
            dir,
            dmp,
            contact,
        }
    })
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn learn_json_is_the_text_summary_in_si_units() {
    let f = fixture();
    let out = f.dir.join("learn-json.dmp.json");
    let (v, _) = json_of(
        &["learn", "demos/task2.mcap", "--json", "-o", s(&out)],
        "learn",
    );
    assert_eq!(v["output"], s(&out));
    assert!(out.is_file());
    assert_eq!(v["encoding"], "quaternion");
    let o = hx(&["learn", "demos/task2.mcap", "-o", s(&out)]);
    let t = text(&o.stdout);
    // "position RMSE X mm": the JSON holds metres
    let mm: f64 = t
        .split("position RMSE ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    let m = num(&v, "position_rmse_m");
    assert!((m * 1e3 - mm).abs() <= 5e-5, "{m} m vs {mm} mm");
    assert!(num(&v, "duration_s") > 1.0 && v["samples"].as_u64().unwrap() > 100);
}

#[test]
fn sim_json_and_output_flag_with_its_log_alias() {
    let f = fixture();
    for flag in ["-o", "--output", "--log"] {
        let log = f.dir.join(format!("sim{flag}.mcap"));
        let (v, err) = json_of(
            &[
                "sim",
                "--object",
                "obj2",
                "--seconds",
                "0.2",
                "--fidelity",
                "fingertips",
                "--json",
                flag,
                s(&log),
            ],
            "sim",
        );
        assert!(log.is_file(), "{flag}: {err}");
        assert_eq!(v["log"], s(&log));
        assert_eq!(v["fidelity"], "fingertips");
        assert_eq!(v["fingers"].as_array().unwrap().len(), 4);
        let cone = num(&v, "friction_cone_half_angle_rad");
        assert!(
            cone > 0.0 && cone < std::f64::consts::FRAC_PI_2,
            "radians: {cone}"
        );
        assert!(num(&v, "sim_time_s") >= 0.2);
        assert!(v["steps"].as_u64().unwrap() > 0);
    }
}

#[test]
fn explore_json_holds_the_contact_model_and_quiet_silences_progress() {
    let f = fixture();
    let out = f.dir.join("contact-json.json");
    let (v, err) = json_of(
        &[
            "explore",
            "--object",
            "obj1",
            "--fidelity",
            "fingertips",
            "--json",
            "-q",
            "-o",
            s(&out),
        ],
        "explore",
    );
    assert_eq!(err, "", "-q: nothing on stderr");
    assert_eq!(v["output"], s(&out));
    let written: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(v["contact_model"], written);
    assert_eq!(v["contact_model"]["fingers"].as_array().unwrap().len(), 4);
    // without -q the progress lines go to stderr, the summary to stdout
    let o = hx(&["explore", "--object", "obj1", "--fidelity", "fingertips"]);
    assert!(o.status.success());
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    assert!(err.lines().any(|l| l.starts_with("[stage")), "{err}");
    assert!(!out.contains("[stage"), "{out}");
    assert!(out.starts_with("contact model of `obj1`"), "{out}");
}

#[test]
fn manipulate_json_reports_the_run_in_si_units() {
    let f = fixture();
    let run = f.dir.join("run.mcap");
    let (v, _) = json_of(
        &[
            "manipulate",
            "--dmp",
            s(&f.dmp),
            "--object",
            "obj1",
            "--contact",
            s(&f.contact),
            "--fidelity",
            "fingertips",
            "--duration",
            "1",
            "--json",
            "-o",
            s(&run),
        ],
        "manipulate",
    );
    assert!(run.is_file());
    assert_eq!(v["outcome"], "success");
    let ticks = v["ticks"].as_u64().unwrap();
    let end = num(&v, "end_time_s");
    // 1 kHz control over the 1 s task (and the lift before it), the time in seconds
    assert!(
        ticks >= 1000 && (1.0..60.0).contains(&end),
        "{ticks} ticks, {end} s"
    );
    let statuses: u64 = v["force_statuses"]
        .as_object()
        .unwrap()
        .values()
        .map(|n| n.as_u64().unwrap())
        .sum();
    assert!(statuses > 0);
    assert!(
        num(&v, "solve_time_max_s") < 1.0,
        "seconds, not microseconds"
    );
}

#[test]
fn record_json_reports_the_demonstration() {
    let f = fixture();
    let task = f.dir.join("short.json");
    std::fs::write(&task, super::common::SHORT_TASK).unwrap();
    let out = f.dir.join("short.mcap");
    let (v, _) = json_of(
        &["record", "--task", s(&task), "--json", "-q", "-o", s(&out)],
        "record",
    );
    assert!(out.is_file());
    assert_eq!(v["output"], s(&out));
    assert!((num(&v, "duration_s") - 2.0).abs() < 0.05, "{v}");
    let moved = num(&v, "object_translation_m");
    assert!(moved > 0.001 && moved < 0.05, "metres: {moved}");
    assert!(v["warnings"].is_array());
}

#[test]
fn enum_options_list_their_values() {
    let cases: [(&[&str], &[&str]); 5] = [
        (
            &["sim", "--fidelity", "rigid"],
            &["articulated", "fingertips"],
        ),
        (
            &[
                "manipulate",
                "--dmp",
                "m",
                "--object",
                "obj1",
                "--baseline",
                "springs",
            ],
            &["vsf"],
        ),
        (
            &[
                "manipulate",
                "--dmp",
                "m",
                "--object",
                "obj1",
                "--baseline",
                "vsf",
                "--log-format",
                "xml",
            ],
            &["ros2", "json"],
        ),
        (
            &["explore", "--object", "obj1", "--preset", "fast"],
            &["hx", "paper", "core"],
        ),
        (
            &["benchmark", "--fidelity", "x", "-o", "d"],
            &["articulated", "fingertips"],
        ),
    ];
    for (args, values) in cases {
        let o = hx(args);
        let e = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains("possible values"), "{args:?}: {e}");
        assert!(e.starts_with("hx: error: invalid value"), "{args:?}: {e}");
        assert_eq!(e.lines().count(), 1, "{args:?}: {e}");
        for v in values {
            assert!(e.contains(v), "{args:?} lists {v}: {e}");
        }
    }
    for cmd in ["sim", "record", "explore", "manipulate", "benchmark"] {
        let o = hx(&[cmd, "--help"]);
        let h = text(&o.stdout);
        assert!(
            h.contains("articulated") && h.contains("fingertips"),
            "{cmd} --help lists the fidelities: {h}"
        );
    }
}

#[test]
fn task_and_object_errors_name_the_valid_choices() {
    let o = hx(&["record", "--task", "task9", "-o", "/nonexistent/t.mcap"]);
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("task9") && e.contains("task1, task2") && e.contains("task file"),
        "{e}"
    );
    let o = hx(&["sim", "--object", "objX"]);
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("objX") && e.contains("obj1, obj2, obj3") && e.contains("object file"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
}

#[test]
fn files_of_another_hx_kind_are_named() {
    let f = fixture();
    let (dmp, contact) = (s(&f.dmp), s(&f.contact));
    let bench = f.dir.join("bench");
    std::fs::create_dir_all(&bench).unwrap();
    std::fs::copy(&f.contact, bench.join("benchmark.json")).unwrap();
    let merged = f.dir.join("merged");
    let contact_kind = "this is a contact model (from hx explore)";
    let cases: Vec<(Vec<&str>, String)> = vec![
        (
            vec![
                "manipulate",
                "--dmp",
                contact,
                "--object",
                "obj1",
                "--baseline",
                "vsf",
            ],
            format!("{contact_kind}, not a DMP model"),
        ),
        (
            vec!["reproduce", contact],
            format!("{contact_kind}, not a DMP model"),
        ),
        (
            vec![
                "manipulate",
                "--dmp",
                dmp,
                "--object",
                "obj1",
                "--contact",
                dmp,
            ],
            "this is a DMP model (from hx learn), not a contact model".into(),
        ),
        (
            vec!["sim", "--object", "data/tasks/task1.json"],
            "this is a task file, not an object file".into(),
        ),
        (
            vec![
                "explore",
                "--object",
                "obj1",
                "--params",
                "data/objects/obj1.json",
            ],
            "this is an object file, not an exploration params file".into(),
        ),
        (
            vec![
                "learn",
                "data/objects/obj2.json",
                "-o",
                "/nonexistent/m.json",
            ],
            "this is an object file, not a task file".into(),
        ),
        (
            vec![
                "record",
                "--task",
                "data/gfo/box4.json",
                "-o",
                "/nonexistent/r.mcap",
            ],
            "this is a GFO problem, not a task file".into(),
        ),
        (
            vec!["gfo", "data/tasks/task2.json"],
            "this is a task file, not a GFO problem".into(),
        ),
        (
            vec!["hand", "--config", "data/explore-hx.json", "info"],
            "this is an exploration params file (hx.explore_params), not a hand config".into(),
        ),
        (
            vec!["benchmark", "merge", s(&bench), "-o", s(&merged)],
            format!("{contact_kind}, not a benchmark results file"),
        ),
        (
            vec!["inspect", contact],
            format!("{contact_kind}, not an MCAP log"),
        ),
        (
            vec!["explore", "--log", dmp],
            "this is a DMP model (from hx learn), not an MCAP log".into(),
        ),
    ];
    for (args, want) in cases {
        let o = hx(&args);
        let e = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(&want), "{args:?}: want {want:?}, got {e}");
        assert_eq!(e.lines().count(), 1, "{args:?}: {e}");
    }
    assert!(!merged.exists());
    // hx evaluate names the kind of the file it skipped, and writes nothing
    let results = f.dir.join("results");
    let o = hx(&["evaluate", "-o", s(&results), contact]);
    let e = text(&o.stderr);
    assert!(!o.status.success());
    assert!(
        e.contains(&format!("{contact_kind}, not an MCAP log")),
        "{e}"
    );
    assert!(!results.exists());
}

#[test]
fn output_flag_is_o_or_output_everywhere_with_the_out_alias() {
    let f = fixture();
    for flag in ["-o", "--output", "--out"] {
        let dir = f.dir.join(format!("objects{flag}"));
        let o = hx(&[
            "objects",
            "generate",
            "--family",
            "prism",
            "--count",
            "1",
            flag,
            s(&dir),
        ]);
        assert!(o.status.success(), "{flag}: {}", text(&o.stderr));
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "{flag}");
    }
    for cmd in [
        vec!["objects", "generate", "--help"],
        vec!["benchmark", "--help"],
        vec!["benchmark", "merge", "--help"],
        vec!["evaluate", "--help"],
        vec!["sim", "--help"],
        vec!["record", "--help"],
        vec!["learn", "--help"],
        vec!["explore", "--help"],
        vec!["manipulate", "--help"],
        vec!["reproduce", "--help"],
    ] {
        let h = text(&hx(&cmd).stdout);
        assert!(h.contains("-o, --output"), "{cmd:?}: {h}");
        assert!(!h.contains("--out "), "{cmd:?}: the alias is hidden: {h}");
        assert!(h.contains("-q, --quiet"), "{cmd:?}: {h}");
    }
}
