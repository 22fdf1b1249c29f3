//! The gravity direction of a chunk in its reference frame (camera 0), from the source that
//! `gravity.source` names (method.md §1.2):
//! - `odom`: the odometry frame's -z (REP-105), `reference_from_odom = inv(odom_from_camera_0)`;
//! - `imu`: the accelerometer samples stamped within the chunk's window (widened by
//!   [`IMU_WINDOW_MARGIN_NS`] on each side, so a one-view chunk has samples), each rotated
//!   into odom by TF at its own stamp (`frames.odom` <- the IMU's frame), then averaged; a
//!   sample whose transform is missing is left out;
//! - `upright`: the consensus of the cameras' down axes;
//! - `geocalib`: per photo, GeoCalib's network (behind [`GravityNet`]) on the photo resized
//!   so its short side is 320 px and centre-cropped to multiples of 32, then the
//!   Levenberg-Marquardt solve of [`solve_geocalib`] for the camera's up vector; the authors'
//!   spherical medoid of the negated up vectors rotated into camera 0
//!   ([`down_from_geocalib_estimates`]).

use super::stamped_buffer::StampedBuffer;
use super::tf_buffer::{TfBuffer, TfError};
use crate::params::GravitySource;
use fpl_core::frames::rigid::Rigid3;
use fpl_core::gravity::{
    GeoCalibFields, GeoCalibParams, GravityError, ImuParams, UprightParams,
    down_from_geocalib_estimates, down_from_imu, down_from_odometry, down_from_upright_cameras,
    geocalib_input_size, solve_geocalib,
};
use fpl_core::tensor::{ModelError, TensorF32, check_shape, rgb_to_chw};
use nalgebra::{Rotation3, UnitVector3, Vector3};

/// IMU samples this long before the first and after the last view count for a chunk.
pub const IMU_WINDOW_MARGIN_NS: i64 = 500_000_000;

/// One accelerometer sample as received.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuSample {
    /// The IMU's frame (`header.frame_id`, without a leading `/`).
    pub frame_id: String,
    /// Specific force in that frame, m/s^2 (points up at rest).
    pub linear_acceleration_mps2: Vector3<f64>,
}

/// What the gravity step needs of a chunk.
#[derive(Clone, Copy)]
pub struct GravityInput<'a> {
    /// The source.
    pub source: GravitySource,
    /// Each view's camera in odom, in view order (at least one).
    pub odom_from_cameras: &'a [Rigid3],
    /// Each view's camera in the reference frame.
    pub reference_from_cameras: &'a [Rigid3],
    /// First and last view stamps.
    pub window_ns: (i64, i64),
    /// The odometry frame id.
    pub odom_frame: &'a str,
    /// The chunk's photos, in view order (empty for depth views).
    pub photos: &'a [image::RgbImage],
    /// GeoCalib's network, when `gravity.source: geocalib`.
    pub gravity_net: Option<&'a std::sync::Mutex<Box<dyn super::models::GravityNet>>>,
    /// Seed of the network's random inputs.
    pub seed: u64,
}

/// Why a chunk has no gravity direction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GravityStepError {
    /// The chunk has no views.
    #[error("no views")]
    NoViews,
    /// The source is not implemented.
    #[error("gravity.source {0} is not implemented yet")]
    NotImplemented(GravitySource),
    /// No IMU sample falls in the chunk's window.
    #[error("no IMU samples in the chunk window")]
    NoImuSamples,
    /// IMU samples exist but none can be put into the odometry frame.
    #[error("none of {in_window} IMU samples in the chunk window has a transform: {source}")]
    NoImuTransform {
        /// Samples in the window.
        in_window: usize,
        /// The last lookup's error.
        #[source]
        source: TfError,
    },
    /// The gravity estimator failed.
    #[error(transparent)]
    Estimate(#[from] GravityError),
    /// `gravity.source: geocalib` without photos or without its network.
    #[error("gravity.source geocalib needs photos and GeoCalib's network")]
    NoGeoCalibInput,
    /// GeoCalib's network failed or gave outputs outside its contract.
    #[error("photo {index}: {source}")]
    Model {
        /// The photo.
        index: usize,
        /// What went wrong.
        #[source]
        source: ModelError,
    },
}

/// The down direction in the reference frame.
pub fn chunk_gravity(
    input: &GravityInput<'_>,
    imu: &StampedBuffer<ImuSample>,
    tf: &TfBuffer,
) -> Result<UnitVector3<f64>, GravityStepError> {
    let odom_from_reference = input
        .odom_from_cameras
        .first()
        .ok_or(GravityStepError::NoViews)?;
    let reference_from_odom = odom_from_reference.rotation.inverse().to_rotation_matrix();
    match input.source {
        GravitySource::Odom => Ok(down_from_odometry(&reference_from_odom)?),
        GravitySource::Imu => imu_gravity(input, &reference_from_odom, imu, tf),
        GravitySource::Upright => {
            let rotations: Vec<Rotation3<f64>> = input
                .reference_from_cameras
                .iter()
                .map(|p| p.rotation.to_rotation_matrix())
                .collect();
            Ok(down_from_upright_cameras(
                &rotations,
                &UprightParams::default(),
            )?)
        }
        GravitySource::Geocalib => geocalib_gravity(input),
    }
}

/// One photo as GeoCalib's input: resized (short side 320), centre-cropped, [1, 3, h, w].
fn geocalib_tensor(
    photo: &image::RgbImage,
) -> Result<(TensorF32, fpl_core::gravity::GeoCalibInputSize), GravityError> {
    let size = geocalib_input_size(photo.width() as usize, photo.height() as usize)?;
    let to_u32 = |v: usize| u32::try_from(v).unwrap_or(u32::MAX);
    let resized = image::imageops::resize(
        photo,
        to_u32(size.resized_width),
        to_u32(size.resized_height),
        image::imageops::FilterType::Triangle,
    );
    let cropped = image::imageops::crop_imm(
        &resized,
        to_u32(size.crop_left),
        to_u32(size.crop_top),
        to_u32(size.width),
        to_u32(size.height),
    )
    .to_image();
    Ok((rgb_to_chw(&cropped), size))
}

/// A `[1, h, w]` or `[1, 1, h, w]` field output.
fn scalar_field<'a>(
    outputs: &'a fpl_core::tensor::NamedTensors,
    name: &'static str,
    h: usize,
    w: usize,
) -> Result<&'a [f32], ModelError> {
    let t = outputs.require("geocalib", name)?;
    if t.shape.len() == 3 {
        check_shape(
            "geocalib",
            name,
            t,
            &[Some(1), Some(h), Some(w)],
            &format!("[1, {h}, {w}]"),
        )?;
    } else {
        check_shape(
            "geocalib",
            name,
            t,
            &[Some(1), Some(1), Some(h), Some(w)],
            &format!("[1, 1, {h}, {w}]"),
        )?;
    }
    Ok(&t.data)
}

/// GeoCalib per photo, then the medoid in camera 0.
fn geocalib_gravity(input: &GravityInput<'_>) -> Result<UnitVector3<f64>, GravityStepError> {
    let net = input.gravity_net.ok_or(GravityStepError::NoGeoCalibInput)?;
    if input.photos.is_empty() {
        return Err(GravityStepError::NoGeoCalibInput);
    }
    let mut net = net
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let params = GeoCalibParams::default();
    let mut estimates = Vec::with_capacity(input.photos.len());
    for (index, photo) in input.photos.iter().enumerate() {
        let (tensor, size) = geocalib_tensor(photo)?;
        let model = |source| GravityStepError::Model { index, source };
        let outputs = net.run(&tensor, input.seed).map_err(model)?;
        let (h, w) = (size.height, size.width);
        let up = outputs.require("geocalib", "up_field").map_err(model)?;
        check_shape(
            "geocalib",
            "up_field",
            up,
            &[Some(1), Some(2), Some(h), Some(w)],
            &format!("[1, 2, {h}, {w}]"),
        )
        .map_err(model)?;
        let latitude_field = scalar_field(&outputs, "latitude_field", h, w).map_err(model)?;
        let fields = GeoCalibFields {
            size,
            up_field: &up.data,
            up_confidence: scalar_field(&outputs, "up_confidence", h, w).map_err(model)?,
            latitude_field,
            latitude_confidence: scalar_field(&outputs, "latitude_confidence", h, w)
                .map_err(model)?,
        };
        estimates.push(solve_geocalib(&fields, &params)?);
    }
    let rotations: Vec<Rotation3<f64>> = input
        .reference_from_cameras
        .iter()
        .map(|p| p.rotation.to_rotation_matrix())
        .collect();
    Ok(down_from_geocalib_estimates(&estimates, &rotations)?)
}

/// IMU gravity: samples in the window, rotated into odom, then into the reference frame.
fn imu_gravity(
    input: &GravityInput<'_>,
    reference_from_odom: &Rotation3<f64>,
    imu: &StampedBuffer<ImuSample>,
    tf: &TfBuffer,
) -> Result<UnitVector3<f64>, GravityStepError> {
    let (first, last) = input.window_ns;
    let from = first.saturating_sub(IMU_WINDOW_MARGIN_NS);
    let to = last.saturating_add(IMU_WINDOW_MARGIN_NS);
    let mut in_window = 0usize;
    let mut last_error = None;
    let mut samples_in_odom = Vec::new();
    for (stamp_ns, sample) in imu.range(from, to) {
        in_window += 1;
        match tf.lookup(input.odom_frame, &sample.frame_id, stamp_ns) {
            Ok(odom_from_imu) => {
                samples_in_odom.push(odom_from_imu.rotation * sample.linear_acceleration_mps2)
            }
            Err(e) => last_error = Some(e),
        }
    }
    if samples_in_odom.is_empty() {
        return Err(match last_error {
            Some(source) if in_window > 0 => GravityStepError::NoImuTransform { in_window, source },
            _ => GravityStepError::NoImuSamples,
        });
    }
    Ok(down_from_imu(
        &samples_in_odom,
        reference_from_odom,
        &ImuParams::default(),
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tf_buffer::{TfBufferConfig, TfKind};
    use approx::assert_relative_eq;
    use fpl_msgs::geometry_msgs::TransformStamped;

    /// A camera looking along odom +x, level: optical z = odom x, optical y = odom -z.
    fn level_camera() -> Rigid3 {
        let r = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
            0.0, 0.0, 1.0, //
            -1.0, 0.0, 0.0, //
            0.0, -1.0, 0.0,
        ));
        Rigid3::from_parts(
            nalgebra::Translation3::new(1.0, 2.0, 0.5),
            nalgebra::UnitQuaternion::from_rotation_matrix(&r),
        )
    }

    fn input<'a>(
        source: GravitySource,
        odom: &'a [Rigid3],
        reference: &'a [Rigid3],
    ) -> GravityInput<'a> {
        GravityInput {
            source,
            odom_from_cameras: odom,
            reference_from_cameras: reference,
            window_ns: (1_000_000_000, 2_000_000_000),
            odom_frame: "odom",
            photos: &[],
            gravity_net: None,
            seed: 0,
        }
    }

    #[test]
    fn odom_down_is_camera_plus_y_for_a_level_camera() {
        let odom = [level_camera()];
        let reference = [Rigid3::identity()];
        let tf = TfBuffer::new(TfBufferConfig::default()).unwrap();
        let imu = StampedBuffer::new(1, 1);
        let down =
            chunk_gravity(&input(GravitySource::Odom, &odom, &reference), &imu, &tf).unwrap();
        assert_relative_eq!(down.into_inner(), Vector3::y(), epsilon = 1e-12);
        let up =
            chunk_gravity(&input(GravitySource::Upright, &odom, &reference), &imu, &tf).unwrap();
        assert_relative_eq!(up.into_inner(), Vector3::y(), epsilon = 1e-12);
    }

    #[test]
    fn imu_samples_through_tf() {
        let odom = [level_camera()];
        let reference = [Rigid3::identity()];
        let mut tf = TfBuffer::new(TfBufferConfig::default()).unwrap();
        let mut t = TransformStamped::default();
        t.header.frame_id = "odom".into();
        t.child_frame_id = "imu".into();
        tf.insert(&t, TfKind::Static).unwrap();
        let mut imu = StampedBuffer::new(10_000_000_000, 100);
        let no_samples = chunk_gravity(&input(GravitySource::Imu, &odom, &reference), &imu, &tf);
        assert_eq!(no_samples.unwrap_err(), GravityStepError::NoImuSamples);
        imu.insert(
            1_500_000_000,
            ImuSample {
                frame_id: "imu".into(),
                linear_acceleration_mps2: Vector3::new(0.0, 0.0, 9.81),
            },
        );
        let down = chunk_gravity(&input(GravitySource::Imu, &odom, &reference), &imu, &tf).unwrap();
        assert_relative_eq!(down.into_inner(), Vector3::y(), epsilon = 1e-9);
        imu.insert(
            1_600_000_000,
            ImuSample {
                frame_id: "elsewhere".into(),
                linear_acceleration_mps2: Vector3::new(0.0, 0.0, 9.81),
            },
        );
        // The sample without a transform is left out.
        assert!(chunk_gravity(&input(GravitySource::Imu, &odom, &reference), &imu, &tf).is_ok());
    }
}
