use super::*;

fn case(index: usize, finished: bool, mu: Option<f64>, method_ok: bool) -> Case {
    let finger = |name: &str, thumb: bool, err: f64| FingerResult {
        name: name.into(),
        thumb,
        normal_error_rad: Some(err),
        mu_status: if mu.is_some() {
            "identified"
        } else {
            "unidentified"
        }
        .into(),
        mu,
        mu_lower_bound: None,
        mu_error: mu.map(|m| m - 0.5),
    };
    Case {
        index,
        object: format!("o{}", index / 2),
        family: "prism".into(),
        seed: (index % 2) as u64,
        true_mu: 0.5,
        exploration: if finished {
            Exploration {
                finished: true,
                stop_reason: None,
                fingers: vec![finger("index", false, 0.1), finger("thumb", true, 0.3)],
                mu,
                trials: Some(3),
                sim_time_s: Some(9.0),
                holdable: Some(index % 4 != 1),
            }
        } else {
            Exploration::stopped("exploration stopped: finger index lost touch, at t = 1 s".into())
        },
        method: if !finished {
            Manipulation::not_run()
        } else if method_ok {
            Manipulation::success(0.01, 0.1, 0.0)
        } else {
            Manipulation::failed("object lost".into())
        },
        baseline: Manipulation::success(0.02, 0.2, 0.0),
    }
}

fn file(cases: Vec<Case>, shard: Option<Shard>) -> BenchmarkFile {
    BenchmarkFile::new(
        SuiteInfo {
            source: "test".into(),
            objects: (0..2)
                .map(|i| SuiteObjectInfo {
                    name: format!("o{i}"),
                    family: "prism".into(),
                    mu: 0.5,
                })
                .collect(),
            seeds: vec![0, 1],
        },
        Settings {
            task: "task2".into(),
            dmp: "d".into(),
            task_duration_s: 1.0,
            fidelity: "articulated".into(),
            tip_position: "contact-point".into(),
            explore: "default".into(),
            gfo_f_min_n: 3.0,
            gfo_f_max_n: 10.0,
            vsf_squeeze_per_weight: 3.0,
            lift_height_m: 0.05,
            touch_threshold_n: 0.5,
        },
        shard,
        cases,
        1.0,
    )
}

#[test]
fn summary_counts_what_the_cases_say() {
    let cases = vec![
        case(0, true, Some(0.35), true),
        case(1, true, None, false),
        case(2, false, None, false),
        case(3, true, Some(0.52), true),
    ];
    let s = Summary::of(&cases);
    assert_eq!((s.cases, s.explorations_finished), (4, 3));
    assert_eq!(s.normal_error_rad.n, 6);
    assert_eq!(s.thumb_normal_error_rad.median, Some(0.3));
    assert_eq!((s.mu_identified, s.mu_unidentified), (4, 2));
    assert_eq!(s.mu_below_truth, 2); // 0.35 is 0.15 below 0.5, for both fingers of case 0
    assert_eq!((s.method.runs, s.method.successes), (3, 2));
    assert_eq!((s.baseline.runs, s.baseline.successes), (4, 4));
    assert_eq!(s.baseline_on_explored.runs, 3);
    // case 1's grasp cannot hold the object under the truth: the rates on holdable grasps leave it out
    assert_eq!((s.holdable, s.not_holdable), (2, 1));
    assert_eq!(
        (s.method_on_holdable.runs, s.method_on_holdable.successes),
        (2, 2)
    );
    assert_eq!(s.baseline_on_holdable.runs, 2);
    let md = to_markdown(&file(cases.clone(), None));
    assert!(
        md.contains("o0 seed 1, method: object lost (its initial contacts cannot hold the object at rest under the truth)"),
        "{md}"
    );
    assert!(md.contains("| 2 / 1 / 0 |"), "{md}");
    assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0, 5.0], 0.9), Some(4.6));
    assert_eq!(quantile(&[], 0.5), None);
    let csv = to_csv(&file(cases, None));
    assert_eq!(csv.lines().count(), 5);
    assert!(csv.lines().next().unwrap().contains(",model_mu,holdable,"));
    assert!(
        csv.lines().nth(2).unwrap().contains(",false,failed,"),
        "{csv}"
    );
    assert!(csv.lines().nth(3).unwrap().contains(",,not_run,"), "{csv}");
    assert!(csv.contains("\"exploration stopped: finger index lost touch, at t = 1 s\""));
    assert!(csv.lines().nth(2).unwrap().contains(",unidentified,"));
    // a measured lower bound is written as such, never as an estimate
    let mut bounded = case(1, true, None, false);
    for f in &mut bounded.exploration.fingers {
        f.mu_status = "lower_bound".into();
        f.mu_lower_bound = Some(0.75);
    }
    let csv = to_csv(&file(vec![bounded], None));
    assert!(csv.lines().nth(1).unwrap().contains(",>=0.75,"), "{csv}");
}

#[test]
fn merge_rejects_missing_duplicate_and_foreign_shards() {
    let all = vec![
        case(0, true, Some(0.5), true),
        case(1, true, None, false),
        case(2, false, None, false),
        case(3, true, Some(0.52), true),
    ];
    let dir = tempfile::tempdir().unwrap();
    let put = |name: &str, f: &BenchmarkFile| {
        let d = dir.path().join(name);
        write_outputs(f, &d).unwrap();
        d
    };
    let s0 = Shard { index: 0, count: 2 };
    let s1 = Shard { index: 1, count: 2 };
    let a = put("a", &file(vec![all[0].clone(), all[2].clone()], Some(s0)));
    let b = put("b", &file(vec![all[1].clone(), all[3].clone()], Some(s1)));
    let merged = merge(&[b.clone(), a.clone()]).unwrap();
    let whole = file(all.clone(), None);
    assert_eq!(merged.cases, whole.cases);
    assert_eq!(merged.summary, whole.summary);
    assert_eq!(merged.wall_time_s, 2.0);
    let e = merge(std::slice::from_ref(&a)).unwrap_err().to_string();
    assert!(e.contains("shard 1/2 missing"), "{e}");
    let e = merge(&[a.clone(), a.clone(), b.clone()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("each shard once"), "{e}");
    // A version-1 file (before `holdable` and `tip_position`) is read with `holdable` unknown and the
    // contact point; shards of two versions are not merged.
    let v1 = dir.path().join("v1");
    std::fs::create_dir_all(&v1).unwrap();
    let mut j: serde_json::Value =
        serde_json::to_value(file(vec![all[1].clone(), all[3].clone()], Some(s1))).unwrap();
    j["version"] = 1.into();
    j["settings"]
        .as_object_mut()
        .unwrap()
        .remove("tip_position");
    for c in j["cases"].as_array_mut().unwrap() {
        c["exploration"].as_object_mut().unwrap().remove("holdable");
    }
    for k in [
        "holdable",
        "not_holdable",
        "method_on_holdable",
        "baseline_on_holdable",
    ] {
        j["summary"].as_object_mut().unwrap().remove(k);
    }
    std::fs::write(
        v1.join("benchmark.json"),
        serde_json::to_string(&j).unwrap(),
    )
    .unwrap();
    let old = BenchmarkFile::read(&v1).unwrap();
    assert!(old.cases.iter().all(|c| c.exploration.holdable.is_none()));
    assert_eq!(old.settings.tip_position, "contact-point");
    let e = merge(&[a.clone(), v1]).unwrap_err().to_string();
    assert!(e.contains("version"), "{e}");
    // A shard whose cases are not its own is refused when read.
    let wrong = put("w", &file(vec![all[1].clone()], Some(s0)));
    let e = merge(&[wrong, b]).unwrap_err().to_string();
    assert!(e.contains("cases") && e.contains("shard 0/2"), "{e}");
}
