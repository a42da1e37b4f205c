//! The benchmark's results file (`benchmark.json`, version 3), its summary, `benchmark.csv`,
//! `benchmark.md`, and the merge of shards. Formats: `docs/formats.md`; the measures: `docs/benchmark.md`.

use super::suite::Shard;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Version of `benchmark.json` (2: each finished exploration's `holdable` and the summary's rates on the
/// holdable grasps, a version-1 file is read with them unknown; 3: the settings' `tip_position`, a version-1
/// or -2 file is read with `contact-point`).
pub const BENCHMARK_VERSION: u32 = 3;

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
    /// The fingertip position the simulated hand reports ([`crate::sim::TipPosition`]: `contact-point` or
    /// `fingertip`; `contact-point` in a file of version 1 or 2, which had no choice).
    #[serde(default = "contact_point")]
    pub tip_position: String,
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

fn contact_point() -> String {
    crate::sim::TipPosition::ContactPoint.as_str().to_string()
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
    /// Whether the explored grasp can hold the object at rest under the truth: eq. 7 at the initial contacts,
    /// with the true normals and the true mu, normal forces from zero up to the method's upper bound and the
    /// method's load (the weight at the virtual frame's origin), is feasible. `None` when not known (a stopped
    /// exploration, no ground truth, a solver that ended without a solution or a certificate). `false` says that no forces inside the true
    /// friction cones hold the object at these point contacts, whatever the exploration found.
    #[serde(default)]
    pub holdable: Option<bool>,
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
            holdable: None,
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
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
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
    /// Finished explorations whose grasp holds the object at rest under the truth
    /// ([`Exploration::holdable`]).
    #[serde(default)]
    pub holdable: usize,
    /// Finished explorations whose grasp cannot hold it (no forces inside the true cones do).
    #[serde(default)]
    pub not_holdable: usize,
    /// The method, over the finished explorations whose grasp is holdable.
    #[serde(default)]
    pub method_on_holdable: Rate,
    /// The baseline, over the same cases.
    #[serde(default)]
    pub baseline_on_holdable: Rate,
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
        let holdable: Vec<&Case> = explored
            .iter()
            .copied()
            .filter(|c| c.exploration.holdable == Some(true))
            .collect();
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
            holdable: holdable.len(),
            not_holdable: explored
                .iter()
                .filter(|c| c.exploration.holdable == Some(false))
                .count(),
            method_on_holdable: rate(&mut holdable.iter().map(|c| &c.method)),
            baseline_on_holdable: rate(&mut holdable.iter().map(|c| &c.baseline)),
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
        let v: serde_json::Value =
            crate::output::read_json_of(&path, crate::kind::FileKind::BenchmarkResult)?;
        let src = path.display().to_string();
        match v.get("version").and_then(|v| v.as_u64()) {
            Some(v) if (1..=BENCHMARK_VERSION as u64).contains(&v) => {}
            other => {
                return Err(Error::invalid_found(
                    src,
                    "version",
                    format!("1 to {BENCHMARK_VERSION} (a benchmark results file)"),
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
        if f.version != first.version {
            return Err(Error::invalid_found(
                src,
                "version",
                format!("{} (as {})", first.version, d0.display()),
                f.version.to_string(),
            ));
        }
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

#[cfg(test)]
mod tests;
mod text;

pub use text::{to_csv, to_markdown, write_outputs};
