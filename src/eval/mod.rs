//! Evaluation: contact loss (eq. 10), tracking errors (eq. 11), Welch's t-test, tables and figures.
//!
//! Pure parts: [`metrics`] (one run's time series to its metrics), [`stats`] (summaries, Welch's t-test),
//! [`table`] (grouping and Table I as markdown/CSV/JSON), [`figures`] (Fig. 7 and Fig. 8 as SVG), [`paper`]
//! (the paper's Table I beside hx's).
//! The edges: [`read_run`]/[`evaluate_logs`] read run logs, [`write_outputs`] writes everything atomically. The run-log contract is in `docs/eval.md`.

pub mod figures;
pub mod metrics;
pub mod paper;
pub mod read;
pub mod stats;
pub mod table;

pub use metrics::{RunData, RunLabel, RunMetrics, DEFAULT_TOUCH_THRESHOLD};
pub use read::{evaluate_logs, read_run, write_run_log, write_run_log_in};
pub use stats::{summarize, welch_from_moments, welch_t_test, Summary, WelchTest};
pub use table::{build_evaluation, Evaluation, Metric, RunRecord, Skipped};

use crate::error::Result;
use crate::output::{write_bytes_atomic, write_json_atomic};
use std::path::{Path, PathBuf};

/// Which case Fig. 8 shows (`None`: see [`figures::fig8_case`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Fig8Case {
    /// Object name.
    pub object: Option<String>,
    /// Task name.
    pub task: Option<String>,
}

/// What [`write_outputs`] wrote, and the figures it did not draw with why.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Outputs {
    /// The files written.
    pub written: Vec<PathBuf>,
    /// One line per figure left out because it would be empty (`fig8.svg not drawn: ...`).
    pub not_drawn: Vec<String>,
}

/// Writes `table1.md`, `table1.csv`, `table1.json`, `fig7.svg` and `fig8.svg` into `dir`, each atomically,
/// and `table1-paper.md` ([`paper::compare`]) when the runs include a case of the paper's Table I; a figure
/// that would be empty is not written and is named in [`Outputs::not_drawn`].
pub fn write_outputs(ev: &Evaluation, dir: &Path, fig8: &Fig8Case) -> Result<Outputs> {
    let mut written = Vec::new();
    let mut not_drawn = Vec::new();
    let mut put = |name: &str, bytes: &[u8]| -> Result<()> {
        let p = dir.join(name);
        write_bytes_atomic(&p, bytes)?;
        written.push(p);
        Ok(())
    };
    put("table1.md", ev.to_markdown().as_bytes())?;
    put("table1.csv", ev.to_csv().as_bytes())?;
    match figures::fig7_empty(ev) {
        Some(why) => not_drawn.push(why),
        None => put("fig7.svg", figures::fig7_svg(ev)?.as_bytes())?,
    }
    match figures::fig8_case(ev, fig8.object.as_deref(), fig8.task.as_deref()) {
        Some((o, t)) => match figures::fig8_empty(ev, &o, &t) {
            Some(why) => not_drawn.push(why),
            None => put("fig8.svg", figures::fig8_svg(ev, &o, &t)?.as_bytes())?,
        },
        None => not_drawn.push(
            "fig8.svg not drawn: no such object / task case (--fig8-object, --fig8-task)"
                .to_string(),
        ),
    }
    if let Some(c) = paper::compare(ev, &paper::PaperTable::embedded()?) {
        put("table1-paper.md", c.to_markdown().as_bytes())?;
    }
    let p = dir.join("table1.json");
    write_json_atomic(&p, &ev.to_json())?;
    written.push(p);
    Ok(Outputs { written, not_drawn })
}
