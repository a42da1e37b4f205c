//! `hx evaluate RUN.mcap... [-o results/] [--json] [--touch-threshold N]`

use crate::ui::{self, Ui};
use std::path::PathBuf;

/// Table I, Welch's t-tests and Fig. 7/8 from manipulation run logs (paper Sec. V).
#[derive(clap::Args)]
pub struct Args {
    /// Run logs (MCAP, the run-log contract of docs/eval.md).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Output folder for table1.{md,csv,json}, fig7.svg and fig8.svg.
    #[arg(
        short = 'o',
        long = "output",
        alias = "out",
        default_value = "results",
        value_name = "DIR"
    )]
    out: PathBuf,
    /// Print table1.json to stdout instead of the markdown table.
    #[arg(long)]
    json: bool,
    /// Touch threshold a_f of eq. 10 (N): a finger touches when its force reading exceeds it.
    #[arg(long, default_value_t = hx::eval::DEFAULT_TOUCH_THRESHOLD, value_name = "N")]
    touch_threshold: f64,
    /// Object shown in fig8.svg (default: the first object).
    #[arg(long)]
    fig8_object: Option<String>,
    /// Task shown in fig8.svg (default: the object's second task, else its first).
    #[arg(long)]
    fig8_task: Option<String>,
}

pub fn run(args: Args, ui: &Ui) -> anyhow::Result<()> {
    if !(args.touch_threshold.is_finite() && args.touch_threshold >= 0.0) {
        return Err(hx::Error::invalid_found(
            "command line",
            "--touch-threshold",
            "a finite force >= 0 (N)",
            args.touch_threshold,
        )
        .into());
    }
    let bar = ui.bar(
        args.files.len() as u64,
        "evaluating {bar:30} {pos}/{len} logs",
    );
    let ev = hx::eval::evaluate_logs(&args.files, args.touch_threshold, &|| {
        if let Some(b) = &bar {
            b.inc(1)
        }
    });
    ui::clear(bar);
    if ev.runs.iter().all(|r| r.label.failed) {
        // nothing to tabulate: no output rather than empty tables
        for s in &ev.skipped {
            eprintln!("hx: skipped {}: {}", s.source, s.error);
        }
        let why = if ev.runs.is_empty() {
            format!(
                "none of the {} run logs could be evaluated",
                args.files.len()
            )
        } else {
            format!(
                "none of the {} evaluated runs succeeded (each lost the object or failed)",
                ev.runs.len()
            )
        };
        return Err(
            hx::Error::failed(format!("{why}; nothing written to {}", args.out.display())).into(),
        );
    }
    let fig8 = hx::eval::Fig8Case {
        object: args.fig8_object,
        task: args.fig8_task,
    };
    let outputs = hx::eval::write_outputs(&ev, &args.out, &fig8)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&ev.to_json())?);
    } else {
        print!("{}", ev.to_markdown());
    }
    if ui.verbosity == ui::Verbosity::Normal {
        for p in &outputs.written {
            eprintln!("hx: wrote {}", p.display());
        }
    }
    for why in &outputs.not_drawn {
        ui.warn(why);
    }
    for s in &ev.skipped {
        eprintln!("hx: skipped {}: {}", s.source, s.error);
    }
    if !ev.skipped.is_empty() {
        let names: Vec<&str> = ev.skipped.iter().map(|s| s.source.as_str()).collect();
        return Err(hx::Error::failed(format!(
            "{} of {} run logs could not be evaluated: {}",
            names.len(),
            args.files.len(),
            names.join(", ")
        ))
        .into());
    }
    Ok(())
}
