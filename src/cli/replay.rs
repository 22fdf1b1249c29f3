//! `floorplan_localizer replay BAG --params FILE [-p name:=value]... --output OUT [--report DIR]`
//! (method.md §3.4): a thin wrapper over [`fpl_app::replay::run`]. Log lines and the
//! progress bar go to stderr, the one-line summary to stdout; a failure is one line and a
//! non-zero exit (a truncated bag still leaves a closed output bag behind).

use anyhow::{Result, bail};
use fpl_app::replay::{self, ReplayError, ReplayOptions};
use std::path::PathBuf;

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The input bag: a rosbag2 directory (metadata.yaml with .mcap or .db3) or a single
    /// .mcap / .db3 file.
    #[arg(value_name = "BAG")]
    pub bag: PathBuf,
    /// ROS 2 params file (`floorplan_localizer: ros__parameters:` or `/**:`).
    #[arg(long, value_name = "FILE")]
    pub params: PathBuf,
    /// Override a parameter after the params file, e.g. `-p random_seed:=7` (repeatable).
    #[arg(short = 'p', long = "param", value_name = "NAME:=VALUE")]
    pub overrides: Vec<String>,
    /// Output rosbag2 directory (MCAP); must not exist or be empty.
    #[arg(long, value_name = "OUT")]
    pub output: PathBuf,
    /// Write the method.md §4 metrics (JSON, Markdown, plots) against the bag's ground truth here.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

/// Runs the replay and prints its summary.
pub fn run(args: &ReplayArgs) -> Result<()> {
    let options = ReplayOptions {
        bag: args.bag.clone(),
        params_file: args.params.clone(),
        overrides: args.overrides.clone(),
        output: args.output.clone(),
        report: args.report.clone(),
        progress: true,
        echo_logs: true,
    };
    match replay::run(&options) {
        Ok(summary) => {
            println!("{}", summary.line());
            for file in &summary.report_files {
                println!("report: {}", file.display());
            }
            Ok(())
        }
        Err(ReplayError::BagRead { reason, summary }) => {
            println!("{}", summary.line());
            bail!(
                "bag read failed after {} messages: {reason}",
                summary.messages_read
            )
        }
        Err(other) => Err(other.into()),
    }
}
