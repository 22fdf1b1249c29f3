//! `floorplan_localizer calibration-data --split train|heldout --out FILE.csv [--scenes N]
//! [--seed-offset K]`: simulates scenes `K .. K + N` of one side of the train / held-out
//! split, runs them through the engine with `matcher.min_confidence: 0`, and writes one CSV
//! row per candidate of every chunk with its truth (see
//! `fpl_suite::calibration_data`); `scripts/fit_calibration.py` fits the
//! score calibration on it.

use anyhow::{Context, Result};
use fpl_suite::calibration_data::{CalibrationOptions, calibration_rows, csv};
use fpl_suite::split::Split;
use std::path::PathBuf;

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct CalibrationDataArgs {
    /// Side of the split: train or heldout.
    #[arg(long)]
    pub split: String,
    /// Output CSV file.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Number of scenes.
    #[arg(long, default_value_t = 40)]
    pub scenes: usize,
    /// Index of the first scene (its world, style, camera and seed follow the index).
    #[arg(long, default_value_t = 0)]
    pub seed_offset: usize,
    /// The MLStructFP folder for the held-out real drawings (default: data/mlstructfp).
    #[arg(long)]
    pub data_dir: Option<PathBuf>,
    /// `candidates` (one row per candidate of every chunk: the per-chunk score calibration) or
    /// `volume` (robot tours scored globally, right and wrong cells: the belief's evidence
    /// calibration).
    #[arg(long, default_value = "candidates", value_parser = ["candidates", "volume"])]
    pub kind: String,
}

/// Generates the rows and writes the CSV.
pub fn run(args: &CalibrationDataArgs) -> Result<()> {
    let split: Split = args.split.parse().context("--split")?;
    if args.scenes == 0 {
        anyhow::bail!("--scenes must be at least 1");
    }
    if args
        .seed_offset
        .checked_add(args.scenes)
        .is_none_or(|end| end > 10_000)
    {
        anyhow::bail!("--seed-offset + --scenes must be at most 10000 (the seeds of one suite)");
    }
    if args.kind == "volume" {
        let rows = fpl_suite::volume_calibration::volume_rows(
            split,
            args.scenes,
            args.seed_offset,
            args.data_dir.clone(),
        )?;
        write(&args.out, &fpl_suite::volume_calibration::csv(&rows))?;
        println!("{} rows: {}", rows.len(), args.out.display());
        return Ok(());
    }
    let options = CalibrationOptions {
        split,
        scenes: args.scenes,
        seed_offset: args.seed_offset,
        data_dir: args.data_dir.clone(),
    };
    let rows = calibration_rows(&options, |line| eprintln!("{line}"))?;
    write(&args.out, &csv(&rows))?;
    println!("{} rows: {}", rows.len(), args.out.display());
    Ok(())
}

/// Writes `text` to `path`, making its folder.
fn write(path: &std::path::Path, text: &str) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
    }
    std::fs::write(path, text).with_context(|| format!("{}", path.display()))
}
