//! `hx sim`: a quick look at a simulated grasp.

use hx::sim::{run_sim, Fidelity, SimRunOptions};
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
    /// Hand fidelity: articulated or fingertips.
    #[arg(long, default_value = "articulated")]
    fidelity: String,
    /// Noise seed (same seed, same log).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Lift the arm by this much during the hold (m).
    #[arg(long, default_value_t = 0.0)]
    lift: f64,
    /// Write an MCAP log here.
    #[arg(long)]
    log: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let fidelity: Fidelity = args.fidelity.parse()?;
    let command_line = std::iter::once("hx".to_string())
        .chain(std::env::args().skip(1))
        .collect::<Vec<_>>()
        .join(" ");
    let opts = SimRunOptions {
        object: args.object,
        seconds: args.seconds,
        fidelity,
        seed: args.seed,
        lift: args.lift,
        log: args.log.clone(),
        command_line,
    };
    let wall = std::time::Instant::now();
    let s = run_sim(&opts)?;
    let secs = wall.elapsed().as_secs_f64();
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
    if let Some(p) = &args.log {
        println!("log: {}", p.display());
    }
    Ok(())
}
