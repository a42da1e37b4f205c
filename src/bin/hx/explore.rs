//! `hx explore`: haptic exploration. The offline form re-estimates the contact model from a recorded
//! exploration log (from hx or any robot whose log follows the channels of docs/explore.md).

use std::path::PathBuf;

/// Arguments of `hx explore`.
#[derive(clap::Args)]
pub struct Args {
    /// Recorded exploration log (MCAP) to re-estimate the contact model from.
    #[arg(long)]
    log: PathBuf,
    /// Slip threshold a_slip: metres (0.0015) or with a unit (1.5mm); default: the one recorded in the log.
    #[arg(long)]
    slip_threshold: Option<String>,
    /// Where to write the contact model (JSON); without it only the summary is printed.
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
}

/// Runs `hx explore`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let slip_threshold = args
        .slip_threshold
        .as_deref()
        .map(|s| hx::explore::parse_distance("--slip-threshold", s))
        .transpose()?;
    let model =
        hx::explore::reestimate(&args.log, &hx::explore::ReestimateParams { slip_threshold })?;
    print!("{}", model.summary());
    if let Some(out) = &args.output {
        model.save(out)?;
        println!("wrote {}", out.display());
    }
    Ok(())
}
