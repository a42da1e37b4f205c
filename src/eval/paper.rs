//! The paper's Table I as reference data (`data/paper/table1.json`), and hx's Table I beside it cell by cell:
//! for each object x task x metric, whether hx's exploration-minus-baseline difference has the paper's sign
//! (direction) and whether hx's Welch test is significant where the paper's is (significance); and the
//! failure counts side by side. Pure: [`compare`] takes an [`Evaluation`] and a [`PaperTable`].

use super::stats::{Summary, ALPHA};
use super::table::{fmt_p, fmt_summary, Evaluation, GroupStats, Metric};
use crate::error::{Error, Result};
use serde::Deserialize;
use std::collections::HashSet;
use std::fmt::Write as _;

/// `kind` of the paper's table file.
pub const PAPER_TABLE_KIND: &str = "hx.paper_table1";
/// `version` of the paper's table file.
pub const PAPER_TABLE_VERSION: u32 = 1;
/// The embedded copy of `data/paper/table1.json`.
pub const PAPER_TABLE1: &str = include_str!("../../data/paper/table1.json");

/// One metric of one case in the paper: mean and sample std per method (SI), and the paper's bold.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperCell {
    /// Baseline `[mean, std]`.
    pub baseline: [f64; 2],
    /// Exploration `[mean, std]`.
    pub exploration: [f64; 2],
    /// The paper marks the cell as significantly better (bold; Welch's t-test, p < .05).
    pub significant: bool,
}

/// Failed runs per method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperFailures {
    /// With the baseline.
    pub baseline: usize,
    /// With exploration.
    pub exploration: usize,
}

/// One object x task row of the paper's Table I.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperRow {
    /// Object name (`obj1`..`obj3`).
    pub object: String,
    /// Task name (`task1`, `task2`).
    pub task: String,
    /// Repetitions considered per method.
    pub repetitions: usize,
    /// Contact loss (fraction).
    pub contact_loss: PaperCell,
    /// Orientation error (rad).
    pub e_rot: PaperCell,
    /// Position error (m).
    pub e_pos: PaperCell,
    /// Failure counts.
    pub failures: PaperFailures,
}

impl PaperRow {
    /// The cell of metric `m`.
    pub fn cell(&self, m: Metric) -> &PaperCell {
        match m {
            Metric::ContactLoss => &self.contact_loss,
            Metric::ERot => &self.e_rot,
            Metric::EPos => &self.e_pos,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PaperFile {
    kind: String,
    version: u32,
    source: String,
    rows: Vec<PaperRow>,
}

/// The paper's Table I.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperTable {
    /// Where the numbers come from.
    pub source: String,
    /// Rows in file order.
    pub rows: Vec<PaperRow>,
}

impl PaperTable {
    /// The embedded table ([`PAPER_TABLE1`]).
    pub fn embedded() -> Result<PaperTable> {
        PaperTable::from_json_str("data/paper/table1.json", PAPER_TABLE1)
    }

    /// Parses and validates a table file; `source` names it in errors.
    pub fn from_json_str(source: &str, text: &str) -> Result<PaperTable> {
        let f: PaperFile = serde_json::from_str(text).map_err(|e| Error::Json {
            path: source.into(),
            message: e.to_string(),
        })?;
        crate::error::check_kind_version(
            source,
            (&f.kind, PAPER_TABLE_KIND),
            (f.version, PAPER_TABLE_VERSION),
        )?;
        if f.source.trim().is_empty() {
            return Err(Error::invalid(source, "source", "a non-empty source"));
        }
        if f.rows.is_empty() {
            return Err(Error::invalid(source, "rows", "at least one row"));
        }
        let mut seen = HashSet::new();
        for (i, r) in f.rows.iter().enumerate() {
            if !seen.insert((r.object.as_str(), r.task.as_str())) {
                return Err(Error::invalid_found(
                    source,
                    format!("rows[{i}]"),
                    "one row per object and task",
                    format!("{} {} again", r.object, r.task),
                ));
            }
            if r.repetitions == 0 {
                return Err(Error::invalid(
                    source,
                    format!("rows[{i}].repetitions"),
                    "at least 1",
                ));
            }
            for m in Metric::ALL {
                let c = r.cell(m);
                for (side, v) in [("baseline", c.baseline), ("exploration", c.exploration)] {
                    if v.iter().any(|x| !x.is_finite() || *x < 0.0) {
                        return Err(Error::invalid_found(
                            source,
                            format!("rows[{i}].{}.{side}", m.key()),
                            "[mean, std], finite and >= 0 (SI)",
                            format!("{v:?}"),
                        ));
                    }
                }
            }
        }
        Ok(PaperTable {
            source: f.source,
            rows: f.rows,
        })
    }
}

/// Whether hx and the paper agree on one point of a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Agreement {
    /// Both defined and the same.
    Agrees,
    /// Both defined and different.
    Differs,
    /// hx has no value to compare (no successful runs of a method, or too few for a t-test), or the paper's
    /// means are equal.
    Undefined,
}

impl Agreement {
    fn word(self) -> &'static str {
        match self {
            Agreement::Agrees => "agrees",
            Agreement::Differs => "differs",
            Agreement::Undefined => "-",
        }
    }
}

/// One object x task x metric cell, paper and hx side by side (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct CellComparison {
    /// Object name.
    pub object: String,
    /// Task name.
    pub task: String,
    /// The metric.
    pub metric: Metric,
    /// The paper's cell.
    pub paper: PaperCell,
    /// hx's baseline over its successful runs.
    pub hx_baseline: Summary,
    /// hx's exploration over its successful runs.
    pub hx_exploration: Summary,
    /// hx's Welch p-value; `None` when undefined.
    pub hx_p: Option<f64>,
    /// hx's significantly better method (p < .05), if any.
    pub hx_better: Option<String>,
    /// Same sign of exploration minus baseline as the paper's.
    pub direction: Agreement,
    /// hx significant (p < .05) exactly where the paper is.
    pub significance: Agreement,
}

/// Failure counts of one case side by side.
#[derive(Debug, Clone, PartialEq)]
pub struct FailureComparison {
    /// Object name.
    pub object: String,
    /// Task name.
    pub task: String,
    /// The paper's failures (baseline, exploration) of its repetitions.
    pub paper: (usize, usize),
    /// The paper's repetitions per method.
    pub paper_runs: usize,
    /// hx's failed and total runs, baseline.
    pub hx_baseline: (usize, usize),
    /// hx's failed and total runs, exploration.
    pub hx_exploration: (usize, usize),
}

/// hx's Table I beside the paper's, for the cases both have.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperComparison {
    /// The paper table's source.
    pub source: String,
    /// Cells in paper row order, metrics in Table I order.
    pub cells: Vec<CellComparison>,
    /// Failure counts in paper row order.
    pub failures: Vec<FailureComparison>,
}

/// Sign of `b - a` as -1, 0 or 1.
fn sign(a: f64, b: f64) -> i8 {
    if b > a {
        1
    } else if b < a {
        -1
    } else {
        0
    }
}

/// hx's evaluation beside the paper's table: a row of the paper enters when hx has runs of that object and
/// task (either method). `None` when no case matches.
pub fn compare(ev: &Evaluation, paper: &PaperTable) -> Option<PaperComparison> {
    let mut cells = Vec::new();
    let mut failures = Vec::new();
    for row in &paper.rows {
        let base = ev.group(&row.object, &row.task, "baseline");
        let expl = ev.group(&row.object, &row.task, "exploration");
        if base.is_none() && expl.is_none() {
            continue;
        }
        let empty = Summary {
            n: 0,
            mean: None,
            std: None,
        };
        let runs = |g: Option<&GroupStats>| g.map_or((0, 0), |g| (g.n_failed, g.n_runs));
        failures.push(FailureComparison {
            object: row.object.clone(),
            task: row.task.clone(),
            paper: (row.failures.baseline, row.failures.exploration),
            paper_runs: row.repetitions,
            hx_baseline: runs(base),
            hx_exploration: runs(expl),
        });
        for m in Metric::ALL {
            let pc = *row.cell(m);
            let hb = base.map_or(empty, |g| *g.summary(m));
            let he = expl.map_or(empty, |g| *g.summary(m));
            let hc = ev.comparison(&row.object, &row.task, m);
            let p = hc.and_then(|c| c.welch.map(|w| w.p));
            let paper_dir = sign(pc.baseline[0], pc.exploration[0]);
            let direction = match (hb.mean, he.mean) {
                (Some(b), Some(e)) if paper_dir != 0 => {
                    if sign(b, e) == paper_dir {
                        Agreement::Agrees
                    } else {
                        Agreement::Differs
                    }
                }
                _ => Agreement::Undefined,
            };
            let significance = match p {
                Some(p) if (p < ALPHA) == pc.significant => Agreement::Agrees,
                Some(_) => Agreement::Differs,
                None => Agreement::Undefined,
            };
            cells.push(CellComparison {
                object: row.object.clone(),
                task: row.task.clone(),
                metric: m,
                paper: pc,
                hx_baseline: hb,
                hx_exploration: he,
                hx_p: p,
                hx_better: hc.and_then(|c| c.better.clone()),
                direction,
                significance,
            });
        }
    }
    (!failures.is_empty()).then(|| PaperComparison {
        source: paper.source.clone(),
        cells,
        failures,
    })
}

impl PaperComparison {
    /// Cells where the point is defined, and where it agrees: `(agree, defined)`.
    pub fn count(&self, point: impl Fn(&CellComparison) -> Agreement) -> (usize, usize) {
        let defined: Vec<Agreement> = self
            .cells
            .iter()
            .map(point)
            .filter(|a| *a != Agreement::Undefined)
            .collect();
        (
            defined.iter().filter(|a| **a == Agreement::Agrees).count(),
            defined.len(),
        )
    }

    /// The side-by-side table as markdown (human units, 3 decimals like the paper).
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# Table I beside the paper's\n");
        let _ = writeln!(s, "Paper: {}\n", self.source);
        let _ = writeln!(
            s,
            "Mean ± sample std over successful runs; **bold**: significantly better (Welch, p < .05), in the \
             paper as it marks it, in hx by its p-value (in brackets). direction: exploration minus baseline has \
             the paper's sign; significance: hx is significant exactly where the paper is; `-`: not defined \
             (direction: a method without successful runs; significance: no t-test, fewer than 2 successful \
             runs of a method).\n"
        );
        let _ = writeln!(
            s,
            "| obj. | task | metric | paper baseline | paper exploration | hx baseline | hx exploration | direction | significance |"
        );
        let _ = writeln!(s, "|---|---|---|---:|---:|---:|---:|---|---|");
        for c in &self.cells {
            let m = c.metric;
            let paper = |v: [f64; 2], bold: bool| {
                let k = m.human_scale();
                let t = format!("{:.3} ± {:.3}", v[0] * k, v[1] * k);
                if bold {
                    format!("**{t}**")
                } else {
                    t
                }
            };
            let hx = |sum: &Summary, name: &str| {
                let t = fmt_summary(sum, m);
                if c.hx_better.as_deref() == Some(name) {
                    format!("**{t}**")
                } else {
                    t
                }
            };
            let p = c
                .hx_p
                .map(|p| format!(" ({})", fmt_p(p)))
                .unwrap_or_default();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {}{p} | {} | {} |",
                c.object,
                c.task,
                m.title(),
                paper(c.paper.baseline, false),
                paper(c.paper.exploration, c.paper.significant),
                hx(&c.hx_baseline, "baseline"),
                hx(&c.hx_exploration, "exploration"),
                c.direction.word(),
                c.significance.word(),
            );
        }
        let (da, dn) = self.count(|c| c.direction);
        let (sa, sn) = self.count(|c| c.significance);
        let _ = writeln!(
            s,
            "\nDirection agrees in {da} of {dn} cells where it is defined; significance in {sa} of {sn} (of {} cells).\n",
            self.cells.len()
        );
        let _ = writeln!(s, "## Failures\n");
        let _ = writeln!(
            s,
            "| obj. | task | paper baseline | paper exploration | hx baseline | hx exploration |"
        );
        let _ = writeln!(s, "|---|---|---:|---:|---:|---:|");
        let (mut pb, mut pe, mut hb, mut he, mut pn, mut hbn, mut hen) = (0, 0, 0, 0, 0, 0, 0);
        for f in &self.failures {
            let _ = writeln!(
                s,
                "| {} | {} | {} of {} | {} of {} | {} of {} | {} of {} |",
                f.object,
                f.task,
                f.paper.0,
                f.paper_runs,
                f.paper.1,
                f.paper_runs,
                f.hx_baseline.0,
                f.hx_baseline.1,
                f.hx_exploration.0,
                f.hx_exploration.1
            );
            pb += f.paper.0;
            pe += f.paper.1;
            pn += f.paper_runs;
            hb += f.hx_baseline.0;
            hbn += f.hx_baseline.1;
            he += f.hx_exploration.0;
            hen += f.hx_exploration.1;
        }
        let _ = writeln!(
            s,
            "| all | | {pb} of {pn} | {pe} of {pn} | {hb} of {hbn} | {he} of {hen} |"
        );
        s
    }
}

#[cfg(test)]
mod tests;
