//! GeoCalib's calibration from perspective fields: the Levenberg-Marquardt half (method.md §1.2, 2).
//!
//! GeoCalib (Veicht et al., ECCV 2024, `cvg/GeoCalib`) predicts, per pixel of a 320-pixel
//! image, an *up* vector field, a *latitude* field and their confidences, then fits a pinhole
//! camera (roll, pitch, focal) to them with Levenberg-Marquardt. The network runs elsewhere
//! (ONNX); this module is the rest, a reimplementation of:
//! - `geocalib/utils.py`: `ImagePreprocessor.get_new_image_size`, `fit_to_multiple` (crop);
//! - `geocalib/extractor.py`: `GeoCalib.__init__` (`resize: 320, edge_divisible_by: 32`),
//!   `_post_process` and `camera.py` `BaseCamera.undo_scale_crop` (focal back to the image);
//! - `geocalib/gravity.py`: `Gravity.from_rp`, `roll`, `pitch`, `J_rp`, `update`;
//! - `geocalib/misc.py`: `SphericalManifold` (`householder_vector`, `plus`, `J_plus`),
//!   `J_vecnorm`, `J_up_projection`;
//! - `geocalib/camera.py`: `BaseCamera.from_dict`, `pixel_coordinates`, `normalize`,
//!   `update_focal` (log update and clamp), `Pinhole`;
//! - `geocalib/perspective_fields.py`: `get_up_field`, `J_up_field`, `get_latitude_field`,
//!   `J_latitude_field`;
//! - `geocalib/lm_optimizer.py`: `get_trivial_estimation`, `calculate_residuals`,
//!   `calculate_costs`, `scaled_loss`, `huber_loss`, `optimizer_step`, `update_lambda`,
//!   `early_stop`, `LMOptimizer.optimize` (default configuration: pinhole, 30 steps,
//!   `lambda_ = 0.1`, spherical manifold, log focal, loss scales `1e-2`).
//!
//! # Preprocessing ([`geocalib_input_size`])
//! An image of `W x H` is resized so that its short side is 320: if `W / H >= 1` the size
//! becomes `(w', h') = (trunc(320 * (W / H)), 320)`, otherwise `(320, trunc(320 / (W / H)))`
//! (f64 arithmetic, truncation as Python's `int`). Then each side is centre-cropped to a
//! multiple of 32: the excess `e = w' mod 32` is removed as `ceil(e / 2)` columns on the left
//! and `floor(e / 2)` on the right (Python's `pad // 2` of a negative pad), likewise rows. The
//! scales are `s_x = w' / W`, `s_y = h' / H`.
//!
//! # Camera and conventions
//! Camera axes are OpenCV's: x right, y down, z forward. The network's pixel `(i, j)` (column,
//! row) sits at `(x, y) = (i, j)`, and the principal point is `(c_x, c_y) = (w / 2, h / 2)` of
//! the field size (GeoCalib's convention; half a pixel away from pixel centres). The focal
//! lengths are `f_y = f` and `f_x = f * s_x / s_y` (`from_dict` with `scales`: the resize
//! changed the aspect by that ratio; 1 for [`GeoCalibInputSize::unscaled`]). Normalised
//! coordinates: `u = (x - c_x) / f_x`, `v = (y - c_y) / f_y`.
//!
//! The unknown *up* direction is the unit vector `g` of the camera frame that GeoCalib calls
//! its gravity (`Gravity.vec3d`); it points UP, against gravity:
//! `g(roll, pitch) = (-sin(roll) cos(pitch), -cos(roll) cos(pitch), sin(pitch))`,
//! so `roll = pitch = 0` gives `(0, -1, 0)` (method.md §1.2). Equivalently the camera-to-level
//! rotation is `R_x(pitch) * R_z(roll)`: positive pitch tilts the optical axis up (a camera
//! looking down has `pitch < 0` and `g_z < 0`; the latitude of the principal ray equals the
//! pitch), positive roll turns the camera about its optical axis from x towards y (clockwise
//! seen from behind the camera), so the up vector leans to `-x` in the image. Back from `g`:
//! `pitch = asin(g_z)`, `roll = atan2(-g_x, -g_y)` (GeoCalib's `roll` property, without its
//! `1e-4` regularisation of the denominator).
//!
//! # Perspective fields ([`pixel_field`])
//! - up field: `p = (g_x - g_z u, g_y - g_z v)`, `up = p / max(|p|, 1e-12)` (a unit image
//!   direction, x right, y down);
//! - latitude: `q = (u, v, 1)`, `s = g . q / |q|`, `latitude = asin(clamp(s, -1 + 1e-6,
//!   1 - 1e-6))`.
//!
//! Jacobians ([`pixel_field_jacobian`], columns `(roll, pitch, log f)`; `f_x` and `f_y` both
//! scale with `f`, so `du / dlog f = -u`, `dv / dlog f = -v`):
//! - `dup / dp = (I - up up^T) / |p|`; `dp / dg = [[1, 0, -u], [0, 1, -v]]`;
//!   `dp / dlog f = g_z (u, v)`;
//! - `ds / dg = q / |q|`; `ds / dlog f = g . (dq / |q| - q (q . dq) / |q|^3)` with
//!   `dq = (-u, -v, 0)`; `dlatitude = ds / sqrt(1 - s^2)`;
//! - `dg / droll = (-cos r cos p, sin r cos p, 0)`, `dg / dpitch = (sin r sin p, cos r sin p,
//!   cos p)`.
//!
//! # Cost ([`solve_geocalib`])
//! Over the pixels with finite observations (and finite, non-negative confidence), separately
//! for the two terms:
//! - up: `r = up_obs - up(g, f)` (2 values); latitude: `r = sin(lat_obs) - clamp(s)` (GeoCalib
//!   fits the sine of the latitude);
//! - robust cost per pixel `c * a^2 * rho(|r|^2 / a^2)` with `a = 1e-2`, the confidence `c`
//!   and Huber's `rho(t) = t` for `t <= 1`, `2 sqrt(t + 1e-8) - 1` otherwise; IRLS weight
//!   `w = c * rho'(|r|^2 / a^2)`, `rho'(t) = 1` for `t <= 1`, `max(eps_f32, 1 /
//!   sqrt(t + 1e-8))` otherwise;
//! - cost = mean of the up costs + mean of the latitude costs (each over its own valid pixels).
//!
//! # Levenberg-Marquardt
//! Unknowns: `g` on the unit sphere and `log f`; the update `delta = (d1, d2, d3)` lives in
//! the tangent space: `g <- normalise(|g| * H_g (sinc(|d|) d1, sinc(|d|) d2, cos |d|))` with
//! `d = (d1, d2)` and `H_g = I - beta v v^T` the Householder reflection that maps `e_z` to
//! `g / |g|` (`v = (g_x / v_z, g_y / v_z, 1)`, `sigma = g_x^2 + g_y^2` (+1e-7 below 1e-7),
//! `v_z = g_z - |g|` if `g_z < 0` else `-sigma / (g_z + |g|)`, `beta = 2 v_z^2 / (sigma +
//! v_z^2)`), whose Jacobian at 0 is `B = ` the first two columns of `H_g`; `f <- clamp(f *
//! exp(d3), f_min, f_max)` with `f_min = (h / 2) / tan(75 deg)`, `f_max = (h / 2) / tan(2.5
//! deg)` (vertical fields of view 150 and 5 degrees).
//! Each step builds `G = sum w J^T r` and `H = sum w J^T J` (sums over pixels, both terms;
//! `J` the residual model's Jacobian w.r.t. `delta`: `[dup/dg B | dup/dlog f]`), solves
//! `(H + diag(max(lambda diag(H), 1e-6))) delta = G` by Cholesky, and ALWAYS applies `delta`
//! (GeoCalib does not reject a step that raises the cost); then `lambda <- clamp(lambda * (10
//! if new_cost > prev_cost else 0.1), 1e-6, 1e2)`, and it stops when `|new - prev| <= 1e-8 +
//! 1e-8 |prev|`. Start: `roll = pitch = 0`, `f = 0.7 max(h, w)`, `lambda = 0.1`, 30 steps. A
//! failed Cholesky ends the solve at the current estimate (GeoCalib takes a zero step, which
//! then meets the stopping test).
//!
//! Differences from GeoCalib: f64 instead of f32; `roll` without the `1e-4` term; an optional
//! pixel stride ([`GeoCalibParams::pixel_stride`]); non-finite pixels are skipped instead of
//! poisoning the sums. The focal length reported for the original image is `f / s_y`
//! (`undo_scale_crop`: cropping keeps `f`, scaling divides `f_x` by `s_x` and `f_y` by `s_y`,
//! which are equal since `f_x = f s_x / s_y`).

use super::GravityError;
use nalgebra::{Cholesky, Matrix2, Matrix2x3, Matrix3, Matrix3x2, RowVector3, UnitVector3};
use nalgebra::{Vector2, Vector3};

/// The short side of GeoCalib's input, pixels.
pub const GEOCALIB_SHORT_SIDE: usize = 320;
/// GeoCalib's input sides are cropped to multiples of this.
pub const GEOCALIB_MULTIPLE: usize = 32;

/// Smallest and largest damping (`update_lambda`).
const LAMBDA_MIN: f64 = 1e-6;
const LAMBDA_MAX: f64 = 1e2;
/// Floor of the damping added to the Hessian's diagonal (`optimizer_step`).
const DAMPING_FLOOR: f64 = 1e-6;
/// Clamp of `sin(latitude)` before `asin` (`get_latitude_field`).
const LATITUDE_EPS: f64 = 1e-6;
/// `F.normalize`'s floor of the norm.
const NORMALIZE_EPS: f64 = 1e-12;
/// Below this squared tangent norm the Householder pivot is regularised.
const HOUSEHOLDER_SIGMA_MIN: f64 = 1e-7;
/// Below this step norm `sin(x) / x` is taken as 1.
const SINC_EPS: f64 = 1e-7;
/// Offset inside Huber's square root (`huber_loss`).
const HUBER_SQRT_EPS: f64 = 1e-8;
/// Initial focal length as a fraction of the longer side (`get_trivial_estimation`).
const INITIAL_FOCAL_FRACTION: f64 = 0.7;
/// The focal clamp's vertical fields of view, degrees (`update_focal`).
const WIDEST_VFOV_DEG: f64 = 150.0;
const NARROWEST_VFOV_DEG: f64 = 5.0;

/// How an image of `original_*` pixels becomes GeoCalib's `width x height` input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GeoCalibInputSize {
    /// Width of the original image, pixels.
    pub original_width: usize,
    /// Height of the original image, pixels.
    pub original_height: usize,
    /// Width after the resize (short side 320), before the crop.
    pub resized_width: usize,
    /// Height after the resize, before the crop.
    pub resized_height: usize,
    /// Columns removed on the left of the resized image (`ceil(excess / 2)`).
    pub crop_left: usize,
    /// Rows removed at the top of the resized image.
    pub crop_top: usize,
    /// Width of the network input and of its fields (a multiple of 32).
    pub width: usize,
    /// Height of the network input and of its fields (a multiple of 32).
    pub height: usize,
}

impl GeoCalibInputSize {
    /// Fields computed on the image itself (no resize, no crop): scales 1.
    pub fn unscaled(width: usize, height: usize) -> Self {
        Self {
            original_width: width,
            original_height: height,
            resized_width: width,
            resized_height: height,
            crop_left: 0,
            crop_top: 0,
            width,
            height,
        }
    }

    /// `s_x = resized_width / original_width`.
    pub fn scale_x(&self) -> f64 {
        self.resized_width as f64 / self.original_width as f64
    }

    /// `s_y = resized_height / original_height`.
    pub fn scale_y(&self) -> f64 {
        self.resized_height as f64 / self.original_height as f64
    }

    /// `f_x / f_y` of the camera at the network resolution: `s_x / s_y`.
    pub fn fx_over_fy(&self) -> f64 {
        self.scale_x() / self.scale_y()
    }

    /// The focal length (pixels) of the original image for a focal `f_y` at the network
    /// resolution: `f_y / s_y`.
    pub fn focal_to_original(&self, focal_network: f64) -> f64 {
        focal_network / self.scale_y()
    }

    /// The camera GeoCalib fits at the network resolution, with focal `f_y = focal`.
    pub fn camera(&self, focal: f64) -> FieldCamera {
        FieldCamera {
            width: self.width,
            height: self.height,
            focal,
            fx_over_fy: self.fx_over_fy(),
        }
    }
}

/// GeoCalib's preprocessing of a `width x height` image: short side resized to 320, then
/// centre-cropped to multiples of 32 (module doc).
pub fn geocalib_input_size(width: usize, height: usize) -> Result<GeoCalibInputSize, GravityError> {
    if width == 0 || height == 0 {
        return Err(GravityError::Empty {
            what: "image pixels",
        });
    }
    let side = GEOCALIB_SHORT_SIDE as f64;
    let aspect = width as f64 / height as f64;
    // Python's int() of a positive float truncates; `as` does the same (and saturates).
    let (resized_width, resized_height) = if aspect >= 1.0 {
        ((side * aspect) as usize, GEOCALIB_SHORT_SIDE)
    } else {
        (GEOCALIB_SHORT_SIDE, (side / aspect) as usize)
    };
    let (crop_left, cropped_width) = centre_crop(resized_width);
    let (crop_top, cropped_height) = centre_crop(resized_height);
    Ok(GeoCalibInputSize {
        original_width: width,
        original_height: height,
        resized_width,
        resized_height,
        crop_left,
        crop_top,
        width: cropped_width,
        height: cropped_height,
    })
}

/// `(removed before, kept)` of a side cropped to a multiple of 32, the odd pixel removed
/// before (`fit_to_multiple(crop=True)`).
fn centre_crop(side: usize) -> (usize, usize) {
    let kept = side / GEOCALIB_MULTIPLE * GEOCALIB_MULTIPLE;
    let excess = side - kept;
    (excess.div_ceil(2), kept)
}

/// The pinhole camera of the perspective fields (module doc): principal point at
/// `(width / 2, height / 2)`, `f_y = focal`, `f_x = focal * fx_over_fy`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldCamera {
    /// Field width, pixels.
    pub width: usize,
    /// Field height, pixels.
    pub height: usize,
    /// Vertical focal length `f_y`, pixels.
    pub focal: f64,
    /// `f_x / f_y` (1 for square pixels).
    pub fx_over_fy: f64,
}

impl FieldCamera {
    /// Normalised coordinates `(u, v)` of the point `(x, y)` (pixels).
    pub fn normalized(&self, x: f64, y: f64) -> Vector2<f64> {
        let (cx, cy) = self.principal_point();
        Vector2::new(
            (x - cx) / (self.focal * self.fx_over_fy),
            (y - cy) / self.focal,
        )
    }

    /// `(width / 2, height / 2)`.
    pub fn principal_point(&self) -> (f64, f64) {
        (self.width as f64 / 2.0, self.height as f64 / 2.0)
    }
}

/// GeoCalib's up vector for `roll` and `pitch` (radians), camera frame, OpenCV axes:
/// `(-sin r cos p, -cos r cos p, sin p)`.
pub fn up_from_roll_pitch(roll: f64, pitch: f64) -> UnitVector3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    UnitVector3::new_normalize(Vector3::new(-sr * cp, -cr * cp, sp))
}

/// `(roll, pitch)` of an up vector (normalised first): `(atan2(-x, -y), asin(z))`.
pub fn roll_pitch_from_up(up: &Vector3<f64>) -> (f64, f64) {
    let g = up.normalize();
    ((-g.x).atan2(-g.y), g.z.clamp(-1.0, 1.0).asin())
}

/// `dg / d(roll, pitch)` (`Gravity.J_rp`), 3 x 2.
fn up_jacobian_roll_pitch(roll: f64, pitch: f64) -> Matrix3x2<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    Matrix3x2::new(-cr * cp, sr * sp, sr * cp, cr * sp, 0.0, cp)
}

/// The model fields at one pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelField {
    /// Unit image-plane up direction (x right, y down).
    pub up: Vector2<f64>,
    /// `clamp(g . ray, -1 + 1e-6, 1 - 1e-6)`: the sine of the latitude, which the solver fits.
    pub sin_latitude: f64,
    /// Latitude, radians: `asin(sin_latitude)`.
    pub latitude: f64,
}

/// Jacobians of [`PixelField`] w.r.t. `(roll, pitch, log focal)` (columns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelFieldJacobian {
    /// Of the unit up direction.
    pub up: Matrix2x3<f64>,
    /// Of the sine of the latitude (unclamped).
    pub sin_latitude: RowVector3<f64>,
    /// Of the latitude, radians.
    pub latitude: RowVector3<f64>,
}

/// The up-field part at normalised coordinates `uv`: the unit direction `p / |p|` and the
/// (floored) norm `|p|` of the projection `p = (g_x - g_z u, g_y - g_z v)`.
fn up_projection(g: &Vector3<f64>, uv: &Vector2<f64>) -> (Vector2<f64>, f64) {
    let p = Vector2::new(g.x - g.z * uv.x, g.y - g.z * uv.y);
    let norm = p.norm().max(NORMALIZE_EPS);
    (p / norm, norm)
}

/// The up field at `uv` with `dup / dg` (2 x 3) and `dup / dlog f`.
fn up_terms(g: &Vector3<f64>, uv: &Vector2<f64>) -> (Vector2<f64>, Matrix2x3<f64>, Vector2<f64>) {
    let (up, norm) = up_projection(g, uv);
    // d(p / |p|) / dp = I / |p| - p p^T / |p|^3 (`J_vecnorm`).
    let j_norm = (Matrix2::identity() - up * up.transpose()) / norm;
    let p_g = Matrix2x3::new(1.0, 0.0, -uv.x, 0.0, 1.0, -uv.y);
    (up, j_norm * p_g, j_norm * (uv * g.z))
}

/// `(ray, |q|, q)` of `q = (u, v, 1)`.
fn latitude_ray(uv: &Vector2<f64>) -> (Vector3<f64>, f64, Vector3<f64>) {
    let q = Vector3::new(uv.x, uv.y, 1.0);
    let n = q.norm();
    (q / n, n, q)
}

fn clamp_sin_latitude(s: f64) -> f64 {
    s.clamp(-1.0 + LATITUDE_EPS, 1.0 - LATITUDE_EPS)
}

/// The clamped sine of the latitude at `uv` with `ds / dg` (the ray) and `ds / dlog f`.
fn latitude_terms(g: &Vector3<f64>, uv: &Vector2<f64>) -> (f64, Vector3<f64>, f64) {
    let (ray, qn, q) = latitude_ray(uv);
    let dq = Vector3::new(-uv.x, -uv.y, 0.0);
    let d_ray = dq / qn - q * (q.dot(&dq) / (qn * qn * qn));
    (clamp_sin_latitude(ray.dot(g)), ray, g.dot(&d_ray))
}

/// The model fields of `camera` with up vector `up` (normalised first) at the point `(x, y)`
/// (pixels; the network's pixel `(i, j)` is at `(i, j)`).
pub fn pixel_field(camera: &FieldCamera, up: &Vector3<f64>, x: f64, y: f64) -> PixelField {
    let g = up.normalize();
    let uv = camera.normalized(x, y);
    let (up2, _) = up_projection(&g, &uv);
    let (ray, _, _) = latitude_ray(&uv);
    let s = clamp_sin_latitude(ray.dot(&g));
    PixelField {
        up: up2,
        sin_latitude: s,
        latitude: s.asin(),
    }
}

/// The model fields at `(x, y)` for `(roll, pitch)` and `camera`, with their analytic
/// Jacobians w.r.t. `(roll, pitch, log focal)`.
pub fn pixel_field_jacobian(
    camera: &FieldCamera,
    roll: f64,
    pitch: f64,
    x: f64,
    y: f64,
) -> (PixelField, PixelFieldJacobian) {
    let g = up_from_roll_pitch(roll, pitch).into_inner();
    let uv = camera.normalized(x, y);
    let (up, up_g, up_log_f) = up_terms(&g, &uv);
    let (s, sin_g, sin_log_f) = latitude_terms(&g, &uv);
    let g_rp = up_jacobian_roll_pitch(roll, pitch);
    let up_rp = up_g * g_rp;
    let sin_rp = sin_g.transpose() * g_rp;
    let up_jac = Matrix2x3::new(
        up_rp[(0, 0)],
        up_rp[(0, 1)],
        up_log_f.x,
        up_rp[(1, 0)],
        up_rp[(1, 1)],
        up_log_f.y,
    );
    let sin_latitude = RowVector3::new(sin_rp[0], sin_rp[1], sin_log_f);
    let cos_latitude = (1.0 - s * s).sqrt();
    (
        PixelField {
            up,
            sin_latitude: s,
            latitude: s.asin(),
        },
        PixelFieldJacobian {
            up: up_jac,
            sin_latitude,
            latitude: sin_latitude / cos_latitude,
        },
    )
}

/// Model fields over a whole image, in the network's layout.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedFields {
    /// Field width.
    pub width: usize,
    /// Field height.
    pub height: usize,
    /// `[2, height, width]`: the x components of every pixel (row-major), then the y.
    pub up_field: Vec<f32>,
    /// `[height, width]`, radians.
    pub latitude_field: Vec<f32>,
}

/// The up and latitude fields of `camera` with up vector `up` at every pixel (`get_up_field`,
/// `get_latitude_field`).
pub fn render_perspective_fields(camera: &FieldCamera, up: &Vector3<f64>) -> RenderedFields {
    let (w, h) = (camera.width, camera.height);
    let n = w * h;
    let mut up_field = vec![0.0f32; 2 * n];
    let mut latitude_field = vec![0.0f32; n];
    for j in 0..h {
        for i in 0..w {
            let k = j * w + i;
            let f = pixel_field(camera, up, i as f64, j as f64);
            up_field[k] = f.up.x as f32;
            up_field[n + k] = f.up.y as f32;
            latitude_field[k] = f.latitude as f32;
        }
    }
    RenderedFields {
        width: w,
        height: h,
        up_field,
        latitude_field,
    }
}

/// The network's outputs for one image (borrowed, row-major, batch dimension dropped).
#[derive(Debug, Clone, Copy)]
pub struct GeoCalibFields<'a> {
    /// How the image became the network input; `size.width x size.height` is the field size.
    pub size: GeoCalibInputSize,
    /// `[2, h, w]`: unit image-plane up vectors (x components, then y).
    pub up_field: &'a [f32],
    /// `[h, w]`, in [0, 1].
    pub up_confidence: &'a [f32],
    /// `[h, w]`, radians.
    pub latitude_field: &'a [f32],
    /// `[h, w]`, in [0, 1].
    pub latitude_confidence: &'a [f32],
}

/// Parameters of the Levenberg-Marquardt solve; the defaults are GeoCalib's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoCalibParams {
    /// Maximum number of steps (GeoCalib: 30).
    pub num_steps: usize,
    /// Initial damping (GeoCalib: 0.1).
    pub initial_lambda: f64,
    /// Huber scale of the up residuals (GeoCalib: 1e-2).
    pub up_loss_scale: f64,
    /// Huber scale of the latitude residuals (GeoCalib: 1e-2).
    pub latitude_loss_scale: f64,
    /// Absolute tolerance of the stopping test on the cost (GeoCalib: 1e-8).
    pub stop_atol: f64,
    /// Relative tolerance of the stopping test (GeoCalib: 1e-8).
    pub stop_rtol: f64,
    /// Use every k-th pixel in both directions (1 = all, as GeoCalib).
    pub pixel_stride: usize,
}

impl Default for GeoCalibParams {
    fn default() -> Self {
        Self {
            num_steps: 30,
            initial_lambda: 0.1,
            up_loss_scale: 1e-2,
            latitude_loss_scale: 1e-2,
            stop_atol: 1e-8,
            stop_rtol: 1e-8,
            pixel_stride: 1,
        }
    }
}

impl GeoCalibParams {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), GravityError> {
        let positive = [
            ("initial_lambda", self.initial_lambda),
            ("up_loss_scale", self.up_loss_scale),
            ("latitude_loss_scale", self.latitude_loss_scale),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(GravityError::InvalidParameter {
                    name,
                    value,
                    reason: "must be finite and > 0",
                });
            }
        }
        for (name, value) in [("stop_atol", self.stop_atol), ("stop_rtol", self.stop_rtol)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(GravityError::InvalidParameter {
                    name,
                    value,
                    reason: "must be finite and >= 0",
                });
            }
        }
        for (name, value) in [
            ("num_steps", self.num_steps),
            ("pixel_stride", self.pixel_stride),
        ] {
            if value == 0 {
                return Err(GravityError::InvalidParameter {
                    name,
                    value: 0.0,
                    reason: "must be >= 1",
                });
            }
        }
        Ok(())
    }
}

/// Why the solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeoCalibStop {
    /// The cost stopped changing (GeoCalib's early stop).
    Converged,
    /// `num_steps` steps were taken.
    MaxSteps,
    /// The damped system was not positive definite; the estimate is the last one.
    CholeskyFailed,
}

/// GeoCalib's calibration of one image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoCalibEstimate {
    /// Roll, radians (GeoCalib's sign: module doc).
    pub roll: f64,
    /// Pitch, radians (positive = optical axis above the horizon).
    pub pitch: f64,
    /// The up direction in the camera frame, OpenCV axes (level camera: (0, -1, 0)).
    pub up_in_camera: UnitVector3<f64>,
    /// Vertical focal length at the network resolution, pixels.
    pub focal_network_px: f64,
    /// Focal length of the original image, pixels.
    pub focal_px: f64,
    /// Cost at the initial estimate.
    pub initial_cost: f64,
    /// Cost at the returned estimate.
    pub final_cost: f64,
    /// Steps taken (GeoCalib's `stop_at`).
    pub steps: usize,
    /// Why the solve ended.
    pub stop: GeoCalibStop,
}

/// One up observation: offset from the principal point, observed unit vector, confidence.
struct UpSample {
    offset: Vector2<f64>,
    obs: Vector2<f64>,
    conf: f64,
}

/// One latitude observation: offset, `sin(observed latitude)`, confidence.
struct LatitudeSample {
    offset: Vector2<f64>,
    sin_obs: f64,
    conf: f64,
}

struct Samples {
    up: Vec<UpSample>,
    latitude: Vec<LatitudeSample>,
}

fn check_len(what: &'static str, data: &[f32], expected: usize) -> Result<(), GravityError> {
    if data.len() == expected {
        Ok(())
    } else {
        Err(GravityError::ShapeMismatch {
            what,
            expected,
            actual: data.len(),
        })
    }
}

fn valid_confidence(c: f32) -> Option<f64> {
    (c.is_finite() && c >= 0.0).then_some(f64::from(c))
}

fn collect_samples(fields: &GeoCalibFields, stride: usize) -> Result<Samples, GravityError> {
    let (w, h) = (fields.size.width, fields.size.height);
    let n = w * h;
    if n == 0 {
        return Err(GravityError::Empty {
            what: "field pixels",
        });
    }
    check_len("up_field", fields.up_field, 2 * n)?;
    check_len("up_confidence", fields.up_confidence, n)?;
    check_len("latitude_field", fields.latitude_field, n)?;
    check_len("latitude_confidence", fields.latitude_confidence, n)?;
    let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
    let mut samples = Samples {
        up: Vec::new(),
        latitude: Vec::new(),
    };
    for j in (0..h).step_by(stride) {
        for i in (0..w).step_by(stride) {
            let k = j * w + i;
            let offset = Vector2::new(i as f64 - cx, j as f64 - cy);
            let (ux, uy) = (fields.up_field[k], fields.up_field[n + k]);
            let up_conf = valid_confidence(fields.up_confidence[k])
                .filter(|_| ux.is_finite() && uy.is_finite());
            if let Some(conf) = up_conf {
                samples.up.push(UpSample {
                    offset,
                    obs: Vector2::new(f64::from(ux), f64::from(uy)),
                    conf,
                });
            }
            let lat = fields.latitude_field[k];
            let lat_conf =
                valid_confidence(fields.latitude_confidence[k]).filter(|_| lat.is_finite());
            if let Some(conf) = lat_conf {
                samples.latitude.push(LatitudeSample {
                    offset,
                    sin_obs: f64::from(lat).sin(),
                    conf,
                });
            }
        }
    }
    let total_confidence: f64 = samples.up.iter().map(|s| s.conf).sum::<f64>()
        + samples.latitude.iter().map(|s| s.conf).sum::<f64>();
    if total_confidence <= 0.0 {
        return Err(GravityError::NoConfidentPixels {
            valid: samples.up.len() + samples.latitude.len(),
        });
    }
    Ok(samples)
}

/// Huber's loss of the squared, pre-scaled residual `t` and its derivative (`huber_loss`).
fn huber(t: f64) -> (f64, f64) {
    if t <= 1.0 {
        (t, 1.0)
    } else {
        let st = (t + HUBER_SQRT_EPS).sqrt();
        (2.0 * st - 1.0, (1.0 / st).max(f64::from(f32::EPSILON)))
    }
}

/// `(a^2 rho(r2 / a^2), rho'(r2 / a^2))` (`scaled_loss`).
fn scaled_huber(r2: f64, scale: f64) -> (f64, f64) {
    let a2 = scale * scale;
    let (loss, d1) = huber(r2 / a2);
    (loss * a2, d1)
}

/// The current estimate: up vector `g` (unit) and focal `f_y`.
#[derive(Clone, Copy)]
struct State {
    g: Vector3<f64>,
    focal: f64,
}

struct Problem<'a> {
    samples: &'a Samples,
    params: &'a GeoCalibParams,
    fx_over_fy: f64,
}

impl Problem<'_> {
    /// `(1 / f_x, 1 / f_y)`.
    fn inverse_focals(&self, state: &State) -> Vector2<f64> {
        Vector2::new(1.0 / (state.focal * self.fx_over_fy), 1.0 / state.focal)
    }

    /// The cost (mean robust up cost + mean robust latitude cost), the gradient
    /// `sum w J^T r` and the Gauss-Newton Hessian `sum w J^T J` in the tangent coordinates
    /// `(d1, d2, dlog f)`.
    fn system(&self, state: &State) -> System {
        let inv = self.inverse_focals(state);
        let basis = householder_basis(&state.g);
        let mut grad = Vector3::zeros();
        let mut hess = Matrix3::zeros();
        let mut up_cost = 0.0;
        for s in &self.samples.up {
            let (up, up_g, up_log_f) = up_terms(&state.g, &s.offset.component_mul(&inv));
            let r = s.obs - up;
            let (loss, d1) = scaled_huber(r.norm_squared(), self.params.up_loss_scale);
            up_cost += s.conf * loss;
            let w = s.conf * d1;
            let j_g = up_g * basis;
            let j = Matrix2x3::new(
                j_g[(0, 0)],
                j_g[(0, 1)],
                up_log_f.x,
                j_g[(1, 0)],
                j_g[(1, 1)],
                up_log_f.y,
            );
            let jt = j.transpose();
            grad += jt * (r * w);
            hess += (jt * w) * j;
        }
        let mut lat_cost = 0.0;
        for s in &self.samples.latitude {
            let (sin, sin_g, sin_log_f) = latitude_terms(&state.g, &s.offset.component_mul(&inv));
            let r = s.sin_obs - sin;
            let (loss, d1) = scaled_huber(r * r, self.params.latitude_loss_scale);
            lat_cost += s.conf * loss;
            let w = s.conf * d1;
            let j_g = basis.transpose() * sin_g;
            let j = Vector3::new(j_g.x, j_g.y, sin_log_f);
            grad += j * (r * w);
            hess += (j * w) * j.transpose();
        }
        System {
            cost: mean(up_cost, self.samples.up.len())
                + mean(lat_cost, self.samples.latitude.len()),
            grad,
            hess,
        }
    }
}

/// The normal equations at one estimate, with its cost.
struct System {
    cost: f64,
    grad: Vector3<f64>,
    hess: Matrix3<f64>,
}

fn mean(sum: f64, count: usize) -> f64 {
    if count == 0 { 0.0 } else { sum / count as f64 }
}

/// GeoCalib's Householder vector of `x` with the last element as pivot
/// (`SphericalManifold.householder_vector`): `(v, beta)` with `(I - beta v v^T) x = |x| e_z`.
fn householder_vector(x: &Vector3<f64>) -> (Vector3<f64>, f64) {
    let mut sigma = x.x * x.x + x.y * x.y;
    if sigma < HOUSEHOLDER_SIGMA_MIN {
        sigma += HOUSEHOLDER_SIGMA_MIN;
    }
    let norm = x.norm();
    let pivot = if x.z < 0.0 {
        x.z - norm
    } else {
        -sigma / (x.z + norm)
    };
    let beta = 2.0 * pivot * pivot / (sigma + pivot * pivot);
    (Vector3::new(x.x / pivot, x.y / pivot, 1.0), beta)
}

/// The tangent basis of the sphere at `x`: the first two columns of `I - beta v v^T`
/// (`SphericalManifold.J_plus`).
fn householder_basis(x: &Vector3<f64>) -> Matrix3x2<f64> {
    let (v, beta) = householder_vector(x);
    let h = Matrix3::identity() - v * v.transpose() * beta;
    h.fixed_columns::<2>(0).into_owned()
}

/// `x [+] delta` on the sphere (`SphericalManifold.plus`), normalised (`Gravity.__init__`).
fn sphere_plus(x: &Vector3<f64>, delta: &Vector2<f64>) -> Vector3<f64> {
    let nd = delta.norm();
    let sinc = if nd < SINC_EPS { 1.0 } else { nd.sin() / nd };
    let e = Vector3::new(sinc * delta.x, sinc * delta.y, nd.cos());
    let (v, beta) = householder_vector(x);
    let y = (e - v * (beta * v.dot(&e))) * x.norm();
    y / y.norm().max(NORMALIZE_EPS)
}

/// Calibrates one image from GeoCalib's fields by Levenberg-Marquardt (module doc).
///
/// Pixels whose field value or confidence is not finite, or whose confidence is negative,
/// are ignored. Errors: empty or mis-shaped fields, no pixel with a positive confidence,
/// invalid parameters, a non-finite estimate.
pub fn solve_geocalib(
    fields: &GeoCalibFields,
    params: &GeoCalibParams,
) -> Result<GeoCalibEstimate, GravityError> {
    params.validate()?;
    let samples = collect_samples(fields, params.pixel_stride)?;
    let size = fields.size;
    let problem = Problem {
        samples: &samples,
        params,
        fx_over_fy: size.fx_over_fy(),
    };
    let h = size.height as f64;
    let focal_min = h / 2.0 / (WIDEST_VFOV_DEG.to_radians() / 2.0).tan();
    let focal_max = h / 2.0 / (NARROWEST_VFOV_DEG.to_radians() / 2.0).tan();

    let mut state = State {
        g: up_from_roll_pitch(0.0, 0.0).into_inner(),
        focal: INITIAL_FOCAL_FRACTION * size.width.max(size.height) as f64,
    };
    let mut system = problem.system(&state);
    let initial_cost = system.cost;
    if !initial_cost.is_finite() {
        return Err(GravityError::NonFiniteEstimate { what: "cost" });
    }
    let mut prev_cost = initial_cost;
    let mut lambda = params.initial_lambda;
    let mut steps = params.num_steps;
    let mut stop = GeoCalibStop::MaxSteps;
    for step in 0..params.num_steps {
        let damping = system
            .hess
            .diagonal()
            .map(|d| (d * lambda).max(DAMPING_FLOOR));
        let Some(chol) = Cholesky::new(system.hess + Matrix3::from_diagonal(&damping)) else {
            steps = step + 1;
            stop = GeoCalibStop::CholeskyFailed;
            break;
        };
        let delta = chol.solve(&system.grad);
        if delta.iter().any(|d| !d.is_finite()) {
            return Err(GravityError::NonFiniteEstimate { what: "step" });
        }
        state = State {
            g: sphere_plus(&state.g, &Vector2::new(delta.x, delta.y)),
            focal: (state.focal * delta.z.exp()).clamp(focal_min, focal_max),
        };
        if state.g.iter().any(|x| !x.is_finite()) || !state.focal.is_finite() {
            return Err(GravityError::NonFiniteEstimate { what: "estimate" });
        }
        // Every step is applied; the system at the new estimate also gives its cost.
        system = problem.system(&state);
        let new_cost = system.cost;
        if !new_cost.is_finite() {
            return Err(GravityError::NonFiniteEstimate { what: "cost" });
        }
        let factor = if new_cost > prev_cost { 10.0 } else { 0.1 };
        lambda = (lambda * factor).clamp(LAMBDA_MIN, LAMBDA_MAX);
        let converged =
            (new_cost - prev_cost).abs() <= params.stop_atol + params.stop_rtol * prev_cost.abs();
        prev_cost = new_cost;
        if converged {
            steps = step + 1;
            stop = GeoCalibStop::Converged;
            break;
        }
    }
    let (roll, pitch) = roll_pitch_from_up(&state.g);
    Ok(GeoCalibEstimate {
        roll,
        pitch,
        up_in_camera: UnitVector3::new_normalize(state.g),
        focal_network_px: state.focal,
        focal_px: size.focal_to_original(state.focal),
        initial_cost,
        final_cost: prev_cost,
        steps,
        stop,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// A standard normal sample (Box-Muller).
    fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
        let u1: f64 = rng.random::<f64>().max(1e-300);
        let u2: f64 = rng.random();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }

    struct Synthetic {
        size: GeoCalibInputSize,
        up_field: Vec<f32>,
        up_confidence: Vec<f32>,
        latitude_field: Vec<f32>,
        latitude_confidence: Vec<f32>,
    }

    impl Synthetic {
        fn fields(&self) -> GeoCalibFields<'_> {
            GeoCalibFields {
                size: self.size,
                up_field: &self.up_field,
                up_confidence: &self.up_confidence,
                latitude_field: &self.latitude_field,
                latitude_confidence: &self.latitude_confidence,
            }
        }
    }

    /// Noise of the synthetic fields.
    struct Noise {
        seed: u64,
        /// Standard deviation of the up direction's angle, radians.
        up_sigma: f64,
        /// Standard deviation of the latitude, radians.
        latitude_sigma: f64,
        /// `(row0, col0, rows, cols)` of a block of random values with confidence 0.02.
        outlier_block: Option<(usize, usize, usize, usize)>,
    }

    fn synthesize(
        size: GeoCalibInputSize,
        roll: f64,
        pitch: f64,
        focal: f64,
        noise: Option<&Noise>,
    ) -> Synthetic {
        let camera = size.camera(focal);
        let clean = render_perspective_fields(&camera, &up_from_roll_pitch(roll, pitch));
        let n = size.width * size.height;
        let mut s = Synthetic {
            size,
            up_field: clean.up_field,
            up_confidence: vec![1.0; n],
            latitude_field: clean.latitude_field,
            latitude_confidence: vec![1.0; n],
        };
        let Some(noise) = noise else { return s };
        let mut rng = ChaCha8Rng::seed_from_u64(noise.seed);
        for k in 0..n {
            let (x, y) = (f64::from(s.up_field[k]), f64::from(s.up_field[n + k]));
            let (sa, ca) = (noise.up_sigma * gaussian(&mut rng)).sin_cos();
            s.up_field[k] = (ca * x - sa * y) as f32;
            s.up_field[n + k] = (sa * x + ca * y) as f32;
            s.latitude_field[k] += (noise.latitude_sigma * gaussian(&mut rng)) as f32;
            s.up_confidence[k] = rng.random_range(0.5..1.0);
            s.latitude_confidence[k] = rng.random_range(0.5..1.0);
        }
        if let Some((r0, c0, rows, cols)) = noise.outlier_block {
            for j in r0..r0 + rows {
                for i in c0..c0 + cols {
                    let k = j * size.width + i;
                    let a: f64 = rng.random_range(-PI..PI);
                    s.up_field[k] = a.cos() as f32;
                    s.up_field[n + k] = a.sin() as f32;
                    s.latitude_field[k] = rng.random_range(-1.2..1.2);
                    s.up_confidence[k] = 0.02;
                    s.latitude_confidence[k] = 0.02;
                }
            }
        }
        s
    }

    /// `(|roll error|, |pitch error|, |relative focal error|)`.
    fn errors(e: &GeoCalibEstimate, roll: f64, pitch: f64, focal: f64) -> (f64, f64, f64) {
        (
            (e.roll - roll).abs(),
            (e.pitch - pitch).abs(),
            (e.focal_network_px / focal - 1.0).abs(),
        )
    }

    const W: usize = 320;
    const H: usize = 224;

    #[test]
    fn input_sizes_follow_geocalib_preprocessing() {
        // (W, H) -> (resized w, h, crop left, top, network w, h)
        let cases = [
            ((640, 480), (426, 320, 5, 0, 416, 320)),
            ((480, 640), (320, 426, 0, 5, 320, 416)),
            ((1920, 1080), (568, 320, 12, 0, 544, 320)),
            ((518, 392), (422, 320, 3, 0, 416, 320)),
            ((320, 320), (320, 320, 0, 0, 320, 320)),
            ((1, 1), (320, 320, 0, 0, 320, 320)),
        ];
        for ((w, h), (rw, rh, cl, ct, nw, nh)) in cases {
            let s = geocalib_input_size(w, h).unwrap();
            assert_eq!(
                (
                    s.resized_width,
                    s.resized_height,
                    s.crop_left,
                    s.crop_top,
                    s.width,
                    s.height
                ),
                (rw, rh, cl, ct, nw, nh),
                "{w}x{h}"
            );
            assert_eq!((s.original_width, s.original_height), (w, h));
            assert_eq!(s.width % GEOCALIB_MULTIPLE, 0);
            assert_eq!(s.height % GEOCALIB_MULTIPLE, 0);
        }
        let s = geocalib_input_size(640, 480).unwrap();
        assert_relative_eq!(s.scale_x(), 426.0 / 640.0);
        assert_relative_eq!(s.scale_y(), 320.0 / 480.0);
        assert_relative_eq!(s.fx_over_fy(), (426.0 / 640.0) / (320.0 / 480.0));
        assert_relative_eq!(s.focal_to_original(300.0), 450.0);
        assert_eq!(
            geocalib_input_size(0, 10),
            Err(GravityError::Empty {
                what: "image pixels"
            })
        );
        assert!(geocalib_input_size(10, 0).is_err());
    }

    use approx::assert_relative_eq;

    #[test]
    fn roll_and_pitch_follow_geocalib_and_the_camera_rotation() {
        assert_relative_eq!(
            up_from_roll_pitch(0.0, 0.0).into_inner(),
            Vector3::new(0.0, -1.0, 0.0)
        );
        let level_up = Vector3::new(0.0, -1.0, 0.0);
        for (roll, pitch) in [(0.3, -0.2), (-0.7, 0.5), (2.5, 0.1), (-2.9, -1.2)] {
            // Pitch about the level x axis, then roll about the camera's own optical axis.
            let level_from_camera = Rotation3::from_axis_angle(&Vector3::x_axis(), pitch)
                * Rotation3::from_axis_angle(&Vector3::z_axis(), roll);
            let up = level_from_camera.inverse() * level_up;
            assert_relative_eq!(
                up,
                up_from_roll_pitch(roll, pitch).into_inner(),
                epsilon = 1e-12
            );
            let (r, p) = roll_pitch_from_up(&(up * 3.0));
            assert_relative_eq!(r, roll, epsilon = 1e-12);
            assert_relative_eq!(p, pitch, epsilon = 1e-12);
        }
        // A positive roll leans the up vector to -x; a positive pitch raises the optical axis:
        // the up vector then has a positive z (it points forward, towards the scene).
        assert!(up_from_roll_pitch(0.2, 0.0).x < 0.0);
        assert!(up_from_roll_pitch(0.0, 0.2).z > 0.0);
        let tilted_up = Rotation3::from_axis_angle(&Vector3::x_axis(), 0.2) * Vector3::z();
        assert!(
            tilted_up.y < 0.0,
            "optical axis above the horizon (y is down)"
        );
    }

    #[test]
    fn jacobians_match_central_differences() {
        let camera = FieldCamera {
            width: W,
            height: H,
            focal: 230.0,
            fx_over_fy: 0.9984375,
        };
        let eps = 1e-6;
        let mut worst: f64 = 0.0;
        for (roll, pitch) in [(0.0, 0.0), (0.3, -0.4), (-1.1, 0.9), (2.6, -0.2)] {
            for (x, y) in [(0.0, 0.0), (319.0, 223.0), (160.0, 112.0), (17.0, 200.0)] {
                let (_, jac) = pixel_field_jacobian(&camera, roll, pitch, x, y);
                let eval = |dr: f64, dp: f64, dlf: f64| {
                    let cam = FieldCamera {
                        focal: camera.focal * dlf.exp(),
                        ..camera
                    };
                    pixel_field(&cam, &up_from_roll_pitch(roll + dr, pitch + dp), x, y)
                };
                for c in 0..3 {
                    let mut d = [0.0; 3];
                    d[c] = eps;
                    let plus = eval(d[0], d[1], d[2]);
                    let minus = eval(-d[0], -d[1], -d[2]);
                    let up = (plus.up - minus.up) / (2.0 * eps);
                    let sin = (plus.sin_latitude - minus.sin_latitude) / (2.0 * eps);
                    let lat = (plus.latitude - minus.latitude) / (2.0 * eps);
                    let diffs = [
                        up.x - jac.up[(0, c)],
                        up.y - jac.up[(1, c)],
                        sin - jac.sin_latitude[c],
                        lat - jac.latitude[c],
                    ];
                    for diff in diffs {
                        worst = worst.max(diff.abs());
                    }
                }
            }
        }
        eprintln!("worst Jacobian deviation from central differences: {worst:.2e}");
        assert!(worst < 1e-7, "worst {worst}");
    }

    #[test]
    fn sphere_update_and_its_basis_agree() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut points = vec![
            Vector3::new(0.0, -1.0, 0.0),
            Vector3::new(0.0, 0.0, -1.0),
            Vector3::new(0.0, 0.0, 1.0),
        ];
        for _ in 0..10 {
            points.push(Vector3::new(
                gaussian(&mut rng),
                gaussian(&mut rng),
                gaussian(&mut rng),
            ));
        }
        for x in points {
            let x = x.normalize();
            let (v, beta) = householder_vector(&x);
            let reflected = x - v * (beta * v.dot(&x));
            assert_relative_eq!(reflected, Vector3::z(), epsilon = 1e-6);
            assert_relative_eq!(sphere_plus(&x, &Vector2::zeros()), x, epsilon = 1e-6);
            let b = householder_basis(&x);
            assert!((b.transpose() * b - Matrix2::identity()).norm() < 1e-6);
            assert!((b.transpose() * x).norm() < 1e-3);
            let eps = 1e-6;
            for c in 0..2 {
                let mut d = Vector2::zeros();
                d[c] = eps;
                let fd = (sphere_plus(&x, &d) - sphere_plus(&x, &-d)) / (2.0 * eps);
                assert_relative_eq!(fd, b.column(c).into_owned(), epsilon = 1e-6);
            }
        }
    }

    #[test]
    fn noise_free_fields_give_back_their_camera() {
        let size = GeoCalibInputSize::unscaled(W, H);
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        for (roll, pitch, focal) in [
            (0.15, -0.25, 250.0),
            (-0.3, 0.2, 180.0),
            (0.05, 0.4, 400.0),
            (0.0, 0.0, 224.0),
            (0.6, -0.6, 300.0),
        ] {
            let s = synthesize(size, roll, pitch, focal, None);
            let e = solve_geocalib(&s.fields(), &GeoCalibParams::default()).unwrap();
            let (er, ep, ef) = errors(&e, roll, pitch, focal);
            eprintln!(
                "noise-free r={roll} p={pitch} f={focal}: err roll {er:.1e} pitch {ep:.1e} focal \
                 {ef:.1e}, {} steps ({:?}), cost {:.2e} -> {:.2e}",
                e.steps, e.stop, e.initial_cost, e.final_cost
            );
            worst = (worst.0.max(er), worst.1.max(ep), worst.2.max(ef));
            assert_relative_eq!(
                e.up_in_camera.into_inner(),
                up_from_roll_pitch(roll, pitch).into_inner(),
                epsilon = 1e-6
            );
            assert!(e.final_cost < e.initial_cost || e.initial_cost < 1e-12);
            assert_relative_eq!(e.focal_px, e.focal_network_px);
        }
        assert!(
            worst.0 < 1e-6 && worst.1 < 1e-6 && worst.2 < 1e-6,
            "{worst:?}"
        );
    }

    #[test]
    fn noisy_fields_with_an_outlier_block_give_back_their_camera() {
        let size = GeoCalibInputSize::unscaled(W, H);
        let (roll, pitch, focal) = (0.15, -0.25, 250.0);
        let noise = Noise {
            seed: 17,
            up_sigma: 0.05,
            latitude_sigma: 0.02,
            outlier_block: Some((20, 200, 60, 80)),
        };
        let s = synthesize(size, roll, pitch, focal, Some(&noise));
        for (stride, tol_angle, tol_focal) in [(1, 2e-3, 5e-3), (2, 3e-3, 1e-2), (4, 5e-3, 2e-2)] {
            let params = GeoCalibParams {
                pixel_stride: stride,
                ..GeoCalibParams::default()
            };
            let e = solve_geocalib(&s.fields(), &params).unwrap();
            let (er, ep, ef) = errors(&e, roll, pitch, focal);
            eprintln!(
                "noisy 320x224, stride {stride}: {} steps ({:?}), err roll {er:.2e} \
                 pitch {ep:.2e} rad, focal {ef:.2e} rel, cost {:.3e} -> {:.3e}",
                e.steps, e.stop, e.initial_cost, e.final_cost
            );
            assert!(
                er < tol_angle && ep < tol_angle,
                "stride {stride}: {er} {ep}"
            );
            assert!(ef < tol_focal, "stride {stride}: {ef}");
        }
    }

    #[test]
    fn a_level_camera_gives_minus_y() {
        let size = GeoCalibInputSize::unscaled(W, H);
        let s = synthesize(size, 0.0, 0.0, 260.0, None);
        let e = solve_geocalib(&s.fields(), &GeoCalibParams::default()).unwrap();
        assert_relative_eq!(
            e.up_in_camera.into_inner(),
            Vector3::new(0.0, -1.0, 0.0),
            epsilon = 1e-7
        );
        assert!(e.roll.abs() < 1e-7 && e.pitch.abs() < 1e-7);
    }

    #[test]
    fn a_camera_looking_down_has_negative_pitch_and_up_z() {
        // World: y down (a level OpenCV camera's frame). The camera's optical axis is tilted
        // 20 degrees below the horizon: its z axis has a positive (downward) y component.
        let tilt = 20f64.to_radians();
        let level_from_camera = Rotation3::from_axis_angle(&Vector3::x_axis(), -tilt);
        let forward = level_from_camera * Vector3::z();
        assert!(forward.y > 0.0, "looking down");
        let up = level_from_camera.inverse() * Vector3::new(0.0, -1.0, 0.0);
        assert!(up.z < 0.0);
        let size = GeoCalibInputSize::unscaled(W, H);
        let camera = size.camera(240.0);
        let clean = render_perspective_fields(&camera, &up);
        let (cx, cy) = camera.principal_point();
        let centre = cy as usize * W + cx as usize;
        assert!(
            clean.latitude_field[centre] < 0.0,
            "principal ray below the horizon"
        );
        let n = W * H;
        let ones = vec![1.0f32; n];
        let fields = GeoCalibFields {
            size,
            up_field: &clean.up_field,
            up_confidence: &ones,
            latitude_field: &clean.latitude_field,
            latitude_confidence: &ones,
        };
        let e = solve_geocalib(&fields, &GeoCalibParams::default()).unwrap();
        assert!(e.up_in_camera.z < 0.0);
        assert_relative_eq!(e.pitch, -tilt, epsilon = 1e-6);
        assert!(e.roll.abs() < 1e-6);
        assert_relative_eq!(e.up_in_camera.into_inner(), up, epsilon = 1e-6);
    }

    #[test]
    fn focal_maps_back_to_the_original_image() {
        let size = geocalib_input_size(640, 480).unwrap();
        let (roll, pitch, focal) = (-0.1, 0.12, 300.0);
        let s = synthesize(size, roll, pitch, focal, None);
        let e = solve_geocalib(&s.fields(), &GeoCalibParams::default()).unwrap();
        let (er, ep, ef) = errors(&e, roll, pitch, focal);
        assert!(er < 1e-6 && ep < 1e-6 && ef < 1e-6, "{er} {ep} {ef}");
        assert_relative_eq!(e.focal_px, 300.0 * 480.0 / 320.0, max_relative = 1e-6);
    }

    #[test]
    fn focal_stays_within_geocalib_fields_of_view() {
        // A 1-degree vertical field of view: GeoCalib clamps the focal at the 5-degree one.
        let size = GeoCalibInputSize::unscaled(W, H);
        let focal = H as f64 / 2.0 / 0.5f64.to_radians().tan();
        let s = synthesize(size, 0.1, -0.1, focal, None);
        let e = solve_geocalib(&s.fields(), &GeoCalibParams::default()).unwrap();
        let focal_max = H as f64 / 2.0 / 2.5f64.to_radians().tan();
        assert!(e.focal_network_px <= focal_max * (1.0 + 1e-12));
        assert!(e.focal_network_px > 0.5 * focal_max);
    }

    #[test]
    fn non_finite_pixels_are_ignored() {
        let size = GeoCalibInputSize::unscaled(W, H);
        let noise = Noise {
            seed: 5,
            up_sigma: 0.03,
            latitude_sigma: 0.01,
            outlier_block: None,
        };
        let mut nan = synthesize(size, 0.2, 0.1, 270.0, Some(&noise));
        let mut zero = synthesize(size, 0.2, 0.1, 270.0, Some(&noise));
        let n = W * H;
        for j in 100..150 {
            for i in 30..120 {
                let k = j * W + i;
                nan.up_field[k] = f32::NAN;
                nan.latitude_field[k] = f32::INFINITY;
                zero.up_confidence[k] = 0.0;
                zero.latitude_confidence[k] = 0.0;
                // Values the zero confidence must neutralise.
                zero.up_field[n + k] = 1.0;
                zero.up_field[k] = 0.0;
            }
        }
        nan.up_confidence[3] = f32::NAN;
        zero.up_confidence[3] = 0.0;
        let params = GeoCalibParams::default();
        let a = solve_geocalib(&nan.fields(), &params).unwrap();
        let b = solve_geocalib(&zero.fields(), &params).unwrap();
        assert_relative_eq!(a.roll, b.roll, epsilon = 1e-9);
        assert_relative_eq!(a.pitch, b.pitch, epsilon = 1e-9);
        assert_relative_eq!(a.focal_network_px, b.focal_network_px, max_relative = 1e-9);
        assert!(a.roll.is_finite() && (a.roll - 0.2).abs() < 5e-3);
    }

    #[test]
    fn bad_inputs_give_typed_errors() {
        let params = GeoCalibParams::default();
        let size = GeoCalibInputSize::unscaled(W, H);
        let s = synthesize(size, 0.0, 0.0, 250.0, None);

        let empty = GeoCalibFields {
            size: GeoCalibInputSize::unscaled(0, 0),
            up_field: &[],
            up_confidence: &[],
            latitude_field: &[],
            latitude_confidence: &[],
        };
        assert_eq!(
            solve_geocalib(&empty, &params),
            Err(GravityError::Empty {
                what: "field pixels"
            })
        );

        let short = GeoCalibFields {
            up_confidence: &s.up_confidence[1..],
            ..s.fields()
        };
        assert_eq!(
            solve_geocalib(&short, &params),
            Err(GravityError::ShapeMismatch {
                what: "up_confidence",
                expected: W * H,
                actual: W * H - 1
            })
        );
        let half_up = GeoCalibFields {
            up_field: &s.up_field[..W * H],
            ..s.fields()
        };
        assert!(matches!(
            solve_geocalib(&half_up, &params),
            Err(GravityError::ShapeMismatch {
                what: "up_field",
                ..
            })
        ));

        let zeros = vec![0.0f32; W * H];
        let weightless = GeoCalibFields {
            up_confidence: &zeros,
            latitude_confidence: &zeros,
            ..s.fields()
        };
        assert_eq!(
            solve_geocalib(&weightless, &params),
            Err(GravityError::NoConfidentPixels { valid: 2 * W * H })
        );

        let nans = vec![f32::NAN; 2 * W * H];
        let all_nan = GeoCalibFields {
            up_field: &nans,
            latitude_field: &nans[..W * H],
            ..s.fields()
        };
        assert_eq!(
            solve_geocalib(&all_nan, &params),
            Err(GravityError::NoConfidentPixels { valid: 0 })
        );

        for bad in [
            GeoCalibParams {
                num_steps: 0,
                ..params
            },
            GeoCalibParams {
                pixel_stride: 0,
                ..params
            },
            GeoCalibParams {
                initial_lambda: 0.0,
                ..params
            },
            GeoCalibParams {
                up_loss_scale: f64::NAN,
                ..params
            },
            GeoCalibParams {
                stop_rtol: -1.0,
                ..params
            },
        ] {
            assert!(matches!(
                solve_geocalib(&s.fields(), &bad),
                Err(GravityError::InvalidParameter { .. })
            ));
        }
    }

    #[test]
    fn one_pixel_does_not_panic() {
        let fields = GeoCalibFields {
            size: GeoCalibInputSize::unscaled(1, 1),
            up_field: &[0.1, -0.99],
            up_confidence: &[0.9],
            latitude_field: &[-0.2],
            latitude_confidence: &[0.8],
        };
        match solve_geocalib(&fields, &GeoCalibParams::default()) {
            Ok(e) => {
                assert!(e.roll.is_finite() && e.pitch.is_finite());
                assert!(e.focal_network_px.is_finite() && e.focal_network_px > 0.0);
                assert!(e.roll.abs() <= PI && e.pitch.abs() <= FRAC_PI_2);
            }
            Err(err) => assert!(matches!(err, GravityError::NonFiniteEstimate { .. })),
        }
    }

    #[test]
    fn the_solve_is_deterministic() {
        let size = GeoCalibInputSize::unscaled(W, H);
        let noise = Noise {
            seed: 9,
            up_sigma: 0.05,
            latitude_sigma: 0.02,
            outlier_block: Some((0, 0, 30, 30)),
        };
        let s = synthesize(size, -0.2, 0.3, 200.0, Some(&noise));
        let a = solve_geocalib(&s.fields(), &GeoCalibParams::default()).unwrap();
        let b = solve_geocalib(&s.fields(), &GeoCalibParams::default()).unwrap();
        assert_eq!(a, b);
    }
}
