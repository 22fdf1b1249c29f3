//! The `--ros-args` part of a command line, as rcl parses it (rcl `arguments.c`; ROS 2 docs
//! "Passing ROS arguments to nodes via the command-line"; method.md §3.4).
//!
//! `--ros-args` opens a ROS section and `--` (or the end) closes it; there may be several.
//! Inside: `-r`/`--remap [node:]from:=to` (also `__ns:=/x`, `__node:=name`, `__name:=name`),
//! `-p`/`--param [node:]name:=value`, `--params-file FILE`, `--log-level [logger:=]LEVEL`,
//! `--log-config-file FILE`, `-e`/`--enclave NAME` and the `--enable-*` / `--disable-*`
//! logging switches. Anything else inside a section is an error, as in rclcpp
//! (`UnknownROSArgsError`); arguments outside sections are returned untouched.
//! Params files and `-p` overrides stay in one ordered list: later ones win, as in rcl.

use fpl_engine::params::names::{
    NameError, NodeIdentity, RemapKind, RemapRule, validate_namespace, validate_node_name,
    validate_topic_name,
};
use std::path::PathBuf;
use thiserror::Error;

/// What is wrong with a command line's ROS arguments.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RosArgsError {
    /// A flag without its value.
    #[error("ROS argument `{flag}` needs a value")]
    MissingValue {
        /// The flag.
        flag: String,
    },
    /// Not a ROS argument.
    #[error(
        "unknown ROS argument `{argument}` (end the ROS section with `--` before other arguments)"
    )]
    UnknownArgument {
        /// The argument.
        argument: String,
    },
    /// A remap rule that is not `[node:]from:=to` with valid names.
    #[error("bad remap rule `{text}`: {reason}")]
    BadRemap {
        /// The rule as given.
        text: String,
        /// What is wrong.
        reason: String,
    },
    /// A parameter rule that is not `[node:]name:=value`.
    #[error("bad parameter rule `{text}`: {reason}")]
    BadParam {
        /// The rule as given.
        text: String,
        /// What is wrong.
        reason: String,
    },
    /// A log level that is not debug, info, warn, error, fatal or unset.
    #[error("bad log level `{text}` (expected debug, info, warn, error, fatal or unset)")]
    BadLogLevel {
        /// The level as given.
        text: String,
    },
    /// `ROS_DOMAIN_ID` is not an integer in 0..=232.
    #[error("ROS_DOMAIN_ID `{text}` is not an integer in 0..=232")]
    BadDomainId {
        /// The value as given.
        text: String,
    },
}

/// Logger severity (rcutils).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    /// Not set: inherit.
    Unset,
    /// Debug.
    Debug,
    /// Info.
    Info,
    /// Warn.
    Warn,
    /// Error.
    Error,
    /// Fatal.
    Fatal,
}

impl LogLevel {
    /// Parses a level name, case-insensitively (`warning` is `warn`).
    pub fn from_name(text: &str) -> Option<Self> {
        match text.to_ascii_lowercase().as_str() {
            "unset" => Some(Self::Unset),
            "debug" => Some(Self::Debug),
            "info" => Some(Self::Info),
            "warn" | "warning" => Some(Self::Warn),
            "error" => Some(Self::Error),
            "fatal" => Some(Self::Fatal),
            _ => None,
        }
    }
}

/// `--log-level [logger:=]LEVEL`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogLevelRule {
    /// The logger, or `None` for the default level.
    pub logger: Option<String>,
    /// The level.
    pub level: LogLevel,
}

/// A log output that `--enable-*-logs` / `--disable-*-logs` switches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogOutput {
    /// `/rosout`.
    Rosout,
    /// Standard output.
    Stdout,
    /// External logging libraries (spdlog).
    ExternalLib,
}

/// `-p [node:]name:=value`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParamOverride {
    /// Only for the node of this name, when given.
    pub node: Option<String>,
    /// Dotted parameter name.
    pub name: String,
    /// The value text (YAML scalar syntax).
    pub value: String,
}

impl ParamOverride {
    /// Whether the override applies to a node called `node_name`.
    pub fn applies_to(&self, node_name: &str) -> bool {
        self.node.as_deref().is_none_or(|n| n == node_name)
    }
}

/// A params file or a `-p` override, in command-line order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ParamSource {
    /// `--params-file FILE`.
    File(PathBuf),
    /// `-p name:=value`.
    Override(ParamOverride),
}

/// A `__node:=` or `__ns:=` rule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IdentityRemap {
    /// Only for the node of this (original) name, when given.
    pub node: Option<String>,
    /// The new name or namespace.
    pub value: String,
}

/// The ROS arguments of a command line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// Topic and service remap rules, in order.
    pub remaps: Vec<RemapRule>,
    /// `__node:=` / `__name:=` rules.
    pub node_name_remaps: Vec<IdentityRemap>,
    /// `__ns:=` rules.
    pub namespace_remaps: Vec<IdentityRemap>,
    /// Params files and `-p` overrides, in order.
    pub param_sources: Vec<ParamSource>,
    /// `--log-level` rules, in order.
    pub log_levels: Vec<LogLevelRule>,
    /// `--log-config-file`.
    pub log_config_file: Option<PathBuf>,
    /// `--enclave`.
    pub enclave: Option<String>,
    /// `--enable-*-logs` (true) / `--disable-*-logs` (false), in order.
    pub log_outputs: Vec<(LogOutput, bool)>,
}

/// A command line split into its ROS arguments and the others.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CommandLine {
    /// The ROS arguments.
    pub ros_args: RosArgs,
    /// Arguments outside `--ros-args` sections, in order.
    pub other_args: Vec<String>,
}

/// Parses a command line (without the program name).
pub fn parse_command_line<S: AsRef<str>>(args: &[S]) -> Result<CommandLine, RosArgsError> {
    let mut line = CommandLine::default();
    let mut in_section = false;
    let mut iter = args.iter().map(AsRef::as_ref);
    while let Some(arg) = iter.next() {
        if !in_section {
            if arg == "--ros-args" {
                in_section = true;
            } else {
                line.other_args.push(arg.to_string());
            }
            continue;
        }
        match arg {
            "--ros-args" => {}
            "--" => in_section = false,
            flag => line.ros_args.parse_flag(flag, &mut iter)?,
        }
    }
    Ok(line)
}

/// The value after `flag`.
fn value_of<'a>(
    flag: &str,
    iter: &mut impl Iterator<Item = &'a str>,
) -> Result<&'a str, RosArgsError> {
    iter.next().ok_or_else(|| RosArgsError::MissingValue {
        flag: flag.to_string(),
    })
}

/// Splits `[node:]rest` at the node prefix (a `:` not starting `://`).
fn split_node_prefix(left: &str) -> (Option<&str>, &str) {
    match left.find(':') {
        Some(pos) if !left[pos..].starts_with("://") => (Some(&left[..pos]), &left[pos + 1..]),
        _ => (None, left),
    }
}

impl RosArgs {
    /// Handles one flag inside a ROS section, taking its value from `iter`.
    fn parse_flag<'a>(
        &mut self,
        flag: &str,
        iter: &mut impl Iterator<Item = &'a str>,
    ) -> Result<(), RosArgsError> {
        match flag {
            "-r" | "--remap" => self.parse_remap(value_of(flag, iter)?),
            "-p" | "--param" => self.parse_param(value_of(flag, iter)?),
            "--params-file" => {
                let path = value_of(flag, iter)?;
                self.param_sources
                    .push(ParamSource::File(PathBuf::from(path)));
                Ok(())
            }
            "--log-level" => self.parse_log_level(value_of(flag, iter)?),
            "--log-config-file" => {
                self.log_config_file = Some(PathBuf::from(value_of(flag, iter)?));
                Ok(())
            }
            "-e" | "--enclave" => {
                self.enclave = Some(value_of(flag, iter)?.to_string());
                Ok(())
            }
            _ => self.parse_log_switch(flag),
        }
    }

    /// `--enable-*-logs` / `--disable-*-logs`, or an unknown argument.
    fn parse_log_switch(&mut self, flag: &str) -> Result<(), RosArgsError> {
        let (output, enabled) = match flag {
            "--enable-rosout-logs" => (LogOutput::Rosout, true),
            "--disable-rosout-logs" => (LogOutput::Rosout, false),
            "--enable-stdout-logs" => (LogOutput::Stdout, true),
            "--disable-stdout-logs" => (LogOutput::Stdout, false),
            "--enable-external-lib-logs" => (LogOutput::ExternalLib, true),
            "--disable-external-lib-logs" => (LogOutput::ExternalLib, false),
            _ => {
                return Err(RosArgsError::UnknownArgument {
                    argument: flag.to_string(),
                });
            }
        };
        self.log_outputs.push((output, enabled));
        Ok(())
    }

    /// `[node:]from:=to`, `__ns:=/x`, `__node:=name`.
    fn parse_remap(&mut self, text: &str) -> Result<(), RosArgsError> {
        let bad = |reason: String| RosArgsError::BadRemap {
            text: text.to_string(),
            reason,
        };
        let Some((left, to)) = text.split_once(":=") else {
            return Err(bad("expected `from:=to`".to_string()));
        };
        let (node, from) = split_node_prefix(left);
        if let Some(node) = node {
            validate_node_name(node).map_err(|e| bad(e.to_string()))?;
        }
        let node = node.map(str::to_string);
        match from {
            "__ns" => {
                validate_namespace(to).map_err(|e| bad(e.to_string()))?;
                let value = to.to_string();
                self.namespace_remaps.push(IdentityRemap { node, value });
            }
            "__node" | "__name" => {
                validate_node_name(to).map_err(|e| bad(e.to_string()))?;
                let value = to.to_string();
                self.node_name_remaps.push(IdentityRemap { node, value });
            }
            _ => {
                let (kind, from) = if let Some(f) = from.strip_prefix("rostopic://") {
                    (RemapKind::Topic, f)
                } else if let Some(f) = from.strip_prefix("rosservice://") {
                    (RemapKind::Service, f)
                } else {
                    (RemapKind::Any, from)
                };
                let check = |name: &str| {
                    validate_topic_name(name).map_err(|e: NameError| bad(e.to_string()))
                };
                check(from)?;
                check(to)?;
                self.remaps.push(RemapRule {
                    node,
                    from: from.to_string(),
                    to: to.to_string(),
                    kind,
                });
            }
        }
        Ok(())
    }

    /// `[node:]name:=value`.
    fn parse_param(&mut self, text: &str) -> Result<(), RosArgsError> {
        let bad = |reason: String| RosArgsError::BadParam {
            text: text.to_string(),
            reason,
        };
        let Some((left, value)) = text.split_once(":=") else {
            return Err(bad("expected `name:=value`".to_string()));
        };
        let (node, name) = match left.rsplit_once(':') {
            Some((node, name)) => (Some(node), name),
            None => (None, left),
        };
        if let Some(node) = node {
            validate_node_name(node).map_err(|e| bad(e.to_string()))?;
        }
        let name_ok = !name.is_empty()
            && name
                .split('.')
                .all(|t| !t.is_empty() && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
        if !name_ok {
            return Err(bad(format!("`{name}` is not a parameter name")));
        }
        fpl_engine::params::value::parse_yaml(value).map_err(bad)?;
        self.param_sources
            .push(ParamSource::Override(ParamOverride {
                node: node.map(str::to_string),
                name: name.to_string(),
                value: value.to_string(),
            }));
        Ok(())
    }

    /// `LEVEL` or `logger:=LEVEL`.
    fn parse_log_level(&mut self, text: &str) -> Result<(), RosArgsError> {
        let (logger, level_text) = match text.split_once(":=") {
            Some((logger, level)) => (Some(logger.to_string()), level),
            None => (None, text),
        };
        let level = LogLevel::from_name(level_text).ok_or_else(|| RosArgsError::BadLogLevel {
            text: text.to_string(),
        })?;
        self.log_levels.push(LogLevelRule { logger, level });
        Ok(())
    }

    /// The node's identity after the first applicable `__node` and `__ns` rules
    /// (node-specific rules compare with the original name, as rcl does).
    pub fn node_identity(
        &self,
        default_name: &str,
        default_namespace: &str,
    ) -> Result<NodeIdentity, NameError> {
        let pick = |rules: &[IdentityRemap], default: &str| {
            rules
                .iter()
                .find(|r| r.node.as_deref().is_none_or(|n| n == default_name))
                .map_or(default.to_string(), |r| r.value.clone())
        };
        let name = pick(&self.node_name_remaps, default_name);
        let namespace = pick(&self.namespace_remaps, default_namespace);
        NodeIdentity::new(&name, &namespace)
    }

    /// The fully qualified, remapped name of a topic of `node`.
    pub fn resolve_topic(&self, name: &str, node: &NodeIdentity) -> Result<String, NameError> {
        fpl_engine::params::names::resolve_name(name, node, &self.remaps, RemapKind::Topic)
    }

    /// The fully qualified, remapped name of a service of `node`.
    pub fn resolve_service(&self, name: &str, node: &NodeIdentity) -> Result<String, NameError> {
        fpl_engine::params::names::resolve_name(name, node, &self.remaps, RemapKind::Service)
    }

    /// The default log level: the last `--log-level LEVEL` without a logger.
    pub fn default_log_level(&self) -> Option<LogLevel> {
        self.log_levels
            .iter()
            .rev()
            .find(|r| r.logger.is_none())
            .map(|r| r.level)
    }
}

/// The DDS domain from `ROS_DOMAIN_ID` (unset or empty: 0).
pub fn parse_domain_id(value: Option<&str>) -> Result<u32, RosArgsError> {
    let text = value.unwrap_or("").trim();
    if text.is_empty() {
        return Ok(0);
    }
    text.parse::<u32>()
        .ok()
        .filter(|id| *id <= 232)
        .ok_or_else(|| RosArgsError::BadDomainId {
            text: text.to_string(),
        })
}

#[cfg(test)]
mod tests;
