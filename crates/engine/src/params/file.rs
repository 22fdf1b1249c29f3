//! ROS 2 params files: node sections, wildcards and nested keys, as rcl_yaml_param_parser and
//! rclcpp read them.
//!
//! A file maps node names to `ros__parameters:`. Names are fully qualified patterns
//! (`floorplan_localizer` means `/floorplan_localizer`); `/*` matches one namespace token and
//! `/**` any number (rclcpp's `parameter_map_from`). Node names may also be nested
//! (`robot1: floorplan_localizer: ros__parameters:`). Parameters nest into dotted names
//! (`chunk: max_views: 10` is `chunk.max_views`) or are written dotted already.
//!
//! Precedence: the sections that match the node apply wildcard sections first and exact names
//! last, so the node's own section wins whatever the order in the file (rclcpp uses file order;
//! a later wildcard there silently overrides the node's section).

use super::error::ParamsError;
use super::value::{ParamValue, YamlNode, first_line};

/// The key under a node name that holds its parameters.
const PARAMS_KEY: &str = "ros__parameters";

/// One node section of a params file.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// The node name pattern, fully qualified (`/**`, `/robot1/floorplan_localizer`).
    pub node_pattern: String,
    /// The parameters with dotted names, in file order.
    pub values: Vec<(String, ParamValue)>,
}

impl Section {
    /// Whether the pattern has a `*` or `**` token.
    pub fn is_wildcard(&self) -> bool {
        self.node_pattern.split('/').any(|t| t == "*" || t == "**")
    }
}

/// A parsed params file.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamsFile {
    /// The file name (or `<string>`) for messages.
    pub origin: String,
    /// The sections, in file order.
    pub sections: Vec<Section>,
}

impl ParamsFile {
    /// Parses the YAML text of a params file.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ParamsError> {
        let root: YamlNode =
            crate::yaml::from_str_bounded(text).map_err(|err| ParamsError::Yaml {
                origin: origin.to_string(),
                message: first_line(&err),
            })?;
        let mut sections = Vec::new();
        match root {
            YamlNode::Map(entries) => collect_sections(origin, "", entries, &mut sections)?,
            YamlNode::Null => {}
            _ => {
                return Err(layout(
                    origin,
                    "the top level must map node names to parameters",
                ));
            }
        }
        Ok(Self {
            origin: origin.to_string(),
            sections,
        })
    }

    /// The values that apply to the node `node_fqn` (wildcard sections first, then the node's
    /// own). A file with sections of which none match is an error; an empty file is not.
    pub fn values_for(&self, node_fqn: &str) -> Result<Vec<(String, ParamValue)>, ParamsError> {
        let node = fully_qualified(node_fqn);
        let matching: Vec<&Section> = self
            .sections
            .iter()
            .filter(|s| pattern_matches(&s.node_pattern, &node))
            .collect();
        if matching.is_empty() && !self.sections.is_empty() {
            return Err(ParamsError::NoSection {
                origin: self.origin.clone(),
                node,
                sections: self
                    .sections
                    .iter()
                    .map(|s| s.node_pattern.clone())
                    .collect(),
            });
        }
        let wildcards = matching.iter().filter(|s| s.is_wildcard());
        let exact = matching.iter().filter(|s| !s.is_wildcard());
        Ok(wildcards
            .chain(exact)
            .flat_map(|s| s.values.iter().cloned())
            .collect())
    }
}

/// A [`ParamsError::Layout`].
fn layout(origin: &str, reason: &str) -> ParamsError {
    ParamsError::Layout {
        origin: origin.to_string(),
        reason: reason.to_string(),
    }
}

/// `name` with a leading `/`.
pub fn fully_qualified(name: &str) -> String {
    if name.starts_with('/') {
        name.to_string()
    } else {
        format!("/{name}")
    }
}

/// Joins a node-name prefix and a key (`/robot1` + `floorplan_localizer`).
fn join_node(prefix: &str, key: &str) -> String {
    let key = key.trim_matches('/');
    if prefix.is_empty() {
        format!("/{key}")
    } else {
        format!("{prefix}/{key}")
    }
}

/// Walks node-name keys down to `ros__parameters` maps.
fn collect_sections(
    origin: &str,
    prefix: &str,
    entries: Vec<(YamlNode, YamlNode)>,
    sections: &mut Vec<Section>,
) -> Result<(), ParamsError> {
    for (key, value) in entries {
        let Some(key) = key.key_text() else {
            return Err(layout(origin, "a node name must be a string"));
        };
        let node = join_node(prefix, &key);
        let YamlNode::Map(inner) = value else {
            return Err(layout(
                origin,
                &format!("node `{node}` must hold `{PARAMS_KEY}:`"),
            ));
        };
        let has_params = inner
            .iter()
            .any(|(k, _)| k.key_text().as_deref() == Some(PARAMS_KEY));
        if !has_params {
            collect_sections(origin, &node, inner, sections)?;
            continue;
        }
        if inner.len() != 1 {
            return Err(layout(
                origin,
                &format!("node `{node}` must hold only `{PARAMS_KEY}:`"),
            ));
        }
        let mut values = Vec::new();
        for (_, params) in inner {
            flatten_params(origin, &node, "", params, &mut values)?;
        }
        sections.push(Section {
            node_pattern: node,
            values,
        });
    }
    Ok(())
}

/// Flattens nested parameter maps into dotted names.
fn flatten_params(
    origin: &str,
    section: &str,
    prefix: &str,
    node: YamlNode,
    out: &mut Vec<(String, ParamValue)>,
) -> Result<(), ParamsError> {
    let YamlNode::Map(entries) = node else {
        if prefix.is_empty() {
            if node == YamlNode::Null {
                return Ok(());
            }
            return Err(layout(
                origin,
                &format!("`{PARAMS_KEY}` of node `{section}` must be a mapping"),
            ));
        }
        let value = node.into_value().map_err(|reason| ParamsError::BadValue {
            origin: origin.to_string(),
            name: prefix.to_string(),
            reason,
        })?;
        if out.iter().any(|(name, _)| name == prefix) {
            return Err(ParamsError::Duplicate {
                origin: origin.to_string(),
                section: section.to_string(),
                name: prefix.to_string(),
            });
        }
        out.push((prefix.to_string(), value));
        return Ok(());
    };
    for (key, value) in entries {
        let Some(key) = key.key_text() else {
            return Err(layout(origin, "a parameter name must be a string"));
        };
        let name = if prefix.is_empty() {
            key
        } else {
            format!("{prefix}.{key}")
        };
        flatten_params(origin, section, &name, value, out)?;
    }
    Ok(())
}

/// Whether the node-name pattern matches the fully qualified node name: `*` is one token,
/// `**` zero or more, anything else must be equal.
pub fn pattern_matches(pattern: &str, node_fqn: &str) -> bool {
    let pattern: Vec<&str> = tokens(pattern);
    let name: Vec<&str> = tokens(node_fqn);
    match_tokens(&pattern, &name)
}

/// The non-empty `/`-separated tokens of a name.
fn tokens(name: &str) -> Vec<&str> {
    name.split('/').filter(|t| !t.is_empty()).collect()
}

/// Token-wise glob match.
fn match_tokens(pattern: &[&str], name: &[&str]) -> bool {
    match pattern.split_first() {
        None => name.is_empty(),
        Some((&"**", rest)) => (0..=name.len()).any(|skip| match_tokens(rest, &name[skip..])),
        Some((&"*", rest)) => !name.is_empty() && match_tokens(rest, &name[1..]),
        Some((token, rest)) => name
            .split_first()
            .is_some_and(|(first, tail)| first == token && match_tokens(rest, tail)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_follow_rclcpp() {
        assert!(pattern_matches("/**", "/floorplan_localizer"));
        assert!(pattern_matches("/**", "/robot1/floorplan_localizer"));
        assert!(pattern_matches(
            "/floorplan_localizer",
            "/floorplan_localizer"
        ));
        assert!(!pattern_matches(
            "/floorplan_localizer",
            "/robot1/floorplan_localizer"
        ));
        assert!(pattern_matches(
            "/*/floorplan_localizer",
            "/robot1/floorplan_localizer"
        ));
        assert!(!pattern_matches(
            "/*/floorplan_localizer",
            "/floorplan_localizer"
        ));
        assert!(pattern_matches(
            "/**/floorplan_localizer",
            "/floorplan_localizer"
        ));
        assert!(pattern_matches(
            "/**/floorplan_localizer",
            "/a/b/floorplan_localizer"
        ));
        assert!(pattern_matches("/robot1/*", "/robot1/floorplan_localizer"));
        assert!(!pattern_matches("/robot2/*", "/robot1/floorplan_localizer"));
    }

    #[test]
    fn nested_node_names_and_flattening() {
        let text = "robot1:\n  floorplan_localizer:\n    ros__parameters:\n      chunk:\n        max_views: 4\n      frames.map: world\n";
        let file = ParamsFile::parse(text, "t.yaml").unwrap();
        assert_eq!(file.sections.len(), 1);
        assert_eq!(file.sections[0].node_pattern, "/robot1/floorplan_localizer");
        assert_eq!(
            file.sections[0].values,
            vec![
                ("chunk.max_views".to_string(), ParamValue::Integer(4)),
                ("frames.map".to_string(), ParamValue::String("world".into())),
            ]
        );
    }

    #[test]
    fn layout_errors() {
        let missing = "floorplan_localizer:\n  chunk: 3\n";
        assert!(matches!(
            ParamsFile::parse(missing, "x"),
            Err(ParamsError::Layout { .. })
        ));
        let extra = "floorplan_localizer:\n  ros__parameters: {a: 1}\n  other: 2\n";
        assert!(matches!(
            ParamsFile::parse(extra, "x"),
            Err(ParamsError::Layout { .. })
        ));
        let twice = "/**:\n  ros__parameters:\n    chunk: {max_views: 3}\n    chunk.max_views: 4\n";
        assert!(matches!(
            ParamsFile::parse(twice, "x"),
            Err(ParamsError::Duplicate { .. })
        ));
        assert!(matches!(
            ParamsFile::parse("a: [", "x"),
            Err(ParamsError::Yaml { .. })
        ));
        let null = "/**:\n  ros__parameters:\n    floorplan.path: ~\n";
        assert!(matches!(
            ParamsFile::parse(null, "x"),
            Err(ParamsError::BadValue { .. })
        ));
    }

    #[test]
    fn own_section_wins_over_a_later_wildcard() {
        let text = "floorplan_localizer:\n  ros__parameters:\n    random_seed: 1\n/**:\n  ros__parameters:\n    random_seed: 2\n    use_sim_time: true\n";
        let file = ParamsFile::parse(text, "x").unwrap();
        let values = file.values_for("floorplan_localizer").unwrap();
        assert_eq!(
            values.last(),
            Some(&("random_seed".to_string(), ParamValue::Integer(1)))
        );
        let other = file.values_for("/robot1/floorplan_localizer").unwrap();
        assert_eq!(other.len(), 2);
        let none = ParamsFile::parse("other_node:\n  ros__parameters: {a: 1}\n", "x").unwrap();
        assert!(matches!(
            none.values_for("/floorplan_localizer"),
            Err(ParamsError::NoSection { .. })
        ));
    }
}
