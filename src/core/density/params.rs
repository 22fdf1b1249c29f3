//! The constants of the density map (SPEC 1.3), one typed struct with the authors' values as
//! `Default` and a `validate()` for ranges and cross-field rules.

use super::DensityError;
use serde::{Deserialize, Serialize};

/// Parameters of the density map; `Default` gives the values of SPEC 1.3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DensityParams {
    /// Side of the square map in pixels (512).
    pub size_px: u32,
    /// Fraction of the side left empty on each side of the longer extent (0.1).
    pub margin: f64,
    /// Keep points whose confidence is strictly above this percentile (45).
    pub confidence_percentile: f64,
    /// Lower end of the height band, percentile of ground y (+Y down: drops the ceiling) (5).
    pub height_low_percentile: f64,
    /// Upper end of the height band, percentile of ground y (drops the floor) (80).
    pub height_high_percentile: f64,
    /// Keep x and z within `[p, 100 - p]` percentiles (2.5).
    pub horizontal_percentile: f64,
    /// Exponent applied to the per-pixel counts (0.5).
    pub gamma: f64,
}

/// Smallest accepted map side, pixels.
pub const MIN_SIZE_PX: u32 = 16;
/// Largest accepted map side, pixels.
pub const MAX_SIZE_PX: u32 = 8192;

impl Default for DensityParams {
    fn default() -> Self {
        Self {
            size_px: 512,
            margin: 0.1,
            confidence_percentile: 45.0,
            height_low_percentile: 5.0,
            height_high_percentile: 80.0,
            horizontal_percentile: 2.5,
            gamma: 0.5,
        }
    }
}

fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), DensityError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(DensityError::InvalidParam {
            name,
            value,
            expected,
        })
    }
}

impl DensityParams {
    /// Checks every field's range and that the height band is not inverted.
    pub fn validate(&self) -> Result<(), DensityError> {
        let size = f64::from(self.size_px);
        check(
            "size_px",
            size,
            (MIN_SIZE_PX..=MAX_SIZE_PX).contains(&self.size_px),
            "in [16, 8192]",
        )?;
        check(
            "margin",
            self.margin,
            (0.0..0.5).contains(&self.margin),
            "in [0, 0.5)",
        )?;
        let pct = |name, v: f64| check(name, v, (0.0..=100.0).contains(&v), "in [0, 100]");
        check(
            "confidence_percentile",
            self.confidence_percentile,
            (0.0..100.0).contains(&self.confidence_percentile),
            "in [0, 100) (100 keeps no point)",
        )?;
        pct("height_low_percentile", self.height_low_percentile)?;
        pct("height_high_percentile", self.height_high_percentile)?;
        check(
            "height_high_percentile",
            self.height_high_percentile,
            self.height_high_percentile > self.height_low_percentile,
            "above height_low_percentile",
        )?;
        check(
            "horizontal_percentile",
            self.horizontal_percentile,
            (0.0..50.0).contains(&self.horizontal_percentile),
            "in [0, 50)",
        )?;
        check(
            "gamma",
            self.gamma,
            self.gamma > 0.0 && self.gamma <= 16.0,
            "in (0, 16]",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_spec_values_and_valid() {
        let p = DensityParams::default();
        assert_eq!(p.size_px, 512);
        assert_eq!(p.margin, 0.1);
        assert_eq!(p.confidence_percentile, 45.0);
        assert_eq!(
            (p.height_low_percentile, p.height_high_percentile),
            (5.0, 80.0)
        );
        assert_eq!(p.horizontal_percentile, 2.5);
        assert_eq!(p.gamma, 0.5);
        assert!(p.validate().is_ok());
    }

    #[test]
    fn rejects_out_of_range_fields() {
        let bad = [
            DensityParams {
                size_px: 1,
                ..Default::default()
            },
            DensityParams {
                margin: 0.5,
                ..Default::default()
            },
            DensityParams {
                confidence_percentile: 101.0,
                ..Default::default()
            },
            DensityParams {
                height_low_percentile: 90.0,
                ..Default::default()
            },
            DensityParams {
                horizontal_percentile: f64::NAN,
                ..Default::default()
            },
            DensityParams {
                gamma: 0.0,
                ..Default::default()
            },
        ];
        for p in bad {
            assert!(
                matches!(p.validate(), Err(DensityError::InvalidParam { .. })),
                "{p:?}"
            );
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
