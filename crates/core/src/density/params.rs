//! The constants of the density map (method.md §1.3), declared once as the `density.*` parameter
//! group: the authors' values as defaults, a range per field, and the rule that the height band
//! is not inverted.

use crate::CANVAS_PX;
use crate::param_group;
use crate::params::{ParamError, Range};

/// Smallest accepted map side, pixels.
pub const MIN_SIZE_PX: u32 = 16;
/// Largest accepted map side, pixels.
pub const MAX_SIZE_PX: u32 = 8192;

param_group! {
    /// Parameters of the density map (`density.*`); `Default` gives the values of method.md §1.3.
    #[derive(Copy)]
    pub struct DensityParams {
        /// Side of the square density map in pixels.
        size_px: u32 = CANVAS_PX => Range::closed(MIN_SIZE_PX as f64, MAX_SIZE_PX as f64),
        /// Margin on each side as a fraction of the map side.
        margin_fraction: f64 = 0.1 => Range::below(0.0, 0.5),
        /// Keep points whose confidence is above this percentile (100 keeps none).
        confidence_percentile: f64 = 45.0 => Range::below(0.0, 100.0),
        /// Lower height percentile kept (drops the ceiling; +Y points down).
        height_percentile_min: f64 = 5.0 => Range::closed(0.0, 100.0),
        /// Upper height percentile kept (drops the floor).
        height_percentile_max: f64 = 80.0 => Range::closed(0.0, 100.0),
        /// Horizontal percentile trimmed on each side of x and z.
        horizontal_percentile: f64 = 2.5 => Range::below(0.0, 50.0),
        /// Exponent applied to the per-pixel point counts.
        gamma: f64 = 0.5 => Range::above(0.0, 16.0),
    }
    rules = height_band;
}

/// The height band is not empty or inverted.
fn height_band(p: &DensityParams) -> Result<(), ParamError> {
    ParamError::check(
        p.height_percentile_max > p.height_percentile_min,
        "height_percentile_max",
        p.height_percentile_max,
        "must be above height_percentile_min",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_spec_values_and_valid() {
        let p = DensityParams::default();
        assert_eq!(p.size_px, 512);
        assert_eq!(p.margin_fraction, 0.1);
        assert_eq!(p.confidence_percentile, 45.0);
        assert_eq!(
            (p.height_percentile_min, p.height_percentile_max),
            (5.0, 80.0)
        );
        assert_eq!(p.horizontal_percentile, 2.5);
        assert_eq!(p.gamma, 0.5);
        assert!(p.validate().is_ok());
    }

    #[test]
    fn rejects_out_of_range_fields() {
        let ok = DensityParams::default();
        let bad = [
            ("size_px", DensityParams { size_px: 1, ..ok }),
            (
                "margin_fraction",
                DensityParams {
                    margin_fraction: 0.5,
                    ..ok
                },
            ),
            (
                "confidence_percentile",
                DensityParams {
                    confidence_percentile: 101.0,
                    ..ok
                },
            ),
            (
                "height_percentile_max",
                DensityParams {
                    height_percentile_min: 90.0,
                    ..ok
                },
            ),
            (
                "horizontal_percentile",
                DensityParams {
                    horizontal_percentile: f64::NAN,
                    ..ok
                },
            ),
            ("gamma", DensityParams { gamma: 0.0, ..ok }),
        ];
        for (field, p) in bad {
            let err = p.validate().unwrap_err();
            assert_eq!(err.field, field, "{p:?}: {err}");
        }
    }

    #[test]
    fn parses_json_with_defaults_and_rejects_unknown_fields() {
        let p: DensityParams = serde_json::from_str(r#"{"gamma": 1.0}"#).unwrap();
        assert_eq!(p.gamma, 1.0);
        assert_eq!(p.size_px, 512);
        assert!(serde_json::from_str::<DensityParams>(r#"{"gama": 1.0}"#).is_err());
    }
}
