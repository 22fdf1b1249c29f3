//! A parameter group: a struct of fields that a stage declares once with
//! [`param_group!`](crate::param_group), read and written by name.

use super::{ParamField, ParamValue, Range};
use std::fmt;

/// One field of a group as listings show it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldInfo {
    /// The field name inside its group.
    pub name: &'static str,
    /// The expected type.
    pub type_name: &'static str,
    /// The doc line.
    pub doc: &'static str,
    /// The allowed values of a numeric field (every element of an array field).
    pub range: Option<Range>,
}

/// Why a value could not be stored in a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetError {
    /// The group has no such field.
    Unknown,
    /// The value has the wrong type; the expected type.
    WrongType(&'static str),
}

/// A field whose value breaks its range or a rule of its group.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// The field name inside its group (the node's parameter tree prefixes the group).
    pub field: String,
    /// The value, as parameter files write it.
    pub value: String,
    /// The rule it breaks (`must be in [0, 10]`).
    pub reason: String,
}

impl ParamError {
    /// `field` = `value` breaks `reason`.
    pub fn new(field: &str, value: impl fmt::Display, reason: impl Into<String>) -> Self {
        Self {
            field: field.to_string(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// `Ok` when `ok`, else the error.
    pub fn check(
        ok: bool,
        field: &str,
        value: impl fmt::Display,
        reason: impl Into<String>,
    ) -> Result<(), Self> {
        if ok {
            Ok(())
        } else {
            Err(Self::new(field, value, reason))
        }
    }

    /// The same error with the field's dotted name under `group`.
    pub fn in_group(mut self, group: &str) -> Self {
        self.field = format!("{group}.{}", self.field);
        self
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {} {}", self.field, self.value, self.reason)
    }
}

impl std::error::Error for ParamError {}

/// Stores `value` in `field` if it converts.
pub fn set_typed<T: ParamField>(field: &mut T, value: &ParamValue) -> Result<(), SetError> {
    *field = T::from_param(value).ok_or(SetError::WrongType(T::TYPE))?;
    Ok(())
}

/// `Err` when a number of `value` lies outside `range` (used by
/// [`param_group!`](crate::param_group)).
pub fn check_range<T: ParamField>(
    field: &'static str,
    value: &T,
    range: Option<Range>,
) -> Result<(), ParamError> {
    match range.filter(|r| value.outside(r).is_some()) {
        Some(range) => Err(ParamError::new(
            field,
            value.to_param(),
            format!("must be in {range}"),
        )),
        None => Ok(()),
    }
}

/// What [`param_group!`](crate::param_group) implements for a group.
pub trait ParamGroup: Default {
    /// The fields, in declaration order.
    const FIELDS: &'static [FieldInfo];
    /// The value of `field`, if the group has it.
    fn get_field(&self, field: &str) -> Option<ParamValue>;
    /// Stores `value` in `field` (no range check: see [`ParamGroup::check_ranges`]).
    fn set_field(&mut self, field: &str, value: &ParamValue) -> Result<(), SetError>;
    /// The first field outside its declared range.
    fn check_ranges(&self) -> Result<(), ParamError>;
    /// The ranges, then the group's own cross-field rules.
    fn validate(&self) -> Result<(), ParamError>;
}

/// Declares a parameter group: the struct (serde, `deny_unknown_fields`), its `Default`, and
/// [`ParamGroup`]. Each field is `/// doc` then `name: Type = default` and, for numbers,
/// `=> Range`; after the struct, `rules = path;` names a `fn(&Group) -> Result<(), ParamError>`
/// with the cross-field rules that [`ParamGroup::validate`] checks after the ranges:
///
/// ```
/// fpl_core::param_group! {
///     /// Example group.
///     pub struct Example {
///         /// Exponent of the counts.
///         gamma: f64 = 0.5 => fpl_core::params::Range::above(0.0, 16.0),
///         /// A name.
///         label: String = String::new(),
///     }
/// }
/// use fpl_core::params::ParamGroup;
/// let mut e = Example::default();
/// e.gamma = 20.0;
/// assert_eq!(e.validate().unwrap_err().to_string(), "gamma = 20.0 must be in (0, 16]");
/// ```
///
/// The calling crate depends on `serde` (the derives name it).
#[macro_export]
macro_rules! param_group {
    (
        $(#[$gattr:meta])*
        pub struct $group:ident {
            $( $(#[doc = $doc:literal])+ $field:ident : $ty:ty = $default:expr $(=> $range:expr)?, )+
        }
        $(rules = $rules:path;)?
    ) => {
        $(#[$gattr])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $group {
            $( $(#[doc = $doc])+ pub $field: $ty, )+
        }

        impl Default for $group {
            fn default() -> Self {
                Self { $( $field: $default, )+ }
            }
        }

        impl $group {
            /// The ranges, then the group's own rules (the first broken one).
            pub fn validate(&self) -> Result<(), $crate::params::ParamError> {
                $crate::params::ParamGroup::validate(self)
            }
        }

        impl $crate::params::ParamGroup for $group {
            const FIELDS: &'static [$crate::params::FieldInfo] = &[
                $( $crate::params::FieldInfo {
                    name: stringify!($field),
                    type_name: <$ty as $crate::params::ParamField>::TYPE,
                    doc: concat!($($doc),+),
                    range: $crate::param_group!(@range $($range)?),
                }, )+
            ];

            fn get_field(&self, field: &str) -> Option<$crate::params::ParamValue> {
                match field {
                    $( stringify!($field) => Some($crate::params::ParamField::to_param(&self.$field)), )+
                    _ => None,
                }
            }

            fn set_field(
                &mut self,
                field: &str,
                value: &$crate::params::ParamValue,
            ) -> Result<(), $crate::params::SetError> {
                match field {
                    $( stringify!($field) => $crate::params::set_typed(&mut self.$field, value), )+
                    _ => Err($crate::params::SetError::Unknown),
                }
            }

            fn check_ranges(&self) -> Result<(), $crate::params::ParamError> {
                $( $crate::params::group_check_range(
                    stringify!($field),
                    &self.$field,
                    $crate::param_group!(@range $($range)?),
                )?; )+
                Ok(())
            }

            fn validate(&self) -> Result<(), $crate::params::ParamError> {
                self.check_ranges()?;
                $( $rules(self)?; )?
                Ok(())
            }
        }
    };
    (@range $range:expr) => { Some($range) };
    (@range) => { None };
}
