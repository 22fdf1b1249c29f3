//! The parameter groups that configure a stage of the method convert into that stage's own
//! parameter struct, and are validated by it: one set of ranges, owned by the stage.
//!
//! - `density.*` -> [`core::density::DensityParams`](CoreDensity) (SPEC 1.3);
//! - `reconstruction.depth_stride_px / min_depth_m / max_depth_m` -> [`DepthParams`];
//! - `ransac.*` -> [`RansacConfig`] (threshold in pixels of the 512 px canvas; the alignment
//!   stage scales it to the original drawing and sets the seed per chunk).
//!
//! A stage's error names its own field; [`Params::validate`](super::Params::validate) reports
//! it under the parameter's dotted name, so `-p density.gamma:=20` and `ros2 param set` are
//! refused with the same range a chunk would apply.

use super::error::ParamsError;
use super::groups::{DensityParams, RansacParams, ReconstructionParams};
use crate::core::density::{DensityError, DensityParams as CoreDensity};
use crate::core::ransac::{RansacConfig, RansacError};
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
    ParamsError::Invalid {
        name: name.to_string(),
        value: value.to_string(),
        reason: format!("must be {expected}"),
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
        other => ParamsError::Invalid {
            name: "density".to_string(),
            value: String::new(),
            reason: other.to_string(),
        },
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
        other => ParamsError::Invalid {
            name: "reconstruction".to_string(),
            value: String::new(),
            reason: other.to_string(),
        },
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
        other => ParamsError::Invalid {
            name: "ransac".to_string(),
            value: String::new(),
            reason: other.to_string(),
        },
    })
}
