//! `report.md`: a readable summary of a [`Report`]: how it was made, coverage, the recall
//! table, error distributions, chunk statuses, the worst views and the plots with their legends.

use super::{Distribution, Report, ViewOutcome, ViewReport};
use fpl_core::metrics::RecallAt;
use std::fmt::Write;

/// Rows of the worst-views table.
const WORST_VIEWS: usize = 10;
/// Rows of the per-chunk table before it is cut (the JSON has every chunk).
const MAX_CHUNK_ROWS: usize = 100;

/// A plot file and what it shows.
pub(crate) struct PlotEntry {
    /// File name inside the report folder.
    pub file: &'static str,
    /// Title.
    pub title: &'static str,
    /// Legend: what the axes, colours and marks mean.
    pub legend: String,
}

/// The Markdown text of the report.
pub(crate) fn render(report: &Report, plots: &[PlotEntry]) -> String {
    let mut md = String::new();
    header(&mut md, report);
    coverage(&mut md, report);
    recalls(&mut md, report);
    errors(&mut md, report);
    chunks(&mut md, report);
    worst_views(&mut md, report);
    plot_section(&mut md, plots);
    md
}

fn header(md: &mut String, r: &Report) {
    let g = &r.geometry;
    let _ = writeln!(md, "# Replay report: {}\n", r.scene_name);
    let _ = writeln!(
        md,
        "Made by {}: the method.md §4 metrics (SceneAligner's evaluation protocol) of the poses the \
         node published, against the ground truth (`ground_truth/camera_pose`), paired by \
         image stamp.\n",
        r.generator
    );
    let _ = writeln!(md, "## How it was made\n");
    let resolution = if g.has_metric_scale() {
        format!("{} m/px", g.resolution_m_per_px)
    } else {
        "unknown".to_string()
    };
    let _ = writeln!(
        md,
        "- Floorplan: {} x {} px, resolution {}, origin [{}, {}, {}] (x m, y m, yaw rad).",
        g.width_px, g.height_px, resolution, g.origin[0], g.origin[1], g.origin[2]
    );
    let units = if g.has_metric_scale() {
        "metres in the map frame"
    } else {
        "plan pixels"
    };
    let _ = writeln!(
        md,
        "- Positions: {units}; thresholds are met when error <= threshold."
    );
    for note in &r.notes {
        let _ = writeln!(md, "- {note}");
    }
    md.push('\n');
}

fn coverage(md: &mut String, r: &Report) {
    let c = &r.counts;
    let _ = writeln!(md, "## Coverage\n");
    let _ = writeln!(
        md,
        "**Coverage {}**: {} of the {} evaluated views received a pose (a view without one \
         is a miss in every recall).\n",
        pct(r.metrics.overall.coverage),
        c.evaluated_posed,
        c.evaluated
    );
    let _ = writeln!(
        md,
        "| views | with ground truth | with a published pose | evaluated | excluded | pose without ground truth |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    let _ = writeln!(
        md,
        "| {} | {} | {} | {} | {} | {} |\n",
        c.total, c.with_truth, c.with_estimate, c.evaluated, c.excluded, c.estimate_without_truth
    );
}

fn recalls(md: &mut String, r: &Report) {
    let s = &r.metrics.overall;
    let p = &r.metrics.params;
    let _ = writeln!(md, "## Recall\n");
    let _ = writeln!(md, "| metric | threshold | recall |");
    let _ = writeln!(md, "|---|---|---|");
    recall_rows(md, "angular", &s.angular_recall, |t| format!("{t} deg"));
    recall_rows(md, "positional", &s.positional_recall, |t| {
        format!("{} % of the plan diagonal", t * 100.0)
    });
    let _ = writeln!(
        md,
        "| combined | {} deg and {} % | {} |",
        p.combined_angular_deg,
        p.combined_positional * 100.0,
        pct(s.combined_recall)
    );
    if let Some(metric) = &s.metric_recall {
        recall_rows(md, "metric", metric, |t| format!("{t} m"));
    }
    if let Some(v) = s.combined_metric_recall {
        let _ = writeln!(
            md,
            "| combined metric | {} deg and {} m | {} |",
            p.combined_metric_angular_deg,
            p.combined_metric_m,
            pct(v)
        );
    }
    md.push('\n');
}

fn recall_rows(md: &mut String, name: &str, rows: &[RecallAt], threshold: impl Fn(f64) -> String) {
    for row in rows {
        let _ = writeln!(
            md,
            "| {name} | {} | {} |",
            threshold(row.threshold),
            pct(row.recall)
        );
    }
}

fn errors(md: &mut String, r: &Report) {
    let _ = writeln!(md, "## Errors of the posed views\n");
    let _ = writeln!(md, "| error | views | median | p75 | p90 | max | mean |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    let e = &r.errors;
    distribution_row(md, "angular (deg)", e.angular_error_deg.as_ref(), 1.0);
    distribution_row(
        md,
        "positional (% of diagonal)",
        e.positional_error.as_ref(),
        100.0,
    );
    distribution_row(md, "position (m)", e.position_error_m.as_ref(), 1.0);
    md.push('\n');
}

fn distribution_row(md: &mut String, name: &str, d: Option<&Distribution>, scale: f64) {
    let Some(d) = d else {
        let _ = writeln!(md, "| {name} | 0 | - | - | - | - | - |");
        return;
    };
    let _ = writeln!(
        md,
        "| {name} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
        d.count,
        d.median * scale,
        d.p75 * scale,
        d.p90 * scale,
        d.max * scale,
        d.mean * scale
    );
}

fn chunks(md: &mut String, r: &Report) {
    let c = &r.chunks;
    let _ = writeln!(md, "## Chunks\n");
    let _ = writeln!(
        md,
        "Chunks: {} ({} views), {} aligned (`ok`), {} rejected.\n",
        c.num_chunks, c.num_views, c.num_ok, c.num_rejected
    );
    if !c.rejection_reasons.is_empty() {
        let _ = writeln!(md, "| rejection reason | chunks |\n|---|---|");
        for (reason, n) in &c.rejection_reasons {
            let _ = writeln!(md, "| {} | {n} |", cell(reason));
        }
        md.push('\n');
    }
    let _ = writeln!(
        md,
        "| distribution | chunks | min | median | p90 | max |\n|---|---|---|---|---|---|"
    );
    for (name, d, decimals) in [
        ("score, ok", &c.score_ok, 4),
        ("score, rejected", &c.score_rejected, 4),
        ("inliers, ok", &c.inliers_ok, 1),
    ] {
        match d {
            Some(d) => {
                let _ = writeln!(
                    md,
                    "| {name} | {} | {:.*} | {:.*} | {:.*} | {:.*} |",
                    d.count, decimals, d.min, decimals, d.median, decimals, d.p90, decimals, d.max
                );
            }
            None => {
                let _ = writeln!(md, "| {name} | 0 | - | - | - | - |");
            }
        }
    }
    md.push('\n');
    if c.rows.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "| chunk | stamp (ns) | views | status | score | inliers | evaluated views | median angular (deg) | median positional (%) |\n|---|---|---|---|---|---|---|---|---|"
    );
    for row in c.rows.iter().take(MAX_CHUNK_ROWS) {
        let k = &row.chunk;
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.4} | {} | {} | {} | {} |",
            k.chunk_id,
            k.stamp_ns,
            k.num_views,
            cell(&k.status),
            k.score,
            k.num_inliers,
            row.num_evaluated_views,
            opt(row.median_angular_error_deg, 1.0),
            opt(row.median_positional_error, 100.0)
        );
    }
    if c.rows.len() > MAX_CHUNK_ROWS {
        let _ = writeln!(
            md,
            "\n({} more chunks in report.json.)",
            c.rows.len() - MAX_CHUNK_ROWS
        );
    }
    md.push('\n');
}

fn worst_views(md: &mut String, r: &Report) {
    let mut posed: Vec<&ViewReport> = r
        .views
        .iter()
        .filter(|v| v.outcome == ViewOutcome::Evaluated && v.positional_error.is_some())
        .collect();
    posed.sort_by(|a, b| {
        let key = |v: &ViewReport| (v.positional_error, v.angular_error_deg);
        key(b)
            .partial_cmp(&key(a))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let _ = writeln!(md, "## Worst views\n");
    let _ = writeln!(
        md,
        "The {} posed views with the largest positional error:\n",
        posed.len().min(WORST_VIEWS)
    );
    let _ = writeln!(
        md,
        "| stamp (ns) | chunk | angular (deg) | positional (% of diagonal) | position (m) |\n|---|---|---|---|---|"
    );
    for v in posed.iter().take(WORST_VIEWS) {
        let chunk = v.chunk_id.map_or("-".to_string(), |c| c.to_string());
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            v.stamp_ns,
            chunk,
            opt(v.angular_error_deg, 1.0),
            opt(v.positional_error, 100.0),
            opt(v.position_error_m, 1.0)
        );
    }
    let notes: Vec<&ViewReport> = r.views.iter().filter(|v| v.reason.is_some()).collect();
    if !notes.is_empty() {
        let _ = writeln!(md, "\nViews with a remark ({}):\n", notes.len());
        for v in notes.iter().take(WORST_VIEWS) {
            let _ = writeln!(
                md,
                "- {}: {}",
                v.stamp_ns,
                v.reason.as_deref().unwrap_or_default()
            );
        }
    }
    md.push('\n');
}

fn plot_section(md: &mut String, plots: &[PlotEntry]) {
    let _ = writeln!(md, "## Plots\n");
    for p in plots {
        let _ = writeln!(
            md,
            "### {}\n\n![{}]({})\n\n{}\n",
            p.title, p.title, p.file, p.legend
        );
    }
}

/// Text safe inside a table cell: `|` escaped, line breaks as spaces.
fn cell(text: &str) -> String {
    text.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// A fraction as a percentage with one decimal.
fn pct(x: f64) -> String {
    format!("{:.1} %", x * 100.0)
}

fn opt(x: Option<f64>, scale: f64) -> String {
    x.map_or("-".to_string(), |v| format!("{:.3}", v * scale))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ReportChunk, ReportInput, ReportView, build_report};
    use fpl_core::frames::Rigid3;
    use fpl_core::poses::MapGeometry;
    use nalgebra::Vector3;

    fn report(num_chunks: u32) -> Report {
        // A camera looking along map +x (rotation about map y by 90 deg, then level).
        let pose = |x: f64| {
            Rigid3::new(
                Vector3::new(x, 1.0, 1.0),
                Vector3::y() * std::f64::consts::FRAC_PI_2,
            )
        };
        let input = ReportInput {
            scene_name: "s".into(),
            floorplan: None,
            geometry: MapGeometry::unscaled(100, 50),
            views: vec![ReportView {
                stamp_ns: 42,
                chunk_id: Some(0),
                truth_map_from_camera: Some(pose(1.0)),
                estimate_map_from_camera: Some(pose(4.0)),
            }],
            chunks: (0..num_chunks)
                .map(|i| ReportChunk {
                    chunk_id: i,
                    stamp_ns: 0,
                    num_views: 1,
                    status: "bad | worse\nreason".into(),
                    score: 0.0,
                    num_inliers: 0,
                })
                .collect(),
            notes: vec![],
        };
        build_report(&input).unwrap()
    }

    #[test]
    fn table_cells_are_escaped_and_long_chunk_lists_cut() {
        let md = render(&report(MAX_CHUNK_ROWS as u32 + 5), &[]);
        assert!(md.contains("| bad \\| worse reason |"), "{md}");
        assert!(md.contains("(5 more chunks in report.json.)"));
        // The positional error of the one view: 3 px over 100 sqrt(2) px.
        assert!(md.contains(&format!("| {:.3} |", 300.0 / (100.0 * 2f64.sqrt()))));
        assert!(!md.contains("| metric | 0.1 m") && !md.contains("| combined metric |"));
    }
}
