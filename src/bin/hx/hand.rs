//! `hx hand`: the hand description (joints, limits, axes, fingertips) and forward kinematics.

use hx::hand::report;
use std::path::PathBuf;

/// Inspect a hand description: joints and fingertips, or fingertip poses and Jacobians at a configuration.
#[derive(clap::Args)]
pub struct Args {
    /// URDF file of the hand (default: the embedded Allegro right hand).
    #[arg(long, global = true)]
    urdf: Option<PathBuf>,
    /// Hand config file (*.hand.json) naming the fingertip links, the thumb and the tip radius.
    #[arg(long, global = true)]
    config: Option<PathBuf>,
    /// Fingertip links, comma separated (with --urdf; default: the URDF's leaf links).
    #[arg(long, global = true, value_delimiter = ',')]
    tips: Option<Vec<String>>,
    #[command(subcommand)]
    action: Action,
}

#[derive(clap::Subcommand)]
enum Action {
    /// Joints with type, limits, axes, parent and child links; fingertip links.
    Info {
        /// Print JSON (SI units) instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Position and rotation of every fingertip and its Jacobian at a joint configuration.
    Fk {
        /// JSON object joint name -> value (rad or m); missing joints take the middle of their range.
        #[arg(long)]
        q: Option<PathBuf>,
        /// Accept values outside the joint limits.
        #[arg(long)]
        allow_out_of_range: bool,
        /// Print JSON (SI units) instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// Runs `hx hand`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let hand = report::load_hand(
        args.urdf.as_deref(),
        args.config.as_deref(),
        args.tips.as_deref(),
    )?;
    match args.action {
        Action::Info { json } => {
            let r = report::info_report(&hand);
            if json {
                emit(serde_json::to_string_pretty(&r)? + "\n")?;
            } else {
                emit(report::info_text(&r))?;
            }
        }
        Action::Fk {
            q,
            allow_out_of_range,
            json,
        } => {
            let qv = report::read_q(&hand, q.as_deref(), allow_out_of_range)?;
            let r = report::fk_report(&hand, &qv);
            if json {
                emit(serde_json::to_string_pretty(&r)? + "\n")?;
            } else {
                emit(report::fk_text(&hand, &r))?;
            }
        }
    }
    Ok(())
}

/// Prints to stdout; a closed pipe (e.g. `| head`) is not an error.
fn emit(text: String) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}
