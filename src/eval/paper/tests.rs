use super::*;
use crate::eval::stats::WelchTest;
use crate::eval::table::{Comparison, GroupStats};

fn summary(mean: Option<f64>, n: usize) -> Summary {
    Summary {
        n,
        mean,
        std: mean.map(|m| 0.1 * m),
    }
}

fn group(object: &str, method: &str, cl: Option<f64>, failed: usize) -> GroupStats {
    GroupStats {
        object: object.into(),
        task: "task2".into(),
        method: method.into(),
        n_runs: 10,
        n_failed: failed,
        metrics: [
            summary(cl, 10 - failed),
            summary(Some(0.1), 10),
            summary(Some(0.005), 10),
        ],
    }
}

fn comparison(object: &str, metric: Metric, p: Option<f64>, better: Option<&str>) -> Comparison {
    Comparison {
        object: object.into(),
        task: "task2".into(),
        metric,
        welch: p.map(|p| WelchTest {
            t: -3.0,
            df: 17.0,
            p,
        }),
        better: better.map(String::from),
    }
}

/// obj1 task 2 as the paper has it (contact loss: exploration lower, significant), obj2 task 2 with hx's
/// baseline failing every run (no mean: direction and significance undefined), obj3 task 2 reversed
/// (exploration higher, not significant where the paper's is).
fn evaluation() -> Evaluation {
    let mut groups = vec![
        group("obj1", "baseline", Some(0.3), 0),
        group("obj1", "exploration", Some(0.03), 0),
        group("obj2", "baseline", None, 10),
        group("obj2", "exploration", Some(0.0), 0),
        group("obj3", "baseline", Some(0.1), 1),
        group("obj3", "exploration", Some(0.2), 0),
    ];
    groups.sort_by(|a, b| (&a.object, &a.method).cmp(&(&b.object, &b.method)));
    let mut comparisons = Vec::new();
    for m in Metric::ALL {
        let first = m == Metric::ContactLoss;
        comparisons.push(comparison(
            "obj1",
            m,
            Some(if first { 1e-6 } else { 0.5 }),
            first.then_some("exploration"),
        ));
        comparisons.push(comparison("obj2", m, None, None));
        comparisons.push(comparison("obj3", m, Some(0.3), None));
    }
    Evaluation {
        touch_threshold: 0.1,
        runs: Vec::new(),
        skipped: Vec::new(),
        groups,
        comparisons,
        failure_tests: Vec::new(),
    }
}

#[test]
fn the_embedded_table_is_the_papers_in_si() {
    let t = PaperTable::embedded().unwrap();
    assert_eq!(t.rows.len(), 6);
    let r = t
        .rows
        .iter()
        .find(|r| r.object == "obj1" && r.task == "task2")
        .unwrap();
    // Table I: 11.554 +- 8.469 % vs 2.789 +- 5.673 % (bold), 16.108 vs 10.873 deg (bold), 0.649 vs 0.645 cm
    assert!((r.contact_loss.baseline[0] - 0.11554).abs() < 1e-12);
    assert!((r.e_rot.exploration[0].to_degrees() - 10.873).abs() < 1e-9);
    assert!((r.e_pos.baseline[0] - 0.00649).abs() < 1e-12);
    assert!(r.contact_loss.significant && r.e_rot.significant && !r.e_pos.significant);
    assert_eq!((r.failures.baseline, r.failures.exploration), (1, 0));
    let total: usize = t.rows.iter().map(|r| r.failures.baseline).sum();
    assert_eq!(total, 4);
    assert_eq!(
        t.rows
            .iter()
            .find(|r| r.task == "task1" && r.object == "obj1")
            .unwrap()
            .repetitions,
        9
    );
}

#[test]
fn a_bad_table_names_the_field() {
    let good = PAPER_TABLE1;
    let e = PaperTable::from_json_str("t.json", &good.replace("hx.paper_table1", "hx.contact"))
        .unwrap_err();
    assert!(e.to_string().contains("kind"), "{e}");
    let e =
        PaperTable::from_json_str("t.json", &good.replacen("0.03752", "-0.03752", 1)).unwrap_err();
    assert!(
        e.to_string().contains("rows[0].contact_loss.baseline"),
        "{e}"
    );
    let e = PaperTable::from_json_str("t.json", &good.replacen("\"task2\"", "\"task1\"", 1))
        .unwrap_err();
    assert!(e.to_string().contains("rows[1]"), "{e}");
    assert!(PaperTable::from_json_str("t.json", "{").is_err());
}

#[test]
fn cells_agree_differ_or_are_undefined() {
    let c = compare(&evaluation(), &PaperTable::embedded().unwrap()).unwrap();
    // the three task-2 rows hx has runs of, three metrics each; no task-1 row
    assert_eq!(c.cells.len(), 9);
    assert_eq!(c.failures.len(), 3);
    let cell = |o: &str, m: Metric| {
        c.cells
            .iter()
            .find(|x| x.object == o && x.metric == m)
            .unwrap()
    };
    let a = cell("obj1", Metric::ContactLoss);
    assert_eq!(
        (a.direction, a.significance),
        (Agreement::Agrees, Agreement::Agrees)
    );
    // e_pos: the paper's exploration is lower (0.645 < 0.649 cm), hx's equal (0.005 both): differs
    let a = cell("obj1", Metric::EPos);
    assert_eq!(a.direction, Agreement::Differs);
    // not significant in both
    assert_eq!(a.significance, Agreement::Agrees);
    let a = cell("obj2", Metric::ContactLoss);
    assert_eq!(
        (a.direction, a.significance),
        (Agreement::Undefined, Agreement::Undefined)
    );
    let a = cell("obj3", Metric::ContactLoss);
    assert_eq!(
        (a.direction, a.significance),
        (Agreement::Differs, Agreement::Differs)
    );
    // direction defined in 8 (obj2's contact loss has no baseline mean; its e_rot and e_pos have): only obj1's
    // contact loss agrees (the equal e_rot and e_pos means have no sign)
    let (agree, defined) = c.count(|x| x.direction);
    assert_eq!((agree, defined), (1, 8));
    // significance defined where hx has a t-test: obj1 and obj3, 3 metrics each. Agree: obj1's contact loss
    // (both significant) and e_pos (neither), obj3's e_pos (neither); the paper's bold e_rot against hx's
    // p = 0.5, and obj3's bold contact loss against p = 0.3, differ
    let (agree, defined) = c.count(|x| x.significance);
    assert_eq!(defined, 6);
    assert_eq!(agree, 3);
    let md = c.to_markdown();
    assert!(
        md.contains("| obj1 | task2 | contact loss (%) | 11.554 ± 8.469 | **2.789 ± 5.673** |"),
        "{md}"
    );
    assert!(
        md.contains("| obj2 | task2 | 2 of 10 | 0 of 10 | 10 of 10 | 0 of 10 |"),
        "{md}"
    );
    assert!(
        md.contains("| all | | 4 of 30 | 0 of 30 | 11 of 30 | 0 of 30 |"),
        "{md}"
    );
}

#[test]
fn no_case_of_the_paper_no_comparison() {
    let mut ev = evaluation();
    for g in &mut ev.groups {
        g.object = format!("prism-{}", g.object);
    }
    assert!(compare(&ev, &PaperTable::embedded().unwrap()).is_none());
}
