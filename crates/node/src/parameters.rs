//! The parameters of the node as `ros2 param` sees them: every parameter of [`Params`] is
//! declared with its value in ros2-client's store, and a set is checked by
//! [`ParamGate::check`]: the same value is always accepted; while the node is unconfigured
//! (lifecycle) any parameter may change, when the whole set validates; once it is configured,
//! only a parameter the node applies at run time ([`is_live_param`]) may, and the rest are
//! refused with "read-only at run time". Accepted values go to the worker.
//! [`descriptor`] is what `ros2 param describe` shows: type, doc line, range, read-only.

use fpl_engine::live_hooks::is_runtime_param;
use fpl_engine::params::{ParamDescriptor, Range};
use fpl_engine::params::{ParamValue, Params};
use ros2_client::ParameterValue as RosValue;
use ros2_client::parameters::raw;
use std::sync::atomic::{AtomicBool, Ordering};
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
    configured: Arc<AtomicBool>,
}

impl ParamGate {
    /// A gate holding `params`.
    pub fn new(params: Params) -> Self {
        Self {
            current: Arc::new(Mutex::new(params)),
            configured: Arc::new(AtomicBool::new(false)),
        }
    }

    /// Marks the node configured (only run-time parameters may change) or not (any may).
    pub fn set_configured(&self, configured: bool) {
        self.configured.store(configured, Ordering::SeqCst);
    }

    /// Whether the node is configured.
    pub fn configured(&self) -> bool {
        self.configured.load(Ordering::SeqCst)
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
        if !is_live_param(name) && self.configured() {
            return Err(format!(
                "{name} is read-only at run time: clean the node up (lifecycle) or restart it to change it"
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

/// The ROS parameter type code of a value (rcl_interfaces/msg/ParameterType).
fn type_code(value: &ParamValue) -> u8 {
    use raw::ParameterType as T;
    match value {
        ParamValue::Bool(_) => T::BOOL,
        ParamValue::Integer(_) => T::INTEGER,
        ParamValue::Double(_) => T::DOUBLE,
        ParamValue::String(_) => T::STRING,
        ParamValue::BoolArray(_) => T::BOOL_ARRAY,
        ParamValue::IntegerArray(_) => T::INTEGER_ARRAY,
        ParamValue::DoubleArray(_) => T::DOUBLE_ARRAY,
        ParamValue::StringArray(_) => T::STRING_ARRAY,
    }
}

/// The next representable f64 above (`up`) or below `x`; infinities and NaN stay.
pub fn next_float(x: f64, up: bool) -> f64 {
    if x.is_nan() || x.is_infinite() {
        return x;
    }
    if x == 0.0 {
        let tiny = f64::from_bits(1);
        return if up { tiny } else { -tiny };
    }
    let bits = x.to_bits();
    // Away from zero is one more in the bit pattern, for either sign.
    f64::from_bits(if (x > 0.0) == up { bits + 1 } else { bits - 1 })
}

/// The range as ROS states it (closed ends): an open end becomes the nearest value inside.
fn closed_ends(range: &Range) -> (f64, f64) {
    let from = if range.min_open {
        next_float(range.min, true)
    } else {
        range.min
    };
    let to = if range.max_open {
        next_float(range.max, false)
    } else {
        range.max
    };
    (from, to)
}

/// An integer range as ROS states it: the integers inside `range`, clamped to i64.
fn integer_ends(range: &Range) -> (i64, i64) {
    let from = if range.min_open {
        range.min.floor() + 1.0
    } else {
        range.min.ceil()
    };
    let to = if range.max_open {
        range.max.ceil() - 1.0
    } else {
        range.max.floor()
    };
    // `as` saturates at the i64 ends.
    (from as i64, to as i64)
}

/// What `describe_parameters` answers for `d`: its type, its doc line (with the type text,
/// which names a string's choices), the validator's range, and `read_only` for a parameter
/// that cannot change once the node is configured.
pub fn descriptor(d: &ParamDescriptor) -> raw::ParameterDescriptor {
    let (mut floating_point_range, mut integer_range) = (Vec::new(), Vec::new());
    let mut constraints = vec![format!("type: {}", d.type_name)];
    if let Some(range) = &d.range {
        constraints.push(format!("range: {range}"));
        match d.default {
            ParamValue::Integer(_) => {
                let (from_value, to_value) = integer_ends(range);
                integer_range.push(raw::IntegerRange {
                    from_value,
                    to_value,
                    step: 0,
                });
            }
            ParamValue::Double(_) | ParamValue::DoubleArray(_) => {
                let (from_value, to_value) = closed_ends(range);
                floating_point_range.push(raw::FloatingPointRange {
                    from_value,
                    to_value,
                    step: 0.0,
                });
            }
            _ => {}
        }
    }
    let read_only = !is_live_param(&d.name);
    if read_only {
        constraints.push("set while the node is unconfigured (lifecycle), or restart".into());
    }
    raw::ParameterDescriptor {
        name: d.name.clone(),
        r#type: type_code(&d.default),
        description: d.doc.clone(),
        additional_constraints: constraints.join("; "),
        read_only,
        dynamic_typing: false,
        floating_point_range,
        integer_range,
    }
}

/// The descriptors of `names`, in order; an unknown name gets type NOT_SET (rclcpp's answer).
pub fn describe(names: &[String]) -> Vec<raw::ParameterDescriptor> {
    let all = Params::descriptors();
    names
        .iter()
        .map(|name| match all.iter().find(|d| &d.name == name) {
            Some(d) => descriptor(d),
            None => raw::ParameterDescriptor {
                name: name.clone(),
                r#type: raw::ParameterType::NOT_SET,
                description: "no such parameter".into(),
                additional_constraints: String::new(),
                read_only: true,
                dynamic_typing: false,
                floating_point_range: Vec::new(),
                integer_range: Vec::new(),
            },
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A value of the descriptor's type at `x`.
    fn value_at(d: &raw::ParameterDescriptor, x: f64, i: i64) -> RosValue {
        if d.r#type == raw::ParameterType::INTEGER {
            RosValue::Integer(i)
        } else if d.r#type == raw::ParameterType::DOUBLE_ARRAY {
            RosValue::DoubleArray(vec![x; 3])
        } else {
            RosValue::Double(x)
        }
    }

    /// Whether `got` is the validator refusing `name` for its range (or, for an unsigned
    /// parameter, its type refusing a negative number). A value inside the range may still
    /// break a rule relating it to another parameter at its default (a minimum depth of
    /// 1000 m above the default maximum): that is not the range.
    fn refused_by_range(got: &Result<Params, String>, name: &str) -> bool {
        let range = Params::descriptors()
            .into_iter()
            .find(|d| d.name == name)
            .and_then(|d| d.range)
            .unwrap();
        got.as_ref().err().is_some_and(|e| {
            e.contains(&format!("`{name}`"))
                && (e.contains(&format!("must be in {range}")) || e.contains("expects"))
        })
    }

    #[test]
    fn every_range_described_is_exactly_what_the_validator_accepts() {
        let unconfigured = ParamGate::new(Params::default());
        let mut checked = 0;
        for d in describe(&Params::names()) {
            for r in &d.floating_point_range {
                let inside = [r.from_value, r.to_value];
                let outside = [
                    next_float(r.from_value, false),
                    next_float(r.to_value, true),
                ];
                for (x, ok) in inside
                    .iter()
                    .map(|x| (x, true))
                    .chain(outside.iter().map(|x| (x, false)))
                {
                    if !x.is_finite() {
                        continue;
                    }
                    let got = unconfigured.check(&d.name, &value_at(&d, *x, 0));
                    assert_eq!(
                        refused_by_range(&got, &d.name),
                        !ok,
                        "{} = {x}: {got:?}",
                        d.name
                    );
                    checked += 1;
                }
            }
            for r in &d.integer_range {
                for (i, ok) in [
                    (r.from_value, true),
                    (r.to_value, true),
                    (r.from_value.saturating_sub(1), r.from_value == i64::MIN),
                    (r.to_value.saturating_add(1), r.to_value == i64::MAX),
                ] {
                    let got = unconfigured.check(&d.name, &value_at(&d, 0.0, i));
                    assert_eq!(
                        refused_by_range(&got, &d.name),
                        !ok,
                        "{} = {i}: {got:?}",
                        d.name
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 200, "{checked} ends checked");
    }

    #[test]
    fn descriptors_name_type_doc_and_what_changes_at_run_time() {
        let all = describe(&Params::names());
        assert_eq!(all.len(), Params::names().len());
        let by = |n: &str| all.iter().find(|d| d.name == n).unwrap().clone();
        let d = by("chunk.max_views");
        assert_eq!(d.r#type, raw::ParameterType::INTEGER);
        assert!(d.read_only && !d.description.is_empty());
        assert_eq!(d.integer_range.len(), 1);
        let d = by("alignment.min_inliers");
        assert!(!d.read_only, "applied at run time");
        let d = by("diagnostics_rate");
        // (0, 100]: 0 itself is refused, so the range starts just above it.
        assert_eq!(d.floating_point_range[0].from_value, f64::from_bits(1));
        assert_eq!(next_float(1.0, true), 1.0 + f64::EPSILON);
        assert_eq!(next_float(-1.0, false), -1.0 - f64::EPSILON);
        assert_eq!(next_float(1.0, false), 1.0 - f64::EPSILON / 2.0);
        assert!(
            d.additional_constraints.contains("(0, 100]"),
            "{}",
            d.additional_constraints
        );
        let d = by("reconstruction.backend");
        assert_eq!(d.r#type, raw::ParameterType::STRING);
        assert!(
            d.additional_constraints.contains("depth"),
            "{}",
            d.additional_constraints
        );
        let unknown = describe(&["nope".to_string()]);
        assert_eq!(unknown[0].r#type, raw::ParameterType::NOT_SET);
    }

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
    fn anything_valid_may_change_while_unconfigured() {
        let gate = ParamGate::new(Params::default());
        assert!(!gate.configured());
        let changed = gate
            .apply("chunk.max_views", &RosValue::Integer(4))
            .unwrap()
            .unwrap();
        assert_eq!(changed.chunk.max_views, 4);
        let err = gate
            .check("chunk.max_views", &RosValue::Integer(-1))
            .unwrap_err();
        assert!(err.contains("chunk.max_views"), "{err}");
    }

    #[test]
    fn sets_are_validated_and_structural_ones_refused() {
        let gate = ParamGate::new(Params::default());
        gate.set_configured(true);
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
