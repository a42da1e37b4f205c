//! `hx benchmark` through the binary: a tiny generated suite end to end, shards merged into the unsharded
//! outputs, and bad inputs refused with exit code 2 and one line.

use assert_cmd::Command;
use serde_json::Value;
use std::path::Path;

fn hx() -> Command {
    Command::cargo_bin("hx").unwrap()
}

/// Two generated objects (a prism and a frustum) in `dir/objs`.
fn suite(dir: &Path) -> std::path::PathBuf {
    let objs = dir.join("objs");
    hx().args(["objects", "generate", "--family", "all", "--count", "2"])
        .args(["--seed", "4242", "-o"])
        .arg(&objs)
        .assert()
        .success();
    objs
}

/// `hx benchmark OBJS --seeds 0 --duration 1 [extra] -o OUT`: its stderr.
fn bench(objs: &Path, out: &Path, extra: &[&str]) -> String {
    let o = hx()
        .arg("benchmark")
        .arg(objs)
        .args(["--seeds", "0", "--duration", "1"])
        .args(extra)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "hx benchmark failed: {err}");
    err
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn json_without_wall_time(p: &Path) -> Value {
    let mut v: Value = serde_json::from_slice(&read(p)).unwrap();
    v.as_object_mut().unwrap().remove("wall_time_s");
    v
}

#[test]
fn tiny_suite_end_to_end_and_shards_merge_into_the_unsharded_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let objs = suite(dir.path());
    let whole = dir.path().join("whole");
    let err = bench(&objs, &whole, &[]);
    // stderr is not a terminal here: plain progress lines, one per case.
    assert!(err.contains("[1/2] ") && err.contains("[2/2] "), "{err}");

    let v: Value = serde_json::from_slice(&read(&whole.join("benchmark.json"))).unwrap();
    assert_eq!(v["version"], 3);
    assert_eq!(v["settings"]["tip_position"], "contact-point");
    assert!(v["shard"].is_null());
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    let names: Vec<&str> = cases
        .iter()
        .map(|c| c["object"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["frustum-001", "prism-000"]);
    let mut finished = 0;
    for c in cases {
        assert_eq!(c["seed"], 0);
        let mu = c["true_mu"].as_f64().unwrap();
        assert!((0.2..=1.0).contains(&mu), "{c}");
        let e = &c["exploration"];
        let outcomes = ["success", "failed"];
        assert!(outcomes.contains(&c["baseline"]["outcome"].as_str().unwrap()));
        if e["finished"].as_bool().unwrap() {
            finished += 1;
            assert!(e["stop_reason"].is_null());
            // the simulator knows the truth: whether the grasp can hold the object is known
            assert!(e["holdable"].is_boolean(), "{e}");
            let fingers = e["fingers"].as_array().unwrap();
            assert_eq!(fingers.len(), 4);
            assert_eq!(fingers.iter().filter(|f| f["thumb"] == true).count(), 1);
            for f in fingers {
                let err = f["normal_error_rad"].as_f64().unwrap();
                assert!((0.0..std::f64::consts::PI).contains(&err), "{f}");
                match f["mu_status"].as_str().unwrap() {
                    "identified" => {
                        let d = f["mu"].as_f64().unwrap() - mu;
                        assert!((f["mu_error"].as_f64().unwrap() - d).abs() < 1e-12);
                    }
                    "unidentified" => assert!(f["mu"].is_null() && f["mu_error"].is_null()),
                    "lower_bound" => {
                        assert!(f["mu"].is_null() && f["mu_error"].is_null(), "{f}");
                        assert!(f["mu_lower_bound"].as_f64().unwrap() > 0.0, "{f}");
                    }
                    other => panic!("mu_status {other}"),
                }
            }
            assert!(outcomes.contains(&c["method"]["outcome"].as_str().unwrap()));
            if c["method"]["outcome"] == "success" {
                assert!(c["method"]["e_pos_m"].as_f64().unwrap() >= 0.0);
                assert!(c["method"]["e_rot_rad"].as_f64().unwrap() >= 0.0);
            }
        } else {
            assert!(!e["stop_reason"].as_str().unwrap().is_empty());
            assert_eq!(c["method"]["outcome"], "not_run");
        }
    }
    assert_eq!(v["summary"]["explorations_finished"], finished);
    assert_eq!(v["summary"]["method"]["runs"], finished);
    assert_eq!(v["summary"]["baseline"]["runs"], 2);
    let csv = String::from_utf8(read(&whole.join("benchmark.csv"))).unwrap();
    assert_eq!(csv.lines().count(), 3);
    assert!(csv.starts_with("index,object,family,seed,true_mu,exploration,"));
    let md = String::from_utf8(read(&whole.join("benchmark.md"))).unwrap();
    assert!(md.contains(&format!(
        "| explorations finished (no safety stop) | {finished} / 2"
    )));
    let svg = String::from_utf8(read(&whole.join("errors.svg"))).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("normal error"));

    // The same suite in two shards, merged: the same outputs but the wall time.
    let (s0, s1, merged) = (
        dir.path().join("s0"),
        dir.path().join("s1"),
        dir.path().join("merged"),
    );
    let quiet = bench(&objs, &s1, &["--shard", "1/2", "-q"]);
    assert!(quiet.is_empty(), "-q: {quiet}");
    bench(&objs, &s0, &["--shard", "0/2"]);
    let part: Value = serde_json::from_slice(&read(&s0.join("benchmark.json"))).unwrap();
    assert_eq!(part["shard"]["count"], 2);
    assert_eq!(part["cases"].as_array().unwrap().len(), 1);
    hx().args(["benchmark", "merge"])
        .arg(&s1)
        .arg(&s0)
        .arg("-o")
        .arg(&merged)
        .assert()
        .success();
    assert_eq!(
        json_without_wall_time(&merged.join("benchmark.json")),
        json_without_wall_time(&whole.join("benchmark.json"))
    );
    for f in ["benchmark.csv", "errors.svg"] {
        assert!(read(&merged.join(f)) == read(&whole.join(f)), "{f} differs");
    }
    let lines = |p: &Path| -> Vec<String> {
        String::from_utf8(read(p))
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with("| wall time"))
            .map(String::from)
            .collect()
    };
    assert_eq!(
        lines(&merged.join("benchmark.md")),
        lines(&whole.join("benchmark.md"))
    );
    // A shard missing: refused.
    let o = hx()
        .args(["benchmark", "merge"])
        .arg(&s0)
        .arg("-o")
        .arg(dir.path().join("m2"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("shard 1/2 missing"));
}

/// Runs hx, expects exit code 2 with one `hx: error:` line containing `needle`, and no output folder.
fn refused(args: &[&str], needle: &str, out: &Path) {
    let o = hx().args(args).arg("-o").arg(out).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(
        err.starts_with("hx: error: ") && err.contains(needle),
        "{args:?}: {err}"
    );
    assert!(!out.exists(), "{args:?} wrote {}", out.display());
}

#[test]
fn bad_inputs_exit_2_with_a_clear_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let e = empty.to_str().unwrap();
    for shard in ["2/2", "x", "1/0", "0/-1"] {
        refused(&["benchmark", e, "--shard", shard], "--shard", &out);
    }
    refused(&["benchmark", e, "--seeds", "3-1"], "--seeds", &out);
    refused(&["benchmark", e], "at least one object file", &out);
    refused(
        &["benchmark", "--family", "cube", "--count", "2"],
        "--family",
        &out,
    );
    refused(
        &["benchmark", "--family", "all", "--count", "0"],
        "--count",
        &out,
    );
    // A file that is not a folder, and a folder with a file of another kind (a contact-model-like JSON).
    let file = dir.path().join("a.json");
    std::fs::write(&file, "{\"version\": 1, \"object\": \"obj1\"}").unwrap();
    refused(&["benchmark", file.to_str().unwrap()], "not a folder", &out);
    let wrong = dir.path().join("wrong");
    std::fs::create_dir(&wrong).unwrap();
    std::fs::copy(&file, wrong.join("contact.json")).unwrap();
    refused(
        &["benchmark", wrong.to_str().unwrap()],
        "contact.json",
        &out,
    );
    // Merge: a folder that is not a benchmark output, and a benchmark.json of another kind.
    refused(&["benchmark", "merge", e], "benchmark.json", &out);
    std::fs::copy(&file, wrong.join("benchmark.json")).unwrap();
    refused(
        &["benchmark", "merge", wrong.to_str().unwrap()],
        "benchmark.json",
        &out,
    );
    std::fs::write(wrong.join("benchmark.json"), "{\"version\": 7}").unwrap();
    refused(
        &["benchmark", "merge", wrong.to_str().unwrap()],
        "version",
        &out,
    );
}
