//! [`param_choice!`](crate::param_choice): a string parameter with a fixed set of values, as a
//! Rust enum spelled as the parameter files write it (`reconstruction.backend: pi3`), so a typo
//! is an error, not a silent default.

/// Declares a string enum ([`named_enum!`](crate::named_enum!)) that is also a
/// [`ParamField`](crate::params::ParamField).
#[macro_export]
macro_rules! param_choice {
    (
        $(#[doc = $doc:literal])*
        $name:ident, $type_text:literal {
            $( $(#[doc = $vdoc:literal])* $variant:ident = $text:literal, )+
        }
    ) => {
        $crate::named_enum! {
            $(#[doc = $doc])*
            pub enum $name ($type_text) {
                $( $(#[doc = $vdoc])* $variant = $text, )+
            }
        }

        impl $crate::params::ParamField for $name {
            const TYPE: &'static str = $type_text;
            fn to_param(&self) -> $crate::params::ParamValue {
                $crate::params::ParamValue::String(self.as_str().to_string())
            }
            fn from_param(value: &$crate::params::ParamValue) -> Option<Self> {
                match value {
                    $crate::params::ParamValue::String(s) => Self::from_name(s),
                    _ => None,
                }
            }
        }
    };
}
