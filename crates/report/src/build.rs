//! From replayed views to the method.md §4 metrics: the conversion to `core::metrics` inputs and
//! the report's own statistics.
//!
//! Positions are the camera centres' map-frame `(x, y)`; headings are the optical axes
//! projected on the map plane ([`PlanPose::from_map_camera`]). With a known resolution they
//! are metres (`map_m`). Without one, the map frame's unit is the plan pixel
//! (`MapGeometry::effective_resolution_m_per_px` = 1), and the positions are given as
//! `plan_px`: they differ from plan-pixel `(u, v)` by a rotation, a translation and the
//! flip `y = H - v`, none of which changes a distance or an unsigned angle, so the errors are
//! those on the plan.

use super::chunks::chunk_statistics;
use super::{
    Distribution, ErrorStatistics, Report, ReportError, ReportInput, ReportView, ViewCounts,
    ViewOutcome, ViewReport,
};
use fpl_core::frames::Rigid3;
use fpl_core::metrics::{
    MetricParams, MetricsInput, PlanPose, PositionUnits, SceneInput, ViewEstimate, evaluate,
};

/// What the report cannot compute from a replay, said in every report.
const PCK_NOTE: &str = "PCK and RMSE (method.md §4) are not computed: they need matcher \
    correspondences with known true plan positions, which a replay does not record.";

/// A view after classification: its metrics input, or why it is not in the metrics.
enum Classified {
    Evaluated(ViewEstimate, Option<String>),
    WithoutTruth,
    Excluded(String),
}

/// Builds the report: method.md §4 metrics with the authors' thresholds over the views that have
/// ground truth, error distributions, chunk statistics and per-view errors.
///
/// A view whose true pose is unusable (non-finite, optical axis vertical) is excluded and
/// counted; an unusable estimate counts as a miss, so no pose can raise a recall.
pub fn build_report(input: &ReportInput) -> Result<Report, ReportError> {
    build_report_with(input, &MetricParams::default())
}

/// [`build_report`] with other metric thresholds.
pub fn build_report_with(
    input: &ReportInput,
    params: &MetricParams,
) -> Result<Report, ReportError> {
    if input.views.is_empty() {
        return Err(ReportError::NoViews);
    }
    input.geometry.validate()?;
    let classified: Vec<Classified> = input.views.iter().map(classify).collect();
    let estimates: Vec<ViewEstimate> = classified
        .iter()
        .filter_map(|c| match c {
            Classified::Evaluated(v, _) => Some(v.clone()),
            _ => None,
        })
        .collect();
    check_evaluable(&classified, estimates.len())?;
    let metric = input.geometry.has_metric_scale();
    let scene = SceneInput {
        name: input.scene_name.clone(),
        plan_width_px: input.geometry.width_px,
        plan_height_px: input.geometry.height_px,
        resolution_m_per_px: metric.then_some(input.geometry.resolution_m_per_px),
        position_units: units(metric),
        views: estimates,
        correspondences: vec![],
    };
    let mut metrics = evaluate(
        &MetricsInput {
            scenes: vec![scene],
        },
        params,
    )?;
    // The per-view errors move to the report's `views`, which say more about each view.
    let errors = metrics
        .scenes
        .first_mut()
        .map(|s| std::mem::take(&mut s.views))
        .unwrap_or_default();
    let views = view_reports(&input.views, &classified, &errors);
    Ok(Report {
        generator: format!("floorplan_localizer {}", env!("CARGO_PKG_VERSION")),
        scene_name: input.scene_name.clone(),
        geometry: input.geometry,
        position_units: units(metric),
        notes: notes(input),
        counts: counts(&input.views, &views),
        errors: error_statistics(&views),
        chunks: chunk_statistics(&input.chunks, &views),
        metrics,
        views,
    })
}

fn units(metric: bool) -> PositionUnits {
    if metric {
        PositionUnits::MapM
    } else {
        PositionUnits::PlanPx
    }
}

fn classify(view: &ReportView) -> Classified {
    let Some(truth) = &view.truth_map_from_camera else {
        return Classified::WithoutTruth;
    };
    let truth = match plan_pose(truth) {
        Ok(p) => p,
        Err(reason) => return Classified::Excluded(format!("ground-truth pose {reason}")),
    };
    let (predicted, reason) = match view.estimate_map_from_camera.as_ref().map(plan_pose) {
        None => (None, None),
        Some(Ok(p)) => (Some(p), None),
        Some(Err(reason)) => (None, Some(format!("estimate {reason}: counted as a miss"))),
    };
    let estimate = ViewEstimate {
        name: view.stamp_ns.to_string(),
        truth,
        predicted,
    };
    Classified::Evaluated(estimate, reason)
}

/// The 2D pose of a map-frame camera, or why it has none.
fn plan_pose(pose: &Rigid3) -> Result<PlanPose, String> {
    let finite = pose.translation.vector.iter().all(|x| x.is_finite())
        && pose.rotation.coords.iter().all(|x| x.is_finite());
    if !finite {
        return Err("is not finite".to_string());
    }
    PlanPose::from_map_camera(pose).map_err(|e| e.to_string())
}

fn check_evaluable(classified: &[Classified], num_evaluated: usize) -> Result<(), ReportError> {
    if num_evaluated > 0 {
        return Ok(());
    }
    let mut excluded = classified.iter().filter_map(|c| match c {
        Classified::Excluded(reason) => Some(reason),
        _ => None,
    });
    match excluded.next() {
        None => Err(ReportError::NoGroundTruth {
            num_views: classified.len(),
        }),
        Some(first) => Err(ReportError::NoEvaluableViews {
            num_excluded: 1 + excluded.count(),
            first_reason: first.clone(),
        }),
    }
}

/// Per-view rows in input order; `errors` are the metrics' errors of the evaluated views, in
/// the same order.
fn view_reports(
    views: &[ReportView],
    classified: &[Classified],
    errors: &[fpl_core::metrics::ViewErrors],
) -> Vec<ViewReport> {
    let mut errors = errors.iter();
    views
        .iter()
        .zip(classified)
        .map(|(view, class)| {
            let mut row = ViewReport {
                stamp_ns: view.stamp_ns,
                chunk_id: view.chunk_id,
                outcome: ViewOutcome::WithoutTruth,
                posed: view.estimate_map_from_camera.is_some(),
                angular_error_deg: None,
                positional_error: None,
                position_error_m: None,
                reason: None,
            };
            match class {
                Classified::WithoutTruth => {}
                Classified::Excluded(reason) => {
                    row.outcome = ViewOutcome::Excluded;
                    row.reason = Some(reason.clone());
                }
                Classified::Evaluated(_, reason) => {
                    row.outcome = ViewOutcome::Evaluated;
                    row.reason = reason.clone();
                    if let Some(e) = errors.next() {
                        row.angular_error_deg = e.angular_error_deg;
                        row.positional_error = e.positional_error;
                        row.position_error_m = e.position_error_m;
                    }
                }
            }
            row
        })
        .collect()
}

fn counts(input: &[ReportView], views: &[ViewReport]) -> ViewCounts {
    let count = |f: &dyn Fn(&ViewReport) -> bool| views.iter().filter(|v| f(v)).count();
    ViewCounts {
        total: input.len(),
        with_truth: input
            .iter()
            .filter(|v| v.truth_map_from_camera.is_some())
            .count(),
        with_estimate: count(&|v| v.posed),
        estimate_without_truth: count(&|v| v.posed && v.outcome == ViewOutcome::WithoutTruth),
        evaluated: count(&|v| v.outcome == ViewOutcome::Evaluated),
        excluded: count(&|v| v.outcome == ViewOutcome::Excluded),
        evaluated_posed: count(&|v| {
            v.outcome == ViewOutcome::Evaluated && v.angular_error_deg.is_some()
        }),
    }
}

fn error_statistics(views: &[ViewReport]) -> ErrorStatistics {
    let values =
        |f: fn(&ViewReport) -> Option<f64>| -> Vec<f64> { views.iter().filter_map(f).collect() };
    ErrorStatistics {
        angular_error_deg: Distribution::of(&values(|v| v.angular_error_deg)),
        positional_error: Distribution::of(&values(|v| v.positional_error)),
        position_error_m: Distribution::of(&values(|v| v.position_error_m)),
    }
}

fn notes(input: &ReportInput) -> Vec<String> {
    let mut notes = input.notes.clone();
    notes.push(PCK_NOTE.to_string());
    if !input.geometry.has_metric_scale() {
        notes.push(
            "floorplan.resolution is unknown: positions are in plan pixels and the metric \
             recalls are not computed."
                .to_string(),
        );
    }
    if let Some(plan) = &input.floorplan {
        let g = &input.geometry;
        if (plan.width(), plan.height()) != (g.width_px, g.height_px) {
            notes.push(format!(
                "the floorplan image is {} x {} px but the geometry says {} x {} px: the \
                 trajectory plot stretches the geometry onto the image.",
                plan.width(),
                plan.height(),
                g.width_px,
                g.height_px
            ));
        }
    }
    notes
}
