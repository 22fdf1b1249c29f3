//! The parameter groups that configure a stage of the method convert into that stage's own
//! parameter struct, and are validated by it: one set of ranges, owned by the stage.
//!
//! - `density.*` -> [`core::density::DensityParams`](CoreDensity) (SPEC 1.3);
//! - `reconstruction.depth_stride_px / min_depth_m / max_depth_m` -> [`DepthParams`];
//! - `matcher.threads` -> [`ClassicalParams`];
//! - `ransac.*` -> [`RansacConfig`] (threshold in pixels of the 512 px canvas; the alignment
//!   stage scales it to the original drawing and sets the seed per chunk).
//!
//! A stage's error names its own field; [`Params::validate`](super::Params::validate) reports
//! it under the parameter's dotted name, so `-p density.gamma:=20` and `ros2 param set` are
//! refused with the same range a chunk would apply.

use super::error::ParamsError;
use super::groups::{
    DensityParams, MatcherParams, RansacParams, ReconstructionParams, TrackingParams,
};
use crate::core::density::{DensityError, DensityParams as CoreDensity};
use crate::core::ransac::{RansacConfig, RansacError};
use crate::engine::tracker::{TrackerError, TrackerParams};
use crate::matcher::{ClassicalParams, MatcherError};
use crate::reconstruction::{DepthParams, ReconstructionError};

impl From<&DensityParams> for CoreDensity {
    fn from(p: &DensityParams) -> Self {
        Self {
            // Saturates: a side above u32::MAX is then refused by the range check.
            size_px: u32::try_from(p.size_px).unwrap_or(u32::MAX),
            margin: p.margin_fraction,
            confidence_percentile: p.confidence_percentile,
            height_low_percentile: p.height_percentile_min,
            height_high_percentile: p.height_percentile_max,
            horizontal_percentile: p.horizontal_percentile,
            gamma: p.gamma,
        }
    }
}

impl From<&ReconstructionParams> for DepthParams {
    fn from(p: &ReconstructionParams) -> Self {
        Self {
            stride_px: u32::try_from(p.depth_stride_px).unwrap_or(u32::MAX),
            min_depth_m: p.min_depth_m,
            max_depth_m: p.max_depth_m,
        }
    }
}

impl From<&RansacParams> for RansacConfig {
    fn from(p: &RansacParams) -> Self {
        Self {
            threshold_px: p.threshold_px,
            confidence: p.confidence,
            max_iterations: p.max_iterations,
            ..RansacConfig::default()
        }
    }
}

impl From<&TrackingParams> for TrackerParams {
    fn from(p: &TrackingParams) -> Self {
        Self {
            drift_m_per_m: p.drift_m_per_m,
            drift_rad_per_rad: p.drift_rad_per_rad,
            drift_rad_per_m: p.drift_rad_per_m,
            localized_probability: p.localized_probability,
            localized_ratio: p.localized_ratio,
            min_support: u32::try_from(p.min_support).unwrap_or(u32::MAX),
            max_hypotheses: p.max_hypotheses,
            ..TrackerParams::default()
        }
    }
}

/// `tracker.*` checked by the tracker, plus the fields only the engine reads.
pub(super) fn validate_tracker(p: &TrackingParams) -> Result<(), ParamsError> {
    TrackerParams::from(p).validate().map_err(|e| match e {
        TrackerError::InvalidParam {
            name,
            value,
            expected,
        } => match name {
            "drift_m_per_m"
            | "drift_rad_per_rad"
            | "drift_rad_per_m"
            | "localized_probability"
            | "localized_ratio"
            | "max_hypotheses" => invalid(&format!("tracker.{name}"), value, expected),
            _ => refused("tracker", &e),
        },
        other => refused("tracker", &other),
    })?;
    let finite_nonneg = |v: f64| v.is_finite() && v >= 0.0;
    if !finite_nonneg(p.min_travel_m) {
        return Err(invalid(
            "tracker.min_travel_m",
            p.min_travel_m,
            "finite and >= 0",
        ));
    }
    if !(p.initial_pose_sigma_m.is_finite() && p.initial_pose_sigma_m > 0.0) {
        return Err(invalid(
            "tracker.initial_pose_sigma_m",
            p.initial_pose_sigma_m,
            "finite and > 0",
        ));
    }
    if !(p.initial_pose_sigma_rad.is_finite() && p.initial_pose_sigma_rad > 0.0) {
        return Err(invalid(
            "tracker.initial_pose_sigma_rad",
            p.initial_pose_sigma_rad,
            "finite and > 0",
        ));
    }
    if let Some(v) = p.initial_pose.iter().find(|v| !v.is_finite()) {
        return Err(invalid("tracker.initial_pose", *v, "finite"));
    }
    if p.submap_chunks > 20 {
        return Err(invalid(
            "tracker.submap_chunks",
            p.submap_chunks as f64,
            "in 0..=20",
        ));
    }
    if !(1..=1000).contains(&p.switch_chunks) {
        return Err(invalid(
            "tracker.switch_chunks",
            p.switch_chunks as f64,
            "in 1..=1000",
        ));
    }
    Ok(())
}

/// The dotted parameter name of a field of the core density struct.
fn density_name(field: &str) -> &'static str {
    match field {
        "size_px" => "density.size_px",
        "margin" => "density.margin_fraction",
        "confidence_percentile" => "density.confidence_percentile",
        "height_low_percentile" => "density.height_percentile_min",
        "height_high_percentile" => "density.height_percentile_max",
        "horizontal_percentile" => "density.horizontal_percentile",
        "gamma" => "density.gamma",
        _ => "density",
    }
}

/// The dotted parameter name of a field of [`DepthParams`].
fn depth_name(field: &str) -> &'static str {
    match field {
        "stride_px" => "reconstruction.depth_stride_px",
        "min_depth_m" => "reconstruction.min_depth_m",
        "max_depth_m" => "reconstruction.max_depth_m",
        _ => "reconstruction",
    }
}

fn invalid(name: &str, value: f64, expected: &str) -> ParamsError {
    // Cross-field rules name the other field as the stage spells it.
    let expected = expected.replace("height_low_percentile", "density.height_percentile_min");
    let expected = expected.replace("min_depth_m", "reconstruction.min_depth_m");
    ParamsError::Invalid {
        name: name.to_string(),
        value: value.to_string(),
        reason: format!("must be {expected}"),
    }
}

/// A stage's error that names no single field, reported under the parameter group.
fn refused(group: &str, e: &dyn std::fmt::Display) -> ParamsError {
    ParamsError::Invalid {
        name: group.to_string(),
        value: String::new(),
        reason: e.to_string(),
    }
}

/// `density.*` checked by the density stage.
pub(super) fn validate_density(p: &DensityParams) -> Result<(), ParamsError> {
    CoreDensity::from(p).validate().map_err(|e| match e {
        DensityError::InvalidParam {
            name,
            value,
            expected,
        } => invalid(density_name(name), value, expected),
        other => refused("density", &other),
    })
}

/// The depth backend's parameters checked by the depth backend.
pub(super) fn validate_depth(p: &ReconstructionParams) -> Result<(), ParamsError> {
    DepthParams::from(p).validate().map_err(|e| match e {
        ReconstructionError::InvalidParam {
            name,
            value,
            expected,
        } => invalid(depth_name(name), value, expected),
        other => refused("reconstruction", &other),
    })
}

/// `matcher.threads` checked by the classical matcher.
pub(super) fn validate_matcher(p: &MatcherParams) -> Result<(), ParamsError> {
    let classical = ClassicalParams {
        threads: p.threads,
        ..ClassicalParams::default()
    };
    classical.validate().map_err(|e| match e {
        MatcherError::InvalidParam {
            name: "threads",
            value,
            expected,
        } => invalid("matcher.threads", value, expected),
        other => refused("matcher", &other),
    })
}

/// `ransac.*` checked by the RANSAC driver.
pub(super) fn validate_ransac(p: &RansacParams) -> Result<(), ParamsError> {
    RansacConfig::from(p).validate().map_err(|e| match e {
        RansacError::InvalidThreshold { threshold_px } => {
            invalid("ransac.threshold_px", threshold_px, "finite and > 0")
        }
        RansacError::InvalidConfidence { confidence } => {
            invalid("ransac.confidence", confidence, "in (0, 1)")
        }
        RansacError::InvalidMaxIterations { max_iterations } => {
            invalid("ransac.max_iterations", max_iterations as f64, ">= 1")
        }
        other => refused("ransac", &other),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::density::density_map;
    use crate::core::ground_frame::GroundFrame;
    use crate::params::{ParamValue, Params};
    use crate::reconstruction::reconstruct_depth;
    use crate::reconstruction::synthetic::{intrinsics, level_camera, room, view};
    use nalgebra::{Point3, Vector3};

    /// Each stage parameter with values on and just beyond both ends of its range.
    fn boundaries() -> Vec<(&'static str, Vec<ParamValue>)> {
        let d = |v: &[f64]| v.iter().map(|x| ParamValue::Double(*x)).collect::<Vec<_>>();
        let i = |v: &[i64]| {
            v.iter()
                .map(|x| ParamValue::Integer(*x))
                .collect::<Vec<_>>()
        };
        let eps = 1e-9;
        vec![
            ("density.size_px", i(&[15, 16, 17, 512, 8192, 8193])),
            (
                "density.margin_fraction",
                d(&[-eps, 0.0, 0.25, 0.5 - eps, 0.5]),
            ),
            (
                "density.confidence_percentile",
                d(&[-eps, 0.0, 45.0, 100.0 - 1e-6, 100.0, f64::NAN]),
            ),
            (
                "density.height_percentile_min",
                d(&[-eps, 0.0, 80.0 - 1e-6, 80.0]),
            ),
            (
                "density.height_percentile_max",
                d(&[5.0, 5.0 + 1e-6, 100.0, 100.0 + eps]),
            ),
            (
                "density.horizontal_percentile",
                d(&[-eps, 0.0, 50.0 - 1e-6, 50.0]),
            ),
            (
                "density.gamma",
                d(&[0.0, eps, 16.0, 16.0 + 1e-6, 20.0, f64::INFINITY]),
            ),
            ("reconstruction.depth_stride_px", i(&[0, 1, 64, 65])),
            (
                "reconstruction.min_depth_m",
                d(&[-eps, 0.0, 20.0 - 1e-6, 20.0]),
            ),
            (
                "reconstruction.max_depth_m",
                d(&[0.1, 0.1 + 1e-6, 1e6, f64::INFINITY]),
            ),
            ("ransac.threshold_px", d(&[0.0, eps, 1e6, f64::INFINITY])),
            ("ransac.confidence", d(&[0.0, eps, 1.0 - eps, 1.0])),
            ("ransac.max_iterations", i(&[0, 1, 100_000])),
            ("matcher.threads", i(&[0, 1, 2, 3])),
        ]
    }

    /// Runs the stages a parameter feeds; `Err` when a stage refuses its parameters.
    fn stages_accept(p: &Params) -> Result<(), String> {
        let k = intrinsics(64, 48, 40.0);
        let planes = room(6.0, 4.0, 2.5);
        let views: Vec<_> = (0..3)
            .map(|j| {
                let cam = level_camera(
                    Point3::new(2.0 + 0.5 * f64::from(j), 2.0, 1.2),
                    0.9 * f64::from(j),
                    0.0,
                );
                view(&k, cam, &planes, i64::from(j))
            })
            .collect();
        let rec = match reconstruct_depth(&views, &DepthParams::from(&p.reconstruction)) {
            Err(ReconstructionError::InvalidParam { name, .. }) => {
                return Err(format!("depth refused {name}"));
            }
            // No depth in range is the data's fault, not a refusal of the parameters: the
            // density stage then gets the default reconstruction.
            Err(_) => reconstruct_depth(&views, &DepthParams::default())
                .map_err(|e| format!("default depth failed: {e}"))?,
            Ok(rec) => rec,
        };
        let ground =
            GroundFrame::from_gravity(Vector3::new(0.0, 1.0, 0.0)).map_err(|e| e.to_string())?;
        if let Err(DensityError::InvalidParam { name, .. }) =
            density_map(&rec.cloud, &ground, &CoreDensity::from(&p.density))
        {
            return Err(format!("density refused {name}"));
        }
        crate::matcher::ClassicalMatcher::new(ClassicalParams {
            threads: p.matcher.threads,
            ..ClassicalParams::default()
        })
        .map_err(|e| format!("classical matcher refused: {e}"))?;
        crate::core::ransac::Ransac::new(RansacConfig::from(&p.ransac))
            .map(|_| ())
            .map_err(|e| format!("ransac refused: {e}"))
    }

    #[test]
    fn params_valid_exactly_when_the_stages_accept() {
        for (name, values) in boundaries() {
            for value in values {
                let mut p = Params::default();
                p.set(name, &value).unwrap();
                let params_ok = p.validate();
                let stages_ok = stages_accept(&p);
                assert_eq!(
                    params_ok.is_ok(),
                    stages_ok.is_ok(),
                    "{name} = {value:?}: params {params_ok:?}, stages {stages_ok:?}"
                );
                if let Err(e) = params_ok {
                    let text = e.to_string();
                    assert!(
                        text.contains(name),
                        "{name} = {value:?}: `{text}` names another parameter"
                    );
                    assert!(text.contains("must be"), "{text}: no range given");
                }
            }
        }
    }

    #[test]
    fn gamma_above_the_density_range_is_refused_at_load_time() {
        let mut p = Params::default();
        p.set("density.gamma", &ParamValue::Double(20.0)).unwrap();
        let text = p.validate().unwrap_err().to_string();
        assert!(
            text.contains("density.gamma") && text.contains("(0, 16]"),
            "{text}"
        );
    }
}
