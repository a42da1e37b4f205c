//! `hx learn`: learn a pose DMP from a demonstration and report how well it reproduces it.

use crate::ui::{self, Ui};
use hx::dmp::pose::DEFAULT_BASIS;
use hx::dmp::source::{SourceOptions, DEFAULT_RATE};
use hx::dmp::{Constants, Encoding, LearnOptions, ModelFile};
use serde_json::json;
use std::path::PathBuf;

/// Learn DMPs of the virtual object frame from a demonstration.
#[derive(clap::Args)]
pub struct Args {
    /// The demonstration: an hx demo `.mcap` (`/frame/virtual`), a rosbag2 (`.mcap` file or directory) with
    /// fingertip PoseArrays or Allegro joint states, a DMPBBO trajectory `.txt`, or a task (`task:task2`,
    /// `data/tasks/task2.json`). Several demonstrations are averaged in phase.
    #[arg(required = true, num_args = 1..)]
    pub demo: Vec<String>,
    /// Model file to write (default: the demo's name + `.dmp.json` in the current folder).
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
    /// Basis functions per dimension.
    #[arg(long, default_value_t = DEFAULT_BASIS)]
    pub basis: usize,
    /// Orientation encoding.
    #[arg(long, value_enum, default_value_t = Encoding::Quaternion)]
    pub orientation: Encoding,
    /// Sample rate (Hz) of task demos; denser demos are thinned to it.
    #[arg(long, default_value_t = DEFAULT_RATE)]
    pub rate: f64,
    /// The rosbag2 channel to learn from: geometry_msgs/msg/PoseArray fingertips or sensor_msgs/msg/JointState
    /// with the Allegro driver's joint names, decoded by the channel's schema. Default: the bag's one PoseArray
    /// channel, else its one JointState channel, whatever their topics.
    #[arg(long)]
    pub topic: Option<String>,
    /// Print the summary as a JSON object (SI units, docs/cli.md) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `hx learn`.
pub fn run(args: Args, _ui: &Ui) -> anyhow::Result<()> {
    let opt = LearnOptions {
        encoding: args.orientation,
        basis: args.basis,
        constants: Constants::default(),
    };
    let src = SourceOptions {
        rate: args.rate,
        topic: args.topic.clone(),
    };
    let specs: Vec<&str> = args.demo.iter().map(|s| s.as_str()).collect();
    let l = hx::dmp::learn_from_specs(&specs, &opt, &src)?;
    let out = args
        .output
        .unwrap_or_else(|| hx::dmp::default_model_path(&args.demo[0]));
    ModelFile::new(&l.dmp, &l.demo, &args.demo.join(" + ")).write(&out)?;
    if args.json {
        let e = &l.errors;
        return ui::print_json(&json!({
            "command": "learn",
            "version": 1,
            "encoding": match l.dmp.encoding {
                Encoding::Axes => "axes",
                Encoding::Quaternion => "quaternion",
            },
            "basis": l.dmp.basis.len(),
            "samples": l.demo.t.len(),
            "duration_s": l.dmp.duration,
            "demos": args.demo,
            "output": out.display().to_string(),
            "position_rmse_m": e.position_rmse,
            "position_max_m": e.position_max,
            "orientation_rmse_rad": e.orientation_rmse,
            "orientation_max_rad": e.orientation_max,
            "orthogonality_drift": l.reproduction.drift.map(|d| json!({
                "max_dot": d.max_dot,
                "max_x_norm": d.max_x_norm,
                "max_z_norm": d.max_z_norm,
            })),
        }));
    }
    println!(
        "learned {}, {} basis functions each, from {} samples over {:.2} s ({} demo{}) -> {}",
        match l.dmp.encoding {
            Encoding::Axes => "9 DMPs (axes encoding: position, x axis, z axis)",
            Encoding::Quaternion => "3 position DMPs + 1 quaternion DMP (quaternion encoding)",
        },
        l.dmp.basis.len(),
        l.demo.t.len(),
        l.dmp.duration,
        specs.len(),
        if specs.len() == 1 {
            ""
        } else {
            "s averaged in phase"
        },
        out.display()
    );
    let e = &l.errors;
    println!(
        "reproduction vs demo: position RMSE {:.4} mm (max {:.4} mm), orientation RMSE {:.4} deg (max {:.4} deg)",
        e.position_rmse * 1e3,
        e.position_max * 1e3,
        e.orientation_rmse.to_degrees(),
        e.orientation_max.to_degrees()
    );
    if let Some(d) = l.reproduction.drift {
        println!(
            "orthogonality drift before re-orthonormalisation: max |x.z| {:.2e}, max ||x|-1| {:.2e}, max ||z|-1| {:.2e}",
            d.max_dot, d.max_x_norm, d.max_z_norm
        );
    }
    Ok(())
}
