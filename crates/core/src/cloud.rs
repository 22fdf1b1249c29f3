//! The point cloud every reconstruction backend produces (method.md §1.1): points in the
//! reconstruction's reference frame (camera 0, OpenCV axes) with optional per-point confidences
//! (pi3's sigmoid of `conf`, VGGT's `world_points_conf`, or none for depth cameras).

use nalgebra::Point3;
use thiserror::Error;

/// Why a point cloud could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CloudError {
    /// The confidence array does not have one value per point.
    #[error("{confidences} confidences for {points} points")]
    LengthMismatch {
        /// Number of points.
        points: usize,
        /// Number of confidences.
        confidences: usize,
    },
}

/// 3D points with optional per-point confidences (higher = more reliable).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointCloud {
    /// The points, metres (or the reconstruction's units), in the reference frame.
    pub points: Vec<Point3<f64>>,
    /// One confidence per point, or `None` when the source has none.
    pub confidence: Option<Vec<f32>>,
}

/// A cloud after dropping non-finite points, with how many were dropped.
#[derive(Debug, Clone, PartialEq)]
pub struct FiniteCloud {
    /// The points whose coordinates (and confidence, if any) are all finite.
    pub cloud: PointCloud,
    /// How many points were dropped.
    pub dropped: usize,
}

impl PointCloud {
    /// Builds a cloud; `confidence`, when given, must have one value per point.
    pub fn new(points: Vec<Point3<f64>>, confidence: Option<Vec<f32>>) -> Result<Self, CloudError> {
        let cloud = Self { points, confidence };
        cloud.check()?;
        Ok(cloud)
    }

    /// Checks the invariant of [`PointCloud::new`] (the fields are public).
    pub fn check(&self) -> Result<(), CloudError> {
        match &self.confidence {
            Some(c) if c.len() != self.points.len() => Err(CloudError::LengthMismatch {
                points: self.points.len(),
                confidences: c.len(),
            }),
            _ => Ok(()),
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// True when point `i` and its confidence (if any) are finite.
    fn is_finite_at(&self, i: usize) -> bool {
        let point_ok = self
            .points
            .get(i)
            .is_some_and(|p| p.iter().all(|c| c.is_finite()));
        let conf_ok = match &self.confidence {
            Some(c) => c.get(i).is_some_and(|v| v.is_finite()),
            None => true,
        };
        point_ok && conf_ok
    }

    /// Number of points with a non-finite coordinate or confidence.
    pub fn count_non_finite(&self) -> usize {
        (0..self.len()).filter(|&i| !self.is_finite_at(i)).count()
    }

    /// A copy without the points that have a non-finite coordinate or confidence.
    pub fn without_non_finite(&self) -> Result<FiniteCloud, CloudError> {
        self.check()?;
        let keep: Vec<usize> = (0..self.len()).filter(|&i| self.is_finite_at(i)).collect();
        let points = keep
            .iter()
            .filter_map(|&i| self.points.get(i).copied())
            .collect();
        let confidence = self
            .confidence
            .as_ref()
            .map(|c| keep.iter().filter_map(|&i| c.get(i).copied()).collect());
        Ok(FiniteCloud {
            cloud: Self { points, confidence },
            dropped: self.len() - keep.len(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_length_mismatch() {
        let err = PointCloud::new(vec![Point3::origin(); 3], Some(vec![0.5; 2])).unwrap_err();
        assert_eq!(
            err,
            CloudError::LengthMismatch {
                points: 3,
                confidences: 2
            }
        );
        assert!(PointCloud::new(vec![Point3::origin(); 3], None).is_ok());
    }

    #[test]
    fn drops_non_finite_points_and_confidences() {
        let points = vec![
            Point3::new(1.0, 2.0, 3.0),
            Point3::new(f64::NAN, 0.0, 0.0),
            Point3::new(0.0, f64::INFINITY, 0.0),
            Point3::new(4.0, 5.0, 6.0),
            Point3::new(7.0, 8.0, 9.0),
        ];
        let conf = vec![0.1, 0.2, 0.3, f32::NAN, 0.5];
        let cloud = PointCloud::new(points, Some(conf)).unwrap();
        assert_eq!(cloud.count_non_finite(), 3);
        let finite = cloud.without_non_finite().unwrap();
        assert_eq!(finite.dropped, 3);
        assert_eq!(
            finite.cloud.points,
            vec![Point3::new(1.0, 2.0, 3.0), Point3::new(7.0, 8.0, 9.0)]
        );
        assert_eq!(finite.cloud.confidence, Some(vec![0.1, 0.5]));
    }
}
