//! Parameter values as ROS 2 types them (`rcl_interfaces/msg/ParameterType`: bool, integer,
//! double, string and their arrays), and the Rust field types that convert from and to them.
//!
//! [`ParamValue`]'s `Display` is YAML syntax that reads back to the same value (rcl parses
//! params files and `-p name:=value` with YAML rules).

use super::Range;
use std::fmt;

/// One parameter value with its ROS 2 type.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// `bool`.
    Bool(bool),
    /// `integer` (int64).
    Integer(i64),
    /// `double`.
    Double(f64),
    /// `string`.
    String(String),
    /// `bool_array`.
    BoolArray(Vec<bool>),
    /// `integer_array`.
    IntegerArray(Vec<i64>),
    /// `double_array`.
    DoubleArray(Vec<f64>),
    /// `string_array`.
    StringArray(Vec<String>),
}

impl ParamValue {
    /// The ROS 2 type name (`ros2 param describe` spelling).
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Bool(_) => "bool",
            Self::Integer(_) => "integer",
            Self::Double(_) => "double",
            Self::String(_) => "string",
            Self::BoolArray(_) => "bool_array",
            Self::IntegerArray(_) => "integer_array",
            Self::DoubleArray(_) => "double_array",
            Self::StringArray(_) => "string_array",
        }
    }
}

/// Writes a double so that YAML reads it back as a double (`1.0`, not `1`).
fn write_double(f: &mut fmt::Formatter<'_>, x: f64) -> fmt::Result {
    write!(f, "{x:?}")
}

/// Writes a string as a double-quoted YAML (and JSON) scalar.
fn write_string(f: &mut fmt::Formatter<'_>, s: &str) -> fmt::Result {
    f.write_str("\"")?;
    for c in s.chars() {
        match c {
            '"' => f.write_str("\\\"")?,
            '\\' => f.write_str("\\\\")?,
            '\n' => f.write_str("\\n")?,
            '\r' => f.write_str("\\r")?,
            '\t' => f.write_str("\\t")?,
            c if c.is_control() => write!(f, "\\u{:04x}", u32::from(c))?,
            c => write!(f, "{c}")?,
        }
    }
    f.write_str("\"")
}

/// Writes `[a, b, c]` with `item` for each element.
fn write_list<T>(
    f: &mut fmt::Formatter<'_>,
    items: &[T],
    item: impl Fn(&mut fmt::Formatter<'_>, &T) -> fmt::Result,
) -> fmt::Result {
    f.write_str("[")?;
    for (i, x) in items.iter().enumerate() {
        if i > 0 {
            f.write_str(", ")?;
        }
        item(f, x)?;
    }
    f.write_str("]")
}

impl fmt::Display for ParamValue {
    /// YAML syntax that reads back to the same value.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Bool(b) => write!(f, "{b}"),
            Self::Integer(i) => write!(f, "{i}"),
            Self::Double(x) => write_double(f, *x),
            Self::String(s) => write_string(f, s),
            Self::BoolArray(v) => write_list(f, v, |f, b| write!(f, "{b}")),
            Self::IntegerArray(v) => write_list(f, v, |f, i| write!(f, "{i}")),
            Self::DoubleArray(v) => write_list(f, v, |f, x| write_double(f, *x)),
            Self::StringArray(v) => write_list(f, v, |f, s| write_string(f, s)),
        }
    }
}

/// A Rust type that a parameter can have, with its conversion from and to [`ParamValue`].
pub trait ParamField: Sized {
    /// The expected type, as error messages and the parameter listing show it.
    const TYPE: &'static str;
    /// The value as a parameter.
    fn to_param(&self) -> ParamValue;
    /// The field from a parameter value; `None` when the value has the wrong type or range.
    fn from_param(value: &ParamValue) -> Option<Self>;
    /// The first number of the value outside `range` (`None` for non-numeric types).
    fn outside(&self, range: &Range) -> Option<f64> {
        let _ = range;
        None
    }
}

impl ParamField for bool {
    const TYPE: &'static str = "bool";
    fn to_param(&self) -> ParamValue {
        ParamValue::Bool(*self)
    }
    fn from_param(value: &ParamValue) -> Option<Self> {
        match value {
            ParamValue::Bool(b) => Some(*b),
            _ => None,
        }
    }
}

impl ParamField for f64 {
    const TYPE: &'static str = "double";
    fn to_param(&self) -> ParamValue {
        ParamValue::Double(*self)
    }
    /// Integers are widened: `resolution: 1` means 1.0 (rclcpp would refuse it).
    fn from_param(value: &ParamValue) -> Option<Self> {
        match value {
            ParamValue::Double(x) => Some(*x),
            ParamValue::Integer(i) => Some(*i as f64),
            _ => None,
        }
    }
    fn outside(&self, range: &Range) -> Option<f64> {
        let x = *self;
        (!range.contains(x)).then_some(x)
    }
}

impl ParamField for String {
    const TYPE: &'static str = "string";
    fn to_param(&self) -> ParamValue {
        ParamValue::String(self.clone())
    }
    fn from_param(value: &ParamValue) -> Option<Self> {
        match value {
            ParamValue::String(s) => Some(s.clone()),
            _ => None,
        }
    }
}

impl ParamField for u64 {
    const TYPE: &'static str = "integer (>= 0)";
    fn to_param(&self) -> ParamValue {
        ParamValue::Integer(i64::try_from(*self).unwrap_or(i64::MAX))
    }
    fn from_param(value: &ParamValue) -> Option<Self> {
        match value {
            ParamValue::Integer(i) => u64::try_from(*i).ok(),
            _ => None,
        }
    }
    fn outside(&self, range: &Range) -> Option<f64> {
        let x = *self as f64;
        (!range.contains(x)).then_some(x)
    }
}

impl ParamField for u32 {
    const TYPE: &'static str = "integer (>= 0)";
    fn to_param(&self) -> ParamValue {
        ParamValue::Integer(i64::from(*self))
    }
    fn from_param(value: &ParamValue) -> Option<Self> {
        match value {
            ParamValue::Integer(i) => u32::try_from(*i).ok(),
            _ => None,
        }
    }
    fn outside(&self, range: &Range) -> Option<f64> {
        let x = f64::from(*self);
        (!range.contains(x)).then_some(x)
    }
}

impl ParamField for usize {
    const TYPE: &'static str = "integer (>= 0)";
    fn to_param(&self) -> ParamValue {
        ParamValue::Integer(i64::try_from(*self).unwrap_or(i64::MAX))
    }
    fn from_param(value: &ParamValue) -> Option<Self> {
        match value {
            ParamValue::Integer(i) => usize::try_from(*i).ok(),
            _ => None,
        }
    }
    fn outside(&self, range: &Range) -> Option<f64> {
        let x = *self as f64;
        (!range.contains(x)).then_some(x)
    }
}

impl ParamField for [f64; 3] {
    const TYPE: &'static str = "double_array (3 values)";
    fn to_param(&self) -> ParamValue {
        ParamValue::DoubleArray(self.to_vec())
    }
    fn from_param(value: &ParamValue) -> Option<Self> {
        let values: Vec<f64> = match value {
            ParamValue::DoubleArray(v) => v.clone(),
            ParamValue::IntegerArray(v) => v.iter().map(|i| *i as f64).collect(),
            _ => return None,
        };
        values.try_into().ok()
    }
    fn outside(&self, range: &Range) -> Option<f64> {
        self.iter().copied().find(|x| !range.contains(*x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_convert_with_ranges() {
        assert_eq!(f64::from_param(&ParamValue::Integer(2)), Some(2.0));
        assert_eq!(usize::from_param(&ParamValue::Integer(-1)), None);
        assert_eq!(u64::from_param(&ParamValue::Double(1.0)), None);
        assert_eq!(
            <[f64; 3]>::from_param(&ParamValue::IntegerArray(vec![1, 2, 3])),
            Some([1.0, 2.0, 3.0])
        );
        assert_eq!(
            <[f64; 3]>::from_param(&ParamValue::DoubleArray(vec![1.0])),
            None
        );
        assert_eq!(String::from_param(&ParamValue::Integer(3)), None);
    }

    #[test]
    fn numbers_outside_a_range_are_found() {
        let r = Range::closed(0.0, 10.0);
        assert_eq!(5.0f64.outside(&r), None);
        assert_eq!(1e100f64.outside(&r), Some(1e100));
        assert!(f64::NAN.outside(&r).is_some_and(f64::is_nan));
        assert_eq!(11usize.outside(&r), Some(11.0));
        assert_eq!([1.0, 20.0, 3.0].outside(&r), Some(20.0));
        assert_eq!("x".to_string().outside(&r), None);
    }

    #[test]
    fn strings_are_quoted_for_yaml() {
        assert_eq!(
            ParamValue::String("a \"b\"\n".into()).to_string(),
            "\"a \\\"b\\\"\\n\""
        );
        assert_eq!(ParamValue::Double(1.0).to_string(), "1.0");
        assert_eq!(
            ParamValue::DoubleArray(vec![1.0, -2.5]).to_string(),
            "[1.0, -2.5]"
        );
    }
}
