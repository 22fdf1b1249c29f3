//! `fit-sim2`: estimates a Sim(2) from a CSV of correspondences with the library's RANSAC
//! (method.md §1.6), for parity tests against OpenCV and for timing the in-memory estimator.

use super::timing::{Timing, time_repeats};
use anyhow::{Context, bail};
use fpl_core::correspondence::Correspondence;
use fpl_core::frames::Sim2;
use fpl_core::ransac::{
    Ransac, RansacConfig, RansacResult, RefitWeighting, ScaleMode, Sim2Estimator,
};
use nalgebra::Point2;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct FitSim2Args {
    /// CSV with a header line and rows `src_u,src_v,dst_u,dst_v[,confidence]` (pixels).
    #[arg(long, value_name = "MATCHES.csv")]
    pub matches: PathBuf,
    /// Inlier threshold on the target-frame residual, in pixels.
    #[arg(long, default_value_t = RansacConfig::default().threshold_px)]
    pub threshold_px: f64,
    /// Seed of the RANSAC sampler.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Maximum number of RANSAC iterations.
    #[arg(long, default_value_t = RansacConfig::default().max_iterations)]
    pub max_iterations: usize,
    /// Confidence of the adaptive stopping rule, in (0, 1).
    #[arg(long, default_value_t = RansacConfig::default().confidence)]
    pub confidence: f64,
    /// Rounds of least-squares refit and inlier re-selection (0: no refinement).
    #[arg(long, default_value_t = RansacConfig::default().refine_iterations)]
    pub refine_iterations: usize,
    /// Known scale: estimate only rotation and translation.
    #[arg(long, value_name = "S")]
    pub fixed_scale: Option<f64>,
    /// Weigh the least-squares refit by the confidence column.
    #[arg(long)]
    pub weighted: bool,
    /// Write the JSON result here instead of stdout.
    #[arg(long, value_name = "RESULT.json")]
    pub out: Option<PathBuf>,
    /// Time N in-memory RANSAC runs and report `timing_ms` (median, min).
    #[arg(long, value_name = "N")]
    pub bench_repeat: Option<usize>,
}

/// The JSON written by the subcommand.
#[derive(Debug, Serialize)]
struct FitReport {
    scale: f64,
    rotation_rad: f64,
    translation: [f64; 2],
    matrix: [[f64; 3]; 2],
    num_correspondences: usize,
    inlier_count: usize,
    inlier_mask: Vec<u8>,
    iterations: usize,
    score: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    timing_ms: Option<Timing>,
}

/// Runs the subcommand.
pub fn run(args: &FitSim2Args) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&args.matches)
        .with_context(|| format!("cannot read {}", args.matches.display()))?;
    let data = parse_matches(&text).with_context(|| format!("{}", args.matches.display()))?;
    if data.len() < 2 {
        bail!(
            "{} has {} correspondence(s); at least 2 are needed",
            args.matches.display(),
            data.len()
        );
    }
    let ransac = Ransac::new(config(args))?;
    let estimator = estimator(args)?;
    let (result, timing) = match args.bench_repeat {
        Some(repeats) => {
            let (result, timing) = time_repeats(repeats, || {
                Ok(ransac.run(&estimator, std::hint::black_box(&data)))
            })?;
            (result, Some(timing))
        }
        None => (ransac.run(&estimator, &data), None),
    };
    let Some(model) = result.model else {
        bail!(
            "no Sim(2) model found from {} correspondences (degenerate input or no consensus \
             within {} px)",
            data.len(),
            args.threshold_px
        );
    };
    let json = serde_json::to_string(&report(&model, &result, timing))?;
    match &args.out {
        Some(path) => std::fs::write(path, json + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?,
        None => println!("{json}"),
    }
    Ok(())
}

fn config(args: &FitSim2Args) -> RansacConfig {
    RansacConfig {
        threshold_px: args.threshold_px,
        confidence: args.confidence,
        max_iterations: args.max_iterations,
        refine_iterations: args.refine_iterations,
        seed: args.seed,
        ..RansacConfig::default()
    }
}

fn estimator(args: &FitSim2Args) -> anyhow::Result<Sim2Estimator> {
    let scale_mode = match args.fixed_scale {
        Some(scale) => ScaleMode::Fixed { scale },
        None => ScaleMode::Free,
    };
    let weighting = if args.weighted {
        RefitWeighting::Confidence
    } else {
        RefitWeighting::Uniform
    };
    Ok(Sim2Estimator::new(scale_mode, weighting)?)
}

fn report(model: &Sim2, result: &RansacResult<Sim2>, timing_ms: Option<Timing>) -> FitReport {
    FitReport {
        scale: model.scale,
        rotation_rad: model.rotation_rad,
        translation: [model.translation.x, model.translation.y],
        matrix: model.to_affine_rows(),
        num_correspondences: result.inliers.len(),
        inlier_count: result.inlier_count(),
        inlier_mask: result.inliers.iter().map(|&i| u8::from(i)).collect(),
        iterations: result.iterations,
        score: result.score,
        timing_ms,
    }
}

/// Parses the CSV text: a header line, then `src_u,src_v,dst_u,dst_v[,confidence]` rows
/// (confidence 1 when absent). Blank lines are skipped; errors name the 1-based line.
fn parse_matches(text: &str) -> anyhow::Result<Vec<Correspondence>> {
    let mut lines = text.lines().enumerate();
    if lines.next().is_none() {
        bail!("empty file: expected a header line `src_u,src_v,dst_u,dst_v[,confidence]`");
    }
    lines
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(i, line)| parse_row(line).with_context(|| format!("line {}", i + 1)))
        .collect()
}

fn parse_row(line: &str) -> anyhow::Result<Correspondence> {
    let fields: Vec<&str> = line.split(',').map(str::trim).collect();
    if !(4..=5).contains(&fields.len()) {
        bail!(
            "expected 4 or 5 comma-separated numbers (src_u,src_v,dst_u,dst_v[,confidence]), \
             got {} field(s)",
            fields.len()
        );
    }
    let mut values = [1.0f64; 5];
    for (k, (field, value)) in fields.iter().zip(values.iter_mut()).enumerate() {
        *value = field
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .with_context(|| format!("field {} ({field:?}) is not a finite number", k + 1))?;
    }
    let [su, sv, du, dv, confidence] = values;
    if confidence < 0.0 {
        bail!("confidence {confidence} is negative");
    }
    Ok(Correspondence {
        source: Point2::new(su, sv),
        target: Point2::new(du, dv),
        confidence,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_rows_with_and_without_confidence() {
        let data = parse_matches("src_u,src_v,dst_u,dst_v\n1,2,3,4\n\n5, 6, 7, 8, 0.5\n").unwrap();
        assert_eq!(data.len(), 2);
        assert_eq!(data[0].confidence, 1.0);
        assert_eq!(data[1].target, Point2::new(7.0, 8.0));
        assert_eq!(data[1].confidence, 0.5);
    }

    #[test]
    fn errors_name_the_line() {
        let err = parse_matches("h\n1,2,3,4\n1,2,x,4\n").unwrap_err();
        assert!(format!("{err:#}").contains("line 3"), "{err:#}");
        let err = parse_matches("h\n1,2,3\n").unwrap_err();
        assert!(
            format!("{err:#}").contains("line 2: expected 4 or 5"),
            "{err:#}"
        );
        let err = parse_matches("h\n1,2,3,nan\n").unwrap_err();
        assert!(
            format!("{err:#}").contains("not a finite number"),
            "{err:#}"
        );
        let err = parse_matches("h\n1,2,3,4,-1\n").unwrap_err();
        assert!(format!("{err:#}").contains("negative"), "{err:#}");
        assert!(parse_matches("").is_err());
        assert!(parse_matches("header only\n").unwrap().is_empty());
    }
}
