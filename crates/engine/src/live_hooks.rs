//! What the live node changes in a running [`Engine`]: parameters set through the
//! ROS parameter services, and a reset when time jumps back (a bag played in a loop with
//! `use_sim_time`). Both keep the floorplan, the matcher and the counters.
//!
//! Only parameters that the engine reads afresh for every chunk may change at run time
//! ([`RUNTIME_PARAMS`]: alignment rejection, RANSAC, density-map constants, depth
//! back-projection); the rest shape state built once (chunker, TF buffer, topics, frames,
//! backends) and are refused with [`RuntimeParamError::ReadOnly`]: restart the node.

use crate::params::{Params, ParamsError};
use thiserror::Error;

/// Parameters (dotted names, or group prefixes ending in `.`) the engine applies at run time.
pub const RUNTIME_PARAMS: &[&str] = &[
    "alignment.min_score",
    "alignment.min_inliers",
    "ransac.",
    "density.",
    "reconstruction.depth_stride_px",
    "reconstruction.min_depth_m",
    "reconstruction.max_depth_m",
];

/// Whether the engine accepts a change of `name` at run time.
pub fn is_runtime_param(name: &str) -> bool {
    RUNTIME_PARAMS.iter().any(|p| {
        if p.ends_with('.') {
            name.starts_with(p)
        } else {
            name == *p
        }
    })
}

/// Why a parameter update was refused.
#[derive(Debug, Error)]
pub enum RuntimeParamError {
    /// The parameter shapes state built at start.
    #[error("{name} is read-only at run time: restart the node to change it")]
    ReadOnly {
        /// The parameter.
        name: String,
    },
    /// The new parameters do not validate.
    #[error(transparent)]
    Invalid(#[from] ParamsError),
}

/// The names whose values differ between `a` and `b`.
pub fn changed_params(a: &Params, b: &Params) -> Vec<String> {
    Params::names()
        .into_iter()
        .filter(|name| a.get(name).ok() != b.get(name).ok())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Engine;
    use crate::params::{MatcherBackend, ParamValue};

    fn engine() -> Engine {
        let mut params = Params::default();
        params.matcher.backend = MatcherBackend::GroundTruth;
        Engine::new(params).unwrap()
    }

    #[test]
    fn runtime_parameters_apply_and_validate() {
        let mut engine = engine();
        let mut candidate = engine.params().clone();
        candidate.alignment.min_inliers = 42;
        candidate.ransac.threshold_px = 10.0;
        engine.update_params(candidate).unwrap();
        assert_eq!(engine.params().alignment.min_inliers, 42);
        let mut bad = engine.params().clone();
        bad.ransac.confidence = 1.5;
        assert!(matches!(
            engine.update_params(bad),
            Err(RuntimeParamError::Invalid(_))
        ));
        assert_eq!(engine.params().ransac.confidence, 0.99);
    }

    #[test]
    fn structural_parameters_are_read_only() {
        let mut engine = engine();
        let mut candidate = engine.params().clone();
        candidate
            .set("chunk.max_views", &ParamValue::Integer(3))
            .unwrap();
        let err = engine.update_params(candidate).unwrap_err();
        assert!(
            err.to_string().contains("chunk.max_views is read-only"),
            "{err}"
        );
        assert_eq!(engine.params().chunk.max_views, 10);
        assert!(is_runtime_param("density.gamma"));
        assert!(!is_runtime_param("densityx"));
        assert!(!is_runtime_param("frames.map"));
    }

    #[test]
    fn reset_time_forgets_the_clock_and_keeps_the_floorplan_state() {
        let mut engine = engine();
        let clock = fpl_msgs::rosgraph_msgs::Clock::default();
        let _ = engine.feed(crate::Input::Clock(clock), 5);
        assert!(engine.clock_ns().is_some());
        engine.reset_time();
        assert!(engine.clock_ns().is_none());
        assert_eq!(engine.stats().inputs, 1);
    }
}
