//! Thresholds of the metrics, defaulting to the authors' protocol (method.md §4).

use super::MetricsError;
use serde::{Deserialize, Serialize};

/// Metric thresholds. Positional and PCK thresholds are fractions (0.05 = 5 %).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricParams {
    /// Angular recall thresholds, degrees.
    pub angular_thresholds_deg: Vec<f64>,
    /// Positional recall thresholds, fractions of the letterboxed plan diagonal.
    pub positional_thresholds: Vec<f64>,
    /// Angular threshold of the combined recall, degrees.
    pub combined_angular_deg: f64,
    /// Positional threshold of the combined recall, fraction of the diagonal.
    pub combined_positional: f64,
    /// Metric recall thresholds, metres (scenes with a known resolution).
    pub metric_thresholds_m: Vec<f64>,
    /// Angular threshold of the combined metric recall, degrees.
    pub combined_metric_angular_deg: f64,
    /// Position threshold of the combined metric recall, metres.
    pub combined_metric_m: f64,
    /// PCK thresholds, fractions of `pck_normaliser_px`.
    pub pck_thresholds: Vec<f64>,
    /// Correspondence errors are divided by this (the letterboxed plan size, 512 px).
    pub pck_normaliser_px: f64,
}

impl Default for MetricParams {
    /// method.md §4: Ang@5/10/20/30 deg, Pos@5/10/20 %, combined (30 deg, 20 %), metric
    /// @0.1/0.5/1 m and (30 deg, 1 m), PCK@1/3/5/10/15/30 % of 512 px.
    fn default() -> Self {
        Self {
            angular_thresholds_deg: vec![5.0, 10.0, 20.0, 30.0],
            positional_thresholds: vec![0.05, 0.10, 0.20],
            combined_angular_deg: 30.0,
            combined_positional: 0.20,
            metric_thresholds_m: vec![0.1, 0.5, 1.0],
            combined_metric_angular_deg: 30.0,
            combined_metric_m: 1.0,
            pck_thresholds: vec![0.01, 0.03, 0.05, 0.10, 0.15, 0.30],
            pck_normaliser_px: f64::from(crate::CANVAS_PX),
        }
    }
}

impl MetricParams {
    /// Every threshold must be finite and >= 0; the PCK normaliser finite and > 0.
    pub fn validate(&self) -> Result<(), MetricsError> {
        let lists = [
            ("angular_thresholds_deg", &self.angular_thresholds_deg),
            ("positional_thresholds", &self.positional_thresholds),
            ("metric_thresholds_m", &self.metric_thresholds_m),
            ("pck_thresholds", &self.pck_thresholds),
        ];
        for (name, list) in lists {
            for &value in list.iter() {
                check_threshold(name, value)?;
            }
        }
        check_threshold("combined_angular_deg", self.combined_angular_deg)?;
        check_threshold("combined_positional", self.combined_positional)?;
        check_threshold(
            "combined_metric_angular_deg",
            self.combined_metric_angular_deg,
        )?;
        check_threshold("combined_metric_m", self.combined_metric_m)?;
        let n = self.pck_normaliser_px;
        if !(n.is_finite() && n > 0.0) {
            return Err(MetricsError::InvalidParameter {
                name: "pck_normaliser_px",
                value: n,
                reason: "must be finite and positive",
            });
        }
        Ok(())
    }
}

fn check_threshold(name: &'static str, value: f64) -> Result<(), MetricsError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(MetricsError::InvalidParameter {
            name,
            value,
            reason: "thresholds must be finite and >= 0",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_do_not() {
        assert!(MetricParams::default().validate().is_ok());
        let mut p = MetricParams::default();
        p.angular_thresholds_deg.push(f64::NAN);
        assert!(matches!(
            p.validate(),
            Err(MetricsError::InvalidParameter {
                name: "angular_thresholds_deg",
                ..
            })
        ));
        let p = MetricParams {
            pck_normaliser_px: 0.0,
            ..MetricParams::default()
        };
        assert!(p.validate().is_err());
    }
}
