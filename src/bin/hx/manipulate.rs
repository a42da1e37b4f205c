//! `hx manipulate`: lift the object and execute a learned task on the simulated hand, with the method's
//! GFO forces (`--contact`) or the virtual-spring baseline (`--baseline vsf`); writes the run log.

use crate::ui::{self, Ui};
use hx::control::{
    task_name, ManipulateParams, Method, TargetMode, DEFAULT_GFO_BOUNDS,
    DEFAULT_VSF_SQUEEZE_PER_WEIGHT,
};
use hx::sim::{run_simulated, Fidelity, SimulatedRun};
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `hx manipulate`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("method").required(true).args(["contact", "baseline"])))]
pub struct Args {
    /// Learned task (DMP model from `hx learn`).
    #[arg(long)]
    dmp: PathBuf,
    /// Object: a built-in name (obj1, obj2, obj3) or a JSON file.
    #[arg(long)]
    object: String,
    /// The method: grasp forces from the GFO with this contact model (from `hx explore`).
    #[arg(long)]
    contact: Option<PathBuf>,
    /// The baseline: virtual springs.
    #[arg(long, value_enum)]
    baseline: Option<BaselineArg>,
    /// Seed of the simulator's noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Task duration (s); default: the demonstration's.
    #[arg(long)]
    duration: Option<f64>,
    /// Goal offset from the demonstrated goal: pose JSON (inline or file, see docs/dmp.md).
    #[arg(long)]
    goal_offset: Option<String>,
    /// Task name in the log (default: the DMP file name).
    #[arg(long)]
    task: Option<String>,
    /// Simulator fidelity.
    #[arg(long, value_enum, default_value_t = Fidelity::Articulated)]
    fidelity: Fidelity,
    #[command(flatten)]
    tips: crate::tips::TipArgs,
    /// Lower bound of the GFO normal forces (N); the default is about the baseline's initial squeeze (3
    /// object weights for the 0.1-0.14 kg objects), so both methods grip about as hard.
    #[arg(long, default_value_t = DEFAULT_GFO_BOUNDS.f_min)]
    f_min: f64,
    /// Upper bound of the GFO force magnitudes (N).
    #[arg(long, default_value_t = DEFAULT_GFO_BOUNDS.f_max)]
    f_max: f64,
    /// The method's fingertip position targets: each finger's trajectory target (the paper), or only their
    /// rigid-motion part within the joint ranges (docs/control.md).
    #[arg(long, value_enum, default_value_t = TargetMode::Trajectory)]
    targets: TargetMode,
    /// Baseline: initial spring force per finger, in object weights.
    #[arg(long, default_value_t = DEFAULT_VSF_SQUEEZE_PER_WEIGHT)]
    vsf_squeeze: f64,
    /// Lift height (m).
    #[arg(long, default_value_t = 0.05)]
    lift: f64,
    /// Run log to write (default: runs/OBJECT-TASK-METHOD-SEED.mcap).
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
    /// Write the GFO's wall-clock solve time of every tick into the log (`/hand/command` solve_time_s;
    /// otherwise 0). A machine measurement: with it, two runs of the same seed no longer give identical
    /// bytes. The summary line prints the mean and maximum either way.
    #[arg(long)]
    log_solve_time: bool,
    /// Log format: `ros2` (version 2: the ROS 2 profile, CDR, docs/formats.md) or `json` (version 1, the
    /// JSON logs of hx before version 2, for tools that read only those).
    #[arg(long, value_enum, default_value_t = LogFormatArg::Ros2)]
    log_format: LogFormatArg,
    /// Print the summary as a JSON object (SI units, docs/cli.md) instead of text.
    #[arg(long)]
    json: bool,
}

/// `--baseline`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BaselineArg {
    /// Virtual springs toward the grasp centre (Sec. V).
    Vsf,
}

/// `--log-format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormatArg {
    /// Version 2: ROS 2 profile, CDR messages.
    Ros2,
    /// Version 1: JSON messages.
    Json,
}

impl LogFormatArg {
    fn format(self) -> hx::log::LogFormat {
        match self {
            LogFormatArg::Ros2 => hx::log::LogFormat::Ros2,
            LogFormatArg::Json => hx::log::LogFormat::Json,
        }
    }
}

/// Longest task `hx manipulate` runs, seconds (the simulator steps at 1 kHz and logs every tick).
const MAX_DURATION_S: f64 = 600.0;

/// Runs `hx manipulate`.
pub fn run(args: Args, ui: &Ui) -> anyhow::Result<()> {
    let method = match (&args.contact, &args.baseline) {
        (Some(p), _) => Method::Exploration(p.clone()),
        _ => Method::Baseline,
    };
    let (model, _, _) = hx::dmp::ModelFile::read(&args.dmp)?;
    let mut params = ManipulateParams {
        duration: args.duration.unwrap_or(model.duration),
        lift_height: args.lift,
        log_solve_time: args.log_solve_time,
        targets: args.targets,
        ..Default::default()
    };
    for (name, v) in [
        ("--duration", params.duration),
        ("--lift", params.lift_height),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(hx::Error::invalid_found(
                "command line",
                name,
                "a finite non-negative number",
                v,
            )
            .into());
        }
    }
    // Checked before the run allocates its per-tick buffers.
    if params.duration > MAX_DURATION_S {
        let (source, field) = match args.duration {
            Some(_) => ("command line".to_string(), "--duration"),
            None => (args.dmp.display().to_string(), "duration"),
        };
        return Err(hx::Error::invalid_found(
            source,
            field,
            format!("a task of at most {MAX_DURATION_S} s for hx manipulate"),
            params.duration,
        )
        .into());
    }
    if let Some(g) = &args.goal_offset {
        params.goal_offset = Some(hx::dmp::model::parse_pose_arg(g, "--goal-offset")?);
    }
    let task = args.task.clone().unwrap_or_else(|| task_name(&args.dmp));
    let object_name = std::path::Path::new(&args.object)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| args.object.clone());
    let output = args.output.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "runs/{object_name}-{task}-{}-{}.mcap",
            method.name(),
            args.seed
        ))
    });
    let run = SimulatedRun {
        dmp: args.dmp.clone(),
        task: Some(task),
        object: args.object.clone(),
        method,
        seed: args.seed,
        fidelity: args.fidelity,
        tip_contact: args.tips.tip_contact,
        tip_position: args.tips.position.tip_position,
        bounds: hx::grasp::GfoBounds {
            f_min: args.f_min,
            f_max: args.f_max,
        },
        vsf_squeeze_per_weight: args.vsf_squeeze,
        params,
        output: output.clone(),
        log_format: args.log_format.format(),
        command: std::env::args().collect::<Vec<_>>().join(" "),
    };
    let spinner = ui.spinner(format!(
        "hx manipulate: {} on {} ({:.1} s task)",
        run.task.as_deref().unwrap_or("task"),
        args.object,
        run.params.duration
    ));
    let o = run_simulated(&run);
    ui::clear(spinner);
    let o = o?;
    if args.json {
        let statuses: serde_json::Map<String, serde_json::Value> = o
            .statuses
            .iter()
            .map(|(k, v)| (k.to_string(), json!(v)))
            .collect();
        let bins: Vec<_> = o
            .solve_time_histogram
            .iter()
            .enumerate()
            .map(|(i, n)| {
                json!({
                    "upper_s": hx::control::SOLVE_TIME_BINS_S.get(i),
                    "count": n,
                })
            })
            .collect();
        ui::print_json(&json!({
            "command": "manipulate",
            "version": 1,
            "output": output.display().to_string(),
            "ticks": o.ticks,
            "end_time_s": o.end_time,
            "force_statuses": statuses,
            "solve_time_mean_s": o.solve_time_mean_s,
            "solve_time_p50_s": o.solve_time_p50_s,
            "solve_time_p99_s": o.solve_time_p99_s,
            "solve_time_max_s": o.solve_time_max_s,
            "solve_time_histogram": bins,
            "outcome": if o.failed { "failure" } else { "success" },
            "reason": o.reason,
        }))?;
        if o.failed {
            return Err(hx::Error::failed(format!(
                "run logged as a failure: {}",
                o.reason.unwrap_or_default()
            ))
            .into());
        }
        return Ok(());
    }
    let statuses: Vec<String> = o.statuses.iter().map(|(k, v)| format!("{k} {v}")).collect();
    println!(
        "{}: {} ticks, {:.2} s simulated; forces: {}; solver mean {:.1} us, p50 {:.1} us, p99 {:.1} us, max {:.1} us",
        output.display(),
        o.ticks,
        o.end_time,
        statuses.join(", "),
        o.solve_time_mean_s * 1e6,
        o.solve_time_p50_s * 1e6,
        o.solve_time_p99_s * 1e6,
        o.solve_time_max_s * 1e6
    );
    if o.solve_time_histogram.iter().any(|&n| n > 0) && o.solve_time_max_s > 0.0 {
        println!(
            "solver time per tick: {}",
            solve_time_bins(&o.solve_time_histogram)
        );
    }
    if o.failed {
        return Err(hx::Error::failed(format!(
            "run logged as a failure: {}",
            o.reason.unwrap_or_default()
        ))
        .into());
    }
    println!("outcome: success");
    Ok(())
}

/// The solver-time histogram as `<= 25 us: n, ..., > 2000 us: n` (empty bins left out).
fn solve_time_bins(h: &[usize]) -> String {
    let edges = hx::control::SOLVE_TIME_BINS_S;
    h.iter()
        .enumerate()
        .filter(|(_, &n)| n > 0)
        .map(|(i, n)| match edges.get(i) {
            Some(e) => format!("<= {:.0} us: {n}", e * 1e6),
            None => format!("> {:.0} us: {n}", edges[edges.len() - 1] * 1e6),
        })
        .collect::<Vec<_>>()
        .join(", ")
}
