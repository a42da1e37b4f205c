//! The hx command line: parses arguments, calls the library, prints. One module per subcommand, beside this
//! file in `src/bin/hx/`.

mod benchmark;
mod evaluate;
mod explore;
mod gfo;
mod hand;
mod inspect;
mod learn;
mod manipulate;
mod objects;
mod record;
mod reproduce;
mod sim;
mod tips;
mod ui;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "hx",
    version,
    about = "Haptic exploration and robust in-hand manipulation of unknown objects"
)]
struct Cli {
    /// No progress and no warnings on stderr (errors are still printed).
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Cmd,
}

/// In pipeline order.
#[derive(Subcommand)]
enum Cmd {
    /// Profile of MCAP files: channels, counts, times, metadata (any MCAP, ROS 2 bags included).
    Inspect(inspect::Args),
    /// Hand description and kinematics: joints, fingertips, forward kinematics and Jacobians.
    Hand(hand::Args),
    /// Generate object families for tests and benchmarks (seeded object files, docs/objects.md).
    Objects(objects::Args),
    /// Simulate a grasp: place an object, pre-grasp, hold with forces toward the centre, log everything.
    Sim(sim::Args),
    /// Solve a grasping force optimisation problem (paper eq. 7) from a JSON file.
    Gfo(gfo::Args),
    /// Record a demonstration on the simulated hand: a teacher moves the grasped object along a task's path.
    Record(record::Args),
    /// Learn DMPs of the virtual object frame from a demonstration (hx/rosbag2 MCAP, DMPBBO text, task).
    Learn(learn::Args),
    /// Reproduce a learned motion with a new start, goal and duration.
    Reproduce(reproduce::Args),
    /// Haptic exploration: estimate contact normals and friction by touch (simulated hand or recorded log).
    Explore(explore::Args),
    /// Lift the object and execute a learned task on the simulated hand (method or baseline); log the run.
    Manipulate(manipulate::Args),
    /// Table I, Welch's t-tests and Fig. 7/8 from manipulation run logs.
    Evaluate(evaluate::Args),
    /// Explore a suite of objects x seeds, then task 2 with the method and the baseline; md/csv/json/SVG.
    Benchmark(benchmark::Args),
}

fn main() -> ExitCode {
    install_signal_cleanup();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if e.kind() == clap::error::ErrorKind::InvalidValue => {
            // one line like hx's other errors, the valid values included
            eprintln!("hx: error: {}", one_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("hx: error: {}", error_line(&e));
            ExitCode::from(exit_code(&e))
        }
    }
}

/// SIGINT and SIGTERM remove the temporary file of every output in progress and exit with 128 + the
/// signal number, so no half-written output and no `.hx-*.tmp` is left; a second signal while the first is
/// handled exits at once.
fn install_signal_cleanup() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        use std::sync::atomic::AtomicBool;
        use std::sync::Arc;
        let seen = Arc::new(AtomicBool::new(false));
        for sig in [SIGINT, SIGTERM] {
            // Registered first, so it sees the flag before the second registration sets it.
            let _ =
                signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&seen));
            let _ = signal_hook::flag::register(sig, Arc::clone(&seen));
        }
        if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) {
            std::thread::spawn(move || {
                if let Some(sig) = signals.forever().next() {
                    hx::output::remove_pending_temp_files();
                    eprintln!("hx: interrupted (signal {sig}): outputs in progress removed");
                    std::process::exit(128 + sig);
                }
            });
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let ui = ui::Ui {
        verbosity: if cli.quiet {
            ui::Verbosity::Quiet
        } else {
            ui::Verbosity::Normal
        },
    };
    match cli.command {
        Cmd::Inspect(a) => inspect::run(a),
        Cmd::Hand(a) => hand::run(a),
        Cmd::Objects(a) => objects::run(a),
        Cmd::Sim(a) => sim::run(a, &ui),
        Cmd::Gfo(a) => gfo::run(a),
        Cmd::Record(a) => record::run(a, &ui),
        Cmd::Learn(a) => learn::run(a, &ui),
        Cmd::Reproduce(a) => reproduce::run(a),
        Cmd::Explore(a) => explore::run(a, &ui),
        Cmd::Manipulate(a) => manipulate::run(a, &ui),
        Cmd::Evaluate(a) => evaluate::run(a, &ui),
        Cmd::Benchmark(a) => benchmark::run(a, &ui),
    }
}

/// The error and its causes on one line, a cause left out when the message before it already says it (an
/// I/O error's text is part of hx's message), control characters escaped.
fn error_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    hx::error::escape(&line)
}

/// clap's message on one line: its lines joined, without the leading `error: ` and the `--help` hint.
fn one_line(text: &str) -> String {
    let text = text.trim_start().strip_prefix("error: ").unwrap_or(text);
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// 2 for bad usage or input, 1 for a job that ran and failed (see `hx::Error::exit_code`).
fn exit_code(e: &anyhow::Error) -> u8 {
    match e.downcast_ref::<hx::Error>() {
        Some(err) => err.exit_code() as u8,
        None => 1,
    }
}
