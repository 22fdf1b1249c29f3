//! Parameters declared once, by the stage that reads them.
//!
//! A stage declares its parameter group with [`param_group!`](crate::param_group): each field
//! with its doc line, type, default and, for numbers, its range. The macro gives the struct
//! (serde with `deny_unknown_fields`), its `Default`, and [`ParamGroup`]: the field table that
//! listings, `--help` and `ros2 param describe` read, by-name get / set for params files and
//! `-p` overrides, and the range check. Cross-field rules stay in the stage's own `validate()`
//! (colmap's `Options::Check()`); the node's parameter tree composes the groups.
//!
//! Values are typed as ROS 2 types them ([`ParamValue`]); a field's Rust type converts from and
//! to them through [`ParamField`].

mod choice;
mod group;
mod range;
mod value;

pub use group::{
    FieldInfo, ParamError, ParamGroup, SetError, check_range as group_check_range, set_typed,
};
pub use range::Range;
pub use value::{ParamField, ParamValue};
