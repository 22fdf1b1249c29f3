//! Range and cross-field rules of [`Params`], checked once after every source is applied
//! (a `-p` may complete what a file started). The first broken rule is returned, naming the
//! parameter, its value and the rule. STYLE "Errors and configuration": the typed struct makes
//! nav2_amcl's string-compare tautology impossible.

use super::Params;
use super::core_params;
use super::error::ParamsError;
use super::names::validate_topic_name;

/// The most views one reconstruction takes (SPEC 1.1).
pub const MAX_VIEWS_PER_CHUNK: usize = 150;

impl Params {
    /// Checks every range and cross-field rule.
    pub fn validate(&self) -> Result<(), ParamsError> {
        self.validate_frames()?;
        self.validate_topics()?;
        self.validate_floorplan()?;
        self.validate_models()?;
        self.validate_depth()?;
        self.validate_alignment()?;
        self.validate_chunk()?;
        self.validate_density()?;
        self.validate_ransac()?;
        core_params::validate_matcher(&self.matcher)?;
        core_params::validate_tracker(&self.tracker)?;
        self.validate_tf()?;
        self.validate_node()
    }

    fn validate_node(&self) -> Result<(), ParamsError> {
        self.rule(
            self.transform_tolerance.is_finite()
                && (0.0..=10.0).contains(&self.transform_tolerance),
            "transform_tolerance",
            "must be in [0, 10] seconds",
        )?;
        self.rule(
            self.tf_publish_rate.is_finite() && (0.0..=1000.0).contains(&self.tf_publish_rate),
            "tf_publish_rate",
            "must be in [0, 1000] Hz",
        )?;
        self.rule(
            self.diagnostics_rate.is_finite()
                && self.diagnostics_rate > 0.0
                && self.diagnostics_rate <= 100.0,
            "diagnostics_rate",
            "must be in (0, 100] Hz",
        )?;
        self.rule(
            (1..=10_000).contains(&self.queue.depth),
            "queue.depth",
            "must be in 1..=10000",
        )
    }

    /// `Ok` when `ok`, else an [`ParamsError::Invalid`] for `name` with its current value.
    fn rule(&self, ok: bool, name: &str, reason: impl Into<String>) -> Result<(), ParamsError> {
        if ok {
            return Ok(());
        }
        Err(ParamsError::Invalid {
            name: name.to_string(),
            value: self.get(name).map(|v| v.to_string()).unwrap_or_default(),
            reason: reason.into(),
        })
    }

    fn validate_frames(&self) -> Result<(), ParamsError> {
        let f = &self.frames;
        for (name, id) in [
            ("frames.map", &f.map),
            ("frames.odom", &f.odom),
            ("frames.base", &f.base),
        ] {
            let bare = id.trim_start_matches('/');
            let ok = !bare.is_empty() && !bare.chars().any(char::is_whitespace);
            self.rule(ok, name, "a frame id must be non-empty without spaces")?;
        }
        self.rule(
            f.odom != f.map,
            "frames.odom",
            "must differ from frames.map",
        )?;
        self.rule(
            f.base != f.map,
            "frames.base",
            "must differ from frames.map",
        )?;
        self.rule(
            f.base != f.odom,
            "frames.base",
            "must differ from frames.odom",
        )
    }

    fn validate_topics(&self) -> Result<(), ParamsError> {
        let t = &self.topics;
        let topics = [
            ("topics.image", &t.image),
            ("topics.depth", &t.depth),
            ("topics.camera_info", &t.camera_info),
            ("topics.floorplan", &t.floorplan),
            ("topics.imu", &t.imu),
            ("topics.ground_truth", &t.ground_truth),
        ];
        for (name, topic) in topics {
            if let Err(err) = validate_topic_name(topic) {
                self.rule(false, name, err.to_string())?;
            }
        }
        Ok(())
    }

    fn validate_floorplan(&self) -> Result<(), ParamsError> {
        let f = &self.floorplan;
        self.rule(
            f.resolution.is_finite() && f.resolution >= 0.0,
            "floorplan.resolution",
            "must be >= 0 metres per pixel (0 = unknown)",
        )?;
        self.rule(
            f.origin.iter().all(|x| x.is_finite()),
            "floorplan.origin",
            "must be finite [x, y, yaw]",
        )
    }

    fn validate_models(&self) -> Result<(), ParamsError> {
        let r = &self.reconstruction;
        self.rule(
            !r.backend.needs_model() || !r.model_path.is_empty(),
            "reconstruction.model_path",
            format!("reconstruction.backend `{}` needs a model file", r.backend),
        )?;
        let g = &self.gravity;
        self.rule(
            !g.source.needs_model() || !g.model_path.is_empty(),
            "gravity.model_path",
            format!("gravity.source `{}` needs a model file", g.source),
        )?;
        let m = &self.matcher;
        self.rule(
            !m.backend.needs_model() || !m.model_path.is_empty(),
            "matcher.model_path",
            format!("matcher.backend `{}` needs a model file", m.backend),
        )?;
        self.rule(
            (1..=64).contains(&r.point_stride_px),
            "reconstruction.point_stride_px",
            "must be in 1..=64",
        )?;
        self.rule(
            self.onnx.threads <= 256,
            "onnx.threads",
            "must be in 0..=256 (0 = ONNX Runtime's choice)",
        )
    }

    fn validate_depth(&self) -> Result<(), ParamsError> {
        core_params::validate_depth(&self.reconstruction)
    }

    fn validate_alignment(&self) -> Result<(), ParamsError> {
        let a = &self.alignment;
        if a.known_scale {
            self.rule(
                self.floorplan.resolution > 0.0,
                "alignment.known_scale",
                "a known scale needs floorplan.resolution > 0",
            )?;
            self.rule(
                self.reconstruction.backend.is_metric(),
                "alignment.known_scale",
                format!(
                    "a known scale needs a metric reconstruction (depth), not `{}`",
                    self.reconstruction.backend
                ),
            )?;
        }
        self.rule(
            (0.0..=1.0).contains(&self.matcher.min_confidence),
            "matcher.min_confidence",
            "must be a confidence in [0, 1]",
        )?;
        self.rule(
            (0.0..=1.0).contains(&a.min_score),
            "alignment.min_score",
            "must be an inlier fraction in [0, 1]",
        )
    }

    fn validate_chunk(&self) -> Result<(), ParamsError> {
        let c = &self.chunk;
        self.rule(
            (1..=MAX_VIEWS_PER_CHUNK).contains(&c.max_views),
            "chunk.max_views",
            format!("must be in 1..={MAX_VIEWS_PER_CHUNK}"),
        )?;
        self.rule(
            c.min_translation_m.is_finite() && c.min_translation_m >= 0.0,
            "chunk.min_translation_m",
            "must be >= 0",
        )?;
        self.rule(
            (0.0..=180.0).contains(&c.min_rotation_deg),
            "chunk.min_rotation_deg",
            "must be in [0, 180]",
        )?;
        self.rule(
            c.max_time_span_s.is_finite() && c.max_time_span_s >= 0.0,
            "chunk.max_time_span_s",
            "must be >= 0 (0 = no limit)",
        )
    }

    fn validate_density(&self) -> Result<(), ParamsError> {
        core_params::validate_density(&self.density)
    }

    fn validate_ransac(&self) -> Result<(), ParamsError> {
        core_params::validate_ransac(&self.ransac)
    }

    fn validate_tf(&self) -> Result<(), ParamsError> {
        let t = &self.tf;
        self.rule(
            t.buffer_duration_s.is_finite()
                && t.buffer_duration_s > 0.0
                && t.buffer_duration_s <= 3600.0,
            "tf.buffer_duration_s",
            "must be in (0, 3600] seconds",
        )?;
        self.rule(
            t.tolerance_s.is_finite()
                && t.tolerance_s >= 0.0
                && t.tolerance_s <= t.buffer_duration_s,
            "tf.tolerance_s",
            "must be in [0, tf.buffer_duration_s]",
        )?;
        self.rule(
            t.message_wait_s.is_finite()
                && t.message_wait_s >= 0.0
                && t.message_wait_s <= t.buffer_duration_s,
            "tf.message_wait_s",
            "must be in [0, tf.buffer_duration_s]",
        )
    }
}
