//! `hx explore`: haptic exploration. With `--object`, the whole procedure on the simulated hand; without it,
//! the offline form re-estimates the contact model from a recorded exploration log (from hx or any robot
//! whose log follows the channels of docs/explore.md).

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
    /// Slip threshold a_slip: metres (0.0013) or with a unit (1.3mm); default 1.3 mm online, the recorded one
    /// offline.
    #[arg(long)]
    slip_threshold: Option<String>,
    /// Stage-2 search mode (simulated hand): parallel or sequential.
    #[arg(long, default_value = "parallel")]
    mode: String,
    /// Noise seed of the simulator.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Simulator fidelity: fingertips or articulated.
    #[arg(long, default_value = "articulated")]
    fidelity: String,
    /// The paper's procedure without hx's extensions (one stage-1 trial, thumb reference, no probes).
    #[arg(long)]
    paper: bool,
    /// hx's core procedure: the default without the anti-rotation extensions, the motion guard and the
    /// sensed friction rule (the flags below still add single extensions on top).
    #[arg(long, alias = "previous-defaults", conflicts_with = "paper")]
    core: bool,
    /// No motion guard (a trial is not ended when the object moves).
    #[arg(long)]
    no_motion_limit: bool,
    /// No probes of the fingers that did not slip in stage 1.
    #[arg(long)]
    no_probe: bool,
    /// Probe the thumb too (relative to the other fingers; off by default: it pushes the object).
    #[arg(long)]
    probe_thumb: bool,
    /// Stage-1 slips confirmed against the fingers still holding (off by default: see docs/explore.md).
    #[arg(long)]
    holding: bool,
    /// Regrasp after probes and stage-2 trials to the contacts before the trial (off by default).
    #[arg(long)]
    regrasp_local: bool,
    /// Stage 1 in rounds (a round ends at the first slip; off by default: see docs/explore.md).
    #[arg(long)]
    rounds: bool,
    /// Slips relative to the thumb alone (no rigid reference of the anchors).
    #[arg(long)]
    thumb_reference: bool,
    /// Lower force bound (N) of a finger pressing along its estimated normal (default: the 1 N of every
    /// finger; e.g. 0.6: a smaller couple on the object after a slip, see docs/explore.md).
    #[arg(long)]
    force_min_normal: Option<f64>,
    /// Balance (eq. 6) the torque as a force at the contacts' lever arm (default; add it to --paper or --core).
    #[arg(long)]
    torque_lever: bool,
    /// A slip must go along the side of the finger's force (Coulomb consistency; default).
    #[arg(long)]
    coulomb: bool,
    /// Search the stage-1 slippers before the probes, probes tilted to the measured cone + 4 deg (default).
    #[arg(long)]
    cone_first: bool,
    /// Stage 1 ends this long (s) after its first slip at the latest (default 0.75; --paper and --core: the whole 3 s).
    #[arg(long)]
    stage1_after_slip: Option<f64>,
    /// End a force trial when an anchor (hence the object) moved this far: metres or with a unit (default
    /// 1.5mm).
    #[arg(long)]
    motion_limit: Option<String>,
    /// Regrasp to the absolute initial contact positions (carries the object back), not relative to the thumb.
    #[arg(long)]
    regrasp_absolute: bool,
    /// Repeat a stage-2 trial ended by the motion guard for its fingers that had not slipped (off by default).
    #[arg(long)]
    repeat_guarded: bool,
    /// Lower force bound of eq. 6 (N; default 1).
    #[arg(long)]
    force_min: Option<f64>,
    /// A finger's cone angle from the `sensed` force at its stage-2 slips (default) or the smallest `commanded`
    /// angle that slipped (the paper's Alg. 2; --paper, --core). Offline: the recorded one unless
    /// given.
    #[arg(long, value_parser = ["sensed", "commanded"])]
    friction_from: Option<String>,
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
    let sensed_friction = args.friction_from.as_deref().map(|f| f == "sensed");
    let model = match &args.object {
        Some(object) => {
            let base = if args.paper {
                hx::explore::ExploreParams::paper()
            } else if args.core {
                hx::explore::ExploreParams::core()
            } else {
                hx::explore::ExploreParams::default()
            };
            let mut params = hx::explore::ExploreParams {
                mode: hx::explore::SearchMode::parse(&args.mode)?,
                ..base
            };
            params.probe &= !args.no_probe;
            params.probe_thumb = args.probe_thumb && params.probe;
            params.stage1_rounds |= args.rounds;
            params.holding_reference |= args.holding;
            params.regrasp_local |= args.regrasp_local;
            params.rigid_reference &= !args.thumb_reference;
            if let Some(f) = args.force_min_normal {
                params.force_min_normal = f;
            }
            params.coulomb_check |= args.coulomb;
            params.torque_lever |= args.torque_lever;
            if args.cone_first {
                params.probe_cone_margin = Some(4f64.to_radians());
            }
            if let Some(s) = args.stage1_after_slip {
                params.stage1_after_slip_s = Some(s);
            }
            if let Some(m) = &args.motion_limit {
                params.trial_motion_limit = Some(hx::explore::parse_distance("--motion-limit", m)?);
            }
            if args.no_motion_limit {
                params.trial_motion_limit = None;
            }
            params.regrasp_absolute |= args.regrasp_absolute;
            params.repeat_guarded |= args.repeat_guarded;
            if let Some(f) = args.force_min {
                params.force_min = f;
            }
            if let Some(a) = slip_threshold {
                params.slip_threshold = a;
            }
            if let Some(sf) = sensed_friction {
                params.sensed_friction = sf;
            }
            let opts = hx::sim::SimExploreOptions {
                object: object.clone(),
                fidelity: args.fidelity.parse()?,
                seed: args.seed,
                params,
                log: args.log.clone(),
                command_line: std::env::args().collect::<Vec<_>>().join(" "),
            };
            let out = hx::sim::explore_simulated(&opts, &mut |p| {
                println!("[{}] {}", p.stage, p.message)
            })?;
            if let Some(l) = &args.log {
                println!("wrote {}", l.display());
            }
            out.model?
        }
        None => {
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
                    sensed_friction,
                },
            )?
        }
    };
    print!("{}", model.summary());
    if let Some(out) = &args.output {
        model.save(out)?;
        println!("wrote {}", out.display());
    }
    Ok(())
}
