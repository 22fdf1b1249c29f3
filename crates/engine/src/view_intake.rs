//! Turns depth images into views: each is paired with the latest CameraInfo and with
//! `odom_from_camera` from the TF buffer at the image stamp (`frames.odom` <- the image's
//! `header.frame_id`).
//!
//! Transforms often arrive after the image they belong to (odometry published a few ms
//! later). Like tf2's `MessageFilter`, an image whose transform is not there yet (unknown
//! frame, no path, or a stamp past the newest transform) waits, in arrival order, for up to
//! `tf.message_wait_s` of receive time and is retried after every TF message; a later image
//! queues behind it so views stay in stamp order. The queue is bounded
//! ([`MAX_WAITING_IMAGES`]). An image that cannot become a view is reported with its reason
//! and skipped; nothing here panics on bad input.
//!
//! Photos for the learned backends (`reconstruction.backend: pi3 | vggt`) need no CameraInfo
//! and no odometry: a photo takes `odom_from_camera` from TF when TF has it (a robot), and
//! otherwise, once its wait is over or when TF holds no frame at all (a photo collection),
//! becomes a view with the identity pose and `odometry: false`.

use super::sensor_decode::{
    depth_from_image, intrinsics_from_camera_info, photo_from_compressed, photo_from_image,
};
use super::tf_buffer::{TfBuffer, TfError};
use fpl_core::frames::rigid::Rigid3;
use fpl_msgs::sensor_msgs::{CameraInfo, CompressedImage, Image};
use fpl_msgs::std_msgs::Header;
use fpl_reconstruction::{DepthImage, PinholeIntrinsics, ReconstructionError};
use image::RgbImage;
use std::collections::VecDeque;
use thiserror::Error;

/// The most depth images waiting for their transform.
pub const MAX_WAITING_IMAGES: usize = 32;

/// What a view carries into the reconstruction.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewPayload {
    /// The image data.
    pub data: ViewData,
    /// The camera optical frame (the image's `header.frame_id`, without a leading `/`).
    pub camera_frame: String,
    /// Whether `odom_from_camera` came from TF (false: a photo without odometry, identity).
    pub odometry: bool,
}

/// A view's image: depth with its calibration, or a photo.
#[derive(Debug, Clone, PartialEq)]
pub enum ViewData {
    /// A depth image and the intrinsics of the CameraInfo paired with it.
    Depth {
        /// The depths, metres.
        depth: DepthImage,
        /// The intrinsics.
        intrinsics: PinholeIntrinsics,
    },
    /// An RGB photo (learned backends).
    Photo(RgbImage),
}

/// A view ready for the chunker.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadyView {
    /// The image stamp.
    pub stamp_ns: i64,
    /// Camera in odom at the stamp.
    pub odom_from_camera: Rigid3,
    /// Depth and intrinsics.
    pub payload: ViewPayload,
}

/// Why a depth image was skipped.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ViewError {
    /// No CameraInfo has arrived yet.
    #[error("no CameraInfo received yet")]
    NoCameraInfo,
    /// The CameraInfo is unusable or does not fit the image.
    #[error("{0}")]
    Decode(#[from] ReconstructionError),
    /// The image has no frame id, so no transform can be looked up.
    #[error("the image has an empty header.frame_id")]
    NoFrameId,
    /// No transform `odom <- camera` at the stamp.
    #[error("no transform {odom} <- {camera}: {source}")]
    NoTransform {
        /// The odometry frame.
        odom: String,
        /// The camera frame.
        camera: String,
        /// What the TF buffer said.
        source: Box<TfError>,
    },
    /// Too many images wait for transforms: the oldest is dropped.
    #[error("more than {MAX_WAITING_IMAGES} images wait for transforms")]
    QueueFull,
}

impl ViewError {
    /// A stable short reason, the key for rate-limited warnings.
    pub fn reason_key(&self) -> &'static str {
        match self {
            Self::NoCameraInfo => "no camera info",
            Self::Decode(ReconstructionError::UnsupportedEncoding { .. }) => "depth encoding",
            Self::Decode(ReconstructionError::SizeMismatch { .. }) => "size mismatch",
            Self::Decode(_) => "decode",
            Self::NoFrameId => "no frame id",
            Self::NoTransform { .. } => "no transform",
            Self::QueueFull => "queue full",
        }
    }
}

/// One image and what became of it.
#[derive(Debug, Clone, PartialEq)]
pub enum IntakeEvent {
    /// The image is a view.
    Ready(ReadyView),
    /// The image was skipped.
    Skipped {
        /// The image stamp.
        stamp_ns: i64,
        /// Why.
        error: ViewError,
    },
}

/// An image decoded, waiting for its transform.
#[derive(Debug, Clone)]
struct Waiting {
    stamp_ns: i64,
    received_ns: i64,
    payload: ViewPayload,
}

/// The largest a photo is kept: the learned reconstruction sees `long_side_px` on the long
/// side, GeoCalib `min_short_side_px` on the short side (0 without it), so a larger photo is
/// reduced at intake (bicubic, aspect kept, never enlarged) and a chunk of 9000 x 9000 photos
/// holds only what the models use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PhotoBudget {
    /// The reconstruction model's input side.
    pub long_side_px: u32,
    /// The short side GeoCalib resizes to (0 when it does not run).
    pub min_short_side_px: u32,
}

impl PhotoBudget {
    /// `photo`, reduced to the budget when larger.
    pub fn reduce(&self, photo: RgbImage) -> RgbImage {
        let (w, h) = photo.dimensions();
        let (long, short) = (w.max(h).max(1), w.min(h).max(1));
        let scale = (f64::from(self.long_side_px) / f64::from(long))
            .max(f64::from(self.min_short_side_px) / f64::from(short));
        if scale >= 1.0 {
            return photo;
        }
        let size = |n: u32| ((f64::from(n) * scale).round() as u32).max(1);
        image::imageops::resize(
            &photo,
            size(w),
            size(h),
            image::imageops::FilterType::CatmullRom,
        )
    }
}

/// Pairs depth images with calibration and transforms.
#[derive(Debug, Clone)]
pub struct ViewIntake {
    odom_frame: String,
    wait_ns: i64,
    camera_info: Option<CameraInfo>,
    waiting: VecDeque<Waiting>,
    photo_budget: Option<PhotoBudget>,
}

/// Whether a TF error may go away when more transforms arrive.
fn may_resolve_later(err: &TfError) -> bool {
    matches!(
        err,
        TfError::UnknownFrame { .. } | TfError::NoPath { .. } | TfError::ExtrapolationFuture { .. }
    )
}

impl ViewIntake {
    /// An intake for views in `odom_frame`, images waiting up to `wait_ns` for transforms.
    pub fn new(odom_frame: &str, wait_ns: i64) -> Self {
        Self {
            odom_frame: odom_frame.trim_start_matches('/').to_string(),
            wait_ns: wait_ns.max(0),
            camera_info: None,
            waiting: VecDeque::new(),
            photo_budget: None,
        }
    }

    /// Reduces every photo to `budget` as it arrives (the learned models' sizes).
    pub fn with_photo_budget(mut self, budget: PhotoBudget) -> Self {
        self.photo_budget = Some(budget);
        self
    }

    /// Forgets the waiting images and the CameraInfo (it comes back with the next one).
    pub fn clear(&mut self) {
        self.camera_info = None;
        self.waiting.clear();
    }

    /// Stores the latest CameraInfo.
    pub fn set_camera_info(&mut self, info: CameraInfo) {
        self.camera_info = Some(info);
    }

    /// Images waiting for transforms.
    pub fn waiting_len(&self) -> usize {
        self.waiting.len()
    }

    /// Decodes a depth image and queues it; returns the images resolved so far.
    pub fn push_depth(
        &mut self,
        image: &Image,
        received_ns: i64,
        tf: &TfBuffer,
    ) -> Vec<IntakeEvent> {
        let stamp_ns = image.header.stamp.as_nanos();
        let decoded = self.decode(image);
        self.push(stamp_ns, decoded, received_ns, tf)
    }

    /// Decodes a raw camera image as a photo and queues it.
    pub fn push_photo(
        &mut self,
        image: &Image,
        received_ns: i64,
        tf: &TfBuffer,
    ) -> Vec<IntakeEvent> {
        self.push_decoded_photo(&image.header, photo_from_image(image), received_ns, tf)
    }

    /// Decodes a compressed camera image as a photo and queues it.
    pub fn push_compressed_photo(
        &mut self,
        image: &CompressedImage,
        received_ns: i64,
        tf: &TfBuffer,
    ) -> Vec<IntakeEvent> {
        self.push_decoded_photo(&image.header, photo_from_compressed(image), received_ns, tf)
    }

    fn push_decoded_photo(
        &mut self,
        header: &Header,
        photo: Result<RgbImage, ReconstructionError>,
        received_ns: i64,
        tf: &TfBuffer,
    ) -> Vec<IntakeEvent> {
        let budget = self.photo_budget;
        let decoded = photo
            .map_err(ViewError::Decode)
            .map(|photo| match budget {
                Some(b) => b.reduce(photo),
                None => photo,
            })
            .and_then(|photo| photo_payload(photo, &header.frame_id));
        self.push(header.stamp.as_nanos(), decoded, received_ns, tf)
    }

    fn push(
        &mut self,
        stamp_ns: i64,
        decoded: Result<ViewPayload, ViewError>,
        received_ns: i64,
        tf: &TfBuffer,
    ) -> Vec<IntakeEvent> {
        let mut events = Vec::new();
        match decoded {
            Ok(payload) => {
                if self.waiting.len() >= MAX_WAITING_IMAGES {
                    if let Some(oldest) = self.waiting.pop_front() {
                        events.push(IntakeEvent::Skipped {
                            stamp_ns: oldest.stamp_ns,
                            error: ViewError::QueueFull,
                        });
                    }
                }
                self.waiting.push_back(Waiting {
                    stamp_ns,
                    received_ns,
                    payload,
                });
            }
            Err(error) => events.push(IntakeEvent::Skipped { stamp_ns, error }),
        }
        events.extend(self.resolve(received_ns, tf, false));
        events
    }

    /// Retries the waiting images (after new transforms, or at `now_ns`); `give_up` drops
    /// every image that still has no transform (end of input).
    pub fn resolve(&mut self, now_ns: i64, tf: &TfBuffer, give_up: bool) -> Vec<IntakeEvent> {
        let mut events = Vec::new();
        while let Some(front) = self.waiting.front() {
            let camera = front.payload.camera_frame.clone();
            let photo = matches!(front.payload.data, ViewData::Photo(_));
            match tf.lookup(&self.odom_frame, &camera, front.stamp_ns) {
                Ok(odom_from_camera) => {
                    if let Some(w) = self.waiting.pop_front() {
                        events.push(IntakeEvent::Ready(ReadyView {
                            stamp_ns: w.stamp_ns,
                            odom_from_camera,
                            payload: w.payload,
                        }));
                    }
                }
                Err(source) => {
                    let expired = now_ns.saturating_sub(front.received_ns) > self.wait_ns;
                    // A photo collection without any TF does not wait for transforms.
                    let photo_without_tf = photo && tf.is_empty();
                    if may_resolve_later(&source) && !expired && !give_up && !photo_without_tf {
                        break;
                    }
                    if photo {
                        if let Some(mut w) = self.waiting.pop_front() {
                            w.payload.odometry = false;
                            events.push(IntakeEvent::Ready(ReadyView {
                                stamp_ns: w.stamp_ns,
                                odom_from_camera: Rigid3::identity(),
                                payload: w.payload,
                            }));
                        }
                        continue;
                    }
                    if let Some(w) = self.waiting.pop_front() {
                        events.push(IntakeEvent::Skipped {
                            stamp_ns: w.stamp_ns,
                            error: ViewError::NoTransform {
                                odom: self.odom_frame.clone(),
                                camera,
                                source: Box::new(source),
                            },
                        });
                    }
                }
            }
        }
        events
    }

    /// The payload of a depth image with the latest CameraInfo.
    fn decode(&self, image: &Image) -> Result<ViewPayload, ViewError> {
        let info = self.camera_info.as_ref().ok_or(ViewError::NoCameraInfo)?;
        let intrinsics = intrinsics_from_camera_info(info)?;
        let depth = depth_from_image(image)?;
        if (depth.width, depth.height) != (intrinsics.width, intrinsics.height) {
            return Err(ViewError::Decode(ReconstructionError::SizeMismatch {
                view: 0,
                depth_width: depth.width,
                depth_height: depth.height,
                info_width: intrinsics.width,
                info_height: intrinsics.height,
            }));
        }
        let camera_frame = image.header.frame_id.trim_start_matches('/').to_string();
        if camera_frame.is_empty() {
            return Err(ViewError::NoFrameId);
        }
        Ok(ViewPayload {
            data: ViewData::Depth { depth, intrinsics },
            camera_frame,
            odometry: true,
        })
    }
}

/// A photo's payload; a photo without a frame id gets the frame `camera` (only TF needs it).
fn photo_payload(photo: RgbImage, frame_id: &str) -> Result<ViewPayload, ViewError> {
    let frame = frame_id.trim_start_matches('/');
    Ok(ViewPayload {
        data: ViewData::Photo(photo),
        camera_frame: if frame.is_empty() {
            "camera".to_string()
        } else {
            frame.to_string()
        },
        odometry: true,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tf_buffer::{TfBufferConfig, TfKind};
    use fpl_msgs::builtin_interfaces::Time;
    use fpl_msgs::geometry_msgs::TransformStamped;

    const WAIT_NS: i64 = 100;

    fn info() -> CameraInfo {
        CameraInfo {
            width: 2,
            height: 2,
            k: [1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0],
            ..CameraInfo::default()
        }
    }

    fn depth(stamp_ns: i64, encoding: &str) -> Image {
        let mut image = Image {
            width: 2,
            height: 2,
            encoding: encoding.into(),
            step: 8,
            data: [1.0f32; 4].iter().flat_map(|d| d.to_le_bytes()).collect(),
            ..Image::default()
        };
        image.header.stamp = Time::from_nanos(stamp_ns);
        image.header.frame_id = "/cam".into();
        image
    }

    fn odom_to_cam(tf: &mut TfBuffer, stamp_ns: i64, x: f64) {
        let mut t = TransformStamped::default();
        t.header.frame_id = "odom".into();
        t.header.stamp = Time::from_nanos(stamp_ns);
        t.child_frame_id = "cam".into();
        t.transform.translation.x = x;
        tf.insert(&t, TfKind::Dynamic).unwrap();
    }

    fn stamps(events: &[IntakeEvent]) -> Vec<(i64, bool)> {
        events
            .iter()
            .map(|e| match e {
                IntakeEvent::Ready(v) => (v.stamp_ns, true),
                IntakeEvent::Skipped { stamp_ns, .. } => (*stamp_ns, false),
            })
            .collect()
    }

    #[test]
    fn images_wait_for_late_transforms_in_order() {
        const S: i64 = 1_000_000_000;
        let mut tf = TfBuffer::new(TfBufferConfig::default()).unwrap();
        let mut intake = ViewIntake::new("odom", 10 * S);
        intake.set_camera_info(info());
        assert!(intake.push_depth(&depth(S, "32FC1"), S, &tf).is_empty());
        assert!(
            intake
                .push_depth(&depth(2 * S, "32FC1"), 2 * S, &tf)
                .is_empty()
        );
        assert_eq!(intake.waiting_len(), 2);
        odom_to_cam(&mut tf, S, 1.0);
        // Only the first image has its transform (the second is 1 s past the newest).
        assert_eq!(stamps(&intake.resolve(2 * S, &tf, false)), vec![(S, true)]);
        odom_to_cam(&mut tf, 2 * S, 2.0);
        let events = intake.resolve(3 * S, &tf, false);
        match events.as_slice() {
            [IntakeEvent::Ready(v)] => {
                assert_eq!(v.stamp_ns, 2 * S);
                assert_eq!(v.odom_from_camera.translation.x, 2.0);
                assert_eq!(v.payload.camera_frame, "cam");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn waiting_expires_and_end_of_input_gives_up() {
        let tf = TfBuffer::new(TfBufferConfig::default()).unwrap();
        let mut intake = ViewIntake::new("odom", WAIT_NS);
        intake.set_camera_info(info());
        intake.push_depth(&depth(10, "32FC1"), 10, &tf);
        assert!(intake.resolve(10 + WAIT_NS, &tf, false).is_empty());
        let expired = intake.resolve(11 + WAIT_NS, &tf, false);
        assert!(matches!(
            expired.as_slice(),
            [IntakeEvent::Skipped {
                error: ViewError::NoTransform { .. },
                ..
            }]
        ));
        intake.push_depth(&depth(20, "32FC1"), 20, &tf);
        assert_eq!(stamps(&intake.resolve(20, &tf, true)), vec![(20, false)]);
    }

    #[test]
    fn decode_errors_are_immediate_and_keyed() {
        let tf = TfBuffer::new(TfBufferConfig::default()).unwrap();
        let mut intake = ViewIntake::new("odom", WAIT_NS);
        let none = intake.push_depth(&depth(10, "32FC1"), 10, &tf);
        let [IntakeEvent::Skipped { error, .. }] = none.as_slice() else {
            panic!("{none:?}");
        };
        assert_eq!(error.reason_key(), "no camera info");
        intake.set_camera_info(info());
        let bad = intake.push_depth(&depth(10, "bgr8"), 10, &tf);
        let [IntakeEvent::Skipped { error, .. }] = bad.as_slice() else {
            panic!("{bad:?}");
        };
        assert_eq!(error.reason_key(), "depth encoding");
        let mut nameless = depth(10, "32FC1");
        nameless.header.frame_id.clear();
        let e = intake.push_depth(&nameless, 10, &tf);
        assert!(matches!(
            e.as_slice(),
            [IntakeEvent::Skipped {
                error: ViewError::NoFrameId,
                ..
            }]
        ));
    }

    #[test]
    fn queue_is_bounded() {
        let tf = TfBuffer::new(TfBufferConfig::default()).unwrap();
        let mut intake = ViewIntake::new("odom", i64::MAX / 4);
        intake.set_camera_info(info());
        let mut dropped = 0;
        for i in 0..(MAX_WAITING_IMAGES as i64 + 3) {
            dropped += intake
                .push_depth(&depth(i, "32FC1"), i, &tf)
                .iter()
                .filter(|e| {
                    matches!(
                        e,
                        IntakeEvent::Skipped {
                            error: ViewError::QueueFull,
                            ..
                        }
                    )
                })
                .count();
        }
        assert_eq!(dropped, 3);
        assert_eq!(intake.waiting_len(), MAX_WAITING_IMAGES);
    }

    fn photo(stamp_ns: i64, encoding: &str) -> Image {
        let mut image = Image {
            width: 2,
            height: 1,
            encoding: encoding.into(),
            step: 6,
            data: vec![10, 20, 30, 40, 50, 60],
            ..Image::default()
        };
        image.header.stamp = Time::from_nanos(stamp_ns);
        image.header.frame_id = "cam".into();
        image
    }

    #[test]
    fn photos_need_no_camera_info_and_use_tf_only_when_there_is_some() {
        let mut tf = TfBuffer::new(TfBufferConfig::default()).unwrap();
        let mut intake = ViewIntake::new("odom", 10 * WAIT_NS);
        // No TF at all (a photo collection): a view at once, identity pose, no odometry.
        let events = intake.push_photo(&photo(5, "bgr8"), 5, &tf);
        let [IntakeEvent::Ready(v)] = events.as_slice() else {
            panic!("{events:?}");
        };
        assert!(!v.payload.odometry);
        assert_eq!(v.odom_from_camera, Rigid3::identity());
        let ViewData::Photo(rgb) = &v.payload.data else {
            panic!("{:?}", v.payload.data);
        };
        assert_eq!(rgb.get_pixel(0, 0).0, [30, 20, 10], "bgr8 becomes RGB");
        // With TF (a robot), the photo takes its pose from it.
        odom_to_cam(&mut tf, 10, 3.0);
        let events = intake.push_photo(&photo(10, "rgb8"), 10, &tf);
        let [IntakeEvent::Ready(v)] = events.as_slice() else {
            panic!("{events:?}");
        };
        assert!(v.payload.odometry);
        assert_eq!(v.odom_from_camera.translation.x, 3.0);
        // A PNG photo decodes to the same pixels; an unknown encoding is skipped with a reason.
        let mut png = Vec::new();
        image::RgbImage::from_raw(2, 1, vec![10, 20, 30, 40, 50, 60])
            .unwrap()
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let mut compressed = CompressedImage {
            format: "png".into(),
            data: png,
            ..CompressedImage::default()
        };
        compressed.header.stamp = Time::from_nanos(10);
        compressed.header.frame_id = "cam".into();
        let events = intake.push_compressed_photo(&compressed, 10, &tf);
        let [IntakeEvent::Ready(v)] = events.as_slice() else {
            panic!("{events:?}");
        };
        let ViewData::Photo(rgb) = &v.payload.data else {
            panic!("{:?}", v.payload.data);
        };
        assert_eq!(rgb.get_pixel(1, 0).0, [40, 50, 60]);
        let events = intake.push_photo(&photo(10, "yuv422"), 10, &tf);
        assert!(
            matches!(
                events.as_slice(),
                [IntakeEvent::Skipped {
                    error: ViewError::Decode(_),
                    ..
                }]
            ),
            "{events:?}"
        );
    }
}
