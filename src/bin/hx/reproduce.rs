//! `hx reproduce`: roll a learned pose DMP out with a new start, goal and duration.

use hx::dmp::model::{parse_pose_arg, TrajectoryFile};
use hx::dmp::pose::{apply_offset, offset_between, pose_errors};
use hx::dmp::ModelFile;
use std::path::PathBuf;

/// Reproduce a learned motion with a new start pose, goal pose and duration.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (`*.dmp.json`, written by `hx learn`).
    pub model: PathBuf,
    /// Start pose: JSON `{"position":[x,y,z],"quaternion":[x,y,z,w]}` or `{"position":[..],"rpy":[r,p,y]}`
    /// (m, rad) inline or as a file path. Default: the demo's start.
    #[arg(long)]
    pub start: Option<String>,
    /// Goal pose (absolute, same forms as --start). Default: the start moved by the demo's motion.
    #[arg(long, conflicts_with = "goal_offset")]
    pub goal: Option<String>,
    /// Goal as a palm-frame offset from the start (translation added, rotation pre-multiplied).
    #[arg(long)]
    pub goal_offset: Option<String>,
    /// Duration, seconds (default: the demo's).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Output rate, Hz.
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// Trajectory file to write (versioned JSON: t, position, quaternion per sample).
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
}

/// Runs `hx reproduce`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (_, dmp, demo) = ModelFile::read(&args.model)?;
    hx::dmp::check_positive("arguments", "--rate", args.rate)?;
    let start = match &args.start {
        Some(s) => parse_pose_arg(s, "--start")?,
        None => dmp.start,
    };
    let goal = match (&args.goal, &args.goal_offset) {
        (Some(g), _) => parse_pose_arg(g, "--goal")?,
        (None, Some(o)) => apply_offset(&start, &parse_pose_arg(o, "--goal-offset")?),
        (None, None) => apply_offset(&start, &offset_between(&dmp.start, &dmp.goal)),
    };
    let duration = args.duration.unwrap_or(dmp.duration);
    hx::dmp::check_positive("arguments", "--duration", duration)?;
    hx::dmp::check_samples("arguments", duration, args.rate)?;
    let r = dmp.rollout(&start, &goal, duration, args.rate);
    hx::dmp::model::check_rollout_finite(&r.t, &r.poses)?;
    let end = r.poses.last().copied().unwrap_or(start);
    println!(
        "rolled out {} samples over {:.2} s at {} Hz ({} encoding)",
        r.t.len(),
        duration,
        args.rate,
        dmp.encoding.name()
    );
    println!(
        "final pose error vs goal: {:.4} mm, {:.4} deg",
        (end.translation.vector - goal.translation.vector).norm() * 1e3,
        end.rotation.angle_to(&goal.rotation).to_degrees()
    );
    if let Some(d) = r.drift {
        println!(
            "orthogonality drift before re-orthonormalisation: max |x.z| {:.2e}, max ||x|-1| {:.2e}, max ||z|-1| {:.2e}",
            d.max_dot, d.max_x_norm, d.max_z_norm
        );
    }
    if args.start.is_none()
        && args.goal.is_none()
        && args.goal_offset.is_none()
        && args.duration.is_none()
    {
        let rep = dmp.reproduce(&demo.t);
        hx::dmp::model::check_rollout_finite(&rep.t, &rep.poses)?;
        let e = pose_errors(&demo.poses, &rep.poses);
        println!(
            "reproduction vs demo: position RMSE {:.4} mm, orientation RMSE {:.4} deg",
            e.position_rmse * 1e3,
            e.orientation_rmse.to_degrees()
        );
    }
    if let Some(out) = &args.output {
        let f = TrajectoryFile::new(&args.model.display().to_string(), args.rate, &r.t, &r.poses);
        hx::output::write_json_atomic(out, &f)?;
        println!("trajectory -> {}", out.display());
    }
    Ok(())
}
