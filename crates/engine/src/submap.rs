//! The accumulated submap of robot mode: the clouds of the last chunks, merged in the odom
//! frame (odometry chains them), as one [`GroundScene`] that the alignment stage matches like
//! a chunk. A submap spans several rooms and tens of metres, so it pins down a place that one
//! chunk fits loosely: localization over time refines its fix on it (a windowed match around
//! the fix), and never counts it as evidence (its views are already counted by their chunks).
//!
//! The submap's ground frame is odom's (REP-105: z up, so gravity is -z); chunks keep at most
//! [`POINTS_PER_CHUNK`] points (an even stride through the chunk's cloud).

use super::alignment::GroundScene;
use super::rejection::ChunkRejection;
use fpl_core::cloud::PointCloud;
use fpl_core::density::DensityParams;
use fpl_core::frames::rigid::Rigid3;
use fpl_core::ground_frame::GroundFrame;
use fpl_reconstruction::Reconstruction;
use nalgebra::Vector3;
use std::collections::VecDeque;

/// Most points a chunk keeps in the submap.
pub const POINTS_PER_CHUNK: usize = 40_000;

/// One chunk's share of the submap.
#[derive(Debug, Clone, PartialEq)]
pub struct SubmapChunk {
    /// Its points in odom (without confidences).
    pub cloud: PointCloud,
    /// Its views' cameras in odom.
    pub odom_from_cameras: Vec<Rigid3>,
    /// Its views' stamps.
    pub stamps_ns: Vec<i64>,
}

impl SubmapChunk {
    /// A chunk's reconstruction carried into odom through its first view
    /// (`odom_from_reference = odom_from_camera_0 * inverse(reference_from_camera_0)`).
    pub fn from_reconstruction(
        reconstruction: &Reconstruction,
        odom_from_cameras: &[Rigid3],
        stamps_ns: &[i64],
    ) -> Option<Self> {
        let odom_from_reference =
            odom_from_cameras.first()? * reconstruction.reference_from_cameras.first()?.inverse();
        let n = reconstruction.cloud.points.len();
        let stride = n.div_ceil(POINTS_PER_CHUNK).max(1);
        let points = reconstruction
            .cloud
            .points
            .iter()
            .step_by(stride)
            .map(|p| odom_from_reference * p)
            .collect();
        Some(Self {
            cloud: PointCloud {
                points,
                confidence: None,
            },
            odom_from_cameras: odom_from_cameras.to_vec(),
            stamps_ns: stamps_ns.to_vec(),
        })
    }
}

/// The last chunks, oldest first.
#[derive(Debug, Clone, Default)]
pub struct Submap {
    chunks: VecDeque<SubmapChunk>,
    max_chunks: usize,
}

impl Submap {
    /// A submap of at most `max_chunks` chunks (0 or 1: none is ever built).
    pub fn new(max_chunks: usize) -> Self {
        Self {
            chunks: VecDeque::with_capacity(max_chunks),
            max_chunks,
        }
    }

    /// Adds the newest chunk, dropping the oldest beyond the limit.
    pub fn push(&mut self, chunk: SubmapChunk) {
        if self.max_chunks < 2 {
            return;
        }
        if self.chunks.len() == self.max_chunks {
            self.chunks.pop_front();
        }
        self.chunks.push_back(chunk);
    }

    /// Forgets every chunk.
    pub fn clear(&mut self) {
        self.chunks.clear();
    }

    /// Chunks held.
    pub fn len(&self) -> usize {
        self.chunks.len()
    }

    /// Whether no chunk is held.
    pub fn is_empty(&self) -> bool {
        self.chunks.is_empty()
    }

    /// Every view's camera in odom, oldest first.
    pub fn odom_from_cameras(&self) -> Vec<Rigid3> {
        self.chunks
            .iter()
            .flat_map(|c| c.odom_from_cameras.iter().copied())
            .collect()
    }

    /// The merged scene, once it holds two chunks or more.
    pub fn scene(&self, density: &DensityParams) -> Option<Result<GroundScene, ChunkRejection>> {
        if self.chunks.len() < 2 {
            return None;
        }
        let cloud = PointCloud {
            points: self
                .chunks
                .iter()
                .flat_map(|c| c.cloud.points.iter().copied())
                .collect(),
            confidence: None,
        };
        let stamps: Vec<i64> = self
            .chunks
            .iter()
            .flat_map(|c| c.stamps_ns.iter().copied())
            .collect();
        let ground = match GroundFrame::from_gravity(Vector3::new(0.0, 0.0, -1.0)) {
            Ok(g) => g,
            Err(e) => return Some(Err(e.into())),
        };
        Some(GroundScene::from_cloud(
            &cloud,
            &ground,
            density,
            &self.odom_from_cameras(),
            &stamps,
            true,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Translation3, UnitQuaternion};

    fn chunk(x: f64) -> SubmapChunk {
        let recon = Reconstruction {
            cloud: PointCloud {
                points: (0..100_000)
                    .map(|i| Point3::new(f64::from(i % 100) * 0.05, 1.0, f64::from(i / 100) * 0.01))
                    .collect(),
                confidence: None,
            },
            reference_from_cameras: vec![Rigid3::identity()],
            metric: true,
            points_per_view: vec![100_000],
        };
        let odom_from_camera = Rigid3::from_parts(
            Translation3::new(x, 0.0, 1.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::FRAC_PI_2),
        );
        SubmapChunk::from_reconstruction(&recon, &[odom_from_camera], &[x as i64]).unwrap()
    }

    #[test]
    fn chunks_are_carried_into_odom_capped_and_rolled() {
        let c = chunk(3.0);
        assert!(c.cloud.points.len() <= POINTS_PER_CHUNK);
        assert!(c.cloud.points.len() >= POINTS_PER_CHUNK / 2);
        // The reference is camera 0: its origin lands on the camera's odom position.
        let first = c.cloud.points[0];
        assert!(
            (first - Point3::new(3.0, 0.0, 0.0)).norm() < 1e-9,
            "{first}"
        );
        let mut s = Submap::new(3);
        s.push(chunk(0.0));
        assert!(s.scene(&DensityParams::default()).is_none());
        for x in 1..5 {
            s.push(chunk(f64::from(x)));
        }
        assert_eq!(s.len(), 3);
        let xs: Vec<f64> = s
            .odom_from_cameras()
            .iter()
            .map(|c| c.translation.vector.x)
            .collect();
        assert_eq!(xs, vec![2.0, 3.0, 4.0]);
        let scene = s.scene(&DensityParams::default()).unwrap().unwrap();
        assert_eq!(scene.ground_from_cameras.len(), 3);
        s.clear();
        assert!(s.is_empty());
        let mut off = Submap::new(1);
        off.push(chunk(0.0));
        assert!(off.is_empty());
    }
}
