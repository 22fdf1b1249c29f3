//! `floorplan_localizer suite --name NAME --out DIR [-p name:=value]...`: generates, replays
//! and scores a named benchmark suite into `DIR/NAME.md` (the table) and
//! `DIR/NAME_chunks.csv` (one row per chunk). `--name all` runs every suite.

use anyhow::Result;
use fpl_suite::{SUITE_NAMES, SuiteOptions, run_suite};
use std::path::PathBuf;

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct SuiteArgs {
    /// Suite: indoor, unknown-scale, single-view, exterior, real-drawings, ambiguous, tracking,
    /// kidnap, wrong-floorplan, all (these nine), tours-ci (the few tours CI runs), or walls
    /// (the drawings' wall masks against their true walls).
    #[arg(long)]
    pub name: String,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Override a parameter in every replay, e.g. `-p matcher.backend:=ground_truth`.
    #[arg(short = 'p', long = "param", value_name = "NAME:=VALUE")]
    pub overrides: Vec<String>,
    /// The MLStructFP folder for `real-drawings` (default: data/mlstructfp, shipped in the repository).
    #[arg(long)]
    pub data_dir: Option<PathBuf>,
    /// Keep every scene's simulated and output bags (large).
    #[arg(long)]
    pub keep_bags: bool,
    /// Run only the first N scenes of each suite (quick checks).
    #[arg(long)]
    pub limit: Option<usize>,
}

/// Runs the suite(s) and prints each table's path.
pub fn run(args: &SuiteArgs) -> Result<()> {
    let names: Vec<String> = if args.name == "all" {
        SUITE_NAMES.iter().map(|s| s.to_string()).collect()
    } else {
        vec![args.name.clone()]
    };
    for name in names {
        if name == "walls" {
            std::fs::create_dir_all(&args.out)?;
            let data_dir = args
                .data_dir
                .clone()
                .unwrap_or_else(fpl_sim::recipe::default_data_dir);
            let (md, csv) = fpl_suite::walls::run_walls_suite(&data_dir, &args.out, |line| {
                eprintln!("{line}")
            })?;
            println!("suite walls: {}", md.display());
            println!("suite walls: {}", csv.display());
            continue;
        }
        let options = SuiteOptions {
            name: name.clone(),
            out: args.out.clone(),
            overrides: args.overrides.clone(),
            data_dir: args.data_dir.clone(),
            keep_bags: args.keep_bags,
            limit: args.limit,
        };
        std::fs::create_dir_all(&args.out)?;
        let result = run_suite(&options, |line| eprintln!("{line}"))?;
        println!("suite {name}: {}", result.markdown.display());
        println!("suite {name}: {}", result.csv.display());
    }
    Ok(())
}
