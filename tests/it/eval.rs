//! Tests of the evaluation: metrics on synthetic runs with known values, Welch's t-test against independent
//! references, edge cases, the outputs, and `hx evaluate` over synthetic run logs.

use hx::eval::metrics::{contact_loss, RunData, RunLabel};
use hx::eval::{build_evaluation, welch_from_moments, welch_t_test, Evaluation, Metric, RunRecord};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// A synthetic run: `secs` s of poses at 100 Hz and tips at 1 kHz; the actual pose is the desired pose
/// rotated by `rot_deg` about z and shifted by `shift_m` along y; fingers `lost` read 0 N during the
/// first half, every other finger reads `force` N.
fn synthetic(
    method: &str,
    seed: u64,
    secs: f64,
    rot_deg: f64,
    shift_m: f64,
    lost: &[usize],
    force: f64,
) -> RunData {
    let n_pose = (secs * 100.0) as usize;
    let n_tip = (secs * 1000.0) as usize;
    let t: Vec<f64> = (0..n_pose).map(|k| k as f64 * 0.01).collect();
    let desired: Vec<Isometry3<f64>> = t
        .iter()
        .map(|&tk| {
            Isometry3::from_parts(
                Translation3::new(0.1 + 0.01 * tk, 0.0, 0.05),
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.05 * tk),
            )
        })
        .collect();
    // body-frame rotation about z: the x axis turns by exactly rot_deg, whatever the desired pose
    let actual: Vec<Isometry3<f64>> = desired
        .iter()
        .map(|d| {
            let mut a = d * Isometry3::rotation(Vector3::z() * rot_deg.to_radians());
            a.translation.vector += Vector3::new(0.0, shift_m, 0.0);
            a
        })
        .collect();
    let tip_t: Vec<f64> = (0..n_tip).map(|k| k as f64 * 0.001).collect();
    let tip_forces = tip_t
        .iter()
        .map(|&tk| {
            (0..4)
                .map(|i| {
                    if lost.contains(&i) && tk < secs / 2.0 {
                        Vector3::zeros()
                    } else {
                        Vector3::new(0.0, 0.0, force)
                    }
                })
                .collect()
        })
        .collect();
    RunData {
        label: RunLabel {
            source: format!("{method}-{seed}.mcap"),
            object: "obj1".into(),
            task: "task2".into(),
            method: method.into(),
            seed: Some(seed),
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

#[test]
fn constant_10_deg_offset_gives_e_rot_10() {
    let run = synthetic("exploration", 1, 16.0, 10.0, 0.0, &[], 2.0);
    let m = run.metrics(0.5).unwrap();
    assert!(
        (m.e_rot.to_degrees() - 10.0).abs() < 1e-9,
        "{}",
        m.e_rot.to_degrees()
    );
    assert!(m.e_pos.abs() < 1e-12);
    assert_eq!(m.contact_loss, 0.0);
    assert_eq!(m.pose_samples, 1600);
}

#[test]
fn position_offset_gives_e_pos() {
    let run = synthetic("baseline", 1, 4.0, 0.0, 0.007, &[], 2.0);
    let m = run.metrics(0.5).unwrap();
    assert!((m.e_pos - 0.007).abs() < 1e-12);
    assert!(m.e_rot.abs() < 1e-7);
}

#[test]
fn two_of_four_fingers_lost_half_the_time_gives_25_percent() {
    let run = synthetic("baseline", 1, 16.0, 0.0, 0.0, &[1, 2], 2.0);
    let m = run.metrics(0.5).unwrap();
    assert!((m.contact_loss - 0.25).abs() < 1e-3, "{}", m.contact_loss);
}

#[test]
fn touch_threshold_is_a_strict_inequality_and_configurable() {
    let run = synthetic("baseline", 1, 2.0, 0.0, 0.0, &[], 0.5);
    assert_eq!(run.metrics(0.5).unwrap().contact_loss, 1.0);
    assert_eq!(run.metrics(0.49).unwrap().contact_loss, 0.0);
}

#[test]
fn contact_loss_weights_irregular_samples_by_time() {
    // finger 0 out of touch for the sample that holds 3 s of the 4 s window: 3/4 of 1/2 of the fingers
    let t = [0.0, 1.0, 4.0];
    let on = Vector3::new(1.0, 0.0, 0.0);
    let f = vec![vec![on, on], vec![Vector3::zeros(), on], vec![on, on]];
    let cl = contact_loss(&t, &f, 0.5).unwrap();
    // weights 1, 3, 2 (last = mean period): loss = 3 * 0.5 / 6
    assert!((cl - 0.25).abs() < 1e-12);
}

#[test]
fn tips_outside_the_desired_window_do_not_count() {
    let mut run = synthetic("baseline", 1, 2.0, 0.0, 0.0, &[], 2.0);
    // a pre-grasp phase before the trajectory with no touch: shift the desired times by +1 s and add tips
    for t in &mut run.t {
        *t += 1.0;
    }
    let m = run.metrics(0.5).unwrap();
    // tips cover [0, 2): window [1, 2.99] keeps tips in [1, 2)
    assert_eq!(m.tip_samples, 1000);
    assert_eq!(m.contact_loss, 0.0);
}

#[test]
fn invalid_runs_name_the_field() {
    let mut run = synthetic("baseline", 1, 1.0, 0.0, 0.0, &[], 2.0);
    run.tip_forces[5][2].x = f64::NAN;
    let e = run.metrics(0.5).unwrap_err().to_string();
    assert!(
        e.contains("baseline-1.mcap") && e.contains("/hand/tips[5].force[2]"),
        "{e}"
    );
    let mut run = synthetic("vsf", 1, 1.0, 0.0, 0.0, &[], 2.0);
    run.label.method = "vsf".into();
    assert!(run.metrics(0.5).unwrap_err().to_string().contains("method"));
    let mut run = synthetic("baseline", 1, 1.0, 0.0, 0.0, &[], 2.0);
    run.actual.pop();
    assert!(run
        .metrics(0.5)
        .unwrap_err()
        .to_string()
        .contains("/object/marker"));
}

// ---- Welch's t-test against independent references ----
// Reference values from SciPy 1.17.1 (independent implementation), generated once with:
//   python3 -c "from scipy import stats; r = stats.ttest_ind(A, B, equal_var=False); \
//               print(repr(r.statistic), repr(r.df), repr(r.pvalue))"
// and for summary statistics `stats.ttest_ind_from_stats(m1, s1, n1, m2, s2, n2, equal_var=False)` (df by
// the Welch-Satterthwaite formula in the same script).

fn close(got: f64, want: f64, tol: f64) {
    assert!((got - want).abs() <= tol, "got {got}, want {want}");
}

#[test]
fn welch_wikipedia_example_1() {
    // Wikipedia "Welch's t-test", example 1 (t = -2.46, df = 24.99, p = 0.021)
    let a1 = [
        27.5, 21.0, 19.0, 23.6, 17.0, 17.9, 16.9, 20.1, 21.9, 22.6, 23.1, 19.6, 19.0, 21.7, 21.4,
    ];
    let a2 = [
        27.1, 22.0, 20.8, 23.4, 23.4, 23.5, 25.8, 22.0, 24.8, 20.2, 21.9, 22.1, 22.9, 20.5, 24.4,
    ];
    let w = welch_t_test(&a1, &a2).unwrap();
    close(w.t, -2.455356398286006, 1e-9);
    close(w.df, 24.988529290231416, 1e-9);
    close(w.p, 0.021378001462866992, 1e-6);
}

#[test]
fn welch_r_sleep_textbook_example() {
    // R: t.test(extra ~ group, data = sleep) -> t = -1.8608, df = 17.776, p-value = 0.07939
    let g1 = [0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0];
    let g2 = [1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4];
    let w = welch_t_test(&g1, &g2).unwrap();
    close(w.t, -1.8608134674868526, 1e-9);
    close(w.df, 17.776473516178488, 1e-9);
    close(w.p, 0.0793941401873583, 1e-6);
    // symmetric: swapping the samples flips t only
    let s = welch_t_test(&g2, &g1).unwrap();
    close(s.t, -w.t, 1e-12);
    close(s.p, w.p, 1e-15);
}

#[test]
fn welch_unequal_sizes() {
    let w = welch_t_test(
        &[1.0, 2.0, 3.0, 4.0, 5.0],
        &[2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0],
    )
    .unwrap();
    close(w.t, -2.809757434745082, 1e-9);
    close(w.df, 8.037105751391467, 1e-9);
    close(w.p, 0.02274725527967092, 1e-6);
}

#[test]
fn welch_on_the_papers_table_1() {
    // obj 1, task 2, e_rot: baseline 16.108 +- 2.249 (n = 9), exploration 10.873 +- 0.792 (n = 10)
    let w = welch_from_moments((16.108, 2.249, 9), (10.873, 0.792, 10)).unwrap();
    close(w.t, 6.623258689081249, 1e-9);
    close(w.df, 9.777198509876232, 1e-9);
    close(w.p, 6.566248211281194e-05, 1e-9);
    assert!(w.significant());
    // obj 1, task 1, e_pos: 0.561 +- 0.069 (n = 9) vs 0.581 +- 0.087 (n = 10): not significant
    let w = welch_from_moments((0.561, 0.069, 9), (0.581, 0.087, 10)).unwrap();
    close(w.t, -0.557733071755342, 1e-9);
    close(w.df, 16.764149164881598, 1e-9);
    close(w.p, 0.5843983411600387, 1e-6);
    assert!(!w.significant());
}

// ---- grouping, tables ----

fn record(run: &RunData) -> RunRecord {
    RunRecord::from_run(run, 0.5).unwrap()
}

/// An exploration run of 2 s: rotation error 2 + 0.1 seed deg, 2 mm off, no contact lost.
fn good_exploration(seed: u64) -> RunData {
    synthetic(
        "exploration",
        seed,
        2.0,
        2.0 + 0.1 * seed as f64,
        0.002,
        &[],
        2.0,
    )
}

fn small_experiment() -> Evaluation {
    let mut runs = Vec::new();
    for seed in 0..4u64 {
        // exploration: small rotation error, no loss; baseline: larger error and one lost finger
        let e = good_exploration(seed);
        let b = synthetic(
            "baseline",
            seed,
            2.0,
            8.0 + 0.5 * seed as f64,
            0.002,
            &[seed as usize % 4],
            2.0,
        );
        runs.push(record(&e));
        runs.push(record(&b));
    }
    let mut failed = synthetic("baseline", 9, 2.0, 40.0, 0.05, &[0, 1, 2], 2.0);
    failed.label.failed = true;
    failed.label.failure_reason = Some("object dropped".into());
    runs.push(record(&failed));
    build_evaluation(runs, Vec::new(), 0.5)
}

#[test]
fn groups_exclude_failed_runs_and_mark_the_better_side() {
    let ev = small_experiment();
    let b = ev.group("obj1", "task2", "baseline").unwrap();
    assert_eq!((b.n_runs, b.n_failed), (5, 1));
    let s = b.summary(Metric::ERot);
    assert_eq!(s.n, 4);
    close(s.mean.unwrap().to_degrees(), 8.75, 1e-9);
    let c = ev.comparison("obj1", "task2", Metric::ERot).unwrap();
    assert_eq!(c.better.as_deref(), Some("exploration"));
    assert!(c.welch.unwrap().t < 0.0);
    // identical position offsets in both groups: zero variance on both sides, p undefined
    let c = ev.comparison("obj1", "task2", Metric::EPos).unwrap();
    assert!(c.welch.is_none() && c.better.is_none());
    // contact loss: exploration 0 in every run, baseline 12.5 % in every run: zero variance both sides
    assert!(ev
        .comparison("obj1", "task2", Metric::ContactLoss)
        .unwrap()
        .welch
        .is_none());

    let md = ev.to_markdown();
    assert!(md.contains("**2.150 ± 0.129**"), "{md}");
    assert!(md.contains("| obj1 | task2 |"));
    let json = ev.to_json();
    let text = serde_json::to_string(&json).unwrap();
    assert!(!text.contains("NaN"));
    assert_eq!(json["version"], 1);
    assert_eq!(json["runs"].as_array().unwrap().len(), 9);
    let epos = json["comparisons"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["metric"] == "e_pos")
        .unwrap();
    assert!(epos["p"].is_null());
    let csv = ev.to_csv();
    assert_eq!(csv.lines().count(), 2);
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let col = |name: &str| row[head.iter().position(|h| *h == name).unwrap()];
    let p: f64 = col("e_rot_p").parse().unwrap();
    close(
        p,
        ev.comparison("obj1", "task2", Metric::ERot)
            .unwrap()
            .welch
            .unwrap()
            .p,
        0.0,
    );
    assert_eq!(col("e_rot_better"), "exploration");
    assert_eq!(col("e_pos_p"), "");
    assert_eq!((col("failures_baseline"), col("n_baseline")), ("1", "4"));
}

/// A baseline that fails every run has no t-test, but the failure counts are compared (Fisher's exact test,
/// 0/10 vs 10/10: p = 2 / C(20, 10)) in every output.
#[test]
fn failure_counts_are_tested_where_no_t_test_is_defined() {
    let mut runs = Vec::new();
    for seed in 0..10u64 {
        runs.push(record(&good_exploration(seed)));
        let mut b = synthetic("baseline", seed, 2.0, 9.0, 0.002, &[0], 2.0);
        b.label.failed = true;
        runs.push(record(&b));
    }
    let ev = build_evaluation(runs, Vec::new(), 0.5);
    assert!(ev.comparisons.iter().all(|c| c.welch.is_none()));
    let f = &ev.failure_tests[0];
    assert_eq!((f.exploration, f.baseline), ((0, 10), (10, 10)));
    close(f.p.unwrap(), 2.0 / 184_756.0, 1e-15);
    assert_eq!(f.better.as_deref(), Some("exploration"));
    let md = ev.to_markdown();
    assert!(
        md.contains("| obj1 | task2 | 10/10 | 0/10 | 1.08e-5 | * (exploration better) |"),
        "{md}"
    );
    let json = ev.to_json();
    assert_eq!(json["failure_tests"][0]["better"], "exploration");
    assert_eq!(json["failure_tests"][0]["baseline_failed"], 10);
    let csv = ev.to_csv();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let col = |name: &str| row[head.iter().position(|h| *h == name).unwrap()];
    close(col("failures_p").parse().unwrap(), 2.0 / 184_756.0, 1e-18);
    assert_eq!(col("failures_better"), "exploration");
    // the same counts on both sides: p = 1, no better side
    let same = build_evaluation(
        vec![
            record(&synthetic("exploration", 1, 1.0, 5.0, 0.0, &[], 2.0)),
            record(&synthetic("baseline", 1, 1.0, 5.0, 0.0, &[], 2.0)),
        ],
        Vec::new(),
        0.5,
    );
    close(same.failure_tests[0].p.unwrap(), 1.0, 1e-12);
    assert!(same.failure_tests[0].better.is_none());
}

#[test]
fn all_runs_failed_and_single_runs_give_no_statistics() {
    let mut a = synthetic("baseline", 1, 1.0, 5.0, 0.0, &[], 2.0);
    a.label.failed = true;
    let b = synthetic("exploration", 1, 1.0, 5.0, 0.0, &[], 2.0);
    let ev = build_evaluation(vec![record(&a), record(&b)], Vec::new(), 0.5);
    let g = ev.group("obj1", "task2", "baseline").unwrap();
    assert_eq!(g.summary(Metric::ERot).mean, None);
    assert_eq!(
        ev.group("obj1", "task2", "exploration")
            .unwrap()
            .summary(Metric::ERot)
            .std,
        None
    );
    assert!(ev.comparisons.iter().all(|c| c.welch.is_none()));
    let md = ev.to_markdown();
    assert!(md.contains("(n=1)") && md.contains(" - |"), "{md}");
    let text = serde_json::to_string(&ev.to_json()).unwrap();
    assert!(!text.contains("NaN"));
    // the figures still draw
    hx::eval::figures::fig7_svg(&ev).unwrap();
    hx::eval::figures::fig8_svg(&ev, "obj1", "task2").unwrap();
}

#[test]
fn outputs_are_written_and_deterministic() {
    let ev = small_experiment();
    let d1 = tempfile::tempdir().unwrap();
    let d2 = tempfile::tempdir().unwrap();
    let w = hx::eval::write_outputs(&ev, d1.path(), &Default::default()).unwrap();
    hx::eval::write_outputs(&ev, d2.path(), &Default::default()).unwrap();
    // the five outputs, and the paper's Table I beside this one (the small experiment is obj1 task 2)
    assert_eq!(w.written.len(), 6);
    assert!(w.not_drawn.is_empty(), "{:?}", w.not_drawn);
    for name in [
        "table1.md",
        "table1.csv",
        "table1.json",
        "fig7.svg",
        "fig8.svg",
        "table1-paper.md",
    ] {
        let a = std::fs::read(d1.path().join(name)).unwrap();
        assert_eq!(a, std::fs::read(d2.path().join(name)).unwrap(), "{name}");
    }
    let svg = std::fs::read_to_string(d1.path().join("fig7.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(
        svg.contains("\n*\n</text>"),
        "asterisk for the significant e_rot"
    );
    let paper = std::fs::read_to_string(d1.path().join("table1-paper.md")).unwrap();
    assert!(
        paper.contains("| obj1 | task2 | e_rot (deg) | 16.108 ± 2.249 | **10.873 ± 0.792** |"),
        "{paper}"
    );
    assert!(
        !paper.contains("| obj2 |"),
        "only the cases the runs have: {paper}"
    );
}

// ---- run logs and the CLI ----

#[test]
fn run_log_round_trip_gives_the_same_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let run = synthetic("baseline", 3, 2.0, 10.0, 0.004, &[1, 2], 2.0);
    let p = dir.path().join("run.mcap");
    hx::eval::write_run_log(&p, &run).unwrap();
    let back = hx::eval::read_run(&p).unwrap();
    assert_eq!(
        (
            back.label.object.as_str(),
            back.label.task.as_str(),
            back.label.method.as_str()
        ),
        ("obj1", "task2", "baseline")
    );
    assert_eq!(back.label.seed, Some(3));
    assert!(!back.label.failed);
    let (a, b) = (run.metrics(0.5).unwrap(), back.metrics(0.5).unwrap());
    close(b.e_rot, a.e_rot, 1e-9);
    close(b.e_pos, a.e_pos, 1e-12);
    close(b.contact_loss, a.contact_loss, 1e-12);
}

#[test]
fn run_log_without_required_metadata_names_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.mcap");
    let mut info = hx::log::RunInfo::new("test");
    info.extra.insert("object".into(), "obj1".into());
    info.extra.insert("task".into(), "task1".into());
    info.extra.insert("method".into(), "exploration".into());
    hx::log::LogWriter::create(&p, &info)
        .unwrap()
        .finish()
        .unwrap();
    let e = hx::eval::read_run(&p).unwrap_err().to_string();
    assert!(
        e.contains("bad.mcap") && e.contains("hx.run.outcome"),
        "{e}"
    );
}

#[test]
fn cli_skips_a_corrupted_log_names_it_and_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for seed in 0..3u64 {
        for (method, rot) in [("exploration", 2.0), ("baseline", 9.0)] {
            let run = synthetic(method, seed, 1.0, rot + seed as f64 * 0.3, 0.001, &[], 2.0);
            let p = dir.path().join(format!("{method}-{seed}.mcap"));
            hx::eval::write_run_log(&p, &run).unwrap();
            files.push(p);
        }
    }
    // a truncated copy of a good log
    let good = std::fs::read(&files[0]).unwrap();
    let bad = dir.path().join("corrupted.mcap");
    std::fs::write(&bad, &good[..good.len() / 2]).unwrap();
    files.insert(2, bad);
    let out = dir.path().join("results");
    let r = assert_cmd::Command::cargo_bin("hx")
        .unwrap()
        .arg("evaluate")
        .args(&files)
        .arg("--out")
        .arg(&out)
        .arg("--json")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("corrupted.mcap"), "{stderr}");
    let json: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(json["runs"].as_array().unwrap().len(), 6);
    assert_eq!(
        json["skipped"][0]["file"].as_str().unwrap(),
        bad_name(&files[2])
    );
    for name in [
        "table1.md",
        "table1.csv",
        "table1.json",
        "fig7.svg",
        "fig8.svg",
    ] {
        assert!(out.join(name).exists(), "{name}");
    }
    let md = std::fs::read_to_string(out.join("table1.md")).unwrap();
    assert!(md.contains("corrupted.mcap"));
    // e_rot: exploration significantly better -> bold exploration cell
    let c = json["comparisons"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["metric"] == "e_rot")
        .unwrap();
    assert_eq!(c["better"], "exploration");
    // bad usage exits 2
    let r = assert_cmd::Command::cargo_bin("hx")
        .unwrap()
        .args(["evaluate", "--touch-threshold", "-1"])
        .arg(&files[0])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
}

fn bad_name(p: &std::path::Path) -> String {
    p.display().to_string()
}

#[test]
fn late_outcome_record_wins_and_failed_runs_may_lack_channels() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("dropped.mcap");
    let mut info = hx::log::RunInfo::new("test");
    for (k, v) in [
        ("object", "obj2"),
        ("task", "task2"),
        ("method", "baseline"),
        ("outcome", "success"),
    ] {
        info.extra.insert(k.into(), v.into());
    }
    let mut w = hx::log::LogWriter::create_json(&p, &info).unwrap();
    let ch = w
        .channel::<hx::log::msg::Pose>(hx::log::msg::OBJECT_DESIRED)
        .unwrap();
    w.write(
        ch,
        0.0,
        &hx::log::msg::Pose::from_isometry(0.0, &Isometry3::identity()),
    )
    .unwrap();
    let late = [("outcome", "failure"), ("failure_reason", "object dropped")]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    w.metadata(hx::eval::read::OUTCOME_METADATA, late).unwrap();
    w.finish().unwrap();
    let run = hx::eval::read_run(&p).unwrap();
    assert!(run.label.failed);
    assert_eq!(run.label.failure_reason.as_deref(), Some("object dropped"));
    let rec = record(&run);
    assert!(rec.metrics.is_none());
    let ev = build_evaluation(vec![rec], Vec::new(), 0.5);
    assert_eq!(ev.group("obj2", "task2", "baseline").unwrap().n_failed, 1);
    assert!(
        ev.to_markdown()
            .contains("| obj2 | task2 | - | - | - | - | - | - | 1 | - | 0 | - |"),
        "{}",
        ev.to_markdown()
    );
}

#[test]
fn cli_with_no_valid_input_or_no_successful_run_writes_nothing_and_fails() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("results");
    // no readable log
    let bad = dir.path().join("garbage.mcap");
    std::fs::write(&bad, b"not an mcap file").unwrap();
    let r = assert_cmd::Command::cargo_bin("hx")
        .unwrap()
        .arg("evaluate")
        .arg(&bad)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("garbage.mcap") && stderr.contains("nothing written"),
        "{stderr}"
    );
    assert!(!out.exists());
    assert!(r.stdout.is_empty());
    // readable logs, every run failed
    let mut files = Vec::new();
    for seed in 0..2u64 {
        let mut run = synthetic("baseline", seed, 1.0, 9.0, 0.001, &[], 2.0);
        run.label.failed = true;
        run.label.failure_reason = Some("object dropped".into());
        let p = dir.path().join(format!("failed-{seed}.mcap"));
        hx::eval::write_run_log(&p, &run).unwrap();
        files.push(p);
    }
    let r = assert_cmd::Command::cargo_bin("hx")
        .unwrap()
        .arg("evaluate")
        .args(&files)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("none of the 2 evaluated runs succeeded"),
        "{stderr}"
    );
    assert!(!out.exists());
}

// ---- figures fit for a column ----

/// The SVG's physical width (inches) and viewBox width (user units) of its root element.
fn svg_size(svg: &str) -> (f64, f64) {
    let root = &svg[..svg.find('>').unwrap()];
    let attr = |name: &str| {
        let at = root.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
        root[at..at + root[at..].find('"').unwrap()].to_string()
    };
    let width = attr("width");
    let inches: f64 = width.strip_suffix("in").unwrap().parse().unwrap();
    let view: Vec<f64> = attr("viewBox")
        .split(' ')
        .map(|v| v.parse().unwrap())
        .collect();
    (inches, view[2])
}

/// Every `font-size="N"` in the SVG, in points at its physical width.
fn font_sizes_pt(svg: &str) -> Vec<f64> {
    let (inches, units) = svg_size(svg);
    let pt_per_unit = inches * 72.0 / units;
    svg.split("font-size=\"")
        .skip(1)
        .map(|s| s[..s.find('"').unwrap()].parse::<f64>().unwrap() * pt_per_unit)
        .collect()
}

/// Black 2-unit strokes: Fig. 7's error bars (axes and grid are thinner or grey).
fn error_bar_strokes(svg: &str) -> usize {
    svg.matches("stroke=\"#000000\" stroke-width=\"2\"").count()
}

#[test]
fn figures_are_one_column_wide_with_text_of_at_least_7_pt_and_subscripts() {
    let ev = small_experiment();
    for (name, svg) in [
        ("fig7", hx::eval::figures::fig7_svg(&ev).unwrap()),
        (
            "fig8",
            hx::eval::figures::fig8_svg(&ev, "obj1", "task2").unwrap(),
        ),
    ] {
        let (inches, units) = svg_size(&svg);
        assert_eq!(inches, 3.5, "{name}");
        assert_eq!(units, hx::eval::figures::FIG_WIDTH as f64, "{name}");
        let sizes = font_sizes_pt(&svg);
        assert!(sizes.len() > 10, "{name}: {} font sizes", sizes.len());
        let smallest = sizes.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(smallest >= 7.0, "{name}: text of {smallest} pt");
    }
    let fig7 = hx::eval::figures::fig7_svg(&ev).unwrap();
    for sub in ["pos", "rot"] {
        assert!(
            fig7.contains(&format!(
                "e<tspan dy=\"4\" font-size=\"14\">{sub}</tspan><tspan dy=\"-4\"> ["
            )),
            "e_{sub} with a subscript and its unit"
        );
    }
    assert!(fig7.contains("[cm]") && fig7.contains("[deg]") && fig7.contains("[%]"));
    assert!(!fig7.contains("e_pos") && !fig7.contains("e_rot"));
    // four runs per group: error bars and Fig. 8's std bands are drawn
    assert!(error_bar_strokes(&fig7) > 0);
    assert!(hx::eval::figures::fig8_svg(&ev, "obj1", "task2")
        .unwrap()
        .contains("<polygon"));
}

#[test]
fn one_run_per_group_draws_no_error_bars_and_no_bands() {
    let runs = vec![
        record(&good_exploration(0)),
        record(&synthetic("baseline", 0, 2.0, 8.0, 0.002, &[], 2.0)),
    ];
    let ev = build_evaluation(runs, Vec::new(), 0.5);
    let fig7 = hx::eval::figures::fig7_svg(&ev).unwrap();
    assert!(fig7.contains("<rect"), "the bars are drawn");
    assert_eq!(error_bar_strokes(&fig7), 0, "no error bar at n = 1");
    let fig8 = hx::eval::figures::fig8_svg(&ev, "obj1", "task2").unwrap();
    assert!(
        fig8.contains("(n=1)") && !fig8.contains("<polygon"),
        "no band at n = 1"
    );
}

#[test]
fn empty_figures_are_not_written_and_say_why() {
    let mut a = synthetic("baseline", 1, 1.0, 5.0, 0.0, &[], 2.0);
    a.label.failed = true;
    let ev = build_evaluation(vec![record(&a)], Vec::new(), 0.5);
    let dir = tempfile::tempdir().unwrap();
    let out = hx::eval::write_outputs(&ev, dir.path(), &Default::default()).unwrap();
    assert!(!dir.path().join("fig7.svg").exists());
    assert!(!dir.path().join("fig8.svg").exists());
    assert_eq!(out.not_drawn.len(), 2, "{:?}", out.not_drawn);
    assert!(out.not_drawn[0].starts_with("fig7.svg not drawn: "));
    assert!(out.not_drawn[1].contains("fig8.svg not drawn: no successful run of obj1 / task2"));
    // a requested case without runs is not drawn either
    let ev = small_experiment();
    let fig8 = hx::eval::Fig8Case {
        object: Some("obj9".into()),
        task: Some("task2".into()),
    };
    let out = hx::eval::write_outputs(&ev, dir.path(), &fig8).unwrap();
    assert!(dir.path().join("fig7.svg").exists() && !dir.path().join("fig8.svg").exists());
    assert!(
        out.not_drawn[0].contains("obj9 / task2"),
        "{:?}",
        out.not_drawn
    );
}
