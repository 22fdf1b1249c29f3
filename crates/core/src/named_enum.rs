//! [`named_enum!`](crate::named_enum!): an enum whose variants have fixed names
//! (parameter values, command-line choices), with `ALL`, `as_str`, `from_name`, `Display`,
//! `FromStr` (an [`UnknownName`] error listing the choices) and serde under the same names.

use thiserror::Error;

/// A name that is none of an enum's choices.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown {what} `{name}` (choices: {choices})")]
pub struct UnknownName {
    /// What was being named (`world`, `tf_mode`).
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// The valid names, comma-separated.
    pub choices: String,
}

/// Declares an enum whose variants are spelled `$text` everywhere (see the module doc).
#[macro_export]
macro_rules! named_enum {
    (
        $(#[doc = $doc:literal])*
        $vis:vis enum $name:ident ($what:literal) {
            $( $(#[doc = $vdoc:literal])* $variant:ident = $text:literal, )+
        }
    ) => {
        $(#[doc = $doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
        $vis enum $name {
            $( $(#[doc = $vdoc])* #[serde(rename = $text)] $variant, )+
        }

        impl $name {
            /// Every choice, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The name of the choice.
            pub fn as_str(&self) -> &'static str {
                match self {
                    $( $name::$variant => $text, )+
                }
            }

            /// The choice named `text` (exact spelling).
            pub fn from_name(text: &str) -> Option<Self> {
                match text {
                    $( $text => Some($name::$variant), )+
                    _ => None,
                }
            }

            /// The names of every choice, comma-separated.
            pub fn choices() -> String {
                Self::ALL.iter().map(|c| c.as_str()).collect::<Vec<_>>().join(", ")
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl std::str::FromStr for $name {
            type Err = $crate::named_enum::UnknownName;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                Self::from_name(s).ok_or_else(|| $crate::named_enum::UnknownName {
                    what: $what,
                    name: s.to_string(),
                    choices: Self::choices(),
                })
            }
        }
    };
}
