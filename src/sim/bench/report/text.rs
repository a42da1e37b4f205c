//! The benchmark's human- and spreadsheet-facing outputs: `benchmark.csv` (SI units), `benchmark.md` (degrees
//! and percentages, labelled) and [`write_outputs`], which writes them beside `benchmark.json` and `errors.svg`.

use super::{BenchmarkFile, Case, Manipulation, Spread, Summary, MU_BELOW_TRUTH};
use crate::error::Result;
use crate::output::{write_bytes_atomic, write_json_atomic};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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
    s.push_str(",model_mu,holdable");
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
        let _ = write!(
            s,
            ",{},{}",
            num(e.mu),
            e.holdable.map_or(String::new(), |h| h.to_string())
        );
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
            "explored grasps whose initial contacts hold the object at rest under the truth / cannot / not known"
                .into(),
            format!(
                "{} / {} / {}",
                s.holdable,
                s.not_holdable,
                s.explorations_finished - s.holdable - s.not_holdable
            ),
        ),
        (
            "method success, explored cases whose initial contacts hold under the truth".into(),
            s.method_on_holdable.percent(),
        ),
        (
            "baseline success, the same cases".into(),
            s.baseline_on_holdable.percent(),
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
         parameters `{}`{}; GFO bounds {}-{} N, baseline squeeze {} object weights.\n",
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
        if st.tip_position == crate::sim::TipPosition::ContactPoint.as_str() {
            String::new()
        } else {
            format!(", fingertip positions `{}`", st.tip_position)
        },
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
            "- {} seed {}, {which}: {}{}",
            c.object,
            c.seed,
            r.reason.as_deref().unwrap_or(""),
            if c.exploration.holdable == Some(false) {
                " (its initial contacts cannot hold the object at rest under the truth)"
            } else {
                ""
            }
        );
    }
    m
}

/// Writes `benchmark.json`, `benchmark.csv`, `benchmark.md` and `errors.svg` into `dir`, each atomically;
/// returns the paths.
pub fn write_outputs(f: &BenchmarkFile, dir: &Path) -> Result<Vec<PathBuf>> {
    let svg = crate::sim::bench::figure::errors_svg(f)?;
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
