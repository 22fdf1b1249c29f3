//! Parameter values read with YAML rules: rcl parses both params files and `-p name:=value`
//! with them (rcl_yaml_param_parser), so `true` is a bool, `3` an integer, `0.05` a double,
//! `[1.0, 2.0]` a double array and anything else a string.

pub use fpl_core::params::{ParamField, ParamValue};
use serde::de::{Deserializer, MapAccess, SeqAccess, Visitor};
use std::fmt;

/// Parses the value part of `-p name:=value` with YAML scalar rules; an empty text is the
/// empty string (so `-p floorplan.path:=` clears a path).
pub fn parse_yaml(text: &str) -> Result<ParamValue, String> {
    if text.trim().is_empty() {
        return Ok(ParamValue::String(String::new()));
    }
    let node: YamlNode = crate::yaml::from_str_bounded(text).map_err(|err| first_line(&err))?;
    node.into_value()
}

/// The first line of an error message (YAML errors carry a multi-line source excerpt).
pub(crate) fn first_line(err: &dyn fmt::Display) -> String {
    err.to_string()
        .lines()
        .next()
        .unwrap_or_default()
        .to_string()
}

/// A YAML document as a tree, before it is known which parts are parameters.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum YamlNode {
    /// `~`, `null` or nothing.
    Null,
    /// A boolean scalar.
    Bool(bool),
    /// A signed integer scalar.
    Integer(i64),
    /// An unsigned integer above `i64::MAX`.
    BigInteger(u64),
    /// A floating-point scalar.
    Double(f64),
    /// Any other scalar.
    String(String),
    /// A sequence.
    Seq(Vec<YamlNode>),
    /// A mapping, in document order.
    Map(Vec<(YamlNode, YamlNode)>),
}

impl YamlNode {
    /// The text of a scalar used as a mapping key (`1:` is the key "1").
    pub(crate) fn key_text(&self) -> Option<String> {
        match self {
            Self::String(s) => Some(s.clone()),
            Self::Integer(i) => Some(i.to_string()),
            Self::BigInteger(u) => Some(u.to_string()),
            Self::Bool(b) => Some(b.to_string()),
            _ => None,
        }
    }

    /// A short description of the node for error messages.
    fn kind(&self) -> &'static str {
        match self {
            Self::Null => "null",
            Self::Bool(_) => "bool",
            Self::Integer(_) | Self::BigInteger(_) => "integer",
            Self::Double(_) => "double",
            Self::String(_) => "string",
            Self::Seq(_) => "list",
            Self::Map(_) => "mapping",
        }
    }

    /// Converts a scalar or a list of scalars of one type to a parameter value.
    pub(crate) fn into_value(self) -> Result<ParamValue, String> {
        match self {
            Self::Null => Err("null is not a parameter value".to_string()),
            Self::Bool(b) => Ok(ParamValue::Bool(b)),
            Self::Integer(i) => Ok(ParamValue::Integer(i)),
            Self::BigInteger(u) => Err(format!("integer {u} is outside the int64 range")),
            Self::Double(x) => Ok(ParamValue::Double(x)),
            Self::String(s) => Ok(ParamValue::String(s)),
            Self::Seq(items) => list_value(items),
            Self::Map(_) => Err("a mapping is not a parameter value".to_string()),
        }
    }
}

/// A YAML list as an array parameter: all bools, all integers, all numbers (doubles, with
/// integers widened) or all strings; an empty list is an empty double array.
fn list_value(items: Vec<YamlNode>) -> Result<ParamValue, String> {
    if items.iter().all(|x| matches!(x, YamlNode::Bool(_))) && !items.is_empty() {
        return Ok(ParamValue::BoolArray(
            items
                .iter()
                .filter_map(|x| match x {
                    YamlNode::Bool(b) => Some(*b),
                    _ => None,
                })
                .collect(),
        ));
    }
    if items.iter().all(|x| matches!(x, YamlNode::Integer(_))) && !items.is_empty() {
        return Ok(ParamValue::IntegerArray(
            items
                .iter()
                .filter_map(|x| match x {
                    YamlNode::Integer(i) => Some(*i),
                    _ => None,
                })
                .collect(),
        ));
    }
    if items.iter().all(|x| matches!(x, YamlNode::String(_))) && !items.is_empty() {
        return Ok(ParamValue::StringArray(
            items
                .into_iter()
                .filter_map(|x| match x {
                    YamlNode::String(s) => Some(s),
                    _ => None,
                })
                .collect(),
        ));
    }
    let mut doubles = Vec::with_capacity(items.len());
    for item in &items {
        match item {
            YamlNode::Double(x) => doubles.push(*x),
            YamlNode::Integer(i) => doubles.push(*i as f64),
            other => {
                return Err(format!(
                    "a list mixes types ({} among numbers); use one type per list",
                    other.kind()
                ));
            }
        }
    }
    Ok(ParamValue::DoubleArray(doubles))
}

impl<'de> serde::Deserialize<'de> for YamlNode {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(NodeVisitor)
    }
}

/// Builds a [`YamlNode`] from whatever the YAML deserializer reports.
struct NodeVisitor;

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = YamlNode;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a YAML value")
    }
    fn visit_unit<E>(self) -> Result<YamlNode, E> {
        Ok(YamlNode::Null)
    }
    fn visit_none<E>(self) -> Result<YamlNode, E> {
        Ok(YamlNode::Null)
    }
    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<YamlNode, D::Error> {
        d.deserialize_any(NodeVisitor)
    }
    fn visit_bool<E>(self, v: bool) -> Result<YamlNode, E> {
        Ok(YamlNode::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<YamlNode, E> {
        Ok(YamlNode::Integer(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<YamlNode, E> {
        Ok(i64::try_from(v).map_or(YamlNode::BigInteger(v), YamlNode::Integer))
    }
    fn visit_f64<E>(self, v: f64) -> Result<YamlNode, E> {
        Ok(YamlNode::Double(v))
    }
    fn visit_str<E>(self, v: &str) -> Result<YamlNode, E> {
        Ok(YamlNode::String(v.to_string()))
    }
    fn visit_string<E>(self, v: String) -> Result<YamlNode, E> {
        Ok(YamlNode::String(v))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<YamlNode, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element()? {
            items.push(item);
        }
        Ok(YamlNode::Seq(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<YamlNode, A::Error> {
        let mut entries = Vec::new();
        while let Some(entry) = map.next_entry()? {
            entries.push(entry);
        }
        Ok(YamlNode::Map(entries))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_scalars_get_ros_types() {
        assert_eq!(parse_yaml("true"), Ok(ParamValue::Bool(true)));
        assert_eq!(parse_yaml("3"), Ok(ParamValue::Integer(3)));
        assert_eq!(parse_yaml("-3"), Ok(ParamValue::Integer(-3)));
        assert_eq!(parse_yaml("0.05"), Ok(ParamValue::Double(0.05)));
        assert_eq!(
            parse_yaml("camera/image_raw"),
            Ok(ParamValue::String("camera/image_raw".into()))
        );
        assert_eq!(parse_yaml("'3'"), Ok(ParamValue::String("3".into())));
        assert_eq!(parse_yaml(""), Ok(ParamValue::String("".into())));
        assert_eq!(
            parse_yaml("[1.0, 2, 0.0]"),
            Ok(ParamValue::DoubleArray(vec![1.0, 2.0, 0.0]))
        );
        assert_eq!(
            parse_yaml("[1, 2]"),
            Ok(ParamValue::IntegerArray(vec![1, 2]))
        );
        assert_eq!(
            parse_yaml("[a, b]"),
            Ok(ParamValue::StringArray(vec!["a".into(), "b".into()]))
        );
    }

    #[test]
    fn non_values_are_refused() {
        assert!(parse_yaml("~").is_err());
        assert!(parse_yaml("{a: 1}").is_err());
        assert!(parse_yaml("[1, a]").is_err());
        assert!(parse_yaml("9223372036854775808").is_err());
    }

    #[test]
    fn display_reads_back() {
        let values = [
            ParamValue::Bool(false),
            ParamValue::Integer(-7),
            ParamValue::Double(1.0),
            ParamValue::Double(1e-5),
            ParamValue::String("3".into()),
            ParamValue::String("with \"quote\"".into()),
            ParamValue::String("".into()),
            ParamValue::DoubleArray(vec![0.0, 1.5, -2.0]),
            ParamValue::StringArray(vec!["a b".into(), "true".into()]),
        ];
        for value in values {
            let text = value.to_string();
            assert_eq!(parse_yaml(&text), Ok(value), "{text}");
        }
    }
}
