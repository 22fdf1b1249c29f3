//! What can go wrong while loading, overriding or validating parameters; every message names
//! the parameter (and the file) so a user can fix it from one line.

use thiserror::Error;

/// An error of the parameter layer.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamsError {
    /// The name is not a parameter of the node.
    #[error("unknown parameter `{name}`{}", suggestion_text(.suggestion))]
    UnknownParameter {
        /// The name as given.
        name: String,
        /// The closest known name, if one is close.
        suggestion: Option<String>,
    },
    /// The value has the wrong type for the parameter.
    #[error("parameter `{name}` expects {expected}, got {got_type} {got}")]
    WrongType {
        /// The parameter.
        name: String,
        /// The expected type.
        expected: &'static str,
        /// The ROS type of the value given.
        got_type: &'static str,
        /// The value given, in YAML syntax.
        got: String,
    },
    /// The value breaks a range or cross-field rule.
    #[error("parameter `{name}` = {value} is invalid: {reason}")]
    Invalid {
        /// The parameter.
        name: String,
        /// Its value, in YAML syntax.
        value: String,
        /// The rule it breaks.
        reason: String,
    },
    /// A `-p` override is not `name:=value`, or its value is not a parameter value.
    #[error("bad parameter override `{text}`: {reason}")]
    BadOverride {
        /// The override as given.
        text: String,
        /// What is wrong.
        reason: String,
    },
    /// The params file is not valid YAML.
    #[error("{origin}: invalid YAML: {message}")]
    Yaml {
        /// The file (or `<string>`).
        origin: String,
        /// The parser's message.
        message: String,
    },
    /// The params file does not have the ROS 2 layout.
    #[error("{origin}: {reason}")]
    Layout {
        /// The file (or `<string>`).
        origin: String,
        /// What is wrong with the layout.
        reason: String,
    },
    /// A value in the params file is not a parameter value (a null, a mapping in a list...).
    #[error("{origin}: parameter `{name}`: {reason}")]
    BadValue {
        /// The file (or `<string>`).
        origin: String,
        /// The parameter.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// One section gives a parameter twice (nested and dotted spellings).
    #[error("{origin}: parameter `{name}` is given twice in section `{section}`")]
    Duplicate {
        /// The file (or `<string>`).
        origin: String,
        /// The node section.
        section: String,
        /// The parameter.
        name: String,
    },
    /// No section of the file applies to the node.
    #[error("{origin}: no section for node `{node}` (sections: {})", .sections.join(", "))]
    NoSection {
        /// The file (or `<string>`).
        origin: String,
        /// The node's fully qualified name.
        node: String,
        /// The sections the file has.
        sections: Vec<String>,
    },
    /// A name, type or value error inside a params file (the message includes the cause;
    /// not a `source`, so `{:#}` does not print it twice).
    #[error("{origin}: {error}")]
    InFile {
        /// The file (or `<string>`).
        origin: String,
        /// The error of the parameter.
        error: Box<ParamsError>,
    },
}

/// `; did you mean `x`?` or nothing.
fn suggestion_text(suggestion: &Option<String>) -> String {
    match suggestion {
        Some(name) => format!("; did you mean `{name}`?"),
        None => String::new(),
    }
}
