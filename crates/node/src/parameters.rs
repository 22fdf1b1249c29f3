//! `ros2 param get/set/list/describe` through ros2-client's parameter
//! services: every parameter of [`Params`] is declared with its value; a set is checked by
//! [`ParamGate::check`]: the same value is always accepted, a parameter the node applies at
//! run time ([`is_live_param`]) is accepted when the whole set validates, the rest are
//! refused with "read-only at run time: restart the node". Accepted values go to the worker.

use fpl_engine::live_hooks::is_runtime_param;
use fpl_engine::params::{ParamValue, Params};
use ros2_client::ParameterValue as RosValue;
use std::sync::{Arc, Mutex};

/// Parameters the node itself (not the engine) applies at run time.
pub const NODE_RUNTIME_PARAMS: &[&str] =
    &["transform_tolerance", "tf_publish_rate", "diagnostics_rate"];

/// Whether a set of `name` takes effect without a restart.
pub fn is_live_param(name: &str) -> bool {
    NODE_RUNTIME_PARAMS.contains(&name) || is_runtime_param(name)
}

/// Our value as a ROS parameter value.
pub fn to_ros(value: &ParamValue) -> RosValue {
    match value {
        ParamValue::Bool(b) => RosValue::Boolean(*b),
        ParamValue::Integer(i) => RosValue::Integer(*i),
        ParamValue::Double(x) => RosValue::Double(*x),
        ParamValue::String(s) => RosValue::String(s.clone()),
        ParamValue::BoolArray(v) => RosValue::BooleanArray(v.clone()),
        ParamValue::IntegerArray(v) => RosValue::IntegerArray(v.clone()),
        ParamValue::DoubleArray(v) => RosValue::DoubleArray(v.clone()),
        ParamValue::StringArray(v) => RosValue::StringArray(v.clone()),
    }
}

/// A ROS parameter value as ours; `None` for not-set and byte arrays (no such parameter).
pub fn from_ros(value: &RosValue) -> Option<ParamValue> {
    Some(match value {
        RosValue::Boolean(b) => ParamValue::Bool(*b),
        RosValue::Integer(i) => ParamValue::Integer(*i),
        RosValue::Double(x) => ParamValue::Double(*x),
        RosValue::String(s) => ParamValue::String(s.clone()),
        RosValue::BooleanArray(v) => ParamValue::BoolArray(v.clone()),
        RosValue::IntegerArray(v) => ParamValue::IntegerArray(v.clone()),
        RosValue::DoubleArray(v) => ParamValue::DoubleArray(v.clone()),
        RosValue::StringArray(v) => ParamValue::StringArray(v.clone()),
        RosValue::NotSet | RosValue::ByteArray(_) => return None,
    })
}

/// Every parameter with its value, for `NodeOptions::declare_parameter`.
pub fn declarations(params: &Params) -> Vec<(String, RosValue)> {
    Params::names()
        .into_iter()
        .filter_map(|name| {
            let value = params.get(&name).ok()?;
            Some((name, to_ros(&value)))
        })
        .collect()
}

/// The node's current parameters, shared by the parameter services and the worker.
#[derive(Debug, Clone)]
pub struct ParamGate {
    current: Arc<Mutex<Params>>,
}

impl ParamGate {
    /// A gate holding `params`.
    pub fn new(params: Params) -> Self {
        Self {
            current: Arc::new(Mutex::new(params)),
        }
    }

    /// A copy of the current parameters.
    pub fn current(&self) -> Params {
        self.current
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// The parameters after setting `name` to `value`, or why that is refused.
    pub fn check(&self, name: &str, value: &RosValue) -> Result<Params, String> {
        let current = self.current();
        let Some(value) = from_ros(value) else {
            return Err(format!("{name}: a value is required"));
        };
        let mut candidate = current.clone();
        candidate.set(name, &value).map_err(|e| e.to_string())?;
        if candidate == current {
            return Ok(candidate);
        }
        if !is_live_param(name) {
            return Err(format!(
                "{name} is read-only at run time: restart the node to change it"
            ));
        }
        candidate.validate().map_err(|e| e.to_string())?;
        Ok(candidate)
    }

    /// Checks and stores a set; returns the new parameters when something changed.
    pub fn apply(&self, name: &str, value: &RosValue) -> Result<Option<Params>, String> {
        let candidate = self.check(name, value)?;
        let mut current = self.current.lock().unwrap_or_else(|e| e.into_inner());
        if *current == candidate {
            return Ok(None);
        }
        *current = candidate.clone();
        Ok(Some(candidate))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip_and_every_parameter_is_declared() {
        let params = Params::default();
        let declared = declarations(&params);
        assert_eq!(declared.len(), Params::names().len());
        for (name, value) in &declared {
            assert_eq!(from_ros(value), params.get(name).ok(), "{name}");
        }
        assert!(
            declared
                .iter()
                .any(|(n, v)| n == "floorplan.origin" && matches!(v, RosValue::DoubleArray(_)))
        );
        assert_eq!(from_ros(&RosValue::NotSet), None);
    }

    #[test]
    fn sets_are_validated_and_structural_ones_refused() {
        let gate = ParamGate::new(Params::default());
        // Unchanged values pass (ros2-client checks the declared values at start).
        assert!(
            gate.check("chunk.max_views", &RosValue::Integer(10))
                .is_ok()
        );
        let err = gate
            .check("chunk.max_views", &RosValue::Integer(3))
            .unwrap_err();
        assert!(err.contains("read-only at run time"), "{err}");
        let err = gate
            .check("ransac.confidence", &RosValue::Double(2.0))
            .unwrap_err();
        assert!(err.contains("ransac.confidence"), "{err}");
        let err = gate
            .check("alignment.min_inliers", &RosValue::String("x".into()))
            .unwrap_err();
        assert!(err.contains("alignment.min_inliers"), "{err}");
        let changed = gate
            .apply("alignment.min_inliers", &RosValue::Integer(25))
            .unwrap()
            .unwrap();
        assert_eq!(changed.alignment.min_inliers, 25);
        assert_eq!(gate.current().alignment.min_inliers, 25);
        assert_eq!(
            gate.apply("alignment.min_inliers", &RosValue::Integer(25)),
            Ok(None)
        );
        assert!(
            gate.check("tf_publish_rate", &RosValue::Double(5.0))
                .is_ok()
        );
        assert!(
            gate.check("tf_mode", &RosValue::String("none".into()))
                .is_err()
        );
        assert!(gate.check("nope", &RosValue::Integer(1)).is_err());
    }
}
