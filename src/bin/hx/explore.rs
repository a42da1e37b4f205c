//! `hx explore`: haptic exploration. With `--object`, the whole procedure on the simulated hand; without it,
//! the offline form re-estimates the contact model from a recorded exploration log (from hx or any robot
//! whose log follows the channels of docs/explore.md).

use crate::ui::{self, Ui};
use hx::explore::{ExploreParams, FrictionRule, Preset, SearchMode};
use hx::sim::Fidelity;
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `hx explore`.
#[derive(clap::Args)]
pub struct Args {
    /// Object to explore on the simulated hand (built-in obj1..obj3 or an object file). Without it,
    /// `--log` is read and re-estimated offline.
    #[arg(long)]
    object: Option<String>,
    /// With `--object`: the log to write; without: the recorded exploration log (MCAP) to re-estimate.
    #[arg(long)]
    log: Option<PathBuf>,
    /// Noise seed of the simulator.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Simulated hand.
    #[arg(long, value_enum, default_value_t = Fidelity::Articulated)]
    fidelity: Fidelity,
    #[command(flatten)]
    tips: crate::tips::TipArgs,
    /// The exploration parameters: a params file (kind hx.explore_params, docs/explore.md); the fields it
    /// leaves out come from its preset.
    #[arg(long, value_name = "FILE", conflicts_with = "preset")]
    params: Option<PathBuf>,
    /// The exploration parameters: `hx` (hx's procedure, the default), `paper` (the paper's Alg. 1-2 without
    /// hx's extensions) or `core` (hx without the anti-rotation extensions, the motion guard and the sensed
    /// friction rule).
    #[arg(long, value_enum)]
    preset: Option<Preset>,
    /// Print the parameters (the preset or file with the options below) as a complete params file, and exit.
    #[arg(long)]
    print_params: bool,
    /// Slip threshold a_slip: metres (0.0013) or with a unit (1.3mm); default the parameters' (1.3 mm)
    /// online, the recorded one offline.
    #[arg(long)]
    slip_threshold: Option<String>,
    /// Stage-2 search mode, `parallel` or `sequential` (the paper) [default: the parameters' (parallel)].
    #[arg(long, value_enum)]
    mode: Option<SearchMode>,
    /// A finger's cone angle from the sensed force at its stage-2 slips, at each slide's start
    /// (`sensed-start`) or its mean before the detection (`sensed`), or the smallest `commanded` angle that
    /// slipped (the paper's Alg. 2) [default: the parameters' (sensed-start); offline: the recorded one].
    #[arg(long, value_enum)]
    friction_from: Option<FrictionRule>,
    /// Where to write the contact model (JSON); without it only the summary is printed.
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
    /// Print the contact model and the files written as a JSON object (SI units, docs/cli.md) instead of
    /// the text summary.
    #[arg(long)]
    json: bool,
}

/// The exploration parameters of `--params FILE` or `--preset P` (default hx), and the preset they start
/// from.
pub fn load_params(
    params: Option<&std::path::Path>,
    preset: Option<Preset>,
) -> anyhow::Result<(ExploreParams, Preset)> {
    match params {
        Some(f) => Ok(hx::explore::read_params(f)?),
        None => {
            let preset = preset.unwrap_or(Preset::Hx);
            Ok((preset.params(), preset))
        }
    }
}

/// Runs `hx explore`.
pub fn run(args: Args, ui: &Ui) -> anyhow::Result<()> {
    let slip_threshold = args
        .slip_threshold
        .as_deref()
        .map(|s| hx::explore::parse_distance("--slip-threshold", s))
        .transpose()?;
    let online = |args: &Args| -> anyhow::Result<(ExploreParams, Preset)> {
        let (mut params, preset) = load_params(args.params.as_deref(), args.preset)?;
        if let Some(a) = slip_threshold {
            params.slip.threshold = a;
        }
        if let Some(m) = args.mode {
            params.stage2.mode = m;
        }
        if let Some(f) = args.friction_from {
            params.slip.friction_rule = f;
        }
        params.validate_in("command line")?;
        Ok((params, preset))
    };
    if args.print_params {
        let (params, preset) = online(&args)?;
        print!("{}", hx::explore::params_file_json(&params, preset)?);
        return Ok(());
    }
    let model = match &args.object {
        Some(object) => {
            let (params, _) = online(&args)?;
            let opts = hx::sim::SimExploreOptions {
                object: object.clone(),
                fidelity: args.fidelity,
                tip_contact: args.tips.tip_contact,
                tip_position: args.tips.position.tip_position,
                seed: args.seed,
                params,
                log: args.log.clone(),
                command_line: std::env::args().collect::<Vec<_>>().join(" "),
            };
            let spinner = ui.spinner(format!("hx explore: {object}"));
            let out = hx::sim::explore_simulated(&opts, &mut |p| {
                let line = format!("[{}] {}", p.stage, p.message);
                ui.progress_line(spinner.as_ref(), &line);
            });
            ui::clear(spinner);
            let out = out?;
            if let (Some(l), false) = (&args.log, args.json) {
                println!("wrote {}", l.display());
            }
            out.model?
        }
        None => {
            if args.params.is_some() || args.preset.is_some() {
                return Err(hx::Error::invalid(
                    "hx explore",
                    "--params / --preset",
                    "--object (the parameters are for an exploration on the simulated hand)",
                )
                .into());
            }
            let Some(log) = &args.log else {
                return Err(hx::Error::invalid(
                    "hx explore",
                    "--log / --object",
                    "--object NAME (explore on the simulated hand) or --log FILE (re-estimate a recorded log)",
                )
                .into());
            };
            hx::explore::reestimate(
                log,
                &hx::explore::ReestimateParams {
                    slip_threshold,
                    friction: args.friction_from,
                },
            )?
        }
    };
    if let Some(out) = &args.output {
        model.save(out)?;
    }
    if args.json {
        let path = |p: &Option<PathBuf>| p.as_ref().map(|p| p.display().to_string());
        return ui::print_json(&json!({
            "command": "explore",
            "version": 1,
            "output": path(&args.output),
            "log": if args.object.is_some() { path(&args.log) } else { None },
            "input_log": if args.object.is_none() { path(&args.log) } else { None },
            "contact_model": serde_json::to_value(&model)?,
        }));
    }
    print!("{}", model.summary());
    if let Some(out) = &args.output {
        println!("wrote {}", out.display());
    }
    Ok(())
}
