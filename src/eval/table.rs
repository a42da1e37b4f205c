//! Grouping runs by object x task x method, the method-vs-baseline comparisons, and Table I as markdown,
//! CSV and JSON.

use super::metrics::{relative_rotation_vectors, RunData, RunLabel, RunMetrics};
use super::stats::{fisher_exact, summarize, welch_t_test, Summary, WelchTest, ALPHA};
use crate::error::Result;
use nalgebra::Vector3;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Version of `table1.json`.
pub const TABLE_VERSION: u32 = 1;

/// The three metrics of Table I. All are "lower is better".
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Metric {
    /// Contact loss, eq. 10 (fraction; percent for humans).
    ContactLoss,
    /// Orientation error e_rot, eq. 11 (rad; degrees for humans).
    ERot,
    /// Position error e_pos, eq. 11 (m; cm for humans).
    EPos,
}

impl Metric {
    /// All metrics in Table I order.
    pub const ALL: [Metric; 3] = [Metric::ContactLoss, Metric::ERot, Metric::EPos];

    /// Machine name (JSON/CSV key).
    pub fn key(self) -> &'static str {
        match self {
            Metric::ContactLoss => "contact_loss",
            Metric::ERot => "e_rot",
            Metric::EPos => "e_pos",
        }
    }

    /// SI unit of the stored value.
    pub fn si_unit(self) -> &'static str {
        match self {
            Metric::ContactLoss => "1",
            Metric::ERot => "rad",
            Metric::EPos => "m",
        }
    }

    /// Unit of the human-facing value.
    pub fn human_unit(self) -> &'static str {
        match self {
            Metric::ContactLoss => "%",
            Metric::ERot => "deg",
            Metric::EPos => "cm",
        }
    }

    /// Factor from the SI value to the human value.
    pub fn human_scale(self) -> f64 {
        match self {
            Metric::ContactLoss => 100.0,
            Metric::ERot => 180.0 / std::f64::consts::PI,
            Metric::EPos => 100.0,
        }
    }

    /// Column title in the table.
    pub fn title(self) -> &'static str {
        match self {
            Metric::ContactLoss => "contact loss (%)",
            Metric::ERot => "e_rot (deg)",
            Metric::EPos => "e_pos (cm)",
        }
    }

    /// The metric's SI value in a run's metrics.
    pub fn of(self, m: &RunMetrics) -> f64 {
        match self {
            Metric::ContactLoss => m.contact_loss,
            Metric::ERot => m.e_rot,
            Metric::EPos => m.e_pos,
        }
    }
}

/// Fig. 8's orientation series of one run: rotation vectors (rad, palm axes) of the desired and actual
/// orientation relative to the first desired orientation, at times since the first desired sample.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationSeries {
    /// Time since the start of the desired trajectory (s).
    pub t: Vec<f64>,
    /// Desired orientation (rotation vector, rad).
    pub desired: Vec<Vector3<f64>>,
    /// Actual orientation (rotation vector, rad).
    pub actual: Vec<Vector3<f64>>,
}

/// One evaluated run: its labels, failure and metrics (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// Which run this is (its log file) and how it ended.
    pub label: RunLabel,
    /// Metrics; always present for successful runs, present for failed runs when computable (failed runs
    /// are never averaged).
    pub metrics: Option<RunMetrics>,
    /// Orientation series for Fig. 8 (successful runs with pose samples).
    pub orientation: Option<OrientationSeries>,
}

impl RunRecord {
    /// Evaluates one run with touch threshold `a_f` (N). A successful run whose metrics cannot be computed
    /// is an error (naming the source); a failed run then just has no metrics.
    pub fn from_run(run: &RunData, a_f: f64) -> Result<RunRecord> {
        let metrics = match run.metrics(a_f) {
            Ok(m) => Some(m),
            Err(e) if !run.label.failed => return Err(e),
            Err(_) => None,
        };
        let orientation = match (run.label.failed, run.desired.first()) {
            (false, Some(d0)) => Some(OrientationSeries {
                t: run.t.iter().map(|t| t - run.t[0]).collect(),
                desired: relative_rotation_vectors(&run.desired, d0),
                actual: relative_rotation_vectors(&run.actual, d0),
            }),
            _ => None,
        };
        Ok(RunRecord {
            label: run.label.clone(),
            metrics,
            orientation,
        })
    }
}

/// Statistics of one object x task x method group (SI values).
#[derive(Debug, Clone, PartialEq)]
pub struct GroupStats {
    /// Object name.
    pub object: String,
    /// Task name.
    pub task: String,
    /// Method.
    pub method: String,
    /// Runs in the group.
    pub n_runs: usize,
    /// Failed runs.
    pub n_failed: usize,
    /// Summaries over successful runs, in [`Metric::ALL`] order.
    pub metrics: [Summary; 3],
}

impl GroupStats {
    /// Summary of one metric.
    pub fn summary(&self, m: Metric) -> &Summary {
        &self.metrics[m as usize]
    }
}

/// Exploration vs baseline on one metric for one object x task case.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Object name.
    pub object: String,
    /// Task name.
    pub task: String,
    /// The metric.
    pub metric: Metric,
    /// Welch's t-test of exploration against baseline (t > 0: exploration higher); `None` when undefined.
    pub welch: Option<WelchTest>,
    /// The significantly better (lower) method, when p < .05.
    pub better: Option<String>,
}

/// Exploration vs baseline on the failure counts of one object x task case (Fisher's exact test).
#[derive(Debug, Clone, PartialEq)]
pub struct FailureTest {
    /// Object name.
    pub object: String,
    /// Task name.
    pub task: String,
    /// Failed and total runs with exploration.
    pub exploration: (usize, usize),
    /// Failed and total runs of the baseline.
    pub baseline: (usize, usize),
    /// Two-sided p-value; `None` when a side has no runs.
    pub p: Option<f64>,
    /// The method with significantly fewer failures, when p < .05.
    pub better: Option<String>,
}

/// A log that could not be evaluated.
#[derive(Debug, Clone, PartialEq)]
pub struct Skipped {
    /// The file.
    pub source: String,
    /// Why (the error message).
    pub error: String,
}

/// Everything `hx evaluate` reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Touch threshold a_f used (N).
    pub touch_threshold: f64,
    /// Every evaluated run, in input order.
    pub runs: Vec<RunRecord>,
    /// Logs that could not be read, in input order.
    pub skipped: Vec<Skipped>,
    /// Groups sorted by object, task, method.
    pub groups: Vec<GroupStats>,
    /// Comparisons sorted by object, task, metric.
    pub comparisons: Vec<Comparison>,
    /// Failure-count tests sorted by object, task.
    pub failure_tests: Vec<FailureTest>,
}

/// Groups the runs, summarises successful runs and compares exploration against baseline.
pub fn build_evaluation(
    runs: Vec<RunRecord>,
    skipped: Vec<Skipped>,
    touch_threshold: f64,
) -> Evaluation {
    let mut by_group: BTreeMap<(&str, &str, &str), Vec<&RunRecord>> = BTreeMap::new();
    for r in &runs {
        by_group
            .entry((
                r.label.object.as_str(),
                r.label.task.as_str(),
                r.label.method.as_str(),
            ))
            .or_default()
            .push(r);
    }
    let values = |rs: &[&RunRecord], m: Metric| -> Vec<f64> {
        rs.iter()
            .filter(|r| !r.label.failed)
            .filter_map(|r| r.metrics.as_ref().map(|x| m.of(x)))
            .collect()
    };
    let groups: Vec<GroupStats> = by_group
        .iter()
        .map(|((o, t, me), rs)| GroupStats {
            object: o.to_string(),
            task: t.to_string(),
            method: me.to_string(),
            n_runs: rs.len(),
            n_failed: rs.iter().filter(|r| r.label.failed).count(),
            metrics: Metric::ALL.map(|m| summarize(&values(rs, m))),
        })
        .collect();
    let mut comparisons = Vec::new();
    let mut failure_tests = Vec::new();
    for (object, task) in cases(&groups) {
        let e = by_group.get(&(object.as_str(), task.as_str(), "exploration"));
        let b = by_group.get(&(object.as_str(), task.as_str(), "baseline"));
        let counts = |g: Option<&Vec<&RunRecord>>| {
            g.map_or((0, 0), |rs| {
                (rs.iter().filter(|r| r.label.failed).count(), rs.len())
            })
        };
        let (ce, cb) = (counts(e), counts(b));
        let p = fisher_exact(ce.0, ce.1, cb.0, cb.1);
        let better = p.filter(|&p| p < ALPHA).map(|_| {
            // fewer failures in proportion: fe / ne < fb / nb
            if ce.0 * cb.1 < cb.0 * ce.1 {
                "exploration"
            } else {
                "baseline"
            }
            .to_string()
        });
        failure_tests.push(FailureTest {
            object: object.clone(),
            task: task.clone(),
            exploration: ce,
            baseline: cb,
            p,
            better,
        });
        for m in Metric::ALL {
            let welch = match (e, b) {
                (Some(e), Some(b)) => welch_t_test(&values(e, m), &values(b, m)),
                _ => None,
            };
            let better = welch
                .filter(|w| w.p < ALPHA)
                .map(|w| if w.t < 0.0 { "exploration" } else { "baseline" }.to_string());
            comparisons.push(Comparison {
                object: object.clone(),
                task: task.clone(),
                metric: m,
                welch,
                better,
            });
        }
    }
    Evaluation {
        touch_threshold,
        runs,
        skipped,
        groups,
        comparisons,
        failure_tests,
    }
}

/// The distinct (object, task) cases of the groups, sorted.
pub fn cases(groups: &[GroupStats]) -> Vec<(String, String)> {
    let mut c: Vec<(String, String)> = groups
        .iter()
        .map(|g| (g.object.clone(), g.task.clone()))
        .collect();
    c.dedup();
    c
}

impl Evaluation {
    /// The group of one object, task and method.
    pub fn group(&self, object: &str, task: &str, method: &str) -> Option<&GroupStats> {
        self.groups
            .iter()
            .find(|g| g.object == object && g.task == task && g.method == method)
    }

    /// The comparison of one case and metric.
    pub fn comparison(&self, object: &str, task: &str, metric: Metric) -> Option<&Comparison> {
        self.comparisons
            .iter()
            .find(|c| c.object == object && c.task == task && c.metric == metric)
    }

    /// Table I as markdown: mean +- std in human units (3 decimals like the paper), the significantly
    /// better side (Welch, p < .05) in bold, failure and success counts; then the t-tests.
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# Table I: contact loss and tracking errors\n");
        let _ = writeln!(
            s,
            "Mean ± sample std over successful runs; **bold**: significantly better (Welch's t-test, p < .05). \
             Touch threshold a_f = {} N.\n",
            self.touch_threshold
        );
        let mut head = String::from("| obj. | task |");
        let mut sep = String::from("|---|---|");
        for m in Metric::ALL {
            let _ = write!(head, " {0} baseline | {0} exploration |", m.title());
            sep.push_str("---:|---:|");
        }
        head.push_str(" failures base. | failures expl. | n base. | n expl. |");
        sep.push_str("---:|---:|---:|---:|");
        let _ = writeln!(s, "{head}\n{sep}");
        for (object, task) in cases(&self.groups) {
            let b = self.group(&object, &task, "baseline");
            let e = self.group(&object, &task, "exploration");
            let _ = write!(s, "| {} | {} |", md_escape(&object), md_escape(&task));
            for m in Metric::ALL {
                let better = self
                    .comparison(&object, &task, m)
                    .and_then(|c| c.better.clone());
                for (g, name) in [(b, "baseline"), (e, "exploration")] {
                    let cell = g.map_or("-".to_string(), |g| fmt_summary(g.summary(m), m));
                    if better.as_deref() == Some(name) {
                        let _ = write!(s, " **{cell}** |");
                    } else {
                        let _ = write!(s, " {cell} |");
                    }
                }
            }
            let count = |g: Option<&GroupStats>, f: fn(&GroupStats) -> usize| {
                g.map_or("-".into(), |g| f(g).to_string())
            };
            let _ = writeln!(
                s,
                " {} | {} | {} | {} |",
                count(b, |g| g.n_failed),
                count(e, |g| g.n_failed),
                count(b, |g| g.n_runs - g.n_failed),
                count(e, |g| g.n_runs - g.n_failed),
            );
        }
        let _ = writeln!(s, "\n## Welch's t-tests (exploration vs baseline)\n");
        let _ = writeln!(
            s,
            "| obj. | task | metric | t | df | p | p < .05 |\n|---|---|---|---:|---:|---:|---|"
        );
        for c in &self.comparisons {
            let (t, df, p, sig) = match &c.welch {
                Some(w) => (
                    format!("{:.3}", w.t),
                    format!("{:.2}", w.df),
                    fmt_p(w.p),
                    if w.significant() {
                        format!("* ({} better)", c.better.as_deref().unwrap_or("-"))
                    } else {
                        String::new()
                    },
                ),
                None => ("-".into(), "-".into(), "-".into(), String::new()),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {t} | {df} | {p} | {sig} |",
                md_escape(&c.object),
                md_escape(&c.task),
                c.metric.key()
            );
        }
        let _ = writeln!(
            s,
            "\n## Failures: Fisher's exact test (two-sided, exploration vs baseline)\n\n\
             Defined also where one method fails so often that no t-test is.\n"
        );
        let _ = writeln!(
            s,
            "| obj. | task | failed/runs base. | failed/runs expl. | p | p < .05 |\n|---|---|---:|---:|---:|---|"
        );
        for f in &self.failure_tests {
            let sig = match (&f.p, &f.better) {
                (Some(_), Some(b)) => format!("* ({b} better)"),
                _ => String::new(),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {}/{} | {}/{} | {} | {sig} |",
                md_escape(&f.object),
                md_escape(&f.task),
                f.baseline.0,
                f.baseline.1,
                f.exploration.0,
                f.exploration.1,
                f.p.map_or("-".to_string(), fmt_p),
            );
        }
        if !self.skipped.is_empty() {
            let _ = writeln!(s, "\n## Unreadable logs (skipped)\n");
            for k in &self.skipped {
                let _ = writeln!(s, "- {}: {}", md_escape(&k.source), md_escape(&k.error));
            }
        }
        s
    }

    /// Table I as CSV, one row per object x task case, human units named in the headers; empty cells for
    /// undefined values.
    pub fn to_csv(&self) -> String {
        let mut cols = vec!["object".to_string(), "task".to_string()];
        for m in Metric::ALL {
            let u = if m == Metric::ContactLoss {
                "pct"
            } else {
                m.human_unit()
            };
            for me in ["baseline", "exploration"] {
                cols.push(format!("{}_{u}_{me}_mean", m.key()));
                cols.push(format!("{}_{u}_{me}_std", m.key()));
            }
            for k in ["t", "df", "p", "better"] {
                cols.push(format!("{}_{k}", m.key()));
            }
        }
        for k in [
            "failures_baseline",
            "failures_exploration",
            "n_baseline",
            "n_exploration",
            "failures_p",
            "failures_better",
        ] {
            cols.push(k.to_string());
        }
        let mut s = cols.join(",");
        s.push('\n');
        // `{:?}` prints the shortest round-trip form, exponent notation for tiny p-values
        let num = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:?}"));
        for (object, task) in cases(&self.groups) {
            let b = self.group(&object, &task, "baseline");
            let e = self.group(&object, &task, "exploration");
            let mut row = vec![csv_escape(&object), csv_escape(&task)];
            for m in Metric::ALL {
                for g in [b, e] {
                    let sm = g.map(|g| *g.summary(m));
                    row.push(num(sm.and_then(|x| x.mean).map(|v| v * m.human_scale())));
                    row.push(num(sm.and_then(|x| x.std).map(|v| v * m.human_scale())));
                }
                let c = self.comparison(&object, &task, m);
                let w = c.and_then(|c| c.welch);
                row.push(num(w.map(|w| w.t)));
                row.push(num(w.map(|w| w.df)));
                row.push(num(w.map(|w| w.p)));
                row.push(c.and_then(|c| c.better.clone()).unwrap_or_default());
            }
            for v in [
                b.map(|g| g.n_failed),
                e.map(|g| g.n_failed),
                b.map(|g| g.n_runs - g.n_failed),
                e.map(|g| g.n_runs - g.n_failed),
            ] {
                row.push(v.map_or(String::new(), |v| v.to_string()));
            }
            let f = self
                .failure_tests
                .iter()
                .find(|f| f.object == object && f.task == task);
            row.push(num(f.and_then(|f| f.p)));
            row.push(f.and_then(|f| f.better.clone()).unwrap_or_default());
            s.push_str(&row.join(","));
            s.push('\n');
        }
        s
    }

    /// `table1.json`: versioned; groups, comparisons and per-run metrics in SI units with labelled human
    /// units beside them; `null` for undefined values (never NaN).
    pub fn to_json(&self) -> Value {
        let summary = |s: &Summary, m: Metric| {
            let k = m.human_scale();
            json!({
                "n": s.n,
                "mean": s.mean, "std": s.std,
                format!("mean_{}", human_key(m)): s.mean.map(|v| v * k),
                format!("std_{}", human_key(m)): s.std.map(|v| v * k),
            })
        };
        let groups: Vec<Value> = self
            .groups
            .iter()
            .map(|g| {
                let mut o = json!({
                    "object": g.object, "task": g.task, "method": g.method,
                    "n_runs": g.n_runs, "n_success": g.n_runs - g.n_failed, "n_failed": g.n_failed,
                });
                for m in Metric::ALL {
                    o[m.key()] = summary(g.summary(m), m);
                }
                o
            })
            .collect();
        let comparisons: Vec<Value> = self
            .comparisons
            .iter()
            .map(|c| {
                json!({
                    "object": c.object, "task": c.task, "metric": c.metric.key(),
                    "a": "exploration", "b": "baseline",
                    "t": c.welch.map(|w| w.t), "df": c.welch.map(|w| w.df), "p": c.welch.map(|w| w.p),
                    "significant": c.welch.is_some_and(|w| w.significant()),
                    "better": c.better,
                })
            })
            .collect();
        let failure_tests: Vec<Value> = self
            .failure_tests
            .iter()
            .map(|f| {
                json!({
                    "object": f.object, "task": f.task, "test": "fisher_exact_two_sided",
                    "exploration_failed": f.exploration.0, "exploration_runs": f.exploration.1,
                    "baseline_failed": f.baseline.0, "baseline_runs": f.baseline.1,
                    "p": f.p, "significant": f.p.is_some_and(|p| p < ALPHA), "better": f.better,
                })
            })
            .collect();
        let runs: Vec<Value> = self
            .runs
            .iter()
            .map(|r| {
                let l = &r.label;
                let mut o = json!({
                    "file": l.source, "object": l.object, "task": l.task, "method": l.method,
                    "seed": l.seed, "failed": l.failed, "failure_reason": l.failure_reason,
                });
                for m in Metric::ALL {
                    let v = r.metrics.as_ref().map(|x| m.of(x));
                    o[m.key()] = json!(v);
                    o[format!("{}_{}", m.key(), human_key(m))] =
                        json!(v.map(|v| v * m.human_scale()));
                }
                o["duration_s"] = json!(r.metrics.as_ref().map(|x| x.duration));
                o["pose_samples"] = json!(r.metrics.as_ref().map(|x| x.pose_samples));
                o["tip_samples"] = json!(r.metrics.as_ref().map(|x| x.tip_samples));
                o
            })
            .collect();
        let skipped: Vec<Value> = self
            .skipped
            .iter()
            .map(|k| json!({"file": k.source, "error": k.error}))
            .collect();
        let units: serde_json::Map<String, Value> = Metric::ALL
            .iter()
            .map(|m| (m.key().to_string(), json!({"si": m.si_unit(), "human": m.human_unit(), "human_scale": m.human_scale()})))
            .collect();
        json!({
            "version": TABLE_VERSION,
            "kind": "hx.table1",
            "touch_threshold_n": self.touch_threshold,
            "alpha": ALPHA,
            "units": units,
            "groups": groups,
            "comparisons": comparisons,
            "failure_tests": failure_tests,
            "runs": runs,
            "skipped": skipped,
        })
    }
}

fn human_key(m: Metric) -> &'static str {
    match m {
        Metric::ContactLoss => "percent",
        Metric::ERot => "deg",
        Metric::EPos => "cm",
    }
}

pub(super) fn fmt_summary(s: &Summary, m: Metric) -> String {
    let k = m.human_scale();
    match (s.mean, s.std) {
        (Some(mean), Some(std)) => format!("{:.3} ± {:.3}", mean * k, std * k),
        (Some(mean), None) => format!("{:.3} (n=1)", mean * k),
        _ => "-".to_string(),
    }
}

pub(super) fn fmt_p(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.2e}")
    } else {
        format!("{p:.4}")
    }
}

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn csv_escape(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
