//! Summary statistics of error and score values.

use super::Distribution;
use fpl_core::stats::percentiles;

impl Distribution {
    /// The statistics of the finite values among `values`; `None` when there are none.
    /// Percentiles are numpy's default ("linear"), as everywhere in this project.
    pub fn of(values: &[f64]) -> Option<Self> {
        let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        let q = percentiles(&finite, &[0.0, 25.0, 50.0, 75.0, 90.0, 100.0]).ok()?;
        let [min, p25, median, p75, p90, max] = <[f64; 6]>::try_from(q).ok()?;
        let mean = finite.iter().sum::<f64>() / finite.len() as f64;
        Some(Self {
            count: finite.len(),
            min,
            p25,
            median,
            p75,
            p90,
            max,
            mean,
        })
    }
}

/// The median of the finite values; `None` when there are none.
pub(crate) fn median(values: &[f64]) -> Option<f64> {
    Distribution::of(values).map(|d| d.median)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values_give_numpy_percentiles() {
        // np.percentile([1, 2, 3, 4, 10], [25, 50, 75, 90]) = [2, 3, 4, 7.6]
        let d = Distribution::of(&[10.0, 1.0, f64::NAN, 3.0, 2.0, 4.0]).unwrap();
        assert_eq!(d.count, 5);
        assert_eq!(
            (d.min, d.p25, d.median, d.p75, d.max),
            (1.0, 2.0, 3.0, 4.0, 10.0)
        );
        assert!((d.p90 - 7.6).abs() < 1e-12);
        assert_eq!(d.mean, 4.0);
    }

    #[test]
    fn no_finite_value_gives_none() {
        assert!(Distribution::of(&[]).is_none());
        assert!(Distribution::of(&[f64::INFINITY, f64::NAN]).is_none());
        assert_eq!(median(&[5.0]), Some(5.0));
    }
}
