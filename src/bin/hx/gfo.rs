//! `hx gfo PROBLEM.json [--json]`: solves one grasping force optimisation problem and prints the forces.

use std::io::Write;
use std::path::PathBuf;

/// Arguments of `hx gfo`.
#[derive(clap::Args)]
pub struct Args {
    /// Problem file (JSON: contacts with p, n and optional mu; mu, f_min, f_max, optional wrench).
    pub problem: PathBuf,
    /// Print the result as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `hx gfo`: exit 0 when solved, 1 when infeasible or failed (the fallback is printed, flagged),
/// 2 for a malformed problem file.
pub fn run(args: Args) -> anyhow::Result<()> {
    let problem = hx::grasp::problem::load(&args.problem)?;
    let result = problem.solve()?;
    let report = hx::grasp::problem::report(&problem, &result);
    let text = if args.json {
        let mut t = serde_json::to_string_pretty(&report)?;
        t.push('\n');
        t
    } else {
        report.to_text()
    };
    // A closed pipe (e.g. `| head`) is not an error of the solve.
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => return Err(e.into()),
        _ => {}
    }
    match result.status {
        hx::grasp::GfoStatus::Solved => Ok(()),
        hx::grasp::GfoStatus::Infeasible => Err(hx::Error::failed(format!(
            "{}: the GFO problem is infeasible (certified by clarabel: {}): no forces satisfy the friction \
             cones, the bounds and the wrench balance; the forces printed are the flagged fallback",
            args.problem.display(),
            result.solver_status
        ))
        .into()),
        hx::grasp::GfoStatus::Failed => Err(hx::Error::failed(format!(
            "{}: the GFO solver failed (clarabel: {}); the forces printed are the flagged fallback",
            args.problem.display(),
            result.solver_status
        ))
        .into()),
    }
}
