//! Parameters of the depth backend.

use super::ReconstructionError;
use serde::{Deserialize, Serialize};

/// Largest accepted pixel stride.
pub const MAX_STRIDE_PX: u32 = 64;

/// How the depth backend samples pixels and which depths it trusts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DepthParams {
    /// Back-project every `stride_px`-th column of every `stride_px`-th row (>= 1). A stride
    /// of 2 keeps a quarter of the pixels, ample for a 512 px density map.
    pub stride_px: u32,
    /// Depths below this are dropped (sensor blind zone, the robot itself), metres.
    pub min_depth_m: f64,
    /// Depths above this are dropped (noise grows with the square of depth), metres.
    pub max_depth_m: f64,
}

impl Default for DepthParams {
    /// Stride 2, depths in [0.1, 20] m.
    fn default() -> Self {
        Self {
            stride_px: 2,
            min_depth_m: 0.1,
            max_depth_m: 20.0,
        }
    }
}

impl DepthParams {
    /// Checks the ranges: stride in `1..=64`, `0 <= min_depth_m < max_depth_m`, both finite.
    pub fn validate(&self) -> Result<(), ReconstructionError> {
        if !(1..=MAX_STRIDE_PX).contains(&self.stride_px) {
            return Err(ReconstructionError::InvalidParam {
                name: "stride_px",
                value: f64::from(self.stride_px),
                expected: "in 1..=64",
            });
        }
        if !(self.min_depth_m.is_finite() && self.min_depth_m >= 0.0) {
            return Err(ReconstructionError::InvalidParam {
                name: "min_depth_m",
                value: self.min_depth_m,
                expected: "finite and >= 0",
            });
        }
        if !(self.max_depth_m.is_finite() && self.max_depth_m > self.min_depth_m) {
            return Err(ReconstructionError::InvalidParam {
                name: "max_depth_m",
                value: self.max_depth_m,
                expected: "finite and > min_depth_m",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_do_not() {
        assert!(DepthParams::default().validate().is_ok());
        let ok = DepthParams::default();
        let bad = [
            DepthParams { stride_px: 0, ..ok },
            DepthParams {
                min_depth_m: -0.1,
                ..ok
            },
            DepthParams {
                min_depth_m: f64::NAN,
                ..ok
            },
            DepthParams {
                max_depth_m: 0.1,
                ..ok
            },
            DepthParams {
                max_depth_m: f64::INFINITY,
                ..ok
            },
        ];
        for p in bad {
            assert!(
                matches!(p.validate(), Err(ReconstructionError::InvalidParam { .. })),
                "{p:?}"
            );
        }
    }

    #[test]
    fn deserializes_with_defaults_and_rejects_unknown_fields() {
        let p: DepthParams = serde_json::from_str(r#"{"stride_px": 4}"#).unwrap();
        assert_eq!(p.stride_px, 4);
        assert_eq!(p.max_depth_m, 20.0);
        assert!(serde_json::from_str::<DepthParams>(r#"{"stride": 4}"#).is_err());
    }
}
