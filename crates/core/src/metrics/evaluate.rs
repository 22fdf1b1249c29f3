//! Evaluation of scenes and their aggregation into the overall metrics (method.md §4).

use super::per_view::{SceneScale, view_errors};
use super::summary::{mean_summary, scene_summary};
use super::{MetricParams, MetricSummary, MetricsError, MetricsInput, SceneInput, ViewErrors};
use serde::{Deserialize, Serialize};

/// The metrics of one scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneMetrics {
    /// The scene's label.
    pub name: String,
    /// Number of views.
    pub num_views: usize,
    /// Number of views that received a pose.
    pub num_posed_views: usize,
    /// Number of correspondence checks.
    pub num_correspondences: usize,
    /// The resolution used, `None` when unknown.
    pub resolution_m_per_px: Option<f64>,
    /// The scene's values (means over its views).
    pub summary: MetricSummary,
    /// Per-view errors, in input order.
    pub views: Vec<ViewErrors>,
}

/// Per-scene and overall metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// The thresholds used.
    pub params: MetricParams,
    /// Number of scenes.
    pub num_scenes: usize,
    /// Number of views over all scenes.
    pub num_views: usize,
    /// Number of posed views over all scenes.
    pub num_posed_views: usize,
    /// `num_posed_views / num_views` (pooled; `overall.coverage` is the mean over scenes).
    pub pooled_coverage: f64,
    /// The mean over scenes of each scene value.
    pub overall: MetricSummary,
    /// Each scene, in input order.
    pub scenes: Vec<SceneMetrics>,
}

/// Evaluates every scene and averages over scenes.
pub fn evaluate(input: &MetricsInput, params: &MetricParams) -> Result<Metrics, MetricsError> {
    params.validate()?;
    if input.scenes.is_empty() {
        return Err(MetricsError::NoScenes);
    }
    let scenes = input
        .scenes
        .iter()
        .enumerate()
        .map(|(i, s)| evaluate_scene(s, i, params))
        .collect::<Result<Vec<_>, _>>()?;
    let summaries: Vec<&MetricSummary> = scenes.iter().map(|s| &s.summary).collect();
    let overall = mean_summary(&summaries, params);
    let num_views: usize = scenes.iter().map(|s| s.num_views).sum();
    let num_posed_views: usize = scenes.iter().map(|s| s.num_posed_views).sum();
    Ok(Metrics {
        params: params.clone(),
        num_scenes: scenes.len(),
        num_views,
        num_posed_views,
        pooled_coverage: num_posed_views as f64 / num_views.max(1) as f64,
        overall,
        scenes,
    })
}

/// Evaluates one scene; `scene_index` only labels errors.
pub fn evaluate_scene(
    scene: &SceneInput,
    scene_index: usize,
    params: &MetricParams,
) -> Result<SceneMetrics, MetricsError> {
    params.validate()?;
    let resolution_m_per_px = checked_resolution(scene, scene_index)?;
    if scene.views.is_empty() {
        return Err(MetricsError::EmptyScene { scene_index });
    }
    let scale = SceneScale::of(scene, resolution_m_per_px)
        .ok_or(MetricsError::ResolutionRequired { scene_index })?;
    let views = scene
        .views
        .iter()
        .enumerate()
        .map(|(view_index, v)| {
            view_errors(v, &scale).map_err(|(which, reason)| MetricsError::InvalidPose {
                scene_index,
                view_index,
                which,
                reason,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let pck_errors = correspondence_errors(scene, scene_index, params.pck_normaliser_px)?;
    let summary = scene_summary(&views, &pck_errors, params, resolution_m_per_px.is_some());
    Ok(SceneMetrics {
        name: scene.name.clone(),
        num_views: views.len(),
        num_posed_views: views.iter().filter(|v| v.is_posed()).count(),
        num_correspondences: pck_errors.len(),
        resolution_m_per_px,
        summary,
        views,
    })
}

/// The plan size must be positive; the resolution `None` or 0 means unknown.
fn checked_resolution(scene: &SceneInput, scene_index: usize) -> Result<Option<f64>, MetricsError> {
    if scene.plan_width_px == 0 || scene.plan_height_px == 0 {
        return Err(MetricsError::InvalidPlanSize {
            scene_index,
            width_px: scene.plan_width_px,
            height_px: scene.plan_height_px,
        });
    }
    match scene.resolution_m_per_px {
        None => Ok(None),
        Some(0.0) => Ok(None),
        Some(r) if r.is_finite() && r > 0.0 => Ok(Some(r)),
        Some(value) => Err(MetricsError::InvalidResolution { scene_index, value }),
    }
}

/// `|predicted - truth| / normaliser` per correspondence.
fn correspondence_errors(
    scene: &SceneInput,
    scene_index: usize,
    normaliser_px: f64,
) -> Result<Vec<f64>, MetricsError> {
    scene
        .correspondences
        .iter()
        .enumerate()
        .map(|(index, c)| {
            let d = c.predicted_px - c.truth_px;
            let e = d.x.hypot(d.y) / normaliser_px;
            if e.is_finite() {
                Ok(e)
            } else {
                Err(MetricsError::NonFiniteCorrespondence { scene_index, index })
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{MatchedPoint, PlanPose, PositionUnits, ViewEstimate};
    use nalgebra::Point2;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn scene(views: Vec<ViewEstimate>) -> SceneInput {
        SceneInput {
            name: "s".into(),
            plan_width_px: 1000,
            plan_height_px: 500,
            resolution_m_per_px: Some(0.02),
            position_units: PositionUnits::PlanPx,
            views,
            correspondences: vec![],
        }
    }

    fn view(truth: (f64, f64, f64), predicted: Option<(f64, f64, f64)>) -> ViewEstimate {
        let pose = |(x, y, yaw): (f64, f64, f64)| PlanPose::from_yaw(Point2::new(x, y), yaw);
        ViewEstimate {
            name: String::new(),
            truth: pose(truth),
            predicted: predicted.map(pose),
        }
    }

    #[test]
    fn perfect_predictions_score_one_everywhere() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let views = (0..20)
            .map(|_| {
                let t = (
                    rng.random_range(0.0..1000.0),
                    rng.random_range(0.0..500.0),
                    rng.random_range(-3.0..3.0),
                );
                view(t, Some(t))
            })
            .collect();
        let mut s = scene(views);
        s.correspondences = vec![MatchedPoint {
            predicted_px: Point2::new(3.0, 4.0),
            truth_px: Point2::new(3.0, 4.0),
        }];
        let m = evaluate(&MetricsInput { scenes: vec![s] }, &MetricParams::default()).unwrap();
        let o = &m.overall;
        assert_eq!(o.coverage, 1.0);
        assert!(
            o.angular_recall
                .iter()
                .chain(&o.positional_recall)
                .all(|r| r.recall == 1.0)
        );
        assert_eq!(o.combined_recall, 1.0);
        assert_eq!(o.combined_metric_recall, Some(1.0));
        assert_eq!(o.rmse, Some(0.0));
        assert_eq!(m.pooled_coverage, 1.0);
    }

    #[test]
    fn scenes_weigh_equally() {
        // Scene A: 1 of 1 view right. Scene B: 0 of 3 views posed.
        let a = scene(vec![view((0.0, 0.0, 0.0), Some((0.0, 0.0, 0.0)))]);
        let b = scene(vec![view((0.0, 0.0, 0.0), None); 3]);
        let m = evaluate(
            &MetricsInput { scenes: vec![a, b] },
            &MetricParams::default(),
        )
        .unwrap();
        assert_eq!(m.overall.coverage, 0.5);
        assert_eq!(m.overall.combined_recall, 0.5);
        assert_eq!(m.pooled_coverage, 0.25);
        assert_eq!(m.num_views, 4);
    }

    #[test]
    fn malformed_scenes_give_typed_errors() {
        let p = MetricParams::default();
        let eval = |s: SceneInput| evaluate(&MetricsInput { scenes: vec![s] }, &p);
        assert_eq!(
            evaluate(&MetricsInput { scenes: vec![] }, &p).unwrap_err(),
            MetricsError::NoScenes
        );
        assert_eq!(
            eval(scene(vec![])).unwrap_err(),
            MetricsError::EmptyScene { scene_index: 0 }
        );
        let mut s = scene(vec![view((0.0, 0.0, 0.0), None)]);
        s.resolution_m_per_px = Some(-1.0);
        assert!(matches!(
            eval(s.clone()).unwrap_err(),
            MetricsError::InvalidResolution { .. }
        ));
        s.resolution_m_per_px = None;
        s.position_units = PositionUnits::MapM;
        assert_eq!(
            eval(s.clone()).unwrap_err(),
            MetricsError::ResolutionRequired { scene_index: 0 }
        );
        s.position_units = PositionUnits::PlanPx;
        s.plan_width_px = 0;
        assert!(matches!(
            eval(s.clone()).unwrap_err(),
            MetricsError::InvalidPlanSize { .. }
        ));
        let bad = scene(vec![
            view((0.0, 0.0, 0.0), None),
            view((0.0, 0.0, 0.0), Some((f64::NAN, 0.0, 0.0))),
        ]);
        assert!(matches!(
            eval(bad).unwrap_err(),
            MetricsError::InvalidPose {
                view_index: 1,
                which: "predicted",
                ..
            }
        ));
    }

    #[test]
    fn unknown_resolution_drops_metric_recall() {
        let mut s = scene(vec![view((0.0, 0.0, 0.0), Some((1.0, 0.0, 0.1)))]);
        s.resolution_m_per_px = Some(0.0);
        let m = evaluate(&MetricsInput { scenes: vec![s] }, &MetricParams::default()).unwrap();
        assert!(m.overall.metric_recall.is_none());
        assert!(m.scenes[0].views[0].position_error_m.is_none());
        assert!(m.overall.pck.is_none());
    }
}
