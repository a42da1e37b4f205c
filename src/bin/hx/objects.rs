//! `hx objects generate --family F --count N --seed S -o DIR [--json]`: writes seeded object families.

use hx::sim::family::{generate, Selection};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `hx objects`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    /// Write `count` object files of a family (docs/objects.md), without grasp points: the pre-grasp finds them.
    Generate(GenerateArgs),
}

#[derive(clap::Args)]
struct GenerateArgs {
    /// The family, or all (the families in turn).
    #[arg(long, value_parser = family_values())]
    family: String,
    /// How many objects.
    #[arg(long, default_value_t = 7)]
    count: usize,
    /// Seed: the same family, count and seed give byte-identical files.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Folder to write the files into (created if missing).
    #[arg(short = 'o', long = "output", alias = "out", value_name = "DIR")]
    out: PathBuf,
    /// Print a JSON summary on stdout instead of one line per file.
    #[arg(long)]
    json: bool,
}

/// `--family`'s values: the generated families and `all`.
pub fn family_values() -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(
        hx::sim::family::FAMILIES
            .iter()
            .map(|f| f.as_str())
            .chain(["all"]),
    )
}

/// Most objects one call writes.
const MAX_COUNT: usize = 10_000;

pub fn run(args: Args) -> anyhow::Result<()> {
    let Command::Generate(a) = args.command;
    let selection: Selection = a.family.parse()?;
    if a.count == 0 || a.count > MAX_COUNT {
        return Err(hx::Error::invalid_found(
            "--count",
            "count",
            format!("a number of objects in 1..={MAX_COUNT}"),
            a.count,
        )
        .into());
    }
    let objects = generate(selection, a.count, a.seed)?;
    let mut lines = String::new();
    let mut summary = Vec::new();
    for (g, o) in &objects {
        let path = a.out.join(&g.file);
        hx::output::write_json_atomic(&path, &g.json)?;
        lines.push_str(&format!(
            "wrote {} ({}, {:.3} kg, mu {:.3}): {}\n",
            path.display(),
            g.family.as_str(),
            o.mass,
            o.mu,
            o.description
        ));
        summary.push(serde_json::json!({
            "file": path.display().to_string(), "family": g.family.as_str(), "name": o.name,
            "mass": o.mass, "mu": o.mu, "parts": o.parts.len(), "description": o.description,
        }));
    }
    let text = if a.json {
        let mut t = serde_json::to_string_pretty(&serde_json::json!({
            "version": 1, "family": a.family, "count": a.count, "seed": a.seed, "objects": summary,
        }))?;
        t.push('\n');
        t
    } else {
        lines
    };
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}
