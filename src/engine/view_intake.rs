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

use super::tf_buffer::{TfBuffer, TfError};
use crate::core::frames::rigid::Rigid3;
use crate::messages::sensor_msgs::{CameraInfo, Image};
use crate::reconstruction::{
    DepthImage, PinholeIntrinsics, ReconstructionError, depth_from_image,
    intrinsics_from_camera_info,
};
use std::collections::VecDeque;
use thiserror::Error;

/// The most depth images waiting for their transform.
pub const MAX_WAITING_IMAGES: usize = 32;

/// What a view carries into the reconstruction.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewPayload {
    /// The depths, metres.
    pub depth: DepthImage,
    /// The intrinsics of the CameraInfo paired with the image.
    pub intrinsics: PinholeIntrinsics,
    /// The camera optical frame (the image's `header.frame_id`, without a leading `/`).
    pub camera_frame: String,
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

/// Pairs depth images with calibration and transforms.
#[derive(Debug, Clone)]
pub struct ViewIntake {
    odom_frame: String,
    wait_ns: i64,
    camera_info: Option<CameraInfo>,
    waiting: VecDeque<Waiting>,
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
        }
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
    pub fn push_depth(&mut self, image: &Image, received_ns: i64, tf: &TfBuffer) -> Vec<IntakeEvent> {
        let stamp_ns = image.header.stamp.as_nanos();
        let mut events = Vec::new();
        match self.decode(image) {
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
                    if may_resolve_later(&source) && !expired && !give_up {
                        break;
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
            depth,
            intrinsics,
            camera_frame,
        })
    }
}
