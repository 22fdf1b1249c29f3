//! Depth images in metres, NaN where a pixel has no valid measurement (the engine decodes
//! the `sensor_msgs/Image` encodings into this, `fpl_engine::sensor_decode`).

use super::ReconstructionError;

/// A depth image in metres, row-major; NaN marks pixels without a valid measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `width * height` depths along the optical axis (z, not ray length), metres.
    pub depth_m: Vec<f32>,
}

impl DepthImage {
    /// Builds an image, checking that `depth_m` has `width * height` values.
    pub fn new(width: u32, height: u32, depth_m: Vec<f32>) -> Result<Self, ReconstructionError> {
        let image = Self {
            width,
            height,
            depth_m,
        };
        image.check()?;
        Ok(image)
    }

    /// Checks the invariant of [`DepthImage::new`] (the fields are public).
    pub fn check(&self) -> Result<(), ReconstructionError> {
        let expected = usize::try_from(u64::from(self.width) * u64::from(self.height)).ok();
        if expected == Some(self.depth_m.len()) {
            Ok(())
        } else {
            Err(ReconstructionError::DepthLengthMismatch {
                got: self.depth_m.len(),
                width: self.width,
                height: self.height,
            })
        }
    }

    /// The depth at column `u`, row `v`; `None` outside the image.
    pub fn get(&self, u: u32, v: u32) -> Option<f32> {
        if u >= self.width || v >= self.height {
            return None;
        }
        let index = usize::try_from(u64::from(v) * u64::from(self.width) + u64::from(u)).ok()?;
        self.depth_m.get(index).copied()
    }

    /// Number of pixels with a valid (finite) depth.
    pub fn valid_count(&self) -> usize {
        self.depth_m.iter().filter(|d| d.is_finite()).count()
    }
}
