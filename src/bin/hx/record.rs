//! `hx record`: a simulated kinesthetic demonstration.

use crate::ui::{self, Ui};
use hx::sim::Fidelity;
use hx::sim::{record, RecordOptions};
use serde_json::json;
use std::path::PathBuf;

/// Record a demonstration on the simulated hand: the object is grasped with virtual springs and a teacher moves
/// it along the task's path while the hand complies; the log is what `hx learn` reads.
#[derive(clap::Args)]
pub struct Args {
    /// Task: a built-in name (task1, task2) or a task file (JSON, see docs/dmp.md).
    #[arg(long)]
    task: String,
    /// Object: a built-in name (obj1, obj2, obj3) or an object file (JSON, see docs/objects.md).
    #[arg(long, default_value = "obj1")]
    object: String,
    /// The demonstration log to write (default: demos/TASK.mcap).
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
    /// Seed of the object's variation (placement, friction; 0 = nominal) and of the sensor noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Hand fidelity: articulated (the default, as for the other commands) or fingertips.
    #[arg(long, value_enum, default_value_t = Fidelity::Articulated)]
    fidelity: Fidelity,
    /// Initial spring force per finger, in object weights.
    #[arg(long, default_value_t = hx::control::DEFAULT_VSF_SQUEEZE_PER_WEIGHT)]
    squeeze: f64,
    /// Stiffness of the teacher's hold of each fingertip on its contact, along the surface (N/m).
    #[arg(long, default_value_t = 2000.0)]
    finger_stiffness: f64,
    /// Print the summary as a JSON object (SI units, docs/cli.md) instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args, ui: &Ui) -> anyhow::Result<()> {
    let fidelity = args.fidelity;
    let output = args.output.clone().unwrap_or_else(|| {
        let name = args
            .task
            .trim_start_matches("task:")
            .rsplit('/')
            .next()
            .unwrap_or("demo")
            .trim_end_matches(".json")
            .to_string();
        PathBuf::from("demos").join(format!("{name}.mcap"))
    });
    let mut opts = RecordOptions::new(&args.task, &args.object, output.clone());
    opts.seed = args.seed;
    opts.fidelity = fidelity;
    opts.squeeze_per_weight = args.squeeze;
    opts.finger_stiffness = args.finger_stiffness;
    opts.command_line = ui::command_line();
    let spinner = ui.spinner(format!("hx record: {} on {}", args.task, args.object));
    let s = record(&opts);
    ui::clear(spinner);
    let s = s?;
    let mut warnings = Vec::new();
    if s.frame_vs_object_position_max > 5e-3 || s.frame_vs_object_rotation_max > 5f64.to_radians() {
        warnings.push(format!(
            "the fingertips did not follow the object (virtual frame off its motion by up to {:.1} mm, {:.1} deg): this demonstration does not represent the teacher's motion",
            s.frame_vs_object_position_max * 1e3,
            s.frame_vs_object_rotation_max.to_degrees()
        ));
    }
    // why the tips could not follow, or where the demonstration leaves this hand's joint range
    warnings.extend(s.causes());
    if args.json {
        ui::print_json(&json!({
            "command": "record",
            "version": 1,
            "task": s.task,
            "object": s.object,
            "duration_s": s.duration,
            "samples": s.samples,
            "output": output.display().to_string(),
            "object_translation_m": s.object_translation,
            "object_rotation_rad": s.object_rotation,
            "frame_vs_object_position_max_m": s.frame_vs_object_position_max,
            "frame_vs_object_rotation_max_rad": s.frame_vs_object_rotation_max,
            "max_contact_slip_m": s.max_contact_slip,
            "min_joint_margin_rad": s.min_joint_margin.0,
            "min_joint_margin_joint": s.min_joint_margin.1,
            "warnings": warnings,
        }))?;
        for w in &warnings {
            ui.warn(w);
        }
        return Ok(());
    }
    println!(
        "recorded {} on {}: {:.2} s, {} control ticks (1 kHz) -> {}",
        s.task,
        s.object,
        s.duration,
        s.samples,
        output.display()
    );
    println!(
        "object moved {:.2} cm and turned {:.2} deg",
        s.object_translation * 100.0,
        s.object_rotation.to_degrees(),
    );
    println!(
        "virtual frame vs object motion: max {:.3} mm, {:.3} deg; largest contact slip on the object {:.3} mm",
        s.frame_vs_object_position_max * 1e3,
        s.frame_vs_object_rotation_max.to_degrees(),
        s.max_contact_slip * 1e3
    );
    println!(
        "smallest joint margin {:.1} deg ({}), the nearest any joint came to a limit",
        // rounded to the printed 0.1 deg before the sign is kept (no "-0.0"); negative: past the limit
        (s.min_joint_margin.0.to_degrees() * 10.0).round() / 10.0 + 0.0,
        s.min_joint_margin.1
    );
    for w in &warnings {
        ui.warn(w);
    }
    Ok(())
}
