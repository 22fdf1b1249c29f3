//! The engine's `/diagnostics` (method.md §3.2: health, last error, timings): one
//! `DiagnosticStatus` named `floorplan_localizer: alignment` after every chunk and at the end
//! of the input. Timings come from message stamps (chunk span, latency of the chunk's newest
//! view behind the input that closed it), never from the wall clock; a processing time measured
//! by the caller (the live node) may be added with [`EngineStats::processing_time_ms`].

use super::convert::header;
use fpl_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use fpl_tracking::TrackerState;

/// The status name.
pub const STATUS_NAME: &str = "floorplan_localizer: alignment";

/// Counts and the latest chunk, as diagnostics report them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EngineStats {
    /// Messages fed.
    pub inputs: u64,
    /// Depth images received.
    pub depth_images: u64,
    /// Camera photos received (learned backends).
    pub photos: u64,
    /// Views that reached the chunker.
    pub views: u64,
    /// Depth images that did not become views (no CameraInfo, no transform, bad encoding).
    pub views_skipped: u64,
    /// Chunks aligned.
    pub chunks_ok: u64,
    /// Chunks rejected.
    pub chunks_rejected: u64,
    /// Status of the latest chunk.
    pub last_status: String,
    /// The latest rejection or warning.
    pub last_error: String,
    /// Span of the latest chunk's stamps, seconds.
    pub last_chunk_span_s: f64,
    /// Receive time minus the newest stamp of the latest chunk, seconds.
    pub last_chunk_latency_s: f64,
    /// Warnings not logged because they repeated.
    pub warnings_suppressed: u64,
    /// Processing time of the latest chunk measured by the caller, if it measures one.
    pub processing_time_ms: Option<f64>,
    /// The tracker's state after the latest chunk (empty without the tracker).
    pub localization_state: String,
    /// The leading hypothesis' probability.
    pub leader_probability: f64,
    /// Hypotheses the tracker holds.
    pub hypotheses: usize,
}

/// The level of the engine's state: with the tracker, OK when LOCALIZED, ERROR when LOST or on
/// the wrong floorplan, WARN otherwise; without it, OK after an accepted chunk, WARN otherwise.
pub fn diagnostics_level(state: Option<TrackerState>, last_chunk_ok: bool) -> u8 {
    match state {
        Some(s) => s.diagnostics_level(),
        None if last_chunk_ok => DiagnosticStatus::OK,
        None => DiagnosticStatus::WARN,
    }
}

/// The diagnostics message of `stats` at `stamp_ns`.
pub fn diagnostics(stats: &EngineStats, stamp_ns: i64, level: u8) -> DiagnosticArray {
    let kv = |key: &str, value: String| KeyValue {
        key: key.into(),
        value,
    };
    let mut values = vec![
        kv("inputs", stats.inputs.to_string()),
        kv("depth_images", stats.depth_images.to_string()),
        kv("photos", stats.photos.to_string()),
        kv("views", stats.views.to_string()),
        kv("views_skipped", stats.views_skipped.to_string()),
        kv("chunks_ok", stats.chunks_ok.to_string()),
        kv("chunks_rejected", stats.chunks_rejected.to_string()),
        kv("last_status", stats.last_status.clone()),
        kv("last_error", stats.last_error.clone()),
        kv("chunk_span_s", format!("{:.3}", stats.last_chunk_span_s)),
        kv(
            "chunk_latency_s",
            format!("{:.3}", stats.last_chunk_latency_s),
        ),
        kv("warnings_suppressed", stats.warnings_suppressed.to_string()),
    ];
    if !stats.localization_state.is_empty() {
        values.push(kv("localization_state", stats.localization_state.clone()));
        values.push(kv(
            "leader_probability",
            format!("{:.3}", stats.leader_probability),
        ));
        values.push(kv("hypotheses", stats.hypotheses.to_string()));
    }
    if let Some(ms) = stats.processing_time_ms {
        values.push(kv("processing_time_ms", format!("{ms:.1}")));
    }
    let message = if stats.last_status.is_empty() {
        "no chunk yet".to_string()
    } else {
        stats.last_status.clone()
    };
    DiagnosticArray {
        header: header(stamp_ns, ""),
        status: vec![DiagnosticStatus {
            level,
            name: STATUS_NAME.into(),
            message,
            hardware_id: "floorplan_localizer".into(),
            values,
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reports_counts_and_optional_processing_time() {
        let mut stats = EngineStats {
            chunks_ok: 2,
            last_status: "ok".into(),
            ..EngineStats::default()
        };
        let d = diagnostics(&stats, 5, DiagnosticStatus::OK);
        let s = &d.status[0];
        assert_eq!(s.message, "ok");
        assert!(
            s.values
                .iter()
                .any(|v| v.key == "chunks_ok" && v.value == "2")
        );
        assert!(!s.values.iter().any(|v| v.key == "processing_time_ms"));
        stats.processing_time_ms = Some(12.0);
        let d = diagnostics(&stats, 5, DiagnosticStatus::WARN);
        assert!(
            d.status[0]
                .values
                .iter()
                .any(|v| v.key == "processing_time_ms")
        );
        assert_eq!(d.status[0].level, DiagnosticStatus::WARN);
    }

    #[test]
    fn lost_and_mismatch_are_errors_whoever_asks() {
        for (state, level) in [
            (TrackerState::Localized, DiagnosticStatus::OK),
            (TrackerState::Lost, DiagnosticStatus::ERROR),
            (TrackerState::FloorplanMismatch, DiagnosticStatus::ERROR),
            (TrackerState::NotLocalized, DiagnosticStatus::WARN),
            (TrackerState::Ambiguous, DiagnosticStatus::WARN),
        ] {
            for last_ok in [false, true] {
                assert_eq!(diagnostics_level(Some(state), last_ok), level, "{state:?}");
            }
        }
        assert_eq!(diagnostics_level(None, true), DiagnosticStatus::OK);
        assert_eq!(diagnostics_level(None, false), DiagnosticStatus::WARN);
    }
}
