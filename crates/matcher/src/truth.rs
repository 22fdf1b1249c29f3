//! The true `map_from_ground` of a chunk, from ground-truth camera poses.
//!
//! A replay with recorded ground truth knows each view's camera in the map
//! (`ground_truth/camera_pose`, method.md §3.1) and, from the reconstruction, the same camera in the
//! ground frame. The horizontal similarity ground `(x, z)` -> map `(x, y)` (the Sim(2) of
//! [`MapFromGround`](fpl_core::poses::MapFromGround)) follows from the camera centres by
//! least squares (Umeyama 1991, reusing [`umeyama_sim2`]) when at least two centres are
//! distinct. With one view, or centres that coincide (a camera turning in place), the centres
//! give only the translation: the rotation then comes from the viewing directions (the optical
//! z axis seen from above, `(z_x, z_z)` in the ground frame against
//! [`camera_heading`] in the map), and the scale must be known (`metric_scale`, 1 for a
//! metric reconstruction in a metric map).
//!
//! The centres should spread well beyond the pose noise: the rotation of a short baseline is
//! only as good as the centres' noise over the baseline.

use fpl_core::correspondence::Correspondence;
use fpl_core::frames::{Rigid3, Sim2, wrap_angle};
use fpl_core::poses::camera_heading;
use fpl_core::ransac::umeyama::{negligible, umeyama_sim2};
use fpl_core::ransac::{RefitWeighting, ScaleMode};
use nalgebra::{Point2, Vector2, Vector3};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

/// Horizontal components of a ground-frame optical axis shorter than this carry no heading.
const MIN_HORIZONTAL: f64 = 1e-9;

/// The Sim(2) over ground `(x, z)` -> map `(x, y)` that best maps the camera centres, or the
/// heading-based fallback for one view or coincident centres (see the module doc).
///
/// `metric_scale`, when given, fixes the scale (1 for metric reconstruction and map).
/// `None` when the lists differ in length or are empty, a pose or the scale is not finite
/// (or the scale not positive), the map centres coincide while the ground centres do not, or
/// the fallback has no scale or no camera with a horizontal optical axis.
pub fn truth_map_from_ground(
    ground_from_cameras: &[Rigid3],
    map_from_cameras: &[Rigid3],
    metric_scale: Option<f64>,
) -> Option<Sim2> {
    if ground_from_cameras.is_empty() || ground_from_cameras.len() != map_from_cameras.len() {
        return None;
    }
    if metric_scale.is_some_and(|s| !(s.is_finite() && s > 0.0)) {
        return None;
    }
    let pairs: Vec<Correspondence> = ground_from_cameras
        .iter()
        .zip(map_from_cameras)
        .map(|(g, m)| centre_pair(g, m))
        .collect();
    let finite = |p: &Point2<f64>| p.iter().all(|v| v.is_finite());
    if !pairs.iter().all(|c| finite(&c.source) && finite(&c.target)) {
        return None;
    }
    if centres_distinct(&pairs) {
        let scale_mode = match metric_scale {
            Some(scale) => ScaleMode::Fixed { scale },
            None => ScaleMode::Free,
        };
        return umeyama_sim2(&pairs, RefitWeighting::Uniform, scale_mode);
    }
    let rotation_rad = mean_heading_rotation(ground_from_cameras, map_from_cameras)?;
    let linear = Sim2::new(metric_scale?, rotation_rad, Vector2::zeros());
    let (source, target) = means(&pairs);
    let model = Sim2::new(
        linear.scale,
        rotation_rad,
        target - linear.apply_vector(&source),
    );
    model.is_valid().then_some(model)
}

/// Ground `(x, z)` and map `(x, y)` of one camera centre.
fn centre_pair(ground_from_camera: &Rigid3, map_from_camera: &Rigid3) -> Correspondence {
    let g = ground_from_camera.translation.vector;
    let m = map_from_camera.translation.vector;
    Correspondence {
        source: Point2::new(g.x, g.z),
        target: Point2::new(m.x, m.y),
        confidence: 1.0,
    }
}

/// Mean source and target of the pairs.
fn means(pairs: &[Correspondence]) -> (Vector2<f64>, Vector2<f64>) {
    let n = pairs.len().max(1) as f64;
    let source = pairs.iter().map(|c| c.source.coords).sum::<Vector2<f64>>() / n;
    let target = pairs.iter().map(|c| c.target.coords).sum::<Vector2<f64>>() / n;
    (source, target)
}

/// True when the ground centres spread (the same test Umeyama applies).
fn centres_distinct(pairs: &[Correspondence]) -> bool {
    let (mean, _) = means(pairs);
    let spread_sq = pairs
        .iter()
        .map(|c| (c.source.coords - mean).norm_squared())
        .sum::<f64>()
        / pairs.len().max(1) as f64;
    pairs.len() >= 2 && !negligible(spread_sq, mean.norm_squared())
}

/// The circular mean over the views of `map heading angle - ground heading angle`; views
/// looking straight up or down are skipped.
fn mean_heading_rotation(
    ground_from_cameras: &[Rigid3],
    map_from_cameras: &[Rigid3],
) -> Option<f64> {
    let mut sum = Vector2::zeros();
    for (g, m) in ground_from_cameras.iter().zip(map_from_cameras) {
        let axis = g.rotation * Vector3::z();
        let ground = Vector2::new(axis.x, axis.z);
        let Ok(map) = camera_heading(m) else {
            continue;
        };
        let horizontal_norm = ground.norm();
        if !(horizontal_norm.is_finite() && horizontal_norm > MIN_HORIZONTAL) {
            continue;
        }
        let angle = wrap_angle(map.y.atan2(map.x) - ground.y.atan2(ground.x));
        sum += Vector2::new(angle.cos(), angle.sin());
    }
    (sum.norm() > MIN_HORIZONTAL).then(|| sum.y.atan2(sum.x))
}

/// A ground-truth pose this close to a view's stamp belongs to it.
pub const TRUTH_TOLERANCE_NS: i64 = 1_000_000;

/// Most poses a [`TruthPoses`] keeps; the oldest go first.
pub const MAX_TRUTH_POSES: usize = 10_000;

/// Ground-truth `map_from_camera` poses by image stamp, shared between whoever receives them
/// (a replay's `ground_truth/camera_pose` stream) and the `ground_truth` test instrument. Only
/// that instrument holds one: no production path sees the truth.
#[derive(Debug, Clone, Default)]
pub struct TruthPoses {
    poses: Arc<Mutex<BTreeMap<i64, Rigid3>>>,
}

impl TruthPoses {
    /// An empty store.
    pub fn new() -> Self {
        Self::default()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, BTreeMap<i64, Rigid3>> {
        // A panic while holding the lock leaves a map that is still consistent.
        self.poses.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Stores the pose of `stamp_ns`, dropping the oldest beyond [`MAX_TRUTH_POSES`].
    pub fn insert(&self, stamp_ns: i64, map_from_camera: Rigid3) {
        let mut poses = self.lock();
        poses.insert(stamp_ns, map_from_camera);
        while poses.len() > MAX_TRUTH_POSES {
            poses.pop_first();
        }
    }

    /// The pose nearest to `stamp_ns` within `tolerance_ns`.
    pub fn nearest(&self, stamp_ns: i64, tolerance_ns: i64) -> Option<Rigid3> {
        let poses = self.lock();
        let lo = stamp_ns.saturating_sub(tolerance_ns);
        let hi = stamp_ns.saturating_add(tolerance_ns);
        poses
            .range(lo..=hi)
            .min_by_key(|(s, _)| s.abs_diff(stamp_ns))
            .map(|(_, p)| *p)
    }

    /// Forgets every pose.
    pub fn clear(&self) {
        self.lock().clear();
    }

    /// Poses stored.
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    /// Whether no pose is stored.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The true ground `(x, z)` -> map `(x, y)` similarity of a chunk whose views, stamped
    /// `stamps_ns`, sit at `ground_from_cameras`; `metric_scale` as in
    /// [`truth_map_from_ground`]. Views without a pose within [`TRUTH_TOLERANCE_NS`] are left out.
    pub fn map_from_ground(
        &self,
        stamps_ns: &[i64],
        ground_from_cameras: &[Rigid3],
        metric_scale: Option<f64>,
    ) -> Option<Sim2> {
        let mut ground = Vec::new();
        let mut map = Vec::new();
        for (stamp, g) in stamps_ns.iter().zip(ground_from_cameras) {
            if let Some(m) = self.nearest(*stamp, TRUTH_TOLERANCE_NS) {
                ground.push(*g);
                map.push(m);
            }
        }
        truth_map_from_ground(&ground, &map, metric_scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use fpl_core::poses::MapFromGround;
    use nalgebra::{Translation3, UnitQuaternion};
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_sim2(rng: &mut ChaCha8Rng) -> Sim2 {
        Sim2::new(
            rng.random_range(0.05..20.0),
            rng.random_range(-3.1..3.1),
            Vector2::new(rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0)),
        )
    }

    /// A camera at a random place in the ground frame with a random, non-vertical view.
    fn random_camera(rng: &mut ChaCha8Rng) -> Rigid3 {
        let rotation = UnitQuaternion::from_euler_angles(
            rng.random_range(-0.4..0.4),
            rng.random_range(-3.1..3.1),
            rng.random_range(-0.4..0.4),
        );
        let t = Translation3::new(
            rng.random_range(-10.0..10.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-10.0..10.0),
        );
        Rigid3::from_parts(t, rotation)
    }

    fn in_map(truth: &Sim2, ground: &[Rigid3]) -> Vec<Rigid3> {
        let m = MapFromGround::new(*truth, 1.3).unwrap();
        ground.iter().map(|g| m.map_from_camera(g)).collect()
    }

    fn assert_same(got: &Sim2, truth: &Sim2) {
        assert_relative_eq!(got.scale, truth.scale, max_relative = 1e-9);
        assert!(wrap_angle(got.rotation_rad - truth.rotation_rad).abs() < 1e-9);
        assert!((got.translation - truth.translation).norm() < 1e-7 * (1.0 + truth.scale));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn recovers_a_random_sim2_from_centres(seed in 0u64..10_000, n in 2usize..12) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let truth = random_sim2(&mut rng);
            let ground: Vec<Rigid3> = (0..n).map(|_| random_camera(&mut rng)).collect();
            let got = truth_map_from_ground(&ground, &in_map(&truth, &ground), None)
                .ok_or_else(|| TestCaseError::fail("no model"))?;
            assert_same(&got, &truth);
            // A known scale gives the same answer.
            let fixed = truth_map_from_ground(&ground, &in_map(&truth, &ground), Some(truth.scale))
                .ok_or_else(|| TestCaseError::fail("no fixed-scale model"))?;
            assert_same(&fixed, &truth);
        }

        #[test]
        fn one_view_uses_its_heading(seed in 0u64..10_000) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let truth = random_sim2(&mut rng);
            let ground = [random_camera(&mut rng)];
            let map = in_map(&truth, &ground);
            let got = truth_map_from_ground(&ground, &map, Some(truth.scale))
                .ok_or_else(|| TestCaseError::fail("no model"))?;
            assert_same(&got, &truth);
            prop_assert!(truth_map_from_ground(&ground, &map, None).is_none());
        }
    }

    #[test]
    fn coincident_centres_use_the_mean_heading() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let truth = Sim2::new(1.0, 2.5, Vector2::new(4.0, -7.0));
        let mut ground: Vec<Rigid3> = (0..4).map(|_| random_camera(&mut rng)).collect();
        for g in &mut ground {
            g.translation = Translation3::new(1.0, 0.2, -3.0);
        }
        let got = truth_map_from_ground(&ground, &in_map(&truth, &ground), Some(1.0)).unwrap();
        assert_same(&got, &truth);
    }

    #[test]
    fn degenerate_inputs_give_none() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let truth = random_sim2(&mut rng);
        let ground: Vec<Rigid3> = (0..3).map(|_| random_camera(&mut rng)).collect();
        let map = in_map(&truth, &ground);
        assert!(truth_map_from_ground(&[], &[], Some(1.0)).is_none());
        assert!(truth_map_from_ground(&ground, &map[..2], None).is_none());
        assert!(truth_map_from_ground(&ground, &map, Some(0.0)).is_none());
        assert!(truth_map_from_ground(&ground, &map, Some(f64::NAN)).is_none());
        let mut nan = ground.clone();
        nan[1].translation.vector.z = f64::NAN;
        assert!(truth_map_from_ground(&nan, &map, None).is_none());
        // Distinct ground centres, one map centre: no similarity maps them.
        let same_map = vec![map[0]; 3];
        assert!(truth_map_from_ground(&ground, &same_map, None).is_none());
        // One camera looking straight down (ground +y): no heading.
        let down = Rigid3::from_parts(
            Translation3::new(0.0, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(
                &nalgebra::Vector3::x_axis(),
                -std::f64::consts::FRAC_PI_2,
            ),
        );
        assert_relative_eq!(down.rotation * Vector3::z(), Vector3::y(), epsilon = 1e-12);
        let down_map = in_map(&truth, &[down]);
        assert!(truth_map_from_ground(&[down], &down_map, Some(truth.scale)).is_none());
    }
}
