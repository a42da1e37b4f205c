//! `hx sim`: a quick look at a simulated grasp.

use crate::ui::{self, Ui};
use hx::sim::{run_sim, Fidelity, SimRunOptions};
use serde_json::json;
use std::path::PathBuf;

/// Place an object on the table, pre-grasp it, hold it with forces toward the centre, log and summarise.
#[derive(clap::Args)]
pub struct Args {
    /// Object: a built-in name (obj1, obj2, obj3) or an object file (JSON, see docs/objects.md).
    #[arg(long, default_value = "obj2")]
    object: String,
    /// Simulated time of the hold after the pre-grasp (s).
    #[arg(long, default_value_t = 5.0)]
    seconds: f64,
    /// Hand fidelity.
    #[arg(long, value_enum, default_value_t = Fidelity::Articulated)]
    fidelity: Fidelity,
    #[command(flatten)]
    tips: crate::tips::TipArgs,
    /// Noise seed (same seed, same log).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Lift the arm by this much during the hold (m).
    #[arg(long, default_value_t = 0.0)]
    lift: f64,
    /// Write the MCAP log here.
    #[arg(short = 'o', long = "output", alias = "log", value_name = "FILE")]
    output: Option<PathBuf>,
    /// Print the summary as a JSON object (SI units, docs/cli.md) instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args, ui: &Ui) -> anyhow::Result<()> {
    let fidelity = args.fidelity;
    let command_line = ui::command_line();
    let opts = SimRunOptions {
        object: args.object,
        seconds: args.seconds,
        fidelity,
        tip_contact: args.tips.tip_contact,
        tip_position: args.tips.position.tip_position,
        seed: args.seed,
        lift: args.lift,
        log: args.output.clone(),
        command_line,
    };
    let wall = std::time::Instant::now();
    let spinner = ui.spinner(format!(
        "hx sim: {} s of hold on {}",
        opts.seconds, opts.object
    ));
    let s = run_sim(&opts);
    ui::clear(spinner);
    let s = s?;
    let secs = wall.elapsed().as_secs_f64();
    if args.json {
        let fingers: Vec<_> = s
            .fingers
            .iter()
            .enumerate()
            .map(|(k, f)| {
                json!({
                    "name": f,
                    "centre_force_deviation_rad": s.centre_force_deviation[k],
                    "mean_contact_force_n": s.mean_force[k],
                })
            })
            .collect();
        return ui::print_json(&json!({
            "command": "sim",
            "version": 1,
            "object": s.object,
            "fidelity": s.fidelity.as_str(),
            "sim_time_s": s.sim_time,
            "steps": s.steps,
            "friction_cone_half_angle_rad": s.cone,
            "fingers": fingers,
            "object_displacement_world_m": s.object_displacement_world,
            "object_displacement_hand_m": s.object_displacement_hand,
            "max_contact_slip_m": s.max_slip,
            "wall_time_s": secs,
            "log": args.output.as_ref().map(|p| p.display().to_string()),
        }));
    }
    println!(
        "object {} ({} fidelity), {:.3} s simulated in {} steps",
        s.object,
        s.fidelity.as_str(),
        s.sim_time,
        s.steps
    );
    println!("friction cone half-angle: {:.1} deg", s.cone.to_degrees());
    println!("finger   force toward centre vs normal (deg)   mean contact force (N)");
    for (k, f) in s.fingers.iter().enumerate() {
        println!(
            "{f:<8} {:>10.1} {:>30.3}",
            s.centre_force_deviation[k].to_degrees(),
            s.mean_force[k]
        );
    }
    println!(
        "object displacement over the hold: {:.2} mm in the world, {:.2} mm relative to the hand",
        s.object_displacement_world * 1e3,
        s.object_displacement_hand * 1e3
    );
    println!(
        "largest contact slip relative to the object: {:.2} mm",
        s.max_slip * 1e3
    );
    println!(
        "real-time factor: {:.1}x ({:.2} s wall)",
        s.sim_time / secs.max(1e-9),
        secs
    );
    if let Some(p) = &args.output {
        println!("log: {}", p.display());
    }
    Ok(())
}
