//! The exploration params file (kind `hx.explore_params`): the shipped presets, `--print-params`, partial
//! files, and bad files refused with one line naming the file and the field. No physics is simulated here
//! (the exploration with a params file is in tests/it/explore_sim.rs).

use assert_cmd::Command;
use hx::explore::{params_file_json, read_params, ExploreParams, Preset, SearchMode};
use std::path::{Path, PathBuf};

fn hx(args: &[&str]) -> std::process::Output {
    let mut c = Command::cargo_bin("hx").unwrap();
    c.args(args);
    c.timeout(std::time::Duration::from_secs(120));
    c.output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn shipped(p: Preset) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(format!("explore-{}.json", p.name()))
}

#[test]
fn shipped_params_files_are_their_presets() {
    for p in Preset::ALL {
        let path = shipped(p);
        assert_eq!(read_params(&path).unwrap(), (p.params(), p), "{}", p.name());
        // byte for byte what --print-params writes, so the files cannot drift from the code
        let written = params_file_json(&p.params(), p).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            written,
            "{}",
            p.name()
        );
    }
    assert_ne!(Preset::Paper.params(), Preset::Hx.params());
    assert_ne!(Preset::Core.params(), Preset::Hx.params());
}

#[test]
fn print_params_writes_the_preset_and_reads_back() {
    let o = hx(&["explore", "--preset", "paper", "--print-params"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(
        text(&o.stdout),
        std::fs::read_to_string(shipped(Preset::Paper)).unwrap()
    );
    let o = hx(&["explore", "--print-params"]);
    assert_eq!(
        text(&o.stdout),
        std::fs::read_to_string(shipped(Preset::Hx)).unwrap()
    );
    // the CLI knobs override the preset, and the printed file reads back to the same parameters
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("explore.json");
    let o = hx(&[
        "explore",
        "--preset",
        "paper",
        "--slip-threshold",
        "2mm",
        "--mode",
        "sequential",
        "--print-params",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    std::fs::write(&f, &o.stdout).unwrap();
    let (p, preset) = read_params(&f).unwrap();
    let mut want = ExploreParams::paper();
    want.slip.threshold = 2e-3;
    want.stage2.mode = SearchMode::Sequential;
    assert_eq!((p, preset), (want, Preset::Paper));
    let again = hx(&["explore", "--params", f.to_str().unwrap(), "--print-params"]);
    assert_eq!(text(&again.stdout), text(&o.stdout));
}

#[test]
fn a_partial_file_takes_the_rest_from_its_preset() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("explore.json");
    std::fs::write(
        &f,
        r#"{"kind": "hx.explore_params", "version": 1, "preset": "core",
            "probes": {"fingers": "fingers_and_thumb", "azimuths": 8},
            "safety": {"recover_timeout_s": null}}"#,
    )
    .unwrap();
    let (p, preset) = read_params(&f).unwrap();
    assert_eq!(preset, Preset::Core);
    let mut want = ExploreParams::core();
    want.probes.fingers = hx::explore::ProbeFingers::FingersAndThumb;
    want.probes.azimuths = 8;
    want.safety.recover_timeout_s = None;
    assert_eq!(p, want);
}

#[test]
fn bad_params_files_give_one_line_naming_the_file_and_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let head = r#""kind": "hx.explore_params", "version": 1"#;
    let cases = [
        (
            "unknown",
            format!("{{{head}, \"slip\": {{\"treshold\": 0.001}}}}"),
            "slip.treshold",
        ),
        ("group", format!("{{{head}, \"stage3\": {{}}}}"), "stage3"),
        (
            "kind",
            r#"{"kind": "hx.contact_model", "version": 1}"#.to_string(),
            "kind",
        ),
        (
            "nan",
            format!("{{{head},\n \"slip\": {{\"threshold\": NaN}}}}"),
            "slip.threshold",
        ),
        (
            "negative",
            format!("{{{head}, \"stage1\": {{\"hold_s\": -3}}}}"),
            "stage1.hold_s",
        ),
        (
            "forces",
            format!("{{{head}, \"balance\": {{\"force_min\": 2, \"force_max\": 1.5}}}}"),
            "balance.force_max",
        ),
        (
            "enum",
            format!("{{{head}, \"regrasp\": {{\"target\": \"home\"}}}}"),
            "regrasp.target",
        ),
    ];
    for (name, body, field) in cases {
        let f = dir.path().join(format!("{name}.json"));
        std::fs::write(&f, body).unwrap();
        let out = dir.path().join(format!("{name}-contact.json"));
        for cmd in [
            vec![
                "explore",
                "--object",
                "obj1",
                "--params",
                f.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
            ],
            vec![
                "benchmark",
                "--family",
                "prism",
                "--count",
                "1",
                "--params",
                f.to_str().unwrap(),
                "-o",
                dir.path().join("bench").to_str().unwrap(),
                "-q",
            ],
        ] {
            let o = hx(&cmd);
            let err = text(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{name} {}: {err}", cmd[0]);
            assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
            assert!(err.contains(f.to_str().unwrap()), "{name}: {err}");
            assert!(err.contains(field), "{name} wants {field}: {err}");
            assert!(!err.contains("panicked"), "{err}");
        }
        assert!(!out.exists(), "{name}: no contact model written");
        assert!(
            !dir.path().join("bench").exists(),
            "{name}: no benchmark written"
        );
    }
}

#[test]
fn help_keeps_the_user_options_and_params_and_preset_exclude_each_other() {
    let o = hx(&["explore", "--help"]);
    let help = text(&o.stdout);
    for opt in [
        "--object",
        "--seed",
        "--output",
        "--log",
        "--params",
        "--preset",
        "--slip-threshold",
    ] {
        assert!(help.contains(opt), "{opt} in\n{help}");
    }
    for gone in [
        "--probe-thumb",
        "--regrasp-local",
        "--rounds",
        "--coulomb",
        "--torque-lever",
        "--paper",
    ] {
        assert!(!help.contains(gone), "{gone} in\n{help}");
    }
    let f = shipped(Preset::Hx);
    let o = hx(&[
        "explore",
        "--params",
        f.to_str().unwrap(),
        "--preset",
        "paper",
        "--print-params",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let o = hx(&["explore", "--preset", "fast", "--print-params"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--preset"));
}
