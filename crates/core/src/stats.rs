//! Exact numpy-compatible percentiles (numpy's default method "linear", Hyndman & Fan type 7).
//!
//! The density-map filters of method.md §1.3 are thresholds at percentiles of millions of values;
//! for the density map to match the authors' numpy pipeline pixel for pixel, the thresholds
//! must match numpy bit for bit. numpy 2.x (`numpy/lib/_function_base_impl.py`) computes
//! - `q = q / 100`, virtual index `vi = (n - 1) * q` in f64;
//! - `prev = floor(vi)`, `next = prev + 1`, both clamped to the last element when
//!   `vi >= n - 1`; `t = vi - prev`;
//! - `_lerp(a, b, t)`: `a + (b - a) * t`, replaced by `b - (b - a) * (1 - t)` when `t >= 0.5`,
//!   in the dtype of the data when `q` is a Python float (f32 data: `t` and `1 - t` are rounded
//!   to f32 and the arithmetic is f32).
//!
//! Order statistics are found without sorting (Floyd & Rivest 1975): a sorted regular sample
//! brackets the needed ranks, one pass over the data counts the values below each bracket and
//! gathers the few inside, and exact selection runs on those. One pass for all the percentiles
//! of an array instead of one selection on a full copy per rank, and exact in every case.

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
    /// Negative infinity.
    const LOWEST: Self;
    /// Positive infinity.
    const HIGHEST: Self;
    /// The value as f64 (exact).
    fn to_f64(self) -> f64;
    /// numpy's `_lerp(a, b, t)` in the precision of `Self` (see the module documentation).
    fn lerp(a: Self, b: Self, t: f64) -> Self;
    /// True for NaN.
    fn is_nan_value(self) -> bool;
    /// An unsigned key in the IEEE total order of `total_cmp` (for branch-light range tests).
    fn order_key(self) -> u64;
    /// IEEE total order, used for the exact final selection.
    fn total_cmp_value(&self, other: &Self) -> std::cmp::Ordering;
}

mod private {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

impl Sample for f64 {
    const LOWEST: f64 = f64::NEG_INFINITY;
    const HIGHEST: f64 = f64::INFINITY;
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
    #[inline(always)]
    fn order_key(self) -> u64 {
        let bits = self.to_bits();
        // Negative values: flip every bit; others: set the sign bit (as `total_cmp` orders).
        bits ^ ((((bits as i64) >> 63) as u64) | (1 << 63))
    }
    fn total_cmp_value(&self, other: &Self) -> std::cmp::Ordering {
        self.total_cmp(other)
    }
}

impl Sample for f32 {
    const LOWEST: f32 = f32::NEG_INFINITY;
    const HIGHEST: f32 = f32::INFINITY;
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
    #[inline(always)]
    fn order_key(self) -> u64 {
        let bits = self.to_bits();
        u64::from(bits ^ ((((bits as i32) >> 31) as u32) | (1 << 31)))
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
    if let Some(index) = values.iter().position(|v| v.is_nan_value()) {
        return Err(StatsError::NaN { index });
    }
    percentiles_without_nan(values, q_percents)
}

/// Like [`percentiles`] for callers that know no value is NaN (pipelines whose values come
/// from finite inputs), saving one pass. A NaN gives an unspecified value, never a panic.
pub fn percentiles_without_nan<T: Sample>(
    values: &[T],
    q_percents: &[f64],
) -> Result<Vec<T>, StatsError> {
    percentiles_selected_by(values.len(), q_percents, |ranks| {
        select_ranks(values, ranks)
    })
}

/// The percentiles of `n` values whose order statistics come from `select` (given the sorted,
/// distinct ranks needed, it returns their values in the same order).
fn percentiles_selected_by<T: Sample>(
    n: usize,
    q_percents: &[f64],
    select: impl FnOnce(&[usize]) -> Vec<T>,
) -> Result<Vec<T>, StatsError> {
    if n == 0 {
        return Err(StatsError::Empty);
    }
    let indices = q_percents
        .iter()
        .map(|&q| virtual_index(n, q))
        .collect::<Result<Vec<_>, _>>()?;
    let mut ranks: Vec<usize> = indices.iter().flat_map(|v| [v.prev, v.next]).collect();
    ranks.sort_unstable();
    ranks.dedup();
    let selected = select(&ranks);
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

/// Below this many values, select directly.
const DIRECT_SELECT_MAX: usize = 16_384;
/// Size of the regular sample that brackets the wanted ranks.
const SAMPLE_SIZE: usize = 8_192;
/// Values handled per block by the gather of [`select_ranks`] (stays in L1).
const GATHER_BLOCK: usize = 1024;

/// The values of the given ranks (sorted, distinct, each `< values.len()`) in sorted order.
///
/// Floyd & Rivest (1975) style: a regular sample brackets each rank by sample values a few
/// standard deviations around its expected position ([`RankBrackets`]), one pass counts the
/// values below each bracket and gathers those inside, and the ranks are selected exactly
/// among the gathered values. A bracket that misses its rank (rare, e.g. on adversarial
/// orderings) falls back to exact selection on the whole input, so the result is always exact.
fn select_ranks<T: Sample>(values: &[T], ranks: &[usize]) -> Vec<T> {
    let n = values.len();
    if n <= DIRECT_SELECT_MAX {
        return select_direct(values, ranks);
    }
    let stride = (n / SAMPLE_SIZE).max(1);
    let mut sample: Vec<T> = values.iter().step_by(stride).copied().collect();
    let fractions: Vec<f64> = ranks.iter().map(|&r| r as f64 / (n - 1) as f64).collect();
    let mut brackets = RankBrackets::from_sample(&mut sample, &fractions);
    for block in values.chunks(GATHER_BLOCK) {
        brackets.observe_block(block);
    }
    brackets
        .select(ranks)
        .unwrap_or_else(|| select_direct(values, ranks))
}

/// One value interval of [`RankBrackets`], as order keys, with what was seen of it.
#[derive(Debug, Clone)]
struct Bracket<T> {
    key_lo: u64,
    span: u64,
    below: usize,
    inside: Vec<T>,
}

impl<T: Sample> Bracket<T> {
    /// Counts the values of `block` below the bracket and keeps those inside. The counters
    /// live in registers; one unsigned comparison of order keys tests the bracket, so the
    /// only branch is the rarely taken push (brackets hold a few percent of the values).
    #[inline(always)]
    fn observe_block(&mut self, block: &[T]) {
        let (key_lo, span) = (self.key_lo, self.span);
        let mut below = 0usize;
        for &v in block {
            let key = v.order_key();
            below += usize::from(key < key_lo);
            if key.wrapping_sub(key_lo) <= span {
                self.inside.push(v);
            }
        }
        self.below += below;
    }
}

/// Value brackets expected to hold given order statistics of a set of values streamed past
/// them once, block by block.
///
/// Built from a regular sample of the values and the wanted rank fractions `rank / (n - 1)`;
/// each value seen is counted if below a bracket and kept if inside it. [`Self::select`] then
/// finds the exact order statistics among the kept values, or says that a bracket missed
/// (the caller then selects on the full values): exact in every case.
#[derive(Debug, Clone)]
struct RankBrackets<T> {
    brackets: Vec<Bracket<T>>,
}

impl<T: Sample> RankBrackets<T> {
    /// Brackets for the rank fractions (ascending, in `[0, 1]`) from a regular sample of the
    /// values (reordered). An empty sample gives one bracket holding everything.
    fn from_sample(sample: &mut [T], fractions: &[f64]) -> Self {
        let m = sample.len();
        // The sample positions bounding each bracket (`None`: unbounded on that side).
        let ends: Vec<(Option<usize>, Option<usize>)> = fractions
            .iter()
            .map(|&f| {
                let centre = f * m.saturating_sub(1) as f64;
                let spread = 3.5 * (m as f64 * f * (1.0 - f)).max(0.0).sqrt() + 6.0;
                let lo_i = (centre - spread).floor();
                let hi_i = (centre + spread).ceil();
                (
                    (lo_i >= 0.0).then_some(lo_i as usize),
                    (hi_i < m as f64).then_some(hi_i as usize),
                )
            })
            .collect();
        // Only those order statistics of the sample are needed: select them, do not sort.
        let mut positions: Vec<usize> = ends.iter().flat_map(|&(a, b)| [a, b]).flatten().collect();
        positions.sort_unstable();
        positions.dedup();
        let picked = select_in_place(sample, &positions);
        let key_at = |i: Option<usize>, unbounded: u64| -> u64 {
            i.and_then(|i| positions.binary_search(&i).ok())
                .and_then(|pos| picked.get(pos))
                .map_or(unbounded, |v| v.order_key())
        };
        let mut intervals: Vec<(u64, u64)> = Vec::new();
        for &(lo_i, hi_i) in &ends {
            let (lo, hi) = (key_at(lo_i, 0), key_at(hi_i, u64::MAX));
            match intervals.last_mut() {
                // Merge with the previous bracket when they overlap.
                Some(prev) if lo <= prev.1 => *prev = (prev.0.min(lo), prev.1.max(hi)),
                _ => intervals.push((lo, hi)),
            }
        }
        if intervals.is_empty() {
            intervals.push((0, u64::MAX));
        }
        Self {
            brackets: intervals
                .into_iter()
                .map(|(lo, hi)| Bracket {
                    key_lo: lo,
                    span: hi.wrapping_sub(lo),
                    below: 0,
                    inside: Vec::new(),
                })
                .collect(),
        }
    }

    /// Sees every value of `block` (bracket by bracket, so the block is best kept small
    /// enough to stay in L1, e.g. the values just produced by a pipeline stage).
    fn observe_block(&mut self, block: &[T]) {
        for b in &mut self.brackets {
            b.observe_block(block);
        }
    }

    /// The values of `ranks` (sorted, distinct, counted among the kept values seen) in
    /// order, or `None` when some rank fell outside every bracket.
    fn select(&mut self, ranks: &[usize]) -> Option<Vec<T>> {
        let mut out = Vec::with_capacity(ranks.len());
        let mut rest = ranks;
        for b in &mut self.brackets {
            let end = b.below + b.inside.len();
            let split = rest.iter().position(|&r| r >= end).unwrap_or(rest.len());
            let (mine, later) = rest.split_at(split);
            rest = later;
            if mine.is_empty() {
                continue;
            }
            let local: Vec<usize> = mine
                .iter()
                .map(|&r| r.checked_sub(b.below))
                .collect::<Option<_>>()?;
            let got = select_in_place(&mut b.inside, &local);
            if got.len() != local.len() {
                return None;
            }
            out.extend(got);
        }
        rest.is_empty().then_some(out)
    }
}

/// Exact selection on a scratch copy: successive `select_nth_unstable` on shrinking tails.
fn select_direct<T: Sample>(values: &[T], ranks: &[usize]) -> Vec<T> {
    select_in_place(&mut values.to_vec(), ranks)
}

/// The values of `ranks` (sorted) among `scratch`, which is reordered.
fn select_in_place<T: Sample>(scratch: &mut [T], ranks: &[usize]) -> Vec<T> {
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

/// A value interval `[lo, hi]` (inclusive, in the order of `<`) expected to hold the order
/// statistics of values at one rank fraction `rank / (n - 1)`, chosen from a regular sample
/// of those values (Floyd & Rivest). Streaming passes count the values below it and keep
/// those inside ([`WindowTally`]); [`percentile_in_window`] then selects among the few kept.
///
/// With `below = {v < lo}` and `inside = {lo <= v <= hi}` the values below, inside and above
/// are ordered in the IEEE total order too (`-0.0` and `0.0` land on the same side of every
/// bound), so the rank of a value inside is `below` plus its rank among the kept values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RankWindow<T> {
    /// Smallest value of the window (`-inf`: unbounded).
    pub lo: T,
    /// Largest value of the window (`+inf`: unbounded).
    pub hi: T,
}

/// Standard deviations of a sample rank that a [`RankWindow`] spans on each side.
const WINDOW_SIGMAS: f64 = 4.0;
/// Sample positions added on each side of a [`RankWindow`] (ties, tiny samples).
const WINDOW_SLACK: f64 = 8.0;

impl<T: Sample> RankWindow<T> {
    /// The window holding every value.
    pub const ALL: Self = Self {
        lo: T::LOWEST,
        hi: T::HIGHEST,
    };

    /// The window for rank fraction `fraction` (in `[0, 1]`) from a regular sample of the
    /// values (reordered; no NaN): the sample values a few standard deviations of the sample
    /// rank on either side of `fraction * (m - 1)`. An empty sample gives [`Self::ALL`].
    pub fn from_sample(sample: &mut [T], fraction: f64) -> Self {
        let m = sample.len();
        if m == 0 {
            return Self::ALL;
        }
        let f = fraction.clamp(0.0, 1.0);
        let centre = f * (m - 1) as f64;
        let spread = WINDOW_SIGMAS * (m as f64 * f * (1.0 - f)).sqrt() + WINDOW_SLACK;
        let lo_i = (centre - spread).floor();
        let hi_i = (centre + spread).ceil();
        let lo_i = (lo_i >= 0.0).then_some(lo_i as usize);
        let hi_i = (hi_i < m as f64).then_some(hi_i as usize);
        let positions: Vec<usize> = [lo_i, hi_i].into_iter().flatten().collect();
        let picked = select_in_place(sample, &positions);
        let mut picked = picked.into_iter();
        let lo = match lo_i {
            Some(_) => picked.next().unwrap_or(T::LOWEST),
            None => T::LOWEST,
        };
        let hi = match hi_i {
            Some(_) => picked.next().unwrap_or(T::HIGHEST),
            None => T::HIGHEST,
        };
        Self { lo, hi }
    }

    /// True when `v` lies in the window.
    #[inline(always)]
    pub fn contains(&self, v: T) -> bool {
        (self.lo <= v) & (v <= self.hi)
    }

    /// True when `v` lies below the window.
    #[inline(always)]
    pub fn is_below(&self, v: T) -> bool {
        v < self.lo
    }

    /// What a pass over `values` sees of the window (one vectorisable pass, no NaN).
    pub fn tally(&self, values: &[T]) -> WindowTally<T> {
        let mut tally = WindowTally::default();
        for block in values.chunks(GATHER_BLOCK) {
            tally.below += block
                .iter()
                .fold(0usize, |n, &v| n + usize::from(self.is_below(v)));
            tally
                .inside
                .extend(block.iter().copied().filter(|&v| self.contains(v)));
        }
        tally
    }
}

/// What a pass saw of one [`RankWindow`]: how many values fell below it and the values inside
/// (in any order). Tallies of disjoint parts of the values add up with [`Self::merge`].
#[derive(Debug, Clone, PartialEq)]
pub struct WindowTally<T> {
    /// Number of values below the window.
    pub below: usize,
    /// The values inside the window.
    pub inside: Vec<T>,
}

impl<T> Default for WindowTally<T> {
    fn default() -> Self {
        Self {
            below: 0,
            inside: Vec::new(),
        }
    }
}

impl<T: Sample> WindowTally<T> {
    /// Adds the tally of another part of the values.
    pub fn merge(&mut self, other: &Self) {
        self.below += other.below;
        self.inside.extend_from_slice(&other.inside);
    }

    /// Forgets what was seen (keeps the memory).
    pub fn clear(&mut self) {
        self.below = 0;
        self.inside.clear();
    }
}

/// `np.percentile(values, q_percent)` of `n` values (no NaN), exactly, from the tally of a
/// window over all of them; `Ok(None)` when the ranks needed are not inside the window (the
/// caller then computes it another way). Reorders `tally.inside`.
pub fn percentile_in_window<T: Sample>(
    n: usize,
    q_percent: f64,
    tally: &mut WindowTally<T>,
) -> Result<Option<T>, StatsError> {
    if n == 0 {
        return Err(StatsError::Empty);
    }
    let vi = virtual_index(n, q_percent)?;
    let (Some(prev), Some(next)) = (
        vi.prev.checked_sub(tally.below),
        vi.next.checked_sub(tally.below),
    ) else {
        return Ok(None);
    };
    if next >= tally.inside.len() {
        return Ok(None);
    }
    let ranks: &[usize] = if prev == next { &[prev] } else { &[prev, next] };
    let got = select_in_place(&mut tally.inside, ranks);
    Ok(match got.as_slice() {
        [a] => Some(T::lerp(*a, *a, vi.t)),
        [a, b] => Some(T::lerp(*a, *b, vi.t)),
        _ => None,
    })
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
    fn sorted_periodic_and_tied_orders_match_sorting() {
        let n = 50_000usize;
        let qs = [0.0, 2.5, 45.0, 50.0, 97.5, 100.0];
        let orders: Vec<Vec<f64>> = vec![
            (0..n).map(|i| i as f64).collect(),
            (0..n).rev().map(|i| i as f64 * 1e-3).collect(),
            // period equal to the sample stride: a strided sample sees one value only.
            (0..n)
                .map(|i| ((i % (n / 8192)) as f64) * 7.0 + (i as f64) * 1e-9)
                .collect(),
            (0..n)
                .map(|i| if i % 3 == 0 { -0.0 } else { 1.0 })
                .collect(),
        ];
        for (k, values) in orders.iter().enumerate() {
            let got = percentiles(values, &qs).unwrap();
            for (i, &q) in qs.iter().enumerate() {
                assert_eq!(got[i], sorted_reference(values, q), "order {k} q {q}");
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

    /// The percentiles of the density filters through [`RankWindow`]s from a strided
    /// sample, as the density passes use them.
    fn windowed<T: Sample>(values: &[T], q: f64, sample_size: usize) -> Option<T> {
        let stride = (values.len() / sample_size).max(1);
        let mut sample: Vec<T> = values.iter().step_by(stride).copied().collect();
        let window = RankWindow::from_sample(&mut sample, q / 100.0);
        let mut tally = WindowTally::default();
        // Tallies of parts add up: tally two halves and merge.
        let (a, b) = values.split_at(values.len() / 2);
        tally.merge(&window.tally(a));
        tally.merge(&window.tally(b));
        percentile_in_window(values.len(), q, &mut tally).unwrap()
    }

    fn sorted_reference_f32(values: &[f32], q: f64) -> f32 {
        let mut s = values.to_vec();
        s.sort_by(f32::total_cmp);
        let vi = virtual_index(s.len(), q).unwrap();
        f32::lerp(s[vi.prev], s[vi.next], vi.t)
    }

    #[test]
    fn windowed_percentiles_match_sorting() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let qs = [45.0, 5.0, 80.0, 2.5, 97.5, 0.0, 100.0];
        for n in [1usize, 2, 3, 17, 1_000, 40_000, 300_000] {
            for kind in 0..3 {
                let values: Vec<f64> = (0..n)
                    .map(|_| match kind {
                        // many ties
                        0 => f64::from(rng.random_range(0..7u8)) * 0.5 - 1.0,
                        // signed zeros among ties
                        1 => [-0.0, 0.0, 1.0][rng.random_range(0..3usize)],
                        _ => rng.random::<f64>() * 10.0 - 5.0,
                    })
                    .collect();
                let conf: Vec<f32> = values.iter().map(|&v| v as f32 * 0.1).collect();
                for &q in &qs {
                    for sample_size in [16, 32_768] {
                        let got = windowed(&values, q, sample_size);
                        let want = sorted_reference(&values, q);
                        assert_eq!(
                            got.map(f64::to_bits),
                            Some(want.to_bits()),
                            "n {n} kind {kind} q {q}"
                        );
                        let got = windowed(&conf, q, sample_size);
                        let want = sorted_reference_f32(&conf, q);
                        assert_eq!(
                            got.map(f32::to_bits),
                            Some(want.to_bits()),
                            "f32 n {n} kind {kind} q {q}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn window_that_misses_its_ranks_says_so() {
        let values: Vec<f64> = (0..10_000).map(f64::from).collect();
        for window in [
            RankWindow {
                lo: 9_000.0,
                hi: 9_500.0,
            },
            RankWindow {
                lo: 0.0,
                hi: 4_499.0,
            },
            RankWindow { lo: -5.0, hi: -1.0 },
        ] {
            let mut tally = window.tally(&values);
            assert_eq!(
                percentile_in_window(values.len(), 45.0, &mut tally),
                Ok(None)
            );
        }
        let mut tally = RankWindow::ALL.tally(&values);
        let got = percentile_in_window(values.len(), 45.0, &mut tally).unwrap();
        assert_eq!(got, Some(sorted_reference(&values, 45.0)));
        let mut empty = WindowTally::<f64>::default();
        assert_eq!(
            percentile_in_window(0, 45.0, &mut empty),
            Err(StatsError::Empty)
        );
    }

    #[test]
    fn window_from_sample_brackets_its_fraction() {
        let mut sample: Vec<f64> = (0..1_000).rev().map(f64::from).collect();
        let w = RankWindow::from_sample(&mut sample, 0.5);
        assert!(w.lo < 499.5 && 499.5 < w.hi && w.hi - w.lo < 200.0, "{w:?}");
        assert_eq!(
            RankWindow::<f64>::from_sample(&mut [], 0.5),
            RankWindow::ALL
        );
        let w = RankWindow::from_sample(&mut [3.0f32], 0.0);
        assert_eq!((w.lo, w.hi), (f32::NEG_INFINITY, f32::INFINITY));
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
