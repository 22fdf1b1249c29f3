//! Writing the report's files: `report.json`, `report.md` and the PNG plots. The only file
//! I/O of the report; everything before it is computed in memory.

use super::markdown::{PlotEntry, render};
use super::online::OnlineMetrics;
use super::plot::{CdfSpec, cdf_plot, timeline_plot, trajectory_plot};
use super::{Report, ReportError, ReportInput, ViewOutcome, ViewReport};
use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder, RgbImage};
use std::path::{Path, PathBuf};

/// File name of the JSON report.
pub const REPORT_JSON: &str = "report.json";
/// File name of the Markdown report.
pub const REPORT_MD: &str = "report.md";
/// File name of the angular error CDF.
pub const ANGULAR_CDF_PNG: &str = "angular_error_cdf.png";
/// File name of the positional error CDF (fractions of the plan diagonal).
pub const POSITION_CDF_PNG: &str = "position_error_cdf.png";
/// File name of the metric position error CDF (only with a known resolution).
pub const METRIC_CDF_PNG: &str = "metric_position_error_cdf.png";
/// File name of the trajectory plot.
pub const TRAJECTORY_PNG: &str = "trajectory.png";
/// File name of the timeline plot (localization over time).
pub const TIMELINE_PNG: &str = "timeline.png";

const CDF_LEGEND: &str = "Blue staircase: fraction of the evaluated views whose error is <= x \
    (the recall at x; views without a pose never count, so it ends at or below the grey \
    dashed coverage line). Orange dashed lines: the method.md §4 thresholds, with a blue dot at \
    the recall. Errors beyond the right edge (1.5 x the largest threshold) are not drawn.";

/// Writes the report's files into `dir` (created if missing) and returns their paths:
/// `report.json`, `report.md`, `angular_error_cdf.png`, `position_error_cdf.png`,
/// `metric_position_error_cdf.png` (known resolution only) and `trajectory.png`.
/// `input` must be the one the report was built from (the plots use its poses and floorplan).
pub fn write_report(
    report: &Report,
    input: &ReportInput,
    dir: &Path,
) -> Result<Vec<PathBuf>, ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    let json = serde_json::to_vec_pretty(report)?;
    written.push(write_file(dir, REPORT_JSON, &json)?);
    let (plots, entries) = plots(report, input);
    let md = render(report, &entries);
    written.push(write_file(dir, REPORT_MD, md.as_bytes())?);
    for (name, image) in &plots {
        written.push(write_file(dir, name, &encode_png(name, image)?)?);
    }
    Ok(written)
}

/// Writes the timeline plot of `metrics` ([`TIMELINE_PNG`]) into `dir` (created if missing):
/// per view its first published pose error, per chunk its state as a coloured band.
pub fn write_timeline(metrics: &OnlineMetrics, dir: &Path) -> Result<PathBuf, ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    let image = timeline_plot(metrics);
    write_file(dir, TIMELINE_PNG, &encode_png(TIMELINE_PNG, &image)?)
}

/// The plots with their file names, and their entries for `report.md`.
fn plots(report: &Report, input: &ReportInput) -> (Vec<(&'static str, RgbImage)>, Vec<PlotEntry>) {
    let p = &report.metrics.params;
    let evaluated: Vec<&ViewReport> = report
        .views
        .iter()
        .filter(|v| v.outcome == ViewOutcome::Evaluated)
        .collect();
    let errors = |f: fn(&ViewReport) -> Option<f64>| -> Vec<Option<f64>> {
        evaluated.iter().map(|v| f(v)).collect()
    };
    let mut plots = vec![
        (
            ANGULAR_CDF_PNG,
            cdf_plot(&CdfSpec {
                errors: &errors(|v| v.angular_error_deg),
                thresholds: &p.angular_thresholds_deg,
                label_scale: 1.0,
                unit: "°",
            }),
        ),
        (
            POSITION_CDF_PNG,
            cdf_plot(&CdfSpec {
                errors: &errors(|v| v.positional_error),
                thresholds: &p.positional_thresholds,
                label_scale: 100.0,
                unit: "%",
            }),
        ),
    ];
    let mut entries = vec![
        entry(
            ANGULAR_CDF_PNG,
            "Angular error CDF",
            "x: angular error, degrees.",
        ),
        entry(
            POSITION_CDF_PNG,
            "Positional error CDF",
            "x: positional error, % of the letterboxed plan diagonal max(W, H) sqrt(2).",
        ),
    ];
    if report.geometry.has_metric_scale() {
        plots.push((
            METRIC_CDF_PNG,
            cdf_plot(&CdfSpec {
                errors: &errors(|v| v.position_error_m),
                thresholds: &p.metric_thresholds_m,
                label_scale: 1.0,
                unit: "m",
            }),
        ));
        entries.push(entry(
            METRIC_CDF_PNG,
            "Metric position error CDF",
            "x: position error, metres.",
        ));
    }
    let (trajectory, _) = trajectory_plot(input);
    plots.push((TRAJECTORY_PNG, trajectory));
    entries.push(PlotEntry {
        file: TRAJECTORY_PNG,
        title: "Trajectories",
        legend: "Green: true camera centres in stamp order; red: published estimates; short \
                 ticks: viewing directions; grey lines join each true centre to its estimate. \
                 Drawn on the floorplan (lightened, at most 1600 px), or on a white canvas \
                 fitted to the tracks with the plan's outline dashed."
            .to_string(),
    });
    (plots, entries)
}

fn entry(file: &'static str, title: &'static str, axis: &str) -> PlotEntry {
    PlotEntry {
        file,
        title,
        legend: format!("{axis} y: fraction of evaluated views. {CDF_LEGEND}"),
    }
}

fn encode_png(name: &str, image: &RgbImage) -> Result<Vec<u8>, ReportError> {
    let mut bytes = Vec::new();
    PngEncoder::new(&mut bytes)
        .write_image(
            image.as_raw(),
            image.width(),
            image.height(),
            ExtendedColorType::Rgb8,
        )
        .map_err(|source| ReportError::Encode {
            name: name.to_string(),
            source,
        })?;
    Ok(bytes)
}

fn write_file(dir: &Path, name: &str, bytes: &[u8]) -> Result<PathBuf, ReportError> {
    let path = dir.join(name);
    std::fs::write(&path, bytes).map_err(|source| ReportError::Write {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}
