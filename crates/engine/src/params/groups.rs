//! The parameter groups the engine and the node own (method.md §3.3 names, plus the chunking, TF
//! and node knobs), each declared once with [`param_group!`]: doc line, type, default and, for
//! numbers, range; cross-field rules beside them. The stages declare their own groups
//! (`density.*`, `ransac.*` in fpl_core, `reconstruction.*`, `matcher.*`, `tracker.*` in their
//! crates). The defaults equal `config/floorplan_localizer.yaml` (a test checks it).

use super::choices::{GravitySource, OnnxDevice};
use super::names::validate_topic_name;
use fpl_core::param_group;
use fpl_core::params::{ParamError, Range};

/// The most views one reconstruction takes (method.md §1.1).
pub const MAX_VIEWS_PER_CHUNK: usize = 150;
/// Longest duration in seconds any time parameter accepts (a day).
pub const MAX_SECONDS: f64 = 86_400.0;
/// Largest coordinate in metres a pose or origin parameter accepts.
pub const MAX_COORDINATE_M: f64 = 1e7;

param_group! {
    /// Frame ids (`frames.*`, method.md §3.3).
    pub struct FrameParams {
        /// Fixed frame of the floorplan; poses are published in it.
        map: String = "map".to_string(),
        /// Odometry frame (REP-105); the node publishes map -> odom.
        odom: String = "odom".to_string(),
        /// Robot base frame whose pose `floorplan_pose` reports.
        base: String = "base_link".to_string(),
    }
    rules = frame_rules;
}

/// Frame ids are non-empty, without spaces, and distinct.
fn frame_rules(f: &FrameParams) -> Result<(), ParamError> {
    for (name, id) in [("map", &f.map), ("odom", &f.odom), ("base", &f.base)] {
        let bare = id.trim_start_matches('/');
        let ok = !bare.is_empty() && !bare.chars().any(char::is_whitespace);
        ParamError::check(
            ok,
            name,
            format!("{id:?}"),
            "a frame id must be non-empty without spaces",
        )?;
    }
    let quoted = |s: &str| format!("{s:?}");
    ParamError::check(
        f.odom != f.map,
        "odom",
        quoted(&f.odom),
        "must differ from frames.map",
    )?;
    ParamError::check(
        f.base != f.map,
        "base",
        quoted(&f.base),
        "must differ from frames.map",
    )?;
    ParamError::check(
        f.base != f.odom,
        "base",
        quoted(&f.base),
        "must differ from frames.odom",
    )
}

param_group! {
    /// Input topic names (`topics.*`, method.md §3.1); relative names resolve in the node namespace.
    pub struct TopicParams {
        /// Camera images (sensor_msgs/Image, or CompressedImage on `.../compressed`).
        image: String = "camera/image_raw".to_string(),
        /// Depth images (32FC1 metres or 16UC1 millimetres).
        depth: String = "camera/depth/image_raw".to_string(),
        /// Camera intrinsics (sensor_msgs/CameraInfo).
        camera_info: String = "camera/camera_info".to_string(),
        /// Floorplan image or occupancy grid (reliable, transient local).
        floorplan: String = "floorplan".to_string(),
        /// IMU (sensor_msgs/Imu), used by `gravity.source: imu`.
        imu: String = "imu/data".to_string(),
        /// Ground-truth camera poses, read by replay reports only.
        ground_truth: String = "ground_truth/camera_pose".to_string(),
        /// Initial pose prior for the tracker (PoseWithCovarianceStamped in frames.map, RViz).
        initial_pose: String = "/initialpose".to_string(),
    }
    rules = topic_rules;
}

/// Every topic is a valid ROS 2 name.
fn topic_rules(t: &TopicParams) -> Result<(), ParamError> {
    let topics = [
        ("image", &t.image),
        ("depth", &t.depth),
        ("camera_info", &t.camera_info),
        ("floorplan", &t.floorplan),
        ("imu", &t.imu),
        ("ground_truth", &t.ground_truth),
        ("initial_pose", &t.initial_pose),
    ];
    for (name, topic) in topics {
        if let Err(err) = validate_topic_name(topic) {
            return Err(ParamError::new(name, format!("{topic:?}"), err.to_string()));
        }
    }
    Ok(())
}

param_group! {
    /// The floorplan drawing (`floorplan.*`, method.md §3.3).
    pub struct FloorplanParams {
        /// PNG/JPG, map_server YAML, DXF or SVG used instead of the topic (relative: to the params file that sets it); empty = use the topic.
        path: String = String::new(),
        /// DXF and SVG floorplans: the layers (SVG: group or element ids) that hold walls, comma separated (case ignored); empty = every layer.
        wall_layers: String = String::new(),
        /// Raster floorplans: the colours of the layers that hold walls (`#rrggbb`, comma separated; `walls` lists a drawing's layers; other ink is ignored), or `auto`: the layers whose strokes span the building, when a drawing has several (every ink when it cannot tell). Empty = all ink.
        wall_colours: String = String::new(),
        /// Metres per floorplan pixel (SVG: per user unit); 0 = unknown (poses are then in floorplan pixels).
        resolution: f64 = 0.0 => Range::closed(0.0, 1e3),
        /// [x, y, yaw] of the image's bottom-left corner in frames.map (map_server convention).
        origin: [f64; 3] = [0.0, 0.0, 0.0] => Range::closed(-MAX_COORDINATE_M, MAX_COORDINATE_M),
    }
    rules = floorplan_rules;
}

/// `wall_colours` parses.
fn floorplan_rules(f: &FloorplanParams) -> Result<(), ParamError> {
    match fpl_core::floorplan::walls::parse_wall_colours(&f.wall_colours) {
        Ok(_) => Ok(()),
        Err(reason) => Err(ParamError::new(
            "wall_colours",
            format!("{:?}", f.wall_colours),
            reason,
        )),
    }
}

param_group! {
    /// The gravity direction of a chunk (`gravity.*`, method.md §1.2).
    pub struct GravityParams {
        /// Source: odom, imu, geocalib (ONNX model) or upright (photos taken upright).
        source: GravitySource = GravitySource::Odom,
        /// ONNX model file of GeoCalib's network (gravity.source: geocalib).
        model_path: String = String::new(),
    }
    rules = gravity_rules;
}

/// GeoCalib names its model.
fn gravity_rules(g: &GravityParams) -> Result<(), ParamError> {
    ParamError::check(
        !g.source.needs_model() || !g.model_path.is_empty(),
        "model_path",
        format!("{:?}", g.model_path),
        format!("gravity.source `{}` needs a model file", g.source),
    )
}

param_group! {
    /// ONNX Runtime for the learned backends (`onnx.*`, docs/models.md).
    pub struct OnnxParams {
        /// libonnxruntime.so to load; empty = ORT_DYLIB_PATH, then .onnxruntime/ (scripts/setup_onnxruntime.sh).
        runtime_path: String = String::new(),
        /// Execution provider: cpu or cuda (needs the GPU build of ONNX Runtime and a build with --features cuda).
        device: OnnxDevice = OnnxDevice::Cpu,
        /// Intra-op threads of each model (0 = ONNX Runtime's choice).
        threads: usize = 2 => Range::closed(0.0, 256.0),
        /// Most memory, MiB, one model input or output tensor may take (sizes from a model or its manifest are checked against it before anything is allocated).
        max_memory_mb: usize = 1024 => Range::closed(16.0, 1_048_576.0),
    }
}

param_group! {
    /// The Sim(2) alignment and when a chunk's result is rejected (`alignment.*`, method.md §1.6).
    pub struct AlignmentParams {
        /// Fix the Sim(2) scale from a metric scene and floorplan.resolution (else estimate it).
        known_scale: bool = false,
        /// Reject a chunk whose inlier fraction (RANSAC inliers / correspondences) is below this.
        min_score: f64 = 0.0 => Range::closed(0.0, 1.0),
        /// Reject a chunk with fewer RANSAC inliers than this.
        min_inliers: usize = 10 => Range::closed(0.0, 1e6),
    }
}

param_group! {
    /// How views are grouped into chunks (`chunk.*`, method.md §1.1: at most 150, best <= 10).
    pub struct ChunkParams {
        /// Views per chunk; a chunk closes when it has this many (1..=150).
        max_views: usize = 10 => Range::closed(1.0, MAX_VIEWS_PER_CHUNK as f64),
        /// A view is skipped when it moved less than this and less than min_rotation_deg.
        min_translation_m: f64 = 0.25 => Range::closed(0.0, 1e3),
        /// A view is skipped when it turned less than this and moved less than min_translation_m.
        min_rotation_deg: f64 = 10.0 => Range::closed(0.0, 180.0),
        /// A chunk closes before its views would span more than this; 0 = no time limit.
        max_time_span_s: f64 = 30.0 => Range::closed(0.0, MAX_SECONDS),
    }
}

param_group! {
    /// The TF buffer (`tf.*`).
    pub struct TfParams {
        /// How long dynamic transforms are kept, back from each edge's newest stamp.
        buffer_duration_s: f64 = 10.0 => Range::above(0.0, 3600.0),
        /// A lookup this far outside an edge's stored stamps uses the nearest stamp.
        tolerance_s: f64 = 0.05 => Range::closed(0.0, 3600.0),
        /// How long (receive time) an image waits for its transform before it is dropped.
        message_wait_s: f64 = 0.5 => Range::closed(0.0, 3600.0),
    }
    rules = tf_rules;
}

/// Tolerances fit in the buffer.
fn tf_rules(t: &TfParams) -> Result<(), ParamError> {
    ParamError::check(
        t.tolerance_s <= t.buffer_duration_s,
        "tolerance_s",
        t.tolerance_s,
        "must be in [0, tf.buffer_duration_s]",
    )?;
    ParamError::check(
        t.message_wait_s <= t.buffer_duration_s,
        "message_wait_s",
        t.message_wait_s,
        "must be in [0, tf.buffer_duration_s]",
    )
}

param_group! {
    /// The live node's queues between DDS and the engine (`queue.*`).
    pub struct QueueParams {
        /// Messages kept per input stream while the engine is busy; the oldest is dropped.
        depth: usize = 10 => Range::closed(1.0, 10_000.0),
    }
}

param_group! {
    /// Optional outputs of the live node (`publish.*`), off by default.
    pub struct PublishParams {
        /// Publish ~/overlay (sensor_msgs/Image rgb8): each aligned chunk's density map and cameras drawn on the floorplan.
        overlay: bool = false,
        /// Publish ~/belief (sensor_msgs/Image mono8): the belief of localization over time seen from above, one pixel per cell.
        belief: bool = false,
        /// Publish ~/walls (sensor_msgs/Image mono8, latched): the wall mask read from the floorplan (255 = wall, long side <= 1024 px), what the matcher and the belief score against.
        walls: bool = false,
        /// Publish map (nav_msgs/OccupancyGrid, latched, like map_server) from the wall mask when floorplan.resolution is known: walls 100, the building's inside 0, outside -1.
        map: bool = true,
        /// Publish ~/hypotheses_markers (visualization_msgs/MarkerArray): each mode of the belief as an arrow sized and labelled by its mass.
        hypotheses_markers: bool = true,
    }
}

param_group! {
    /// The managed (lifecycle) node (`lifecycle.*`, REP-2002).
    pub struct LifecycleParams {
        /// Configure and activate at start (false: wait unconfigured for ~/change_state, as nav2's lifecycle_manager drives it).
        autostart: bool = true,
    }
}

param_group! {
    /// The live node's DDS participant (`dds.*`, method.md §5).
    pub struct DdsParams {
        /// Announce and multicast on 127.0.0.1 only (also set by ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).
        only_loopback: bool = false,
    }
}
