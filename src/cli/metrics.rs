//! `floorplan_localizer metrics`: the evaluation metrics of method.md §4 from per-view 2D poses.
//!
//! Reads the views JSON, computes [`fpl_core::metrics::evaluate`] with the
//! authors' thresholds, writes the metrics JSON (to `--out` or stdout) and a short table on
//! stderr.

use anyhow::Context;
use fpl_core::metrics::{MetricParams, MetricSummary, Metrics, MetricsInput, RecallAt, evaluate};
use std::path::PathBuf;

const LONG_HELP: &str = "\
Compute the evaluation metrics of SceneAligner (method.md §4) from per-view 2D poses.

Per view: angular error (degrees, [0, 180]) between predicted and true viewing directions and
positional error = centre distance / (max(W, H) * sqrt(2)). Per scene: angular recall @ 5, 10,
20, 30 deg, positional recall @ 5, 10, 20 %, combined @ (30 deg, 20 %), and when the resolution
is known metric recall @ 0.1, 0.5, 1 m and combined @ (30 deg, 1 m); coverage = fraction of
views with a prediction; a view without one is a miss in every recall. PCK @ 1, 3, 5, 10, 15,
30 % and RMSE of correspondence errors / 512 px. A threshold is met when error <= threshold.
Overall values are means over scenes (optional values over the scenes that have them).

Input schema (VIEWS.json):
  {\"scenes\": [{
      \"name\": \"kitchen\",                 (optional)
      \"plan_width_px\": 1200,               original plan width W
      \"plan_height_px\": 800,               original plan height H
      \"resolution_m_per_px\": 0.02,         optional; null or 0 = unknown
      \"position_units\": \"plan_px\",         optional: \"plan_px\" (default) or \"map_m\"
      \"views\": [{
          \"name\": \"img_001.jpg\",           (optional)
          \"truth\":     {\"position\": [u, v], \"yaw_rad\": 0.3},
          \"predicted\": {\"position\": [u, v], \"direction\": [dx, dy]}   or null
      }],
      \"correspondences\": [                 optional, letterboxed 512 x 512 plan pixels
          {\"predicted_px\": [u, v], \"truth_px\": [u, v]}
      ]
  }]}
A pose gives exactly one of yaw_rad (direction (cos, sin)) or direction, in the axes of its
positions. Unknown fields are rejected.";

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
#[command(after_long_help = LONG_HELP)]
pub struct MetricsArgs {
    /// Views JSON: scenes with plan size, resolution, true and predicted poses (see --help).
    #[arg(long, value_name = "VIEWS.json")]
    pub input: PathBuf,
    /// Write the metrics JSON here instead of stdout.
    #[arg(long, value_name = "METRICS.json")]
    pub out: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: &MetricsArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&args.input)
        .with_context(|| format!("reading {}", args.input.display()))?;
    let input: MetricsInput =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", args.input.display()))?;
    let metrics = evaluate(&input, &MetricParams::default())
        .with_context(|| format!("evaluating {}", args.input.display()))?;
    let json = serde_json::to_string_pretty(&metrics)? + "\n";
    match &args.out {
        Some(path) => {
            std::fs::write(path, json).with_context(|| format!("writing {}", path.display()))?
        }
        None => print!("{json}"),
    }
    eprint!("{}", table(&metrics));
    Ok(())
}

/// A short human-readable summary of the overall values.
fn table(m: &Metrics) -> String {
    let o: &MetricSummary = &m.overall;
    let p = &m.params;
    let mut lines = vec![format!(
        "{} scenes, {} views, coverage {:.2} % (pooled {:.2} %)",
        m.num_scenes,
        m.num_views,
        100.0 * o.coverage,
        100.0 * m.pooled_coverage
    )];
    lines.push(format!(
        "angular recall      {}",
        row(&o.angular_recall, 1.0, "deg")
    ));
    lines.push(format!(
        "positional recall   {}",
        row(&o.positional_recall, 100.0, "%")
    ));
    lines.push(format!(
        "combined            @({} deg, {} %) {:.2} %",
        p.combined_angular_deg,
        tidy(100.0 * p.combined_positional),
        100.0 * o.combined_recall
    ));
    match (&o.metric_recall, o.combined_metric_recall) {
        (Some(r), Some(c)) => {
            lines.push(format!("metric recall       {}", row(r, 1.0, "m")));
            lines.push(format!(
                "combined metric     @({} deg, {} m) {:.2} %",
                p.combined_metric_angular_deg,
                p.combined_metric_m,
                100.0 * c
            ));
        }
        _ => lines.push("metric recall       n/a (no scene with a known resolution)".into()),
    }
    match (&o.pck, o.rmse) {
        (Some(pck), Some(rmse)) => {
            lines.push(format!("PCK                 {}", row(pck, 100.0, "%")));
            lines.push(format!("RMSE                {rmse:.4}"));
        }
        _ => lines.push("PCK / RMSE          n/a (no correspondences)".into()),
    }
    lines.iter().map(|l| format!("{l}\n")).collect()
}

fn row(values: &[RecallAt], threshold_factor: f64, unit: &str) -> String {
    values
        .iter()
        .map(|r| {
            format!(
                "@{} {unit} {:.2} %",
                r.threshold * threshold_factor,
                100.0 * r.recall
            )
        })
        .collect::<Vec<_>>()
        .join("  ")
}

/// Rounds away binary noise (0.05 * 100 = 5.000000000000001) for display.
fn tidy(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}
