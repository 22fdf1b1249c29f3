//! A simulated recording: a world, its drawing, a trajectory, the odometry the robot would
//! report (map -> odom offset, optional drift), the camera and the depth imperfections, plus
//! the params a replay needs (SPEC 3.3). [`SceneOptions`] says what to make; [`build_scene`]
//! makes it deterministically from the seed; [`scripted_scene`] takes a given trajectory and
//! map -> odom instead, for runs whose every pose a test names.

use super::SimError;
use super::drawing::Plan;
use super::recording::RecordingOptions;
use super::sensor::{DepthNoise, PinholeCamera, gaussian};
use super::trajectory::{Trajectory, TrajectoryKind, make_trajectory};
use super::world::World;
use crate::core::frames::rigid::Rigid3;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// First image stamp, ns.
pub const T0_NS: i64 = 1_000_000_000_000;
/// Camera optical frame id.
pub const CAMERA_FRAME: &str = "camera_depth_optical_frame";

/// What to simulate besides the world and the drawing.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneOptions {
    /// How the camera moves.
    pub trajectory: TrajectoryKind,
    /// Number of depth images.
    pub views: usize,
    /// Time between images, ns.
    pub period_ns: i64,
    /// The depth camera.
    pub camera: PinholeCamera,
    /// Depth imperfections (exterior scenes add far background by default).
    pub noise: DepthNoise,
    /// Odometry drift: yaw error per metre travelled (radians; 0 = exact odometry).
    pub drift_rad_per_m: f64,
    /// `alignment.known_scale` for the params file.
    pub known_scale: bool,
    /// `chunk.max_views` for the params file.
    pub max_views: usize,
    /// Extra params lines (`name: value` under `ros__parameters`, dotted names allowed).
    pub extra_params: Vec<(String, String)>,
    /// The seed of every random choice.
    pub seed: u64,
    /// What the recording contains (everything, by default).
    pub recording: RecordingOptions,
}

impl Default for SceneOptions {
    fn default() -> Self {
        Self {
            trajectory: TrajectoryKind::Robot,
            views: 20,
            period_ns: 500_000_000,
            camera: PinholeCamera::DEFAULT,
            noise: DepthNoise::default(),
            drift_rad_per_m: 0.0,
            known_scale: true,
            max_views: 10,
            extra_params: Vec::new(),
            seed: 0,
            recording: RecordingOptions::default(),
        }
    }
}

impl SceneOptions {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad =
            |name: &'static str, reason: String| Err(SimError::InvalidSetting { name, reason });
        if self.views == 0 {
            return bad("views", "must be at least 1".into());
        }
        if self.period_ns <= 0 {
            return bad("period_ns", "must be positive".into());
        }
        if self.camera.width_px == 0
            || self.camera.height_px == 0
            || self.camera.focal_px.is_nan()
            || self.camera.focal_px <= 0.0
        {
            return bad(
                "camera",
                format!("{:?} needs a positive size and focal length", self.camera),
            );
        }
        if self.max_views == 0 {
            return bad("max_views", "must be at least 1".into());
        }
        let n = &self.noise;
        for (name, p) in [
            ("noise.dropout", n.dropout),
            ("noise.outliers", n.outliers),
            ("noise.background", n.background),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return bad(name, format!("{p} is not a probability"));
            }
        }
        Ok(())
    }
}

/// Everything a bag is written from.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The building (ceiling removed for exterior walks).
    pub world: World,
    /// The drawing and its geometry.
    pub plan: Plan,
    /// The true motion.
    pub trajectory: Trajectory,
    /// The true map -> odom.
    pub map_from_odom: Rigid3,
    /// The odometry reported per view (`odom_from_base`, drift included).
    pub odom_from_base: Vec<Rigid3>,
    /// The options it was made with.
    pub options: SceneOptions,
}

impl Scene {
    /// The stamp of view `i`.
    pub fn stamp_ns(&self, i: usize) -> i64 {
        T0_NS + self.options.period_ns * i as i64
    }

    /// The params file text (ROS layout) of the scene.
    pub fn params_yaml(&self) -> String {
        let g = &self.plan.geometry;
        let mut s = format!(
            "# floorplan_localizer simulate: world {}, trajectory {}, seed {}\n\
             floorplan_localizer:\n  ros__parameters:\n    floorplan:\n      resolution: {}\n      \
             origin: [{}, {}, {}]\n    alignment:\n      known_scale: {}\n    chunk:\n      \
             max_views: {}\n    random_seed: {}\n",
            self.world.name,
            self.options.trajectory,
            self.options.seed,
            g.resolution_m_per_px,
            g.origin[0],
            g.origin[1],
            g.origin[2],
            self.options.known_scale,
            self.options.max_views,
            self.options.seed,
        );
        for (name, value) in &self.options.extra_params {
            s.push_str(&format!("    {name}: {value}\n"));
        }
        s
    }
}

/// Builds the scene: trajectory, odometry (drift integrates a yaw error per metre).
pub fn build_scene(
    mut world: World,
    plan: Plan,
    options: &SceneOptions,
) -> Result<Scene, SimError> {
    options.validate()?;
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed ^ 0x7472_616a);
    let mut options = options.clone();
    if options.trajectory == TrajectoryKind::Exterior {
        world.ceiling_m = None;
        if options.noise.background == 0.0 {
            options.noise.background = 0.3;
        }
    }
    let trajectory = make_trajectory(&world, options.trajectory, options.views, &mut rng)?;
    let map_from_odom = Rigid3::from_parts(
        Translation3::new(
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
            0.0,
        ),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rng.random_range(-3.1..3.1)),
    );
    let odom_true = odom_from_base_of(&trajectory, &map_from_odom);
    let odom_from_base = drifted(&odom_true, options.drift_rad_per_m, &mut rng);
    Ok(Scene {
        world,
        plan,
        trajectory,
        map_from_odom,
        odom_from_base,
        options,
    })
}

/// A scene on `trajectory` (its views are the scene's: `options.trajectory`, `views` and
/// `drift_rad_per_m` are not used) with the given map -> odom and exact odometry. Nothing is
/// random but the depth noise of `options.noise`, none with [`DepthNoise::none`].
///
/// [`DepthNoise::none`]: super::sensor::DepthNoise::none
pub fn scripted_scene(
    world: World,
    plan: Plan,
    trajectory: Trajectory,
    map_from_odom: Rigid3,
    options: &SceneOptions,
) -> Result<Scene, SimError> {
    let options = SceneOptions {
        views: trajectory.map_from_base.len(),
        drift_rad_per_m: 0.0,
        ..options.clone()
    };
    options.validate()?;
    let odom_from_base = odom_from_base_of(&trajectory, &map_from_odom);
    Ok(Scene {
        world,
        plan,
        trajectory,
        map_from_odom,
        odom_from_base,
        options,
    })
}

/// The base in odom along `trajectory`, exact: `inverse(map_from_odom) * map_from_base`.
fn odom_from_base_of(trajectory: &Trajectory, map_from_odom: &Rigid3) -> Vec<Rigid3> {
    let odom_from_map = map_from_odom.inverse();
    trajectory
        .map_from_base
        .iter()
        .map(|b| odom_from_map * b)
        .collect()
}

/// Odometry with a yaw error growing with the distance travelled (each step's motion is
/// re-applied after the accumulated error).
fn drifted(odom: &[Rigid3], rad_per_m: f64, rng: &mut ChaCha8Rng) -> Vec<Rigid3> {
    if rad_per_m == 0.0 || odom.is_empty() {
        return odom.to_vec();
    }
    let mut out = Vec::with_capacity(odom.len());
    let mut current = odom[0];
    out.push(current);
    for pair in odom.windows(2) {
        let step = pair[0].inverse() * pair[1];
        let dist = step.translation.vector.norm();
        let err = UnitQuaternion::from_axis_angle(
            &Vector3::z_axis(),
            rad_per_m * dist * (1.0 + 0.3 * gaussian(rng)),
        );
        current *= Rigid3::from_parts(step.translation, err * step.rotation);
        out.push(current);
    }
    out
}
