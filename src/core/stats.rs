//! Exact numpy-compatible percentiles (numpy's default method "linear", Hyndman & Fan type 7).
//!
//! The density-map filters of SPEC 1.3 are thresholds at percentiles of millions of values;
//! for the density map to match the authors' numpy pipeline pixel for pixel, the thresholds
//! must match numpy bit for bit. numpy 2.x (`numpy/lib/_function_base_impl.py`) computes
//! - `q = q / 100`, virtual index `vi = (n - 1) * q` in f64;
//! - `prev = floor(vi)`, `next = prev + 1`, both clamped to the last element when
//!   `vi >= n - 1`; `t = vi - prev`;
//! - `_lerp(a, b, t)`: `a + (b - a) * t`, replaced by `b - (b - a) * (1 - t)` when `t >= 0.5`,
//!   in the dtype of the data when `q` is a Python float (f32 data: `t` and `1 - t` are rounded
//!   to f32 and the arithmetic is f32).
//!
//! Order statistics are found without sorting: a histogram pass over a monotone binning of the
//! values finds the bins holding the needed ranks, one more pass gathers those bins, and the
//! search recurses into them (exact `select_nth_unstable` once they are small). A few passes
//! over the data instead of one selection per rank.

use thiserror::Error;

/// Why a percentile could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StatsError {
    /// The input has no values.
    #[error("percentile of an empty set of values")]
    Empty,
    /// A value is NaN (numpy would return NaN; we refuse).
    #[error("value at index {index} is NaN")]
    NaN {
        /// Index of the first NaN found.
        index: usize,
    },
    /// The requested percentile is outside [0, 100] or NaN.
    #[error("percentile {q_percent} is outside [0, 100]")]
    PercentileOutOfRange {
        /// The requested percentile.
        q_percent: f64,
    },
}

/// A floating-point sample type with numpy's interpolation rule (implemented for f32 and f64).
pub trait Sample: Copy + PartialOrd + private::Sealed {
    /// The value as f64 (exact).
    fn to_f64(self) -> f64;
    /// numpy's `_lerp(a, b, t)` in the precision of `Self` (see the module documentation).
    fn lerp(a: Self, b: Self, t: f64) -> Self;
    /// True for NaN.
    fn is_nan_value(self) -> bool;
    /// IEEE total order, used for the exact final selection.
    fn total_cmp_value(&self, other: &Self) -> std::cmp::Ordering;
}

mod private {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

impl Sample for f64 {
    fn to_f64(self) -> f64 {
        self
    }
    fn lerp(a: f64, b: f64, t: f64) -> f64 {
        let diff = b - a;
        if t >= 0.5 {
            b - diff * (1.0 - t)
        } else {
            a + diff * t
        }
    }
    fn is_nan_value(self) -> bool {
        self.is_nan()
    }
    fn total_cmp_value(&self, other: &Self) -> std::cmp::Ordering {
        self.total_cmp(other)
    }
}

impl Sample for f32 {
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn lerp(a: f32, b: f32, t: f64) -> f32 {
        let diff = b - a;
        if t >= 0.5 {
            b - diff * ((1.0 - t) as f32)
        } else {
            a + diff * (t as f32)
        }
    }
    fn is_nan_value(self) -> bool {
        self.is_nan()
    }
    fn total_cmp_value(&self, other: &Self) -> std::cmp::Ordering {
        self.total_cmp(other)
    }
}

/// The smallest and largest of a set of values (no NaN among them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueRange {
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// Where a percentile falls in the sorted values.
#[derive(Debug, Clone, Copy)]
struct VirtualIndex {
    prev: usize,
    next: usize,
    t: f64,
}

fn virtual_index(n: usize, q_percent: f64) -> Result<VirtualIndex, StatsError> {
    if !(0.0..=100.0).contains(&q_percent) {
        return Err(StatsError::PercentileOutOfRange { q_percent });
    }
    let last = n.saturating_sub(1);
    let vi = (q_percent / 100.0) * last as f64;
    let floor = vi.floor();
    let t = vi - floor;
    if vi >= last as f64 {
        return Ok(VirtualIndex {
            prev: last,
            next: last,
            t,
        });
    }
    // 0 <= floor < last here, so the cast is exact.
    let prev = floor as usize;
    Ok(VirtualIndex {
        prev,
        next: prev + 1,
        t,
    })
}

/// numpy's `np.percentile(values, q_percent)` (method "linear"), exactly.
pub fn percentile<T: Sample>(values: &[T], q_percent: f64) -> Result<T, StatsError> {
    let all = percentiles(values, &[q_percent])?;
    all.first().copied().ok_or(StatsError::Empty)
}

/// Several percentiles of one set of values, each equal to `np.percentile(values, q)`.
/// Returns them in the order of `q_percents`.
pub fn percentiles<T: Sample>(values: &[T], q_percents: &[f64]) -> Result<Vec<T>, StatsError> {
    let range = value_range(values)?;
    percentiles_in_range(values, q_percents, range)
}

/// Like [`percentiles`] when the caller already knows the range of `values` and that none is
/// NaN (for pipelines that compute the range while producing the values). A wrong `range` gives
/// wrong results but never panics.
pub fn percentiles_in_range<T: Sample>(
    values: &[T],
    q_percents: &[f64],
    range: ValueRange,
) -> Result<Vec<T>, StatsError> {
    if values.is_empty() {
        return Err(StatsError::Empty);
    }
    let indices = q_percents
        .iter()
        .map(|&q| virtual_index(values.len(), q))
        .collect::<Result<Vec<_>, _>>()?;
    let mut ranks: Vec<usize> = indices.iter().flat_map(|v| [v.prev, v.next]).collect();
    ranks.sort_unstable();
    ranks.dedup();
    let selected = select_ranks(values, &ranks, range, 0);
    let lookup = |rank: usize| -> Result<T, StatsError> {
        let pos = ranks.binary_search(&rank).map_err(|_| StatsError::Empty)?;
        selected.get(pos).copied().ok_or(StatsError::Empty)
    };
    indices
        .iter()
        .map(|v| Ok(T::lerp(lookup(v.prev)?, lookup(v.next)?, v.t)))
        .collect()
}

/// The range of the values; an error for empty input or a NaN.
pub fn value_range<T: Sample>(values: &[T]) -> Result<ValueRange, StatsError> {
    if values.is_empty() {
        return Err(StatsError::Empty);
    }
    let mut min = f64::INFINITY;
    let mut max = f64::NEG_INFINITY;
    let mut nan = false;
    for &v in values {
        let x = v.to_f64();
        nan |= x.is_nan();
        min = if x < min { x } else { min };
        max = if x > max { x } else { max };
    }
    if nan {
        let index = values.iter().position(|v| v.is_nan_value()).unwrap_or(0);
        return Err(StatsError::NaN { index });
    }
    Ok(ValueRange { min, max })
}

/// Number of histogram bins per level.
const BINS: usize = 1 << 14;
/// Below this many values, select directly.
const DIRECT_SELECT_MAX: usize = 4096;
/// Recursion depth after which we select directly (skewed or adversarial data).
const MAX_DEPTH: usize = 4;

/// The values of the given ranks (sorted, distinct, each `< values.len()`) in sorted order.
fn select_ranks<T: Sample>(
    values: &[T],
    ranks: &[usize],
    range: ValueRange,
    depth: usize,
) -> Vec<T> {
    let width = range.max - range.min;
    let inv_bin_width = BINS as f64 / width;
    if range.min == range.max {
        if let Some(&first) = values.first() {
            return vec![first; ranks.len()];
        }
    }
    if values.len() <= DIRECT_SELECT_MAX || depth >= MAX_DEPTH || !inv_bin_width.is_finite() {
        return select_direct(values, ranks);
    }
    // `(x - min) * c` is monotone non-decreasing in x under IEEE rounding, so bins are ordered.
    let bin_of = |x: T| -> usize {
        let b = (x.to_f64() - range.min) * inv_bin_width;
        (b as usize).min(BINS - 1)
    };
    let mut counts = vec![0usize; BINS];
    for &v in values {
        counts[bin_of(v)] += 1;
    }
    let targets = locate_bins(&counts, ranks);
    let mut slot_of_bin = vec![u32::MAX; BINS];
    let mut buckets: Vec<Vec<T>> = Vec::new();
    for target in &targets {
        if slot_of_bin[target.bin] == u32::MAX {
            slot_of_bin[target.bin] = buckets.len() as u32;
            buckets.push(Vec::with_capacity(counts[target.bin]));
        }
    }
    for &v in values {
        let slot = slot_of_bin[bin_of(v)];
        if let Some(bucket) = buckets.get_mut(slot as usize) {
            bucket.push(v);
        }
    }
    let mut out = Vec::with_capacity(ranks.len());
    for (slot, bucket) in buckets.iter().enumerate() {
        let local: Vec<usize> = targets
            .iter()
            .filter(|t| slot_of_bin[t.bin] as usize == slot)
            .map(|t| t.rank_in_bin)
            .collect();
        let sub_range = match value_range(bucket) {
            Ok(r) => r,
            Err(_) => continue,
        };
        out.extend(select_ranks(bucket, &local, sub_range, depth + 1));
    }
    out
}

/// A rank located in a histogram: its bin and its rank among the values of that bin.
struct BinTarget {
    bin: usize,
    rank_in_bin: usize,
}

/// Walks the cumulative counts once to find the bin of each sorted rank.
fn locate_bins(counts: &[usize], ranks: &[usize]) -> Vec<BinTarget> {
    let mut targets = Vec::with_capacity(ranks.len());
    let mut start = 0usize;
    let mut bin = 0usize;
    for &rank in ranks {
        while bin < counts.len() && start + counts[bin] <= rank {
            start += counts[bin];
            bin += 1;
        }
        targets.push(BinTarget {
            bin: bin.min(counts.len() - 1),
            rank_in_bin: rank - start,
        });
    }
    targets
}

/// Exact selection on a scratch copy: successive `select_nth_unstable` on shrinking tails.
fn select_direct<T: Sample>(values: &[T], ranks: &[usize]) -> Vec<T> {
    let mut scratch = values.to_vec();
    let mut out = Vec::with_capacity(ranks.len());
    let mut offset = 0usize;
    for &rank in ranks {
        let Some(tail) = scratch.get_mut(offset..) else {
            break;
        };
        if rank < offset || rank - offset >= tail.len() {
            break;
        }
        let (_, nth, _) = tail.select_nth_unstable_by(rank - offset, T::total_cmp_value);
        out.push(*nth);
        offset = rank;
    }
    out
}

/// The baseline: numpy's percentile by one exact selection per needed rank on a scratch copy.
/// Kept public as the reference for tests and benchmarks of [`percentiles`].
pub fn percentiles_by_selection<T: Sample>(
    values: &[T],
    q_percents: &[f64],
) -> Result<Vec<T>, StatsError> {
    value_range(values)?;
    q_percents
        .iter()
        .map(|&q| {
            let vi = virtual_index(values.len(), q)?;
            let got = select_direct(values, &[vi.prev, vi.next]);
            let (a, b) = match got.as_slice() {
                [a] => (*a, *a),
                [a, b, ..] => (*a, *b),
                [] => return Err(StatsError::Empty),
            };
            Ok(T::lerp(a, b, vi.t))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn sorted_reference(values: &[f64], q: f64) -> f64 {
        let mut s = values.to_vec();
        s.sort_by(f64::total_cmp);
        let vi = virtual_index(s.len(), q).unwrap();
        f64::lerp(s[vi.prev], s[vi.next], vi.t)
    }

    #[test]
    fn known_numpy_values() {
        // np.percentile([1, 2, 3, 4], [0, 25, 50, 90, 100]) = [1, 1.75, 2.5, 3.7, 4]
        let v = [4.0, 1.0, 3.0, 2.0];
        let got = percentiles(&v, &[0.0, 25.0, 50.0, 90.0, 100.0]).unwrap();
        assert_eq!(got, vec![1.0, 1.75, 2.5, 3.7, 4.0]);
        // np.percentile(np.float32([0.1, 0.7, 0.3]), 45.0) = np.float32(0.28)
        let f = [0.1f32, 0.7, 0.3];
        assert_eq!(percentile(&f, 45.0).unwrap(), 0.28f32);
    }

    #[test]
    fn lerp_uses_numpy_upper_branch() {
        // With t >= 0.5 numpy computes b - (b - a) * (1 - t).
        let (a, b, t) = (0.1f64, 0.7f64, 0.7f64);
        assert_eq!(f64::lerp(a, b, t), b - (b - a) * (1.0 - t));
        assert_eq!(f64::lerp(a, b, 0.2), a + (b - a) * 0.2);
    }

    #[test]
    fn errors() {
        assert_eq!(percentile::<f64>(&[], 50.0), Err(StatsError::Empty));
        assert_eq!(
            percentile(&[1.0, f64::NAN], 50.0),
            Err(StatsError::NaN { index: 1 })
        );
        assert!(matches!(
            percentile(&[1.0], 100.5),
            Err(StatsError::PercentileOutOfRange { .. })
        ));
        assert!(matches!(
            percentile(&[1.0], f64::NAN),
            Err(StatsError::PercentileOutOfRange { .. })
        ));
    }

    #[test]
    fn single_value_and_constant() {
        assert_eq!(percentile(&[3.5], 37.0).unwrap(), 3.5);
        let v = vec![2.0; 10_000];
        assert_eq!(percentiles(&v, &[0.0, 50.0, 100.0]).unwrap(), vec![2.0; 3]);
    }

    #[test]
    fn large_inputs_match_sorting() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let qs = [0.0, 2.5, 5.0, 45.0, 80.0, 97.5, 100.0, 33.3];
        for case in 0..6 {
            let n = 20_000 + 3_001 * case;
            let values: Vec<f64> = (0..n)
                .map(|_| match case {
                    // heavy outliers: most values fall in one histogram bin
                    0 => {
                        if rng.random::<f64>() < 0.001 {
                            1e9
                        } else {
                            rng.random::<f64>()
                        }
                    }
                    // many ties
                    1 => f64::from(rng.random_range(0..5u8)),
                    // tiny and huge magnitudes
                    2 => rng.random::<f64>().powi(40) * 1e300,
                    _ => rng.random::<f64>() * 10.0 - 5.0,
                })
                .collect();
            let got = percentiles(&values, &qs).unwrap();
            let base = percentiles_by_selection(&values, &qs).unwrap();
            for (i, &q) in qs.iter().enumerate() {
                let want = sorted_reference(&values, q);
                assert_eq!(got[i].to_bits(), want.to_bits(), "case {case} q {q}");
                assert_eq!(base[i].to_bits(), want.to_bits(), "case {case} q {q}");
            }
        }
    }

    #[test]
    fn infinite_values_are_ordered() {
        let mut v: Vec<f64> = (0..10_000).map(f64::from).collect();
        v.push(f64::INFINITY);
        v.push(f64::NEG_INFINITY);
        let got = percentiles(&v, &[50.0]).unwrap();
        assert_eq!(got[0], sorted_reference(&v, 50.0));
    }

    proptest! {
        #[test]
        fn matches_sorted_f32(values in proptest::collection::vec(-1e6f32..1e6, 1..6000), q in 0.0f64..=100.0) {
            let mut s = values.clone();
            s.sort_by(f32::total_cmp);
            let vi = virtual_index(s.len(), q).unwrap();
            let want = f32::lerp(s[vi.prev], s[vi.next], vi.t);
            prop_assert_eq!(percentile(&values, q).unwrap().to_bits(), want.to_bits());
        }

        #[test]
        fn lies_between_min_and_max(values in proptest::collection::vec(-1e3f64..1e3, 1..500), q in 0.0f64..=100.0) {
            let p = percentile(&values, q).unwrap();
            let r = value_range(&values).unwrap();
            prop_assert!(r.min <= p && p <= r.max);
        }
    }
}
