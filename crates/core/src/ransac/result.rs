//! What a RANSAC run returns (the `{ model, inliers, iterations, score }` of STYLE.md).

/// The outcome of one RANSAC run.
#[derive(Debug, Clone, PartialEq)]
pub struct RansacResult<M> {
    /// The best model after refinement; `None` when no sample gave a model with at least a
    /// minimal sample of inliers (degenerate input, too few data or no consensus).
    pub model: Option<M>,
    /// Inlier mask, one entry per input datum (all false without a model).
    pub inliers: Vec<bool>,
    /// Number of minimal samples drawn.
    pub iterations: usize,
    /// MSAC score of the model: `sum over inliers of (1 - (r / threshold)^2)`, a soft inlier
    /// count in `[0, inlier_count]` (higher is better; 0 without a model).
    pub score: f64,
}

impl<M> RansacResult<M> {
    /// A result without a model for `len` data after `iterations` samples.
    pub fn empty(len: usize, iterations: usize) -> Self {
        Self {
            model: None,
            inliers: vec![false; len],
            iterations,
            score: 0.0,
        }
    }

    /// Number of inliers.
    pub fn inlier_count(&self) -> usize {
        self.inliers.iter().filter(|&&inlier| inlier).count()
    }

    /// Indices of the inliers, ascending.
    pub fn inlier_indices(&self) -> Vec<usize> {
        self.inliers
            .iter()
            .enumerate()
            .filter_map(|(i, &inlier)| inlier.then_some(i))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_lists_inliers() {
        let result = RansacResult {
            model: Some(1u8),
            inliers: vec![true, false, true, true],
            iterations: 3,
            score: 2.5,
        };
        assert_eq!(result.inlier_count(), 3);
        assert_eq!(result.inlier_indices(), vec![0, 2, 3]);
        let empty = RansacResult::<u8>::empty(2, 5);
        assert_eq!(empty.inlier_count(), 0);
        assert_eq!(empty.iterations, 5);
        assert!(empty.model.is_none());
    }
}
