//! Recalls, PCK and RMSE of one scene, and their mean over scenes (method.md §4).

use super::{MetricParams, ViewErrors};
use serde::{Deserialize, Serialize};

/// A recall (or PCK) value at one threshold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecallAt {
    /// The threshold, in the unit the field's doc states.
    pub threshold: f64,
    /// Fraction of views (or correspondences) whose error is `<=` the threshold, in [0, 1].
    pub recall: f64,
}

/// The metric values of a scene, or their mean over scenes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricSummary {
    /// Fraction of views that received a pose.
    pub coverage: f64,
    /// Angular recall; thresholds in degrees.
    pub angular_recall: Vec<RecallAt>,
    /// Positional recall; thresholds as fractions of the letterboxed plan diagonal.
    pub positional_recall: Vec<RecallAt>,
    /// Recall of views within both combined thresholds (30 deg, 20 %).
    pub combined_recall: f64,
    /// Metric positional recall; thresholds in metres. `None` without a known resolution.
    pub metric_recall: Option<Vec<RecallAt>>,
    /// Recall within both combined metric thresholds (30 deg, 1 m); `None` as above.
    pub combined_metric_recall: Option<f64>,
    /// PCK; thresholds as fractions of 512 px. `None` without correspondences.
    pub pck: Option<Vec<RecallAt>>,
    /// Root mean square correspondence error divided by 512 px; `None` as above.
    pub rmse: Option<f64>,
}

/// Fraction of `errors` that are `Some(e)` with `e <= threshold`; a `None` is a miss.
fn recall(errors: &[Option<f64>], threshold: f64) -> f64 {
    let hits = errors
        .iter()
        .filter(|e| e.is_some_and(|e| e <= threshold))
        .count();
    ratio(hits, errors.len())
}

fn ratio(count: usize, total: usize) -> f64 {
    if total == 0 {
        0.0
    } else {
        count as f64 / total as f64
    }
}

fn recalls(errors: &[Option<f64>], thresholds: &[f64]) -> Vec<RecallAt> {
    thresholds
        .iter()
        .map(|&threshold| RecallAt {
            threshold,
            recall: recall(errors, threshold),
        })
        .collect()
}

/// Fraction of views with both errors within their thresholds.
fn joint_recall(a: &[Option<f64>], a_max: f64, b: &[Option<f64>], b_max: f64) -> f64 {
    let hits = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.is_some_and(|x| x <= a_max) && y.is_some_and(|y| y <= b_max))
        .count();
    ratio(hits, a.len())
}

/// The summary of one scene from its per-view errors and its normalised correspondence
/// errors (`|predicted - truth| / 512`); `metric` says whether the resolution is known.
pub(crate) fn scene_summary(
    views: &[ViewErrors],
    pck_errors: &[f64],
    params: &MetricParams,
    metric: bool,
) -> MetricSummary {
    let angular: Vec<_> = views.iter().map(|v| v.angular_error_deg).collect();
    let positional: Vec<_> = views.iter().map(|v| v.positional_error).collect();
    let metres: Vec<_> = views.iter().map(|v| v.position_error_m).collect();
    let posed = views.iter().filter(|v| v.is_posed()).count();
    let correspondences = !pck_errors.is_empty();
    let pck_as_options: Vec<_> = pck_errors.iter().copied().map(Some).collect();
    MetricSummary {
        coverage: ratio(posed, views.len()),
        angular_recall: recalls(&angular, &params.angular_thresholds_deg),
        positional_recall: recalls(&positional, &params.positional_thresholds),
        combined_recall: joint_recall(
            &angular,
            params.combined_angular_deg,
            &positional,
            params.combined_positional,
        ),
        metric_recall: metric.then(|| recalls(&metres, &params.metric_thresholds_m)),
        combined_metric_recall: metric.then(|| {
            joint_recall(
                &angular,
                params.combined_metric_angular_deg,
                &metres,
                params.combined_metric_m,
            )
        }),
        pck: correspondences.then(|| recalls(&pck_as_options, &params.pck_thresholds)),
        rmse: correspondences.then(|| {
            let mean_sq = pck_errors.iter().map(|e| e * e).sum::<f64>() / pck_errors.len() as f64;
            mean_sq.sqrt()
        }),
    }
}

/// The mean of each value over the scenes; optional values over the scenes that have them.
pub(crate) fn mean_summary(scenes: &[&MetricSummary], params: &MetricParams) -> MetricSummary {
    MetricSummary {
        coverage: mean(scenes.iter().map(|s| s.coverage)).unwrap_or(0.0),
        angular_recall: mean_recalls(
            scenes,
            |s| Some(&s.angular_recall),
            &params.angular_thresholds_deg,
        )
        .unwrap_or_default(),
        positional_recall: mean_recalls(
            scenes,
            |s| Some(&s.positional_recall),
            &params.positional_thresholds,
        )
        .unwrap_or_default(),
        combined_recall: mean(scenes.iter().map(|s| s.combined_recall)).unwrap_or(0.0),
        metric_recall: mean_recalls(
            scenes,
            |s| s.metric_recall.as_ref(),
            &params.metric_thresholds_m,
        ),
        combined_metric_recall: mean(scenes.iter().filter_map(|s| s.combined_metric_recall)),
        pck: mean_recalls(scenes, |s| s.pck.as_ref(), &params.pck_thresholds),
        rmse: mean(scenes.iter().filter_map(|s| s.rmse)),
    }
}

/// Sequential mean; `None` for no values.
fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// Element-wise mean of one recall list over the scenes that have it.
fn mean_recalls(
    scenes: &[&MetricSummary],
    field: impl Fn(&MetricSummary) -> Option<&Vec<RecallAt>>,
    thresholds: &[f64],
) -> Option<Vec<RecallAt>> {
    let lists: Vec<&Vec<RecallAt>> = scenes.iter().filter_map(|s| field(s)).collect();
    if lists.is_empty() {
        return None;
    }
    let values = thresholds
        .iter()
        .enumerate()
        .map(|(k, &threshold)| RecallAt {
            threshold,
            recall: mean(lists.iter().filter_map(|l| l.get(k)).map(|r| r.recall)).unwrap_or(0.0),
        });
    Some(values.collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(angular: Option<f64>, positional: Option<f64>, metres: Option<f64>) -> ViewErrors {
        ViewErrors {
            name: String::new(),
            angular_error_deg: angular,
            positional_error: positional,
            position_error_m: metres,
        }
    }

    #[test]
    fn thresholds_are_inclusive_and_missing_views_are_misses() {
        let views = [
            view(Some(5.0), Some(0.05), Some(0.1)),
            view(Some(5.0 + 1e-9), Some(0.3), Some(2.0)),
            view(None, None, None),
            view(Some(40.0), Some(0.01), Some(0.05)),
        ];
        let s = scene_summary(&views, &[], &MetricParams::default(), true);
        assert_eq!(s.coverage, 0.75);
        assert_eq!(s.angular_recall[0].recall, 0.25); // only the exact 5.0
        assert_eq!(s.angular_recall[3].recall, 0.5);
        assert_eq!(s.positional_recall[0].recall, 0.5);
        assert_eq!(s.combined_recall, 0.25); // view 0; view 3 fails 30 deg
        let metric = s.metric_recall.unwrap();
        assert_eq!(metric[0].recall, 0.5);
        assert_eq!(s.combined_metric_recall, Some(0.25));
        assert!(s.pck.is_none() && s.rmse.is_none());
    }

    #[test]
    fn pck_and_rmse_of_known_errors() {
        let views = [view(None, None, None)];
        let errors = [0.0, 0.02, 0.1, 0.5];
        let s = scene_summary(&views, &errors, &MetricParams::default(), false);
        let pck = s.pck.unwrap();
        let values: Vec<_> = pck.iter().map(|r| r.recall).collect();
        assert_eq!(values, vec![0.25, 0.5, 0.5, 0.75, 0.75, 0.75]);
        let rmse = ((0.0004 + 0.01 + 0.25) / 4.0f64).sqrt();
        assert!((s.rmse.unwrap() - rmse).abs() < 1e-15);
        assert!(s.metric_recall.is_none() && s.combined_metric_recall.is_none());
        assert_eq!(s.coverage, 0.0);
    }

    #[test]
    fn means_skip_scenes_without_optional_values() {
        let p = MetricParams::default();
        let a = scene_summary(&[view(Some(1.0), Some(0.01), Some(0.01))], &[0.0], &p, true);
        let b = scene_summary(
            &[view(None, None, None), view(Some(1.0), Some(0.01), None)],
            &[],
            &p,
            false,
        );
        let m = mean_summary(&[&a, &b], &p);
        assert_eq!(m.coverage, 0.75);
        assert_eq!(m.angular_recall[0].recall, 0.75);
        assert_eq!(m.metric_recall.unwrap()[0].recall, 1.0);
        assert_eq!(m.pck.unwrap()[0].recall, 1.0);
        assert_eq!(m.rmse, Some(0.0));
    }
}
