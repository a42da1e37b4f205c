//! `hx inspect FILE.mcap... [--json]`

use std::path::PathBuf;

/// Profile, library, channels, message counts, times and metadata of MCAP files (any writer's).
#[derive(clap::Args)]
pub struct Args {
    /// MCAP files (or rosbag2 directories) to inspect.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Print JSON (one array of file summaries) instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let mut summaries = Vec::new();
    for f in &args.files {
        for file in hx::dmp::source::bag_files(f)? {
            summaries.push(hx::inspect::inspect(&file)?);
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summaries)?);
    } else {
        for (i, s) in summaries.iter().enumerate() {
            if i > 0 {
                println!();
            }
            print!("{s}");
        }
    }
    Ok(())
}
