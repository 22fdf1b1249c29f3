//! ROS 2 names: validation, expansion and remapping, as rcl does them (design article "Topic
//! and Service name mapping to DDS", rcl `rcl_expand_topic_name` and `rcl_remap_*`).
//!
//! A relative name resolves in the node's namespace (`ping` -> `/my_ns/ping`), `~` is the
//! node's private namespace (`~/ping` -> `/my_ns/my_node/ping`), an absolute name stays, and
//! `{node}`, `{ns}` / `{namespace}` are substituted. Remap rules (`-r from:=to`) compare the
//! *expanded* name with the expanded `from` of each rule; the first match wins and its `to` is
//! expanded in turn (method.md §3, 3.4).

use thiserror::Error;

/// Why a name is not a valid ROS 2 name.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum NameError {
    /// The name is empty.
    #[error("empty {kind}")]
    Empty {
        /// What was being named (`topic name`, `node name`, `namespace`).
        kind: &'static str,
    },
    /// A character outside `[A-Za-z0-9_]` (and `/` between tokens).
    #[error("{kind} `{name}` has the invalid character `{character}`")]
    BadCharacter {
        /// What was being named.
        kind: &'static str,
        /// The name.
        name: String,
        /// The character.
        character: char,
    },
    /// A token starts with a digit.
    #[error("{kind} `{name}`: token `{token}` starts with a digit")]
    StartsWithDigit {
        /// What was being named.
        kind: &'static str,
        /// The name.
        name: String,
        /// The token.
        token: String,
    },
    /// A `//` or a trailing `/`.
    #[error("{kind} `{name}` has an empty token (`//` or a trailing `/`)")]
    EmptyToken {
        /// What was being named.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A namespace must be absolute.
    #[error("namespace `{name}` must start with `/`")]
    NotAbsolute {
        /// The namespace.
        name: String,
    },
    /// `~` must stand alone or be followed by `/`.
    #[error("topic name `{name}`: `~` must be followed by `/` or end the name")]
    BadTilde {
        /// The name.
        name: String,
    },
    /// A `{...}` other than `{node}`, `{ns}` and `{namespace}`.
    #[error("topic name `{name}`: unknown substitution `{{{substitution}}}`")]
    UnknownSubstitution {
        /// The name.
        name: String,
        /// The text between the braces.
        substitution: String,
    },
}

/// A node's name and namespace, after `__node` / `__ns` remapping.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeIdentity {
    /// Node name (`floorplan_localizer`).
    pub name: String,
    /// Absolute namespace (`/` or `/robot1`).
    pub namespace: String,
}

impl NodeIdentity {
    /// A validated identity.
    pub fn new(name: &str, namespace: &str) -> Result<Self, NameError> {
        validate_node_name(name)?;
        validate_namespace(namespace)?;
        Ok(Self {
            name: name.to_string(),
            namespace: namespace.to_string(),
        })
    }

    /// `/<ns>/<name>` (`/floorplan_localizer` in the root namespace).
    pub fn fully_qualified_name(&self) -> String {
        join(&self.namespace, &self.name)
    }
}

/// Which names a remap rule applies to (`rostopic://` and `rosservice://` prefixes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RemapKind {
    /// Topics and services.
    Any,
    /// Topics only.
    Topic,
    /// Services only.
    Service,
}

/// One `-r [node:]from:=to` rule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RemapRule {
    /// Only for the node of this name, when given.
    pub node: Option<String>,
    /// The name to replace (expanded before comparing).
    pub from: String,
    /// The replacement (expanded).
    pub to: String,
    /// Topics, services or both.
    pub kind: RemapKind,
}

impl RemapRule {
    /// Whether the rule applies to names of a node called `node_name`.
    pub fn applies_to(&self, node_name: &str) -> bool {
        self.node.as_deref().is_none_or(|n| n == node_name)
    }
}

/// `ns` + `/` + `name`, without a double slash in the root namespace.
fn join(namespace: &str, name: &str) -> String {
    if namespace == "/" {
        format!("/{name}")
    } else {
        format!("{namespace}/{name}")
    }
}

/// Checks one token: non-empty, `[A-Za-z0-9_]`, not starting with a digit.
fn validate_token(kind: &'static str, name: &str, token: &str) -> Result<(), NameError> {
    if token.is_empty() {
        return Err(NameError::EmptyToken {
            kind,
            name: name.to_string(),
        });
    }
    if let Some(character) = token
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_'))
    {
        return Err(NameError::BadCharacter {
            kind,
            name: name.to_string(),
            character,
        });
    }
    if token.starts_with(|c: char| c.is_ascii_digit()) {
        return Err(NameError::StartsWithDigit {
            kind,
            name: name.to_string(),
            token: token.to_string(),
        });
    }
    Ok(())
}

/// A node name: one token.
pub fn validate_node_name(name: &str) -> Result<(), NameError> {
    if name.is_empty() {
        return Err(NameError::Empty { kind: "node name" });
    }
    validate_token("node name", name, name)
}

/// An absolute namespace: `/` or `/token(/token)*`.
pub fn validate_namespace(namespace: &str) -> Result<(), NameError> {
    if namespace.is_empty() {
        return Err(NameError::Empty { kind: "namespace" });
    }
    let Some(rest) = namespace.strip_prefix('/') else {
        return Err(NameError::NotAbsolute {
            name: namespace.to_string(),
        });
    };
    if rest.is_empty() {
        return Ok(());
    }
    rest.split('/')
        .try_for_each(|token| validate_token("namespace", namespace, token))
}

/// A fully qualified topic name: `/token(/token)*`.
fn validate_full_name(name: &str) -> Result<(), NameError> {
    let rest = name.strip_prefix('/').unwrap_or(name);
    rest.split('/')
        .try_for_each(|token| validate_token("topic name", name, token))
}

/// Replaces `{node}`, `{ns}` and `{namespace}`.
fn substitute(name: &str, node: &NodeIdentity) -> Result<String, NameError> {
    let mut out = String::with_capacity(name.len());
    let mut rest = name;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let after = &rest[open + 1..];
        let Some(close) = after.find('}') else {
            return Err(NameError::BadCharacter {
                kind: "topic name",
                name: name.to_string(),
                character: '{',
            });
        };
        let tail = &after[close + 1..];
        match &after[..close] {
            "node" => out.push_str(&node.name),
            // `{ns}/x` in the root namespace is `/x`, not `//x`.
            "ns" | "namespace" if node.namespace == "/" && tail.starts_with('/') => {}
            "ns" | "namespace" => out.push_str(&node.namespace),
            other => {
                return Err(NameError::UnknownSubstitution {
                    name: name.to_string(),
                    substitution: other.to_string(),
                });
            }
        }
        rest = tail;
    }
    out.push_str(rest);
    Ok(out)
}

/// Expands a topic or service name to its fully qualified form for `node`.
pub fn expand_name(name: &str, node: &NodeIdentity) -> Result<String, NameError> {
    if name.is_empty() {
        return Err(NameError::Empty { kind: "topic name" });
    }
    let substituted = if name.contains('{') {
        substitute(name, node)?
    } else {
        name.to_string()
    };
    let expanded = if let Some(private) = substituted.strip_prefix('~') {
        let base = node.fully_qualified_name();
        match private {
            "" => base,
            p if p.starts_with('/') => format!("{base}{p}"),
            _ => {
                return Err(NameError::BadTilde {
                    name: name.to_string(),
                });
            }
        }
    } else if substituted.starts_with('/') {
        substituted
    } else {
        join(&node.namespace, &substituted)
    };
    validate_full_name(&expanded)?;
    Ok(expanded)
}

/// Checks that `name` is a valid (relative, private or absolute) topic name.
pub fn validate_topic_name(name: &str) -> Result<(), NameError> {
    let probe = NodeIdentity {
        name: "node".to_string(),
        namespace: "/".to_string(),
    };
    expand_name(name, &probe).map(|_| ())
}

/// Expands `name` and applies the first matching rule of `rules` for names of `kind`.
pub fn resolve_name(
    name: &str,
    node: &NodeIdentity,
    rules: &[RemapRule],
    kind: RemapKind,
) -> Result<String, NameError> {
    let expanded = expand_name(name, node)?;
    for rule in rules {
        let kind_matches = rule.kind == RemapKind::Any || rule.kind == kind;
        if !kind_matches || !rule.applies_to(&node.name) {
            continue;
        }
        if expand_name(&rule.from, node)? == expanded {
            return expand_name(&rule.to, node);
        }
    }
    Ok(expanded)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(name: &str, ns: &str) -> NodeIdentity {
        NodeIdentity::new(name, ns).unwrap()
    }

    /// The table of the ROS 2 design article "Topic and Service name mapping to DDS".
    #[test]
    fn expansion_table_of_the_ros2_design_article() {
        let root = node("my_node", "/");
        let ns = node("my_node", "/my_ns");
        let cases = [
            ("ping", "/ping", "/my_ns/ping"),
            ("/ping", "/ping", "/ping"),
            ("~", "/my_node", "/my_ns/my_node"),
            ("~/ping", "/my_node/ping", "/my_ns/my_node/ping"),
            ("{node}/ping", "/my_node/ping", "/my_ns/my_node/ping"),
            ("{ns}/ping", "/ping", "/my_ns/ping"),
        ];
        for (input, in_root, in_ns) in cases {
            assert_eq!(expand_name(input, &root).unwrap(), in_root, "{input}");
            assert_eq!(expand_name(input, &ns).unwrap(), in_ns, "{input}");
        }
    }

    #[test]
    fn invalid_names() {
        let n = node("n", "/");
        assert!(matches!(expand_name("", &n), Err(NameError::Empty { .. })));
        assert!(matches!(
            expand_name("~ping", &n),
            Err(NameError::BadTilde { .. })
        ));
        assert!(matches!(
            expand_name("a//b", &n),
            Err(NameError::EmptyToken { .. })
        ));
        assert!(matches!(
            expand_name("ping/", &n),
            Err(NameError::EmptyToken { .. })
        ));
        assert!(matches!(
            expand_name("1ping", &n),
            Err(NameError::StartsWithDigit { .. })
        ));
        assert!(matches!(
            expand_name("pi ng", &n),
            Err(NameError::BadCharacter { character: ' ', .. })
        ));
        assert!(matches!(
            expand_name("{robot}/x", &n),
            Err(NameError::UnknownSubstitution { .. })
        ));
        assert!(matches!(
            validate_namespace("robot1"),
            Err(NameError::NotAbsolute { .. })
        ));
        assert!(validate_node_name("my-node").is_err());
        assert!(validate_namespace("/a/b").is_ok());
        assert!(validate_namespace("/a/").is_err());
    }

    #[test]
    fn remaps_match_expanded_names_first_rule_wins() {
        let n = node("floorplan_localizer", "/robot1");
        let rules = vec![
            RemapRule {
                node: Some("other_node".into()),
                from: "camera/image_raw".into(),
                to: "wrong".into(),
                kind: RemapKind::Any,
            },
            RemapRule {
                node: None,
                from: "/robot1/camera/image_raw".into(),
                to: "front/image".into(),
                kind: RemapKind::Any,
            },
            RemapRule {
                node: None,
                from: "camera/image_raw".into(),
                to: "/never".into(),
                kind: RemapKind::Any,
            },
            RemapRule {
                node: Some("floorplan_localizer".into()),
                from: "~/alignment".into(),
                to: "/alignments".into(),
                kind: RemapKind::Topic,
            },
            RemapRule {
                node: None,
                from: "floorplan".into(),
                to: "/maps/floorplan".into(),
                kind: RemapKind::Service,
            },
        ];
        let topic = |name| resolve_name(name, &n, &rules, RemapKind::Topic).unwrap();
        assert_eq!(topic("camera/image_raw"), "/robot1/front/image");
        assert_eq!(topic("~/alignment"), "/alignments");
        assert_eq!(topic("floorplan"), "/robot1/floorplan");
        assert_eq!(
            resolve_name("floorplan", &n, &rules, RemapKind::Service).unwrap(),
            "/maps/floorplan"
        );
        assert_eq!(topic("/tf"), "/tf");
    }
}
