//! The benchmark's results file (`benchmark.json`, version 1), its summary, `benchmark.csv`,
//! `benchmark.md`, and the merge of shards. Formats: `docs/formats.md`; the measures: `docs/benchmark.md`.

use super::suite::Shard;
use crate::error::{Error, Result};
use crate::output::{read_json, write_bytes_atomic, write_json_atomic};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Version of `benchmark.json`.
pub const BENCHMARK_VERSION: u32 = 1;

/// An identified friction coefficient more than this below the truth is counted apart (an estimate the GFO
/// would trust with too little grip).
pub const MU_BELOW_TRUTH: f64 = 0.1;

/// `benchmark.json`: the suite, the settings, every case and the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchmarkFile {
    /// [`BENCHMARK_VERSION`].
    pub version: u32,
    /// The objects and seeds.
    pub suite: SuiteInfo,
    /// How the cases were run.
    pub settings: Settings,
    /// The shard these cases are; `null` for the whole suite (a run without `--shard`, or merged shards).
    pub shard: Option<Shard>,
    /// The cases, by case index (object-major: `index = object * seeds + seed position`).
    pub cases: Vec<Case>,
    /// Computed from `cases` (recomputed, not read, by the merge).
    pub summary: Summary,
    /// Wall-clock time of the run (s); merged: the sum of the shards'. The only field that differs between two
    /// runs of the same suite.
    pub wall_time_s: f64,
}

/// The suite: objects in case order, seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteInfo {
    /// How it was given.
    pub source: String,
    /// The objects.
    pub objects: Vec<SuiteObjectInfo>,
    /// The seeds.
    pub seeds: Vec<u64>,
}

/// One object of the suite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteObjectInfo {
    /// File stem.
    pub name: String,
    /// Family.
    pub family: String,
    /// Nominal friction coefficient (each seed varies it by up to 10 %).
    pub mu: f64,
}

/// How the cases were run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// The task (`task2`).
    pub task: String,
    /// Where its DMP came from.
    pub dmp: String,
    /// Task duration (s).
    pub task_duration_s: f64,
    /// Simulator fidelity.
    pub fidelity: String,
    /// Exploration parameters (`default`: hx's defaults).
    pub explore: String,
    /// GFO lower normal-force bound (N).
    pub gfo_f_min_n: f64,
    /// GFO upper force bound (N).
    pub gfo_f_max_n: f64,
    /// Baseline's initial spring force per finger, in object weights.
    pub vsf_squeeze_per_weight: f64,
    /// Lift height (m).
    pub lift_height_m: f64,
    /// Touch threshold of the contact loss (N).
    pub touch_threshold_n: f64,
}

/// One object x seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Case index.
    pub index: usize,
    /// Object (file stem).
    pub object: String,
    /// Its family.
    pub family: String,
    /// Seed.
    pub seed: u64,
    /// The friction coefficient of this seed's variation of the object.
    pub true_mu: f64,
    /// The exploration.
    pub exploration: Exploration,
    /// Task 2 with the method (GFO + contact model); `not_run` when the exploration stopped.
    pub method: Manipulation,
    /// Task 2 with the baseline (virtual springs).
    pub baseline: Manipulation,
}

/// How an exploration ended and what it found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Exploration {
    /// A contact model was made (no safety stop, no failed pre-grasp).
    pub finished: bool,
    /// Why not.
    pub stop_reason: Option<String>,
    /// Per finger, in the hand's order (empty when stopped).
    pub fingers: Vec<FingerResult>,
    /// The model's overall friction coefficient, if it has one.
    pub mu: Option<f64>,
    /// Force trials.
    pub trials: Option<usize>,
    /// Simulated time of the exploration (s).
    pub sim_time_s: Option<f64>,
}

impl Exploration {
    /// A stopped exploration.
    pub fn stopped(reason: String) -> Exploration {
        Exploration {
            finished: false,
            stop_reason: Some(reason),
            fingers: Vec::new(),
            mu: None,
            trials: None,
            sim_time_s: None,
        }
    }
}

/// One finger's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingerResult {
    /// Finger name.
    pub name: String,
    /// It is the thumb.
    pub thumb: bool,
    /// Angle between the estimated and the true normal at the initial contact (rad).
    pub normal_error_rad: Option<f64>,
    /// `identified` (a point estimate), `lower_bound` (no point estimate, a measured `mu >= mu_lower_bound`)
    /// or `unidentified` (the contact model has neither).
    pub mu_status: String,
    /// The finger's friction estimate, when identified.
    pub mu: Option<f64>,
    /// The contact model's measured lower bound of the finger's mu, when it has one instead of an estimate.
    #[serde(default)]
    pub mu_lower_bound: Option<f64>,
    /// `mu - true_mu`, when identified (negative: below the truth).
    pub mu_error: Option<f64>,
}

/// A task 2 run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manipulation {
    /// `success`, `failed` (object lost, or the run could not start) or `not_run`.
    pub outcome: String,
    /// Why it failed.
    pub reason: Option<String>,
    /// Position error e_pos (eq. 11, m), successful runs.
    pub e_pos_m: Option<f64>,
    /// Orientation error e_rot (eq. 11, rad), successful runs.
    pub e_rot_rad: Option<f64>,
    /// Contact loss (eq. 10, fraction), successful runs.
    pub contact_loss: Option<f64>,
}

impl Manipulation {
    /// A successful run.
    pub fn success(e_pos: f64, e_rot: f64, contact_loss: f64) -> Manipulation {
        Manipulation {
            outcome: "success".into(),
            reason: None,
            e_pos_m: Some(e_pos),
            e_rot_rad: Some(e_rot),
            contact_loss: Some(contact_loss),
        }
    }
    /// A failed run.
    pub fn failed(reason: String) -> Manipulation {
        Manipulation {
            outcome: "failed".into(),
            reason: Some(reason),
            e_pos_m: None,
            e_rot_rad: None,
            contact_loss: None,
        }
    }
    /// A run not made (no contact model).
    pub fn not_run() -> Manipulation {
        Manipulation {
            outcome: "not_run".into(),
            reason: Some("no contact model (the exploration stopped)".into()),
            e_pos_m: None,
            e_rot_rad: None,
            contact_loss: None,
        }
    }
    fn succeeded(&self) -> bool {
        self.outcome == "success"
    }
}

/// Median and 90th percentile of a set of values (linear interpolation between order statistics).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spread {
    /// Number of values.
    pub n: usize,
    /// Median; `null` without values.
    pub median: Option<f64>,
    /// 90th percentile; `null` without values.
    pub p90: Option<f64>,
    /// Largest; `null` without values.
    pub max: Option<f64>,
}

/// The `q` quantile (0..1) of `xs`, linear between the order statistics (numpy's default).
pub fn quantile(xs: &[f64], q: f64) -> Option<f64> {
    if xs.is_empty() {
        return None;
    }
    let mut s = xs.to_vec();
    s.sort_by(f64::total_cmp);
    let h = q * (s.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    Some(s[lo] + (h - lo as f64) * (s[hi] - s[lo]))
}

impl Spread {
    /// Of `xs`.
    pub fn of(xs: &[f64]) -> Spread {
        Spread {
            n: xs.len(),
            median: quantile(xs, 0.5),
            p90: quantile(xs, 0.9),
            max: quantile(xs, 1.0),
        }
    }
}

/// Successes among runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rate {
    /// Runs counted.
    pub runs: usize,
    /// Of which successful.
    pub successes: usize,
}

impl Rate {
    fn percent(self) -> String {
        if self.runs == 0 {
            return format!("{} / 0", self.successes);
        }
        format!(
            "{} / {} ({:.1} %)",
            self.successes,
            self.runs,
            100.0 * self.successes as f64 / self.runs as f64
        )
    }
}

/// The measures of `docs/benchmark.md`, computed from the cases.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// Cases.
    pub cases: usize,
    /// Explorations that finished (a contact model, no safety stop).
    pub explorations_finished: usize,
    /// Normal error over every finger of the finished explorations, thumb included (rad).
    pub normal_error_rad: Spread,
    /// Normal error of the thumb (rad).
    pub thumb_normal_error_rad: Spread,
    /// Fingers with a friction estimate.
    pub mu_identified: usize,
    /// Fingers without one.
    pub mu_unidentified: usize,
    /// `|mu - true|` among the identified fingers.
    pub mu_abs_error: Spread,
    /// Identified fingers whose estimate is more than [`MU_BELOW_TRUTH`] below the truth.
    pub mu_below_truth: usize,
    /// `|mu - true|` of the models' overall friction coefficient, where a model has one.
    pub model_mu_abs_error: Spread,
    /// The method, over the finished explorations.
    pub method: Rate,
    /// The baseline, over every case.
    pub baseline: Rate,
    /// The baseline, over the cases whose exploration finished (the method's cases).
    pub baseline_on_explored: Rate,
    /// e_pos of the method's successful runs (m).
    pub method_e_pos_m: Spread,
    /// e_pos of the baseline's successful runs (m).
    pub baseline_e_pos_m: Spread,
    /// e_rot of the method's successful runs (rad).
    pub method_e_rot_rad: Spread,
    /// e_rot of the baseline's successful runs (rad).
    pub baseline_e_rot_rad: Spread,
}

impl Summary {
    /// Of `cases`.
    pub fn of(cases: &[Case]) -> Summary {
        let explored: Vec<&Case> = cases.iter().filter(|c| c.exploration.finished).collect();
        let fingers = || explored.iter().flat_map(|c| c.exploration.fingers.iter());
        let normals: Vec<f64> = fingers().filter_map(|f| f.normal_error_rad).collect();
        let thumb: Vec<f64> = fingers()
            .filter(|f| f.thumb)
            .filter_map(|f| f.normal_error_rad)
            .collect();
        let mu_err: Vec<f64> = fingers().filter_map(|f| f.mu_error).collect();
        let model_mu: Vec<f64> = explored
            .iter()
            .filter_map(|c| c.exploration.mu.map(|m| (m - c.true_mu).abs()))
            .collect();
        let rate = |it: &mut dyn Iterator<Item = &Manipulation>| {
            let mut r = Rate {
                runs: 0,
                successes: 0,
            };
            for m in it {
                r.runs += 1;
                r.successes += m.succeeded() as usize;
            }
            r
        };
        let vals = |f: &dyn Fn(&Case) -> Option<f64>| -> Spread {
            Spread::of(&cases.iter().filter_map(f).collect::<Vec<f64>>())
        };
        Summary {
            cases: cases.len(),
            explorations_finished: explored.len(),
            normal_error_rad: Spread::of(&normals),
            thumb_normal_error_rad: Spread::of(&thumb),
            mu_identified: mu_err.len(),
            mu_unidentified: fingers().filter(|f| f.mu.is_none()).count(),
            mu_abs_error: Spread::of(&mu_err.iter().map(|e| e.abs()).collect::<Vec<_>>()),
            mu_below_truth: mu_err.iter().filter(|&&e| e < -MU_BELOW_TRUTH).count(),
            model_mu_abs_error: Spread::of(&model_mu),
            method: rate(&mut explored.iter().map(|c| &c.method)),
            baseline: rate(&mut cases.iter().map(|c| &c.baseline)),
            baseline_on_explored: rate(&mut explored.iter().map(|c| &c.baseline)),
            method_e_pos_m: vals(&|c| c.method.e_pos_m),
            baseline_e_pos_m: vals(&|c| c.baseline.e_pos_m),
            method_e_rot_rad: vals(&|c| c.method.e_rot_rad),
            baseline_e_rot_rad: vals(&|c| c.baseline.e_rot_rad),
        }
    }
}

impl BenchmarkFile {
    /// The file of these cases (the summary computed from them).
    pub fn new(
        suite: SuiteInfo,
        settings: Settings,
        shard: Option<Shard>,
        cases: Vec<Case>,
        wall_time_s: f64,
    ) -> BenchmarkFile {
        let summary = Summary::of(&cases);
        BenchmarkFile {
            version: BENCHMARK_VERSION,
            suite,
            settings,
            shard,
            cases,
            summary,
            wall_time_s,
        }
    }

    /// Reads and validates `DIR/benchmark.json`.
    pub fn read(dir: &Path) -> Result<BenchmarkFile> {
        let path = dir.join("benchmark.json");
        if !path.is_file() {
            return Err(Error::invalid_found(
                dir.display().to_string(),
                "benchmark.json",
                "a folder written by `hx benchmark` (with its benchmark.json)",
                "no benchmark.json",
            ));
        }
        let v: serde_json::Value = read_json(&path)?;
        let src = path.display().to_string();
        match v.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == BENCHMARK_VERSION as u64 => {}
            other => {
                return Err(Error::invalid_found(
                    src,
                    "version",
                    format!("{BENCHMARK_VERSION} (a benchmark results file)"),
                    other.map_or("none".to_string(), |v| v.to_string()),
                ))
            }
        }
        let f: BenchmarkFile = serde_json::from_value(v).map_err(|e| Error::Json {
            path: path.clone(),
            message: e.to_string(),
        })?;
        f.validate(&src)?;
        Ok(f)
    }

    /// Cases in order, each where its index puts it (object and seed), in its shard.
    fn validate(&self, src: &str) -> Result<()> {
        let n_seeds = self.suite.seeds.len();
        let shard = self.shard.unwrap_or(Shard::ALL);
        if n_seeds == 0 || self.suite.objects.is_empty() || shard.index >= shard.count {
            return Err(Error::invalid(
                src,
                "suite",
                "at least one object and one seed, and a shard i/n with i < n",
            ));
        }
        let expected: Vec<usize> = (0..self.suite.objects.len() * n_seeds)
            .filter(|&k| shard.has(k))
            .collect();
        let got: Vec<usize> = self.cases.iter().map(|c| c.index).collect();
        if got != expected {
            return Err(Error::invalid_found(
                src,
                "cases",
                format!(
                    "the {} cases of shard {}/{} in order",
                    expected.len(),
                    shard.index,
                    shard.count
                ),
                format!("{} cases", got.len()),
            ));
        }
        for (i, c) in self.cases.iter().enumerate() {
            let o = &self.suite.objects[c.index / n_seeds];
            if c.object != o.name || c.seed != self.suite.seeds[c.index % n_seeds] {
                return Err(Error::invalid_found(
                    src,
                    format!("cases[{i}]"),
                    format!(
                        "object {} seed {} (case {})",
                        o.name,
                        self.suite.seeds[c.index % n_seeds],
                        c.index
                    ),
                    format!("object {} seed {}", c.object, c.seed),
                ));
            }
        }
        Ok(())
    }
}

/// Merges the shards in `dirs` (every shard of one split of one suite, each once) into the whole suite's
/// results, which are those of an unsharded run but for the wall time (the sum of the shards').
pub fn merge(dirs: &[PathBuf]) -> Result<BenchmarkFile> {
    let mut files = Vec::with_capacity(dirs.len());
    for d in dirs {
        files.push((d, BenchmarkFile::read(d)?));
    }
    let Some((d0, first)) = files.first() else {
        return Err(Error::invalid(
            "hx benchmark merge",
            "SHARD_DIR",
            "at least one shard folder",
        ));
    };
    let count = first.shard.map_or(1, |s| s.count);
    let mut seen = vec![None; count];
    for (d, f) in &files {
        let src = d.join("benchmark.json").display().to_string();
        if f.suite != first.suite || f.settings != first.settings {
            return Err(Error::invalid_found(
                src,
                "suite/settings",
                format!("the suite and settings of {}", d0.display()),
                "different ones",
            ));
        }
        let s = f.shard.unwrap_or(Shard::ALL);
        if s.count != count {
            return Err(Error::invalid_found(
                src,
                "shard",
                format!("a shard of {count} (as {})", d0.display()),
                format!("{}/{}", s.index, s.count),
            ));
        }
        if let Some(other) = seen[s.index].replace(d) {
            return Err(Error::invalid_found(
                src,
                "shard",
                format!("each shard once ({} has it too)", other.display()),
                format!("{}/{}", s.index, s.count),
            ));
        }
    }
    if let Some(i) = seen.iter().position(Option::is_none) {
        return Err(Error::invalid_found(
            "hx benchmark merge",
            "SHARD_DIR",
            format!("all {count} shards"),
            format!("shard {i}/{count} missing"),
        ));
    }
    let mut cases: Vec<Case> = files
        .iter()
        .flat_map(|(_, f)| f.cases.iter().cloned())
        .collect();
    cases.sort_by_key(|c| c.index);
    let wall: f64 = files.iter().map(|(_, f)| f.wall_time_s).sum();
    let merged = BenchmarkFile::new(
        first.suite.clone(),
        first.settings.clone(),
        None,
        cases,
        wall,
    );
    merged.validate("merged shards")?;
    Ok(merged)
}

/// The fingers of the CSV's columns (the Allegro hand's; a finger of another name goes into no column).
const CSV_FINGERS: [&str; 4] = ["index", "middle", "ring", "thumb"];

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn num(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

/// `benchmark.csv`: one row per case, SI units; an empty field is a value that does not exist (a stopped
/// exploration's normals, a failed run's errors).
pub fn to_csv(f: &BenchmarkFile) -> String {
    let mut s = String::from("index,object,family,seed,true_mu,exploration,stop_reason");
    for n in CSV_FINGERS {
        let _ = write!(s, ",{n}_normal_error_rad,{n}_mu");
    }
    s.push_str(",model_mu");
    for m in ["method", "baseline"] {
        let _ = write!(
            s,
            ",{m}_outcome,{m}_e_pos_m,{m}_e_rot_rad,{m}_contact_loss,{m}_reason"
        );
    }
    s.push('\n');
    for c in &f.cases {
        let e = &c.exploration;
        let _ = write!(
            s,
            "{},{},{},{},{},{},{}",
            c.index,
            csv_field(&c.object),
            csv_field(&c.family),
            c.seed,
            c.true_mu,
            if e.finished { "finished" } else { "stopped" },
            csv_field(e.stop_reason.as_deref().unwrap_or(""))
        );
        for n in CSV_FINGERS {
            match e.fingers.iter().find(|g| g.name == n) {
                Some(g) => {
                    let mu = match (g.mu, g.mu_lower_bound) {
                        (Some(m), _) => m.to_string(),
                        (None, Some(b)) => format!(">={b}"),
                        (None, None) => g.mu_status.clone(),
                    };
                    let _ = write!(s, ",{},{}", num(g.normal_error_rad), mu);
                }
                None => s.push_str(",,"),
            }
        }
        let _ = write!(s, ",{}", num(e.mu));
        for m in [&c.method, &c.baseline] {
            let _ = write!(
                s,
                ",{},{},{},{},{}",
                m.outcome,
                num(m.e_pos_m),
                num(m.e_rot_rad),
                num(m.contact_loss),
                csv_field(m.reason.as_deref().unwrap_or(""))
            );
        }
        s.push('\n');
    }
    s
}

fn deg(s: &Spread) -> String {
    match (s.median, s.p90) {
        (Some(m), Some(p)) => format!(
            "{:.2} / {:.2} deg (n = {})",
            m.to_degrees(),
            p.to_degrees(),
            s.n
        ),
        _ => "- (n = 0)".into(),
    }
}

fn scaled(s: &Spread, k: f64, unit: &str, digits: usize) -> String {
    match (s.median, s.p90) {
        (Some(m), Some(p)) => format!(
            "{:.*} / {:.*}{unit} (n = {})",
            digits,
            m * k,
            digits,
            p * k,
            s.n
        ),
        _ => "- (n = 0)".into(),
    }
}

/// `a / b (x %)`.
fn percent_of(a: usize, b: usize) -> String {
    if b == 0 {
        format!("{a} / 0")
    } else {
        format!("{a} / {b} ({:.1} %)", 100.0 * a as f64 / b as f64)
    }
}

/// The summary table's rows of `benchmark.md`: measure, value.
fn summary_rows(s: &Summary) -> Vec<(String, String)> {
    vec![
        (
            "explorations finished (no safety stop)".to_string(),
            percent_of(s.explorations_finished, s.cases),
        ),
        (
            "normal error, all fingers, thumb included (median / p90)".into(),
            deg(&s.normal_error_rad),
        ),
        (
            "normal error, thumb (median / p90)".into(),
            deg(&s.thumb_normal_error_rad),
        ),
        (
            "finger mu identified / unidentified".into(),
            format!("{} / {}", s.mu_identified, s.mu_unidentified),
        ),
        (
            "\\|mu - true\\| among identified fingers (median / p90)".into(),
            scaled(&s.mu_abs_error, 1.0, "", 3),
        ),
        (
            format!("identified mu more than {MU_BELOW_TRUTH} below the truth"),
            s.mu_below_truth.to_string(),
        ),
        (
            "\\|mu - true\\| of the model's overall mu (median / p90)".into(),
            scaled(&s.model_mu_abs_error, 1.0, "", 3),
        ),
        (
            "method (GFO + contact model) success, explored cases".into(),
            s.method.percent(),
        ),
        (
            "baseline (virtual springs) success, explored cases".into(),
            s.baseline_on_explored.percent(),
        ),
        (
            "baseline (virtual springs) success, all cases".into(),
            s.baseline.percent(),
        ),
        (
            "e_pos, method (median / p90 of successful runs)".into(),
            scaled(&s.method_e_pos_m, 100.0, " cm", 2),
        ),
        (
            "e_pos, baseline (median / p90 of successful runs)".into(),
            scaled(&s.baseline_e_pos_m, 100.0, " cm", 2),
        ),
        (
            "e_rot, method (median / p90 of successful runs)".into(),
            deg(&s.method_e_rot_rad),
        ),
        (
            "e_rot, baseline (median / p90 of successful runs)".into(),
            deg(&s.baseline_e_rot_rad),
        ),
    ]
}

/// `benchmark.md`: the summary, per family, and the explorations that stopped.
pub fn to_markdown(f: &BenchmarkFile) -> String {
    let s = &f.summary;
    let st = &f.settings;
    let mut m = String::new();
    let _ = writeln!(m, "# hx benchmark\n");
    let seeds: Vec<String> = f.suite.seeds.iter().map(|x| x.to_string()).collect();
    let _ = writeln!(
        m,
        "Suite: {} ({} objects) x seeds {} = {} cases{}. Task {} (DMP: {}, {} s), {} hand, exploration \
         parameters `{}`; GFO bounds {}-{} N, baseline squeeze {} object weights.\n",
        f.suite.source,
        f.suite.objects.len(),
        seeds.join(","),
        f.suite.objects.len() * f.suite.seeds.len(),
        match f.shard {
            Some(sh) => format!(
                "; this is shard {}/{}: {} of them",
                sh.index,
                sh.count,
                f.cases.len()
            ),
            None => String::new(),
        },
        st.task,
        st.dmp,
        st.task_duration_s,
        st.fidelity,
        st.explore,
        st.gfo_f_min_n,
        st.gfo_f_max_n,
        st.vsf_squeeze_per_weight
    );
    let pct = percent_of;
    let _ = writeln!(m, "| measure | value |\n|---|---|");
    let rows = summary_rows(s);
    for (k, v) in rows {
        let _ = writeln!(m, "| {k} | {v} |");
    }
    let _ = writeln!(m, "| wall time | {:.1} s |", f.wall_time_s);
    let _ = writeln!(
        m,
        "\nNormal errors and friction over the finished explorations; median and p90 with linear \
         interpolation between order statistics.\n"
    );
    let mut families: BTreeMap<&str, Vec<&Case>> = BTreeMap::new();
    for c in &f.cases {
        families.entry(c.family.as_str()).or_default().push(c);
    }
    let _ = writeln!(
        m,
        "## Per family\n\n| family | cases | finished | normal error median / p90 | mu identified / \
         unidentified | method success | baseline success |\n|---|---|---|---|---|---|---|"
    );
    for (fam, cs) in &families {
        let owned: Vec<Case> = cs.iter().map(|c| (*c).clone()).collect();
        let fs = Summary::of(&owned);
        let _ = writeln!(
            m,
            "| {fam} | {} | {} | {} | {} / {} | {} | {} |",
            fs.cases,
            pct(fs.explorations_finished, fs.cases),
            deg(&fs.normal_error_rad),
            fs.mu_identified,
            fs.mu_unidentified,
            fs.method.percent(),
            fs.baseline.percent()
        );
    }
    let stopped: Vec<&Case> = f.cases.iter().filter(|c| !c.exploration.finished).collect();
    let _ = writeln!(m, "\n## Explorations that stopped ({})\n", stopped.len());
    for c in stopped {
        let _ = writeln!(
            m,
            "- {} seed {}: {}",
            c.object,
            c.seed,
            c.exploration.stop_reason.as_deref().unwrap_or("")
        );
    }
    let failed: Vec<(&Case, &str, &Manipulation)> = f
        .cases
        .iter()
        .flat_map(|c| [(c, "method", &c.method), (c, "baseline", &c.baseline)])
        .filter(|(_, _, r)| r.outcome == "failed")
        .collect();
    let _ = writeln!(m, "\n## Failed runs ({})\n", failed.len());
    for (c, which, r) in failed {
        let _ = writeln!(
            m,
            "- {} seed {}, {which}: {}",
            c.object,
            c.seed,
            r.reason.as_deref().unwrap_or("")
        );
    }
    m
}

/// Writes `benchmark.json`, `benchmark.csv`, `benchmark.md` and `errors.svg` into `dir`, each atomically;
/// returns the paths.
pub fn write_outputs(f: &BenchmarkFile, dir: &Path) -> Result<Vec<PathBuf>> {
    let svg = super::figure::errors_svg(f)?;
    let mut written = Vec::new();
    for (name, bytes) in [
        ("benchmark.csv", to_csv(f).into_bytes()),
        ("benchmark.md", to_markdown(f).into_bytes()),
        ("errors.svg", svg.into_bytes()),
    ] {
        let p = dir.join(name);
        write_bytes_atomic(&p, &bytes)?;
        written.push(p);
    }
    let p = dir.join("benchmark.json");
    write_json_atomic(&p, f)?;
    written.push(p);
    Ok(written)
}

#[cfg(test)]
mod tests {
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
                }
            } else {
                Exploration::stopped(
                    "exploration stopped: finger index lost touch, at t = 1 s".into(),
                )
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
        assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0, 5.0], 0.9), Some(4.6));
        assert_eq!(quantile(&[], 0.5), None);
        let csv = to_csv(&file(cases, None));
        assert_eq!(csv.lines().count(), 5);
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
        // A shard whose cases are not its own is refused when read.
        let wrong = put("w", &file(vec![all[1].clone()], Some(s0)));
        let e = merge(&[wrong, b]).unwrap_err().to_string();
        assert!(e.contains("cases") && e.contains("shard 0/2"), "{e}");
    }
}
