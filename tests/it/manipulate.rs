//! `hx manipulate` end to end on the simulated hand (short task durations keep this quick).

use assert_cmd::Command;
use std::path::Path;

fn hx() -> Command {
    Command::cargo_bin("hx").unwrap()
}

/// Asserts that a command exited 0, showing its stderr otherwise.
fn succeeded(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn learn(dir: &Path) -> std::path::PathBuf {
    let dmp = dir.join("task2.dmp.json");
    let out = hx()
        .args(["learn", "task:task2", "-o"])
        .arg(&dmp)
        .output()
        .unwrap();
    succeeded(&out);
    dmp
}

#[test]
fn baseline_run_logs_the_run_contract_and_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let dmp = learn(dir.path());
    // Two runs with the same seed and the same command line, in two folders.
    let run = |sub: &str| {
        let cwd = dir.path().join(sub);
        std::fs::create_dir_all(&cwd).unwrap();
        let out = hx()
            .current_dir(&cwd)
            .args([
                "manipulate",
                "--object",
                "obj1",
                "--baseline",
                "vsf",
                "--seed",
                "3",
                "--duration",
                "1",
                // the run contract on the fast hand: on the default articulated hand the baseline loses obj1
                // in this task (docs/experiment.md); the method's test below runs on the default hand
                "--fidelity",
                "fingertips",
                "-o",
                "run.mcap",
                "--dmp",
            ])
            .arg(&dmp)
            .output()
            .unwrap();
        succeeded(&out);
        cwd.join("run.mcap")
    };
    let a = run("a");
    let r = hx::log::LogReader::open(&a).unwrap();
    let info = r.info().unwrap().unwrap();
    assert_eq!(info.extra["method"], "baseline");
    assert_eq!(info.extra["task"], "task2");
    assert_eq!(info.extra["object"], "obj1");
    assert_eq!(info.extra["fidelity"], "fingertips");
    assert_eq!(
        r.metadata_record("hx.outcome").unwrap()["outcome"],
        "success"
    );
    let cmds = r.read::<hx::log::msg::TipCommand>("/hand/command").unwrap();
    assert!(cmds
        .iter()
        .all(|(_, c)| c.status == "vsf" && c.force.len() == 4));
    let desired = r.read::<hx::log::msg::Pose>("/object/desired").unwrap();
    assert!(
        desired.len() >= 99,
        "1 s of task at 100 Hz, got {}",
        desired.len()
    );
    // the evaluation reads it
    let data = hx::eval::read::read_run(&a).unwrap();
    let m = data.metrics(0.5).unwrap();
    assert!(m.e_pos.is_finite() && m.e_rot.is_finite());
    let b = run("b");
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "same seed, same bytes"
    );
    // a version-2 log: ROS 2 profile, CDR channels, the hx.log version record
    assert_eq!(r.profile, "ros2");
    assert!(r.channels.iter().all(|c| c.message_encoding == "cdr"));
    assert_eq!(r.log_fingers().unwrap().len(), 4);
    // the same run logged in the version-1 JSON format evaluates to the same numbers
    let json = dir.path().join("a").join("run-v1.mcap");
    let out = hx()
        .current_dir(dir.path().join("a"))
        .args([
            "manipulate",
            "--object",
            "obj1",
            "--baseline",
            "vsf",
            "--seed",
            "3",
        ])
        .args([
            "--duration",
            "1",
            "--fidelity",
            "fingertips",
            "--log-format",
            "json",
        ])
        .arg("-o")
        .arg(&json)
        .arg("--dmp")
        .arg(&dmp)
        .output()
        .unwrap();
    succeeded(&out);
    let v1 = hx::log::LogReader::open(&json).unwrap();
    assert_eq!(v1.profile, "");
    assert!(v1.channels.iter().all(|c| c.message_encoding == "json"));
    let d1 = hx::eval::read::read_run(&json).unwrap();
    assert_eq!(d1.desired, data.desired);
    assert_eq!(d1.actual, data.actual);
    assert_eq!(d1.tip_forces, data.tip_forces);
    assert_eq!(d1.t.len(), data.t.len());
    for (x, y) in
        d1.t.iter()
            .zip(&data.t)
            .chain(d1.tip_t.iter().zip(&data.tip_t))
    {
        assert!((x - y).abs() <= 1e-9, "{x} {y}");
    }
    // the same metrics but for the last bits of times (nanosecond stamps against the JSON's doubles)
    let m1 = d1.metrics(0.5).unwrap();
    assert_eq!(
        (m1.pose_samples, m1.tip_samples),
        (m.pose_samples, m.tip_samples)
    );
    for (x, y) in [
        (m1.contact_loss, m.contact_loss),
        (m1.e_rot, m.e_rot),
        (m1.e_pos, m.e_pos),
        (m1.duration, m.duration),
    ] {
        assert!((x - y).abs() <= 1e-12 * y.abs().max(1.0), "{x} {y}");
    }
    // and `hx evaluate` prints the same table for both
    let eval = |log: &Path, out: &str| {
        let o = hx()
            .current_dir(dir.path())
            .args(["evaluate", "--out", out])
            .arg(log)
            .output()
            .unwrap();
        succeeded(&o);
        std::fs::read_to_string(dir.path().join(out).join("table1.md")).unwrap()
    };
    assert_eq!(eval(&a, "ev2"), eval(&json, "ev1"));
}

#[test]
fn bad_inputs_exit_2_with_the_file_named() {
    let dir = tempfile::tempdir().unwrap();
    let dmp = learn(dir.path());
    let bad = dir.path().join("contact.json");
    std::fs::write(&bad, "{\"version\": 1}").unwrap();
    let out = hx()
        .args(["manipulate", "--object", "obj1", "--duration", "1", "--dmp"])
        .arg(&dmp)
        .arg("--contact")
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("contact.json"));
    // neither --contact nor --baseline: bad usage
    let out = hx()
        .args(["manipulate", "--object", "obj1", "--dmp"])
        .arg(&dmp)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = hx()
        .args([
            "manipulate",
            "--object",
            "nope",
            "--baseline",
            "vsf",
            "--dmp",
        ])
        .arg(&dmp)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// The method's run (GFO every tick) is deterministic too: the log carries no wall-clock solve times unless
/// `--log-solve-time` asks for them. The runs are on the default (articulated) hand; the contact model they
/// read is explored on the fingertips hand (an input file here, a fifth of the articulated exploration's cost;
/// obj2's mu within 0.005 of the truth).
#[test]
fn exploration_run_is_deterministic_and_solve_times_are_opt_in() {
    let dir = tempfile::tempdir().unwrap();
    let dmp = learn(dir.path());
    let contact = dir.path().join("contact.json");
    let out = hx()
        .args(["explore", "--object", "obj2", "--seed", "1"])
        .args(["--fidelity", "fingertips", "-o"])
        .arg(&contact)
        .output()
        .unwrap();
    succeeded(&out);
    let run = |sub: &str, extra: &[&str]| {
        let cwd = dir.path().join(sub);
        std::fs::create_dir_all(&cwd).unwrap();
        let out = hx()
            .current_dir(&cwd)
            .args(["manipulate", "--object", "obj2", "--seed", "1"])
            .args(["--duration", "0.5", "-o", "run.mcap", "--contact"])
            .arg(&contact)
            .args(extra)
            .arg("--dmp")
            .arg(&dmp)
            .output()
            .unwrap();
        succeeded(&out);
        let path = cwd.join("run.mcap");
        let r = hx::log::LogReader::open(&path).unwrap();
        let cmds = r.read::<hx::log::msg::TipCommand>("/hand/command").unwrap();
        assert!(cmds.iter().all(|(_, c)| c.status != "vsf"));
        let timed = cmds.iter().filter(|(_, c)| c.solve_time_s > 0.0).count();
        (std::fs::read(&path).unwrap(), timed, cmds.len())
    };
    let (a, timed_a, n) = run("a", &[]);
    let (b, _, _) = run("b", &[]);
    assert_eq!(timed_a, 0, "no solve times without --log-solve-time");
    assert!(a == b, "same seed, same bytes");
    let (_, timed, n_timed) = run("c", &["--log-solve-time"]);
    assert_eq!(n_timed, n);
    assert_eq!(timed, n, "every tick's solve time logged");
}

/// The method's position targets (`--targets`): a slippery cylinder (mu 0.24, 50 g; the benchmark suite's
/// cylinder-044 of seed 20261221), explored, then lifted. With the trajectory's targets (the default, the
/// paper's) every finger is held at its place on the object and the lift succeeds; with only their
/// rigid-motion part the index and ring slide around the cylinder toward the middle, nothing pulls them back,
/// and the cylinder is dropped during the lift (docs/control.md, "Position targets").
#[test]
fn trajectory_targets_lift_a_slippery_cylinder_that_rigid_motion_targets_drop() {
    let dir = tempfile::tempdir().unwrap();
    let dmp = learn(dir.path());
    let object = dir.path().join("cylinder.json");
    std::fs::write(
        &object,
        serde_json::json!({
            "version": 1, "name": "cylinder", "mass": 0.05044, "mu": 0.24,
            "placement": {"x": 0.0, "y": 0.0, "yaw": 0.0},
            "parts": [{"type": "cylinder", "radius": 0.026735, "half_height": 0.043155}]
        })
        .to_string(),
    )
    .unwrap();
    let contact = dir.path().join("contact.json");
    let out = hx()
        .args(["explore", "--seed", "0", "--object"])
        .arg(&object)
        .arg("-o")
        .arg(&contact)
        .output()
        .unwrap();
    succeeded(&out);
    let run = |mode: &str| {
        hx().current_dir(dir.path())
            .args([
                "manipulate",
                "--seed",
                "0",
                "--duration",
                "0.5",
                "--targets",
                mode,
            ])
            .arg("--object")
            .arg(&object)
            .arg("--contact")
            .arg(&contact)
            .arg("--dmp")
            .arg(&dmp)
            .arg("-o")
            .arg(dir.path().join(format!("{mode}.mcap")))
            .output()
            .unwrap()
    };
    let held = run("trajectory");
    succeeded(&held);
    let dropped = run("rigid-motion");
    let err = String::from_utf8_lossy(&dropped.stderr);
    assert!(!dropped.status.success(), "rigid-motion targets held it");
    assert!(err.contains("lift phase"), "{err}");
}
