//! Dense feature maps: a grid of descriptors, row-major with channels last (method.md §1.5).
//!
//! The encoder's `x_norm_patchtokens` of shape (1, 1024, 768) is a 32 x 32 grid of
//! 768-channel tokens in row-major order: token `i` is at row `i / 32`, column `i % 32`.

use super::CorrespondenceError;
use super::grid_sample::l2_normalize;

/// A `rows x cols` grid of `channels`-dimensional f32 descriptors, row-major, channels last:
/// the descriptor of cell `(row, col)` is `data[(row * cols + col) * channels..][..channels]`.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureMap {
    /// Rows of the grid (image height in patches).
    pub rows: usize,
    /// Columns of the grid (image width in patches).
    pub cols: usize,
    /// Channels per cell.
    pub channels: usize,
    /// `rows * cols * channels` values.
    pub data: Vec<f32>,
}

impl FeatureMap {
    /// Builds and validates a feature map.
    pub fn new(
        rows: usize,
        cols: usize,
        channels: usize,
        data: Vec<f32>,
    ) -> Result<Self, CorrespondenceError> {
        let map = Self {
            rows,
            cols,
            channels,
            data,
        };
        map.validate()?;
        Ok(map)
    }

    /// A square grid from `num_tokens` patch tokens of `channels` values each
    /// (`(1, num_tokens, channels)` flattened), `num_tokens` a perfect square.
    pub fn from_patch_tokens(
        tokens: Vec<f32>,
        num_tokens: usize,
        channels: usize,
    ) -> Result<Self, CorrespondenceError> {
        let side = num_tokens.isqrt();
        if side * side != num_tokens {
            return Err(CorrespondenceError::FeatureShape {
                rows: num_tokens,
                cols: 1,
                channels,
                len: tokens.len(),
            });
        }
        Self::new(side, side, channels, tokens)
    }

    /// Checks that no dimension is 0, the buffer has the declared size and every value is
    /// finite.
    pub fn validate(&self) -> Result<(), CorrespondenceError> {
        let expected = self
            .rows
            .checked_mul(self.cols)
            .and_then(|n| n.checked_mul(self.channels));
        if self.rows == 0
            || self.cols == 0
            || self.channels == 0
            || expected != Some(self.data.len())
        {
            return Err(CorrespondenceError::FeatureShape {
                rows: self.rows,
                cols: self.cols,
                channels: self.channels,
                len: self.data.len(),
            });
        }
        match self.data.iter().position(|v| !v.is_finite()) {
            Some(index) => Err(CorrespondenceError::NonFiniteFeature { index }),
            None => Ok(()),
        }
    }

    /// Number of cells, `rows * cols`.
    pub fn len(&self) -> usize {
        self.rows * self.cols
    }

    /// True when the grid has no cell.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The descriptor of one cell, `None` outside the grid.
    pub fn cell(&self, row: usize, col: usize) -> Option<&[f32]> {
        if row >= self.rows || col >= self.cols {
            return None;
        }
        let start = (row * self.cols + col) * self.channels;
        self.data.get(start..start + self.channels)
    }

    /// A copy with every cell's descriptor L2-normalised (PyTorch `F.normalize`, eps 1e-12).
    pub fn l2_normalized(&self) -> Self {
        let mut out = self.clone();
        for cell in out.data.chunks_exact_mut(self.channels.max(1)) {
            l2_normalize(cell);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_row_major_channels_last() {
        let data: Vec<f32> = (0..2 * 3 * 2).map(|i| i as f32).collect();
        let map = FeatureMap::new(2, 3, 2, data).unwrap();
        assert_eq!(map.cell(0, 0), Some(&[0.0, 1.0][..]));
        assert_eq!(map.cell(0, 2), Some(&[4.0, 5.0][..]));
        assert_eq!(map.cell(1, 0), Some(&[6.0, 7.0][..]));
        assert_eq!(map.cell(2, 0), None);
        assert_eq!(map.cell(0, 3), None);
        assert_eq!(map.len(), 6);
    }

    #[test]
    fn patch_tokens_make_a_square_grid() {
        let map = FeatureMap::from_patch_tokens(vec![0.5; 16 * 3], 16, 3).unwrap();
        assert_eq!((map.rows, map.cols, map.channels), (4, 4, 3));
        assert!(FeatureMap::from_patch_tokens(vec![0.5; 15 * 3], 15, 3).is_err());
    }

    #[test]
    fn bad_shapes_and_values_are_rejected() {
        assert!(matches!(
            FeatureMap::new(2, 2, 3, vec![0.0; 11]),
            Err(CorrespondenceError::FeatureShape { len: 11, .. })
        ));
        assert!(FeatureMap::new(0, 2, 3, vec![]).is_err());
        assert!(FeatureMap::new(usize::MAX, 2, 3, vec![]).is_err());
        let mut data = vec![1.0; 12];
        data[7] = f32::NAN;
        assert_eq!(
            FeatureMap::new(2, 2, 3, data),
            Err(CorrespondenceError::NonFiniteFeature { index: 7 })
        );
    }

    #[test]
    fn normalisation_gives_unit_cells_and_keeps_zeros() {
        let map = FeatureMap::new(1, 2, 2, vec![3.0, 4.0, 0.0, 0.0]).unwrap();
        let n = map.l2_normalized();
        assert!((n.data[0] - 0.6).abs() < 1e-7 && (n.data[1] - 0.8).abs() < 1e-7);
        assert_eq!(&n.data[2..], &[0.0, 0.0]);
    }
}
