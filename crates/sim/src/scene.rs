//! A simulated recording: a world, its drawing, a trajectory, the odometry the robot would
//! report (map -> odom offset, optional drift, [`super::odometry`]), the camera and the depth
//! imperfections, plus the params a replay needs (method.md §3.3). [`SceneOptions`] says what to
//! make; [`build_scene`] makes it deterministically from the seed; [`scripted_scene`] takes a
//! given trajectory and map -> odom instead, for runs whose every pose a test names.
//!
//! Two ways to mislead a localizer on purpose: a kidnapping ([`SceneOptions::kidnap_at_view`]:
//! the robot is carried elsewhere between two views while its odometry reports one ordinary
//! step, so the true map -> odom jumps there) and a wrong drawing
//! ([`SceneOptions::wrong_floorplan`]: the drawing of another building on `/floorplan`, made by
//! [`super::recipe::make_scene`]).

use super::SimError;
use super::drawing::Plan;
use super::odometry::{OdometryNoise, steps_of};
use super::recipe::WorldChoice;
use super::recording::RecordingOptions;
use super::rgb::RgbOutput;
use super::sensor::{DepthNoise, PinholeCamera};
use super::trajectory::{
    DEFAULT_SPIN_VIEWS, Trajectory, TrajectoryKind, make_trajectory, spins, trajectory_away_from,
};
use super::world::World;
use fpl_core::frames::rigid::Rigid3;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// First image stamp, ns.
pub const T0_NS: i64 = 1_000_000_000_000;
/// Camera optical frame id.
pub const CAMERA_FRAME: &str = "camera_depth_optical_frame";

/// Another building whose drawing is shown instead of the true one.
#[derive(Debug, Clone, PartialEq)]
pub struct OtherBuilding {
    /// The building.
    pub world: WorldChoice,
    /// Its generation seed (generated buildings).
    pub seed: u64,
}

/// What to simulate besides the world and the drawing.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneOptions {
    /// How the camera moves.
    pub trajectory: TrajectoryKind,
    /// Number of depth images.
    pub views: usize,
    /// Views per spot of a [`TrajectoryKind::Spins`] trajectory (`views` a multiple of it).
    pub spin_views: usize,
    /// Time between images, ns.
    pub period_ns: i64,
    /// The depth camera.
    pub camera: PinholeCamera,
    /// Depth imperfections (exterior scenes add far background by default).
    pub noise: DepthNoise,
    /// Odometry drift: yaw error per metre travelled (radians; 0 = exact odometry); the
    /// shorthand of [`OdometryNoise::yaw_drift`], not to be combined with `odometry`.
    pub drift_rad_per_m: f64,
    /// The odometry's error model (exact by default).
    pub odometry: OdometryNoise,
    /// At this view the robot is carried to another place (another room where the building
    /// has one); its odometry reports an ordinary step across the jump.
    pub kidnap_at_view: Option<usize>,
    /// Put the drawing of this other building on `/floorplan` (the depth still comes from
    /// the true world); used by [`super::recipe::make_scene`].
    pub wrong_floorplan: Option<OtherBuilding>,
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
            spin_views: DEFAULT_SPIN_VIEWS,
            period_ns: 500_000_000,
            camera: PinholeCamera::DEFAULT,
            noise: DepthNoise::default(),
            drift_rad_per_m: 0.0,
            odometry: OdometryNoise::EXACT,
            kidnap_at_view: None,
            wrong_floorplan: None,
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
        if self.trajectory == TrajectoryKind::Spins
            && (self.spin_views == 0 || self.views % self.spin_views != 0)
        {
            return bad(
                "spin_views",
                format!(
                    "{} views are not whole spins of {} views",
                    self.views, self.spin_views
                ),
            );
        }
        self.odometry.validate()?;
        if !self.drift_rad_per_m.is_finite() {
            return bad(
                "drift_rad_per_m",
                format!("{} is not finite", self.drift_rad_per_m),
            );
        }
        if self.drift_rad_per_m != 0.0 && !self.odometry.is_exact() {
            return bad(
                "drift_rad_per_m",
                "give either drift_rad_per_m or an odometry model, not both".into(),
            );
        }
        if let Some(k) = self.kidnap_at_view {
            if k == 0 || k >= self.views {
                return bad(
                    "kidnap_at_view",
                    format!("{k} is not between 1 and views - 1 = {}", self.views - 1),
                );
            }
            if self.trajectory == TrajectoryKind::Exterior {
                return bad(
                    "kidnap_at_view",
                    "an exterior loop cannot be kidnapped".into(),
                );
            }
            if self.trajectory == TrajectoryKind::Spins {
                return bad("kidnap_at_view", "photo spins cannot be kidnapped".into());
            }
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
    /// The true map -> odom at the first view (see [`Scene::map_from_odom_at`]).
    pub map_from_odom: Rigid3,
    /// The odometry reported per view (`odom_from_base`, drift included).
    pub odom_from_base: Vec<Rigid3>,
    /// The view at which the robot was carried elsewhere, if it was.
    pub kidnapped_at: Option<usize>,
    /// The options it was made with.
    pub options: SceneOptions,
}

impl Scene {
    /// The stamp of view `i`.
    pub fn stamp_ns(&self, i: usize) -> i64 {
        T0_NS + self.options.period_ns * i as i64
    }

    /// The true map -> odom at view `i` (`map_from_base * inverse(odom_from_base)`): constant
    /// with exact odometry, slowly changing with drift, jumping at a kidnapping.
    pub fn map_from_odom_at(&self, i: usize) -> Option<Rigid3> {
        let base = self.trajectory.map_from_base.get(i)?;
        let odom = self.odom_from_base.get(i)?;
        Some(base * odom.inverse())
    }

    /// The params file text (ROS layout) of the scene. Photo spins whose yaw step is under
    /// 20 degrees lower `chunk.min_rotation_deg` to half the step, so no view of a spin is
    /// skipped; PNG views set `topics.image` to their topic.
    pub fn params_yaml(&self) -> String {
        let g = &self.plan.geometry;
        let mut chunk = format!("      max_views: {}\n", self.options.max_views);
        if self.options.trajectory == TrajectoryKind::Spins && self.options.spin_views > 0 {
            let step_deg = 360.0 / self.options.spin_views as f64;
            if step_deg < 20.0 {
                chunk.push_str(&format!("      min_rotation_deg: {}\n", step_deg / 2.0));
            }
        }
        let mut s = format!(
            "# floorplan_localizer simulate: world {}, trajectory {}, seed {}\n\
             floorplan_localizer:\n  ros__parameters:\n    floorplan:\n      resolution: {}\n      \
             origin: [{}, {}, {}]\n    alignment:\n      known_scale: {}\n    chunk:\n{}    \
             random_seed: {}\n",
            self.world.name,
            self.options.trajectory,
            self.options.seed,
            g.resolution_m_per_px,
            g.origin[0],
            g.origin[1],
            g.origin[2],
            self.options.known_scale,
            chunk,
            self.options.seed,
        );
        match self.options.recording.rgb {
            RgbOutput::None => {}
            RgbOutput::Raw => s.insert_str(
                0,
                "# RGB views (rgb8: depth code and shading, docs/models.md) on /camera/image_raw\n",
            ),
            RgbOutput::Compressed => {
                s.insert_str(
                    0,
                    "# RGB views (PNG: depth code and shading, docs/models.md) on \
                     /camera/image_raw/compressed\n",
                );
                s.push_str("    topics:\n      image: camera/image_raw/compressed\n");
            }
        }
        if let Some(k) = self.kidnapped_at {
            s.insert_str(0, &format!("# kidnapped at view {k}\n"));
        }
        if let Some(other) = &self.options.wrong_floorplan {
            s.insert_str(
                0,
                &format!(
                    "# the floorplan shows another building: {} (seed {})\n",
                    other.world, other.seed
                ),
            );
        }
        for (name, value) in &self.options.extra_params {
            s.push_str(&format!("    {name}: {value}\n"));
        }
        s
    }
}

/// Builds the scene: trajectory (continued elsewhere after a kidnapping), odometry (the
/// true steps with the error model of `drift_rad_per_m` or `odometry`).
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
    let kidnap = options.kidnap_at_view;
    let first_views = kidnap.unwrap_or(options.views);
    let mut trajectory = if options.trajectory == TrajectoryKind::Spins {
        spins(&world, first_views, options.spin_views, &mut rng)?
    } else {
        make_trajectory(&world, options.trajectory, first_views, &mut rng)?
    };
    let map_from_odom = Rigid3::from_parts(
        Translation3::new(
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
            0.0,
        ),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rng.random_range(-3.1..3.1)),
    );
    let model = if options.drift_rad_per_m != 0.0 {
        OdometryNoise::yaw_drift(options.drift_rad_per_m)
    } else {
        options.odometry
    };
    let odom_from_base = match kidnap {
        None => {
            let odom_true = odom_from_base_of(&trajectory, &map_from_odom);
            if model.is_exact() {
                odom_true
            } else {
                model.integrate(odom_true[0], &steps_of(&odom_true), &mut rng)
            }
        }
        Some(k) => {
            let before = trajectory.map_from_base.clone();
            let last = before.last().ok_or(SimError::NoFreeSpace)?;
            let away = nalgebra::Point2::from(last.translation.vector.xy());
            let rest = trajectory_away_from(
                &world,
                options.trajectory,
                options.views - k,
                &mut rng,
                away,
            )?;
            let mut steps = steps_of(&before);
            steps.push(ordinary_step(&steps));
            steps.extend(steps_of(&rest.map_from_base));
            trajectory.map_from_base.extend(rest.map_from_base);
            let start = map_from_odom.inverse() * before[0];
            model.integrate(start, &steps, &mut rng)
        }
    };
    Ok(Scene {
        world,
        plan,
        trajectory,
        map_from_odom,
        odom_from_base,
        kidnapped_at: kidnap,
        options,
    })
}

/// The odometry step reported across a kidnapping: the step before it, or a 0.35 m step
/// straight ahead when there is none.
fn ordinary_step(steps: &[Rigid3]) -> Rigid3 {
    steps
        .iter()
        .rev()
        .find(|s| s.translation.vector.norm() > 1e-6)
        .copied()
        .unwrap_or_else(|| Rigid3::translation(0.35, 0.0, 0.0))
}

/// A scene on `trajectory` (its views are the scene's: `options.trajectory`, `views`,
/// `drift_rad_per_m`, `odometry` and `kidnap_at_view` are not used) with the given map -> odom and exact odometry. Nothing is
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
        odometry: OdometryNoise::EXACT,
        kidnap_at_view: None,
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
        kidnapped_at: None,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{WorldKind, generate_world};
    use crate::{render_plan, style};

    fn scene(kind: WorldKind, options: &SceneOptions) -> Scene {
        let world = generate_world(kind, options.seed);
        let plan = render_plan(&world, &style("plain").unwrap()).unwrap();
        build_scene(world, plan, options).unwrap()
    }

    fn close(a: &Rigid3, b: &Rigid3, tol: f64) -> bool {
        (a.translation.vector - b.translation.vector).norm() < tol
            && a.rotation.angle_to(&b.rotation) < tol
    }

    #[test]
    fn default_odometry_is_exact_and_drift_is_the_yaw_drift_model() {
        let base = SceneOptions {
            views: 15,
            seed: 3,
            ..SceneOptions::default()
        };
        let exact = scene(WorldKind::Rooms, &base);
        for i in 0..15 {
            assert!(close(
                &exact.map_from_odom_at(i).unwrap(),
                &exact.map_from_odom,
                1e-9
            ));
        }
        let short = SceneOptions {
            drift_rad_per_m: 0.05,
            ..base.clone()
        };
        let long = SceneOptions {
            odometry: OdometryNoise::yaw_drift(0.05),
            ..base.clone()
        };
        let (a, b) = (
            scene(WorldKind::Rooms, &short),
            scene(WorldKind::Rooms, &long),
        );
        assert_eq!(a.odom_from_base, b.odom_from_base);
        assert_eq!(a.trajectory, exact.trajectory);
        let last = a.map_from_odom_at(14).unwrap();
        assert!(!close(&last, &a.map_from_odom, 1e-3), "no drift");
        let both = SceneOptions {
            drift_rad_per_m: 0.05,
            odometry: OdometryNoise::yaw_drift(0.05),
            ..base
        };
        assert!(both.validate().is_err());
    }

    #[test]
    fn drifting_odometry_moves_map_to_odom_gradually() {
        let options = SceneOptions {
            trajectory: TrajectoryKind::Tour,
            views: 80,
            seed: 5,
            odometry: OdometryNoise {
                scale_error: 0.03,
                yaw_bias_rad_per_m: 0.02,
                yaw_sigma_rad_per_sqrt_m: 0.01,
                translation_sigma_m_per_sqrt_m: 0.02,
                ..OdometryNoise::EXACT
            },
            ..SceneOptions::default()
        };
        let s = scene(WorldKind::Hall, &options);
        let m: Vec<Rigid3> = (0..80).map(|i| s.map_from_odom_at(i).unwrap()).collect();
        // Each step changes map -> odom by little; over the run it drifts away.
        for w in m.windows(2) {
            let d = w[0].inverse() * w[1];
            assert!(d.rotation.angle() < 0.05, "{}", d.rotation.angle());
        }
        let total = m[0].inverse() * m[79];
        assert!(
            total.translation.vector.norm() > 0.05 || total.rotation.angle() > 0.01,
            "no drift over the run"
        );
    }

    #[test]
    fn kidnapping_moves_the_truth_but_not_the_odometry() {
        let k = 30;
        let options = SceneOptions {
            trajectory: TrajectoryKind::Tour,
            views: 60,
            seed: 8,
            kidnap_at_view: Some(k),
            ..SceneOptions::default()
        };
        let s = scene(WorldKind::Rooms, &options);
        assert_eq!(s.trajectory.map_from_base.len(), 60);
        assert_eq!(s.odom_from_base.len(), 60);
        assert_eq!(s.kidnapped_at, Some(k));
        let b = &s.trajectory.map_from_base;
        let jump = (b[k].translation.vector - b[k - 1].translation.vector).norm();
        assert!(jump >= 4.0, "the robot moved {jump} m only");
        // Odometry across the jump: the step before it, repeated.
        let o = &s.odom_from_base;
        let across = o[k - 1].inverse() * o[k];
        let before = o[k - 2].inverse() * o[k - 1];
        assert!(across.translation.vector.norm() <= 0.35 + 1e-9);
        if before.translation.vector.norm() > 1e-6 {
            assert!(close(&across, &before, 1e-9));
        }
        // Exact odometry otherwise: map -> odom is constant before and after, and jumps at k.
        let m = |i| s.map_from_odom_at(i).unwrap();
        assert!(close(&m(k - 1), &s.map_from_odom, 1e-9));
        assert!(close(&m(k), &m(59), 1e-9));
        assert!(!close(&m(k), &m(k - 1), 0.5));
        assert!(s.params_yaml().starts_with("# kidnapped at view 30"));
        let bad = SceneOptions {
            kidnap_at_view: Some(60),
            ..options
        };
        assert!(bad.validate().is_err());
    }
}
