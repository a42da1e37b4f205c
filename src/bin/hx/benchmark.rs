//! `hx benchmark`: explorations of a suite of objects x seeds, then task 2 with the method and the baseline,
//! in parallel; `hx benchmark merge` joins shards. See docs/benchmark.md.

use hx::dmp::source::SourceOptions;
use hx::dmp::{LearnOptions, ModelFile};
use hx::sim::bench::{
    merge, run_benchmark, write_outputs, BenchmarkOptions, CaseProgress, Shard, Suite,
};
use std::path::PathBuf;

/// The shipped demonstration of task 2 (`make demos`), learned when no `--dmp` is given.
const TASK2_DEMO: &[u8] = include_bytes!("../../../demos/task2.mcap");

/// Arguments of `hx benchmark`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(clap::Subcommand)]
enum Command {
    /// Merge the folders of the shards of one suite into the whole suite's outputs.
    Merge(MergeArgs),
}

#[derive(clap::Args)]
struct MergeArgs {
    /// The shards' output folders (each written by `hx benchmark --shard i/n`).
    #[arg(required = true, num_args = 1..)]
    shards: Vec<PathBuf>,
    /// Folder to write the merged outputs into.
    #[arg(
        short = 'o',
        long = "output",
        alias = "out",
        required = true,
        value_name = "DIR"
    )]
    out: PathBuf,
}

#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("objects").args(["suite", "family"])))]
struct RunArgs {
    /// A folder of object files (from `hx objects generate`).
    suite: Option<PathBuf>,
    /// Generate the suite in memory instead: a family, or all.
    #[arg(long, value_parser = crate::objects::family_values())]
    family: Option<String>,
    /// With --family: how many objects.
    #[arg(long, default_value_t = 7, requires = "family")]
    count: usize,
    /// With --family: the generator's seed.
    #[arg(long, default_value_t = 0, requires = "family")]
    seed: u64,
    /// Seeds of each object's exploration and runs: `0,1,2` or a range `0-2`.
    #[arg(long, default_value = "0")]
    seeds: String,
    /// Run only the cases k with k mod n = i (case k: object k / seeds, seed k mod seeds).
    #[arg(long, default_value = "0/1")]
    shard: String,
    /// The learned task 2 (DMP model from `hx learn`); default: learned from the shipped demos/task2.mcap.
    #[arg(long)]
    dmp: Option<PathBuf>,
    /// Task duration (s); default: the demonstration's.
    #[arg(long)]
    duration: Option<f64>,
    /// Simulator fidelity.
    #[arg(long, value_enum, default_value_t = hx::sim::Fidelity::Articulated)]
    fidelity: hx::sim::Fidelity,
    #[command(flatten)]
    tip: crate::tips::TipPositionArg,
    /// The explorations' parameters: a params file (as `hx explore --params`).
    #[arg(long, value_name = "FILE", conflicts_with = "preset")]
    params: Option<PathBuf>,
    /// The explorations' parameters: a preset, `hx`, `paper` or `core` (as `hx explore --preset`) [default: hx].
    #[arg(long, value_enum)]
    preset: Option<hx::explore::Preset>,
    /// Folder to write benchmark.json, benchmark.csv, benchmark.md and errors.svg into.
    #[arg(short = 'o', long = "output", alias = "out", value_name = "DIR")]
    out: Option<PathBuf>,
}

/// Runs `hx benchmark`.
pub fn run(args: Args, ui: &crate::ui::Ui) -> anyhow::Result<()> {
    if let Some(Command::Merge(m)) = args.command {
        let merged = merge(&m.shards)?;
        for p in write_outputs(&merged, &m.out)? {
            println!("wrote {}", p.display());
        }
        return Ok(());
    }
    let a = args.run;
    let Some(out) = a.out.clone() else {
        return Err(
            hx::Error::invalid("hx benchmark", "-o/--output", "an output folder (-o DIR)").into(),
        );
    };
    let seeds = hx::sim::bench::parse_seeds(&a.seeds)?;
    let shard: Shard = a.shard.parse()?;
    if let Some(d) = a.duration {
        if !(d.is_finite() && (0.0..=600.0).contains(&d)) {
            return Err(hx::Error::invalid_found(
                "command line",
                "--duration",
                "a task duration in [0, 600] s",
                d,
            )
            .into());
        }
    }
    let fidelity = a.fidelity;
    let (explore, _) = crate::explore::load_params(a.params.as_deref(), a.preset)?;
    let explore_name = match (&a.params, a.preset) {
        (Some(f), _) => f.display().to_string(),
        (None, Some(p)) => p.name().to_string(),
        (None, None) => "default".to_string(),
    };
    let suite = match (&a.suite, &a.family) {
        (Some(dir), _) => Suite::from_dir(dir)?,
        (None, Some(f)) => Suite::generated(f, a.count, a.seed)?,
        (None, None) => {
            return Err(hx::Error::invalid(
                "hx benchmark",
                "SUITE / --family",
                "a folder of object files, or --family F --count N --seed S",
            )
            .into())
        }
    };
    // The DMP: the file given, or learned now from the embedded demonstration into a temporary folder.
    let tmp = tempfile::Builder::new()
        .prefix("hx-benchmark-dmp-")
        .tempdir()?;
    let (dmp, dmp_source) = match &a.dmp {
        Some(p) => {
            ModelFile::read(p)?;
            (p.clone(), p.display().to_string())
        }
        None => {
            let demo = tmp.path().join("task2.mcap");
            std::fs::write(&demo, TASK2_DEMO)?;
            let l = hx::dmp::learn_from_spec(
                &demo.to_string_lossy(),
                &LearnOptions::default(),
                &SourceOptions::default(),
            )?;
            let p = tmp.path().join("task2.dmp.json");
            ModelFile::new(&l.dmp, &l.demo, "demos/task2.mcap").write(&p)?;
            (
                p,
                "demos/task2.mcap (embedded, learned with hx learn's defaults)".into(),
            )
        }
    };
    let total = suite.objects.len() * seeds.len();
    let mine = (0..total).filter(|&k| shard.has(k)).count();
    let bar = ui.bar(
        mine as u64,
        "{elapsed_precise} [{bar:40}] {pos}/{len} cases, eta {eta} {msg}",
    );
    let quiet = ui.verbosity == crate::ui::Verbosity::Quiet;
    if !quiet {
        eprintln!(
            "hx benchmark: {} objects x {} seeds = {total} cases, {mine} in shard {}/{}, {} threads",
            suite.objects.len(),
            seeds.len(),
            shard.index,
            shard.count,
            rayon::current_num_threads()
        );
    }
    let progress = |p: &CaseProgress| {
        let c = p.case;
        let line = format!(
            "{} seed {}: exploration {}, method {}, baseline {}",
            c.object,
            c.seed,
            if c.exploration.finished {
                "finished"
            } else {
                "stopped"
            },
            c.method.outcome,
            c.baseline.outcome
        );
        match &bar {
            Some(b) => {
                b.set_position(p.done as u64);
                b.set_message(line);
            }
            None if !quiet => eprintln!("[{}/{}] {line}", p.done, p.total),
            None => {}
        }
    };
    let opts = BenchmarkOptions {
        suite,
        seeds,
        shard,
        dmp,
        dmp_source,
        fidelity,
        tip_position: a.tip.tip_position,
        duration: a.duration,
        explore,
        explore_name,
    };
    let result = run_benchmark(&opts, &progress)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    for p in write_outputs(&result, &out)? {
        println!("wrote {}", p.display());
    }
    let s = &result.summary;
    println!(
        "{} cases: {} explorations finished, method {}/{} successes ({}/{} where the initial contacts \
         can hold the object), baseline {}/{}; {:.1} s",
        s.cases,
        s.explorations_finished,
        s.method.successes,
        s.method.runs,
        s.method_on_holdable.successes,
        s.method_on_holdable.runs,
        s.baseline.successes,
        s.baseline.runs,
        result.wall_time_s
    );
    Ok(())
}
