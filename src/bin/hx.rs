//! The hx command line: parses arguments, calls the library, prints. One module per subcommand.
//!
//! Subcommand modules live in `src/bin/hx/` and are included with `#[path = "hx/CMD.rs"] mod CMD;`.

#[path = "hx/explore.rs"]
mod explore;
#[path = "hx/inspect.rs"]
mod inspect;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[path = "hx/gfo.rs"]
mod gfo;
#[path = "hx/hand.rs"]
mod hand;
#[path = "hx/sim.rs"]
mod sim;

#[derive(Parser)]
#[command(
    name = "hx",
    version,
    about = "Haptic exploration and robust in-hand manipulation of unknown objects"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Profile of MCAP files: channels, counts, times, metadata (any MCAP, ROS 2 bags included).
    Inspect(inspect::Args),
    /// Haptic exploration: find contact normals and friction on the simulated hand, or re-estimate them from a log.
    Explore(explore::Args),
    /// Solve a grasping force optimisation problem (paper eq. 7) from a JSON file.
    Gfo(gfo::Args),
    /// Hand description and kinematics: joints, fingertips, forward kinematics and Jacobians.
    Hand(hand::Args),
    /// Simulate a grasp: place an object, pre-grasp, hold with forces toward the centre, log everything.
    Sim(sim::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("hx: error: {e:#}");
            ExitCode::from(exit_code(&e))
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Cmd::Inspect(a) => inspect::run(a),
        Cmd::Explore(a) => explore::run(a),
        Cmd::Gfo(a) => gfo::run(a),
        Cmd::Hand(a) => hand::run(a),
        Cmd::Sim(a) => sim::run(a),
    }
}

/// 2 for bad usage or input, 1 for a job that ran and failed (see `hx::Error::exit_code`).
fn exit_code(e: &anyhow::Error) -> u8 {
    match e.downcast_ref::<hx::Error>() {
        Some(err) => err.exit_code() as u8,
        None => 1,
    }
}
