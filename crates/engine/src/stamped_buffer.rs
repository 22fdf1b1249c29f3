//! A bounded, stamp-ordered buffer for the engine's side streams (IMU samples, ground-truth
//! poses): kept for a time window back from the newest stamp and capped in length, so a long
//! run holds bounded memory (STYLE: bounded memory everywhere). Out-of-order samples are
//! inserted in place; a sample at an existing stamp replaces it.

use std::collections::BTreeMap;

/// Samples by stamp, pruned by age and count.
#[derive(Debug, Clone)]
pub struct StampedBuffer<T> {
    samples: BTreeMap<i64, T>,
    window_ns: i64,
    max_len: usize,
}

impl<T> StampedBuffer<T> {
    /// Keeps samples up to `window_ns` older than the newest, at most `max_len` (>= 1).
    pub fn new(window_ns: i64, max_len: usize) -> Self {
        Self {
            samples: BTreeMap::new(),
            window_ns: window_ns.max(0),
            max_len: max_len.max(1),
        }
    }

    /// Forgets every sample.
    pub fn clear(&mut self) {
        self.samples.clear();
    }

    /// Inserts a sample and prunes.
    pub fn insert(&mut self, stamp_ns: i64, sample: T) {
        self.samples.insert(stamp_ns, sample);
        self.prune();
    }

    fn prune(&mut self) {
        if let Some(newest) = self.samples.keys().next_back().copied() {
            let oldest_kept = newest.saturating_sub(self.window_ns);
            self.samples = self.samples.split_off(&oldest_kept);
        }
        while self.samples.len() > self.max_len {
            self.samples.pop_first();
        }
    }

    /// Number of samples held.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether the buffer is empty.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The samples with stamps in `[from_ns, to_ns]`, in stamp order.
    pub fn range(&self, from_ns: i64, to_ns: i64) -> impl Iterator<Item = (i64, &T)> {
        let (from_ns, to_ns) = (from_ns.min(to_ns), from_ns.max(to_ns));
        self.samples.range(from_ns..=to_ns).map(|(k, v)| (*k, v))
    }

    /// The sample nearest to `stamp_ns` within `tolerance_ns`, if any (ties: the earlier).
    pub fn nearest(&self, stamp_ns: i64, tolerance_ns: i64) -> Option<(i64, &T)> {
        let from = stamp_ns.saturating_sub(tolerance_ns);
        let to = stamp_ns.saturating_add(tolerance_ns);
        self.range(from, to)
            .min_by_key(|(k, _)| (k.abs_diff(stamp_ns), *k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prunes_by_age_and_count() {
        let mut b = StampedBuffer::new(100, 5);
        for t in [0, 50, 120, 130] {
            b.insert(t, t);
        }
        // 0 is more than 100 older than 130.
        assert_eq!(
            b.range(i64::MIN, i64::MAX)
                .map(|(k, _)| k)
                .collect::<Vec<_>>(),
            vec![50, 120, 130]
        );
        for t in 131..140 {
            b.insert(t, t);
        }
        assert_eq!(b.len(), 5);
        assert_eq!(b.range(0, 1000).next().map(|(k, _)| k), Some(135));
    }

    #[test]
    fn nearest_within_tolerance() {
        let mut b = StampedBuffer::new(1_000, 100);
        for t in [10, 20, 40] {
            b.insert(t, t * 2);
        }
        assert_eq!(b.nearest(24, 5), Some((20, &40)));
        assert_eq!(b.nearest(30, 10), Some((20, &40)));
        assert_eq!(b.nearest(30, 9), None);
        assert!(!b.is_empty());
    }
}
